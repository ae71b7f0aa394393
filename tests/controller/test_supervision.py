"""The step's supervision (docs/equations.md (E-40)-(E-46), docs/c-api.md): glitches held at the
last good value, persistent ones faulted with their bit, bumpless recovery, the slew limit, the
blending of retuned gains, and the plausibility bounds against Pinocchio.

The oracle for a held glitch is the step itself fed the previous sample again: holding means
exactly that, so the two runs must agree to the last bit."""
import math

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from vdcgen.controller import fault, plausibility
from vdcgen.controller.params import CHECK, check_function, default_params, param_layout
from vdcgen.controller.step import STATUS, Controller, initial_state, state_layout
from vdcgen.dynamics.cylinder import Linkage, lever

from .fault_state import kept_state
from .variants import variant

Q0 = np.array([0.626, -1.742])


def _holding_pressures(model, q, pb=2e6):
    tau_g = model.inverse_dynamics(q, np.zeros(2), np.zeros(2))
    pa = np.empty(2)
    for k, j in enumerate(model.joints):
        h = j.actuator.hydraulics
        pa[k] = (tau_g[j.index] / float(lever(Linkage.from_geometry(j.actuator.geometry), q[j.index])) + h.Ab * pb) / h.Aa
    return pa, np.full(2, pb)


class Rig:
    """The rig's step (CasADi) at a static pose in free space, with a named sample per input."""

    def __init__(self, force: str):
        self.model = variant("hydraulic_2dof", {"contact.force": force})
        self.ctrl = Controller(self.model)
        self.f = self.ctrl.step_function()
        self.lay, self.pl = state_layout(self.model), param_layout(self.model)
        self.P = default_params(self.model)
        p, _ = self.model.forward_kinematics("G", Q0)
        pa, pb = _holding_pressures(self.model, Q0)
        self.sample = {"chi_d": p[:2], "dchi_d": np.zeros(2), "ddchi_d": np.zeros(2), "f_d": np.zeros(2),
                       "q": Q0.copy(), "dq": np.zeros(2), "pa": pa, "pb": pb, "f_contact": np.zeros(2)}

    def step(self, x, P=None, **changes):
        s = {**self.sample, **changes}
        out = self.f(state=x, params=self.P if P is None else P, **s)
        return {k: np.array(v).ravel() for k, v in out.items()}

    def running(self, n=40):
        """The state after n plausible samples (a running controller), and the last outputs."""
        x = initial_state(self.model)
        for _ in range(n):
            out = self.step(x)
            assert out["fault"][0] == 0
            x = out["state_next"]
        return x, out


@pytest.fixture(scope="module")
def measured():
    return Rig("measured")


@pytest.fixture(scope="module")
def estimated():
    return Rig("estimated")


def _glitches(rig):
    p_max = rig.model.joints[0].actuator.hydraulics.p_max
    q = rig.sample["q"]
    return {"f_contact[1] = -1e6 N": ("f_contact", np.array([0.0, -1e6])),
            "f_contact[1] = -2e4 N": ("f_contact", np.array([0.0, -2e4])),
            "dq[0] = 9.9 rad/s": ("dq", np.array([9.9, 0.0])),
            "q[0] + 0.02 rad": ("q", q + [0.02, 0.0]),
            "pa[0] = 1.99 p_max": ("pa", rig.sample["pa"] * [0.0, 1.0] + [1.99 * p_max, 0.0]),
            "pb[1] NaN": ("pb", rig.sample["pb"] * [1.0, np.nan]),
            "q[1] +Inf": ("q", q + [0.0, np.inf])}


