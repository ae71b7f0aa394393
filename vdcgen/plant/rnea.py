"""The compiled plant's rigid body: Newton–Euler over a Pinocchio model, as CasADi SX expressions.

The `pin` wheel has no pinocchio.casadi, so the recursion is written here over the Pinocchio model
itself (its joint placements, joint axes, body inertias with the payload override, and gravity);
no spec data enters except through that model. Spatial vectors are linear first, as in Pinocchio.

    τ     = RNEA(q, q̇, q̈)                     the recursive Newton–Euler algorithm
    M(q)  = [RNEA(q, 0, e_i) without gravity]_i,   b(q, q̇) = RNEA(q, q̇, 0)
    q̈     = M⁻¹ (τ − b)                        what pinocchio.aba returns (tested against it)
"""
from __future__ import annotations

import casadi as ca
import numpy as np


_AXES = {"JointModelRX": ("R", [1, 0, 0]), "JointModelRY": ("R", [0, 1, 0]),
         "JointModelRZ": ("R", [0, 0, 1]), "JointModelPX": ("P", [1, 0, 0]),
         "JointModelPY": ("P", [0, 1, 0]), "JointModelPZ": ("P", [0, 0, 1])}


def joint_axis(jm):
    """(kind, unit axis) of a Pinocchio joint model: 'R' revolute or 'P' prismatic about a fixed axis."""
    name = jm.shortname()
    if name in _AXES:
        kind, axis = _AXES[name]
    elif name in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        kind, axis = name[10], np.asarray(jm.extract().axis, float)
    else:
        raise NotImplementedError(f"compiled plant: Pinocchio joint model {name} is not supported")
    axis = np.asarray(axis, float)
    return kind, axis / np.linalg.norm(axis)


def axis_rotation(axis, q):
    """R(a, q) = I + sin q a× + (1 − cos q) a×² (Rodrigues), the rotation of a revolute joint, in
    CasADi (tested against pinocchio.exp3)."""
    a = np.asarray(axis, float)
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])     # a×
    return ca.DM.eye(3) + ca.sin(q) * ca.DM(K) + (1 - ca.cos(q)) * ca.DM(K @ K)


def _cross_motion(v, m):
    """v ×  m for spatial motion vectors (linear first)."""
    return ca.vertcat(ca.cross(v[3:], m[:3]) + ca.cross(v[:3], m[3:]), ca.cross(v[3:], m[3:]))


def _cross_force(v, f):
    """v ×* f for a spatial force f."""
    return ca.vertcat(ca.cross(v[3:], f[:3]), ca.cross(v[3:], f[3:]) + ca.cross(v[:3], f[:3]))


class Rnea:
    """RNEA over a Pinocchio model (serial or tree, 1-DOF joints), as CasADi SX expressions."""

    def __init__(self, pm, bodies=None):
        """`bodies`: (m, c, I_c) per joint in place of the model's inertias (SX symbols: the
        compiled plant's runtime parameters, vdcgen.plant.runtime)."""
        self.pm = pm
        self.joints = []
        for i in range(1, pm.njoints):
            kind, axis = joint_axis(pm.joints[i])
            M, I = pm.jointPlacements[i], pm.inertias[i]
            m, c, Ic = bodies[i - 1] if bodies is not None else (float(I.mass), ca.DM(I.lever), ca.DM(I.inertia))
            a = ca.DM(axis)
            S = ca.vertcat(ca.DM.zeros(3), a) if kind == "R" else ca.vertcat(a, ca.DM.zeros(3))
            self.joints.append(dict(parent=pm.parents[i], kind=kind, axis=axis, S=S,
                                    R0=ca.DM(M.rotation), p0=ca.DM(M.translation), m=m,
                                    c=c, Ic=Ic, iq=pm.joints[i].idx_q))
        self.g = ca.DM(np.asarray(pm.gravity.linear, float))

    def placements(self, q):
        """liMi = (R, p) per joint (parent ← child), and oMi."""
        out, oM = [], {0: (ca.DM.eye(3), ca.DM.zeros(3))}
        for i, j in enumerate(self.joints, start=1):
            qi = q[j["iq"]]
            if j["kind"] == "R":
                R, p = ca.mtimes(j["R0"], axis_rotation(j["axis"], qi)), j["p0"]
            else:
                R, p = j["R0"], j["p0"] + ca.mtimes(j["R0"], ca.DM(j["axis"]) * qi)
            out.append((R, p))
            Rp, pp = oM[j["parent"]]
            oM[i] = (ca.mtimes(Rp, R), pp + ca.mtimes(Rp, p))
        return out, oM

    @staticmethod
    def _inertia(j, m):
        """The body inertia of joint j times the motion m (about the joint frame's origin)."""
        fl = j["m"] * (m[:3] - ca.cross(j["c"], m[3:]))
        return ca.vertcat(fl, ca.mtimes(j["Ic"], m[3:]) + ca.cross(j["c"], fl))

    def __call__(self, q, dq, ddq, gravity=True):
        """τ = RNEA(q, q̇, q̈), with or without gravity."""
        X, _ = self.placements(q)
        v = {0: ca.SX.zeros(6)}
        acc = {0: ca.vertcat(-self.g if gravity else ca.DM.zeros(3), ca.DM.zeros(3))}
        f = {}
        for i, j in enumerate(self.joints, start=1):
            R, p = X[i - 1]
            Rt = R.T

            def act_inv(m):
                return ca.vertcat(ca.mtimes(Rt, m[:3] - ca.cross(p, m[3:])), ca.mtimes(Rt, m[3:]))
            vJ = j["S"] * dq[j["iq"]]
            v[i] = act_inv(v[j["parent"]]) + vJ
            acc[i] = act_inv(acc[j["parent"]]) + j["S"] * ddq[j["iq"]] + _cross_motion(v[i], vJ)
            f[i] = self._inertia(j, acc[i]) + _cross_force(v[i], self._inertia(j, v[i]))
        tau = [None] * len(self.joints)
        for i in range(len(self.joints), 0, -1):
            j = self.joints[i - 1]
            tau[j["iq"]] = ca.dot(j["S"], f[i])
            if j["parent"] > 0:
                R, p = X[i - 1]
                fl = ca.mtimes(R, f[i][:3])
                f[j["parent"]] = f[j["parent"]] + ca.vertcat(fl, ca.mtimes(R, f[i][3:]) + ca.cross(p, fl))
        return ca.vertcat(*tau)

    def forward_dynamics(self, q, dq, tau):
        """q̈ = M(q)⁻¹ (τ − b(q, q̇)), what pinocchio.aba returns."""
        n = len(self.joints)
        zero = ca.SX.zeros(n)
        b = self(q, dq, zero, gravity=True)
        M = ca.horzcat(*[self(q, zero, ca.DM.eye(n)[:, i], gravity=False) for i in range(n)])
        return ca.solve(M, tau - b)

    def frame_placement(self, q, fid):
        """(p, R): the origin and the rotation of Pinocchio frame `fid` in the world."""
        fr = self.pm.frames[fid]
        _, oM = self.placements(q)
        R, p = oM[fr.parentJoint]
        return p + ca.mtimes(R, ca.DM(fr.placement.translation)), ca.mtimes(R, ca.DM(fr.placement.rotation))
