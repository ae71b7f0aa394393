"""The linearised loop against the nonlinear simulation (docs/zwidth.md, Agreement).

At every point, `LoopAnalysis` (the exact linearisation of the sampled loop, Coulomb friction and
adaptation left out) says stable or not, and a short run of the shipped simulator (the compiled C
controller against the compiled plant, Coulomb friction, stiction, contact friction, adaptation
and encoder quantisation all on; pressure noise off) says whether the loop oscillates. They must
agree.

The run: the tool starts 5 cm above the surface, presses 0.25 m into it in 1 s and then slides
0.3 m along X in 2 s while pressing (free-space points: the same moves in the air). The sliding
keeps the pistons moving: at a standing hold their stiction can hold even a linearly unstable
loop still (docs/zwidth.md). Oscillating: over the last second, the first-order 2 Hz high-pass of
some valve command has an rms above OSCILLATION_RMS. Stable runs stay near 0.01 (stick-slip of the
contact friction and quantisation), oscillating ones bang the valves at 0.2 to 0.8.

The points straddle the boundary on both machines: the force filter at 0.8 Hz, 2 Hz and none, the
contact stiffness on both sides of k_max_stable, the shipped ramp filter (E-30), and on the crane
the rigid-body gain K (its first 2e4 makes a 41 Hz lift mode unstable even in free space; the
shipped 5e3 is stable).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from vdcgen.analysis.case import load_case
from vdcgen.analysis.point import LoopAnalysis
from vdcgen.sim.loop import run
from vdcgen.sim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
RIG, CRANE = ROOT / "specs" / "hydraulic_2dof.yaml", ROOT / "specs" / "crane_3dof.yaml"
OSCILLATION_RMS = 0.05
HIGH_PASS_HZ = 2.0

RAMP = {"cutoff": 2.0, "type": "ramp", "damping": 0.5}
# (machine, force filter (a cutoff [Hz], a mapping, or None), rigid-body gain K or None (the spec's),
#  contact k or None (free space), stable)
POINTS = [
    ("rig", 0.8, None, 3.0e5, True),          # impedance-2's setting; k_max_stable ≈ 1.04e6
    ("rig", 0.8, None, 9.0e5, True),          # 0.86 k_max
    ("rig", 0.8, None, 1.3e6, False),         # 1.25 k_max
    ("rig", 0.8, None, 2.0e6, False),
    ("rig", None, None, 3.0e3, True),         # no filter: k_max ≈ 1.08e4
    ("rig", None, None, 3.0e4, False),
    ("rig", 2.0, None, 1.0e5, True),          # 2 Hz: k_max ≈ 3.7e5
    ("rig", 2.0, None, 1.0e6, False),
    ("crane", 0.8, 5.0e3, 3.0e5, True),       # K = 5e3: k_max ≈ 7.5e5
    ("crane", 0.8, 5.0e3, 3.0e6, False),
    ("crane", None, 5.0e3, 3.0e3, True),      # K = 5e3, no filter: k_max ≈ 3.0e4
    ("crane", None, 5.0e3, 2.0e5, False),
    ("crane", 0.8, 2.0e4, 3.0e5, False),      # the crane's first K = 2e4
    ("rig", RAMP, None, 3.0e5, True),         # the shipped ramp filter (E-30): k_max ≈ 3.8e5
    ("rig", RAMP, None, 1.0e6, False),
    ("crane", 0.8, 5.0e3, None, True),        # free space
    ("crane", 0.8, 2.0e4, None, False),
]


# the crane as these points were measured, before vdcgen tune set its k_x and object_2's K_A (issue 22)
CRANE_BEFORE_TUNE = {"actuators": {"lift_cylinder": {"control": {"k_x": 2.0e-3}},
                                   "tilt_cylinder": {"control": {"k_x": 2.0e-3}},
                                   "extension_cylinder": {"control": {"k_x": 1.0e-3}}}}


def _overrides(cutoff, K, machine: str = "rig") -> dict:
    out = {"contact": {"force_filter": cutoff}} if cutoff is not None else {}
    if K is not None:
        out["control"] = {"default": {"K": [K] * 6}}
        if machine == "crane":
            out["control"]["objects"] = {"object_2": {"K": [K] * 6}}
    if machine == "crane":
        out.update(CRANE_BEFORE_TUNE)
    return out


def _spec(tmp: Path, machine: str, filtered: bool) -> Path:
    """The reference spec, or a copy without its contact.force_filter line (no filter)."""
    src = RIG if machine == "rig" else CRANE
    if filtered:
        return src
    out = tmp / f"{src.stem}-nofilter.yaml"
    out.write_text("".join(ln for ln in src.read_text().splitlines(True) if "force_filter:" not in ln))
    return out


def _scenario(tmp: Path, name: str, k: float | None, overrides: dict, slide: float = 2.0, dx: float = 0.3) -> Path:
    surface = "-0.75" if k is not None else "null"
    contact = f"contact: {{k: {k}, n: 1.0, damping: 1.5, mu: 0.3}}\n" if k is not None else ""
    path = tmp / f"{name}.yaml"
    path.write_text(f"name: {name}\nstart: [2.0, -0.70]\nduration: {1.0 + slide}\n"
                    f"path:\n  - {{duration: 1.0, to: [2.0, -1.0]}}\n  - {{duration: {slide}, delta: [{dx}, 0.0]}}\n"
                    f"surface: {surface}\n{contact}force: measured\nspec_overrides: {json.dumps(overrides)}\n"
                    "noise: false\ndelay: 1\n")
    return path


def _high_pass_rms(x: np.ndarray, t: np.ndarray, Ts: float) -> float:
    a = np.exp(-2 * np.pi * HIGH_PASS_HZ * Ts)
    low = np.empty_like(x)
    low[0] = x[0]
    for i in range(1, len(x)):
        low[i] = a * low[i - 1] + (1 - a) * x[i]
    last = t >= t[-1] - 1.0
    return float(np.sqrt(np.mean((x - low)[last] ** 2, axis=0)).max())


@pytest.mark.parametrize("machine, cutoff, K, k, stable", POINTS,
                         ids=[f"{m}-{'nofilter' if f is None else 'ramp' if isinstance(f, dict) else f'{f:g}Hz'}"
                              f"-K{K or 'spec'}-{'free' if k is None else f'{k:g}'}"
                              for m, f, K, k, _ in POINTS])
def test_linear_verdict_agrees_with_simulation(tmp_path, machine, cutoff, K, k, stable):
    spec = _spec(tmp_path, machine, cutoff is not None)
    scenario = _scenario(tmp_path, "agreement", k, _overrides(cutoff, K, machine))
    analysis = LoopAnalysis(load_case(spec, scenario))
    point = analysis.contact(k, impedance=False) if k is not None else analysis.free_space()
    assert point.stable == stable, f"linear: ρ = {point.spectral_radius:.4f}"
    rec, info = run(spec, load_scenario(scenario), tmp_path / "gen", lambda *_: None)
    assert info["finite"]
    rms = _high_pass_rms(rec["u"], rec["t"], info["Ts"])
    assert (rms <= OSCILLATION_RMS) == point.stable, \
        f"linear ρ = {point.spectral_radius:.4f}, simulated valve high-pass rms {rms:.3g} (limit {OSCILLATION_RMS})"


# Without what the linear model leaves out (piston and contact Coulomb friction off in the plant, the
# friction compensation and the adaptation frozen in the controller), the simulated boundary is the
# linear one: 10 % either side of k_max_stable (1.08e4 N/m, the rig without a force filter). The runs
# hold the pressing pose (without stiction nothing holds a loop still) a little longer, as ρ = 1.009
# needs about 2 s to grow from quantisation to the oscillation limit.
MATCHED = [(9.7e3, True), (1.19e4, False)]


@pytest.mark.parametrize("k, stable", MATCHED, ids=[f"{k:g}" for k, _ in MATCHED])
def test_boundary_is_exact_for_the_plant_the_model_describes(tmp_path, k, stable):
    spec = _spec(tmp_path, "rig", False)
    overrides = {"actuators": {c: {"control": {"rho_friction": 0.0}} for c in ("lift_cylinder", "tilt_cylinder")},
                 "control": {"default": {"rho": 1.0e-12}}}
    scenario = _scenario(tmp_path, "matched", k, overrides, slide=3.0, dx=0.0)   # a hold: no stiction here
    scenario.write_text(scenario.read_text().replace("mu: 0.3", "mu: 0.0")
                        + "plant: {friction: {coulomb: 0.0, static: 0.0}}\n")
    point = LoopAnalysis(load_case(spec, scenario)).contact(k, impedance=False)
    assert point.stable == stable and abs(point.spectral_radius - 1) < 0.01
    rec, info = run(spec, load_scenario(scenario), tmp_path / "gen", lambda *_: None)
    rms = _high_pass_rms(rec["u"], rec["t"], info["Ts"])
    assert (rms <= OSCILLATION_RMS) == stable, f"linear ρ = {point.spectral_radius:.4f}, simulated rms {rms:.3g}"
