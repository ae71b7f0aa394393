"""`force: estimated_friction` (docs/equations.md (E-63)): the dither, its period mean and in-phase
slope, the describing-function bracket behind the ¾, the estimate at rest, the valve command's
bounds with the dither, the fault path of the new state blocks, and the spec's and scenario's
bad values.

Oracles: numpy's FFT for the harmonic, scipy's quadrature for the bracket, (E-26)'s own function at
rest, Pinocchio's Jacobian for the dither's direction."""
import math
import subprocess
import sys

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import quad

from vdcgen.controller import dither, fault
from vdcgen.controller.estimator import CREEP_SHARE
from vdcgen.controller.step import Controller, initial_state, state_layout
from vdcgen.dynamics.cylinder import Linkage, lever
from vdcgen.errors import SpecError
from vdcgen.sim.oscillation import without_tone
from vdcgen.spec import parse_spec

from ..conftest import SPECS
from .variants import variant

Q0 = np.array([0.626, -1.742])
TS = 0.003


# ------------------------------------------------------------------ the period's arithmetic
def _casadi(fn, *arrays):
    """fn over lists of MX scalars, evaluated at the numpy arrays' entries (one list per array)."""
    syms = [[ca.MX.sym(f"s{i}_{j}") for j in range(len(a))] for i, a in enumerate(arrays)]
    out = fn(*syms)
    out = out if isinstance(out, tuple) else (out,)
    f = ca.Function("f", [s for group in syms for s in group], list(out))
    res = f(*[float(x) for a in arrays for x in a])
    return [float(v) for v in (res if isinstance(res, (list, tuple)) else [res])]


@pytest.mark.parametrize("N", [4, 16, 33])
def test_period_mean_and_slope_against_numpy(N):
    """The period mean is numpy's; the in-phase slope recovers σ of effort = σ v + (a mass and a
    spring, in quadrature) + a constant exactly, and A is the rate's amplitude at 1/(N Ts)."""
    rng = np.random.default_rng(N)
    j = np.arange(N)
    theta = -2 * np.pi * j / N + rng.uniform(0, 2 * np.pi)     # newest first: the phase runs backwards
    A, sigma, m, k, mean_v = 0.7, 3.2e4, 8.0e2, 5.0e3, 0.3
    w = 2 * np.pi / (N * TS)
    v = mean_v + A * np.sin(theta)
    effort = 950.0 + sigma * (v - mean_v) + m * A * w * np.cos(theta) - k * A / w * np.cos(theta) + sigma * mean_v
    mean = _casadi(lambda s: dither.period_mean(s), v)[0]
    assert mean == pytest.approx(np.mean(v), rel=1e-12)
    D, amp = _casadi(lambda e, r: dither.in_phase_slope(e, r), effort, v)
    S_e, S_v = N * np.fft.ifft(effort)[1], N * np.fft.ifft(v)[1]       # Σ s_j e^{+i2πj/N}
    assert D == pytest.approx((S_e * np.conj(S_v)).real / abs(S_v) ** 2, rel=1e-10)
    assert D == pytest.approx(sigma, rel=1e-9)
    assert amp == pytest.approx(2 * abs(S_v) / N, rel=1e-10) and amp == pytest.approx(A, rel=1e-9)


def test_slope_of_a_still_rate_is_zero():
    """No dither motion (a constant rate): no slope is read, not a division by zero."""
    D, amp = _casadi(lambda e, r: dither.in_phase_slope(e, r), np.linspace(1, 2, 16), np.full(16, 0.2))
    assert D == 0.0 and amp == pytest.approx(0.0, abs=1e-12)


def test_window_shifts_and_starts_filled():
    win, s = ca.MX.sym("w", 6), ca.MX.sym("s", 2)
    first = ca.MX.sym("first")
    samples, nxt = dither.window_samples(win, s, first, 4)
    f = ca.Function("f", [win, s, first], [ca.vertcat(*samples), nxt])
    w0, s0 = np.arange(6.0), np.array([10.0, 11.0])
    got, nx = (np.array(v).ravel() for v in f(w0, s0, 0))
    assert got.tolist() == [10, 11, 0, 1, 2, 3, 4, 5] and nx.tolist() == [10, 11, 0, 1, 2, 3]
    got, nx = (np.array(v).ravel() for v in f(w0, s0, 1))
    assert got.tolist() == [10, 11] * 4 and nx.tolist() == [10, 11] * 3


# ------------------------------------------------------------------ the bracket behind ¾ (E-63)
def _tanh(eps):
    return lambda v: math.tanh(v / eps), lambda v: 1.0 / math.cosh(v / eps) ** 2 / eps


