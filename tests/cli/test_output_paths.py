"""Every command's output path: a wrong kind or unwritable path exits 2 with one line and no
traceback, before the work; what vdcgen did not write is never overwritten by a directory
output; single files are replaced atomically; a closed stdout pipe ends quietly (exit 141)."""
import json
import os
import subprocess
import sys
import time

import pytest

from vdcgen.cli import main
from vdcgen.sim.scenario import parse_scenario

from ..conftest import ROOT, SPECS
from ..urdf.test_import import HAND_WRITTEN

SPEC = str(SPECS / "hydraulic_2dof.yaml")
TINY = "name: tiny\nstart: [2.0, -0.5]\npath: [{duration: 0.05}]\nduration: 0.05\n"


@pytest.fixture
def paths(tmp_path):
    """A directory, a file, a URDF and a tiny scenario to point commands at."""
    (tmp_path / "dir").mkdir()
    (tmp_path / "file").write_text("mine")
    (tmp_path / "robot.urdf").write_text(HAND_WRITTEN)
    (tmp_path / "tiny.yaml").write_text(TINY)
    (tmp_path / "scenario_dir.yaml").mkdir()
    return tmp_path


# (argv with {t} for the temporary directory, a fragment of the one error line)
BAD_PATHS = [
    (["graph", SPEC, "-o", "{t}/dir/"], "dir/: is a directory; expected a file path for the DOT graph"),
    (["graph", SPEC, "-o", "{t}/dir"], "dir: is a directory; expected a file path for the DOT graph"),
    (["graph", SPEC, "-o", "{t}/new/"], "new/: ends with '/', so it names a directory"),
    (["graph", SPEC, "-o", "{t}/file/g.dot"], "g.dot: cannot be created: {t}/file is a file"),
    (["check", SPEC, "--report", "{t}/dir/"], "dir/: is a directory; expected a file path for the report"),
    (["check", SPEC, "--report", "{t}/file/r.md"], "r.md: cannot be created: {t}/file is a file"),
    (["compile", SPEC, "-o", "/proc/x"], "/proc/x: cannot be written (No such file or directory)"),
    (["compile", SPEC, "-o", "{t}/file"], "file: is a file; expected a directory for the output"),
    (["compile", SPEC, "-o", "{t}/file/sub"], "sub: cannot be created: {t}/file is a file"),
    (["import-urdf", "{t}/robot.urdf", "-o", "{t}/dir"], "dir: is a directory; expected a file path for the spec YAML"),
    (["import-urdf", "{t}/robot.urdf", "-o", "{t}/dir/"], "dir/: is a directory"),
    (["import-urdf", "{t}/robot.urdf", "-o", "/proc/x.yaml"], "/proc/x.yaml: cannot be written"),
    (["simulate", SPEC, "--scenario", "{t}/scenario_dir.yaml", "--out", "{t}/o"],
     "scenario_dir.yaml: <file>: is a directory; expected a path to a scenario YAML file"),
    (["simulate", SPEC, "--scenario", "{t}/tiny.yaml", "--out", "{t}/file"], "file: is a file; expected a directory"),
    (["simulate", SPEC, "--scenario", "{t}/tiny.yaml", "--out", "{t}/file/sub"], "cannot be created: {t}/file is a file"),
    (["demo", "--out", "{t}/file"], "file: is a file; expected a directory"),
]


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    return lines[0]


@pytest.mark.parametrize("argv, message", BAD_PATHS, ids=[" ".join(a[:1] + a[2:]) for a, _ in BAD_PATHS])
def test_bad_output_path_is_one_line_exit_2(paths, capsys, argv, message):
    t0 = time.perf_counter()
    assert main([a.format(t=paths) for a in argv]) == 2
    assert message.format(t=paths) in one_error_line(capsys.readouterr().err)
    assert (paths / "file").read_text() == "mine"
    assert [p.name for p in paths.iterdir() if p.name.startswith(".")] == []
    assert not (paths / "o").exists()              # refused before any work
    assert time.perf_counter() - t0 < 30


def test_bad_paths_from_the_shell(paths):
    """The real entry point: stderr is one line, exit 2, never a traceback."""
    for argv, message in (BAD_PATHS[0], BAD_PATHS[6], BAD_PATHS[9], BAD_PATHS[13]):
        r = subprocess.run([sys.executable, "-m", "vdcgen.cli"] + [a.format(t=paths) for a in argv],
                           capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)))
        assert r.returncode == 2 and message.format(t=paths) in one_error_line(r.stderr)


