"""The machine of vdcgen.plant.machine, built from the same laws in CasADi, emitted as C, integrated in C.

`Plant.derivative` (Pinocchio ABA + the numpy laws) costs ≈ 0.2 ms a call and the loop needs 48
calls per 3 ms sample. This module builds the same machine from the same functions, called with
CasADi SX arguments, and emits one C function per sample:

    plant_sample(y, u) → y_next          `substeps` substeps of h (RK4, or ROS2: vdcgen.plant.integrator),
                                         projection after each (E-28)
    plant_outputs(y, u) → (p_G, V_G, F_env, R_G, effort)
    plant_derivative(y, u) → ẏ           (for the tests)

With `external_force=True`, `plant_functions` gives sample(y, u, w) and derivative(y, u, w) instead:
w is a force [N] of the outside on the tool point (base axes, 3), added to the contact force. The
closed-loop analysis (vdcgen.analysis) loads the machine with it; the simulator does not.

The actuators, stops and their composition are vdcgen.plant.actuation's, each actuator by its kind
(vdcgen.plant.actuators: cylinders (E-38), (E-13)-(E-18), motors (E-54), ideal actuators (E-36), end
stops (E-37)), the contact (E-27), and RK4 with the projection (E-28).
The rigid body is vdcgen.plant.rnea, Newton–Euler over the Pinocchio model, tested against
`pinocchio.aba`. Only Stribeck/Tustin friction (the plant default) is built; joint models other
than revolute/prismatic about a fixed axis raise NotImplementedError (the loop then needs the
Python plant, `backend="python"`).

The C source is kept in `$VDCGEN_CACHE/sim-plant` (else ~/.cache/vdcgen/sim-plant) under a key of
what it is made from (`inputs_key`), its content hash recorded and checked before use, so a plant
built before is neither derived nor generated again (else named by its text's hash and compared
with the text); its library is the harness's, verified by hash.
"""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import os
import pickle
from importlib import metadata
from pathlib import Path

import casadi as ca
import numpy as np
from scipy.optimize import approx_fprime

from .. import caches
from ..source_hash import sources_sha256
from ..harness import Harness
from ..output_paths import atomic_write
from .actuation import actuator_efforts, joint_efforts, project
from .contact import contact_force
from .integrator import casadi_step
from .rnea import Rnea
from .runtime import keyed, symbolic, values



def _is_kept(src: Path, text: str) -> bool:
    """The kept C source is this plant's text (its name carries the text's hash; an edited or
    truncated file, or a symlink, is reported in one line and written again)."""
    if not os.path.lexists(src):
        return False
    try:
        if caches.read_bytes(src) == text.encode():
            return True
    except OSError:
        pass
    caches.warning(f"cached compiled plant C {src} is not the plant's source (edited, truncated or a "
                   "symlink); discarded, writing it again")
    src.unlink(missing_ok=True)
    return False


def _tool(plant, rnea, q, dq, fid=None):
    """(p_G, R_G, V_G, J_lin): the tool point (or the frame fid), its rotation, [v; ω] and the
    linear Jacobian in q."""
    p, R = rnea.frame_placement(q, plant.fid if fid is None else fid)
    J = ca.jacobian(p, q)
    dR = ca.reshape(ca.jtimes(ca.vec(R), q, dq), 3, 3)
    W = ca.mtimes(dR, R.T)                                  # ω× = Ṙ Rᵀ
    return p, R, ca.vertcat(ca.mtimes(J, dq), 0.5 * ca.vertcat(W[2, 1] - W[1, 2], W[0, 2] - W[2, 0],
                                                                W[1, 0] - W[0, 1])), J


def _derivative(plant, rnea, y, u, w=None):
    """ẏ of the machine: the actuators' and stops' efforts and rates, contact (plus the external
    force w, if given), and Newton–Euler (module docstring)."""
    n = plant.n
    q, dq = y[:n], y[n:2 * n]
    p, _, V, J = _tool(plant, rnea, q, dq, plant.tid)              # the touch point ({G} unless given)
    F = contact_force(plant.contact, p, V[:3])                                            # (E-27)
    if w is not None:
        F = F + w
    tau, rates = joint_efforts(plant, y, u, q, dq)                 # (E-38), (E-13)-(E-18), (E-54), (E-36), (E-37)
    ddq = rnea.forward_dynamics(q, dq, ca.vertcat(*tau) + ca.mtimes(J.T, F))
    return ca.vertcat(dq, ddq, *rates)