def _tustin(Fc=1500.0, Fs=2000.0, vs=0.01, eps=1e-3, Fv=5000.0):
    def F(v):
        return (Fc + (Fs - Fc) * math.exp(-(v / vs) ** 2)) * math.tanh(v / eps) + Fv * v

    def dF(v, h=1e-9):
        return (F(v + h) - F(v - h)) / (2 * h)
    return F, dF


@pytest.mark.parametrize("law", ["tanh", "tustin"])
@pytest.mark.parametrize("ratio", [0.05, 0.3, 1.0, 3.0, 30.0])
def test_mean_friction_lies_in_the_describing_function_bracket(law, ratio):
    """For |v̄| ≪ A the mean friction over v̄ + A sin θ is v̄ E[F′], the in-phase slope N =
    (1/πA)∫F(A sin θ) sin θ dθ; E[F′] ∈ [N/2, N] (scipy's quadrature), so ¾ N v̄ is within ⅓ of
    itself (−25 % to +50 % of the mean friction)."""
    eps = 1e-3
    F, dF = _tanh(eps) if law == "tanh" else _tustin(eps=eps)
    A = ratio * eps
    N = quad(lambda t: F(A * math.sin(t)) * math.sin(t), 0, 2 * math.pi, limit=400, points=[0, math.pi])[0] / (math.pi * A)
    M = quad(lambda t: dF(A * math.sin(t)), 0, 2 * math.pi, limit=400, points=[0, math.pi])[0] / (2 * math.pi)
    assert N / 2 * (1 - 1e-6) <= M <= N * (1 + 1e-6)
    assert abs(CREEP_SHARE * N - M) <= CREEP_SHARE * N / 3 * (1 + 1e-6)      # within ⅓ of the estimate
    vbar = 1e-3 * A               # the mean friction is v̄ E[F′] to first order
    mean = quad(lambda t: F(vbar + A * math.sin(t)), 0, 2 * math.pi, limit=400)[0] / (2 * math.pi)
    assert mean == pytest.approx(vbar * M, rel=2e-2)


# ------------------------------------------------------------------ the oscillation detector's notch
def test_without_tone_removes_exactly_the_dither():
    t = np.arange(6000) * TS
    f0 = 1 / (16 * TS)
    rms = {}
    for f in (f0, 2 * f0, 27.5, 10.0, f0 + 0.5):
        x = np.sin(2 * np.pi * f * t + 0.4)
        y = without_tone(x, 16)[1000:-1000]
        rms[f] = np.sqrt(np.mean(y ** 2)) / np.sqrt(np.mean(x[1000:-1000] ** 2))
    assert rms[f0] < 1e-9
    assert rms[2 * f0] == pytest.approx(1, abs=1e-6)                 # its harmonic is not touched
    assert rms[27.5] == pytest.approx(1, abs=0.03) and rms[10.0] == pytest.approx(1, abs=0.03)
    assert rms[f0 + 0.5] < 0.9                                        # inside the ±0.87 Hz main lobe
    two = np.stack([np.sin(2 * np.pi * f0 * t) * (1 + 0.1 * t), np.sin(2 * np.pi * 27.5 * t)], axis=1)
    out = without_tone(two, 16)[1000:-1000]
    assert np.abs(out[:, 0]).max() < 1e-3 and np.sqrt(np.mean(out[:, 1] ** 2)) == pytest.approx(0.5 ** 0.5, rel=0.03)


@pytest.mark.parametrize("f_cycle,size", [(1 / (16 * TS), 1.5), (20.0, 1.0), (21.0, 1.0), (22.0, 1.0)])
def test_a_limit_cycle_near_the_dither_is_not_removed_with_it(f_cycle, size):
    """A limit cycle of the dither's own amplitude near its 20.8 Hz (beating with it), or 1.5
    times it locked onto it, on top of the dither is found; the dither alone is not an
    oscillation. The removal takes at most the dither's amplitude from a valve (a locked cycle
    below it can hide: the detector does not know the dither's phase)."""
    from vdcgen.sim.oscillation import detect
    n, a = 4000, 0.1
    t, k = np.arange(n) * TS, np.arange(n)
    rng = np.random.default_rng(1)
    dith = a * np.sin(2 * np.pi * k / 16)[:, None] * np.array([[1.0, -0.6]]) + 0.003 * rng.standard_normal((n, 2))
    cycle = size * a * np.sin(2 * np.pi * f_cycle * t + 1.1)[:, None] * np.array([[1.0, 0.8]])
    ok, force = np.ones(n, bool), np.zeros((n, 1))
    assert not detect(TS, dith, force, ok, ok, 16, a)["oscillating"]
    found = detect(TS, dith + cycle, force, ok, ok, 16, a)
    assert found["oscillating"] and abs(found["oscillation_hz"] - f_cycle) < 1.0


