"""The paper's controller as one discrete-time step: a pure function (state, inputs) → (state, outputs).

Per step (Ts = spec.sample_time):
    χ̇_r = χ̇_d + Λ_χ (χ_d − χ) + Λ_f (Gf_d − Gf)                    (P-31), Λ by (P-32, P-33)
    q̇_r = Jᵀ (J Jᵀ + λ² I)⁻¹ χ̇_r                                    damped inverse of J
    V_r, d/dt V_r of every object by the forward recursion           (P-1), (20)
    F*_r = Y θ̂ + K (V_r − V),  s = Yᵀ (V_r − V),  θ̂ ← P(...)        (P-22), (P-24), (P-25), (P-3)
    F_r by the backward recursion, with GF_r = N_c Gf_d at {G}      (P-18), (P-21), (P-26)
    f_cr = τ_r / J_x, then the hydraulic actuator control           equations.md §4, §5
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from ..errors import SpecError
from .adaptation import projection_update
from . import fault
from ..dynamics.cylinder import Linkage, joint_angle, lever, piston_position, triangle_cosine
from .actuator import actuator_control_function, lever_bound, theta_d_nominal, theta_v_nominal
from .impedance import gains

AXIS_INDEX = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class StateLayout:
    """Slices of the flat controller state vector."""
    theta: dict          # object name → slice (13)
    cylinder: dict       # joint name → slice (12: θ̂_f 2, θ̂_d 4, f_pr, ḟ_pr, θ̂_v 4)
    dq_r_prev: slice
    ddq_r_filt: slice
    q_prev: slice
    dq_filt: slice
    f_filt: slice        # filtered contact force (task dimension)
    started: slice       # 0 before the first step: the first step starts every filter at rest
    size: int


def state_layout(model) -> StateLayout:
    k = 0
    theta, cyl = {}, {}
    for o in model.objects:
        theta[o.name] = slice(k, k + 13)
        k += 13
    for j in model.joints:
        if j.actuator is not None and j.actuator.type == "hydraulic_cylinder":
            cyl[j.name] = slice(k, k + 12)
            k += 12
    n = model.n_dof
    s = []
    for _ in range(4):
        s.append(slice(k, k + n))
        k += n
    m = len(model.spec.contact.axes) if model.spec.contact is not None else 0
    f_filt = slice(k, k + m)
    started = slice(k + m, k + m + 1)
    return StateLayout(theta, cyl, s[0], s[1], s[2], s[3], f_filt, started, k + m + 1)


def theta_bounds(model, obj) -> tuple[np.ndarray, np.ndarray]:
    c = model.spec.control.for_object(obj.name)
    if c.lower is not None:
        return np.array(c.lower), np.array(c.upper)
    th = obj.theta
    b = model.spec.control.bounds
    margin = b.relative * np.abs(th) + b.absolute
    return th - margin, th + margin


def initial_state(model) -> np.ndarray:
    lay = state_layout(model)
    x = np.zeros(lay.size)
    for o in model.objects:
        x[lay.theta[o.name]] = o.theta
    for j in model.joints:
        if j.name in lay.cylinder:
            a = j.actuator
            sl = lay.cylinder[j.name]
            x[sl.start:sl.start + 2] = [a.control.friction_coulomb, a.control.friction_viscous]
            x[sl.start + 2:sl.start + 6] = theta_d_nominal(a.hydraulics)
            x[sl.start + 8:sl.start + 12] = theta_v_nominal(a.hydraulics)
    return x


def _require_controllable(model):
    spec = model.spec
    if spec.contact is None or spec.impedance is None:
        raise SpecError(spec.file, "contact", "the controller needs 'contact' and 'impedance' sections",
                        "a contact frame, task axes and D_d, K_d")
    for j in model.joints:
        if j.actuator is None:
            raise SpecError(spec.file, "actuators", f"joint '{j.name}' has no actuator",
                            "an actuator on every moving joint for the controller")


class Controller:
    """Builds the step and its pieces as CasADi Functions for one model."""

    def __init__(self, model):
        _require_controllable(model)
        self.model = model
        spec = model.spec
        self.n = model.n_dof
        self.axes = [AXIS_INDEX[a] for a in spec.contact.axes]
        self.m = len(self.axes)
        self.Ts = spec.sample_time
        self.Lambda_f, self.Lambda_chi = gains(spec.impedance)
        self.layout = state_layout(model)
        self.fk, self.jac = model.frame_functions(spec.contact.frame)
        self.cylinders = {j.name: actuator_control_function(f"{model.name}_{j.actuator.name}",
                                                            j.actuator.hydraulics, j.actuator.control, self.Ts)
                          for j in model.joints if j.name in self.layout.cylinder}
        self.G_obj, self.G_pose = model.frame_in_object(spec.contact.frame)

    # ---------------------------------------------------------- pieces
    def task_jacobian(self, q):
        return self.jac(q)[self.axes, :]

    def damped_inverse(self, J, v):
        """J_W⁺ v with J_W⁺ = W⁻¹Jᵀ(J W⁻¹ Jᵀ + λ² I)⁻¹ (W = I without a redundancy section)."""
        lam = self.model.spec.control.jacobian_damping
        Winv = ca.DM(np.diag(1.0 / self._weights()))
        JW = ca.mtimes(Winv, J.T)
        return ca.mtimes(JW, self.task_solve(ca.mtimes(J, JW) + lam ** 2 * ca.DM.eye(self.m), v))

    @cached_property
    def task_solve(self) -> ca.Function:
        """y = A⁻¹ v for the m×m task-space matrices, as straight-line SX (no generic QR in the step)."""
        A, v = ca.SX.sym("A", self.m, self.m), ca.SX.sym("v", self.m)
        return ca.Function(f"{self.model.name}_task_solve", [A, v], [ca.solve(A, v)], ["A", "v"], ["y"])

    def _weights(self) -> np.ndarray:
        r = self.model.spec.control.redundancy
        return np.array(r.weights) if r else np.ones(self.n)

    def required_joint_velocity(self, J, dchi_r, q):
        """q̇_r = J_W⁺ χ̇_r + (I − J_W⁺ J) k_n W⁻¹ (q_0 − q): the null-space term moves only what J does not see."""
        dq_r = self.damped_inverse(J, dchi_r)
        r = self.model.spec.control.redundancy
        if r is None or r.null_space_gain == 0.0:
            return dq_r
        z = r.null_space_gain * ca.mtimes(ca.DM(np.diag(1.0 / self._weights())), ca.DM(r.posture) - q)
        return dq_r + z - self.damped_inverse(J, ca.mtimes(J, z))

    def cylinder_kinematics(self, j, q):
        a = j.actuator
        if a.type != "hydraulic_cylinder":
            return None, None
        k = Linkage.from_geometry(a.geometry)
        return piston_position(k, q[j.index]), lever(k, q[j.index])

    def joint_measurements(self, q_in, dq_in):
        """Joint angles and rates from the sensors: as given, or from piston x, ẋ (θ̇ = ẋ / J_x).
        Also the conditions "the triangle cannot close at this piston reading" (fault PISTON_RANGE)."""
        if self.model.spec.control.joint_sensors == "angles":
            return q_in, dq_in, []
        q, dq, open_triangle = [], [], []
        for j in self.model.joints:
            a = j.actuator
            if a is None or a.type != "hydraulic_cylinder" or j.type == "prismatic":
                q.append(q_in[j.index])
                dq.append(dq_in[j.index])
                continue
            k = Linkage.from_geometry(a.geometry)
            mid = 0.5 * (j.lower + j.upper)
            theta = joint_angle(k, q_in[j.index], float(np.sign(np.sin(k.offset + k.sign * mid))))
            q.append(theta)
            dq.append(dq_in[j.index] / lever(k, theta))
            open_triangle.append(fault.outside(triangle_cosine(k, q_in[j.index]), -1.0, 1.0))
        return ca.vertcat(*q), ca.vertcat(*dq), open_triangle

    def sensor_domain(self, kinematics, pa, pb) -> dict[str, list]:
        """Conditions (1 = violated) of the sensors' physical domain: chamber pressures, piston
        positions within the stroke, and a lever |J_x| that f_cr = τ_r / J_x can divide by.
        `kinematics`: joint name → (x, J_x) of every cylinder, in joint order."""
        out = {"PRESSURE_RANGE": [], "PISTON_RANGE": [], "LEVER_SINGULAR": []}
        for k, j in enumerate(j for j in self.model.joints if j.name in self.layout.cylinder):
            a, h = j.actuator, j.actuator.hydraulics
            lo, hi = fault.PRESSURE_FLOOR * h.p_supply, fault.PRESSURE_CEILING * h.p_supply
            out["PRESSURE_RANGE"] += [fault.outside(pa[k], lo, hi), fault.outside(pb[k], lo, hi)]
            xp, Jx = kinematics[j.name]
            m = fault.STROKE_MARGIN * h.stroke
            out["PISTON_RANGE"].append(fault.outside(xp, -m, h.stroke + m))
            if j.type == "revolute":
                out["LEVER_SINGULAR"].append(ca.fabs(Jx) < lever_bound(Linkage.from_geometry(a.geometry)))
        return out

    def contact_force_estimate_function(self) -> ca.Function:
        """Gf from chamber pressures with gravity removed: τ_act − τ_g(q) = Jᵀ Gf (as in the paper)."""
        q = ca.MX.sym("q", self.n)
        ncyl = len(self.layout.cylinder)
        pa, pb = ca.MX.sym("pa", max(ncyl, 1)), ca.MX.sym("pb", max(ncyl, 1))
        tau_act = []
        k = 0
        for j in self.model.joints:
            if j.name in self.layout.cylinder:
                _, Jx = self.cylinder_kinematics(j, q)
                h = j.actuator.hydraulics
                tau_act.append(Jx * (h.Aa * pa[k] - h.Ab * pb[k]))
                k += 1
            else:
                tau_act.append(ca.MX(0))
        tau_g = self.model.recursion.gravity_torques(q)
        J = self.task_jacobian(q)
        lam = self.model.spec.control.jacobian_damping
        f = self.task_solve(ca.mtimes(J, J.T) + lam ** 2 * ca.DM.eye(self.m), ca.mtimes(J, ca.vertcat(*tau_act) - tau_g))
        return ca.Function(f"{self.model.name}_contact_force_estimate", [q, pa, pb], [f],
                           ["q", "pa", "pb"], ["f"])

    # ---------------------------------------------------------- the step
    def step_function(self) -> ca.Function:
        model, lay, n, m, Ts = self.model, self.layout, self.n, self.m, self.Ts
        ncyl = max(len(lay.cylinder), 1)
        x = ca.MX.sym("state", lay.size)
        chi_d, dchi_d, ddchi_d = ca.MX.sym("chi_d", m), ca.MX.sym("dchi_d", m), ca.MX.sym("ddchi_d", m)
        f_d = ca.MX.sym("f_d", m)
        q_in, dq_in = ca.MX.sym("q", n), ca.MX.sym("dq", n)
        q, dq_meas, open_triangle = self.joint_measurements(q_in, dq_in)
        pa, pb = ca.MX.sym("pa", ncyl), ca.MX.sym("pb", ncyl)
        f_meas = ca.MX.sym("f_contact", m)
        spec = model.spec
        xs = {}
        first = x[lay.started] < 0.5     # bumpless start: no filter or difference starts from zeros
        # joint velocity: measured, or a filtered difference of q
        alpha = float(np.exp(-2 * np.pi * spec.control.filter_cutoff * Ts))
        if spec.control.joint_velocity == "estimated":
            dq = alpha * x[lay.dq_filt] + (1 - alpha) * (q - ca.if_else(first, q, x[lay.q_prev])) / Ts
        else:
            dq = dq_meas
        # contact force: measured, or estimated from the chamber pressures
        if spec.contact.force == "estimated":
            Gf = self.contact_force_estimate_function()(q, pa, pb)
        else:
            Gf = f_meas
        if spec.contact.force_filter is not None:   # first-order low-pass of the force fed into (P-31)
            beta = float(np.exp(-2 * np.pi * spec.contact.force_filter * Ts))
            Gf = beta * ca.if_else(first, Gf, x[lay.f_filt]) + (1 - beta) * Gf
        J = self.task_jacobian(q)
        pos_G, R_G = self.fk(q)                    # one kinematic chain serves χ and the object's rotation
        chi = pos_G[self.axes]
        dchi = ca.mtimes(J, dq)
        Lf, Lx = ca.DM(self.Lambda_f), ca.DM(self.Lambda_chi)
        dchi_r = dchi_d + ca.mtimes(Lx, chi_d - chi) + ca.mtimes(Lf, f_d - Gf)          # (P-31)
        dq_r = self.required_joint_velocity(J, dchi_r, q)
        if spec.control.derivative == "filtered":
            ddq_r = alpha * x[lay.ddq_r_filt] + (1 - alpha) * (dq_r - ca.if_else(first, dq_r, x[lay.dq_r_prev])) / Ts
        else:   # analytic: χ̈_r with the contact-force rate (and any null-space term) neglected
            ddchi_r = ddchi_d + ca.mtimes(Lx, dchi_d - dchi)
            Jdot = ca.reshape(ca.jtimes(ca.vec(J), q, dq), m, n)                            # J̇ along q̇
            ddq_r = self.damped_inverse(J, ddchi_r - ca.mtimes(Jdot, dq_r))
        # forward recursion: actual and required velocities of every object
        rec = model.recursion
        V, _, g = rec.forward_pass(q, dq, dq, ca.MX.zeros(n))
        Vr, dVr, _ = rec.forward_pass(q, dq, dq_r, ddq_r)
        # local control of every object
        Fstar, unclamped = {}, []
        for o in model.objects:
            c = spec.control.for_object(o.name)
            th = x[lay.theta[o.name]]
            Y = rec.regressor(V[o.name][3:], Vr[o.name], dVr[o.name], g[o.name])
            e = Vr[o.name] - V[o.name]
            Fstar[o.name] = ca.mtimes(Y, th) + ca.mtimes(ca.DM(c.K), e)                   # (P-22)
            s = ca.mtimes(Y.T, e)                                                            # (P-24)
            unclamped.append(s)
            lo, hi = theta_bounds(model, o)
            xs[o.name] = projection_update(th, s, ca.DM(c.rho), Ts, ca.DM(lo), ca.DM(hi))   # (P-25), (P-3)
        # required force at {G}: GF_r = N_c Gf_d (P-21), expressed in the contact object's frame
        Nc = np.zeros((3, m))
        for k, a in enumerate(self.axes):
            Nc[a, k] = 1.0
        R_obj = ca.mtimes(R_G, ca.DM(self.G_pose.R).T)
        f_obj = ca.mtimes(R_obj.T, ca.mtimes(ca.DM(Nc), f_d))
        rG = ca.DM(self.G_pose.p)
        F_G = ca.vertcat(f_obj, ca.cross(rG, f_obj))
        F_r, tau_r = rec.backward_pass(q, Fstar, {self.G_obj: F_G})                        # (P-26)
        # actuators
        u, f_cr_all, f_pr_all, actuator_vpf, cyl_next = [], [], [], [], {}
        kinematics = {j.name: self.cylinder_kinematics(j, q) for j in model.joints if j.name in lay.cylinder}
        k = 0
        for j in model.joints:
            if j.name in lay.cylinder:
                xp, Jx = kinematics[j.name]
                f_cr = tau_r[j.index] / Jx                                                  # f_cr = τ_r / J_x
                sl = lay.cylinder[j.name]
                st = x[sl]
                dx, dx_r = Jx * dq[j.index], Jx * dq_r[j.index]                            # ẋ = J_x q̇
                uj, thf, thd, fpr, dfpr, f_p, thv, raw = self.cylinders[j.name](
                    st[0:2], st[2:6], st[6], st[7], xp, dx, dx_r, f_cr, pa[k], pb[k], first, st[8:12])
                unclamped.append(raw)
                actuator_vpf.append((dx_r - dx) * (fpr - f_p))                              # equations.md §5
                cyl_next[j.name] = ca.vertcat(thf, thd, fpr, dfpr, thv)
                u.append(uj)
                f_cr_all.append(f_cr)
                f_pr_all.append(fpr)
                k += 1
            else:
                lim = j.actuator.effort_limit
                uj = tau_r[j.index] if lim is None else ca.fmin(ca.fmax(tau_r[j.index], -lim), lim)
                unclamped.append(tau_r[j.index])
                u.append(uj)
        # VPF at the contact (Definition 5 with (P-14), (P-16), (P-19), (P-21))
        p_G = ca.mtimes((dchi_r - dchi).T, f_d - Gf)
        vcp_err = ca.horzcat(*[Vr[j.child] - V[j.child] for j in model.joints])
        vcp_F = ca.horzcat(*[F_r[j.child] for j in model.joints])
        # next state
        parts = []
        for o in model.objects:
            parts.append((lay.theta[o.name], xs[o.name]))
        for name, sl in lay.cylinder.items():
            parts.append((sl, cyl_next[name]))
        parts += [(lay.dq_r_prev, dq_r), (lay.ddq_r_filt, ddq_r), (lay.q_prev, q), (lay.dq_filt, dq),
                  (lay.f_filt, Gf), (lay.started, ca.MX.ones(1))]
        parts.sort(key=lambda p: p[0].start)
        x_next = ca.vertcat(*[p[1] for p in parts])
        zero = ca.MX.zeros(1)
        monitored = [tau_r, dq_r, dchi_r, Gf,
                     ca.vertcat(*f_cr_all) if f_cr_all else zero, ca.vertcat(*f_pr_all) if f_pr_all else zero,
                     p_G, vcp_err, vcp_F, chi, dchi, ca.vertcat(*actuator_vpf) if actuator_vpf else zero]
        # the fault contract (vdcgen.controller.fault): inputs, their physical domain, then the result
        violations = {"SENSOR_NONFINITE": [1 - fault.finite(q_in, dq_in, pa, pb, f_meas)],
                      "REFERENCE_NONFINITE": [1 - fault.finite(chi_d, dchi_d, ddchi_d, f_d)],
                      "STATE_NONFINITE": [1 - fault.finite(x)]}
        domain = self.sensor_domain(kinematics, pa, pb)
        domain["PISTON_RANGE"] += open_triangle
        violations.update(domain)
        code_in = fault.fault_code(violations)
        # θ̂ entries of x_next are clamped (finite by construction): their unclamped s are checked
        theta_free = [x_next[i] for i in range(lay.size)
                      if not any(sl.start <= i < sl.stop for sl in lay.theta.values())]
        internal = ca.if_else(code_in > 0, 0, ca.if_else(
            fault.finite(*theta_free, *monitored, *unclamped), 0, fault.BIT["INTERNAL_NONFINITE"]))
        code = code_in + internal
        faulted = code > 0
        x_kept = ca.if_else(violations["STATE_NONFINITE"][0], ca.DM(initial_state(model)), x)
        outs = [fault.fail_safe(faulted, x_next, x_kept), fault.fail_safe(faulted, ca.vertcat(*u), 0)]
        outs += [fault.fail_safe(faulted, v, 0) for v in monitored] + [code]
        names_out = ["state_next", "u", "tau_r", "dq_r", "dchi_r", "f_contact_used", "f_cr", "f_pr",
                     "p_G", "vcp_velocity_error", "vcp_required_force", "chi", "dchi", "actuator_vpf", "fault"]
        return ca.Function(f"{model.name}_controller_step",
                           [x, chi_d, dchi_d, ddchi_d, f_d, q_in, dq_in, pa, pb, f_meas], outs,
                           ["state", "chi_d", "dchi_d", "ddchi_d", "f_d", "q", "dq", "pa", "pb", "f_contact"],
                           names_out)
