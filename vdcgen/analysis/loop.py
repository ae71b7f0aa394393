"""The sampled-data closed loop as one map Φ: X_k → X_k+1 (E-32), built in CasADi (docs/zwidth.md).

    X = [y, x_c, u_1 … u_d]     the plant state, the controller state without its parameters
                                (vdcgen.analysis.linearisation), the d commands still in the delay
    sensors   q, q̇ of the plant (or piston x, ẋ with joint_sensors: pistons), pa, pb of every
              hydraulic actuator, and f_contact = −(F_env + w) on the task axes: ideal, no noise or quantisation
    control   the emitted step (vdcgen.controller.step) at χ_d, χ̇_d = χ̈_d = 0 and Gf_d
    delay     u_1 acts over this sample; the new command enters at the back (d = 0: it acts at once)
    plant     the simulator's sample (vdcgen.plant.compiled): its substeps over Ts (the scenario's
              integrator, RK4 or ROS2), command held

w is a force of the outside on the tool point (base axes, 3): the plant feels it and the force
sensor reads it. A = ∂Φ/∂X, B = ∂Φ/∂w and C = ∂χ/∂X are exact CasADi derivatives, χ the linear
task axes' position of the tool point (`w_task` picks the same axes of w).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from ..plant.actuation import project
from ..plant.compiled import plant_functions, state_scale
from ..plant.integrator import casadi_step


@dataclass
class Loop:
    phi: ca.Function          # (X, w, χ_d, Gf_d) → X⁺
    linear: ca.Function       # (X, w, χ_d, Gf_d) → (X⁺, A, B, χ, C)
    outputs: ca.Function      # plant outputs (p_G, v_G, F_env, f_p) of y
    readings: ca.Function     # (y, w) → the step's sensor inputs (q, dq, pa, pb, f_contact) and p_G
    step: ca.Function         # the controller step, as emitted
    parts: dict               # "plant", "controller", "delay" → slice of X
    free: np.ndarray          # controller state entries carried in X
    frozen: np.ndarray        # the whole controller state, parameters included
    n: int                    # commands (one per controlled joint)
    Ts: float
    f_d: np.ndarray           # the spec's desired contact force
    started: int              # index of `started` in the controller state
    names: tuple              # a name for every entry of X
    w_task: list              # the components of w on the linear task axes (the rows of χ)
    gains_in_use: tuple | None = None   # (the params' gain entries, the state's slices that hold them) (E-46)
    command: ca.Function | None = None  # (X, w, χ_d, Gf_d) → u, the step's new command
    reference: ca.Function | None = None  # (X, w, χ_d, Gf_d) → ∂Φ/∂[χ_d, χ̇_d, χ̈_d] at χ̇_d = χ̈_d = 0

    @property
    def size(self) -> int:
        return self.parts["delay"].stop

    def controller_state(self, X) -> np.ndarray:
        xc = self.frozen.copy()
        xc[self.free] = np.asarray(X)[self.parts["controller"]]
        return xc

    def pack(self, y, xc, u) -> np.ndarray:
        """X of a plant state, a whole controller state and the command held in every delay slot."""
        d = self.parts["delay"].stop - self.parts["delay"].start
        return np.concatenate([y, np.asarray(xc)[self.free], np.tile(u, d // self.n if self.n else 0)])


def sensor_readings(ctrl, plant, y):
    """(q_m, q̇_m, pa, pb) as the ideal sensors give them, of the joints the controller sees
    (plant.controlled; a passive joint reads nothing): joint angles, or what each actuator's joint
    reads by its kind (a cylinder's piston x, ẋ with joint_sensors: pistons); the hydraulic
    actuators' pressures in joint order (empty without them)."""
    n, lay = plant.n, plant.layout
    q, dq = [y[j] for j in plant.controlled], [y[n + j] for j in plant.controlled]
    pistons = ctrl.model.spec.control.joint_sensors == "pistons"
    for k, j in enumerate(plant.controlled):
        d = plant.drives[j]
        reading = d.kind.sensed(d.params, pistons)
        if reading is not None:
            q[k], dq[k] = reading[0](y[j]), reading[1](y[j], y[n + j])
    pa, pb = ([y[i] for i in lay.pressure_indices(side)] for side in (0, 1))
    return ca.vertcat(*q), ca.vertcat(*dq), ca.vertcat(*pa), ca.vertcat(*pb)


def build_loop(ctrl, plant, substeps: int, delay: int, frozen, step=None, unit=None, integrator: str = "rk4") -> Loop:
    """Φ of controller `ctrl` (vdcgen.controller.step.Controller; `step` its step function, if
    built already) and `plant` (a Plant with the linear model's parameters); `frozen` is the
    controller state with its parameters. With `unit`, the same machine pressing its plane at unit
    stiffness, `plant` is the machine without the plane and Φ takes the contact stiffness k as an
    input (`bind_stiffness`): one build for every k (`_stiffness_functions`). `integrator`: the
    plant's substep scheme, the scenario's (vdcgen.plant.integrator), as simulated."""
    n, Ts = ctrl.n, ctrl.Ts            # commands: one per controlled joint
    k = ca.MX.sym("k") if unit is not None else None
    if unit is None:
        sample, outputs = _plant_functions(plant, Ts / substeps, substeps, integrator=integrator)
    else:
        with_k, outputs_k = _stiffness_functions(plant, unit, Ts / substeps, substeps, integrator)
        sample = lambda y, u, w: with_k(y, u, w, k)                # noqa: E731
        outputs = lambda y, u: outputs_k(y, u, k)                  # noqa: E731
    step = step or ctrl.step_function_at()
    free = np.setdiff1d(np.arange(ctrl.layout.size), _parameters(ctrl.layout))
    ny, nc = plant.size, len(free)
    X, w = ca.MX.sym("X", ny + nc + n * delay), ca.MX.sym("w", 3)
    chi_d, f_d = ca.MX.sym("chi_d", ctrl.m), ca.MX.sym("f_d", ctrl.m)
    y, xc_free, pending = X[:ny], X[ny:ny + nc], X[ny + nc:]
    E = np.zeros((ctrl.layout.size, nc))
    E[free, np.arange(nc)] = 1.0
    fixed = np.array(frozen, float)
    fixed[free] = 0.0
    runtime = "params" in step.name_in()     # the step with its params input: Φ takes them too (bind_params)
    params = ca.MX.sym("params", ctrl.params_layout.size) if runtime else None
    xc = ca.mtimes(ca.DM(E), xc_free) + ca.DM(fixed)
    if runtime:                  # the gains in use are the params input's: a blend at rest (E-46)
        xc = _gains_in_use(ctrl, xc, params)
    readings, w_task = _readings(ctrl, plant, outputs, k)
    q, dq, pa, pb, f_contact, p = readings(y, w, *([] if k is None else [k]))
    zero = ca.MX.zeros(ctrl.m)
    # χ̇_d, χ̈_d are symbols only for `reference` (how the loop follows a moving target); Φ holds them at 0
    dchi_d, ddchi_d = ca.MX.sym("dchi_d", ctrl.m), ca.MX.sym("ddchi_d", ctrl.m)
    inputs = {"state": xc, "chi_d": chi_d, "dchi_d": dchi_d, "ddchi_d": ddchi_d, "f_d": f_d, "q": q, "dq": dq,
              "pa": pa, "pb": pb, "f_contact": f_contact}
    if runtime:
        inputs["params"] = params
    res = dict(zip(step.name_out(), step(*[inputs[k] for k in step.name_in()])))
    u_new = res["u"]
    u_act = pending[:n] if delay else u_new
    queue = ca.vertcat(pending[n:], u_new) if delay else ca.MX(0, 1)
    X_moving = ca.vertcat(sample(y, _plant_command(plant, u_act), w), res["state_next"][free.tolist()], queue)
    X_next, u_new = ca.substitute([X_moving, u_new], [dchi_d, ddchi_d], [zero, zero])
    parts = {"plant": slice(0, ny), "controller": slice(ny, ny + nc), "delay": slice(ny + nc, ny + nc + n * delay)}
    args, names = [X, w, chi_d, f_d], ["X", "w", "chi_d", "f_d"]
    if runtime:
        args, names = args + [inputs["params"]], names + ["params"]
    if k is not None:
        args, names = args + [k], names + ["k"]
    phi = ca.Function("Phi", args, [X_next], names, ["X_next"])
    command = ca.Function("command", args, [u_new], names, ["u"])
    B_ref = ca.substitute([ca.jacobian(X_moving, ca.vertcat(chi_d, dchi_d, ddchi_d))], [dchi_d, ddchi_d], [zero, zero])
    reference = ca.Function("reference", args, B_ref, names, ["B_ref"])
    AB = ca.jacobian(X_next, ca.vertcat(X, w))          # one pass of the graph for A and B
    linear = ca.Function("Phi_linear", args, [X_next, AB[:, :X.shape[0]], AB[:, X.shape[0]:], p, ca.jacobian(p, X)],
                         names, ["X_next", "A", "B", "chi", "C"])
    f_spec = np.array(ctrl.model.spec.impedance.f_d, float)
    gains = None
    if ctrl.layout.has("params_used"):
        from ..controller.params import gain_indices
        gains = (gain_indices(ctrl.params_layout), [ctrl.layout[b] for b in ("params_lag", "params_used")])
    if k is not None:
        yy, uu = ca.MX.sym("y", plant.size), ca.MX.sym("u", plant.n)
        outputs = ca.Function("outputs", [yy, uu, k], outputs_k(yy, uu, k), ["y", "u", "k"],
                              list(outputs_k.name_out()))
    return Loop(phi, linear, outputs, readings, step, parts, free, np.array(frozen, float), n, Ts,
                f_spec, ctrl.layout["started"].start, _names(ctrl, plant, free, delay), w_task, gains, command, reference)


def _plant_command(plant, u):
    """The plant's command: u on the controlled joints, 0 on the passive ones."""
    if len(plant.controlled) == plant.n:
        return u
    at = {int(j): k for k, j in enumerate(plant.controlled)}
    return ca.vertcat(*[u[at[j]] if j in at else ca.MX(0) for j in range(plant.n)])


def _gains_in_use(ctrl, xc, params):
    """xc with its params_lag and params_used blocks (held constant, `_parameters`) taken from the
    params input's gains instead of the frozen state's."""
    from ..controller.params import gain_indices
    lay = ctrl.layout
    if not lay.has("params_used"):
        return xc
    gains = params[gain_indices(ctrl.params_layout)]
    entries = [xc[i] for i in range(lay.size)]
    for b in ("params_lag", "params_used"):
        for k, i in enumerate(range(lay[b].start, lay[b].stop)):
            entries[i] = gains[k]
    return ca.vertcat(*entries)


def _frozen_gains(loop: Loop, frozen, params):
    """frozen with the gains in use of `params` (what Φ reads, _gains_in_use), for the guess."""
    if loop.gains_in_use is None:
        return frozen
    idx, slots = loop.gains_in_use
    for s in slots:
        frozen[s] = np.asarray(params, float)[idx]
    return frozen


def bind_params(loop: Loop, params) -> Loop:
    """The loop of `build_loop` with a params input, at one parameter vector: Φ, its linearisation
    and the step call the one build with `params` a constant (no graph is built again)."""
    frozen = loop.frozen.copy()
    return replace(loop, phi=_bound(loop.phi, "params", params), linear=_bound(loop.linear, "params", params),
                   step=_bound(loop.step, "params", params), frozen=_frozen_gains(loop, frozen, params),
                   command=_bound(loop.command, "params", params) if loop.command is not None else None,
                   reference=_bound(loop.reference, "params", params) if loop.reference is not None else None)


def bind_stiffness(loop: Loop, k: float) -> Loop:
    """The loop of `build_loop` with a stiffness input (`unit`), at the contact stiffness k."""
    return replace(loop, phi=_bound(loop.phi, "k", k), linear=_bound(loop.linear, "k", k),
                   outputs=_bound(loop.outputs, "k", k), readings=_bound(loop.readings, "k", k),
                   command=_bound(loop.command, "k", k) if loop.command is not None else None,
                   reference=_bound(loop.reference, "k", k) if loop.reference is not None else None)


def _bound(f: ca.Function, name: str, value) -> ca.Function:
    """f with its input `name` the constant `value`."""
    names = [f.name_in(i) for i in range(f.n_in()) if f.name_in(i) != name]
    ins = [ca.MX.sym(n, f.sparsity_in(n)) for n in names]
    out = f.call({**dict(zip(names, ins)), name: ca.DM(np.asarray(value, float))})
    return ca.Function(f.name(), ins, [out[n] for n in f.name_out()], names, list(f.name_out()))


_PLANTS: dict = {}        # key → (the machines, the functions)
_PLANTS_KEPT = 16


def _kept(key, machines, make):
    """The cache of the plant functions: a loop built again on the same plant (the plane changes
    only the controller) reuses them and their CasADi derivatives. An entry keeps its machine
    objects alive, so their ids stay their own."""
    if key not in _PLANTS:
        if len(_PLANTS) >= _PLANTS_KEPT:
            _PLANTS.pop(next(iter(_PLANTS)))
        _PLANTS[key] = (machines, make())
    return _PLANTS[key][1]


def _plant_functions(plant, h: float, substeps: int, derivative: bool = False, integrator: str = "rk4"):
    """The plant's sample (with the external force) and outputs (and first its derivative)."""
    fns = _kept((id(plant.model), plant.params, h, substeps, integrator), plant.model,
                lambda: plant_functions(plant, h, substeps, external_force=True, integrator=integrator))
    return fns if derivative else fns[1:]


def _stiffness_functions(free, unit, h: float, substeps: int, integrator: str = "rk4"):
    """(sample(y, u, w, k), outputs(y, u, k)) of the machine pressing its plane at stiffness k:
    `free` without the plane, `unit` with it at k = 1. The contact force (E-27) is linear in k for
    k > 0 (Fn = max(k δⁿ (1 + λ δ̇), 0), Ft ∝ Fn), so k F₁(y), F₁ the unit plant's F_env at the touch
    point, is the force of the plant at k; added to w, it is applied where the contact acts, in
    every substep (E-28) of the integrator, as `plant_functions` applies the contact force."""
    def make():
        deriv, _, _ = _plant_functions(free, h, substeps, derivative=True, integrator=integrator)
        _, outputs1 = _plant_functions(unit, h, substeps)
        y, u, w, k = ca.SX.sym("y", free.size), ca.SX.sym("u", free.n), ca.SX.sym("w", 3), ca.SX.sym("k")
        zero = ca.SX.zeros(free.n)
        sub = ca.Function("plant_substep", [y, u, w, k], [casadi_step(
            integrator, lambda x: deriv(x, u, w + k * outputs1(x, zero)[2]), y, h,
            lambda x: ca.vertcat(*project(free, x)), state_scale(free))], {"cse": True})
        sym = [ca.MX.sym(nm, a.shape[0]) for nm, a in zip("yuwk", (y, u, w, k))]
        acc = sub.mapaccum(substeps)(sym[0], *[ca.repmat(a, 1, substeps) for a in sym[1:]])
        sample = ca.Function("plant_sample", sym, [acc[:, -1]], ["y", "u", "w", "k"], ["y_next"])
        out = list(outputs1(y, u))
        out[2] = k * out[2]
        outputs = ca.Function("plant_outputs", [y, u, k], out, ["y", "u", "k"], list(outputs1.name_out()))
        return sample, outputs
    return _kept(("k", id(free.model), free.params, unit.params, h, substeps, integrator), (free.model, unit.model),
                 make)


def _readings(ctrl, plant, outputs, k=None):
    """((y, w) → (q, dq, pa, pb, f_contact, χ): the step's sensor inputs and the tool point on the
    linear task axes, the components of w on those axes)."""
    y, w = ca.MX.sym("y", plant.size), ca.MX.sym("w", 3)
    p, _, F_env, _, _ = outputs(y, ca.DM.zeros(plant.n))
    q, dq, pa, pb = sensor_readings(ctrl, plant, y)
    axes = ctrl.model.spec.contact.axes
    F = -(F_env + w)
    f_contact = ca.vertcat(*[F["xyz".index(a)] if a in "xyz" else ca.MX(0) for a in axes])
    lin = ["xyz".index(a) for a in axes if a in "xyz"]
    args, names = ([y, w], ["y", "w"]) if k is None else ([y, w, k], ["y", "w", "k"])
    fn = ca.Function("readings", args, [q, dq, pa, pb, f_contact, p[lin]], names,
                     ["q", "dq", "pa", "pb", "f_contact", "p"])
    return fn, lin


def _names(ctrl, plant, free, delay) -> tuple:
    """Names of X's entries: the plant's (vdcgen.plant.layout), the controller's blocks, the delay slots."""
    joints = [j.name for j in ctrl.model.joints]
    out = plant.layout.names([j.name for j in plant.model.joints])
    block = {i: f"{b.name}[{i - b.start}]" if b.size > 1 else b.name
             for b in ctrl.layout.blocks for i in range(b.start, b.start + b.size)}
    out += [block[i] for i in free]
    out += [f"delayed_u{d + 1}[{j}]" for d in range(delay) for j in joints]
    return tuple(out)


def _parameters(layout) -> np.ndarray:
    """The controller state entries held constant: the clamped θ̂ blocks, `started`, the gains in
    use (a blend at rest, (E-46)) and the phase of estimated_friction's dither, held at its initial
    0, so that sin(2π·0/N) = 0: a periodic excitation has no equilibrium (E-63)."""
    held = set(layout.clamped()) | set(range(layout.size)[layout["started"]])
    for b in ("params_lag", "params_used", "dither_phase"):
        if layout.has(b):
            held |= set(range(layout.size)[layout[b]])
    return np.array(sorted(held), int)
