"""The paper's controller as one discrete-time step: a pure function (state, inputs) → (state, outputs).

`Controller.step_function` composes the laws in the paper's order (Ts = spec.sample_time):

    0. supervision    every sensor screened, a glitch held at its last good value (E-40)-(E-44);
                      the retuned gains blended in (E-46)
    1. measurements   q, q̇ (angles, or pistons by (E-12)), Gf measured or estimated (E-26), (E-31), (E-63),
                      filtered (E-25), (E-30)
    2. task space     χ, χ̇ = J q̇ at the contact frame {G}; a rotational axis by the SO(3) logarithm   (E-35)
    3. impedance      χ̇_r = χ̇_d + Λ_χ (χ_d − χ) + Λ_f (Gf_d − Gf)                   (P-31), Λ by (P-32), (P-33)
    4. joint motion   q̇_r = J_W⁺ χ̇_r + null-space term (E-23), q̈_r (E-24)
    5. forward        V, V_r, d/dt V_r of every object                              (P-1), (E-7)
    6. local control  F*_r = Y θ̂ + K (V_r − V), s = Yᵀ(V_r − V), θ̂ ← P(...)      (P-22)-(P-25), (E-5)
    7. backward       F_r with GF_r = N_c Gf_d at {G} (a moment on a rotational axis), τ_r = zᵀF_r   (P-21), (P-26), (E-8)
    8. actuators      each joint's kind (vdcgen.controller.actuators): a hydraulic one's f_cr = τ_r / J_x
                      (E-11), then (E-19)-(E-21); ideal: τ_r saturated; with estimated_friction the valve
                      dither (E-63); the recovery ramp and the slew limit (E-45)
    9. power flows    p_G at the contact (P-10), the hydraulic actuators' (ẋ_r − ẋ)(f_pr − f_p)
   10. fault guard    the fail-safe selection of every output                        (E-29)

A machine without hydraulic actuators (cylinders, motors) has a step without their ports: no pa,
pb inputs and no f_cr, f_pr, actuator_vpf outputs (`HYDRAULIC_PORTS`); those are over the joints
whose kind reads pressures, in joint order.

The virtual power flows and the VCP signals (`DIAGNOSTICS`: p_G, V_r − V and F_r at every B_j, each
actuator's VPF) are not outputs of the step: `Controller.diagnostics_function` gives them from the
same inputs and the same graph (one definition), emitted as <name>_diagnostics for a loop that
records them, with the step's fault code. The step still checks them finite (E-29): their
overflow is how a state corrupted beyond reason shows, so its fault code is the same as before.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..dynamics.kinematics import frame_velocity_rate
from ..errors import SpecError
from ..scalar import DOUBLE, Scalar
from . import actuators as kinds
from . import fault
from . import supervision as sup
from .adaptation import projection_update
from .dither import (dither_axis, dither_command, dither_direction, dither_gate, next_phase, period_mean,
                     phase_index, window_samples)
from .estimator import (contact_force_estimate, contact_force_estimate_function, dynamic_force_estimates,
                        friction_force_estimate)
from .filters import lowpass, ramp_filter_matrices
from .impedance import AXES, contact_power_flow, gains, required_velocity, selection_matrix
from .layout import SENSORS, initial_state, state_layout, theta_bounds
from .orientation import task_coordinates
from .params import (check_code, default_params, filter_factor, gain_indices, impedance_gains, object_gain,
                     param_layout, spec_object_gain)
from .redundancy import damped_inverse, required_joint_velocity, task_solve_function

INPUTS = ("state", "chi_d", "dchi_d", "ddchi_d", "f_d", "q", "dq", "pa", "pb", "f_contact", "params")
OUTPUTS = ("state_next", "u", "tau_r", "dq_r", "dchi_r", "f_contact_used", "f_cr", "f_pr", "chi", "dchi",
           "status", "fault")
# what the power-flow analysis reads, not what u and the state need: <name>_diagnostics (issue 24, item 6)
DIAGNOSTICS = ("p_G", "vcp_velocity_error", "vcp_required_force", "actuator_vpf")
# the bits of the `status` output: what the supervision did this sample (0 on a fault, like every output)
STATUS = {"q_held": 1, "dq_held": 2, "pa_held": 4, "pb_held": 8, "f_contact_held": 16, "recovering": 32,
          "slew_limited": 64, "blending": 128}
HYDRAULIC_PORTS = ("pa", "pb", "f_cr", "f_pr", "actuator_vpf")   # only with a hydraulic actuator

__all__ = ["Controller", "initial_state", "state_layout", "theta_bounds", "INPUTS", "OUTPUTS", "DIAGNOSTICS",
           "port_units", "ports", "diagnostics_ports"]


def ports(model) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(inputs, outputs) of the step of this machine, in order: without HYDRAULIC_PORTS when no
    actuator reads chamber pressures."""
    hydraulic = bool(kinds.reads_pressures(model))
    keep = (lambda k: True) if hydraulic else (lambda k: k not in HYDRAULIC_PORTS)
    return tuple(filter(keep, INPUTS)), tuple(filter(keep, OUTPUTS))


