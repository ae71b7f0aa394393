"""Which functions a spec emits, with names, units and the paper's equation numbers.

Each entry is a small CasADi Function; whole-machine functions call per-subsystem ones, so the
generated C grows with one subsystem at a time.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ..model import Model
from .config import as_config
from ..dynamics import rigid_body


@dataclass(frozen=True)
class EmittedFunction:
    short: str                 # e.g. "inverse_dynamics"; the C symbol is <spec>_<short>
    function: ca.Function      # named <spec>_<short>, dense inputs and outputs
    doc: str
    units: dict                # port name → unit, for every input and output

    def __post_init__(self):
        names = set(self.function.name_in()) | set(self.function.name_out())
        if set(self.units) != names:
            raise ValueError(f"{self.function.name()}: units declared for {sorted(self.units)}, "
                             f"but the ports are {sorted(names)}")

    @property
    def units_in(self) -> tuple[str, ...]:
        return tuple(self.units[n] for n in self.function.name_in())

    @property
    def units_out(self) -> tuple[str, ...]:
        return tuple(self.units[n] for n in self.function.name_out())


def inline_for(model: Model, config="auto") -> bool:
    """Whether whole-machine functions are expanded into straight-line SX (EmitConfig.inline).

    The per-subsystem functions are always the building blocks. Expanded, with common
    subexpressions shared (`casadi.cse`: the sin q and cos q of a joint are computed once for the
    forward and backward passes), the C grows linearly with the chain (the recursion is a DAG) and
    loses the call and copy overhead; kept as calls, each subsystem's code appears once however
    long the chain.
    """
    return as_config(config).inlined(model.n_dof)


def _renamed(f: ca.Function, name: str, inline: bool = False) -> ca.Function:
    """Same function under the symbol `name`, with dense outputs. SX stays SX (inlined), with its
    common subexpressions computed once (`casadi.cse`); an MX composition is expanded to SX when
    `inline`."""
    if inline and not f.is_a("SXFunction"):
        f = f.expand()
    ins = f.sx_in() if f.is_a("SXFunction") else f.mx_in()
    outs = [ca.densify(o) for o in f.call(ins)]
    if f.is_a("SXFunction"):
        outs = ca.cse(outs)
    g = ca.Function(name, ins, outs, f.name_in(), f.name_out())
    return g


def joint_units(model: Model, order: int) -> str:
    kinds = {j.type for j in model.joints}
    base = {0: ("rad", "m"), 1: ("rad/s", "m/s"), 2: ("rad/s^2", "m/s^2"), -1: ("N m", "N")}[order]
    if kinds == {"revolute"}:
        return base[0]
    if kinds == {"prismatic"}:
        return base[1]
    return f"{base[0]} | {base[1]} (per joint type)"


def _units_of(f: ca.Function, units: dict) -> dict:
    """The units of f's ports, out of a table that has them and more."""
    return {k: units[k] for k in (*f.name_in(), *f.name_out())}


