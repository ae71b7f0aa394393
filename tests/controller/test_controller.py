"""The controller step against independent oracles."""
import numpy as np
import pinocchio as pin
import pytest

from .fault_state import without_rate_bounds
from vdcgen.model import Model
from vdcgen.spec import parse_spec
from vdcgen.controller.step import Controller, initial_state, state_layout, theta_bounds

from .variants import DELETE, variant


def _rig(**changes):
    return variant("hydraulic_2dof", changes)


@pytest.fixture(scope="module")
def ideal_rig():
    """θ̂ = θ, measured contact force, analytic d/dt V_r and an undamped inverse of J."""
    return _rig(**{"contact.force": "measured", "contact.force_filter": DELETE,
                   "control.derivative": "analytic", "control.jacobian_damping": 0.0})


def test_required_torques_equal_rnea_without_contact(ideal_rig):
    """With θ̂ = θ, V_r = V (χ_d = χ, χ̇_d = J q̇, χ̈_d = J q̈ + J̇ q̇) and Gf = Gf_d = 0, τ_r = RNEA(q, q̇, q̈)."""
    model = ideal_rig
    ctl = Controller(model)
    step = ctl.step_function_at()
    pm = model.to_pinocchio()
    data = pm.createData()
    fid = pm.getFrameId("G")
    x0 = initial_state(model)
    rng = np.random.default_rng(11)
    worst = 0.0
    for _ in range(100):
        q = rng.uniform([0.2, -2.2], [1.0, -1.0])
        dq, ddq = rng.normal(size=(2, 2)) * 0.5
        pin.forwardKinematics(pm, data, q, dq, ddq)
        pin.updateFramePlacements(pm, data)
        chi = data.oMf[fid].translation[:2]
        J = pin.computeFrameJacobian(pm, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:2]
        acc = pin.getFrameClassicalAcceleration(pm, data, fid, pin.LOCAL_WORLD_ALIGNED).linear[:2]
        out = step(x0, chi, J @ dq, acc, np.zeros(2), q, dq, np.full(2, 5e6), np.full(2, 5e6), np.zeros(2))
        tau_r = np.array(out[2]).ravel()
        ref = pin.rnea(pm, data, q, dq, ddq)
        worst = max(worst, np.max(np.abs(tau_r - ref)) / max(1.0, np.max(np.abs(ref))))
    assert worst <= 1e-9, worst


def test_impedance_law_and_damped_inverse(ideal_rig):
    """χ̇_r follows (P-31) with Table I gains; J q̇_r = χ̇_r for the square, undamped case."""
    model = ideal_rig
    step = Controller(model).step_function_at()
    rng = np.random.default_rng(12)
    q = np.array([0.6, -1.7])
    p, _ = model.forward_kinematics("G", q)
    J = model.jacobian("G", q)[:2]
    chi_d, dchi_d, f = p[:2] + rng.normal(size=2) * 0.01, rng.normal(size=2) * 0.1, rng.normal(size=2) * 100
    dq = rng.normal(size=2) * 0.1
    out = step(initial_state(model), chi_d, dchi_d, np.zeros(2), np.zeros(2), q, dq,
               np.full(2, 5e6), np.full(2, 5e6), f)
    dchi_r = np.array(out[4]).ravel()
    Lf, Lx = np.diag([1e-5, 1 / 2.2e3]), np.diag([10.0, 5.0])
    expected = dchi_d + Lx @ (chi_d - p[:2]) + Lf @ (np.zeros(2) - f)
    assert np.allclose(dchi_r, expected, rtol=1e-12, atol=1e-14)
    assert np.allclose(J @ np.array(out[3]).ravel(), dchi_r, rtol=1e-10, atol=1e-14)
    p_G = float(Controller(model).diagnostics_function_at()(initial_state(model), chi_d, dchi_d, np.zeros(2),
                                                             np.zeros(2), q, dq, np.full(2, 5e6), np.full(2, 5e6), f)[0])
    assert np.isclose(p_G, (dchi_r - J @ dq) @ (np.zeros(2) - f), rtol=1e-10)   # Definition 5 at {G}


def test_projection_keeps_theta_inside_bounds():
    """Run the emitted step with adversarial inputs: θ̂ never leaves [θ_lo, θ_hi]. (The samples are
    unrelated from one step to the next: the screening's rate bounds are lifted, or it would hold them;
    many are faults, after which the adaptation waits one sample with no recovery ramp.)"""
    model = _rig(**{"control.default.rho": 10.0, "control.supervision": {"recovery_time": 0.0}})
    step = Controller(model).step_function_at(without_rate_bounds(model))
    lay = state_layout(model)
    x = initial_state(model)
    rng = np.random.default_rng(13)
    for _ in range(300):
        q = rng.uniform([0.0, -2.5], [1.3, -0.6])
        out = step(x, rng.normal(size=2) + [2, -0.5], rng.normal(size=2), rng.normal(size=2), rng.normal(size=2) * 1e3,
                   q, rng.normal(size=2), rng.uniform(1e6, 19e6, 2), rng.uniform(1e6, 19e6, 2), rng.normal(size=2) * 1e4)
        x = np.array(out[0]).ravel()
        for o in model.objects:
            lo, hi = theta_bounds(model, o)
            th = x[lay.theta[o.name]]
            assert np.all(th >= lo - 1e-12) and np.all(th <= hi + 1e-12)
    moved = any(not np.allclose(x[lay.theta[o.name]], o.theta) for o in model.objects)
    assert moved, "adaptation never moved θ̂; the test would prove nothing"


