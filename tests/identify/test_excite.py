"""vdcgen excite on the rig: within the limits and the valves' rates on a fine grid, a condition
number below the initial guess's, deterministic, the scenario runs in simulate; bad input exits 2."""
import re

import numpy as np
import pytest

from tests.conftest import SPECS
from vdcgen import cli
from vdcgen.controller.plausibility import SAFETY, joint_rate_bounds
from vdcgen.errors import SpecError
from vdcgen.identify.excite import RATE_SHARE, excite
from vdcgen.model import Model
from vdcgen.sim.scenario import load_scenario, parse_scenario
from vdcgen.spec import load_spec

RIG = SPECS / "hydraulic_2dof.yaml"


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("excite") / "traj.yaml"
    rc = cli.main(["excite", str(RIG), "-o", str(out), "--duration", "4", "--harmonics", "3", "--floor", "-1.6"])
    assert rc == 0
    return out


def test_trajectory_within_bounds(written):
    model = Model(load_spec(RIG))
    jp = load_scenario(written).joint_path
    t = np.linspace(0.0, jp.duration, 20001)
    q, dq, ddq = jp.series(t)
    lo = np.array([j.lower for j in model.joints])
    hi = np.array([j.upper for j in model.joints])
    assert np.all(q >= lo) and np.all(q <= hi)
    # RATE_SHARE of the valve's full flow (E-41) at each pose, recomputed here
    assert np.all(np.abs(dq) <= RATE_SHARE * joint_rate_bounds(model, q) / SAFETY * (1 + 1e-9))
    fk, _ = model.frame_functions("G")
    y = np.array(fk.map(len(t))(q.T)[0])[1]          # gravity along −y: height is y
    assert y.min() >= -1.6
    assert np.allclose(dq[[0, -1]], 0.0, atol=1e-9) and np.allclose(ddq[[0, -1]], 0.0, atol=1e-8)
    head = written.read_text()
    before, after = map(float, re.search(r"over one period: (\S+) \(the seeded initial guess: (\S+)\)", head).groups()[::-1])
    assert after < before


def test_simulate_runs_the_trajectory(written, tmp_path):
    assert cli.main(["simulate", str(RIG), "--scenario", str(written), "--out", str(tmp_path / "sim")]) == 0
    import json
    s = json.loads((tmp_path / "sim" / "summary.json").read_text())
    assert s["finite"] and s["controller_faults"] == 0 and s["contact_episodes"] == 0
    assert s["max_cartesian_error_m"] < 0.1


def test_deterministic_for_a_seed():
    model = Model(load_spec(RIG))
    runs = [excite(model, 3.0, 2, seed=4, progress=lambda s: None, max_iterations=5) for _ in range(2)]
    assert np.array_equal(runs[0].path.a, runs[1].path.a) and runs[0].cond == runs[1].cond
    assert not np.array_equal(excite(model, 3.0, 2, seed=5, progress=lambda s: None, max_iterations=5).path.a,
                              runs[0].path.a)


def test_bad_input_exits_2(tmp_path, capsys):
    out = str(tmp_path / "t.yaml")
    assert cli.main(["excite", str(RIG), "-o", out, "--duration", "0"]) == 2
    (tmp_path / "file").write_text("")
    assert cli.main(["excite", str(RIG), "-o", str(tmp_path / "file" / "t.yaml")]) == 2
    spec = tmp_path / "nolimits.yaml"
    spec.write_text(RIG.read_text().replace("    limits: {lower: -0.17, upper: 1.40}\n", "", 1))
    assert cli.main(["excite", str(spec), "-o", out]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "lift" in err[-1] and "limits" in err[-1] and "Traceback" not in "".join(err)


def test_joint_path_errors_name_key_and_line():
    text = ("name: x\nstart: [1.0, -1.0]\npath:\n  joints:\n    period: 4.0\n    q0: [0.5, -1.5]\n"
            "    a: [[0.1, 0.2]]\n    b: [[0.0, 0.0], [0.0, 0.0]]\n")
    with pytest.raises(SpecError) as e:
        parse_scenario(text, "s.yaml")
    assert str(e.value).startswith("s.yaml:7: path.joints.a: has 1 rows")
