"""The case the loop analysis linearises: a spec and a scenario, made into the controller's spec,
the plant, and the two set points (docs/zwidth.md, Method).

    start   the free-space hold: χ_d = the scenario's `start`, the surface removed
    hold    the steady pressing: χ_d = the end of the first path segment that ends inside the
            contact plane (the scenario's hold pose), with the Gf_d of its force path there

The compliant axis (`CompliantAxis`) is the linear task axis most nearly along the contact
plane's normal (E-27) (Y on the rig, z for a horizontal table under a z-up arm; without a plane,
along −gravity); the plane of the Z-width map varies D_d and K_d on it. A normal that is not
along a task axis is named with the cosine it makes with the chosen one.

Without a scenario, a spec's own pressing scenario (the first, by name, of specs/scenarios/<spec>/
whose path presses into its plane) stands in; without one, `default_scenario`: the tool at the
spec's posture (the null-space posture, else mid-range joints), a horizontal surface through it,
χ_d DEFAULT_DEPTH below it along the task axis most nearly along −gravity (within
MIN_ALIGNMENT of it), the plant's default contact (vdcgen.plant.contact) and the spec's
controller as it is. `NoStandIn` says why there is none (a task with no linear axis near −gravity).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import SpecError
from ..model import Model
from ..plant import plant_params_from_spec
from ..plant.machine import Plant
from ..plant.params import PlantParams
from ..sim.path import task_coordinates
from ..sim.preflight import bind, check_simulable, joint_guess, merged_spec, prepare
from ..sim.scenario import Scenario, list_scenarios, load_scenario, parse_scenario, scenario_dirs
from ..spec import Spec, load_spec
from .equilibrium import touch_offset

DEFAULT_DEPTH = 0.25      # m below the surface: the depth of the paper's test case 2 (impedance-2)
MIN_ALIGNMENT = 0.5       # the stand-in presses along a task axis within 60° of −gravity


class NotAnalysable(SpecError):
    """The loop analysis cannot evaluate this spec and scenario (what it does not model yet)."""


class NoStandIn(NotAnalysable):
    """The spec has no pressing scenario of its own and no stand-in can be built for it."""


@dataclass(frozen=True)
class CompliantAxis:
    """The task axis along which the tool presses: `index` among the task axes, its `name`
    (x, y or z), the contact `normal` it stands for and `alignment` = |normal · e_axis|."""
    index: int
    name: str
    normal: tuple
    alignment: float

    @property
    def exact(self) -> bool:
        return self.alignment > 1.0 - 1e-9

    def describe(self) -> str:
        n = vector_text(self.normal)
        return (f"{self.name} (along the normal {n})" if self.exact else
                f"{self.name}, the task axis most nearly along the normal {n}: cos = {self.alignment:.3f}")

    def to_json(self) -> dict:
        return {"axis": self.name, "axis_index": self.index, "normal": list(self.normal),
                "alignment": self.alignment}


@dataclass(frozen=True)
class Case:
    """One spec and scenario, checked by vdcgen.sim.preflight."""
    spec_path: Path
    scenario: Scenario
    controller_spec: Spec
    plant_model: Model            # the machine of the ORIGINAL spec (the controller's may differ)
    params: PlantParams           # the scenario's plant and contact
    substeps: int                 # RK4 substeps per sample, as simulated
    start: np.ndarray             # χ_d of the free-space hold
    hold: np.ndarray | None       # χ_d of the pressing equilibrium; None: the scenario has no surface
    hold_force: np.ndarray | None = None   # Gf_d there (the spec's f_d without a force path)

    @property
    def name(self) -> str:
        return self.scenario.name

    @property
    def k(self) -> float:
        return self.params.contact.k

    @property
    def plane(self):
        """The contact plane (vdcgen.sim.scenario.Plane) or None."""
        return self.scenario.plane

    @property
    def compliant(self) -> CompliantAxis | None:
        """The compliant task axis (module docstring); None: the task has no linear axis."""
        return compliant_axis(self.controller_spec.contact.axes, contact_normal(self.plane, self.controller_spec.gravity))

    @property
    def axis(self) -> int:
        """The index of the compliant task axis (a task without linear axes: its last axis, which
        no plane can press)."""
        c = self.compliant
        return len(self.controller_spec.contact.axes) - 1 if c is None else c.index

    def why_no_hold(self) -> str:
        """Why a case with a plane has no pressing equilibrium (hold is None)."""
        c = self.compliant
        if c is None or c.alignment < 1e-9:
            lin = [a for a in self.controller_spec.contact.axes if a in "xyz"]
            return (f"the plane's normal {vector_text(self.plane.normal)} has no component along the task's "
                    f"linear axes {lin}: the path cannot press into it")
        return "no segment of the path ends inside the contact plane: there is no pressing equilibrium"


def contact_normal(plane, gravity) -> np.ndarray:
    """The plane's unit normal (E-27), or −gravity without a plane."""
    if plane is not None:
        return np.asarray(plane.normal, float)
    g = np.asarray(gravity, float)
    return -g / np.linalg.norm(g)