def test_force_filter_is_a_first_order_low_pass():
    """With force_filter = f_c, the force fed into (P-31) moves (1 − e^(−2π f_c Ts)) of the way per step."""
    model = _rig(**{"contact.force": "measured", "contact.force_filter": 10.0})
    step = Controller(model).step_function_at()
    lay = state_layout(model)
    x = initial_state(model)
    beta = np.exp(-2 * np.pi * model.spec.contact.force_filter.cutoff * model.spec.sample_time)
    f = np.array([300.0, -2000.0])
    used = f.copy()                     # the first step starts the filter at the measured force
    for _ in range(5):
        out = step(x, [2.0, -0.5], np.zeros(2), np.zeros(2), np.zeros(2), [0.6, -1.7], np.zeros(2),
                   np.full(2, 5e6), np.full(2, 5e6), f)
        assert np.allclose(np.array(out[5]).ravel(), used, rtol=1e-12)
        x = np.array(out[0]).ravel()
        assert np.allclose(x[lay["f_filt"]], used, rtol=1e-12)
        f = f + 100.0
        used = beta * used + (1 - beta) * f


def test_valve_commands_saturated_and_finite():
    model = _rig()
    step = Controller(model).step_function_at()
    rng = np.random.default_rng(14)
    for _ in range(200):
        pa, pb = rng.uniform(0, 25e6, 2), rng.uniform(0, 25e6, 2)   # includes pressures beyond supply
        out = step(initial_state(model), rng.normal(size=2), rng.normal(size=2), rng.normal(size=2), np.zeros(2),
                   rng.uniform([0.0, -2.5], [1.3, -0.6]), rng.normal(size=2), pa, pb, np.zeros(2))
        u = np.array(out[1]).ravel()
        assert np.all(np.isfinite(u)) and np.all(np.abs(u) <= 1.0)


def test_redundant_crane_required_joint_velocity():
    """3 joints, 2 task axes: J q̇_r = χ̇_r exactly (λ = 0), and the rest is the projected posture term."""
    model = variant("crane_3dof", {"control.jacobian_damping": 0.0})
    step = Controller(model).step_function_at()
    r = model.spec.control.redundancy
    Winv = np.diag(1.0 / np.array(r.weights))
    rng = np.random.default_rng(15)
    for _ in range(50):
        q = rng.uniform([0.2, -2.2, 0.05], [1.1, -0.9, 0.9])
        J = model.jacobian("G", q)[:2]
        dq = 0.1 * rng.normal(size=3)
        out = step(initial_state(model), rng.normal(size=2) * 0.01 + model.forward_kinematics("G", q)[0][:2],
                   rng.normal(size=2) * 0.1, np.zeros(2), np.zeros(2), q, dq,
                   np.full(3, 5e6), np.full(3, 3e6), rng.normal(size=3)[:2] * 100)
        dchi_r, dq_r = np.array(out[4]).ravel(), np.array(out[3]).ravel()
        assert np.allclose(J @ dq_r, dchi_r, rtol=1e-9, atol=1e-12)
        J_pinv = Winv @ J.T @ np.linalg.inv(J @ Winv @ J.T)
        null = (np.eye(3) - J_pinv @ J) @ (r.null_space_gain * Winv @ (np.array(r.posture) - q))
        assert np.allclose(dq_r, J_pinv @ dchi_r + null, rtol=1e-9, atol=1e-12)


