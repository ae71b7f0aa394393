"""Recursions over the simple oriented graph, (E-7), (E-8), as small CasADi Functions.

Each moving joint contributes one forward function (velocities, (P-1) plus the joint term (E-1)) and one
backward function (forces, (P-2) and τ = zᵀF); each object contributes Y_A θ_A. The whole-machine
functions are MX compositions of these calls, so a generated function grows with one subsystem.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from . import BASE
from . import rigid_body
from .spatial import U, axis_angle, joint_axis_twist


def joint_motion(jt, q):
    """Parent-object frame → child-object frame at joint position q: (R, p)."""
    R0, p0 = ca.DM(jt.origin.R), ca.DM(jt.origin.p)
    if jt.type == "revolute":
        return ca.mtimes(R0, axis_angle(jt.axis, q)), p0 * ca.SX.ones(1, 1)
    return R0 * ca.SX.ones(1, 1), p0 + ca.mtimes(R0, ca.DM(jt.axis)) * q


def vcp_transform_function(jt) -> ca.Function:
    """PU_B(q) of the joint's driven VCP B, (P-1), (P-2)."""
    q = ca.SX.sym("q")
    R, p = joint_motion(jt, q)
    return ca.Function(f"U_{jt.name}", [q], [U(R, p)], ["q"], ["U"])


def joint_forward_function(jt) -> ca.Function:
    """BV_r = Uᵀ PV_r + z q̇_r ;  d/dt BV_r = Uᵀ dPV_r + (∂Uᵀ/∂q q̇) PV_r + z q̈_r ;  Bg = Rᵀ Pg.

    q̇ (measured) moves the frame; q̇_r, q̈_r are the required joint rates. With q̇_r = q̇ this is
    the ordinary velocity recursion.
    """
    PV, PdV, Pg = ca.SX.sym("PV_r", 6), ca.SX.sym("PdV_r", 6), ca.SX.sym("Pg", 3)
    q, dq, dq_r, ddq_r = ca.SX.sym("q"), ca.SX.sym("dq"), ca.SX.sym("dq_r"), ca.SX.sym("ddq_r")
    R, p = joint_motion(jt, q)
    Ut = U(R, p).T
    z = ca.DM(joint_axis_twist(jt.type, jt.axis))
    dUt = ca.reshape(ca.jacobian(ca.vec(Ut), q) * dq, 6, 6)
    BV = ca.mtimes(Ut, PV) + z * dq_r
    BdV = ca.mtimes(Ut, PdV) + ca.mtimes(dUt, PV) + z * ddq_r
    Bg = ca.mtimes(R.T, Pg)
    return ca.Function(f"{jt.name}_forward", [PV, PdV, Pg, q, dq, dq_r, ddq_r], [BV, BdV, Bg],
                       ["PV_r", "PdV_r", "Pg", "q", "dq", "dq_r", "ddq_r"], ["BV_r", "BdV_r", "Bg"])


def joint_backward_function(jt) -> ca.Function:
    """PF = PU_B BF, (P-2) and the summand of (P-18); τ = zᵀ BF (E-1)."""
    BF, q = ca.SX.sym("BF", 6), ca.SX.sym("q")
    R, p = joint_motion(jt, q)
    z = ca.DM(joint_axis_twist(jt.type, jt.axis))
    return ca.Function(f"{jt.name}_backward", [BF, q], [ca.mtimes(U(R, p), BF), ca.mtimes(z.T, BF)],
                       ["BF", "q"], ["PF", "tau"])


def joint_gravity_function(jt) -> ca.Function:
    """Bg = Rᵀ Pg: gravity in the child object's frame."""
    Pg, q = ca.SX.sym("Pg", 3), ca.SX.sym("q")
    R, _ = joint_motion(jt, q)
    return ca.Function(f"{jt.name}_gravity", [Pg, q], [ca.mtimes(R.T, Pg)], ["Pg", "q"], ["Bg"])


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
        """τ_g(q): the backward recursion (P-18) of G_A alone, with gravity carried outwards (MX)."""
        g = {BASE: ca.MX(ca.DM(self.gravity_vector))}
        for j in self.joints:
            g[j.child] = self.gravity[j.name](g[j.parent], q[j.index])
        Fstar = {o.name: ca.mtimes(self.gravity_regressor(g[o.name]), ca.DM(o.theta)) for o in self.objects}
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

    def inverse_dynamics(self) -> ca.Function:
        """τ(q, q̇, q̈) by the VDC recursion with V_r = V and θ̂ = θ."""
        q, dq, ddq = ca.MX.sym("q", self.n), ca.MX.sym("dq", self.n), ca.MX.sym("ddq", self.n)
        V, dV, g = self.forward_pass(q, dq, dq, ddq)
        _, tau = self.backward_pass(q, self._fstar(V, V, dV, g))
        return ca.Function("inverse_dynamics", [q, dq, ddq], [tau], ["q", "dq", "ddq"], ["tau"])
