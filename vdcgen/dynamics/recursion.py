"""Recursions over the simple oriented graph, (E-7), (E-8), as small CasADi Functions.

Each moving joint contributes one forward function (velocities, (P-1) plus the joint term (E-1)) and one
backward function (forces, (P-2) and τ = zᵀF); each object contributes Y_A θ_A. The whole-machine
functions are MX compositions of these calls, so a generated function grows with one subsystem.

The expressions are written for the generated code: the constant placement is multiplied into the
joint rotation once (nine entries α + β sin q + γ cos q, most of them 0 or ±1 for an axis-aligned
joint), U and Uᵀ are applied as R and Rᵀ with one cross product rather than as 6 × 6 products,
d/dt Uᵀ is the cross product with the joint twist rather than a Jacobian, and inverse dynamics
(θ̂ = θ, V_r = V) uses the body's numeric M_A with gravity carried as an acceleration of the base.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from . import BASE
from . import rigid_body
from .spatial import U, joint_axis_twist, skew

_EPS = 1e-15          # |constant| below this is taken as an exact 0 (the products of a unit axis)


def _affine(terms) -> ca.SX:
    """Σ c·x over (c, x) with the zero terms left out and ±1 as no multiplication (x = None: 1)."""
    out = ca.SX(0)
    for c, x in terms:
        c = float(c)
        if abs(c) <= _EPS:
            continue
        if x is None:
            term = ca.SX(c)
        elif c == 1.0:
            term = x
        elif c == -1.0:
            term = -x
        else:
            term = c * x
        out = term if out.is_zero() else out + term
    return out


def joint_rotation(jt, q) -> ca.SX:
    """R(q) = R0 Rot(a, q) (Rodrigues) = R0 a aᵀ + sin q R0 a× − cos q R0 (a×)²: each entry
    α + β sin q + γ cos q with the constants multiplied out."""
    R0 = np.asarray(jt.origin.R, dtype=float)
    a = np.asarray(jt.axis, dtype=float)
    K = skew(a)
    A, B, C = R0 @ np.outer(a, a), R0 @ K, -(R0 @ K @ K)
    s, c = ca.sin(q), ca.cos(q)
    return ca.vertcat(*[ca.horzcat(*[_affine([(A[i, k], None), (B[i, k], s), (C[i, k], c)]) for k in range(3)])
                        for i in range(3)])


def joint_motion(jt, q):
    """Parent-object frame → child-object frame at joint position q: (R, p)."""
    R0, p0 = jt.origin.R, np.asarray(jt.origin.p, dtype=float)
    if jt.type == "revolute":
        return joint_rotation(jt, q), ca.DM(p0) * ca.SX.ones(1, 1)
    d = np.asarray(R0, dtype=float) @ np.asarray(jt.axis, dtype=float)
    return ca.DM(R0) * ca.SX.ones(1, 1), ca.vertcat(*[_affine([(p0[i], None), (d[i], q)]) for i in range(3)])


def _matvec(R, x):
    return ca.mtimes(R, x)


def transform_motion(R, p, V):
    """Uᵀ V of (P-1) for U = [[R, 0], [p× R, R]]: [Rᵀ (v + ω × p); Rᵀ ω]."""
    v, w = V[:3], V[3:]
    return ca.vertcat(_matvec(R.T, v + ca.cross(w, p)), _matvec(R.T, w))


def transform_force(R, p, F):
    """U F of (P-2): [R f; p × (R f) + R m]."""
    f = _matvec(R, F[:3])
    return ca.vertcat(f, ca.cross(p, f) + _matvec(R, F[3:]))


def motion_cross(V, W):
    """V × W of two twists [v; ω]: [ω_V × w + v_V × ω_W; ω_V × ω_W] (zero blocks left out)."""
    v, w = V[:3], V[3:]
    v2, w2 = W[:3], W[3:]
    lin = ca.cross(w, v2) if not v2.is_zero() else ca.SX.zeros(3)
    if not w2.is_zero():
        lin = lin + ca.cross(v, w2)
    ang = ca.cross(w, w2) if not w2.is_zero() else ca.SX.zeros(3)
    return ca.vertcat(lin, ang)


def force_cross(V, F):
    """V ×* F = [ω × f; ω × m + v × f] (the dual cross product)."""
    v, w = V[:3], V[3:]
    f, m = F[:3], F[3:]
    return ca.vertcat(ca.cross(w, f), ca.cross(w, m) + ca.cross(v, f))


def _twist(jt, rate):
    """z · rate with z of (E-1): only the axis' nonzero components."""
    z = joint_axis_twist(jt.type, jt.axis)
    return ca.vertcat(*[_affine([(z[i], rate)]) for i in range(6)])


