"""The controller in float (issue 25): `simulate --real float` runs the float build against the double
plant, and the float step's commands against the double step's over a recorded closed-loop run
(vdcgen.sim.replay; bench/float_accuracy.py measures every shipped spec's main scenarios).

The oracle of the float run's arithmetic is the float library itself called through the harness,
which converts at its interface: the run's record replayed through it gives the run's commands bit
for bit, which a loop handing double buffers to the float library would not."""
from __future__ import annotations

import dataclasses
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from tests.conftest import REFERENCE_SPECS, SPECS
from vdcgen.emit import cache as generated_cache
from vdcgen.emit.config import EmitConfig
from vdcgen.emit.writer import write_directory
from vdcgen.harness import Harness
from vdcgen.model import Model
from vdcgen.sim import compiled_loop, replay
from vdcgen.sim.api import WALL_CLOCK, _simulate, target_checks
from vdcgen.sim.loop import run
from vdcgen.sim.scenario import load_scenario
from vdcgen.spec import load_spec

from .test_compiled_loop import CASES          # a scenario per shipped spec touching its environment, shortened

RIG = SPECS / "hydraulic_2dof.yaml"
# |u_float - u_double| / full scale over CASES' runs (the rig: impedance-2's first 4 s), measured
# (x86-64, gcc -O2): open loop per sample (the recorded state given) / carrying its own state.
# The arms meet issue 25's 1e-4 (4e-6, 1.7e-5); the hydraulic specs, whose q̈_r is a filtered
# difference of q̇_r over Ts (E-24), miss it: the rig 3.0e-4 / 6.6e-4, the crane 1.1e-4 / 1.6e-4,
# the timber crane 1.3e-3 / 1.8e-3 (over whole scenarios: bench/float_accuracy.md)
BOUND = {"hydraulic_2dof": (1e-3, 2e-3), "crane_3dof": (5e-4, 1e-3), "timber_crane_4dof": (3e-3, 4e-3),
         "serial_6dof": (1e-4, 1e-4), "panda": (1e-4, 1e-4)}


@pytest.fixture(scope="module")
def rig_runs(tmp_path_factory):
    """{real: (rec, info, model, step)} of the rig's impedance-2, its first 4 s, with the controller
    in double and in float (simulate's builds)."""
    sc = dataclasses.replace(load_scenario("impedance-2", RIG), duration=4.0)
    out = {}
    for real in ("double", "float"):
        kept = replay.KeptBuilder(real)
        rec, info = run(RIG, sc, tmp_path_factory.mktemp(real), lambda *a: None, builder=kept)
        out[real] = (rec, info, *kept.built)
    return out


def _float_step(controller_spec, out: Path):
    """The float build's step of a controller spec: its translation unit alone (it needs no other),
    -O2 as simulate builds it."""
    model = Model(load_spec(controller_spec))
    write_directory(model, out, progress=lambda *a: None, config=EmitConfig(real="float"),
                    cache_dir=generated_cache.default_dir())
    name = f"{model.name}_controller_step"
    return Harness.from_sources([out / f"{name}.c"])[name]


@pytest.mark.parametrize("spec", sorted(REFERENCE_SPECS), ids=lambda p: p.stem)
def test_float_commands_near_the_double_steps_over_a_recorded_run(spec, tmp_path, rig_runs):
    """The double run's step inputs replayed: through the double step (its own state) they give the
    run's u and fault codes bit for bit; through the float step, open loop per sample and carrying
    its own state, u within BOUND of full scale and the same fault codes."""
    assert set(BOUND) == {p.stem for p in REFERENCE_SPECS}
    if spec == RIG:
        (rec, info, model, step), float_step = rig_runs["double"], rig_runs["float"][3]
    else:
        scen, duration = CASES[spec.stem]
        kept = replay.KeptBuilder()
        rec, info = run(spec, dataclasses.replace(load_scenario(scen, spec), duration=duration), tmp_path,
                        lambda *a: None, builder=kept)
        model, step = kept.built
        float_step = _float_step(info["controller_spec"], tmp_path / "float")
    assert float_step.library.real_size == 4 and step.library.real_size == 8
    inputs = replay.recorded(rec, info)
    ref = replay.replay(step, inputs)
    assert np.array_equal(ref.u, rec["u"][:, info["controlled"]]) and np.array_equal(ref.fault, rec["fault"])
    full = replay.full_scale(model)
    moved = float(np.max(np.abs(ref.u) / full))
    for mode, states, bound in (("open loop", ref.state, BOUND[spec.stem][0]), ("own state", None, BOUND[spec.stem][1])):
        got = replay.replay(float_step, inputs, states)
        d = replay.command_difference(got.u, ref.u, full)
        print(f"{spec.stem} {info['scenario'].name} {rec['t'][-1]:.3g} s, {mode}: max {d['max']:.2e}, rms {d['rms']:.2e}")
        assert moved > 10 * bound, f"{spec.stem}: the run hardly commands anything"
        assert d["max"] <= bound, (spec.stem, mode, d)
        assert replay.fault_agreement(got, ref)["differ"] == 0, (spec.stem, mode)


def test_the_compiled_loop_refuses_a_float_step(rig_runs):
    """A float run keeps the Python loop: applies() leaves a float step to it, and ClosedLoop
    refuses one outright (closed_loop.c would hand it double buffers)."""
    (_, info_d, _, double), (_, info_f, _, single) = rig_runs["double"], rig_runs["float"]
    assert (info_d["controller_real"], info_f["controller_real"]) == ("double", "float")
    assert info_d["loop"].startswith("compiled") and info_f["loop"] == "python"
    port = SimpleNamespace(sample_function=double, outputs_function=double)
    sensors = SimpleNamespace(readers=[])
    assert compiled_loop.applies(port, double, sensors) and not compiled_loop.applies(port, single, sensors)
    with pytest.raises(TypeError, match="casadi_real 4 bytes"):
        compiled_loop.ClosedLoop(port, single, {}, {}, sensors, {}, {}, None, None, [], 1, 1, 1)


def test_a_float_run_is_the_float_step_on_what_it_read(rig_runs):
    """simulate's loop with a float step: its record replayed through the float library called by
    the harness (which rounds the inputs to float and returns float64) gives the run's commands and
    fault codes bit for bit."""
    rec, info, _, single = rig_runs["float"]
    got = replay.replay(single, replay.recorded(rec, info))
    assert np.array_equal(got.u, rec["u"][:, info["controlled"]]) and np.array_equal(got.fault, rec["fault"])
    assert np.abs(rec["F_env"]).max() > 0.0 and np.abs(got.u).max() > 0.05


def test_the_float_loop_meets_impedance_2s_targets_as_double(tmp_path):
    """The rig's impedance-2 simulated with the controller in double and in float: summary.json says
    which; every target of the run (vdcgen.sim.api.targets; the real-time factor aside) is met
    by both."""
    verdicts = {}
    for real in ("double", "float"):
        _, s, _ = _simulate(RIG, "impedance-2", tmp_path / real, lambda *a: None, plots=False, real=real)
        assert s["controller_real"] == real and '"controller_real": "%s"' % real in (tmp_path / real / "summary.json").read_text()
        verdicts[real] = {label: ok for label, ok in target_checks("impedance-2", s) if label not in WALL_CLOCK}
    assert verdicts["double"] == verdicts["float"] and len(verdicts["float"]) >= 2, verdicts
    assert all(verdicts["float"].values()), verdicts