def _outputs(plant, rnea, y, u):
    """(p_G, V_G, F_env, R_G, effort), as `Plant.outputs`."""
    n = plant.n
    p, R, V, _ = _tool(plant, rnea, y[:n], y[n:2 * n])
    pt, _, Vt, _ = (p, R, V, None) if plant.tid == plant.fid else _tool(plant, rnea, y[:n], y[n:2 * n], plant.tid)
    return [p, V, contact_force(plant.contact, pt, Vt[:3]), ca.vec(R), ca.vertcat(*actuator_efforts(plant, y, u))]


PRESSURE_SCALE = 1.0e7          # Pa: a chamber pressure's typical magnitude (the other states: 1)


def state_scale(plant) -> np.ndarray:
    """The states' typical magnitudes: 1 for angles, rates and spools, PRESSURE_SCALE for the
    chamber pressures (ROS2's equilibrated solve; the stiffest mode's state)."""
    scale = np.ones(plant.size)
    for side in (0, 1):
        scale[plant.layout.pressure_indices(side)] = PRESSURE_SCALE
    return scale


def plant_functions(plant, h: float, substeps: int, name: str = "plant", external_force: bool = False,
                    integrator: str = "rk4", runtime: bool = False):
    """CasADi Functions (derivative, sample, outputs) of `plant` (a vdcgen.plant.machine.Plant);
    with `external_force`, derivative and sample take the force w on the tool point as a third input.
    `integrator`: the substep's scheme (vdcgen.plant.integrator: "rk4" or "ros2"). With `runtime`,
    every function takes the plant's runtime parameters θ_p (vdcgen.plant.runtime) as its last
    input, `theta`, in place of those constants."""
    y, u, w = ca.SX.sym("y", plant.size), ca.SX.sym("u", plant.n), ca.SX.sym("w", 3)
    args, names = ([y, u, w], ["y", "u", "w"]) if external_force else ([y, u], ["y", "u"])
    outs, out_names = [y, u], ["y", "u"]
    diff = {}                    # no derivative is ever taken in θ_p: CasADi's Jacobians leave it out
    rnea = Rnea(plant.pin)
    if runtime:
        plant, theta, bodies = symbolic(plant)
        rnea = Rnea(plant.pin, bodies)
        args, names, outs, out_names = args + [theta], names + ["theta"], outs + [theta], out_names + ["theta"]
        diff = {"is_diff_in": [True] * (len(args) - 1) + [False]}
    cse = {"cse": True, **diff}  # the laws share subexpressions (the lever, the clipped spool): once each
    dy = _derivative(plant, rnea, y, u, w if external_force else None)
    deriv = ca.Function(f"{name}_derivative", args, [dy], names, ["dy"], cse)
    step = casadi_step(integrator, lambda x: deriv(x, *args[1:]), y, h,
                       lambda x: ca.vertcat(*project(plant, x)), state_scale(plant))               # (E-28)
    sub = ca.Function(f"{name}_substep", args, [step], cse)
    sym = [ca.MX.sym(nm, a.shape[0]) for nm, a in zip(names, args)]
    acc = sub.mapaccum(substeps)(sym[0], *[ca.repmat(a, 1, substeps) for a in sym[1:]])
    sample = ca.Function(f"{name}_sample", sym, [acc[:, -1]], names, ["y_next"], diff)
    outputs = ca.Function(f"{name}_outputs", outs, _outputs(plant, rnea, y, u), out_names,
                          ["p", "V", "F_env", "R", "effort"], {"is_diff_in": [True, True, False]} if runtime else {})
    return deriv, sample, outputs


def _source(plant, h: float, substeps: int, integrator: str) -> str:
    """The plant's C: its derivative, sample and outputs."""
    cg = ca.CodeGenerator("vdcgen_sim_plant.c", {"with_header": False, "casadi_int": "long long int"})
    for f in plant_functions(plant, h, substeps, integrator=integrator, runtime=True):
        cg.add(f)
    return cg.dump()


@functools.lru_cache(maxsize=1)
def _pin_version() -> str:
    """The installed Pinocchio's version (importlib.metadata reads it from disk: 1.5 ms a call)."""
    return metadata.version("pin")


NOT_IN_THE_C = ("sensors", "overrides", "spec_name")    # PlantParams fields the compiled plant never reads