def vcp_transform_function(jt) -> ca.Function:
    """PU_B(q) of the joint's driven VCP B, (P-1), (P-2)."""
    q = ca.SX.sym("q")
    R, p = joint_motion(jt, q)
    return ca.Function(f"U_{jt.name}", [q], [U(R, p)], ["q"], ["U"])


def joint_forward_function(jt) -> ca.Function:
    """BV_r = Uᵀ PV_r + z q̇_r ;  d/dt BV_r = Uᵀ dPV_r + (∂Uᵀ/∂q q̇) PV_r + z q̈_r ;  Bg = Rᵀ Pg.

    q̇ (measured) moves the frame; q̇_r, q̈_r are the required joint rates. With q̇_r = q̇ this is
    the ordinary velocity recursion. (∂Uᵀ/∂q q̇) x = (Uᵀ x) × (z q̇): the frame turns (or slides)
    with the joint twist z q̇ seen in the child frame.
    """
    PV, PdV, Pg = ca.SX.sym("PV_r", 6), ca.SX.sym("PdV_r", 6), ca.SX.sym("Pg", 3)
    q, dq, dq_r, ddq_r = ca.SX.sym("q"), ca.SX.sym("dq"), ca.SX.sym("dq_r"), ca.SX.sym("ddq_r")
    R, p = joint_motion(jt, q)
    UtV = transform_motion(R, p, PV)
    BV = UtV + _twist(jt, dq_r)
    BdV = transform_motion(R, p, PdV) + motion_cross(UtV, _twist(jt, dq)) + _twist(jt, ddq_r)
    Bg = _matvec(R.T, Pg)
    return ca.Function(f"{jt.name}_forward", [PV, PdV, Pg, q, dq, dq_r, ddq_r], [BV, BdV, Bg],
                       ["PV_r", "PdV_r", "Pg", "q", "dq", "dq_r", "ddq_r"], ["BV_r", "BdV_r", "Bg"])


def joint_backward_function(jt) -> ca.Function:
    """PF = PU_B BF, (P-2) and the summand of (P-18); τ = zᵀ BF (E-1)."""
    BF, q = ca.SX.sym("BF", 6), ca.SX.sym("q")
    R, p = joint_motion(jt, q)
    z = joint_axis_twist(jt.type, jt.axis)
    tau = _affine([(z[i], BF[i]) for i in range(6)])
    return ca.Function(f"{jt.name}_backward", [BF, q], [transform_force(R, p, BF), tau], ["BF", "q"], ["PF", "tau"])


def joint_gravity_function(jt) -> ca.Function:
    """Bg = Rᵀ Pg: gravity in the child object's frame."""
    Pg, q = ca.SX.sym("Pg", 3), ca.SX.sym("q")
    R, _ = joint_motion(jt, q)
    return ca.Function(f"{jt.name}_gravity", [Pg, q], [_matvec(R.T, Pg)], ["Pg", "q"], ["Bg"])


