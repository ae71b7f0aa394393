"""The case the loop analysis linearises: a spec and a scenario, made into the controller's spec,
the plant, and the two set points (docs/zwidth.md, Method).

    start   the free-space hold: χ_d = the scenario's `start`, the surface removed
    hold    the steady pressing: χ_d = the end of the first path segment that ends inside the
            contact plane (the scenario's hold pose), with the Gf_d of its force path there

The compliant axis `axis` is the linear task axis along the plane's normal (Y on the rig, z for
a horizontal table under a z-up arm); the plane of the map varies D_d and K_d on it.

Without a scenario, a spec's own pressing scenario (the first, by name, of specs/scenarios/<spec>/
whose path presses into its plane) stands in; without one, `default_scenario`: the tool at the
spec's posture (the null-space posture, else mid-range joints), a horizontal surface through it,
χ_d DEFAULT_DEPTH below it, the plant's default contact (vdcgen.plant.contact) and the spec's
controller as it is.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..model import Model
from ..plant import plant_params_from_spec
from ..plant.machine import Plant
from ..plant.params import PlantParams
from ..sim.preflight import bind, check_simulable, merged_spec, prepare, start_guess
from ..sim.scenario import Scenario, list_scenarios, load_scenario, parse_scenario, scenario_dirs
from ..spec import Spec, load_spec

DEFAULT_DEPTH = 0.25      # m below the surface: the depth of the paper's test case 2 (impedance-2)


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
    def axis(self) -> int:
        """The compliant task axis: the linear one most nearly along the plane's normal (else 1)."""
        return compliant_axis(self.controller_spec.contact.axes, self.plane)


def compliant_axis(axes, plane) -> int:
    lin = [k for k, a in enumerate(axes) if a in "xyz"]
    if plane is None or not lin:
        return min(1, len(axes) - 1)
    return max(lin, key=lambda k: abs(plane.normal["xyz".index(axes[k])]))


def pressing_hold(scenario: Scenario, K_n: float = 1.0):
    """(χ_d, Gf_d) at the end of the path segment that presses hardest into the plane by (P-30),
    K_n·depth − Gf_d·n (the first of equals; None: no segment ends inside the plane)."""
    plane = scenario.plane
    if plane is None:
        return None
    axes = scenario.axes or ("x", "y")
    lin = [k for k, a in enumerate(axes) if a in "xyz"]
    n = np.array([plane.normal["xyz".index(axes[k])] if k in lin else 0.0 for k in range(len(axes))])
    best, out = 0.0, None
    for seg in scenario.segments:
        depth = sum(n[k] * (plane.point["xyz".index(axes[k])] - seg.end[k]) for k in lin)
        press = K_n * depth - (0.0 if seg.f1 is None else float(n @ seg.f1))
        if depth > 0 and press > best:
            best, out = press, (np.array(seg.end, float), None if seg.f1 is None else np.array(seg.f1, float))
    return out


def own_pressing_scenario(spec_path) -> Scenario | None:
    """The first (by name) scenario of specs/scenarios/<spec>/ that presses into its plane."""
    if scenario_dirs(spec_path)[0].name != Path(spec_path).stem:
        return None
    spec = load_spec(spec_path)
    for name in list_scenarios(spec_path):
        sc = load_scenario(name, spec_path)
        if pressing_hold(bind(sc, spec)) is not None:
            return sc
    return None


def default_scenario(spec_path) -> Scenario:
    """The stand-in without a scenario (module docstring)."""
    own = own_pressing_scenario(spec_path)
    if own is not None:
        return own
    spec = load_spec(spec_path)
    check_simulable(spec)
    model = Model(spec)
    plant = Plant(model, plant_params_from_spec(spec, {}))
    p = plant.tool(start_guess(model), np.zeros(model.n_dof))[0]
    up = -np.asarray(spec.gravity, float) / np.linalg.norm(spec.gravity)
    height = float(p @ up)
    if tuple(spec.contact.axes) != ("x", "y") or abs(up[1]) < 0.99:
        raise spec.error("contact.axes", "has no pressing scenario of its own (specs/scenarios/<spec>/), and the "
                         "stand-in (a surface through the posture's tool point) is for planar x, y tasks",
                         "a scenario with a surface or plane: vdcgen check --scenario NAME")
    x, y = (float(v) for v in p[:2])
    text = (f"name: spec-default\ndescription: \"the spec's posture, a surface through its tool point\"\n"
            f"start: [{x!r}, {y!r}]\npath:\n  - {{duration: 3.0, delta: [0.0, {-DEFAULT_DEPTH!r}]}}\n"
            f"surface: {height!r}\nforce: spec\nnoise: false\n")
    return parse_scenario(text, None)


def load_case(spec_path, scenario: Scenario | str | Path | None = None) -> Case:
    """The case of `spec_path` and a scenario (name, path or Scenario; None: `default_scenario`)."""
    if scenario is None:
        scenario = default_scenario(spec_path)
    elif not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario, spec_path)
    setup = prepare(spec_path, scenario)
    sc = setup.scenario
    a = compliant_axis(setup.controller_spec.contact.axes, sc.plane)
    hold = pressing_hold(sc, float(np.array(setup.controller_spec.impedance.K_d, float)[a, a]))
    f_hold = None
    if hold is not None:
        hold, f_hold = hold
    return Case(Path(spec_path), sc, setup.controller_spec, setup.plant_model, setup.params,
                setup.substeps, np.array(sc.start, float), hold, f_hold)


def with_impedance(case: Case, D_y: float, K_y: float) -> Case:
    """The case with D_d and K_d on the compliant axis replaced and the gains by Condition 1
    (P-32), (P-33): the scenario's spec_overrides with `impedance` merged in."""
    imp = case.controller_spec.impedance
    D, K = np.array(imp.D_d, float), np.array(imp.K_d, float)
    a = case.axis
    D[a, a], K[a, a] = D_y, K_y
    ov = _deep_merge(case.scenario.spec_overrides,
                     {"impedance": {"D_d": D.tolist(), "K_d": K.tolist(), "gains": "condition_1"}})
    spec, _, _ = merged_spec(case.spec_path, replace(case.scenario, spec_overrides=ov))
    return replace(case, controller_spec=spec)


def _deep_merge(a: dict, b: dict) -> dict:
    out = dict(a)
    for k, v in b.items():
        out[k] = _deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out