def compliant_axis(axes, normal) -> CompliantAxis | None:
    """The linear task axis most nearly along `normal` (the first of equals); None: no linear axis."""
    n = np.asarray(normal, float)
    lin = [k for k, a in enumerate(axes) if a in "xyz"]
    if not lin:
        return None
    k = max(lin, key=lambda k: abs(n["xyz".index(axes[k])]))
    return CompliantAxis(k, axes[k], tuple(float(v) + 0.0 for v in n), float(abs(n["xyz".index(axes[k])])))


def pressing_hold(scenario: Scenario, K_n: float = 1.0, offset=(0.0, 0.0, 0.0)):
    """(χ_d, Gf_d) at the end of the path segment that presses hardest into the plane by (P-30),
    K_n·depth − Gf_d·n (the first of equals; None: no segment ends inside the plane). The depth is
    the touch point's: `offset` = p_touch − p_G (a grapple's tip below {G}, contact.touch_frame)."""
    plane = scenario.plane
    if plane is None:
        return None
    lift = float(np.asarray(offset, float) @ np.asarray(plane.normal, float))
    axes = scenario.axes or ("x", "y")
    lin = [k for k, a in enumerate(axes) if a in "xyz"]
    n = np.array([plane.normal["xyz".index(axes[k])] if k in lin else 0.0 for k in range(len(axes))])
    best, out = 0.0, None
    for seg in scenario.segments:
        depth = sum(n[k] * (plane.point["xyz".index(axes[k])] - seg.end[k]) for k in lin) - lift
        press = K_n * depth - (0.0 if seg.f1 is None else float(n @ seg.f1))
        if depth > 0 and press > best:
            best, out = press, (np.array(seg.end, float), None if seg.f1 is None else np.array(seg.f1, float))
    return out


def own_pressing_scenario(spec_path) -> Scenario | None:
    """The first (by name) scenario of specs/scenarios/<spec>/ that presses into its plane."""
    if scenario_dirs(spec_path)[0].name != Path(spec_path).stem:
        return None
    spec = load_spec(spec_path)
    touches = spec.contact.touch_frame not in (None, spec.contact.frame)
    plant = _plant_of(spec) if touches else None
    for name in list_scenarios(spec_path):
        sc = bind(load_scenario(name, spec_path), spec)
        offset = touch_offset(plant, sc.start, joint_guess(plant, plant.model)) if touches else np.zeros(3)
        if pressing_hold(sc, 1.0, offset) is not None:
            return load_scenario(name, spec_path)
    return None


def _plant_of(spec) -> Plant:
    """The spec's nominal plant: its whole machine (passive joints too)."""
    model = Model(spec, whole=True)
    return Plant(model, plant_params_from_spec(spec, {}))