def spatial_inertia(theta) -> np.ndarray:
    """M_A of (E-2) from θ_A of (E-3): [[m 1, −(m r)×], [(m r)×, I_o]], I_o the inertia about the
    frame origin (I − m r× r×)."""
    t = np.asarray(theta, dtype=float)
    c = t[1:4]
    Io = np.array([[t[10] + t[5] + t[6], -t[7], -t[8]],
                   [-t[7], t[11] + t[4] + t[6], -t[9]],
                   [-t[8], -t[9], t[12] + t[4] + t[5]]])
    return np.block([[t[0] * np.eye(3), -skew(c)], [skew(c), Io]])


def body_force(M, V, dV):
    """M_A dV + V ×* (M_A V) for a numeric M_A: the Newton–Euler wrench, equal to Y_A θ_A of
    (P-23) with V_r = V and θ̂ = θ ((P-17): C_A(ω) V = V ×* M_A V), gravity carried inside dV."""
    M = ca.DM(np.where(np.abs(M) <= _EPS, 0.0, M))
    return ca.mtimes(M, dV) + force_cross(V, ca.mtimes(M, V))


def joint_inverse_dynamics_function(jt, M) -> ca.Function:
    """One joint of inverse dynamics: (PV, PdV, q, q̇, q̈) → (BV, BdV, F*) of the object it drives,
    the forward step (E-7) with V_r = V and the object's wrench by body_force."""
    PV, PdV = ca.SX.sym("PV", 6), ca.SX.sym("PdV", 6)
    q, dq, ddq = ca.SX.sym("q"), ca.SX.sym("dq"), ca.SX.sym("ddq")
    R, p = joint_motion(jt, q)
    UtV = transform_motion(R, p, PV)
    zq = _twist(jt, dq)
    BV = UtV + zq
    BdV = transform_motion(R, p, PdV) + motion_cross(UtV, zq) + _twist(jt, ddq)
    return ca.Function(f"{jt.name}_inverse_dynamics", [PV, PdV, q, dq, ddq], [BV, BdV, body_force(M, BV, BdV)],
                       ["PV", "PdV", "q", "dq", "ddq"], ["BV", "BdV", "Fstar"])


def gravity_regressor_function() -> ca.Function:
    """Y_A(0, 0, 0, g): the derived regressor at rest, so Y θ = G_A (P-17 with V = 0)."""
    g = ca.SX.sym("g", 3)
    z3, z6 = ca.SX.zeros(3), ca.SX.zeros(6)
    return ca.Function("gravity_regressor", [g], [rigid_body.regressor_function()(z3, z6, z6, g)], ["g"], ["Y"])


