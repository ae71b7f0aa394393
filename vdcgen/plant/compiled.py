"""The plant of vdcgen.plant.machine, generated as C (CasADi) and integrated inside C.

`Plant.derivative` (Python: Pinocchio ABA + the numpy functions of vdcgen.plant) costs ≈ 0.2 ms per
call and the loop needs 48 calls per 3 ms sample, which caps the simulation at ≈ 0.3× real time.
This module builds the SAME right-hand side symbolically and emits one C function per sample:

    plant_sample(y, u) → y_next          `substeps` fixed RK4 steps of h, projection after each
    plant_outputs(y)   → (p_G, v_G, F_env, f_p)

How it stays the same plant:
- Rigid body: the recursive Newton–Euler algorithm written over the Pinocchio model itself
  (`Plant.pin`: its joint placements, joint models, body inertias — payload override included —
  and gravity); M(q) from unit accelerations, b(q, q̇) = RNEA(q, q̇, 0), θ̈ = M⁻¹(τ − b). That is
  what `pinocchio.aba` returns; no spec data enters except through the Pinocchio model.
- Hydraulics, friction, contact, cylinder levers: line-by-line transcriptions of vdcgen.plant
  (valve.signed_sqrt, spool_derivative, flows, chambers.pressure_derivatives with the holds at
  the limits, friction.friction_force, contact.contact_force, cylinder.piston_position/lever),
  with the parameters read from the same `PlantParams`.
- tests/sim/test_sim.py::test_c_plant_matches_python_plant compares the derivative with
  `Plant.derivative` at random states (in and out of contact, at the spool and pressure limits)
  and one sample of integration with `Plant.rk4`.
Only Stribeck/Tustin friction is transcribed (the plant default); joint models other than
revolute/prismatic about a fixed axis raise NotImplementedError (the loop then needs the Python
plant, `backend="python"`).
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

import casadi as ca
import numpy as np

from ..harness import Harness

_CACHE = Path.home() / ".cache" / "vdcgen" / "sim-plant"


# ------------------------------------------------------------------ spatial algebra (linear first)
def _skew(a):
    return ca.vertcat(ca.horzcat(0, -a[2], a[1]), ca.horzcat(a[2], 0, -a[0]), ca.horzcat(-a[1], a[0], 0))


def _rot(axis, q):
    """Rodrigues: rotation by q about the unit axis."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = ca.DM(np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]]))
    return ca.DM.eye(3) + ca.sin(q) * K + (1 - ca.cos(q)) * ca.mtimes(K, K)


def _joint_axis(jm):
    """(kind, axis) of a Pinocchio joint model: 'R' revolute or 'P' prismatic about a fixed axis."""
    name = jm.shortname()
    table = {"JointModelRX": ("R", [1, 0, 0]), "JointModelRY": ("R", [0, 1, 0]),
             "JointModelRZ": ("R", [0, 0, 1]), "JointModelPX": ("P", [1, 0, 0]),
             "JointModelPY": ("P", [0, 1, 0]), "JointModelPZ": ("P", [0, 0, 1])}
    if name in table:
        return table[name]
    if name in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        return name[10], list(np.asarray(jm.extract().axis, float))
    raise NotImplementedError(f"compiled plant: Pinocchio joint model {name} is not supported")


