"""The sweep file and its points, without a cluster: a bad file exits 2 in one line with file, line
and key path; points and draws are deterministic; results.csv reads back what it was given; the
journal keeps only this provenance's finished points."""
from __future__ import annotations

import pytest

from vdcgen.cli import main
from vdcgen.sweep import results
from vdcgen.sweep.points import check, expand
from vdcgen.sim.scenario import parse_scenario
from vdcgen.sweep.spec import parse_sweep

from .helpers import PRESS, RIG

SHIPPED = RIG.parents[0] / "sweeps"


def _file(tmp_path, text: str):
    (tmp_path / "press.yaml").write_text(PRESS)
    f = tmp_path / "sweep.yaml"
    f.write_text(text)
    return f


@pytest.mark.parametrize("text, where", [
    ("scenario: press.yaml\ngrdi: {delay: [0]}\n", ":2: grdi: unknown key"),
    ("scenario: impedance-22\n", ":1: scenario: no scenario named 'impedance-22'"),
    ("scenario: press.yaml\ngrid:\n  contact.k: [1.0e+5,\n    -1.0]\n", ":4: grid.contact.k[1]: must be > 0"),
    ("scenario: press.yaml\ngrid:\n  contact.stiffness: [1]\n", ":3: grid.contact.stiffness: 'contact.stiffness' is not"),
    ("scenario: press.yaml\ngrid:\n  spec_overrides.contact.force_filter:\n    - {cutoff: -2.0}\n",
     ":4: grid.spec_overrides.contact.force_filter[0].cutoff: must be > 0"),
    ("scenario: press.yaml\ngrid:\n  spec_overrides.actuators.lift: [{control: {k_x: 1}}]\n",
     ":3: grid.spec_overrides.actuators.lift[0]: no entry of the spec's actuators is named 'lift'"),
    ("scenario: press.yaml\ngrid:\n  plant.scale.frction: [1.0]\n", ":3: grid.plant.scale.frction[0]: unknown key"),
    ("scenario: press.yaml\ngrid:\n  delay: [0, 1.5]\n", ":3: grid.delay[1]: is 1.5"),
    ("scenario: press.yaml\nsamples: 4\nrandom:\n  plant.scale.friction: {normal: [0.1, 1.0]}\n",
     ":4: random.plant.scale.friction: sample 1 = "),
    ("scenario: press.yaml\nsamples: 4\nrandom:\n  plant.scale.valve: {uniform: [1.2, 0.8]}\n",
     ":4: random.plant.scale.valve.uniform: is [1.2, 0.8]"),
    ("scenario: press.yaml\nsamples: 4\n", ":2: samples: is given without 'random'"),
    ("scenario: press.yaml\nmetrics: [max_force_deviation]\n", ":2: metrics[0]: 'max_force_deviation' is not"),
    ("scenario: press.yaml\ngrid:\n  contact.k: [1.0e+5, 100000]\n", ":3: grid.contact.k[1]: repeats"),
    ("scenario: press.yaml\ngrid:\n  plant.scale: [1.0]\n", ":3: grid.plant.scale[0]: is 1.0"),
    ("scenario: press.yaml\ngrid: {plant.scale: [{friction: 2}], plant.scale.valve: [1.0]}\n",
     ":2: grid.plant.scale.valve: overlaps grid.plant.scale"),
    ("scenario: [press.yaml, press.yaml]\n", ":1: scenario[1]: 'press.yaml' is listed twice"),
    ("scenario: press.yaml\ngrid:\n  plane.tilt: [1]\n", ":3: grid.plane.tilt: 'plane.tilt' is not a plane field"),
    ("scenario: press.yaml\ngrid:\n  plane: [{point: [0, -0.75, 0], normal: [0, 1, 0]}]\n",
     ":3: grid.plane[0]: is given together with 'surface'"),
    ("scenario: press.yaml\ngrid:\n  surface: [null]\n  plane.normal: [[0, 1, 0]]\n",
     ":4: grid.plane.normal[0]: the point's plane.point: missing required key 'point'"),
    ("scenario: press-table\n", ":1: scenario: no scenario named 'press-table' for hydraulic_2dof.yaml"),
    ("scenario: press.yaml\ngrid: !!python/object:os.system [echo]\n", ":2: grid:"),
])
def test_a_bad_sweep_file_exits_2_with_file_line_and_key(tmp_path, capsys, text, where):
    f = _file(tmp_path, text)
    assert main(["sweep", str(RIG), str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"error: {f}{where}"), err
    assert not (tmp_path / "out").exists()


def test_bad_options_exit_2(tmp_path, capsys):
    f = _file(tmp_path, "scenario: press.yaml\n")
    assert main(["sweep", str(RIG), str(f), "--out", str(tmp_path / "o"), "--scheduler", "localhost"]) == 2
    assert "expected tcp://HOST:PORT" in capsys.readouterr().err
    assert main(["sweep", str(RIG), str(f), "--out", str(tmp_path / "o"), "--workers", "0"]) == 2
    assert main(["sweep", str(RIG / "nope.yaml"), str(f), "--out", str(tmp_path / "o")]) == 2


def test_points_are_the_product_with_stable_ids_and_scenario_files(tmp_path):
    f = _file(tmp_path, "scenario: press.yaml\nseed: 3\nsamples: 2\nrandom:\n  plant.scale.friction: "
              "{log-uniform: [0.5, 2.0]}\ngrid:\n  delay: [0, 1]\n  contact.k: [1.0e+5, 3.0e+5]\n")
    sweep = parse_sweep(f.read_text(), str(f))
    points = expand(sweep)
    check(points, RIG, sweep)
    assert len(points) == 8 and [p.index for p in points] == list(range(8))
    assert [p.values["delay"] for p in points[:4]] == [0, 0, 1, 1]
    assert len({p.values["plant.scale.friction"] for p in points}) == 2
    assert all(0.5 <= p.values["plant.scale.friction"] <= 2.0 for p in points)
    assert [p.id for p in expand(parse_sweep(f.read_text(), str(f)))] == [p.id for p in points]
    assert len({p.id for p in points}) == 8
    other = f.read_text().replace("grid:", "  plant.scale.beta: {uniform: [0.7, 1.3]}\ngrid:")
    more = expand(parse_sweep(other, str(f)))           # another key leaves the first key's draws alone
    assert [p.values["plant.scale.friction"] for p in more] == [p.values["plant.scale.friction"] for p in points]
    from vdcgen.sim.scenario import parse_scenario
    sc = parse_scenario(points[7].scenario_text)
    assert sc.name == f"press-{points[7].id}" and sc.delay == 1 and sc.contact["k"] == 3.0e5
    assert sc.plant == {"scale": {"friction": points[7].values["plant.scale.friction"]}}


def test_a_value_the_simulator_rejects_only_at_run_time_is_a_failed_point_not_a_bad_file(tmp_path):
    """A payload the cylinders cannot hold is a result of the study (status failed), not exit 2."""
    f = _file(tmp_path, "scenario: press.yaml\ngrid:\n  plant.scale.payload_mass: [10.0]\n")
    sweep = parse_sweep(f.read_text(), str(f))
    check(expand(sweep), RIG, sweep)
    from vdcgen.sweep.run import PointTask, run_point
    p = expand(sweep)[0]
    res = run_point(PointTask(p.id, RIG.name, RIG.read_text(), p.scenario_file, p.scenario_text, False))
    assert res["status"] == "failed" and "plant.scale.payload_mass" in res["error"] and "cannot hold" in res["error"]


def test_a_shipped_study_and_the_specs_own_scenarios_are_found_by_name(tmp_path):
    """`stiffness-filter` is the package's specs/sweeps/stiffness-filter.yaml (vdcgen.resources, as
    in a wheel); `press-table` is serial_6dof's own scenario, bound to its six task axes."""
    from vdcgen.resources import SWEEPS_DIR
    from vdcgen.sweep.spec import load_sweep
    named = load_sweep("stiffness-filter", RIG)
    assert named.file == str(SWEEPS_DIR / "stiffness-filter.yaml") and named.size == 90
    assert named.sha256 == load_sweep(SHIPPED / "stiffness-filter.yaml", RIG).sha256
    six = RIG.parent / "serial_6dof.yaml"
    f = tmp_path / "s6.yaml"
    f.write_text("scenario: press-table\ngrid:\n  contact.mu: [0.2, 0.6]\n")
    sweep = load_sweep(f, six)
    assert sweep.scenarios[0].path.resolve() == RIG.parent / "scenarios" / "serial_6dof" / "press-table.yaml"
    points = expand(sweep)
    check(points, six, sweep)
    assert [p.values for p in points] == [{"contact.mu": 0.2}, {"contact.mu": 0.6}]


def test_a_row_holds_the_swept_values_and_the_summarys_scalars_flattened():
    from vdcgen.sweep.points import Point
    point = Point(3, "abc", "press", {"noise": False, "plane": {"point": [0, 0, 0.2], "normal": [0, 0, 1]}}, "")
    summary = {"noise": True, "plane": {"point": [0.0, 0.0, 0.2], "normal": [0.0, 0.0, 1.0]},
               "max_valve_command": None, "pressure_range_Pa": [1.0e5, 2.0e7], "axes": ["x", "z"],
               "max_force_deviation_N": 12.5, "backend": "c",
               "limit_violations": {"j2": {"excursion": 0.01, "t_s": 1.5, "limit": "upper", "at": 1.2}}}
    r = results.row(point, {"status": "ok", "error": None, "summary": summary, "loop": {"loop_stable": True},
                            "built_controller": False, "point_s": 1.0, "worker": "w"})
    assert r == {"index": 3, "id": "abc", "status": "ok", "error": None, "base": "press", "noise": False,
                 "plane": {"point": [0, 0, 0.2], "normal": [0, 0, 1]}, "max_valve_command": None,
                 "max_force_deviation_N": 12.5, "backend": "c", "limit_violations.j2.excursion": 0.01,
                 "limit_violations.j2.t_s": 1.5, "limit_violations.j2.limit": "upper",
                 "limit_violations.j2.at": 1.2, "loop_stable": True, "built_controller": False, "point_s": 1.0,
                 "worker": "w"}
    free = results.row(point, {"status": "ok", "summary": {"plane": None, "limit_violations": {}}})
    assert "limit_violations" not in free and free["plane"] == point.values["plane"]
    text = results.csv_text([r, free])
    assert text.splitlines()[0].count("limit_violations.j2.") == 4 and "pressure_range_Pa" not in text


def test_csv_cells_read_back_as_written(tmp_path):
    rows = [{"index": 0, "id": "a", "status": "ok", "error": None, "base": "press", "x": 0.1 + 0.2,
             "f": {"cutoff": 2.0, "type": "ramp"}, "g": "none", "b": False, "n": 3, "big": 1.0e300}]
    (tmp_path / "r.csv").write_text(results.csv_text(rows))
    back = results.read_csv(tmp_path / "r.csv")[0]
    assert {k: back[k] for k in rows[0]} == rows[0]
    assert [c for c in back][-3:] == list(results.TAIL)


def test_the_journal_keeps_this_provenance_and_finished_points(tmp_path):
    j = results.Journal(tmp_path / "points.jsonl", "mine")
    j.append({"id": "a", "status": "ok"})
    j.append({"id": "b", "status": "lost", "error": "KilledWorker"})
    j.append({"id": "c", "status": "failed", "error": "x"})
    results.Journal(j.path, "theirs").append({"id": "d", "status": "ok"})
    with open(j.path, "a") as f:
        f.write('{"id": "e", "provenance": "mine", "res')         # a line cut by a kill
    assert sorted(j.load()) == ["a", "c"]


@pytest.mark.parametrize("name", ["stiffness-filter", "robustness", "paper-law", "paper-flow"])
def test_the_shipped_studies_are_valid(name):
    f = SHIPPED / f"{name}.yaml"
    sweep = parse_sweep(f.read_text(), str(f))
    points = expand(sweep)
    check(points, RIG, sweep)
    if name == "stiffness-filter":
        assert len(points) == 3 * 5 * 3 * 2
        assert [a.key for a in sweep.grid] == ["contact.k", "spec_overrides.contact.force_filter", "delay"]
    elif name == "paper-law":                  # the paper's law unfiltered, one plant factor at a time
        assert len(points) == 2 * 2 * 7 * 3 * 3 * 2 * 2 * 2 and not sweep.analysis
        assert {p.values["spec_overrides.contact.force_filter"] for p in points} == {"none"}
        assert [a.key for a in sweep.grid][1:] == ["force", "plant.scale", "plant.valve.spool_frequency",
                                                   "plant.sensors.pressure_bandwidth", "delay", "contact.damping",
                                                   "spec_overrides.actuators"]
        assert all(len(v) <= 1 for v in sweep.grid[2].values)       # one factor at a time
        sc = parse_scenario(points[-1].scenario_text)
        assert sc.force == "measured" and sc.spec_overrides["contact"]["force_filter"] == "none"
        assert sc.plant["sensors"]["pressure_bandwidth"] == 5.0
    elif name == "paper-flow":                 # the paper's experiments, its sensing, the plant's flow
        assert len(points) == 6 * 6 * 2 * 2
        assert [a.key for a in sweep.grid] == ["plant.scale.valve", "force", "spec_overrides.contact.force_filter"]
        assert {parse_scenario(p.scenario_text).force for p in points} == {"measured", "estimated"}
    else:
        assert sweep.samples >= 200 and len(points) >= 200
        assert {a.key for a in sweep.random} == {f"plant.scale.{k}" for k in ("payload_mass", "valve", "friction", "beta")}


def test_scenario_errors_name_the_base_file(tmp_path, capsys):
    (tmp_path / "broken.yaml").write_text("name: broken\npath: []\n")
    f = tmp_path / "s.yaml"
    f.write_text("scenario: broken.yaml\n")
    assert main(["sweep", str(RIG), str(f), "--out", str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err.startswith(f"error: {tmp_path / 'broken.yaml'}:2: path: is empty")


@pytest.mark.parametrize("values", [[0.981326985972043, 0.9813269859720434, 0.9813269859720427],  # a robustness run's
                                    [0.0, 0.0], [1e-3, 2e-3, 5e-3]])                               # loop_spectral_radius
def test_a_distribution_of_values_equal_to_rounding_is_one_bin_and_a_figure(tmp_path, values):
    """A metric the plant draws do not move (a controller pole) once stopped the robustness study
    with numpy's "too many bins for data range"; every value falls in the figure's bins."""
    import numpy as np
    from vdcgen.sweep.plots import bin_edges, plot_distribution
    edges = bin_edges(values)
    counts, _ = np.histogram(values, bins=edges)
    assert counts.sum() == len(values) and (len(edges) == 2) == (np.ptp(values) <= 1e-9 * max(map(abs, values)))
    rows = [{"m": v, "delay": d} for v in values for d in (0, 1)]
    out = plot_distribution(rows, "m", ["delay"], tmp_path / "m.png")
    assert out.stat().st_size > 0
