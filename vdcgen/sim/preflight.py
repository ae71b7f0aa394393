"""Everything a closed-loop run needs, checked before anything is compiled (`prepare`).

A spec and a scenario that `vdcgen simulate` cannot run give one SpecError (exit 2) in well under
a second, naming the file, line and key that is at fault:

1. the spec loads, and is one this simulator can run (`check_simulable`): an actuator on every
   moving joint (a hydraulic cylinder or an ideal source, mixed as the spec has them), a contact
   frame and an impedance section; the scenario's vectors have one entry per task axis;
2. the controller's spec, with the scenario's `spec_overrides` and `force` merged in
   (vdcgen.sim.overrides), parses; its errors point at the scenario;
3. the plant overrides (`plant`, `contact`, `surface`, `seed`, `noise`) are valid; their errors
   point at the scenario;
4. the run fits the budgets: at least one sample (duration >= Ts) and at most MAX_SAMPLES
   controller samples, a substep of at most Ts and at most MAX_PLANT_STEPS plant substeps, and
   a sample rate whose Nyquist frequency lies above the oscillation detector's band edge; the
   injected sensor faults and retunes (vdcgen.sim.injection) address inputs and parameter blocks
   the controller's step has, within the run;
5. the start pose: Newton's inverse kinematics reaches the scenario's `start` on every task axis,
   the orientation by its SO(3) logarithm (residual at most START_TOLERANCE m or rad), within the
   joint limits, and the actuators can hold the machine at rest there (chamber pressures inside
   their limits, gravity torques within the ideal actuators' effort limits).
"""
from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

from .. import caches
from ..errors import SpecError, shown
from ..guards import read_text
from ..model import Model
from ..output_paths import atomic_write
from ..plant import KINDS, HoldingError, plant_params_from_spec
from ..plant.params import PlantParams
from ..spec import Spec, load_spec
from ..spec.parse import parse_spec_data
from ..spec.yaml_loader import load_yaml
from . import injection, oscillation, overrides
from ..plant.machine import Plant
from .scenario import Scenario

MAX_SAMPLES = 200_000          # controller samples of one run (the time series is kept in memory)
MAX_PLANT_STEPS = 10_000_000   # RK4 substeps of one run (about a minute of the compiled plant)
START_TOLERANCE = 1e-6         # m, inverse-kinematics residual at the start pose


@dataclass
class Setup:
    """A checked run: the controller's spec (and the file it was written to), the plant, its start."""
    controller_spec: Spec
    controller_spec_path: Path
    plant_spec: Spec
    plant_model: Model
    params: PlantParams
    plant: Plant
    q0: np.ndarray
    y0: np.ndarray
    samples: int
    substeps: int
    scenario: Scenario
    injections: tuple = ()        # vdcgen.sim.injection.Event, by first sample


def prepare(spec_path, scenario: Scenario, work_dir: Path | None = None) -> Setup:
    """Steps 1-5 of the module docstring, in that order; nothing is compiled. `Setup.scenario` is
    the scenario bound to the spec's task axes and gravity (Scenario.bind)."""
    pspec = load_spec(spec_path, load=_spec_tree)      # the tree merged_spec reads again (≈ 0.08 s)
    check_simulable(pspec)
    scenario = bind(scenario, pspec)
    cspec, cspec_path = controller_spec(spec_path, scenario, work_dir)
    if cspec_path != Path(spec_path):
        _check_controller_matches(cspec, pspec, scenario)
    params = plant_params(pspec, scenario)
    samples, substeps = run_size(pspec, scenario)
    events = injections(scenario, cspec, samples)
    pmodel = Model(pspec, whole=True)                  # every joint: the passive ones too
    plant = Plant(pmodel, params)
    q0 = start_pose(plant, pmodel, scenario)
    scenario = joint_path_reference(scenario, plant, q0)
    y0 = rest_state(plant, q0, scenario)
    return Setup(cspec, cspec_path, pspec, pmodel, params, plant, q0, y0, samples, substeps, scenario, events)