def test_unwritable_directory_exits_2(paths, capsys):
    if os.geteuid() == 0:
        pytest.skip("root writes into read-only directories")
    ro = paths / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        assert main(["graph", SPEC, "-o", str(ro / "g.dot")]) == 2
        assert "is not writable" in one_error_line(capsys.readouterr().err)
        assert main(["compile", SPEC, "-o", str(ro / "fw")]) == 2
        assert "is not writable" in one_error_line(capsys.readouterr().err)
    finally:
        ro.chmod(0o700)


# ---------------------------------------------------------------- single files: replaced atomically
def test_single_files_are_replaced_atomically(paths, capsys):
    """A file the user names is replaced (that is what -o asks for), atomically, leaving no temporary."""
    dot, report, spec = paths / "g.dot", paths / "check.md", paths / "robot.yaml"
    for f in (dot, report, spec):
        f.write_text("old")
    assert main(["graph", SPEC, "-o", str(dot)]) == 0
    assert main(["check", SPEC, "--report", str(report)]) == 0
    assert main(["import-urdf", str(paths / "robot.urdf"), "-o", str(spec), "--no-check"]) == 0
    assert dot.read_text().startswith("digraph") and report.read_text().startswith("# Stability check")
    assert "name:" in spec.read_text()
    assert [p.name for p in paths.iterdir() if p.name.startswith(".")] == []
    assert main(["graph", SPEC, "-o", os.devnull]) == 0        # a device is written, not replaced
    assert os.path.exists(os.devnull) and not os.path.isfile(os.devnull)


# ---------------------------------------------------------------- simulate and demo directories
def test_simulate_out_follows_the_directory_rule(paths, capsys):
    out = paths / "run"
    argv = ["simulate", SPEC, "--scenario", str(paths / "tiny.yaml"), "--out", str(out)]
    assert main(argv) == 0 and main(argv) == 0               # a previous simulate output is fine
    listed = json.loads((out / "outputs.json").read_text())["files"]
    assert sorted(os.listdir(out)) == sorted(listed)
    (out / "my_notes.txt").write_text("mine")
    before = (out / "summary.json").read_bytes()
    assert main(argv) == 2
    line = one_error_line(capsys.readouterr().err)
    assert f"{out}: holds 'my_notes.txt', which vdcgen did not write" in line and "--force" in line
    assert (out / "summary.json").read_bytes() == before
    assert main(argv + ["--force"]) == 0
    assert (out / "my_notes.txt").read_text() == "mine"       # written into, not replaced


def test_simulate_refuses_a_compile_output_and_the_other_way_round(paths, capsys):
    comp, sim = paths / "fw", paths / "run"
    assert main(["compile", SPEC, "-o", str(comp)]) == 0
    capsys.readouterr()             # compile's progress (the retune box's verification on a cold cache)
    assert main(["simulate", SPEC, "--scenario", str(paths / "tiny.yaml"), "--out", str(comp)]) == 2
    assert "holds 'CMakeLists.txt'" in one_error_line(capsys.readouterr().err)
    assert main(["simulate", SPEC, "--scenario", str(paths / "tiny.yaml"), "--out", str(sim)]) == 0
    capsys.readouterr()
    assert main(["compile", SPEC, "-o", str(sim)]) == 2
    assert "holds 'generated'" in one_error_line(capsys.readouterr().err)


def test_demo_never_overwrites_a_readme_it_did_not_write(paths, capsys):
    out = paths / "repo"
    out.mkdir()
    (out / "README.md").write_text("# my project\n")
    t0 = time.perf_counter()
    assert main(["demo", "--out", str(out)]) == 2
    line = one_error_line(capsys.readouterr().err)
    assert f"{out}: holds 'README.md', which vdcgen did not write" in line
    assert time.perf_counter() - t0 < 5                     # before the first scenario runs
    assert (out / "README.md").read_text() == "# my project\n"


def test_demo_checks_every_scenario_directory_first(paths, capsys):
    out = paths / "report"
    (out / "soak").mkdir(parents=True)
    (out / "soak" / "data.csv").write_text("mine")
    (out / "check.md").write_text("another command's file: left alone")
    assert main(["demo", "--out", str(out)]) == 2
    assert "soak: holds 'data.csv'" in one_error_line(capsys.readouterr().err)
    assert sorted(os.listdir(out)) == ["check.md", "soak"]


