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
from ..plant.compiled import inputs_key, plant_functions, state_scale
from ..plant.integrator import casadi_step
from ..plant.runtime import values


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


_LOOPS: dict = {}         # the loop's structure → (what keeps the ids in the key alive, its graph)
_LOOPS_KEPT = 32


def build_loop(ctrl, plant, substeps: int, delay: int, frozen, step=None, unit=None, integrator: str = "rk4") -> Loop:
    """Φ of controller `ctrl` (vdcgen.controller.step.Controller; `step` its step function, if
    built already) and `plant` (a Plant with the linear model's parameters); `frozen` is the
    controller state with its parameters. With `unit`, the same machine pressing its plane at unit
    stiffness, `plant` is the machine without the plane and Φ takes the contact stiffness k as an
    input (`bind_stiffness`): one build for every k (`_stiffness_functions`). `integrator`: the
    plant's substep scheme, the scenario's (vdcgen.plant.integrator), as simulated.

    The graph and its derivatives are built once per structure in a process: the controller and
    its step, the plant's build (vdcgen.plant.compiled.inputs_key: everything but its runtime
    numbers θ_p, vdcgen.plant.runtime), the substeps, the delay, the frozen state; every plant of
    that structure (a study's draws of payload, friction, valves, oil, contact) binds its own θ_p
    into it (`bind_plant`)."""
    step = step or ctrl.step_function_at()
    h = ctrl.Ts / substeps
    machines = [p for p in (plant, unit) if p is not None]
    keys = [inputs_key(p, h, substeps, integrator) for p in machines]
    theta = np.concatenate([values(p) for p in machines])
    make = lambda: _graph(ctrl, plant, substeps, delay, frozen, step, unit, integrator, len(theta))   # noqa: E731
    if None in keys:                        # a plant that cannot be keyed: built for this call
        return bind_plant(make(), theta)
    key = (id(ctrl), id(step), *keys, substeps, delay, np.asarray(frozen, float).tobytes(), integrator)
    if key not in _LOOPS:
        if len(_LOOPS) >= _LOOPS_KEPT:
            _LOOPS.pop(next(iter(_LOOPS)))
        _LOOPS[key] = ((ctrl, step), make())
    return bind_plant(_LOOPS[key][1], theta)


def _graph(ctrl, plant, substeps: int, delay: int, frozen, step, unit, integrator: str, n_theta: int) -> Loop:
    """The loop of `build_loop` with θ_p (n_theta numbers: `plant`'s, then `unit`'s) an input of
    its functions."""
    n, Ts = ctrl.n, ctrl.Ts            # commands: one per controlled joint
    k = ca.MX.sym("k") if unit is not None else None
    theta = ca.MX.sym("theta", n_theta)
    if unit is None:
        plant_sample, plant_outputs = _plant_functions(plant, Ts / substeps, substeps, integrator=integrator)
        sample = lambda y, u, w: plant_sample(y, u, w, theta)     # noqa: E731
        outputs = lambda y, u: plant_outputs(y, u, theta)         # noqa: E731
    else:
        with_k, outputs_k = _stiffness_functions(plant, unit, Ts / substeps, substeps, integrator)
        sample = lambda y, u, w: with_k(y, u, w, k, theta)         # noqa: E731
        outputs = lambda y, u: outputs_k(y, u, k, theta)           # noqa: E731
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
    extra = ([] if k is None else [(k, "k")]) + [(theta, "theta")]
    readings, w_task = _readings(ctrl, plant, outputs, extra)
    q, dq, pa, pb, f_contact, p = readings(y, w, *[a for a, _ in extra])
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
    args, names = args + [a for a, _ in extra], names + [nm for _, nm in extra]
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
    yy, uu = ca.MX.sym("y", plant.size), ca.MX.sym("u", plant.n)
    outputs = ca.Function("outputs", [yy, uu, *[a for a, _ in extra]], outputs(yy, uu), ["y", "u", *[nm for _, nm in extra]],
                          ["p", "V", "F_env", "R", "effort"])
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


FUNCTIONS = ("phi", "linear", "outputs", "readings", "step", "command", "reference")    # the Loop's


def _bind(loop: Loop, name: str, value) -> Loop:
    """The loop with the input `name` of each of its functions that has one the constant `value`."""
    return replace(loop, **{f: _bound(getattr(loop, f), name, value) for f in FUNCTIONS
                            if getattr(loop, f) is not None and name in getattr(loop, f).name_in()})


def bind_params(loop: Loop, params) -> Loop:
    """The loop of `build_loop` with a params input, at one parameter vector: Φ, its linearisation
    and the step call the one build with `params` a constant (no graph is built again)."""
    return replace(_bind(loop, "params", params), frozen=_frozen_gains(loop, loop.frozen.copy(), params))


def bind_stiffness(loop: Loop, k: float) -> Loop:
    """The loop of `build_loop` with a stiffness input (`unit`), at the contact stiffness k."""
    return _bind(loop, "k", k)


def bind_plant(loop: Loop, theta) -> Loop:
    """The loop's graph at the plant's runtime parameters θ_p (vdcgen.plant.runtime)."""
    return _bind(loop, "theta", theta)