# ------------------------------------------------------------------ the step
def _holding_pressures(model, q, pb=2e6):
    tau_g = model.inverse_dynamics(q, np.zeros(2), np.zeros(2))
    pa = np.empty(2)
    for k, j in enumerate(model.joints):
        h = j.actuator.hydraulics
        pa[k] = (tau_g[j.index] / float(lever(Linkage.from_geometry(j.actuator.geometry), q[j.index])) + h.Ab * pb) / h.Aa
    return pa, np.full(2, pb)


@pytest.fixture(scope="module")
def rig():
    model = variant("hydraulic_2dof", {"contact.force": "estimated_friction", "contact.force_filter": "none",
                                       "contact.dither": {"amplitude": 0.2, "period_samples": 8}})
    ctrl = Controller(model)
    f = ctrl.step_function_at()
    p, _ = model.forward_kinematics("G", Q0)
    pa, pb = _holding_pressures(model, Q0)
    pa = pa + np.array([3e5, -2e5])             # a load on the pistons: a contact force to estimate
    sample = {"chi_d": p[:2], "dchi_d": np.zeros(2), "ddchi_d": np.zeros(2), "f_d": np.zeros(2),
              "q": Q0.copy(), "dq": np.zeros(2), "pa": pa, "pb": pb, "f_contact": np.zeros(2)}

    def step(x, **changes):
        out = f(state=x, **{**sample, **changes})
        return {k: np.array(v).ravel() for k, v in out.items()}
    return model, ctrl, step, sample


def test_at_rest_the_estimate_is_e26(rig):
    """Standing still the pistons show no friction to read and (E-31) has none: the estimate is the
    paper's (E-26), computed by its own function, on every sample of two dither periods."""
    model, ctrl, step, s = rig
    e26 = ctrl.contact_force_estimate_function()
    want = np.array(e26(s["q"], s["pa"], s["pb"])).ravel()
    x = initial_state(model)
    for _ in range(16):
        out = step(x)
        assert out["fault"][0] == 0
        np.testing.assert_allclose(out["f_contact_used"], want, rtol=1e-9, atol=1e-6)
        x = out["state_next"]


def test_the_dither_moves_the_tool_along_its_axis_and_stays_bounded(rig):
    """Over one period at rest the valve commands carry a d sin(2πk/N), a = 0.2 on the larger
    valve, the pistons' share moving the tool along y (Pinocchio's Jacobian); |u| ≤ 1 and
    |Δu| ≤ the slew limit on every sample."""
    model, ctrl, step, s = rig
    lay, N, a = state_layout(model), 8, 0.2
    x, us = initial_state(model), []
    for _ in range(3 * N):
        out = step(x)
        us.append(out["u"])
        x = out["state_next"]
    u = np.array(us)
    slew = np.array([2 * np.pi * j.actuator.hydraulics.valve.spool_frequency for j in model.joints])
    assert np.all(np.abs(u) <= 1) and np.all(np.abs(np.diff(u, axis=0)) <= slew * TS * (1 + 1e-12))
    last = u[-N:]                                       # the phase k = 0 … N − 1 in time order
    k = np.arange(N)
    amp = 2 / N * (last * np.sin(2 * np.pi * k / N)[:, None]).sum(axis=0)
    assert np.max(np.abs(amp)) == pytest.approx(a, rel=1e-3)          # the law's own part drifts slightly
    pm = model.to_pinocchio()
    data = pm.createData()
    J = pin.computeFrameJacobian(pm, data, Q0, pm.getFrameId("G"), pin.LOCAL_WORLD_ALIGNED)[[0, 1]]
    Jx = np.array([float(lever(Linkage.from_geometry(j.actuator.geometry), Q0[j.index])) for j in model.joints])
    tool = J @ (amp / Jx)                               # the tool's velocity the valve shares ask for
    assert abs(tool[0]) < 2e-3 * abs(tool[1])
    assert x[lay["dither_phase"]][0] == 0.0             # 3 N samples: back at k = 0


@pytest.mark.parametrize("block,value,bit", [("dither_phase", np.nan, "STATE_NONFINITE"),
                                             ("f_window", np.inf, "STATE_NONFINITE"),
                                             ("rate_window", np.nan, "STATE_NONFINITE"),
                                             ("dither_phase", 1e300, "STATE_NONFINITE"),   # beyond 1e150: as Inf
                                             ("dither_phase", 1e6, None), ("dither_phase", -7.5, None)])
