"""The VDC model against Pinocchio: bodyRegressor, RNEA, frames and Jacobians."""
import numpy as np
import pinocchio as pin
import pytest

import vdcgen

from ..conftest import REFERENCE_SPECS, SPECS

N_STATES = 200


def _rel(a, b):
    return np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(1.0, np.max(np.abs(b)))


def _pin_params(theta):
    """13 VDC parameters → Pinocchio's 10 (m, mc, Io_xx, Io_xy, Io_yy, Io_xz, Io_yz, Io_zz)."""
    t = theta
    return np.array([t[0], t[1], t[2], t[3],
                     t[10] + t[5] + t[6], -t[7], t[11] + t[4] + t[6], -t[8], -t[9], t[12] + t[4] + t[5]])


@pytest.mark.parametrize("spec_path", REFERENCE_SPECS, ids=lambda p: p.stem)
def test_regressor_matches_body_regressor(spec_path):
    model = vdcgen.load(spec_path)
    rng = np.random.default_rng(1)
    worst = 0.0
    for obj in model.objects:
        th = obj.theta
        for _ in range(N_STATES):
            V, dV, g = rng.normal(size=6), rng.normal(size=6), rng.normal(size=3) * 9.81
            Y = obj.regressor(V[3:], V, dV, g)          # V_r = V
            a = dV - np.concatenate([g, np.zeros(3)])   # gravity enters as an acceleration offset
            Yp = pin.bodyRegressor(pin.Motion(V), pin.Motion(a))
            worst = max(worst, _rel(Y @ th, Yp @ _pin_params(th)))
    assert worst <= 1e-10, worst


@pytest.mark.parametrize("spec_path", REFERENCE_SPECS, ids=lambda p: p.stem)
def test_inverse_dynamics_matches_rnea(spec_path):
    model = vdcgen.load(spec_path)
    pm = model.to_pinocchio()
    data = pm.createData()
    rng = np.random.default_rng(2)
    worst = 0.0
    for _ in range(N_STATES):
        q, dq, ddq = rng.uniform(-2, 2, size=(3, model.n_dof))
        worst = max(worst, _rel(model.inverse_dynamics(q, dq, ddq), pin.rnea(pm, data, q, dq, ddq)))
    assert worst <= 1e-9, worst


def _hand_built_rig():
    """The reference rig typed from reference-rig.md, independent of vdcgen's exporter."""
    m = pin.Model()
    m.gravity = pin.Motion(np.array([0, -9.81, 0]), np.zeros(3))
    j1 = m.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "lift")
    m.appendBodyToJoint(j1, pin.Inertia(80.0, np.array([0.80, 0.05, 0]), np.diag([0.6, 17.1, 17.1])),
                        pin.SE3.Identity())
    j2 = m.addJoint(j1, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([1.60, 0, 0])), "tilt")
    tilt = pin.Inertia(35.0, np.array([0.80, 0, 0]), np.diag([0.3, 7.5, 7.5]))
    payload = pin.Inertia(475.0, np.array([1.60, 0, 0]), np.diag([7.1, 7.1, 7.1]))
    m.appendBodyToJoint(j2, tilt + payload, pin.SE3.Identity())
    return m


def test_rig_against_hand_built_pinocchio():
    model = vdcgen.load(SPECS / "hydraulic_2dof.yaml")
    pm = _hand_built_rig()
    data = pm.createData()
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(N_STATES):
        q, dq, ddq = rng.uniform(-2, 2, size=(3, 2))
        worst = max(worst, _rel(model.inverse_dynamics(q, dq, ddq), pin.rnea(pm, data, q, dq, ddq)))
    assert worst <= 1e-9, worst
    # static torques at the pose: the boom holds 590 kg, so both joints carry load
    tau = model.inverse_dynamics([0.6, -1.7], [0, 0], [0, 0])
    assert _rel(tau, pin.rnea(pm, data, np.array([0.6, -1.7]), np.zeros(2), np.zeros(2))) <= 1e-12
    assert tau[0] > 5e3 and tau[1] > 1e3