class Recursion:
    """The per-subsystem functions of one model, and their compositions."""

    def __init__(self, objects, joints, gravity):
        self.objects, self.joints = objects, joints
        self.gravity_vector = np.asarray(gravity, dtype=float)
        self.forward = {j.name: joint_forward_function(j) for j in joints}
        self.backward = {j.name: joint_backward_function(j) for j in joints}
        self.regressor = rigid_body.regressor_function()
        self.gravity = {j.name: joint_gravity_function(j) for j in joints}
        self.gravity_regressor = gravity_regressor_function()
        self.n = len(joints)
        self._joint_id = None

    def forward_pass(self, q, dq, dq_r, ddq_r):
        """Required velocities, their derivatives and gravity in every object frame (MX)."""
        V = {BASE: ca.MX.zeros(6)}
        dV = {BASE: ca.MX.zeros(6)}
        g = {BASE: ca.MX(ca.DM(self.gravity_vector))}
        for j in self.joints:
            BV, BdV, Bg = self.forward[j.name](V[j.parent], dV[j.parent], g[j.parent],
                                               q[j.index], dq[j.index], dq_r[j.index], ddq_r[j.index])
            V[j.child], dV[j.child], g[j.child] = BV, BdV, Bg
        return V, dV, g

    def backward_pass(self, q, Fstar, F_external=None):
        """AF_r = AF*_r + Σ_children AU_B BF_r (P-18), (P-26); τ_r = zᵀ BF_r (E-8). Returns (F per object, τ)."""
        F = {o.name: Fstar[o.name] for o in self.objects}
        if F_external:
            for name, f in F_external.items():
                F[name] = F[name] + f
        tau = [None] * self.n
        for j in reversed(self.joints):
            PF, t = self.backward[j.name](F[j.child], q[j.index])
            tau[j.index] = t
            if j.parent != BASE:
                F[j.parent] = F[j.parent] + PF
        return F, ca.vertcat(*tau)

    def gravity_torques(self, q):
        """τ_g(q): the backward recursion (P-18) of G_A alone, with gravity carried outwards (MX).
        G_A = Y_A(0, 0, 0, g) θ_A = −M_A [g; 0] (P-17)."""
        g = {BASE: ca.MX(ca.DM(self.gravity_vector))}
        for j in self.joints:
            g[j.child] = self.gravity[j.name](g[j.parent], q[j.index])
        Fstar = {o.name: -ca.mtimes(ca.DM(spatial_inertia(o.theta)[:, :3]), g[o.name]) for o in self.objects}
        return self.backward_pass(q, Fstar)[1]

    def required_torques(self) -> ca.Function:
        """τ(q, q̇, q̇_r, q̈_r): the recursion with V_r ≠ V and θ̂ = θ, i.e. Σ Y_A θ_A (P-23) carried
        to the joints (P-18), (E-8). Linear in (q̇_r, q̈_r): M(q) q̈_r + C(q, q̇) q̇_r + g(q)."""
        q, dq = ca.MX.sym("q", self.n), ca.MX.sym("dq", self.n)
        dq_r, ddq_r = ca.MX.sym("dq_r", self.n), ca.MX.sym("ddq_r", self.n)
        V, _, _ = self.forward_pass(q, dq, dq, ca.MX.zeros(self.n))
        Vr, dVr, g = self.forward_pass(q, dq, dq_r, ddq_r)
        _, tau = self.backward_pass(q, self._fstar(V, Vr, dVr, g))
        return ca.Function("required_torques", [q, dq, dq_r, ddq_r], [tau], ["q", "dq", "dq_r", "ddq_r"], ["tau"])

    def _fstar(self, V, Vr, dVr, g) -> dict:
        """Y_A(ω, V_r, d/dt V_r, g) θ_A of every object (P-23), ω from the measured V."""
        return {o.name: ca.mtimes(self.regressor(V[o.name][3:], Vr[o.name], dVr[o.name], g[o.name]),
                                  ca.DM(o.theta)) for o in self.objects}

    def joint_inverse_dynamics(self) -> dict:
        """joint_inverse_dynamics_function of every joint, with the numeric M_A of the object it drives."""
        if self._joint_id is None:
            M = {o.name: spatial_inertia(o.theta) for o in self.objects}
            self._joint_id = {j.name: joint_inverse_dynamics_function(j, M[j.child]) for j in self.joints}
        return self._joint_id

    def inverse_dynamics(self) -> ca.Function:
        """τ(q, q̇, q̈) by the VDC recursion with V_r = V and θ̂ = θ: forward (E-7) with the objects'
        wrenches Y_A θ_A = M_A dV + V ×* M_A V (P-17), (P-23), gravity as the base's acceleration
        −[g; 0] (so G_A = −M_A [g; 0] rides in dV), then backward (P-18), (E-8)."""
        q, dq, ddq = ca.MX.sym("q", self.n), ca.MX.sym("dq", self.n), ca.MX.sym("ddq", self.n)
        step = self.joint_inverse_dynamics()
        V = {BASE: ca.MX.zeros(6)}
        dV = {BASE: ca.MX(ca.DM(np.r_[-self.gravity_vector, np.zeros(3)]))}
        Fstar = {}
        for j in self.joints:
            V[j.child], dV[j.child], Fstar[j.child] = step[j.name](V[j.parent], dV[j.parent], q[j.index],
                                                                   dq[j.index], ddq[j.index])
        _, tau = self.backward_pass(q, Fstar)
        return ca.Function("inverse_dynamics", [q, dq, ddq], [tau], ["q", "dq", "ddq"], ["tau"])
