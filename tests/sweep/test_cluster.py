"""`vdcgen sweep` on real processes: a `dask scheduler` with two `dask worker`s on 127.0.0.1, and the
default local cluster. The rows equal plain `vdcgen simulate` runs of the points' scenario files;
a worker killed mid-run has its points retried; a killed sweep resumes; other code on a worker
exits 2."""
from __future__ import annotations

import json
import signal
import subprocess

import pytest

from vdcgen.sim.api import simulate
from vdcgen.sim.summary import METRICS, NESTED, TEXT
from vdcgen.sweep.results import NONDETERMINISTIC, read_csv

from .helpers import RIG, journal_lines, run_sweep, start_cluster, sweep_cmd, env, wait_for_lines

TIMINGS = set(NONDETERMINISTIC) | {"controller_spec"}      # controller_spec: a path in simulate's --out
ARM = RIG.parent / "serial_6dof.yaml"
TILTED = [0.0, 0.0872, 0.9962]                             # 5° about x
ARM_GRID = f"""description: serial_6dof's press-table on its own table and on one tilted by 5 degrees
scenario: press-table
grid:
  surface: [null]
  plane: [{{point: [0, 0, 0.1998], normal: [0, 0, 1]}}, {{point: [0, 0, 0.1998], normal: {TILTED}}}]
metrics: [max_force_deviation_N, max_orientation_error_rad]
"""


def _scalars(summary: dict) -> dict:
    """What results.csv holds of a summary.json: its numbers, flags and text, the mappings of
    scalars by dotted keys at any depth (limit_violations.<joint>.excursion), no lists, no null list or mapping."""
    out = {}
    for k, v in summary.items():
        if k in TIMINGS or isinstance(v, list) or (v is None and k in NESTED):
            continue
        if isinstance(v, dict):        # mappings of mappings too (rendered_impedance.<axis>.deviation_parts.*)
            stack = [(f"{k}.", v)]
            while stack:
                prefix, d = stack.pop()
                for f, x in d.items():
                    if isinstance(x, dict):
                        stack.append((f"{prefix}{f}.", x))
                    elif not isinstance(x, list):
                        out[prefix + f] = x
        else:
            out[k] = v
    return out


def _keys_are_known(summary: dict) -> None:
    """Every key of summary.json is a metric (a number or flag), text, or a list or mapping."""
    assert set(summary) <= set(METRICS) | set(TEXT) | set(NESTED) | {"controller_spec"}, \
        set(summary) - set(METRICS) - set(TEXT) - set(NESTED)
    assert all(v is None or isinstance(v, (bool, int, float)) for k, v in summary.items() if k in METRICS)
    assert all(v is None or isinstance(v, (list, dict)) for k, v in summary.items() if k in NESTED)


@pytest.fixture(scope="module")
def grid_run(cluster, study, tmp_path_factory):
    out = tmp_path_factory.mktemp("grid") / "out"
    res = run_sweep(study, out, "--scheduler", cluster.address, "--workers", "2")
    assert res.returncode == 0, res.stderr
    return out, res


def test_rows_equal_plain_simulate_runs(grid_run, tmp_path):
    out, res = grid_run
    rows = read_csv(out / "results.csv")
    assert len(rows) == 6 and [r["index"] for r in rows] == list(range(6))
    assert {r["status"] for r in rows} == {"ok"}
    for r in rows:
        summary = simulate(RIG, str(out / "scenarios" / f"{r['id']}.yaml"), tmp_path / r["id"],
                           progress=lambda *a: None)
        _keys_are_known(summary)
        serial = _scalars(summary)
        mine = {k: v for k, v in r.items() if k in serial}
        assert mine == serial, r["id"]
        assert {k for k, v in r.items() if v is not None} >= {k for k, v in serial.items() if v is not None}
    assert [r["contact.k"] for r in rows[::2]] == [3.0e4, 1.0e5, 3.0e5]
    assert all(r["loop_at"] == "contact" and r["loop_spectral_radius"] > 0 for r in rows)


def test_each_worker_builds_each_controller_once(grid_run):
    rows = read_csv(grid_run[0] / "results.csv")
    built = [(r["worker"], r["spec_overrides.contact.force_filter"] == 0.8) for r in rows if r["built_controller"]]
    assert len(built) == len(set(built)) <= 4 < len(rows) + 1         # 2 controllers × 2 workers at most


def test_sweep_json_records_study_and_provenance(grid_run, cluster, study):
    out, res = grid_run
    doc = json.loads((out / "sweep.json").read_text())
    p = doc["provenance"]
    assert doc["complete"] and doc["run"] == {"points": 6, "rows": 6, "skipped": 0}
    assert p["scheduler"] == cluster.address and p["workers"] == 2 and p["version"] and len(p["sources_sha256"]) == 64
    import hashlib
    assert p["spec_sha256"] == hashlib.sha256(RIG.read_bytes()).hexdigest()
    assert doc["study"]["grid"]["contact.k"] == [3.0e4, 1.0e5, 3.0e5] and doc["study"]["points"] == 6
    assert doc["headline"]["status"]["ok"] == 6
    assert {f.name for f in (out / "plots").iterdir()} == {"max_force_deviation_N.png", "loop_spectral_radius.png"}
    assert "| spec_overrides.contact.force_filter | contact.k = 3e+04 |" in (out / "report.md").read_text()
    assert "6/6 points" in res.stderr and "status: 6 ok" in res.stdout