@pytest.mark.parametrize("spec_path", REFERENCE_SPECS, ids=lambda p: p.stem)
def test_frame_kinematics_and_jacobian(spec_path):
    model = vdcgen.load(spec_path)
    frame = model.spec.contact.frame
    pm = model.to_pinocchio()
    data = pm.createData()
    fid = pm.getFrameId(frame)
    rng = np.random.default_rng(4)
    for _ in range(50):
        q = rng.uniform(-2, 2, size=model.n_dof)
        pin.forwardKinematics(pm, data, q)
        pin.updateFramePlacements(pm, data)
        p, R = model.forward_kinematics(frame, q)
        assert _rel(p, data.oMf[fid].translation) <= 1e-12
        assert _rel(R, data.oMf[fid].rotation) <= 1e-12
        Jp = pin.computeFrameJacobian(pm, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        assert _rel(model.jacobian(frame, q), Jp) <= 1e-12


def test_vcp_transform_against_pinocchio_placements():
    """(P-1), (P-2): BV = Uᵀ AV and AF = U BF equal Pinocchio's liMi.actInv(motion) and liMi.act(force)."""
    model = vdcgen.load(SPECS / "serial_6dof.yaml")
    pm = model.to_pinocchio()
    data = pm.createData()
    rng = np.random.default_rng(5)
    for _ in range(20):
        q = rng.uniform(-1, 1, size=model.n_dof)
        pin.forwardKinematics(pm, data, q)
        for j in model.joints:
            Umat = model.vcp_transform(f"B_{j.name}", q)
            X = data.liMi[pm.getJointId(j.name)]
            AV, BF = rng.normal(size=6), rng.normal(size=6)
            assert _rel(Umat.T @ AV, X.actInv(pin.Motion(AV)).vector) <= 1e-12
            assert _rel(Umat @ BF, X.act(pin.Force(BF)).vector) <= 1e-12


def _skew(a):
    return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


@pytest.mark.parametrize("spec_path", REFERENCE_SPECS, ids=lambda p: p.stem)
def test_regressor_against_numpy_transcription_with_required_velocity(spec_path):
    """V_r ≠ V: Y_A(ω, V_r, dV_r, g) θ_A = M dV_r + C(ω) V_r + G, with M, C, G typed here in numpy
    straight from equations.md §2 (this pins the split of C_A that ω × ω = 0 hides when V_r = V)."""
    model = vdcgen.load(spec_path)
    rng = np.random.default_rng(6)
    for obj in model.objects:
        m, r, I = obj.mass, obj.com, obj.inertia
        rx = _skew(r)
        M = np.block([[m * np.eye(3), -m * rx], [m * rx, I - m * rx @ rx]])
        for _ in range(100):
            w, Vr, dVr, g = rng.normal(size=3), rng.normal(size=6), rng.normal(size=6), rng.normal(size=3) * 9.81
            wx = _skew(w)
            C = np.block([[m * wx, -m * wx @ rx], [m * rx @ wx, wx @ I + I @ wx - m * rx @ wx @ rx]])
            G = -np.concatenate([m * g, m * rx @ g])
            assert _rel(obj.regressor(w, Vr, dVr, g) @ obj.theta, M @ dVr + C @ Vr + G) <= 1e-12


@pytest.mark.parametrize("spec_path", REFERENCE_SPECS, ids=lambda p: p.stem)
def test_required_recursion_meets_C_plus_CT_equals_M_dot(spec_path):
    """The V_r ≠ V recursion is M(q) q̈_r + C(q, q̇) q̇_r + g(q). Its C (the exact Jacobian in q̇_r)
    meets Pinocchio's identity C + Cᵀ = Ṁ, with Ṁ a central difference of pin.crba along q̇;
    its M is pin.crba and its g is pin.computeGeneralizedGravity."""
    import casadi as ca
    model = vdcgen.load(spec_path)
    pm = model.to_pinocchio()
    data = pm.createData()
    f = model.recursion.required_torques()
    q_, dq_, dqr_, ddqr_ = (ca.MX.sym(k, model.n_dof) for k in ("q", "dq", "dq_r", "ddq_r"))
    tau = f(q_, dq_, dqr_, ddqr_)
    parts = ca.Function("parts", [q_, dq_, dqr_, ddqr_], [ca.jacobian(tau, dqr_), ca.jacobian(tau, ddqr_), tau])
    rng = np.random.default_rng(7)
    lo = np.array([j.lower if j.lower is not None else -np.pi for j in model.joints])
    hi = np.array([j.upper if j.upper is not None else np.pi for j in model.joints])

    def scale_of(A):
        return max(1.0, float(np.max(np.abs(A))))

    def crba(q):
        M = pin.crba(pm, data, q)
        return np.triu(M) + np.triu(M, 1).T

    worst = {"C + Ct - dM": 0.0, "M": 0.0, "g": 0.0}
    for _ in range(20):
        q, dq = rng.uniform(lo, hi), rng.normal(size=model.n_dof)
        zero = np.zeros(model.n_dof)
        C, M, g = (np.array(a) for a in parts(q, dq, zero, zero))
        C2, M2, _ = (np.array(a) for a in parts(q, dq, rng.normal(size=model.n_dof), rng.normal(size=model.n_dof)))
        assert np.allclose(C, C2, rtol=0, atol=1e-12 * scale_of(C)) and np.allclose(M, M2, rtol=0, atol=1e-12 * scale_of(M))
        h = 1e-6
        dM = (crba(q + h * dq) - crba(q - h * dq)) / (2 * h)
        scale = max(1.0, np.max(np.abs(crba(q))))
        worst["C + Ct - dM"] = max(worst["C + Ct - dM"], np.max(np.abs(C + C.T - dM)) / scale)
        worst["M"] = max(worst["M"], _rel(M, crba(q)))
        worst["g"] = max(worst["g"], _rel(g.ravel(), pin.computeGeneralizedGravity(pm, data, q)))
    assert worst["C + Ct - dM"] <= 1e-6 and worst["M"] <= 1e-12 and worst["g"] <= 1e-12, worst