def test_demo_claims_only_its_own_files(paths, capsys, monkeypatch):
    from vdcgen.sim import api
    out = paths / "report"
    out.mkdir()
    (out / "check.md").write_text("mine")
    monkeypatch.setattr(api, "list_scenarios", lambda spec=None: ["tiny"])
    monkeypatch.setattr(api, "load_scenario", lambda name, spec=None: parse_scenario(TINY, "tiny.yaml"))
    for _ in range(2):
        assert main(["demo", "--out", str(out), "--no-study", "--spec", SPEC]) == 0
    assert sorted(os.listdir(out)) == ["README.md", "check.md", "outputs.json", "tiny"]
    assert (out / "check.md").read_text() == "mine"


def test_demo_of_a_torque_arm_alone_has_its_section_and_no_rig(paths, monkeypatch):
    """--spec with no hydraulic spec: no paper experiments (they need cylinders), the arm's own table."""
    from vdcgen.sim import demo
    monkeypatch.setitem(demo.SHIPPED, "serial_6dof", ("free-space-6d",))
    out = paths / "report"
    assert main(["demo", "--out", str(out), "--spec", str(SPECS / "serial_6dof.yaml")]) == 0
    readme = (out / "README.md").read_text()
    assert "## serial_6dof" in readme and "| free-space-6d |" in readme and "| impedance-2 |" not in readme
    assert sorted(os.listdir(out / "serial_6dof")) == ["free-space-6d"]
    assert json.loads((out / "serial_6dof" / "free-space-6d" / "summary.json").read_text())["finite"] is True