def diagnostics_ports(model) -> tuple[str, ...]:
    """The outputs of <name>_diagnostics (its inputs are the step's), in order."""
    hydraulic = bool(kinds.reads_pressures(model))
    return tuple(k for k in DIAGNOSTICS if hydraulic or k not in HYDRAULIC_PORTS)


def command_limit(j) -> float | None:
    """|u| at most: 1 for a valve, the effort limit of an ideal actuator (None: none)."""
    return kinds.of(j).command_limit(j.actuator)


def _task_units(axes, linear: str, rotational: str) -> str:
    """One unit per task axis, or the one unit they share."""
    units = [rotational if a.startswith("r") else linear for a in axes]
    return units[0] if len(set(units)) == 1 else ", ".join(f"{a}: {u}" for a, u in zip(axes, units))


def port_units(model, q_u: str, dq_u: str, tau_u: str) -> dict[str, str]:
    """The unit of every port of the step and of its diagnostics, by name (q_u, dq_u, tau_u: the
    joint units)."""
    angles = model.spec.control.joint_sensors == "angles"
    axes = model.spec.contact.axes
    u_units = ", ".join(kinds.of(j).command_unit(j.actuator, j) for j in model.joints)
    efforts = [kinds.of(j).EFFORT_UNIT for j in kinds.reads_pressures(model)]
    f_unit = efforts[0] if len(set(efforts)) == 1 else ", ".join(efforts)     # a cylinder's N, a motor's N m
    task = {k: _task_units(axes, lin, rot) for k, lin, rot in (
        ("pos", "m", "rad (rotation vector; chi: chi_d - log(R_d R^T), (E-35))"),
        ("vel", "m/s", "rad/s"), ("acc", "m/s^2", "rad/s^2"), ("force", "N", "N m"))}
    units = {"state": "see manifest state_layout", "chi_d": task["pos"], "dchi_d": task["vel"],
             "ddchi_d": task["acc"], "f_d": task["force"],
             "q": q_u if angles else "m (piston x) | rad", "dq": dq_u if angles else "m/s (piston x_dot) | rad/s",
             "pa": "Pa", "pb": "Pa", "f_contact": task["force"],
             "state_next": "see manifest state_layout", "u": u_units, "tau_r": tau_u, "dq_r": dq_u,
             "dchi_r": task["vel"], "f_contact_used": task["force"], "f_cr": f_unit, "f_pr": f_unit, "p_G": "W",
             "vcp_velocity_error": "m/s | rad/s (6 x n: at B_j)", "vcp_required_force": "N | N m (6 x n: at B_j)",
             "chi": task["pos"], "dchi": task["vel"], "actuator_vpf": "W: (dx_r - dx)(f_pr - f_p) per hydraulic actuator",
             "fault": "fault code: sum of FAULT_* bits, 0 = valid",
             "status": "status code: sum of STATUS_* bits (held sensors, recovering, slew-limited, blending)",
             "params": f"runtime parameters: see {model.name}_params and manifest params_layout"}
    inputs, outputs = ports(model)
    return {k: units[k] for k in inputs + outputs + diagnostics_ports(model)}


def _require_controllable(model):
    spec = model.spec
    if spec.contact is None or spec.impedance is None:
        raise SpecError(spec.file, "contact", "the controller needs 'contact' and 'impedance' sections",
                        "a contact frame, task axes and D_d, K_d")
    for j in model.joints:
        if j.actuator is None:
            raise SpecError(spec.file, "actuators", f"joint '{j.name}' has no actuator",
                            "an actuator on every moving joint for the controller")


@dataclass
class Measured:
    """Step 1: what the sensors say, in joint and task terms, and the domain conditions."""
    q: ca.MX
    dq: ca.MX
    Gf: ca.MX
    linkage: dict            # joint name → (x, J_x) of its actuator (kinds' kinematics)
    domain: dict             # fault name → conditions (1 = violated)
    filtered: dict           # the force filter's next state blocks
    J: ca.MX                 # the task Jacobian at q
    screened: dict           # sensor → sup.Screened (E-44)
    inputs: dict             # the step's inputs with the sensors as screened
    dither_gate: ca.MX | None = None   # with estimated_friction: the dither's share g (E-63)