def _bound(f: ca.Function, name: str, value) -> ca.Function:
    """f with its input `name` the constant `value`."""
    names = [f.name_in(i) for i in range(f.n_in()) if f.name_in(i) != name]
    ins = [ca.MX.sym(n, f.sparsity_in(n)) for n in names]
    out = f.call({**dict(zip(names, ins)), name: ca.DM(np.asarray(value, float))})
    return ca.Function(f.name(), ins, [out[n] for n in f.name_out()], names, list(f.name_out()))


_PLANTS: dict = {}        # key → the functions
_PLANTS_KEPT = 16


def _kept(key, make):
    """The cache of the plant functions, by the plant's build (vdcgen.plant.compiled.inputs_key,
    θ_p an input): a loop built again on a plant of the same structure reuses them and their
    CasADi derivatives. A plant that cannot be keyed is built each time."""
    if None in key:
        return make()
    if key not in _PLANTS:
        if len(_PLANTS) >= _PLANTS_KEPT:
            _PLANTS.pop(next(iter(_PLANTS)))
        _PLANTS[key] = make()
    return _PLANTS[key]


def _plant_functions(plant, h: float, substeps: int, derivative: bool = False, integrator: str = "rk4"):
    """The plant's sample (with the external force) and outputs (and first its derivative), θ_p
    their last input."""
    fns = _kept((inputs_key(plant, h, substeps, integrator),),
                lambda: plant_functions(plant, h, substeps, external_force=True, integrator=integrator, runtime=True))
    return fns if derivative else fns[1:]


NOT_IN_K_THETA = [True, True, True, False, False]     # (y, u, w, k, θ): no derivative is taken in k or θ_p
OUTPUTS_NOT_IN_K_THETA = [True, True, False, False]   # (y, u, k, θ)


def _stiffness_functions(free, unit, h: float, substeps: int, integrator: str = "rk4"):
    """(sample(y, u, w, k, θ), outputs(y, u, k, θ)) of the machine pressing its plane at stiffness
    k: `free` without the plane, `unit` with it at k = 1, θ their runtime parameters (free's, then
    unit's). The contact force (E-27) is linear in k for k > 0 (Fn = max(k δⁿ (1 + λ δ̇), 0),
    Ft ∝ Fn), so k F₁(y), F₁ the unit plant's F_env at the touch point, is the force of the plant
    at k; added to w, it is applied where the contact acts, in every substep (E-28) of the
    integrator, as `plant_functions` applies the contact force."""
    def make():
        deriv, _, _ = _plant_functions(free, h, substeps, derivative=True, integrator=integrator)
        _, outputs1 = _plant_functions(unit, h, substeps)
        nf, nu = len(values(free)), len(values(unit))
        y, u, w, k = ca.SX.sym("y", free.size), ca.SX.sym("u", free.n), ca.SX.sym("w", 3), ca.SX.sym("k")
        theta = ca.SX.sym("theta", nf + nu)
        t_free, t_unit = theta[:nf], theta[nf:]
        zero = ca.SX.zeros(free.n)
        sub = ca.Function("plant_substep", [y, u, w, k, theta], [casadi_step(
            integrator, lambda x: deriv(x, u, w + k * outputs1(x, zero, t_unit)[2], t_free), y, h,
            lambda x: ca.vertcat(*project(free, x)), state_scale(free))], {"cse": True, "is_diff_in": NOT_IN_K_THETA})
        sym = [ca.MX.sym(nm, a.shape[0]) for nm, a in zip(("y", "u", "w", "k", "theta"), (y, u, w, k, theta))]
        acc = sub.mapaccum(substeps)(sym[0], *[ca.repmat(a, 1, substeps) for a in sym[1:]])
        sample = ca.Function("plant_sample", sym, [acc[:, -1]], ["y", "u", "w", "k", "theta"], ["y_next"],
                             {"is_diff_in": NOT_IN_K_THETA})
        out = list(outputs1(y, u, t_unit))
        out[2] = k * out[2]
        outputs = ca.Function("plant_outputs", [y, u, k, theta], out, ["y", "u", "k", "theta"],
                              list(outputs1.name_out()), {"is_diff_in": OUTPUTS_NOT_IN_K_THETA})
        return sample, outputs
    return _kept(("k", inputs_key(free, h, substeps, integrator), inputs_key(unit, h, substeps, integrator)), make)


def _readings(ctrl, plant, outputs, extra):
    """((y, w, *extra) → (q, dq, pa, pb, f_contact, χ): the step's sensor inputs and the tool point
    on the linear task axes, the components of w on those axes); `extra`: (symbol, name) of the
    further inputs `outputs` reads (k, θ_p)."""
    y, w = ca.MX.sym("y", plant.size), ca.MX.sym("w", 3)
    p, _, F_env, _, _ = outputs(y, ca.DM.zeros(plant.n))
    q, dq, pa, pb = sensor_readings(ctrl, plant, y)
    axes = ctrl.model.spec.contact.axes
    F = -(F_env + w)
    f_contact = ca.vertcat(*[F["xyz".index(a)] if a in "xyz" else ca.MX(0) for a in axes])
    lin = ["xyz".index(a) for a in axes if a in "xyz"]
    args, names = [y, w, *[a for a, _ in extra]], ["y", "w", *[nm for _, nm in extra]]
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