class _Rnea:
    """RNEA over a Pinocchio model (serial or tree, 1-DOF joints), as CasADi SX expressions."""

    def __init__(self, pm):
        self.pm = pm
        self.joints = []
        for i in range(1, pm.njoints):
            kind, axis = _joint_axis(pm.joints[i])
            M = pm.jointPlacements[i]
            I = pm.inertias[i]
            self.joints.append(dict(parent=pm.parents[i], kind=kind, axis=np.asarray(axis, float),
                                    R0=ca.DM(M.rotation), p0=ca.DM(M.translation), m=float(I.mass),
                                    c=ca.DM(I.lever), Ic=ca.DM(I.inertia), iq=pm.joints[i].idx_q))
        self.g = ca.DM(np.asarray(pm.gravity.linear, float))

    def placements(self, q):
        """liMi = (R, p) per joint (parent ← child), and oMi."""
        out, oM = [], {0: (ca.DM.eye(3), ca.DM.zeros(3))}
        for i, j in enumerate(self.joints, start=1):
            qi = q[j["iq"]]
            if j["kind"] == "R":
                R, p = ca.mtimes(j["R0"], _rot(j["axis"], qi)), j["p0"]
            else:
                R, p = j["R0"], j["p0"] + ca.mtimes(j["R0"], ca.DM(j["axis"]) * qi)
            out.append((R, p))
            Rp, pp = oM[j["parent"]]
            oM[i] = (ca.mtimes(Rp, R), pp + ca.mtimes(Rp, p))
        return out, oM

    def __call__(self, q, dq, ddq, gravity=True):
        X, _ = self.placements(q)
        S = []
        for j in self.joints:
            a = ca.DM(j["axis"])
            S.append(ca.vertcat(ca.DM.zeros(3), a) if j["kind"] == "R" else ca.vertcat(a, ca.DM.zeros(3)))
        v = {0: ca.SX.zeros(6)}
        acc = {0: ca.vertcat(-self.g if gravity else ca.DM.zeros(3), ca.DM.zeros(3))}
        f = {}
        for i, j in enumerate(self.joints, start=1):
            R, p = X[i - 1]
            vp, ap = v[j["parent"]], acc[j["parent"]]
            Rt = R.T

            def act_inv(m):
                return ca.vertcat(ca.mtimes(Rt, m[:3] - ca.cross(p, m[3:])), ca.mtimes(Rt, m[3:]))
            vJ = S[i - 1] * dq[j["iq"]]
            vi = act_inv(vp) + vJ
            lin, ang = vi[:3], vi[3:]
            cross_vJ = ca.vertcat(ca.cross(ang, vJ[:3]) + ca.cross(lin, vJ[3:]), ca.cross(ang, vJ[3:]))
            ai = act_inv(ap) + S[i - 1] * ddq[j["iq"]] + cross_vJ
            v[i], acc[i] = vi, ai

            def inertia(m):
                fl = j["m"] * (m[:3] - ca.cross(j["c"], m[3:]))
                return ca.vertcat(fl, ca.mtimes(j["Ic"], m[3:]) + ca.cross(j["c"], fl))
            Iv = inertia(vi)
            f[i] = inertia(ai) + ca.vertcat(ca.cross(ang, Iv[:3]), ca.cross(ang, Iv[3:]) + ca.cross(lin, Iv[:3]))
        tau = [None] * len(self.joints)
        for i in range(len(self.joints), 0, -1):
            j = self.joints[i - 1]
            tau[j["iq"]] = ca.dot(S[i - 1], f[i])
            if j["parent"] > 0:
                R, p = X[i - 1]
                fl = ca.mtimes(R, f[i][:3])
                fp = ca.vertcat(fl, ca.mtimes(R, f[i][3:]) + ca.cross(p, fl))
                f[j["parent"]] = f[j["parent"]] + fp
        return ca.vertcat(*tau)

    def frame_position(self, q, fid):
        fr = self.pm.frames[fid]
        _, oM = self.placements(q)
        R, p = oM[fr.parentJoint]
        return p + ca.mtimes(R, ca.DM(fr.placement.translation))


# ------------------------------------------------------------------ vdcgen.plant, transcribed
def _clip(x, lo, hi):
    return ca.fmin(ca.fmax(x, lo), hi)


def _signed_sqrt(dp, pt):                      # valve.signed_sqrt
    lam = dp / np.sqrt(pt) * (1.25 - 0.25 * (dp / pt) ** 2)
    tur = ca.sign(dp) * ca.sqrt(ca.fabs(dp))
    return ca.if_else(ca.fabs(dp) < pt, lam, tur)


