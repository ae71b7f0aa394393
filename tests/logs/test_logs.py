"""vdcgen.logs and vdcgen replay (issue 26, items 1 and 4): the log format read back to the same
doubles, every bad log one line naming its column and row (exit 2), and a simulate log replayed
to the last bit of its commands."""
import dataclasses

import numpy as np
import pytest

from vdcgen.cli import main
from vdcgen.logs import columns, read_log, write_log
from vdcgen.model import Model
from vdcgen.sim import load_scenario
from vdcgen.spec import load_spec

from ..conftest import SPECS

RIG = SPECS / "hydraulic_2dof.yaml"


@pytest.fixture(scope="module")
def rig():
    return Model(load_spec(RIG))


def _series(model, n=50, seed=1):
    """Random values over every column, Ts apart, with an isolated sensor dropout."""
    rng = np.random.default_rng(seed)
    cols = columns(model)
    sizes = {}
    for c in cols:
        sizes[c.port] = max(sizes.get(c.port, 0), c.index + 1)
    s = {p: rng.standard_normal((n, k)) * 10.0 ** rng.integers(-8, 8, (1, k)) for p, k in sizes.items()}
    s["t"] = (np.arange(n) * model.spec.sample_time).reshape(-1, 1)
    s["fault"] = rng.integers(0, 2 ** 20, n)
    s["pa"][7, 0] = np.nan
    return s


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_round_trip(rig, tmp_path, suffix):
    s = _series(rig)
    path = write_log(tmp_path / f"log{suffix}", rig, s, {"generator": "test"})
    log = read_log(path, rig)
    for port, v in s.items():
        got = log.series[port]
        assert got.shape == np.shape(v) or got.shape == (len(v),) and np.ndim(v) == 1, port
        assert np.array_equal(got.reshape(np.shape(v)), v, equal_nan=True), port   # bit for bit
    assert log.meta == {"generator": "test"}
    assert {c.name for c in columns(rig)} == set(log.present)


def _csv(tmp_path, rig, edit, sidecar=None):
    """The rig's log as CSV text, changed by edit(header cells, rows of cells), written."""
    s = _series(rig, n=400)
    path = write_log(tmp_path / "log.csv", rig, s, {})
    lines = path.read_text().splitlines()
    head, rows = lines[1].split(","), [r.split(",") for r in lines[2:]]
    head, rows = edit(head, rows)
    path.write_text("\n".join([lines[0], ",".join(head)] + [",".join(r) for r in rows]) + "\n")
    if sidecar:
        (tmp_path / "log.csv.units.yaml").write_text(sidecar)
    return path


def _drop(name):
    def edit(head, rows):
        i = next(k for k, h in enumerate(head) if h.startswith(name + " "))
        return head[:i] + head[i + 1:], [r[:i] + r[i + 1:] for r in rows]
    return edit


def _cell(name, row, value):
    def edit(head, rows):
        i = next(k for k, h in enumerate(head) if h.startswith(name + " "))
        rows[row][i] = value
        return head, rows
    return edit


def _cells(name, rows_, value):
    def edit(head, rows):
        i = next(k for k, h in enumerate(head) if h.startswith(name + " "))
        for k in rows_:
            rows[k][i] = value
        return head, rows
    return edit


def _head(old, new):
    def edit(head, rows):
        return [new if h == old else h for h in head], rows
    return edit