# ------------------------------------------------------------------ 1. the spec
def check_simulable(spec: Spec) -> None:
    """A spec the closed loop can run (module docstring, 1)."""
    # a moving joint without an actuator is passive, below {G} (the spec's check): the plant swings it
    if spec.contact is None:
        raise spec.error("contact", "the spec has no contact section; vdcgen simulate drives a contact "
                         "frame along the scenario's path", "contact: {frame: ..., axes: [x, y]}")
    if spec.impedance is None:
        raise spec.error("impedance", "the spec has no impedance section; the controller needs one",
                         "an impedance section (D_d, K_d)")


def bind(scenario: Scenario, spec: Spec) -> Scenario:
    """The scenario on the spec's task axes: its vectors must have one entry per axis."""
    axes = tuple(spec.contact.axes)
    if len(scenario.start) != len(axes):
        raise scenario.error("start", f"has {len(scenario.start)} entries, but the spec's task has "
                             f"{len(axes)} axes {list(axes)}", f"{len(axes)} numbers: the start on {', '.join(axes)}")
    return scenario.bind(axes, spec.gravity, spec.impedance.f_d if spec.impedance else None)


# ------------------------------------------------------------------ 2. the controller's spec
def controller_spec(spec_path, scenario: Scenario, work_dir: Path | None = None) -> tuple[Spec, Path]:
    """The spec the controller is compiled from: the spec itself, or (with `spec_overrides` or a
    `force` choice) the merged variant, written to `work_dir` (default $VDCGEN_CACHE/sim-specs, else ~/.cache/vdcgen/sim-specs)
    as the record of what was compiled. Errors point at the scenario."""
    spec_path = Path(spec_path)
    if not scenario.spec_overrides and scenario.force == "spec":
        return load_spec(spec_path), spec_path
    spec, variant, out = merged_spec(spec_path, scenario, work_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(out, f"# generated by vdcgen.sim from {spec_path} and {scenario.file or scenario.name}\n" + variant,
                 "the controller spec variant")          # parallel runs may write it at once
    return spec, out


def merged_spec(spec_path, scenario: Scenario, work_dir: Path | None = None) -> tuple[Spec, str, Path]:
    """(Spec, YAML text, the path it would be written to) of the spec with the scenario's
    `spec_overrides` and `force` merged in; nothing is written. Errors point at the scenario."""
    spec_path = Path(spec_path)
    text, _ = read_text(spec_path, "a YAML spec")
    origins: dict = {}
    merged = overrides.merge(_spec_tree(text, str(spec_path)), dict(scenario.spec_overrides), scenario, origins)
    if scenario.force != "spec":
        merged = overrides.merge(merged, {"contact": {"force": scenario.force}}, scenario, origins)
        origins["contact.force"] = "force"
    variant = yaml.safe_dump(overrides.plain(merged), sort_keys=False)
    key = hashlib.sha256(variant.encode()).hexdigest()[:12]
    out = (Path(work_dir) if work_dir else caches.directory("sim-specs")) / f"{spec_path.stem}-{key}.yaml"
    try:
        spec = parse_spec_data(merged, str(out), default_name=spec_path.stem,
                               sha256=hashlib.sha256(variant.encode()).hexdigest())
    except SpecError as err:
        raise overrides.at_scenario(err, origins, scenario) from None
    return spec, variant, out


@functools.lru_cache(maxsize=8)
def _spec_tree(text: str, file: str):
    """The spec's YAML tree, loaded once per text: the merge copies what it changes and the parser
    only reads, so the tree is shared (the loop analysis merges many variants of one spec)."""
    return load_yaml(text, file)


def _check_controller_matches(cspec: Spec, pspec: Spec, scenario: Scenario) -> None:
    """The overrides may tune the controller, not change the machine's joints or contact frame."""
    def moving(s):
        return [j.name for j in s.joints if j.type != "fixed"]
    if (moving(cspec) != moving(pspec) or cspec.contact is None or cspec.contact.frame != pspec.contact.frame
            or cspec.contact.axes != pspec.contact.axes):
        raise scenario.error(overrides.ROOT, "change the moving joints, the contact frame or the task axes "
                             "of the controller's spec, which then no longer fits the plant",
                             "overrides of gains and options, not of the machine's structure")
    try:
        check_simulable(cspec)
    except SpecError as err:
        raise scenario.error(overrides.ROOT, f"make the spec unsuitable for simulation at {err.path}: "
                             f"{err.problem}", err.expected) from None


# ------------------------------------------------------------------ 3. the plant
def plant_params(spec: Spec, scenario: Scenario) -> PlantParams:
    try:
        return plant_params_from_spec(spec, scenario.plant_overrides())
    except SpecError as err:
        raise scenario.error(_scenario_key(err.path), err.problem, err.expected, err.hint) from None


def _scenario_key(plant_path: str) -> str:
    """Where a plant-override key comes from in the scenario (Scenario.plant_overrides)."""
    if plant_path in ("contact.point", "contact.normal"):
        return "surface"
    if plant_path.startswith("contact"):
        return plant_path
    if plant_path == "sensors.seed":
        return "seed"
    if plant_path == "sensors.pressure_noise":
        return "noise"
    return f"plant.{plant_path}" if plant_path else "plant"


# ------------------------------------------------------------------ 4. budgets
def run_size(spec: Spec, scenario: Scenario) -> tuple[int, int]:
    """(controller samples, RK4 substeps per sample) of the run, within the budgets."""
    Ts = spec.sample_time
    if oscillation.F_LO >= 0.5 / Ts:      # the high-pass of the detector needs its band below Nyquist
        raise spec.error("sample_time", f"{Ts:g} s puts the Nyquist frequency {0.5 / Ts:g} Hz below the "
                         f"oscillation detector's band edge {oscillation.F_LO:g} Hz",
                         f"a sample time below {0.5 / oscillation.F_LO:g} s")
    samples = int(round(scenario.duration / Ts))
    if samples < 1:
        raise scenario.error("duration", f"{scenario.duration:g} s is shorter than one sample (Ts = {Ts:g} s)",
                             f"a duration of at least {Ts:g} s")
    if samples > MAX_SAMPLES:
        raise scenario.error("duration", f"{scenario.duration:g} s at Ts = {Ts:g} s is {samples} samples",
                             f"at most {MAX_SAMPLES} samples")
    if scenario.substep > Ts * (1 + 1e-9):
        raise scenario.error("substep", f"{scenario.substep:g} s is longer than the sample time {Ts:g} s",
                             f"a plant step of at most Ts = {Ts:g} s")
    substeps = max(1, int(round(Ts / scenario.substep)))
    if samples * substeps > MAX_PLANT_STEPS:
        raise scenario.error("substep", f"{samples} samples × {substeps} substeps of {scenario.substep:g} s "
                             f"is {samples * substeps} plant steps", f"at most {MAX_PLANT_STEPS}")
    return samples, substeps


def injections(scenario: Scenario, cspec: Spec, samples: int) -> tuple:
    """The scenario's sensor faults and retunes bound to the controller of `cspec` (module
    docstring, 4); errors at the scenario's keys."""
    if not scenario.sensor_faults and not scenario.retunes:
        return ()
    return injection.bind(scenario, cspec, Model(cspec) if scenario.retunes else None, cspec.sample_time, samples)


# ------------------------------------------------------------------ 5. the start pose
def start_guess(model: Model) -> np.ndarray:
    """Where the start-pose search begins: the spec's null-space posture, else mid-range of each joint
    (for the reference rig, mid-range is the elbow-up branch of reference-rig.md)."""
    r = model.spec.control.redundancy
    if r is not None:
        return np.array(r.posture, float)
    return np.array([0.5 * (j.lower + j.upper) if j.lower is not None else 0.0 for j in model.joints
                     if j.actuator is not None])


def joint_guess(plant: Plant, model: Model) -> np.ndarray:
    """start_guess on the plant's controlled joints, its passive joints hanging (`hanging`)."""
    q = np.zeros(plant.n)
    q[plant.controlled] = start_guess(model)
    return hanging(plant, q)


def task_error(axes, target, p, R) -> np.ndarray:
    """χ_target − χ on the task axes: the position difference, and the SO(3) logarithm of
    R_target Rᵀ for the rotational axes (vdcgen.sim.path)."""
    from .path import ROTATIONAL, rotation_of, rotational_axes
    target = np.asarray(target, float)
    e = np.array([target[k] - p["xyz".index(a)] if a in "xyz" else 0.0 for k, a in enumerate(axes)])
    if rotational_axes(axes):
        w = pin.log3(rotation_of(axes, target) @ np.asarray(R).T)
        for k in rotational_axes(axes):
            e[k] = w[ROTATIONAL.index(axes[k])]
    return e


def inverse_kinematics(plant: Plant, target, q_guess, axes=None):
    """Joint angles putting the contact frame at `target` on the task axes (Newton from q_guess,
    the minimum-norm step: the branch and the redundancy as guessed)."""
    from ..controller.impedance import AXES
    axes = tuple(axes) if axes is not None else plant.model.spec.contact.axes
    rows = [AXES.index(a) for a in axes]
    q = np.array(q_guess, float)
    for _ in range(100):
        p, R, _, J = plant.tool(q, np.zeros(plant.n))
        e = task_error(axes, target, p, R)
        if not np.all(np.isfinite(e)) or np.linalg.norm(e) < 1e-12:
            break
        q = q + np.linalg.lstsq(J[rows], e, rcond=None)[0]
    return q


HANG_TIE = 1e-9               # × |V|: two hanging poses this close in potential are equals (the first wins)


def hanging(plant: Plant, q) -> np.ndarray:
    """q with every passive joint where the subtree below it hangs at rest: the least potential
    energy over the passive joints (scipy's BFGS from q, and from q with the revolute ones turned
    by π; L-BFGS-B within the joint limits where a passive joint has them), the controlled joints as
    given. Of two poses equal in potential (a subtree hanging from two axes, turned about the
    vertical) the one from q is kept. A potential without a lower bound (gravity along a passive
    prismatic joint without limits) is a SpecError naming the joint."""
    q = np.array(q, float)
    if not len(plant.passive):
        return q
    import warnings

    import pinocchio
    import scipy.optimize
    joints = [plant.model.joints[i] for i in plant.passive]
    lo = np.array([-np.inf if j.lower is None else j.lower for j in joints])
    hi = np.array([np.inf if j.upper is None else j.upper for j in joints])
    turn = np.array([np.pi if j.type == "revolute" else 0.0 for j in joints])
    bounds = [(None if not np.isfinite(a) else a, None if not np.isfinite(b) else b) for a, b in zip(lo, hi)]
    limited = bool(np.any(np.isfinite(lo) | np.isfinite(hi)))

    def potential(qp):
        x = q.copy()
        x[plant.passive] = qp
        return pinocchio.computePotentialEnergy(plant.pin, plant.data, x)

    def settle(x0):
        if limited:
            return scipy.optimize.minimize(potential, np.clip(x0, lo, hi), method="L-BFGS-B", bounds=bounds,
                                           options={"ftol": 1e-15, "gtol": 1e-10})
        return scipy.optimize.minimize(potential, x0, method="BFGS", options={"gtol": 1e-10})
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        first, other = (settle(q[plant.passive] + k * turn) for k in (0.0, 1.0))
    best = other if other.fun < first.fun - HANG_TIE * max(1.0, abs(first.fun)) else first
    if not (np.isfinite(best.fun) and np.all(np.isfinite(best.x))):
        spec = plant.model.spec
        free = [j for j, a, b in zip(joints, lo, hi)          # a revolute joint's potential is periodic
                if j.type == "prismatic" and not (np.isfinite(a) and np.isfinite(b))]
        name = (free or joints)[0].name
        i = next(k for k, j in enumerate(spec.joints) if j.name == name)
        raise spec.error(f"joints[{i}]", f"the passive joints do not come to rest: the potential energy has no "
                         f"least value along them (gravity drives '{name}' without end)",
                         "limits on a passive joint along which gravity acts, or its axis across gravity")
    q[plant.passive] = best.x
    return q


def start_pose(plant: Plant, model: Model, scenario: Scenario) -> np.ndarray:
    """The joint positions of the scenario's `start`: reached, within the joint limits, every
    passive joint hanging at rest (`hanging`)."""
    start = [float(v) for v in scenario.start]
    axes = model.spec.contact.axes
    q0 = hanging(plant, inverse_kinematics(plant, start, joint_guess(plant, model), axes))
    if np.all(np.isfinite(q0)):
        p, R, _, _ = plant.tool(q0, np.zeros(plant.n))
        residual = float(np.linalg.norm(task_error(axes, start, p, R)))
    else:
        residual = float("nan")
    if not residual <= START_TOLERANCE:
        raise scenario.error("start", f"{shown(start)} is out of reach: Newton's inverse kinematics ends "
                             f"{residual:.4g} m (or rad) away (IK residual)",
                             f"a pose on the task axes {list(axes)} (base coordinates) that the arm reaches")
    for j in model.joints:
        q = float(q0[j.index])
        if j.lower is not None and not j.lower - 1e-9 <= q <= j.upper + 1e-9:
            raise scenario.error("start", f"{shown(start)} needs joint '{j.name}' at {q:.4g} "
                                 f"(IK residual {residual:.2g} m), outside its limits [{j.lower:g}, {j.upper:g}]",
                                 "a tool point the arm reaches within its joint limits")
    return q0


def joint_path_reference(scenario: Scenario, plant: Plant, q0) -> Scenario:
    """A joint path (vdcgen.sim.joint_path) bound to the plant's kinematics: one entry of q0 per
    controlled joint, and the `start` it leaves from (χ(q(0)), within START_TOLERANCE)."""
    jp = scenario.joint_path
    if jp is None:
        return scenario
    names = [plant.model.joints[i].name for i in plant.controlled]
    if len(jp.q0) != len(names):
        raise scenario.error("path.joints.q0", f"has {len(jp.q0)} entries, but the machine has "
                             f"{len(names)} controlled joints {names}", f"{len(names)} numbers, one per joint")
    bound = scenario.bind_plant(plant, q0)
    chi0 = bound.desired(0.0)[0]
    gap = float(np.max(np.abs(chi0 - np.asarray(scenario.start, float))))
    if not gap <= START_TOLERANCE:
        raise scenario.error("start", f"{shown([float(v) for v in scenario.start])} is {gap:.3g} m (or rad) from "
                             f"where the joint path begins, {shown([round(float(v), 9) for v in chi0])}",
                             "the task coordinates of the joint path's q(0)")
    return bound


def rest_state(plant: Plant, q0, scenario: Scenario) -> np.ndarray:
    """The plant at rest at q0, held by its actuators; a load they cannot hold is a SpecError."""
    tau = plant.gravity(q0)
    for d in plant.drives:
        limit = d.kind.effort_limit(d.params)
        if limit is not None and abs(tau[d.joint]) > limit:
            raise scenario.error(_load_key(scenario), f"the actuators cannot hold the machine at rest at start "
                                 f"{shown([float(v) for v in scenario.start])}: {d.params.name} needs "
                                 f"{abs(tau[d.joint]):.4g} against its effort limit {limit:g}",
                                 "a pose and load the actuators hold within their effort limits")
    try:
        return plant.rest_state(q0, tau)
    except HoldingError as err:
        noun = next(d.kind.NOUN for d in plant.drives if d.params.name == err.actuator)
        mass = f" with a {plant.params.payload_mass:g} kg payload" if plant.params.payload_mass is not None else ""
        raise scenario.error(_load_key(scenario), f"the {noun}s cannot hold the machine at rest at start "
                             f"{shown([float(v) for v in scenario.start])}{mass}: {err.actuator}: {err}",
                             f"a load the {noun}s hold within their chamber pressure limits") from None


def _load_key(scenario: Scenario) -> str:
    scale = scenario.plant.get("scale")
    return ("plant.payload_mass" if "payload_mass" in scenario.plant else
            "plant.scale.payload_mass" if isinstance(scale, dict) and "payload_mass" in scale else
            "plant" if scenario.plant else "start")