def test_piston_sensors_give_the_same_step_as_joint_angles():
    """joint_sensors: pistons — feeding x(θ) and ẋ = J_x θ̇ (vdcgen.plant's geometry) reproduces the step."""
    from vdcgen.dynamics.cylinder import Linkage, lever, piston_position
    angles = _rig()
    pistons = _rig(**{"control.joint_sensors": "pistons"})
    f_a, f_p = Controller(angles).step_function_at(), Controller(pistons).step_function_at()
    links = [Linkage.from_geometry(j.actuator.geometry) for j in angles.joints]
    rng = np.random.default_rng(16)
    for _ in range(50):
        q = rng.uniform([j.lower for j in angles.joints], [j.upper for j in angles.joints])
        dq = 0.2 * rng.normal(size=2)
        x = np.array([float(piston_position(k, q[i])) for i, k in enumerate(links)])
        dx = np.array([float(lever(k, q[i])) for i, k in enumerate(links)]) * dq
        common = (initial_state(angles), [2.0, -0.6], np.zeros(2), np.zeros(2), np.zeros(2))
        tail = (np.full(2, 8e6), np.full(2, 3e6), np.zeros(2))
        out_a, out_p = f_a(*common, q, dq, *tail), f_p(*common, x, dx, *tail)
        # the held q, q̇ are the readings as given (angles, piston positions and rates): the rest is the same
        lay = state_layout(angles)
        na, np_ = np.array(out_a[0]).ravel(), np.array(out_p[0]).ravel()
        for block, a_in, p_in in (("held.q", q, x), ("held.dq", dq, dx)):
            assert np.allclose(na[lay[block]], a_in) and np.allclose(np_[lay[block]], p_in)
            na[lay[block]] = np_[lay[block]] = 0.0
        assert np.allclose(na, np_, rtol=1e-9, atol=1e-9)
        for a, b in zip(out_a[1:], out_p[1:]):
            assert np.allclose(np.array(a), np.array(b), rtol=1e-9, atol=1e-9)


def test_first_step_is_bumpless():
    """From initial_state, the first step starts ḟ_pr and q̈_r at rest: no valve slam at a static pose."""
    model = _rig()
    step = Controller(model).step_function_at()
    lay = state_layout(model)
    q = np.array([0.626, -1.742])
    p, _ = model.forward_kinematics("G", q)
    tau_g = model.inverse_dynamics(q, np.zeros(2), np.zeros(2))
    pa, pb = np.empty(2), np.full(2, 2e6)
    for k, j in enumerate(model.joints):
        h = j.actuator.hydraulics
        from vdcgen.dynamics.cylinder import Linkage, lever
        pa[k] = (tau_g[j.index] / float(lever(Linkage.from_geometry(j.actuator.geometry), q[j.index]))
                 + h.Ab * pb[k]) / h.Aa
    x = initial_state(model)
    assert x[lay["started"]][0] == 0.0
    out = step(x, p[:2], np.zeros(2), np.zeros(2), np.zeros(2), q, np.zeros(2), pa, pb, np.zeros(2))
    nxt = np.array(out[0]).ravel()
    assert nxt[lay["started"]][0] == 1.0
    for j, _ in lay.actuated:
        assert nxt[lay[f"{j}.df_pr_filtered"]][0] == 0.0       # filtered ḟ_pr starts at 0
    assert np.all(nxt[lay["ddq_r_filt"]] == 0.0)
    assert np.max(np.abs(np.array(out[1]))) < 0.05, np.array(out[1])   # the valves stay nearly closed


def test_ramp_force_filter_meets_its_definition():
    """(E-30) as emitted: against scipy's exact ZOH discretisation of H(s) (an independent route),
    unit gain to a constant force, and a ramp followed without a lag beyond the hold's."""
    from scipy.signal import cont2discrete, dlsim
    model = _rig(**{"contact.force": "measured", "contact.force_filter": {"cutoff": 2.0, "type": "ramp",
                                                                            "damping": 0.5}})
    step = Controller(model).step_function_at()
    Ts, w, z = model.spec.sample_time, 2 * np.pi * 2.0, 0.5
    num, den = [2 * z * w, w * w], [1.0, 2 * z * w, w * w]
    (nd, dd, _) = cont2discrete((num, den), Ts, method="zoh")
    n_steps = 900
    f_y = np.concatenate([np.zeros(20), np.linspace(0, -3000, 200), np.full(680, -3000.0)])
    q = np.array([0.626, -1.742])
    p, _ = model.forward_kinematics("G", q)
    x = initial_state(model)
    used = []
    for k in range(n_steps):
        out = step(x, p[:2], np.zeros(2), np.zeros(2), np.zeros(2), q, np.zeros(2),
                   np.full(2, 8e6), np.full(2, 4e6), np.array([0.0, f_y[k]]))
        x = np.array(out[0]).ravel()
        used.append(float(np.array(out[5]).ravel()[1]))
    _, ref = dlsim((nd.ravel(), dd, Ts), f_y)
    # the step updates the filter with this sample's force: its output is scipy's one sample ahead
    assert np.max(np.abs(np.array(used)[:-1] - ref.ravel()[1:])) < 1e-6 * 3000
    assert abs(used[-1] - (-3000.0)) < 1e-2                          # unit gain to a constant
    ramp_rate = 3000 / (200 * Ts)
    lag = (np.array(used[100:215]) - f_y[100:215]) / ramp_rate       # in the ramp, after the transient
    assert np.all(np.abs(lag[-5:]) < Ts)                             # within one hold period at the end,
    assert 1 / w > 25 * Ts                                           # where a first-order low-pass lags 1/ω