def default_scenario(spec_path) -> Scenario:
    """The stand-in without a scenario (module docstring); NoStandIn where there is none."""
    own = own_pressing_scenario(spec_path)
    if own is not None:
        return own
    spec = load_spec(spec_path)
    check_simulable(spec)
    axes = tuple(spec.contact.axes)
    up = contact_normal(None, spec.gravity)
    axis = compliant_axis(axes, up)
    if axis is None or axis.alignment < MIN_ALIGNMENT:
        near = "no linear axis" if axis is None else f"its nearest, {axis.name}, at cos = {axis.alignment:.3f}"
        raise NoStandIn(spec.file, "contact.axes", f"has no pressing scenario of its own (specs/scenarios/<spec>/), "
                        f"and no stand-in: the tool presses a horizontal surface along a task axis within "
                        f"{np.degrees(np.arccos(MIN_ALIGNMENT)):.0f}° of −gravity {vector_text(up)}, and the task axes "
                        f"{list(axes)} have {near}", "a scenario with a surface or plane the task presses: "
                        "--scenario NAME", spec.line("contact.axes"))
    plant = _plant_of(spec)
    q = joint_guess(plant, plant.model)
    p, R = plant.tool(q, np.zeros(plant.n))[:2]
    touch = plant.tool(q, np.zeros(plant.n), plant.tid)[0]          # {G}, or a grapple's tip below it
    delta = np.zeros(len(axes))
    delta[axis.index] = -DEFAULT_DEPTH * np.sign(up["xyz".index(axis.name)])
    text = (f"name: spec-default\ndescription: \"the spec's posture, a surface through its tool point\"\n"
            f"start: {_yaml_list(task_coordinates(axes, p, R))}\npath:\n  - {{duration: 3.0, delta: {_yaml_list(delta)}}}\n"
            f"surface: {float(touch @ up)!r}\nforce: spec\nnoise: false\n")
    return parse_scenario(text, None)


def _yaml_list(v) -> str:
    return "[" + ", ".join(repr(float(x)) for x in v) + "]"


def vector_text(v) -> str:
    """(a, b, c) to three digits, without negative zeros."""
    return "(" + ", ".join(f"{float(x) + 0.0:.3g}" for x in v) + ")"


def load_case(spec_path, scenario: Scenario | str | Path | None = None) -> Case:
    """The case of `spec_path` and a scenario (name, path or Scenario; None: `default_scenario`)."""
    if scenario is None:
        scenario = default_scenario(spec_path)
    elif not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario, spec_path)
    setup = prepare(spec_path, scenario)
    sc = setup.scenario
    case = Case(Path(spec_path), sc, setup.controller_spec, setup.plant_model, setup.params,
                setup.substeps, np.array(sc.start, float), None)
    offset = touch_offset(setup.plant, sc.start, setup.q0)          # the touch point below {G}, if any
    hold = pressing_hold(sc, float(np.array(setup.controller_spec.impedance.K_d, float)[case.axis, case.axis]),
                         offset)
    return case if hold is None else replace(case, hold=hold[0], hold_force=hold[1])


def with_impedance(case: Case, D_n: float, K_n: float) -> Case:
    """The case with D_d and K_d on the compliant axis replaced and the gains by Condition 1
    (P-32), (P-33): the scenario's spec_overrides with `impedance` merged in."""
    imp = case.controller_spec.impedance
    D, K = np.array(imp.D_d, float), np.array(imp.K_d, float)
    a = case.axis
    D[a, a], K[a, a] = D_n, K_n
    ov = _deep_merge(case.scenario.spec_overrides,
                     {"impedance": {"D_d": D.tolist(), "K_d": K.tolist(), "gains": "condition_1"}})
    spec, _, _ = merged_spec(case.spec_path, replace(case.scenario, spec_overrides=ov))
    return replace(case, controller_spec=spec)


def _deep_merge(a: dict, b: dict) -> dict:
    out = dict(a)
    for k, v in b.items():
        out[k] = _deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out