# ---------------------------------------------------------------- broken pipe
def run_with_closed_stdout(argv, cwd) -> tuple[int, str]:
    p = subprocess.Popen([sys.executable, "-m", "vdcgen.cli"] + argv, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, cwd=cwd, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    p.stdout.close()                                  # the reader is gone before the first write
    err = p.stderr.read().decode()
    p.stderr.close()
    return p.wait(), err


@pytest.mark.parametrize("argv", [["validate", SPEC, SPEC], ["graph", SPEC, "-o", "g.dot"],
                                  ["simulate", SPEC, "--scenario", "tiny.yaml", "--out", "run"]],
                         ids=["validate", "graph", "simulate"])
def test_broken_pipe_ends_quietly(paths, argv):
    code, err = run_with_closed_stdout(argv, paths)
    assert code == 141 and err == "", err


# ---------------------------------------------------------------- symlinks and failures (issue 20)
def _snapshot(d):
    return {p.relative_to(d).as_posix(): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


def test_simulate_never_writes_through_a_symlink_in_its_output(paths, capsys):
    """The issue's finding: `simulate --out D` wrote through D/summary.json into the file it points to."""
    out, victim = paths / "run", paths / "victim.txt"
    argv = ["simulate", SPEC, "--scenario", str(paths / "tiny.yaml"), "--out", str(out)]
    assert main(argv) == 0
    victim.write_text("precious")
    (out / "summary.json").unlink()
    (out / "summary.json").symlink_to(victim)
    assert main(argv) == 2
    line = one_error_line(capsys.readouterr().err)
    assert f"{out}: holds 'summary.json', a symlink vdcgen did not create" in line
    assert victim.read_text() == "precious" and (out / "summary.json").is_symlink()
    assert main(argv + ["--force"]) == 0                      # the link is replaced, never followed
    assert victim.read_text() == "precious"
    assert not (out / "summary.json").is_symlink() and json.loads((out / "summary.json").read_text())["finite"]


def test_a_failure_mid_simulate_leaves_the_previous_output_whole(paths, capsys, monkeypatch):
    """A full disk while the run's files are written: the previous output stays, every file of it."""
    import errno
    from vdcgen.sim import api
    out = paths / "run"
    argv = ["simulate", SPEC, "--scenario", str(paths / "tiny.yaml"), "--out", str(out)]
    assert main(argv) == 0
    before = _snapshot(out)
    assert {"summary.json", "timeseries.npz", "tracking.png", "outputs.json"} <= set(before)

    def full_disk(rec, path):                 # after summary.json is written, before the time series
        raise OSError(errno.ENOSPC, "No space left on device", str(path))
    monkeypatch.setattr(api, "save_timeseries", full_disk)
    capsys.readouterr()
    assert main(argv) == 2
    assert "No space left on device" in one_error_line(capsys.readouterr().err)
    assert _snapshot(out) == before
    assert [p.name for p in paths.iterdir() if p.name.startswith(".")] == []


def test_simulate_force_keeps_what_vdcgen_did_not_write(paths, capsys):
    out = paths / "run"
    argv = ["simulate", SPEC, "--scenario", str(paths / "tiny.yaml"), "--out", str(out)]
    out.mkdir()                                              # the user's directory, no marker
    (out / "notes").mkdir()
    (out / "notes" / "a.txt").write_text("mine")
    (out / "outputs.json").write_text("{}")                  # not a vdcgen marker: replaced, not kept
    assert main(argv + ["--force"]) == 0
    assert (out / "notes" / "a.txt").read_text() == "mine" and (out / "summary.json").is_file()
    assert json.loads((out / "outputs.json").read_text())["generator"].startswith("vdcgen")


@pytest.mark.parametrize("argv", [["graph", SPEC, "-o", "{link}"], ["check", SPEC, "--report", "{link}"],
                                  ["import-urdf", "{t}/robot.urdf", "-o", "{link}", "--no-check"]],
                         ids=["graph", "check", "import-urdf"])
def test_a_named_file_that_is_a_symlink_is_replaced_not_followed(paths, capsys, argv):
    victim, link = paths / "victim.txt", paths / "out.file"
    victim.write_text("precious")
    link.symlink_to(victim)
    assert main([a.format(t=paths, link=link) for a in argv]) == 0
    assert victim.read_text() == "precious"
    assert not link.is_symlink() and link.stat().st_size > 0
    assert [p.name for p in paths.iterdir() if p.name.startswith(".")] == []


def test_claimed_directories_refuse_or_replace_symlinks(tmp_path):
    """zwidth, sweep and demo write through claim_dir: a symlink where an output goes is refused
    (exit 2, named), or with --force unlinked and written as a file; its target is left alone."""
    from vdcgen import output_paths as op
    d, victim = tmp_path / "d", tmp_path / "victim.txt"
    victim.write_text("precious")
    op.claim_dir(d, "outputs.json", ["zwidth.json", "points.jsonl"])
    (d / "zwidth.json").symlink_to(victim)
    with pytest.raises(op.OutputPathError, match="holds 'zwidth.json', a symlink vdcgen did not create"):
        op.claim_dir(d, "outputs.json", ["zwidth.json", "points.jsonl"])
    op.claim_dir(d, "outputs.json", ["zwidth.json", "points.jsonl"], force=True)
    assert not os.path.lexists(d / "zwidth.json") and victim.read_text() == "precious"
    from vdcgen.sweep.results import Journal
    (d / "points.jsonl").symlink_to(victim)                     # appeared after the claim
    with pytest.raises(op.OutputPathError, match="points.jsonl: cannot be appended to"):
        Journal(d / "points.jsonl", "p").append({"id": "a", "status": "ok"})
    op.atomic_write(d / "points.jsonl", "x\n")
    assert victim.read_text() == "precious" and (d / "points.jsonl").read_text() == "x\n"


def test_vdcgen_cache_covers_every_cache_with_a_read_only_home(paths, capsys, monkeypatch):
    """Issue 20: with $VDCGEN_CACHE set, nothing is written under HOME (the plant cache ignored it).
    The suite's own cache is reused when it has one, so the compiled plant and controller are warm."""
    from pathlib import Path
    home = paths / "home"
    home.mkdir()
    home.chmod(0o500)
    cache = Path(os.environ.get("VDCGEN_CACHE") or paths / "cache")
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.setenv("VDCGEN_CACHE", str(cache))
    monkeypatch.setenv("MPLCONFIGDIR", "")
    monkeypatch.delenv("MPLCONFIGDIR")                 # restored (absent) after the test
    (paths / "measured.yaml").write_text(TINY.replace("name: tiny", "name: measured") + "force: measured\n")
    try:
        assert main(["simulate", SPEC, "--scenario", str(paths / "measured.yaml"), "--out", str(paths / "run")]) == 0
    finally:
        home.chmod(0o700)
    assert os.listdir(home) == []
    summary = json.loads((paths / "run" / "summary.json").read_text())
    assert Path(summary["controller_spec"]).parent == paths / "run" / "generated" / "specs"   # named as it is now
    assert Path(summary["controller_spec"]).is_file()
    assert list((cache / "sim-plant").glob("plant_*.c")) and list((cache / "build").glob("lib*.so.sha256"))
    assert list((cache / "generated").glob("*.sha256")) and os.environ["MPLCONFIGDIR"] == str(cache / "matplotlib")
