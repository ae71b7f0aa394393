"""The machines of bench/machines/ (not shipped: bench/agreement.py --with-bench-machines) stay
valid as the code changes: each spec parses, and each of its scenarios passes simulate's
preflight (the controller's spec, the start pose by inverse kinematics, the rest state), nothing
compiled. The excavator's start pose is checked against its planar kinematics in closed form."""
from pathlib import Path

import numpy as np
import pytest

from vdcgen.spec import load_spec
from vdcgen.sim.preflight import prepare
from vdcgen.sim.scenario import load_scenario

MACHINES = Path(__file__).resolve().parents[2] / "bench" / "machines"
SPECS = sorted(MACHINES.glob("*.yaml"))
SCENARIOS = sorted((MACHINES / "scenarios").glob("*.yaml"))
EXCAVATOR = MACHINES / "excavator_3dof.yaml"


def test_the_bench_machines_are_there():
    assert EXCAVATOR in SPECS
    assert {p.stem for p in SCENARIOS} >= {"free-move", "ground-press"}


@pytest.mark.parametrize("path", SPECS, ids=lambda p: p.stem)
def test_machine_validates(path):
    spec = load_spec(path)
    assert spec.contact is not None and spec.impedance is not None
    moving = [j for j in spec.joints if j.type != "fixed"]
    assert all(spec.actuator_of(j.name) is not None for j in moving)


def planar_tip(q, links=(2.6, 1.3, 0.7), pitch_offset=-2.0):
    """x, z and the pitch of the teeth: three links in the X-Z plane turning about −Y (the spec's
    comments: link lengths, {G}'s rpy)."""
    a = np.cumsum(q)
    x = sum(l * np.cos(t) for l, t in zip(links, a))
    z = sum(l * np.sin(t) for l, t in zip(links, a))
    return np.array([x, z, -a[-1] + pitch_offset])


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_excavator_scenario_passes_the_preflight(path, tmp_path):
    setup = prepare(EXCAVATOR, load_scenario(path), tmp_path)
    assert setup.samples > 0
    assert np.allclose(planar_tip(setup.q0), setup.scenario.start, atol=1e-6)
    assert np.allclose(setup.q0, [0.302, -1.401, -1.001], atol=2e-3)   # the scenarios' comment
    spec = load_spec(EXCAVATOR)
    for j, q in zip([j for j in spec.joints if j.type != "fixed"], setup.q0):
        assert j.lower < q < j.upper