class Controller:
    """Builds the step and its pieces as CasADi Functions for one model."""

    def __init__(self, model, scalar: Scalar = DOUBLE):
        _require_controllable(model)
        self.model = model
        self.scalar = scalar                # the emitted C's type: every bound of the graph (vdcgen.scalar)
        spec = model.spec
        self.n = model.n_dof
        self.axes = [AXES.index(a) for a in spec.contact.axes]
        self.m = len(self.axes)
        self.Ts = spec.sample_time
        self.Lambda_f, self.Lambda_chi = gains(spec.impedance)
        self.layout = state_layout(model)
        self.params_layout = param_layout(model)
        self.fk, self.jac = model.frame_functions(spec.contact.frame)
        self.task_solve = task_solve_function(model.name, self.m)
        self.pressured = [j.name for j in kinds.reads_pressures(model)]   # the pa, pb entries, in order
        self.G_obj, self.G_pose = model.frame_in_object(spec.contact.frame)
        r = spec.control.redundancy
        self.weights = np.array(r.weights) if r else np.ones(self.n)
        self._graph_cache = None            # (inputs, guarded outputs): `_graph`

    # ---------------------------------------------------------- pieces
    def task_jacobian(self, q):
        return self.jac(q)[self.axes, :]

    def measured_motion(self, q, dq):
        """(V, g) of every object: the forward recursion (E-7) with the measured q̇, computed once
        per step for J̇ q̇_r and the local control."""
        V, _, g = self.model.recursion.forward_pass(q, dq, dq, ca.MX.zeros(self.n))
        return V, g

    def jacobian_rate_times(self, q, dq, w, R_G, V):
        """J̇ w on the task axes, J̇ along the measured q̇ (V: measured_motion): the forward
        recursion (E-7) with q̇_r = w and q̈_r = 0 carried to {G} (frame_velocity_rate)."""
        Vw, dVw, _ = self.model.recursion.forward_pass(q, dq, w, ca.MX.zeros(self.n))
        return frame_velocity_rate(self.G_pose, R_G, V[self.G_obj], Vw[self.G_obj], dVw[self.G_obj])[self.axes]

    def default_params(self) -> np.ndarray:
        """The runtime parameters of the spec, the step's `params` input (vdcgen.controller.params)."""
        return default_params(self.model)

    def object_gain(self, obj) -> np.ndarray:
        """K_A of (P-22) of the spec (vdcgen.controller.params.spec_object_gain)."""
        return spec_object_gain(self.model, obj)

    def actuator_kinematics(self, j, q):
        """(x, J_x) of joint j's actuator at the joint positions q (a cylinder's (E-10), (E-11))"""
        return kinds.of(j).kinematics(j.actuator, j, q[j.index])

    def contact_force_estimate_function(self) -> ca.Function:
        return contact_force_estimate_function(self)

    def joint_readings(self, q_in, dq_in):
        """Joint angles and rates from the sensors: as given, or each actuator's reading with
        joint_sensors: pistons (a cylinder's x, ẋ: θ by (E-12), θ̇ = ẋ / J_x)"""
        if self.model.spec.control.joint_sensors == "angles":
            return q_in, dq_in
        q, dq = [], []
        for j in self.model.joints:
            qj, dqj = kinds.of(j).reading(j.actuator, j, q_in[j.index], dq_in[j.index])
            q.append(qj)
            dq.append(dqj)
        return ca.vertcat(*q), ca.vertcat(*dq)

    def sensor_domain(self, q_in, linkage, screened) -> dict[str, list]:
        """Conditions (1 = violated) of the sensors' physical domain: the screening's persistent
        faults (E-44), and each actuator's own (a cylinder's piston within the stroke and the
        triangle's reach, and a lever |J_x| that f_cr = τ_r / J_x can divide by)."""
        range_bit = {"pa": "PRESSURE_RANGE", "pb": "PRESSURE_RANGE"}
        out = {"SENSOR_NONFINITE": [], "PRESSURE_RANGE": [], "PISTON_RANGE": [], "LEVER_SINGULAR": [],
               "SENSOR_RANGE": [], "SENSOR_RATE": []}
        for name, sc in screened.items():
            out["SENSOR_NONFINITE"].append(sup.any_of(sc.nonfinite))
            out[range_bit.get(name, "SENSOR_RANGE")].append(sup.any_of(sc.out_of_range))
            out["SENSOR_RATE"].append(sup.any_of(sc.too_fast))
        pistons = self.model.spec.control.joint_sensors == "pistons"
        for j in self.model.joints:
            xp, Jx = linkage[j.name]
            for bit, conds in kinds.of(j).domain(j.actuator, j, q_in[j.index], xp, Jx, pistons).items():
                out[bit] += conds
        return out

    # ---------------------------------------------------------- the step, in the paper's order
    def joint_rate_bound(self, q, P, inputs: bool = False):
        """q̇_max per joint at the joint positions q (E-41): each actuator's bound from plausible.rate
        (a revolute cylinder's piston bound through its lever, ẋ_max / |J_x(q)|); plausible.rate as it
        is for every joint's input coordinate with joint_sensors: pistons (`inputs`)."""
        rate, pistons = P[self.params_layout["plausible.rate"]], self.model.spec.control.joint_sensors == "pistons"
        if inputs and pistons:
            return rate
        return ca.vertcat(*[kinds.of(j).joint_rate(j.actuator, j, q[j.index], rate[j.index])
                            for j in self.model.joints])

    def screen(self, x, name, s, lo, hi, rate, P, drift=None):
        """(E-44) for the sensor input `name` against its hold and age in the state x."""
        lay = self.layout
        n_hold = P[self.params_layout["hold_samples"]]
        return sup.screen(s, x[lay[f"held.{name}"]], x[lay[f"age.{name}"]], lo, hi, rate, self.Ts, n_hold, drift,
                          self.scalar)

    def screened_sensors(self, x, p):
        """Step 0 (E-44): q and q̇ first, then at their pose the pressures and the contact force.
        Returns the screened inputs, the joint q, q̇, the task Jacobian and the screenings."""
        P, pl = p["params"], self.params_layout
        r = self.joint_rate_bound(x[self.layout["held.q"]], P, inputs=True)   # at the last good pose
        sc = {"dq": self.screen(x, "dq", p["dq"], -r, r, self.scalar.finite_max, P)}
        sc["q"] = self.screen(x, "q", p["q"], P[pl["plausible.q_lo"]], P[pl["plausible.q_hi"]], r, P,
                              drift=sc["dq"].used)          # a held angle moves on with the measured rate
        q, dq = self.joint_readings(sc["q"].used, sc["dq"].used)
        J = self.task_jacobian(q)
        angles = self.model.spec.control.joint_sensors == "angles"       # then r is in joint terms already
        speed = ca.mtimes(ca.fabs(J), r if angles else self.joint_rate_bound(q, P))   # the tool's top speed (E-43)
        for k in ("pa", "pb"):
            if k in p:
                sc[k] = self.screen(x, k, p[k], P[pl["plausible.p_lo"]], P[pl["plausible.p_hi"]],
                                    P[pl["plausible.p_rate"]], P)
        f_max = P[pl["plausible.f_max"]]
        sc["f_contact"] = self.screen(x, "f_contact", p["f_contact"], -f_max, f_max,
                                      P[pl["plausible.f_stiffness"]] * speed, P)
        used = {**p, **{k: v.used for k, v in sc.items()}}
        return used, q, dq, J, sc

    def measurements(self, x, p, first) -> Measured:
        """Steps 0, 1. The sensors screened (E-44); q̇ measured or estimated by a filtered
        difference; Gf measured or estimated from the pressures (E-26), optionally low-passed
        before (P-31)   (E-25)"""
        spec, lay = self.model.spec, self.layout
        p, q, dq, J, screened = self.screened_sensors(x, p)
        alpha = filter_factor(p["params"], self.params_layout["filter_cutoff"], self.Ts)
        if spec.control.joint_velocity == "estimated":
            dq = lowpass(x[lay["dq_filt"]], (q - ca.if_else(first, q, x[lay["q_prev"]])) / self.Ts, alpha)
        lam = p["params"][self.params_layout["jacobian_damping"]]
        if spec.contact.force == "estimated":
            Gf = contact_force_estimate(self, q, p["pa"], p["pb"], lam)                            # (E-26)
        elif spec.contact.force in ("estimated_dynamic", "estimated_friction"):
            theta_f = {j: x[lay[f"{j}.theta_f"]] for j in self.pressured}
            # q̈ for the dynamic estimate: a filtered difference of q̇ (E-25)
            ddq = lowpass(x[lay["ddq_filt"]], (dq - ca.if_else(first, dq, x[lay["dq_prev"]])) / self.Ts, alpha)
            # (E-31), and (E-31) without its friction term for (E-63)
            Gf, bare = dynamic_force_estimates(self, q, dq, ddq, p["pa"], p["pb"], theta_f, lam)   # (E-31)
        else:
            Gf = p["f_contact"]
        window, gate = {}, None
        if spec.contact.force == "estimated_friction":     # under the dither: its period's mean, the friction read (E-63)
            Gf, window, gate = self.friction_estimate(x, dq, J, bare, Gf, first)
        Gf, filtered = self.force_filter(x, Gf, first, p["params"])
        filtered.update(window)
        if spec.contact.force in ("estimated_dynamic", "estimated_friction"):
            filtered.update({"dq_prev": dq, "ddq_filt": ddq})
        linkage = {j.name: self.actuator_kinematics(j, q) for j in self.model.joints}
        domain = self.sensor_domain(p["q"], linkage, screened)
        return Measured(q, dq, Gf, linkage, domain, filtered, J, screened, p, gate)

    def friction_estimate(self, x, dq, J, bare, sliding, first):
        """(E-63): the period's estimates of (E-31) without friction (bare) and rates q̇; in creep
        the friction read from the dither removed, else (E-31) (`sliding`); the next windows."""
        lay, N = self.layout, self.model.spec.contact.dither.period_samples
        forces, f_next = window_samples(x[lay["f_window"]], bare, first, N)
        rates, r_next = window_samples(x[lay["rate_window"]], dq, first, N)
        v = [ca.mtimes(J, r) for r in rates]                     # χ̇ per sample, J at the newest q
        v_mean = period_mean(v)
        gate = dither_gate(v_mean, self.model.spec.contact.dither.speed)
        Gf = friction_force_estimate(self, forces, v, v_mean, sliding, dither_axis(self.model.spec))
        return Gf, {"f_window": f_next, "rate_window": r_next}, gate

    def force_filter(self, x, Gf, first, P):
        """The force fed into (P-31): as measured, low-passed (E-25), or ramp-tracking (E-30).
        Returns it and the filter's next state blocks; the first step starts the filter at rest."""
        ff, lay, zero = self.model.spec.contact.force_filter, self.layout, ca.MX.zeros(self.m)
        if ff is None:
            return Gf, {"f_filt": Gf, "f_filt_rate": zero}
        y = ca.if_else(first, Gf, x[lay["f_filt"]])
        if ff.type == "lowpass":
            y = lowpass(y, Gf, filter_factor(P, self.params_layout["force_filter_cutoff"], self.Ts))   # (E-25)
            return y, {"f_filt": y, "f_filt_rate": zero}
        Phi, c = ramp_filter_matrices(ff.cutoff, ff.damping, self.Ts)                           # (E-30)
        v = ca.if_else(first, zero, x[lay["f_filt_rate"]])
        y1 = Phi[0, 0] * y + Phi[0, 1] * v + Phi[0, 2] * Gf
        v1 = Phi[1, 0] * y + Phi[1, 1] * v + Phi[1, 2] * Gf
        return c[0] * y1 + c[1] * v1, {"f_filt": y1, "f_filt_rate": v1}

    def required_motion(self, x, p, s: Measured, J, R_G, V, chi, dchi, first, gains):
        """Steps 3-4: (P-31), then q̇_r (E-23) and q̈_r (E-24)."""
        spec, lay = self.model.spec, self.layout
        P, pl = p["params"], self.params_layout
        Lf, Lx = (ca.diag(g) for g in gains)                                                      # (P-32), (P-33)
        dchi_r = required_velocity(p["dchi_d"], p["chi_d"], chi, p["f_d"], s.Gf, Lx, Lf)          # (P-31)
        damping = P[pl["jacobian_damping"]]
        dq_r = required_joint_velocity(self.task_solve, J, dchi_r, s.q, self.weights,
                                       damping, spec.control.redundancy)                           # (E-23)
        if spec.control.derivative == "filtered":
            alpha = filter_factor(P, pl["filter_cutoff"], self.Ts)
            diff = (dq_r - ca.if_else(first, dq_r, x[lay["dq_r_prev"]])) / self.Ts
            ddq_r = lowpass(x[lay["ddq_r_filt"]], diff, alpha)                                      # (E-24)
        else:   # analytic: χ̈_r with the contact-force rate (and any null-space term) neglected
            ddchi_r = p["ddchi_d"] + ca.mtimes(Lx, p["dchi_d"] - dchi)
            Jdot_dq_r = self.jacobian_rate_times(s.q, s.dq, dq_r, R_G, V)                              # J̇ q̇_r (E-39)
            ddq_r = damped_inverse(self.task_solve, J, ddchi_r - Jdot_dq_r, self.weights,
                                   damping)                                                        # (E-24)
        return dchi_r, dq_r, ddq_r

    def local_control(self, x, P, q, dq, V, g, dq_r, ddq_r):
        """Steps 5-6: the forward recursion of V_r, then every object's (P-22), (P-24), (P-25), with
        the gains K_A, ρ_A and the bounds of the runtime parameters P (V, g: measured_motion)."""
        rec, pl = self.model.recursion, self.params_layout
        Vr, dVr, _ = rec.forward_pass(q, dq, dq_r, ddq_r)                                          # (E-7)
        Fstar, theta_next, signals = {}, {}, []
        for o in self.model.objects:
            th = x[self.layout[f"{o.name}.theta_hat"]]
            Y = rec.regressor(V[o.name][3:], Vr[o.name], dVr[o.name], g[o.name])                   # (P-23)
            e = Vr[o.name] - V[o.name]
            Fstar[o.name] = ca.mtimes(Y, th) + ca.mtimes(object_gain(pl, P, o.name), e)             # (P-22)
            s = ca.mtimes(Y.T, e)                                                                   # (P-24)
            theta_next[f"{o.name}.theta_hat"] = projection_update(
                th, s, P[pl[f"{o.name}.rho"]], self.Ts, P[pl[f"{o.name}.theta_lo"]],
                P[pl[f"{o.name}.theta_hi"]])                                                        # (P-25), (E-5)
            signals.append(s)
        return Vr, Fstar, theta_next, signals

    def required_forces(self, q, Fstar, R_G, f_d):
        """Step 7: GF_r = N_c Gf_d (P-21) at {G}, moved into the contact object's frame {A} (P-2),
        then (P-26). A rotational axis carries a moment."""
        N = np.asarray(selection_matrix(self.model.spec.contact.axes), float)
        R_obj = ca.mtimes(R_G, ca.DM(self.G_pose.R).T)
        f_obj = ca.mtimes(R_obj.T, ca.mtimes(ca.DM(N[:3]), f_d))                                   # f at {G}, base → {A}
        m_G = ca.cross(ca.DM(self.G_pose.p), f_obj)                                                # (P-2)
        if np.any(N[3:]):                                                                          # a moment too
            m_G = m_G + ca.mtimes(R_obj.T, ca.mtimes(ca.DM(N[3:]), f_d))
        F_G = ca.vertcat(f_obj, m_G)
        return self.model.recursion.backward_pass(q, Fstar, {self.G_obj: F_G})                     # (P-26)

    def actuator_control(self, x, p, s: Measured, dq_r, tau_r, first):
        """Step 8: each joint's actuator law (vdcgen.controller.actuators): a hydraulic one's
        f_cr = τ_r / J_x (E-11) and (E-19)-(E-21); an ideal one's τ_r, saturated at its effort limit."""
        lay, pl, P = self.layout, self.params_layout, p["params"]
        out = {"u": [], "f_cr": [], "f_pr": [], "vpf": [], "next": {}, "signals": []}
        for j in self.model.joints:
            kind = kinds.of(j)
            c = kinds.LawInput(j, {b: x[lay[f"{j.name}.{b}"]] for b, _ in kind.STATE_BLOCKS}, s.linkage[j.name],
                               s.dq[j.index], dq_r[j.index], tau_r[j.index], first=first,
                               gains={g: P[pl[f"{j.name}.{g}"]] for g in kind.GAINS}, Ts=self.Ts,
                               name=self.model.name)
            if j.actuator.pressures:
                k = self.pressured.index(j.name)
                c.pa, c.pb = s.inputs["pa"][k], s.inputs["pb"][k]
            r = kind.law(c)
            out["u"].append(r.u)
            out["next"].update({f"{j.name}.{b}": v for b, v in r.next.items()})
            out["signals"] += r.signals
            if j.actuator.pressures:
                out["f_cr"].append(r.f_cr)
                out["f_pr"].append(r.f_pr)
                out["vpf"].append(r.vpf)                                                       # actuator VPF
        return out

    def fault_guard(self, x, p, s: Measured, chi, rotation_cosine, x_next, x_kept, outputs: dict, signals):
        """Step 10: the fault code, and every output through the fail-safe selection   (E-29)

        x_kept is the state a fault keeps (θ̂, holds, gains in use; what bridges time
        re-initialised: `kept_state`); a non-finite state, or an overflow inside the step, resets
        to the initial state instead, ramping in like any recovery (E-45)."""
        P, P_in = p["params"], p["params_in"]         # the blended gains; the params input as given
        violations = {"REFERENCE_NONFINITE": [1 - fault.finite(p["chi_d"], p["dchi_d"], p["ddchi_d"], p["f_d"], scalar=self.scalar)],
                      "STATE_NONFINITE": [1 - fault.finite(x, scalar=self.scalar)],
                      "PARAMS_INVALID": [1 - fault.finite(P_in, scalar=self.scalar),
                                         check_code(self.params_layout, P_in, cheap=True, scalar=self.scalar) > 0],
                      "REFERENCE_RANGE": [fault.beyond(p["chi_d"] - chi, fault.TASK_ERROR_MAX),
                                          fault.beyond(p["dchi_d"], fault.TASK_SPEED_MAX),
                                          fault.beyond(p["ddchi_d"], fault.TASK_ACCELERATION_MAX),
                                          fault.beyond(p["f_d"], P[self.params_layout["plausible.f_max"]])],
                      **s.domain}
        if rotation_cosine is not None:     # the orientation error's angle (E-35)
            violations["REFERENCE_RANGE"].append(rotation_cosine < np.cos(fault.TASK_ROTATION_MAX))
        code_in = fault.fault_code(violations)
        # θ̂ entries of x_next are clamped, the supervision's are selections and convex combinations of
        # finite values (finite by construction): their unclamped signals are checked
        clamped = set(self.layout.clamped()) | set(self.layout.supervision())
        free = [x_next[i] for i in range(self.layout.size) if i not in clamped]
        internal = ca.if_else(code_in > 0, 0, ca.if_else(
            fault.finite(*free, *outputs.values(), *signals, scalar=self.scalar), 0, fault.BIT["INTERNAL_NONFINITE"]))
        code = code_in + internal
        faulted = code > 0
        reset = ca.logic_or(violations["STATE_NONFINITE"][0], internal > 0)
        x0 = initial_state(self.model)
        x0[self.layout["recovery"]] = 0.0
        guarded = {"state_next": fault.fail_safe_state(faulted, reset, x_next, x_kept, ca.DM(x0))}
        guarded.update({k: fault.fail_safe(faulted, v, 0) for k, v in outputs.items()})
        guarded["fault"] = code
        return guarded

    def kept_state(self, x, screened_next: dict):
        """The state a fault keeps (E-45): x, with BRIDGING re-initialised, `started`, `recovery`
        and `u_prev` 0, and the holds and ages as screened this sample (a persistent fault keeps
        counting)."""
        lay, x0 = self.layout, initial_state(self.model)
        reinit = set(lay.bridging())
        values = {}
        for b in lay.blocks:
            if b.name in screened_next:
                values[b.name] = screened_next[b.name]
            elif b.name in ("started", "recovery", "u_prev"):
                values[b.name] = ca.MX.zeros(b.size)
            elif b.start in reinit:
                values[b.name] = ca.DM(x0[b.slice])
            else:
                values[b.name] = x[b.slice]
        return lay.assemble(values)

    def blended_params(self, x, P_in, first):
        """The params the step uses (E-46): the gains through two first-order lags from the state's
        params_lag, params_used towards the input, every other block as given; and the next
        (params_lag, params_used)."""
        pl, idx = self.params_layout, gain_indices(self.params_layout)
        if not idx:                                    # no gain may change: nothing to blend
            return P_in, (None, None)
        lag, prev, new = x[self.layout["params_lag"]], x[self.layout["params_used"]], P_in[idx]
        box = pl.box
        where = {int(i): k for k, i in enumerate(box.index)} if box is not None else {}
        boxed = [k for k, i in enumerate(idx) if i in where]
        if boxed:                                      # the gains in use never leave the verified box
            lo = ca.DM([box.lo[where[idx[k]]] for k in boxed])
            hi = ca.DM([box.hi[where[idx[k]]] for k in boxed])
            lag, prev = ([e for e in ca.vertsplit(v)] for v in (lag, prev))
            for k, a, b in zip(boxed, ca.vertsplit(lo), ca.vertsplit(hi)):
                lag[k], prev[k] = sup.clamp(lag[k], a, b), sup.clamp(prev[k], a, b)
            lag, prev = ca.vertcat(*lag), ca.vertcat(*prev)
        beta = ca.if_else(first, 1.0, sup.blend_factor(self.Ts, P_in[pl["blend_time"]], self.scalar.tiny))
        lag = sup.blend(lag, new, beta)
        used = sup.blend(prev, lag, beta)
        entries = [P_in[i] for i in range(pl.size)]
        for k, i in enumerate(idx):
            entries[i] = used[k]
        return ca.vertcat(*entries), (lag, used)

    def dithered(self, x, u_law, s: Measured):
        """With force: estimated_friction, the valves' commands plus the dither g a d sin(2π k / N) (g the gate),
        d moving the tool along the dither's axis n (dither_direction), before the recovery ramp,
        the slew limit and the command limit (shaped_command); and the next phase k + 1 mod N   (E-63)"""
        contact, lay = self.model.spec.contact, self.layout
        if contact.force != "estimated_friction":
            return u_law, {}
        N, n = contact.dither.period_samples, dither_axis(self.model.spec)
        k = phase_index(x[lay["dither_phase"]], N)
        e = ca.DM([1.0 if i == n else 0.0 for i in range(self.m)])
        lam = s.inputs["params"][self.params_layout["jacobian_damping"]]          # the runtime λ, as the estimate's
        w = ca.mtimes(s.J.T, self.task_solve(ca.mtimes(s.J, s.J.T) + lam ** 2 * ca.DM.eye(self.m), e))   # J⁺ e_n, damped
        rates = ca.vertcat(*[s.linkage[j.name][1] * w[j.index] if j.name in self.pressured else 0
                             for j in self.model.joints])
        g = s.dither_gate
        d = dither_direction(rates, self.scalar.tiny) * dither_command(k, g * contact.dither.amplitude, N)
        return u_law + d, {"dither_phase": next_phase(k, N)}

    def shaped_command(self, x, u_law, P):
        """Step 8's end (E-45): λ u_law, then each actuator's slew limit; and whether either acted."""
        lay, pl = self.layout, self.params_layout
        level = sup.clamp(x[lay["recovery"]], 0.0, 1.0)        # a state entry: clamped, however corrupted
        target = level * u_law
        u = []
        for j in self.model.joints:
            lim = command_limit(j)
            u_prev = x[lay["u_prev"]][j.index]
            if lim is not None:
                u_prev = sup.clamp(u_prev, -lim, lim)
            if pl.has(f"{j.name}.slew"):
                uj = sup.slew_limit(target[j.index], u_prev, P[pl[f"{j.name}.slew"]], self.Ts)
                u.append(uj if lim is None else sup.clamp(uj, -lim, lim))
            else:
                u.append(target[j.index])
        u = ca.vertcat(*u)
        return u, level, level < 1, sup.any_of(ca.fabs(u - target) > 0)

    def step_function_at(self, params=None) -> ca.Function:
        """The step with its `params` input bound (default: the spec's): the same graph, one input
        fewer. For analysis and tests that hold the gains; the emitted step keeps the input."""
        return self._bound(self.step_function(), params)

    def diagnostics_function_at(self, params=None) -> ca.Function:
        """<name>_diagnostics with its `params` input bound, as `step_function_at`."""
        return self._bound(self.diagnostics_function(), params)

    def _bound(self, f: ca.Function, params) -> ca.Function:
        names = [f.name_in(i) for i in range(f.n_in()) if f.name_in(i) != "params"]
        ins = [ca.MX.sym(nm, f.sparsity_in(nm)) for nm in names]
        P = ca.DM(self.default_params() if params is None else np.asarray(params, float))
        out = f(**dict(zip(names, ins)), params=P)
        return ca.Function(f.name(), ins, [out[f.name_out(i)] for i in range(f.n_out())], names, f.name_out())

    def step_function(self) -> ca.Function:
        """<name>_controller_step: (state, references, sensors, params) → what u and the state need
        (its fault code still checks the diagnostics finite: `_build_graph`)."""
        inputs, guarded = self._graph()
        outputs = ports(self.model)[1]
        return ca.Function(f"{self.model.name}_controller_step", list(inputs.values()),
                           [guarded[k] for k in outputs], list(inputs), list(outputs))

    def diagnostics_function(self) -> ca.Function:
        """<name>_diagnostics: the step's `DIAGNOSTICS` at the step's inputs, from the same graph
        (p_G (P-10), V_r − V and F_r at each B_j, the actuators' VPFs), and the step's fault code
        (so that a fault's zeros are told from zero power); all 0 where it is not 0."""
        inputs, guarded = self._graph()
        outputs = diagnostics_ports(self.model)
        return ca.Function(f"{self.model.name}_diagnostics", list(inputs.values()),
                           [guarded[k] for k in outputs] + [guarded["fault"]], list(inputs),
                           list(outputs) + ["fault"])

    def _graph(self) -> tuple[dict, dict]:
        """The step's graph once per Controller: ({input name: MX symbol}, {output name: guarded
        value}) over the step's outputs and its diagnostics."""
        if self._graph_cache is None:
            self._graph_cache = self._build_graph()
        return self._graph_cache

    def _build_graph(self) -> tuple[dict, dict]:
        lay, n, m, model = self.layout, self.n, self.m, self.model
        inputs, outputs_order = ports(model)
        outputs_order += diagnostics_ports(model)
        npr = len(self.pressured)
        sizes = {"state": lay.size, "chi_d": m, "dchi_d": m, "ddchi_d": m, "f_d": m, "q": n, "dq": n,
                 "pa": npr, "pb": npr, "f_contact": m, "params": self.params_layout.size}
        p_in = {name: ca.MX.sym(name, sizes[name]) for name in inputs}
        x = p_in["state"]
        first = x[lay["started"]] < 0.5     # bumpless start: no filter or difference starts from zeros
        P, (params_lag, params_used) = self.blended_params(x, p_in["params"], first)               # 0, (E-46)
        p = {**p_in, "params": P}
        s = self.measurements(x, p, first)                                                         # 0, 1
        J = s.J                                                                                    # 2
        pos_G, R_G = self.fk(s.q)           # one kinematic chain serves χ and the object's rotation
        chi, cos_e = task_coordinates(model.spec.contact.axes, p["chi_d"], pos_G, R_G)            # (E-35)
        dchi = ca.mtimes(J, s.dq)
        gains = impedance_gains(self.params_layout, P)                  # (Λ_f, Λ_χ) diagonals, once
        V, g = self.measured_motion(s.q, s.dq)                                                     # (E-7)
        dchi_r, dq_r, ddq_r = self.required_motion(x, p, s, J, R_G, V, chi, dchi, first, gains)    # 3, 4
        Vr, Fstar, theta_next, signals = self.local_control(x, P, s.q, s.dq, V, g, dq_r, ddq_r)   # 5, 6
        F_r, tau_r = self.required_forces(s.q, Fstar, R_G, p["f_d"])                               # 7
        act = self.actuator_control(x, p, s, dq_r, tau_r, first)                                   # 8
        u_law, dithered = self.dithered(x, ca.vertcat(*act["u"]), s)                              # (E-63)
        u, level, recovering, slewed = self.shaped_command(x, u_law, P)                            # (E-45)
        N_c = ca.DM(np.asarray(selection_matrix(model.spec.contact.axes), float))
        p_G = contact_power_flow(N_c, dchi_r, dchi, p["f_d"], s.Gf)                                # 9, (P-10)
        held = {k: sup.any_of(v.held) for k, v in s.screened.items()}
        if params_used is not None:
            gains_in = p_in["params"][gain_indices(self.params_layout)]
            blending = ca.mmax(ca.fabs(params_used - gains_in) - self.scalar.rtol * ca.fabs(gains_in)) > 0
        else:
            blending = ca.MX(0)
        flags = {**{f"{k}_held": v for k, v in held.items()}, "recovering": recovering, "slew_limited": slewed,
                 "blending": blending}
        status = sum(ca.if_else(flags[k], bit, 0) for k, bit in STATUS.items() if k in flags)
        outputs = {"u": u, "tau_r": tau_r, "dq_r": dq_r, "dchi_r": dchi_r, "f_contact_used": s.Gf,
                   "f_cr": ca.vertcat(*act["f_cr"]), "f_pr": ca.vertcat(*act["f_pr"]), "p_G": p_G,
                   "vcp_velocity_error": ca.horzcat(*[Vr[j.child] - V[j.child] for j in model.joints]),
                   "vcp_required_force": ca.horzcat(*[F_r[j.child] for j in model.joints]),
                   "chi": chi, "dchi": dchi, "actuator_vpf": ca.vertcat(*act["vpf"]), "status": status}
        outputs = {k: v for k, v in outputs.items() if k in outputs_order}
        # the adaptation waits while the command ramps in after a fault (E-45)
        adapt = ca.logic_not(recovering)
        estimates = {**theta_next, **{k: v for k, v in act["next"].items() if k.split(".")[-1].startswith("theta")}}
        estimates = {k: ca.if_else(adapt, v, x[lay[k]]) for k, v in estimates.items()}
        screened_next = {f"{kind}.{k}": getattr(v, f"{kind}_next") for k, v in s.screened.items()
                         for kind in ("held", "age")}
        x_next = lay.assemble({**act["next"], **estimates, "dq_r_prev": dq_r, "ddq_r_filt": ddq_r, "q_prev": s.q,
                               "dq_filt": s.dq, **s.filtered, **screened_next, "u_prev": u,
                               "recovery": sup.recovery_level(level, self.Ts, P[self.params_layout["recovery_time"]]),
                               **({"params_lag": params_lag, "params_used": params_used} if params_used is not None
                                  else {}), **dithered, "started": ca.MX.ones(1)})
        x_kept = self.kept_state(x, screened_next)
        # the command is saturated: its unsaturated value is among the signals checked, not itself
        # the diagnostics are checked too: u does not need them, but their overflow is how a state
        # corrupted beyond reason shows (a mass estimate of 1e149: F_r overflows while τ_r does not)
        checked = {k: v for k, v in outputs.items() if k != "u"}
        guarded = self.fault_guard(x, {**p, "params_in": p_in["params"]}, s, chi, cos_e, x_next, x_kept, checked,
                                   signals + act["signals"])
        guarded["u"] = fault.fail_safe(guarded["fault"] > 0, outputs["u"], 0)
        return {k: p_in[k] for k in inputs}, guarded