def test_a_corrupted_dither_state(rig, block, value, bit):
    """A non-finite entry of the new blocks faults (valves 0, the state reset); a finite phase out
    of range is read as a whole k in [0, N − 1]: no fault, |u| ≤ 1, the next phase in range."""
    model, ctrl, step, s = rig
    lay = state_layout(model)
    x = initial_state(model)
    for _ in range(3):
        x = step(x)["state_next"]
    x = x.copy()
    x[lay[block].start] = value
    out = step(x)
    if bit is None:
        assert out["fault"][0] == 0 and np.all(np.isfinite(out["u"])) and np.all(np.abs(out["u"]) <= 1)
        assert 0 <= out["state_next"][lay["dither_phase"]][0] <= 7
    else:
        assert int(out["fault"][0]) & fault.BIT[bit]
        assert np.all(out["u"] == 0) and np.all(np.isfinite(out["state_next"]))


# ------------------------------------------------------------------ bad input
def _spec_with(contact_lines: str) -> str:
    text = (SPECS / "hydraulic_2dof.yaml").read_text()
    return text.replace("  force: estimated            # from chamber pressures, gravity removed, as in the paper\n",
                        contact_lines)


@pytest.mark.parametrize("lines,key,expected", [
    ("  force: estimated_frictoin\n", "contact.force", "estimated_friction"),
    ("  force: estimated_friction\n  dither: {amplitude: 0.5}\n", "contact.dither.amplitude", "at most 0.2"),
    ("  force: estimated_friction\n  dither: {amplitude: 0}\n", "contact.dither.amplitude", "positive"),
    ("  force: estimated_friction\n  dither: {period_samples: 7.5}\n", "contact.dither.period_samples", "whole number"),
    ("  force: estimated_friction\n  dither: {period_samples: 3}\n", "contact.dither.period_samples", "at least 4"),
    ("  force: estimated_friction\n  dither: {axis: rz}\n", "contact.dither.axis", "one of: x, y"),
    ("  force: estimated_friction\n  dither: {speed: -1}\n", "contact.dither.speed", "positive"),
    ("  force: estimated_friction\n  dither: {amplitud: 0.1}\n", "contact.dither", "amplitude"),
])
def test_bad_dither_values_name_the_key(lines, key, expected):
    with pytest.raises(SpecError) as info:
        parse_spec(_spec_with(lines), "rig.yaml")
    msg = str(info.value)
    assert info.value.exit_code == 2 and key in msg and expected in msg and "rig.yaml" in msg


def test_estimated_friction_needs_a_linear_axis():
    """The dither moves the tool along a linear task axis: with only rotational ones the spec is
    refused at contact.force (it was a ValueError in code generation, exit 1)."""
    text = _spec_with("  force: estimated_friction\n")
    text = text.replace("  axes: [x, y]  ", "  axes: [rz]  ")
    text = text.replace("  D_d: [1.0e5, 2.2e3]", "  D_d: [2.2e3]").replace("  K_d: [1.0e6, 1.1e4]", "  K_d: [1.1e4]")
    text = text.replace("  f_d: [0.0, 0.0]", "  f_d: [0.0]")
    with pytest.raises(SpecError) as info:
        parse_spec(text, "rig.yaml")
    msg = str(info.value)
    assert info.value.exit_code == 2 and "contact.force" in msg and "linear task axis" in msg and "rig.yaml" in msg


def test_the_spec_and_scenario_accept_estimated_friction(tmp_path):
    spec = parse_spec(_spec_with("  force: estimated_friction\n"), "rig.yaml")
    assert spec.contact.force == "estimated_friction" and spec.contact.dither.period_samples == 16
    from vdcgen.sim.scenario import load_scenario
    sc = load_scenario("impedance-2-estimated-friction")
    assert sc.force == "estimated_friction"
    bad = tmp_path / "bad.yaml"
    bad.write_text((SPECS / "scenarios" / "impedance-2-estimated-friction.yaml").read_text()
                   .replace("force: estimated_friction ", "force: estimated_fricton "))
    r = subprocess.run([sys.executable, "-m", "vdcgen.cli", "simulate", str(SPECS / "hydraulic_2dof.yaml"),
                        "--scenario", str(bad), "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "force" in r.stderr and "estimated_friction" in r.stderr and "bad.yaml" in r.stderr


def test_the_linear_model_holds_the_dither_off(rig):
    """analysis/loop.py keeps the dither's phase out of X, at its initial 0: sin 0 = 0 and the
    linearised loop has an equilibrium (docs/zwidth.md); its windows stay in X."""
    from vdcgen.analysis.loop import _parameters
    model = rig[0]
    lay = state_layout(model)
    held = set(_parameters(lay).tolist())
    assert set(range(lay.size)[lay["dither_phase"]]) <= held
    assert not set(range(lay.size)[lay["f_window"]]) & held
    assert initial_state(model)[lay["dither_phase"]][0] == 0.0