BAD = {   # edit → (the column, the file's row, a word of the problem); data row k is the file's row k + 3
    "missing": (_drop("pa[lift]"), "pa[lift]", 2, "missing"),
    "missing-reference": (_drop("chi_d[x]"), "chi_d[x]", 2, "references"),
    "unknown": (_head("pa[lift] (Pa)", "pa[lfit] (Pa)"), "pa[lfit]", 2, "pa[lift]"),
    "unit": (_head("q[tilt] (rad)", "q[tilt] (m)"), "q[tilt]", 2, "'rad'"),
    "not-increasing": (_cell("t", 10, "0.0"), "t", 13, "not increasing"),
    "rate": (lambda h, r: (h, [[repr(k * 0.001)] + x[1:] for k, x in enumerate(r)]), "t", 4, "sample time"),
    "nan-time": (_cell("t", 5, "nan"), "t", 8, "finite"),
    "nan-reference": (_cell("f_d[y]", 3, "nan"), "f_d[y]", 6, "finite"),
    "dead-sensor": (_cells("pb[tilt]", range(20, 400), ""), "pb[tilt]", 23, "dead sensor"),
    "ragged": (lambda h, r: (h, r[:9] + [r[9][:-2]] + r[10:]), "u[tilt]", 12, "cells"),
    "not-a-number": (_cell("dq[lift]", 4, "fast"), "dq[lift]", 7, "not a number"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_log_exits_2_naming_column_and_row(rig, tmp_path, capsys, case):
    edit, column, row, word = BAD[case]
    path = _csv(tmp_path, rig, edit)
    assert main(["replay", str(RIG), str(path), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert err.startswith(f"error: {path}:{row}: {column}: "), err
    assert word in err, err
    assert not (tmp_path / "out").exists()         # refused before anything was written


def test_units_convert_and_sidecar(rig, tmp_path):
    """bar in the header, deg in a sidecar: read as Pa and rad."""
    path = _csv(tmp_path, rig, _head("pa[lift] (Pa)", "pa[lift] (bar)"), sidecar="'q[tilt]': deg\n")
    log = read_log(path, rig)
    raw = np.genfromtxt(path, delimiter=",", skip_header=2)
    names = [c.name for c in columns(rig)]
    assert np.array_equal(log.series["pa"][:, 0], raw[:, names.index("pa[lift]")] * 1e5, equal_nan=True)
    assert np.array_equal(log.series["q"][:, 1], raw[:, names.index("q[tilt]")] * (np.pi / 180))


def test_npz_ragged_names_column(rig, tmp_path, capsys):
    s = _series(rig)
    path = write_log(tmp_path / "log.npz", rig, s, {})
    with np.load(path) as z:
        d = {k: z[k] for k in z.files}
    d["dq[tilt]"] = d["dq[tilt]"][:-3]
    np.savez(path, **d)
    assert main(["replay", str(RIG), str(path), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: {path}:47: dq[tilt]: has shape (47,)"), err


def _simulate_and_replay(tmp_path, spec, scenario, duration, suffix, real="double"):
    from vdcgen.sim.api import _simulate
    from vdcgen.replay import replay_log
    sc = dataclasses.replace(load_scenario(scenario, spec), duration=duration)
    log = tmp_path / f"run{suffix}"
    rec, s, _ = _simulate(spec, sc, tmp_path / "sim", lambda *a: None, plots=False, log_out=log, real=real)
    r = replay_log(spec, log, tmp_path / "replay", sc, progress=lambda *a: None, plots=False, real=real)
    return rec, r, log


def test_a_float_run_replays_bit_for_bit_with_the_float_step(tmp_path):
    """`simulate --real float` then `replay --real float`: the float step's commands again, to the
    last bit (the double step would differ by the float step's rounding)."""
    from vdcgen.replay import replay_log
    rec, r, log = _simulate_and_replay(tmp_path, RIG, "impedance-2", 0.5, ".csv", real="float")
    assert r["bit_for_bit"] and r["fault_differ"] == 0 and np.abs(rec["u"]).max() > 1e-3
    sc = dataclasses.replace(load_scenario("impedance-2", RIG), duration=0.5)
    assert not replay_log(RIG, log, tmp_path / "double", sc, progress=lambda *a: None, plots=False)["bit_for_bit"]


def test_rig_simulate_log_replays_bit_for_bit(tmp_path):
    """impedance-2 (its spec_overrides: the ramp filter) shortened to 1.5 s: the replayed commands
    are the run's to the last bit, the log's u the run's record."""
    rec, r, log = _simulate_and_replay(tmp_path, RIG, "impedance-2", 1.5, ".csv")
    assert r["samples"] == len(rec["t"]) > 400
    assert r["bit_for_bit"] and all(c["differ"] == 0 for c in r["commands"])
    assert r["fault_differ"] == 0
    got = read_log(log, Model(load_spec(RIG)))
    assert np.array_equal(got.series["u"], rec["u"])
    assert np.abs(rec["u"]).max() > 1e-3              # the run moved the valves
    report = (tmp_path / "replay" / "report.md").read_text()
    assert "equals the logged one to the last bit" in report
    assert r["log_meta"]["controller_spec_sha256"] == r["spec_sha256"]


def test_arm_simulate_log_replays_bit_for_bit(tmp_path):
    """serial_6dof's press-table, short, through a .npz log: the same to the last bit."""
    spec = SPECS / "serial_6dof.yaml"
    rec, r, _ = _simulate_and_replay(tmp_path, spec, "press-table", 0.3, ".npz")
    assert r["bit_for_bit"] and r["fault_differ"] == 0
    assert np.abs(rec["u"]).max() > 0


def test_replay_with_another_controller_reports_it(tmp_path, capsys):
    """The rig's log replayed with the spec alone (without impedance-2's filter): the commands
    differ, and the report says the log came from another controller spec."""
    from vdcgen.sim.api import _simulate
    sc = dataclasses.replace(load_scenario("impedance-2", RIG), duration=0.6)
    log = tmp_path / "run.csv"
    _simulate(RIG, sc, tmp_path / "sim", lambda *a: None, plots=False, log_out=log)
    assert main(["replay", str(RIG), str(log), "-o", str(tmp_path / "replay")]) == 0
    out = capsys.readouterr().out
    assert "bit for bit: no" in out
    assert "written by another controller spec" in (tmp_path / "replay" / "report.md").read_text()