@pytest.mark.parametrize("force", ["measured", "estimated"])
def test_one_glitch_is_held_exactly(force, measured, estimated):
    """One bad sample of any sensor: fault 0, its held bit, and outputs equal, bit for bit, to
    feeding the last good sample again; the sample after is the fault-free one's."""
    rig = measured if force == "measured" else estimated
    x, _ = rig.running()
    for what, (port, value) in _glitches(rig).items():
        glitch = rig.step(x, **{port: value})
        again = rig.step(x)          # the previous sample repeated: what holding means
        assert glitch["fault"][0] == 0, what
        assert int(glitch["status"][0]) & STATUS[f"{port}_held"], what
        for k in ("u", "tau_r", "dq_r", "f_contact_used", "state_next"):
            if k == "state_next":     # the age of the held entry differs, nothing else
                age = rig.lay[f"age.{port}"]
                a, b = glitch[k].copy(), again[k].copy()
                assert np.all(a[age] >= b[age]) and np.any(a[age] == 1)
                a[age] = b[age] = 0
                np.testing.assert_array_equal(a, b, err_msg=what)
            else:
                np.testing.assert_array_equal(glitch[k], again[k], err_msg=what)
        after = rig.step(glitch["state_next"])
        fault_free = rig.step(again["state_next"])
        assert after["fault"][0] == 0 and not int(after["status"][0]) & 31, what
        np.testing.assert_allclose(after["u"], fault_free["u"], rtol=0, atol=1e-9, err_msg=what)


def test_persistent_bad_samples_fault_with_their_bit(measured):
    """More than hold_samples bad samples in a row fault, with the bit of what is wrong, and
    command exactly 0; hold_samples of them do not."""
    rig = measured
    N = int(rig.P[rig.pl["hold_samples"]][0])
    assert N >= 1
    q = rig.sample["q"]
    cases = {"SENSOR_NONFINITE": ("pa", np.array([np.nan, 1e6])),
             "SENSOR_RANGE": ("f_contact", np.array([0.0, -1e6])),
             "PRESSURE_RANGE": ("pb", np.array([3 * rig.model.joints[0].actuator.hydraulics.p_max, 2e6])),
             "SENSOR_RATE": ("q", q + [0.0, 0.2])}
    for bit, (port, value) in cases.items():
        x, _ = rig.running()
        for k in range(N + 1):
            out = rig.step(x, **{port: value})
            x = out["state_next"]
            if k < N:
                assert out["fault"][0] == 0, (bit, k)
        assert int(out["fault"][0]) & fault.BIT[bit], (bit, int(out["fault"][0]))
        assert np.all(out["u"] == 0.0)


def test_a_rate_bound_widens_with_the_gap(measured):
    """After a dropout of k samples the next sample may lie k times further from the held one: a
    joint that moved during a gap is accepted when it returns."""
    rig = measured
    x, _ = rig.running()
    rate = rig.ctrl.joint_rate_bound(ca.DM(Q0), ca.DM(rig.P))
    step = 0.8 * float(rate[1]) * rig.model.spec.sample_time      # within one sample's bound
    for _ in range(2):
        x = rig.step(x, q=Q0 + [0.0, np.nan])["state_next"]         # two samples held
    back = rig.step(x, q=Q0 + [0.0, 2.5 * step])                   # 2.5 samples' worth after a 3-sample gap
    assert back["fault"][0] == 0 and not int(back["status"][0]) & STATUS["q_held"]
    x, _ = rig.running()
    jump = rig.step(x, q=Q0 + [0.0, 2.5 * step])                   # the same jump without a gap: held
    assert int(jump["status"][0]) & STATUS["q_held"]