def _cylinder_derivative(c, z, u, x, xdot):
    """hydraulic_actuator.actuator_derivative for one cylinder: (dz (4), f_p − friction)."""
    h, v, fr = c.chambers, c.valve, c.friction
    s, sv = z[0], z[1]
    pmin, pmax = float(h.p_min), float(h.p_max)
    pa, pb = _clip(z[2], pmin, pmax), _clip(z[3], pmin, pmax)
    # spool_derivative
    wn = 2.0 * np.pi * v.spool_frequency
    sc = _clip(s, -1.0, 1.0)
    dsv = wn ** 2 * (_clip(u, -1.0, 1.0) - sc) - 2.0 * v.spool_damping * wn * sv
    outward = ca.logic_or(ca.logic_and(s >= 1.0, sv > 0.0), ca.logic_and(s <= -1.0, sv < 0.0))
    ds = ca.if_else(outward, 0.0, sv)
    # flows
    sp, sn = ca.fmax(sc, 0.0), ca.fmin(sc, 0.0)
    pt = v.transition_pressure
    qa = v.cp1 * _signed_sqrt(h.p_supply - pa, pt) * sp + v.cn1 * _signed_sqrt(pa - h.p_return, pt) * sn
    qb = -v.cn2 * _signed_sqrt(pb - h.p_return, pt) * sp - v.cp2 * _signed_sqrt(h.p_supply - pb, pt) * sn
    # chambers.pressure_derivatives
    xc = _clip(x, 0.0, h.stroke)
    va, vb = h.Va0 + h.Aa * xc, h.Vb0 + h.Ab * (h.stroke - xc)
    ql = h.leakage * (pa - pb)
    dpa = h.beta * (qa - h.Aa * xdot - ql) / va
    dpb = h.beta * (qb + h.Ab * xdot + ql) / vb

    def hold(p, dp):
        out = ca.logic_or(ca.logic_and(p >= pmax, dp > 0.0), ca.logic_and(p <= pmin, dp < 0.0))
        return ca.if_else(out, 0.0, dp)
    dpa, dpb = hold(pa, dpa), hold(pb, dpb)
    # friction.friction_force (Stribeck/Tustin)
    g = fr.coulomb + (fr.static - fr.coulomb) * ca.exp(-(xdot / fr.stribeck_velocity) ** 2)
    F = g * ca.tanh(xdot / fr.smoothing_velocity) + fr.viscous * xdot
    force = h.Aa * pa - h.Ab * pb - F
    return ca.vertcat(ds, dsv, dpa, dpb), force


def _lever_and_position(k, theta):           # cylinder.piston_position, cylinder.lever
    q = k.offset + k.sign * theta
    if not k.revolute:
        return q, k.sign * 1.0
    L = ca.sqrt(ca.fmax(k.L1 ** 2 + k.L11 ** 2 + 2.0 * k.L1 * k.L11 * ca.cos(q), 1e-300))
    return L - k.x0, k.sign * (-k.L1 * k.L11 * ca.sin(q) / L)


def _contact(cp, p, v):                       # contact.contact_force
    if cp.y_surface is None:
        return ca.SX.zeros(2)
    d = ca.fmax(cp.y_surface - p[1], 0.0)
    fn = cp.k * d ** cp.n * (1.0 + cp.damping * (-v[1]))
    fn = ca.if_else(d > 0.0, ca.fmax(fn, 0.0), 0.0)
    ft = -cp.mu * fn * ca.tanh(v[0] / cp.slip_velocity)
    return ca.vertcat(ft, fn)


def _project(plant, y):                        # Plant.project (valve.limit_spool, chambers.limit_pressures)
    n = plant.n
    parts = [y[:2 * n]]
    for k, c in enumerate(plant.cylinders):
        z = y[2 * n + 4 * k: 2 * n + 4 * k + 4]
        sc = _clip(z[0], -1.0, 1.0)
        outward = ca.logic_or(ca.logic_and(sc >= 1.0, z[1] > 0.0), ca.logic_and(sc <= -1.0, z[1] < 0.0))
        pmin, pmax = float(c.chambers.p_min), float(c.chambers.p_max)
        parts += [sc, ca.if_else(outward, 0.0, z[1]), _clip(z[2], pmin, pmax), _clip(z[3], pmin, pmax)]
    return ca.vertcat(*parts)