def function_set(model: Model, config="auto") -> list[EmittedFunction]:
    """The emitted functions; `config`: an EmitConfig or an inline policy name."""
    p = model.name + "_"
    scalar = as_config(config).scalar
    flat = inline_for(model, config)
    flat_dynamics = as_config(config).dynamics_inlined(model.n_dof)
    out: list[EmittedFunction] = []
    q_u, dq_u, ddq_u, tau_u = (joint_units(model, k) for k in (0, 1, 2, -1))
    out.append(EmittedFunction(
        "inverse_dynamics", _renamed(model.recursion.inverse_dynamics(), p + "inverse_dynamics", flat_dynamics),
        "Joint torques/forces by the VDC forward/backward recursion with V_r = V, theta_hat = theta "
        "(E-7), (E-8), (P-17), (P-18), (P-23)", {"q": q_u, "dq": dq_u, "ddq": ddq_u, "tau": tau_u}))
    out.append(EmittedFunction(
        "regressor", _renamed(rigid_body.regressor_function(), p + "regressor"),
        "Rigid-body regressor Y_A(omega, V_r, dV_r, Ag), 6x13, column-major, the same for every body (P-23)",
        {"omega": "rad/s", "V_r": "m/s | rad/s", "dV_r": "m/s^2 | rad/s^2", "g": "m/s^2",
         "Y": "mixed: Y_A theta_A in N | N m"}))
    for obj in model.objects:
        M, C, G = model.body_matrices(obj.name)
        for f, what, units in ((M, "M", {"M": "kg | kg m | kg m^2"}),
                               (C, "C", {"omega": "rad/s", "C": "kg/s | kg m/s | kg m^2/s"}),
                               (G, "G", {"g": "m/s^2", "G": "N | N m"})):
            out.append(EmittedFunction(
                f"{obj.name}_{what}", _renamed(f, f"{p}{obj.name}_{what}"),
                f"{what}_A of object {obj.name} ({', '.join(obj.bodies)}) in its frame (E-2), (P-17)", units))
    frames = [model.spec.contact.frame] if model.spec.contact else []
    frames += [f.name for f in model.spec.frames if f.name not in frames]
    for k, frame in enumerate(frames):
        fk, jac = model.frame_functions(frame)
        suffix = "" if k == 0 else f"_{frame}"
        out.append(EmittedFunction(
            "forward_kinematics" + suffix, _renamed(fk, f"{p}forward_kinematics{suffix}"),
            f"Position p and rotation R (column-major) of frame {{{frame}}} in base coordinates",
            {"q": q_u, "p": "m", "R": "1"}))
        out.append(EmittedFunction(
            "jacobian" + suffix, _renamed(jac, f"{p}jacobian{suffix}"),
            f"Jacobian of frame {{{frame}}}: dq -> [v; omega] in base axes (6 x n, column-major)",
            {"q": q_u, "J": "m/rad | 1"}))
    if model.spec.contact is not None and model.spec.impedance is not None:   # else the dynamics only (compile refuses)
        from ..controller.step import Controller, port_units
        ctl = Controller(model, scalar)
        hydraulic = bool(ctl.pressured)
        actuators = ("f_cr = tau_r/J_x (E-11) and the hydraulic actuator control (E-19)-(E-21)" if hydraulic else
                     "tau_r saturated at each ideal actuator's effort limit")
        step, units = ctl.step_function(), port_units(model, q_u, dq_u, tau_u)
        out.append(EmittedFunction(
            "controller_step", _renamed(step, p + "controller_step", flat),
            "One controller step at Ts: (P-31) required Cartesian velocity, damped inverse of J (E-23), forward "
            "recursion of V_r (E-7), local control (P-22)-(P-25) with projection (E-5), backward recursion (P-26), "
            f"{actuators}; fails safe on bad input "
            "(E-29: fault code, zero commands, state kept)", _units_of(step, units)))
        diagnostics = ctl.diagnostics_function()
        out.append(EmittedFunction(
            "diagnostics", _renamed(diagnostics, p + "diagnostics", flat),
            "The step's virtual power flows and VCP signals at the same inputs, for a loop that records them: "
            "p_G (P-10), V_r - V and F_r at every driven cutting point B_j (P-18), (P-26)"
            + (", each hydraulic actuator's (dx_r - dx)(f_pr - f_p)" if hydraulic else "")
            + "; all 0 where the step faults (E-29)", _units_of(diagnostics, units)))
        from ..controller.params import check_function
        out.append(EmittedFunction(
            "params_conditions", _renamed(check_function(model, scalar), p + "params_conditions", flat),
            "The conditions vdcgen check proves for diagonal gains, on the runtime parameters: the code of "
            f"{model.name}_params_check (0: they hold)", {"params": f"see {model.name}_params", "code": f"sum of {model.name.upper()}_PARAMS_* bits"}))
        if hydraulic:       # from chamber pressures: a machine without cylinders has none
            out.append(EmittedFunction(
                "contact_force_estimate", _renamed(ctl.contact_force_estimate_function(),
                                                   p + "contact_force_estimate", flat),
                "Contact force Gf from chamber pressures with gravity removed (E-26): tau_act - tau_g(q) = J^T Gf",
                {"q": q_u, "pa": "Pa", "pb": "Pa", "f": "N"}))
    return out