def test_recovery_is_bumpless_and_keeps_theta(measured):
    """After a fault: the kept state re-initialises what bridges time (docs/c-api.md), the command
    ramps in from 0 over recovery_time, and θ̂ waits for the ramp's end."""
    rig = measured
    Ts, T_r = rig.model.spec.sample_time, float(rig.P[rig.pl["recovery_time"]][0])
    x, before = rig.running()
    bad = rig.step(x, chi_d=rig.sample["chi_d"] + [5.0, 0.0])        # a reference 5 m away: REFERENCE_RANGE
    assert int(bad["fault"][0]) & fault.BIT["REFERENCE_RANGE"] and np.all(bad["u"] == 0)
    s = rig.sample
    np.testing.assert_array_equal(bad["state_next"], kept_state(rig.model, x, {k: s[k] for k in
                                                                               ("q", "dq", "pa", "pb", "f_contact")}))
    x = bad["state_next"]
    theta = x[rig.lay.clamped()]
    law = np.abs(before["u"]).max()
    assert law > 1e-4, "a command of 0 would make the ramp trivially bumpless"
    for k in range(1, int(math.ceil(T_r / Ts)) + 3):
        out = rig.step(x)
        assert out["fault"][0] == 0
        level = min(1.0, (k - 1) * Ts / T_r)
        assert np.all(np.abs(out["u"]) <= level * 1.0 + 1e-15)          # λ u_law, |u_law| ≤ 1
        if level < 1:
            assert int(out["status"][0]) & STATUS["recovering"]
            np.testing.assert_array_equal(out["state_next"][rig.lay.clamped()], theta)
        x = out["state_next"]
    assert not int(out["status"][0]) & STATUS["recovering"]
    np.testing.assert_allclose(out["u"], rig.step(rig.running()[0])["u"], atol=1e-3)


def test_slew_limit_bounds_every_change(measured):
    """|u_k − u_k−1| ≤ slew Ts at every sample, with the status bit when it acts."""
    rig = measured
    P = rig.P.copy()
    P[rig.pl["lift.slew"]] = P[rig.pl["tilt.slew"]] = 5.0       # 0.015 per sample at Ts = 3 ms
    x = initial_state(rig.model)
    u_prev, limited = np.zeros(2), False
    for k in range(60):
        out = rig.step(x, P, chi_d=rig.sample["chi_d"] + ([0.0, 0.05] if k > 20 else 0.0))
        assert out["fault"][0] == 0
        assert np.all(np.abs(out["u"] - u_prev) <= 5.0 * rig.model.spec.sample_time + 1e-15)
        limited |= bool(int(out["status"][0]) & STATUS["slew_limited"])
        u_prev, x = out["u"], out["state_next"]
    assert limited


def test_a_retune_is_blended(measured):
    """K_d,y ×2 at run time (inside the rig's retune box): the gains in use follow two first-order
    lags of time constant blend_time / 2 (E-46), never a step; the blending bit is set while they
    differ by more than 1e-9."""
    rig = measured
    Ts, T_b = rig.model.spec.sample_time, 0.05
    x, _ = rig.running()
    P = rig.P.copy()
    P[rig.pl["K_d"].start + 1] *= 2.0
    P[rig.pl["blend_time"]] = T_b
    used = rig.lay["params_used"]
    from vdcgen.controller.params import gain_indices
    k_d = [gain_indices(rig.pl).index(rig.pl["K_d"].start + 1)]
    old = x[used][k_d]
    beta = 2 * Ts / T_b
    u_before = rig.step(x, chi_d=rig.sample["chi_d"] + [0.0, 0.01])["u"]
    lag1 = lag2 = 0.0
    for k in range(1, int(25 * T_b / Ts)):
        out = rig.step(x, P, chi_d=rig.sample["chi_d"] + [0.0, 0.01])
        now = out["state_next"][used][k_d]
        lag1 += beta * (1.0 - lag1)           # the two lags in series, of a unit change from rest
        lag2 += beta * (lag1 - lag2)
        np.testing.assert_allclose(now, old * (1 + lag2), rtol=1e-9)
        if k == 1:
            assert int(out["status"][0]) & STATUS["blending"]
            assert np.max(np.abs(out["u"] - u_before)) < 0.05
        x = out["state_next"]
    assert not int(out["status"][0]) & STATUS["blending"]


def test_params_check_refuses_bad_supervision(measured):
    rig = measured
    check = check_function(rig.model)
    cases = [("plausible.q_lo", 0, 1e3), ("plausible.rate", 1, 0.0), ("plausible.p_rate", 0, -1.0),
             ("plausible.f_max", 1, 0.0), ("plausible.f_stiffness", 0, -5.0), ("hold_samples", 0, -1.0),
             ("lift.slew", 0, 0.0), ("recovery_time", 0, -0.1), ("blend_time", 0, -1.0), ("plausible.p_lo", 1, 1e9)]
    x, _ = rig.running()
    for block, k, value in cases:
        P = rig.P.copy()
        P[rig.pl[block].start + k] = value
        assert int(np.array(check(P)).ravel()[0]) & CHECK["SUPERVISION"][0], block
        out = rig.step(x, P)
        assert int(out["fault"][0]) & fault.BIT["PARAMS_INVALID"] and np.all(out["u"] == 0), block