def test_a_six_axis_arm_on_a_plane_of_the_sweep(cluster, tmp_path):
    """serial_6dof's own scenario press-table by name, its table given as `plane` instead of
    `surface`, flat and tilted: the flat point equals a plain simulate of press-table itself (the
    same table), the tilted one a plain simulate of its scenario file; orientation and limit keys
    come through."""
    f = tmp_path / "arm.yaml"
    f.write_text(ARM_GRID)
    out = tmp_path / "out"
    res = run_sweep(f, out, "--scheduler", cluster.address, "--workers", "2", spec=ARM)
    assert res.returncode == 0, res.stderr
    flat, tilted = read_csv(out / "results.csv")
    assert (flat["status"], tilted["status"]) == ("ok", "ok") and tilted["plane"]["normal"] == TILTED
    same_table = _scalars(simulate(ARM, "press-table", tmp_path / "press-table", progress=lambda *a: None))
    assert same_table.pop("surface_y_m") == 0.1998 and flat["surface_y_m"] is None
    assert same_table.pop("scenario") == "press-table" and flat["scenario"] == f"press-table-{flat['id']}"
    assert {k: v for k, v in flat.items() if k in same_table} == same_table
    summary = simulate(ARM, str(out / "scenarios" / f"{tilted['id']}.yaml"), tmp_path / "tilted",
                       progress=lambda *a: None)
    _keys_are_known(summary)
    assert {k: v for k, v in tilted.items() if k in _scalars(summary)} == _scalars(summary)
    assert summary["plane"]["normal"] == pytest.approx([x / sum(y * y for y in TILTED) ** 0.5 for x in TILTED])
    for r in (flat, tilted):
        assert r["max_orientation_error_rad"] > 0 and r["max_limit_excursion"] == 0.0
        assert r["max_valve_command"] is None and r["max_effort_fraction"] > 0
        assert r["loop_at"] == "contact" and r["loop_stable"] is True
    assert tilted["max_force_deviation_N"] != flat["max_force_deviation_N"]


def test_a_worker_killed_mid_run_has_its_points_retried(cluster, study, tmp_path):
    out = tmp_path / "out"
    proc = subprocess.Popen(sweep_cmd(study, out, "--scheduler", cluster.address), env=env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_for_lines(out, 1, proc)
        victim = cluster.workers[0]
        cluster.kill(victim)
        stdout, stderr = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
        cluster.start_worker()
        cluster.wait_for(2)
    assert proc.returncode == 0, stderr
    rows = read_csv(out / "results.csv")
    assert len(rows) == 6 and {r["status"] for r in rows} == {"ok"}
    assert sum(not r["worker"].endswith(f":{victim.pid}") for r in rows) >= 5 - 1     # the survivor ran the rest


def test_a_killed_sweep_resumes_and_skips_finished_points(cluster, study, tmp_path, grid_run):
    out = tmp_path / "out"
    proc = subprocess.Popen(sweep_cmd(study, out, "--scheduler", cluster.address), env=env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_for_lines(out, 2, proc)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    before = journal_lines(out)
    assert 2 <= before < 6
    res = run_sweep(study, out, "--scheduler", cluster.address)
    assert res.returncode == 0, res.stderr
    skipped = int(res.stdout.split("points: ")[1].split(" from")[0])
    assert skipped >= 2 and f"{skipped} already in" in res.stderr
    rows = read_csv(out / "results.csv")
    assert [r["id"] for r in rows] == [r["id"] for r in read_csv(grid_run[0] / "results.csv")]
    assert journal_lines(out) == 6                           # compacted: one line per point
    again = run_sweep(study, out, "--scheduler", "tcp://127.0.0.1:9")    # nothing to run: no cluster needed
    assert again.returncode == 0 and "6 from an earlier run, 0 run" in again.stdout


def test_the_default_local_cluster_gives_the_same_rows(study, grid_run, tmp_path):
    out = tmp_path / "out"
    res = run_sweep(study, out, "--workers", "2")
    assert res.returncode == 0, res.stderr
    assert json.loads((out / "sweep.json").read_text())["provenance"]["scheduler"] == "local"
    local, remote = read_csv(out / "results.csv"), read_csv(grid_run[0] / "results.csv")
    drop = set(NONDETERMINISTIC)
    assert [{k: v for k, v in r.items() if k not in drop} for r in local] == \
        [{k: v for k, v in r.items() if k not in drop} for r in remote]


def _fake_vdcgen(root, version: str, with_sweep: bool):
    """A vdcgen package that is not this one: another version, or one without the sweep modules."""
    pkg = root / "vdcgen"
    (pkg / "sweep").mkdir(parents=True)
    (pkg / "__init__.py").write_text(f"__version__ = {version!r}\n")
    if with_sweep:
        from vdcgen import source_hash
        from vdcgen.sweep import identity
        (pkg / "source_hash.py").write_text(open(source_hash.__file__).read())
        (pkg / "sweep" / "__init__.py").write_text("")
        (pkg / "sweep" / "identity.py").write_text(open(identity.__file__).read().replace(
            'importlib.import_module("vdcgen.sweep.run")', "pass"))
    return str(root)


@pytest.mark.parametrize("with_sweep, words", [(True, ["runs vdcgen 9.9.9", "expected the same vdcgen"]),
                                               (False, ["cannot run vdcgen's points", "ModuleNotFoundError"])])
def test_a_worker_with_other_code_exits_2(tmp_path, study, with_sweep, words):
    c = start_cluster(tmp_path, 0)
    try:
        c.start_worker(pythonpath=_fake_vdcgen(tmp_path / "fake", "9.9.9", with_sweep))
        c.wait_for(1)
        res = run_sweep(study, tmp_path / "out", "--scheduler", c.address)
    finally:
        c.stop()
    assert res.returncode == 2, res.stderr
    err = res.stderr.strip().splitlines()[-1]
    assert err.startswith("error: worker tcp://127.0.0.1:") and all(w in err for w in words)
