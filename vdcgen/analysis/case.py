"""The case the loop analysis linearises: a spec and a scenario, made into the controller's spec,
the plant, and the two set points (docs/zwidth.md, Method).

    start   the free-space hold: χ_d = the scenario's `start`, the surface removed
    hold    the steady pressing: χ_d = the end of the first path segment that ends below the
            surface (the scenario's hold pose), the surface at the scenario's height

Without a scenario, `default_scenario` stands in: the tool at the spec's posture (the null-space
posture, else mid-range joints), a surface through it, χ_d DEFAULT_DEPTH below it, the plant's
default contact (vdcgen.plant.contact) and the spec's controller as it is.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..model import Model
from ..plant import plant_params_from_spec
from ..plant.machine import Plant
from ..plant.params import PlantParams
from ..sim.preflight import check_simulable, merged_spec, prepare, start_guess
from ..sim.scenario import Scenario, load_scenario, parse_scenario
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

    @property
    def name(self) -> str:
        return self.scenario.name

    @property
    def k(self) -> float:
        return self.params.contact.k

    @property
    def surface(self) -> float | None:
        return self.params.contact.y_surface


def pressing_hold(scenario: Scenario) -> np.ndarray | None:
    """The end of the first path segment that ends below the surface (None: no such segment)."""
    if scenario.surface is None:
        return None
    for seg in scenario.segments:
        if seg.end[1] < scenario.surface:
            return np.array(seg.end, float)
    return None


def default_scenario(spec_path) -> Scenario:
    """The stand-in without a scenario (module docstring)."""
    spec = load_spec(spec_path)
    check_simulable(spec)
    model = Model(spec)
    plant = Plant(model, plant_params_from_spec(spec, {}))
    x, y = (float(v) for v in plant.tool(start_guess(model), np.zeros(model.n_dof))[0])
    text = (f"name: spec-default\ndescription: \"the spec's posture, a surface through its tool point\"\n"
            f"start: [{x!r}, {y!r}]\npath:\n  - {{duration: 3.0, delta: [0.0, {-DEFAULT_DEPTH!r}]}}\n"
            f"surface: {y!r}\nforce: spec\nnoise: false\n")
    return parse_scenario(text, None)


def load_case(spec_path, scenario: Scenario | str | Path | None = None) -> Case:
    """The case of `spec_path` and a scenario (name, path or Scenario; None: `default_scenario`)."""
    if scenario is None:
        scenario = default_scenario(spec_path)
    elif not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    setup = prepare(spec_path, scenario)
    return Case(Path(spec_path), scenario, setup.controller_spec, setup.plant_model, setup.params,
                setup.substeps, np.array(scenario.start, float), pressing_hold(scenario))


def with_impedance(case: Case, D_y: float, K_y: float) -> Case:
    """The case with D_d,y and K_d,y (the compliant axis) replaced and the gains by Condition 1
    (P-32), (P-33): the scenario's spec_overrides with `impedance` merged in."""
    imp = case.controller_spec.impedance
    D, K = np.array(imp.D_d, float), np.array(imp.K_d, float)
    D[1, 1], K[1, 1] = D_y, K_y
    ov = _deep_merge(case.scenario.spec_overrides,
                     {"impedance": {"D_d": D.tolist(), "K_d": K.tolist(), "gains": "condition_1"}})
    spec, _, _ = merged_spec(case.spec_path, replace(case.scenario, spec_overrides=ov))
    return replace(case, controller_spec=spec)


def _deep_merge(a: dict, b: dict) -> dict:
    out = dict(a)
    for k, v in b.items():
        out[k] = _deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out