def test_force_bound_against_pinocchio(models):
    """f_max of (E-43) recomputed at its poses with Pinocchio's Jacobian and gravity."""
    for name in ("hydraulic_2dof", "serial_6dof"):
        model = models[name]
        pm = model.to_pinocchio()
        data = pm.createData()
        fid = pm.getFrameId(model.spec.contact.frame)
        rows = ["x", "y", "z", "rx", "ry", "rz"]
        rows = [rows.index(a) for a in model.spec.contact.axes]
        Q = plausibility._poses(model)
        tau_max = plausibility.effort_bounds(model, Q)
        best = np.zeros(len(rows))
        for q, t in zip(Q, tau_max):
            J = pin.computeFrameJacobian(pm, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[rows]
            g = np.abs(pin.computeGeneralizedGravity(pm, data, q))
            for i in range(len(rows)):
                a = np.abs(J[i])
                ok = (a >= plausibility.LEVER_SHARE * a.max()) & (a > 0)
                best[i] = max(best[i], np.min((t + g)[ok] / a[ok]))
        np.testing.assert_allclose(plausibility.sensor_bounds(model).f_max, plausibility.SAFETY * best, rtol=1e-9)


def test_piston_rate_bound_is_the_orifice_at_the_relief():
    """(E-41) against the valve of the plant (vdcgen.plant.valve, (E-13), (E-14)): fully open, the
    outflow chamber at the relief pressure draining to return, in either direction; the faster
    of the two piston speeds."""
    from vdcgen.plant.valve import ValveParams, flows
    model = variant("hydraulic_2dof", {})
    h = model.joints[0].actuator.hydraulics
    v = ValveParams.from_spec(h.valve)
    _, qb = flows(v, 1.0, 0.0, h.p_max, h.p_supply, h.p_return)       # extending: B drains at the relief
    qa, _ = flows(v, -1.0, h.p_max, 0.0, h.p_supply, h.p_return)      # retracting: A drains
    fastest = max(abs(float(qb)) / h.Ab, abs(float(qa)) / h.Aa)
    assert plausibility.piston_rate_bound(h) == pytest.approx(plausibility.SAFETY * fastest, rel=1e-12)


def test_a_corrupted_but_finite_state_cannot_drive_the_command(measured):
    """u_prev, the recovery level and the gains in use are state: a finite but absurd value of each
    is clamped (|u| ≤ 1 for a valve, λ in [0, 1], the gains inside the verified retune box), so the
    command stays in range and the law keeps its verified gains."""
    rig = measured
    x, out = rig.running()
    cases = {"u_prev": 1e100, "recovery": -1e20}
    used = rig.lay["params_used"]
    from vdcgen.controller.params import gain_indices
    k = gain_indices(rig.pl).index(rig.pl["lift.k_x"].start)
    for block, value in cases.items():
        xb = x.copy()
        xb[rig.lay[block]] = value
        for _ in range(5):
            o = rig.step(xb)
            assert o["fault"][0] == 0 and np.all(np.abs(o["u"]) <= 1.0), (block, o["u"])
            xb = o["state_next"]
        assert np.all(np.isfinite(xb)) and 0.0 <= xb[rig.lay["recovery"]][0] <= 1.0
    xb = x.copy()
    xb[used.start + k] = xb[rig.lay["params_lag"].start + k] = -1.0        # a negative k_x in use
    good = rig.step(x)
    bad = rig.step(xb)
    box = rig.pl.box
    lo = box.lo[list(box.index).index(rig.pl["lift.k_x"].start)]
    assert bad["state_next"][used.start + k] >= lo > 0
    np.testing.assert_allclose(bad["u"], good["u"], atol=0.05)