def inputs_key(plant, h: float, substeps: int, integrator: str) -> str | None:
    """A key of everything the plant's C is made from: vdcgen's sources, the CasADi and Pinocchio
    versions, the plant's parameters and its rigid body without their runtime numbers θ_p
    (vdcgen.plant.runtime.keyed; pickled: equal bytes, equal content), its frames and joints, h,
    the substeps and the integrator. None when they cannot be pickled."""
    try:
        params, pm = keyed(plant)
        machine = dataclasses.replace(params, **{f: None for f in NOT_IN_THE_C})   # not in the plant's C
        parts = [pickle.dumps(machine, protocol=4), pickle.dumps(pm, protocol=4)]
    except Exception:                               # noqa: BLE001 (anything unpicklable: not keyed)
        return None
    h_ = hashlib.sha256(b"vdcgen-sim-plant-3\0" + sources_sha256().encode() + ca.__version__.encode()
                        + _pin_version().encode())
    for part in parts + [repr((plant.fid, plant.tid, plant.controlled.tolist(), plant.passive.tolist(), plant.n,
                               plant.size, float(h).hex(), int(substeps), integrator)).encode()]:
        h_.update(b"%d:" % len(part) + part)
    return h_.hexdigest()[:24]


class CompiledPlant:
    """The C plant: `.sample(y, u)` → y after one controller period, `.outputs(y, u)` → (p, V, F,
    R, effort), `.derivative(y, u)` (for tests), `.stiffest_mode(y, u)`.

    Its C source is kept under a key of everything it is made from (`inputs_key`: vdcgen's
    sources, the CasADi and Pinocchio versions, the plant's parameters and rigid body, h, the
    substeps, the integrator), its content hash recorded beside it and checked before use
    (vdcgen.caches): a run of a plant built before neither derives nor generates it again. A plant
    whose inputs cannot be keyed is kept under its text's hash, compared with the text."""

    def __init__(self, plant, h: float, substeps: int, cache_dir: Path | None = None, integrator: str = "rk4"):
        self.plant, self.h, self.substeps, self.integrator = plant, h, substeps, integrator
        folder = Path(cache_dir) if cache_dir else caches.directory("sim-plant")
        key = inputs_key(plant, h, substeps, integrator)
        src = folder / f"plant_{key}.c" if key else None
        if src is None or not caches.verified(src, "compiled plant C"):
            text = _source(plant, h, substeps, integrator)
            digest = hashlib.sha256(text.encode()).hexdigest()
            if src is None:
                src = folder / f"plant_{digest[:16]}.c"
                if not _is_kept(src, text):         # atomic: concurrent runs may write it at once
                    atomic_write(src, text, "the compiled plant's C source")
            else:
                caches.seal(src, digest)
                atomic_write(src, text, "the compiled plant's C source")
        self.source = src
        hns = Harness.from_sources([src])
        self._deriv, self._sample, self._out = hns["plant_derivative"], hns["plant_sample"], hns["plant_outputs"]
        self.theta = values(plant)                 # θ_p: written once into every function's input
        for f in (self._deriv, self._sample, self._out):
            f.nz_in[-1][:] = self.theta

    @property
    def sample_function(self):
        """The loaded `plant_sample` (vdcgen.harness CFunction: its buffers nz_in, nz_out, call_raw)."""
        return self._sample

    @property
    def outputs_function(self):
        """The loaded `plant_outputs` (vdcgen.harness CFunction)."""
        return self._out

    def sample(self, y, u) -> np.ndarray:
        out = np.empty(self.plant.size)
        self._sample.call_into([y, u, self.theta], [out])
        return out

    def outputs(self, y, u):
        outs = [np.zeros(3), np.zeros(6), np.zeros(3), np.zeros(9), np.zeros(self.plant.n)]
        self._out.call_into([y, u, self.theta], outs)
        return outs

    def stiffest_mode(self, y, u) -> tuple[float, int]:
        """(|λ|, the state entry it lives in): the largest magnitude of a decaying eigenvalue (Re λ < 0)
        of ∂ẏ/∂y at (y, u), the plant linearised there (scipy's forward differences of the compiled
        derivative, each entry's step √ε·max(|y_i|, 1); numpy's eigenvalues), and the entry of y its
        eigenvector is largest in, in units of `state_scale`; (nan, −1) where the derivative is not
        finite, (0, −1) without a decaying mode. An explicit integrator's h·|λ| must stay inside its
        stability region (RK4: about 2.8)."""
        y = np.asarray(y, float)
        step = np.sqrt(np.finfo(float).eps) * np.maximum(np.abs(y), 1.0)
        J = approx_fprime(y, lambda x: self.derivative(x, u), step)
        if not np.isfinite(J).all():
            return float("nan"), -1
        values, vectors = np.linalg.eig(J)
        decaying = np.nonzero(values.real < 0.0)[0]       # a growing mode is the machine's, not the scheme's
        if not len(decaying):
            return 0.0, -1
        i = decaying[int(np.argmax(np.abs(values[decaying])))]
        return float(abs(values[i])), int(np.argmax(np.abs(vectors[:, i]) / state_scale(self.plant)))

    def derivative(self, y, u) -> np.ndarray:
        return np.asarray(self._deriv(y, u, self.theta)[0], float).ravel()
