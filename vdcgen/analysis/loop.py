"""The sampled-data closed loop as one map Φ: X_k → X_k+1 (E-32), built in CasADi (docs/zwidth.md).

    X = [y, x_c, u_1 … u_d]     the plant state, the controller state without its parameters
                                (vdcgen.analysis.linearisation), the d commands still in the delay
    sensors   q, q̇ of the plant (or piston x, ẋ with joint_sensors: pistons), pa, pb, and
              f_contact = −(F_env + w): ideal, no noise or quantisation
    control   the emitted step (vdcgen.controller.step) at χ_d, χ̇_d = χ̈_d = 0 and the spec's f_d
    delay     u_1 acts over this sample; the new command enters at the back (d = 0: it acts at once)
    plant     the simulator's sample (vdcgen.plant.compiled): RK4 substeps over Ts, command held

w is a force of the outside on the tool point (base X, Y): the plant feels it and the force
sensor reads it. A = ∂Φ/∂X, B = ∂Φ/∂w and C = ∂χ/∂X are exact CasADi derivatives.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..dynamics.cylinder import lever, piston_position
from ..plant.compiled import plant_functions


@dataclass
class Loop:
    phi: ca.Function          # (X, w, χ_d) → X⁺
    linear: ca.Function       # (X, w, χ_d) → (X⁺, A, B, χ, C)
    outputs: ca.Function      # plant outputs (p_G, v_G, F_env, f_p) of y
    readings: ca.Function     # (y, w) → the step's sensor inputs (q, dq, pa, pb, f_contact) and p_G
    step: ca.Function         # the controller step, as emitted
    parts: dict               # "plant", "controller", "delay" → slice of X
    free: np.ndarray          # controller state entries carried in X
    frozen: np.ndarray        # the whole controller state, parameters included
    n: int                    # commands (one per joint)
    Ts: float
    f_d: np.ndarray           # the spec's desired contact force
    started: int              # index of `started` in the controller state
    names: tuple              # a name for every entry of X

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
    """(q_m, q̇_m, pa, pb) as the ideal sensors give them: joint angles, or piston x, ẋ."""
    n = plant.n
    q, dq = y[:n], y[n:2 * n]
    if ctrl.model.spec.control.joint_sensors == "pistons":
        links = [c.linkage for c in plant.cylinders]
        q, dq = (ca.vertcat(*[piston_position(k, q[i]) for i, k in enumerate(links)]),
                 ca.vertcat(*[lever(k, q[i]) * dq[i] for i, k in enumerate(links)]))
    pa = ca.vertcat(*[y[2 * n + 4 * k + 2] for k in range(n)])
    pb = ca.vertcat(*[y[2 * n + 4 * k + 3] for k in range(n)])
    return q, dq, pa, pb


def build_loop(ctrl, plant, substeps: int, delay: int, frozen, step=None) -> Loop:
    """Φ of controller `ctrl` (vdcgen.controller.step.Controller; `step` its step function, if
    built already) and `plant` (a Plant with the linear model's parameters); `frozen` is the
    controller state with its parameters."""
    n, Ts = plant.n, ctrl.Ts
    sample, outputs = _plant_functions(plant, Ts / substeps, substeps)
    step = step or ctrl.step_function()
    free = np.setdiff1d(np.arange(ctrl.layout.size), _parameters(ctrl.layout))
    ny, nc = plant.size, len(free)
    X, w, chi_d = ca.MX.sym("X", ny + nc + n * delay), ca.MX.sym("w", 2), ca.MX.sym("chi_d", ctrl.m)
    y, xc_free, pending = X[:ny], X[ny:ny + nc], X[ny + nc:]
    E = np.zeros((ctrl.layout.size, nc))
    E[free, np.arange(nc)] = 1.0
    fixed = np.array(frozen, float)
    fixed[free] = 0.0
    xc = ca.mtimes(ca.DM(E), xc_free) + ca.DM(fixed)
    readings = _readings(ctrl, plant, outputs)
    q, dq, pa, pb, f_contact, p = readings(y, w)
    zero = ca.DM.zeros(ctrl.m)
    f_d = ca.DM(np.array(ctrl.model.spec.impedance.f_d, float))
    res = dict(zip(step.name_out(), step(xc, chi_d, zero, zero, f_d, q, dq, pa, pb, f_contact)))
    u_new = res["u"]
    u_act = pending[:n] if delay else u_new
    queue = ca.vertcat(pending[n:], u_new) if delay else ca.MX(0, 1)
    X_next = ca.vertcat(sample(y, u_act, w), res["state_next"][free.tolist()], queue)
    parts = {"plant": slice(0, ny), "controller": slice(ny, ny + nc), "delay": slice(ny + nc, ny + nc + n * delay)}
    args, names = [X, w, chi_d], ["X", "w", "chi_d"]
    phi = ca.Function("Phi", args, [X_next], names, ["X_next"])
    AB = ca.jacobian(X_next, ca.vertcat(X, w))          # one pass of the graph for A and B
    linear = ca.Function("Phi_linear", args, [X_next, AB[:, :X.shape[0]], AB[:, X.shape[0]:], p, ca.jacobian(p, X)],
                         names, ["X_next", "A", "B", "chi", "C"])
    return Loop(phi, linear, outputs, readings, step, parts, free, np.array(frozen, float), n, Ts,
                np.array(f_d).ravel(), ctrl.layout["started"].start, _names(ctrl, plant, free, delay))


_PLANTS: dict = {}        # (machine, params, h, substeps) → (machine, sample, outputs)
_PLANTS_KEPT = 16


def _plant_functions(plant, h: float, substeps: int):
    """The plant's sample (with the external force) and outputs, cached: a loop built again on the
    same plant (the plane changes only the controller) reuses them and their CasADi derivatives.
    The cache keeps the machine object alive, so its id stays its own."""
    key = (id(plant.model), plant.params, h, substeps)
    if key not in _PLANTS:
        if len(_PLANTS) >= _PLANTS_KEPT:
            _PLANTS.pop(next(iter(_PLANTS)))
        _, sample, outputs = plant_functions(plant, h, substeps, external_force=True)
        _PLANTS[key] = (plant.model, sample, outputs)
    return _PLANTS[key][1:]


def _readings(ctrl, plant, outputs) -> ca.Function:
    """(y, w) → (q, dq, pa, pb, f_contact, p_G): the step's sensor inputs and the tool point."""
    y, w = ca.MX.sym("y", plant.size), ca.MX.sym("w", 2)
    p, _, F_env, _ = outputs(y)
    q, dq, pa, pb = sensor_readings(ctrl, plant, y)
    return ca.Function("readings", [y, w], [q, dq, pa, pb, -(F_env + w), p], ["y", "w"],
                       ["q", "dq", "pa", "pb", "f_contact", "p"])


def _names(ctrl, plant, free, delay) -> tuple:
    """Names of X's entries: plant (q, dq per joint; spool, spool rate, pa, pb per cylinder), the
    controller's blocks, the delay slots."""
    joints = [j.name for j in ctrl.model.joints]
    out = [f"q[{j}]" for j in joints] + [f"dq[{j}]" for j in joints]
    out += [f"{v}[{c.name}]" for c in plant.cylinders for v in ("spool", "spool_rate", "pa", "pb")]
    block = {i: f"{b.name}[{i - b.start}]" if b.size > 1 else b.name
             for b in ctrl.layout.blocks for i in range(b.start, b.start + b.size)}
    out += [block[i] for i in free]
    out += [f"delayed_u{d + 1}[{j}]" for d in range(delay) for j in joints]
    return tuple(out)


def _parameters(layout) -> np.ndarray:
    """The controller state entries held constant: the clamped θ̂ blocks and `started`."""
    return np.array(sorted(set(layout.clamped()) | set(range(layout.size)[layout["started"]])), int)
