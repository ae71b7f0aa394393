"""The machine of vdcgen.plant.machine, built from the same laws in CasADi, emitted as C, integrated in C.

`Plant.derivative` (Pinocchio ABA + the numpy laws) costs ≈ 0.2 ms a call and the loop needs 48
calls per 3 ms sample. This module builds the same machine from the same law functions, called
with CasADi SX arguments, and emits one C function per sample:

    plant_sample(y, u) → y_next          `substeps` RK4 substeps of h, projection after each (E-28)
    plant_outputs(y)   → (p_G, v_G, F_env, f_p)
    plant_derivative(y, u) → ẏ           (for the tests)

With `external_force=True`, `plant_functions` gives sample(y, u, w) and derivative(y, u, w) instead:
w is a force [N] of the outside on the tool point (base X, Y), added to the contact force. The
closed-loop analysis (vdcgen.analysis) loads the machine with it; the simulator does not.

The laws are those of vdcgen.plant, each written once over vdcgen.mathops: the cylinder linkage
(E-10), (E-11), the valve (E-13)-(E-15), the chambers (E-16), the piston force (E-17), friction
(E-18), contact (E-27), and RK4 with the projection (E-28). The rigid body is vdcgen.plant.rnea,
Newton–Euler over the Pinocchio model, tested against `pinocchio.aba`. Only Stribeck/Tustin
friction (the plant default) is built; joint models other than revolute/prismatic about a fixed
axis raise NotImplementedError (the loop then needs the Python plant, `backend="python"`).
"""
from __future__ import annotations

import hashlib
from pathlib import Path

import casadi as ca
import numpy as np

from ..dynamics.cylinder import joint_effort, piston_force, piston_position, piston_velocity
from ..harness import Harness
from ..output_paths import atomic_write
from .contact import contact_force
from .hydraulic_actuator import actuator_rates, project_cylinder
from .integrator import rk4_step
from .rnea import Rnea

_CACHE = Path.home() / ".cache" / "vdcgen" / "sim-plant"


def _cylinder_state(plant, y, k):
    """The components (s, ṡ, pa, pb) of cylinder k in the state y = [θ, θ̇, z]."""
    i = 2 * plant.n + 4 * k
    return tuple(y[i + j] for j in range(4))


def _project(plant, y):
    """Π of (E-28) on the whole state: every cylinder's stroke and pressure limits."""
    parts = [y[:2 * plant.n]]
    for k, c in enumerate(plant.cylinders):
        parts += project_cylinder(c, _cylinder_state(plant, y, k))
    return ca.vertcat(*parts)


def _tool(plant, rnea, q, dq):
    """(p_G, v_G, J_G): the tool point's base X, Y, its velocity and their Jacobian in q."""
    p = rnea.frame_position(q, plant.fid)[:2]
    J = ca.jacobian(p, q)
    return p, ca.mtimes(J, dq), J


def _derivative(plant, rnea, y, u, w=None):
    """ẏ of the machine: the cylinders' rates and forces, contact (plus the external force w, if
    given), and Newton–Euler (module docstring)."""
    n = plant.n
    q, dq = y[:n], y[n:2 * n]
    p, v, J = _tool(plant, rnea, q, dq)
    F = contact_force(plant.contact, p, v)                                                # (E-27)
    if w is not None:
        F = F + w
    dz, tau = [], []
    for k, c in enumerate(plant.cylinders):
        x, xdot = piston_position(c.linkage, q[k]), piston_velocity(c.linkage, q[k], dq[k])   # (E-10), (E-11)
        rates, f = actuator_rates(c, _cylinder_state(plant, y, k), u[k], x, xdot)           # (E-13)-(E-18)
        dz += rates
        tau.append(joint_effort(c.linkage, q[k], f))                                         # (E-11)
    ddq = rnea.forward_dynamics(q, dq, ca.vertcat(*tau) + ca.mtimes(J.T, F))
    return ca.vertcat(dq, ddq, *dz)


def _outputs(plant, rnea, y):
    """(p_G, v_G, F_env, f_p), as `Plant.outputs`: tool point, contact force (E-27), piston forces (E-17)."""
    n = plant.n
    p, v, _ = _tool(plant, rnea, y[:n], y[n:2 * n])
    fp = []
    for k, c in enumerate(plant.cylinders):
        _, _, pa, pb = _cylinder_state(plant, y, k)
        fp.append(piston_force(c.chambers.Aa, c.chambers.Ab, pa, pb))
    return [p, v, contact_force(plant.contact, p, v), ca.vertcat(*fp)]


def plant_functions(plant, h: float, substeps: int, name: str = "plant", external_force: bool = False):
    """CasADi Functions (derivative, sample, outputs) of `plant` (a vdcgen.plant.machine.Plant);
    with `external_force`, derivative and sample take the force w on the tool point as a third input."""
    rnea = Rnea(plant.pin)
    y, u, w = ca.SX.sym("y", plant.size), ca.SX.sym("u", plant.n), ca.SX.sym("w", 2)
    args, names = ([y, u, w], ["y", "u", "w"]) if external_force else ([y, u], ["y", "u"])
    cse = {"cse": True}          # the laws share subexpressions (the lever, the clipped spool): once each
    dy = _derivative(plant, rnea, y, u, w if external_force else None)
    deriv = ca.Function(f"{name}_derivative", args, [dy], names, ["dy"], cse)
    step = rk4_step(lambda x: deriv(x, *args[1:]), y, h, lambda x: _project(plant, x))   # (E-28)
    sub = ca.Function(f"{name}_substep", args, [step], cse)
    sym = [ca.MX.sym(nm, a.shape[0]) for nm, a in zip(names, args)]
    acc = sub.mapaccum(substeps)(sym[0], *[ca.repmat(a, 1, substeps) for a in sym[1:]])
    sample = ca.Function(f"{name}_sample", sym, [acc[:, -1]], names, ["y_next"])
    outputs = ca.Function(f"{name}_outputs", [y], _outputs(plant, rnea, y), ["y"], ["p", "v", "F_env", "f_p"])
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
        src = (Path(cache_dir) if cache_dir else _CACHE) / f"plant_{key}.c"
        if not src.exists():                       # atomic: concurrent runs may write it at once
            atomic_write(src, text, "the compiled plant's C source")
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