def plant_functions(plant, h: float, substeps: int, name: str = "plant"):
    """CasADi Functions (derivative, sample, outputs) of `plant` (a vdcgen.plant.machine.Plant)."""
    n = plant.n
    rnea = _Rnea(plant.pin)
    y, u = ca.SX.sym("y", plant.size), ca.SX.sym("u", n)
    q, dq = y[:n], y[n:2 * n]
    pG = rnea.frame_position(q, plant.fid)[:2]
    J = ca.jacobian(pG, q)
    vG = ca.mtimes(J, dq)
    F = _contact(plant.contact, pG, vG)
    dz, tau, fp = [], [], []
    for k, c in enumerate(plant.cylinders):
        x, jx = _lever_and_position(c.linkage, q[k])
        z = y[2 * n + 4 * k: 2 * n + 4 * k + 4]
        dzk, f = _cylinder_derivative(c, z, u[k], x, jx * dq[k])
        dz.append(dzk)
        tau.append(jx * f)
        fp.append(c.chambers.Aa * z[2] - c.chambers.Ab * z[3])
    tau = ca.vertcat(*tau) + ca.mtimes(J.T, F)
    zero = ca.SX.zeros(n)
    b = rnea(q, dq, zero, gravity=True)
    M = ca.horzcat(*[rnea(q, zero, ca.DM.eye(n)[:, i], gravity=False) for i in range(n)])
    ddq = ca.solve(M, tau - b)
    deriv = ca.Function(f"{name}_derivative", [y, u], [ca.vertcat(dq, ddq, *dz)], ["y", "u"], ["dy"])
    # one substep of RK4 + projection, then `substeps` of them per sample
    ys = ca.SX.sym("y", plant.size)
    k1 = deriv(ys, u)
    k2 = deriv(ys + 0.5 * h * k1, u)
    k3 = deriv(ys + 0.5 * h * k2, u)
    k4 = deriv(ys + h * k3, u)
    sub = ca.Function(f"{name}_substep", [ys, u], [_project(plant, ys + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4))])
    ym, um = ca.MX.sym("y", plant.size), ca.MX.sym("u", n)
    acc = sub.mapaccum(substeps)(ym, ca.repmat(um, 1, substeps))
    sample = ca.Function(f"{name}_sample", [ym, um], [acc[:, -1]], ["y", "u"], ["y_next"])
    outputs = ca.Function(f"{name}_outputs", [y], [pG, vG, F, ca.vertcat(*fp)],
                          ["y"], ["p", "v", "F_env", "f_p"])
    return deriv, sample, outputs


class CompiledPlant:
    """The C plant: `.sample(y, u)` → y after one controller period, `.outputs(y)` → (p, v, F, f_p),
    `.derivative(y, u)` (for tests)."""

    def __init__(self, plant, h: float, substeps: int, cache_dir: Path | None = None):
        self.plant, self.h, self.substeps = plant, h, substeps
        fns = plant_functions(plant, h, substeps)
        cg = ca.CodeGenerator("vdcgen_sim_plant.c", {"with_header": False, "casadi_int": "long long int"})
        for f in fns:
            cg.add(f)
        text = cg.dump()
        key = hashlib.sha256(text.encode()).hexdigest()[:16]
        d = Path(cache_dir) if cache_dir else _CACHE
        d.mkdir(parents=True, exist_ok=True)
        src = d / f"plant_{key}.c"
        if not src.exists():                       # atomic: concurrent runs may write it at once
            tmp = d / f".{src.name}.{os.getpid()}.tmp"
            tmp.write_text(text)
            os.replace(tmp, src)
        self.source = src
        hns = Harness.from_sources([src])
        self._deriv, self._sample, self._out = hns["plant_derivative"], hns["plant_sample"], hns["plant_outputs"]

    def sample(self, y, u) -> np.ndarray:
        out = np.empty(self.plant.size)
        self._sample.call_into([y, u], [out])
        return out

    def outputs(self, y):
        outs = [np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(self.plant.n)]
        self._out.call_into([y], outs)
        return outs

    def derivative(self, y, u) -> np.ndarray:
        return np.asarray(self._deriv(y, u)[0], float).ravel()
