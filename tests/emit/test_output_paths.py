"""`vdcgen compile -o DIR` never loses data: the directory rules, user edits, the swap and the
recovery after a killed run (vdcgen/output_paths.py)."""
import hashlib
import json
import os
import subprocess
import sys

import pytest

from vdcgen import output_paths as op
from vdcgen.cli import main

from ..conftest import SPECS

SPEC = str(SPECS / "hydraulic_2dof.yaml")


def compile_to(out, *extra) -> int:
    return main(["compile", SPEC, "-o", str(out), *extra])


def snapshot(d):
    return {p.name: p.read_bytes() for p in sorted(d.iterdir())}


def hidden(d):
    return sorted(p.name for p in d.iterdir() if p.name.startswith("."))


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    return lines[0]


def dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """One compile of the reference rig: {file name: bytes}."""
    out = tmp_path_factory.mktemp("ref") / "rig"
    assert compile_to(out) == 0
    return snapshot(out)


# ---------------------------------------------------------------- the directory rules
def test_absent_directory_and_missing_parents_are_created(tmp_path, reference, capsys):
    out = tmp_path / "a" / "b" / "rig"
    assert compile_to(out) == 0
    assert snapshot(out) == reference and hidden(out.parent) == []


def test_empty_directory_is_filled(tmp_path, reference, capsys):
    out = tmp_path / "rig"
    out.mkdir()
    assert compile_to(out) == 0
    assert snapshot(out) == reference


def test_previous_output_and_its_build_products_are_replaced(tmp_path, reference, capsys):
    out = tmp_path / "rig"
    assert compile_to(out) == 0
    for product in ("example", "hydraulic_2dof.o", "libhydraulic_2dof.a"):   # what `make` leaves
        (out / product).write_text("stale")
    (out / "hydraulic_2dof_regressor.casadi").unlink()        # a file gone missing: still ours
    assert compile_to(out) == 0
    assert snapshot(out) == reference and hidden(tmp_path) == []
    assert "warning" not in capsys.readouterr().err


@pytest.mark.parametrize("intruder", ["main.c", "notes/", ".hidden"])
def test_foreign_entry_exits_2_names_it_and_keeps_everything(tmp_path, capsys, intruder):
    out = tmp_path / "fw"
    out.mkdir()
    name = intruder.rstrip("/")
    if intruder.endswith("/"):
        (out / name).mkdir()
        (out / name / "todo.txt").write_text("mine")
    else:
        (out / name).write_text("x\n")
    assert compile_to(out) == 2
    line = one_error_line(capsys.readouterr().err)
    assert line == (f"error: {out}: holds '{name}', which vdcgen did not write; expected an absent or "
                    "empty directory or a previous vdcgen output (use --force to replace it)")
    assert sorted(os.listdir(out)) == [name] and hidden(tmp_path) == []
    assert compile_to(out, "--force") == 0
    assert not (out / name).exists() and (out / "manifest.json").is_file()


def test_foreign_file_in_a_previous_output_is_refused(tmp_path, capsys):
    out = tmp_path / "fw"
    assert compile_to(out) == 0
    (out / "calibration.csv").write_text("1,2\n")
    before = snapshot(out)
    assert compile_to(out) == 2
    assert "holds 'calibration.csv'" in one_error_line(capsys.readouterr().err)
    assert snapshot(out) == before


def test_a_manifest_vdcgen_did_not_write_claims_nothing(tmp_path, capsys):
    out = tmp_path / "fw"
    out.mkdir()
    (out / "manifest.json").write_text(json.dumps({"files": ["manifest.json", "main.c"]}))
    (out / "main.c").write_text("int main(void) { return 0; }\n")
    assert compile_to(out) == 2
    assert "holds 'main.c'" in one_error_line(capsys.readouterr().err)
    assert (out / "main.c").exists()


def test_a_file_where_the_directory_should_be_exits_2(tmp_path, capsys):
    out = tmp_path / "fw"
    out.write_text("mine")
    assert compile_to(out, "--force") == 2
    assert one_error_line(capsys.readouterr().err) == f"error: {out}: is a file; expected a directory for the output"
    assert out.read_text() == "mine"


def test_the_current_directory_is_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert compile_to(".") == 2
    assert "is the current directory" in one_error_line(capsys.readouterr().err)
    assert os.listdir(tmp_path) == []


def test_a_symlinked_output_is_written_through(tmp_path, reference, capsys):
    real = tmp_path / "real"
    link = tmp_path / "link"
    link.symlink_to(real, target_is_directory=True)
    assert compile_to(link) == 0 and compile_to(link) == 0
    assert link.is_symlink() and snapshot(real) == reference


# ---------------------------------------------------------------- the manifest and user edits
def test_manifest_records_every_file_and_its_sha256(tmp_path, capsys):
    out = tmp_path / "rig"
    assert compile_to(out) == 0
    man = json.loads((out / "manifest.json").read_text())
    assert sorted(os.listdir(out)) == man["files"]
    assert sorted(man["sha256"]) == [f for f in man["files"] if f != "manifest.json"]
    for f, h in man["sha256"].items():
        assert hashlib.sha256((out / f).read_bytes()).hexdigest() == h
    assert man["build_products"] == ["example", "hydraulic_2dof.o", "hydraulic_2dof_controller_step.o",
                                     "hydraulic_2dof_diagnostics.o", "libhydraulic_2dof.a"]
    clean = next(ln for ln in (out / "Makefile").read_text().splitlines() if ln.startswith("\trm -f "))
    assert sorted(clean.split()[2:]) == man["build_products"]          # what `make clean` removes
    assert op.is_complete(out, "manifest.json")


def test_edited_example_main_is_kept_with_a_warning(tmp_path, reference, capsys):
    out = tmp_path / "rig"
    assert compile_to(out) == 0
    mine = reference["example_main.c"] + b"/* my loop */\n"
    (out / "example_main.c").write_bytes(mine)
    for _ in range(2):                                   # kept again on the next compile, too
        assert compile_to(out) == 0
        err = capsys.readouterr().err
        assert f"warning: {out / 'example_main.c'}: edited since vdcgen wrote it; kept" in err
        assert (out / "example_main.c").read_bytes() == mine
        ours = ("example_main.c", "manifest.json")
        assert {k: v for k, v in snapshot(out).items() if k not in ours} == \
               {k: v for k, v in reference.items() if k not in ours}
        man = json.loads((out / "manifest.json").read_text())        # the manifest tells what is there
        assert man["user_edited"] == ["example_main.c"]
        assert man["sha256"]["example_main.c"] == hashlib.sha256(mine).hexdigest()
    (out / "example_main.c").unlink()                    # deleting it brings the template back
    assert compile_to(out) == 0
    assert snapshot(out) == reference and "warning" not in capsys.readouterr().err


def test_edited_example_main_is_kept_even_with_force(tmp_path, capsys):
    out = tmp_path / "rig"
    assert compile_to(out) == 0
    (out / "example_main.c").write_text("/* mine */\n")
    (out / "notes.txt").write_text("x")
    assert compile_to(out, "--force") == 0
    assert (out / "example_main.c").read_text() == "/* mine */\n" and not (out / "notes.txt").exists()
    assert "kept" in capsys.readouterr().err


def test_edited_generated_file_is_replaced_with_a_warning(tmp_path, reference, capsys):
    out = tmp_path / "rig"
    assert compile_to(out) == 0
    (out / "hydraulic_2dof.c").write_bytes(reference["hydraulic_2dof.c"] + b"/* patch */\n")
    assert compile_to(out) == 0
    err = capsys.readouterr().err
    assert f"warning: {out / 'hydraulic_2dof.c'}: edited since vdcgen wrote it; replaced" in err
    assert snapshot(out) == reference


def test_output_of_an_older_vdcgen_without_checksums(tmp_path, reference, capsys):
    """No sha256 in the old manifest: an unchanged example_main.c is replaced silently, a changed
    one is kept (vdcgen cannot tell an edit from an older template) with a warning that says so."""
    out = tmp_path / "rig"
    assert compile_to(out) == 0
    man = json.loads((out / "manifest.json").read_text())
    del man["sha256"], man["build_products"]
    (out / "manifest.json").write_text(json.dumps(man))
    assert compile_to(out) == 0
    assert snapshot(out) == reference and "warning" not in capsys.readouterr().err
    (out / "manifest.json").write_text(json.dumps(man))
    (out / "example_main.c").write_text("/* older template */\n")
    assert compile_to(out) == 0
    assert "no checksum to tell an edit" in capsys.readouterr().err
    assert (out / "example_main.c").read_text() == "/* older template */\n"


# ---------------------------------------------------------------- swap and recovery
def test_two_rename_fallback_replaces_the_output(tmp_path, reference, capsys, monkeypatch):
    monkeypatch.setattr(op, "_exchange", lambda a, b: False)
    out = tmp_path / "rig"
    out.mkdir()
    (out / "stale.txt").write_text("x")
    assert compile_to(out, "--force") == 0 and compile_to(out) == 0
    assert snapshot(out) == reference and hidden(tmp_path) == []


def test_recover_restores_an_old_output_a_kill_left_without_its_directory(tmp_path, reference, capsys):
    out = tmp_path / "rig"
    assert compile_to(out) == 0
    pid = dead_pid()
    old = tmp_path / f".rig.old-{pid}-0000beef"
    out.rename(old)                                   # as if killed between the two renames
    partial = tmp_path / f".rig.tmp-{pid}-0000cafe"    # and its half-written new output
    partial.mkdir()
    (partial / "hydraulic_2dof.c").write_text("/* half")
    op.recover(out, "manifest.json")
    assert snapshot(out) == reference and hidden(tmp_path) == []


def test_an_incomplete_old_output_is_not_restored(tmp_path, capsys):
    out = tmp_path / "rig"
    assert compile_to(out) == 0
    old = tmp_path / f".rig.old-{dead_pid()}-0000beef"
    out.rename(old)
    (old / "hydraulic_2dof.h").unlink()
    assert compile_to(out) == 0                        # a fresh output instead
    assert op.is_complete(out, "manifest.json") and hidden(tmp_path) == []


def test_cleanup_touches_only_dead_vdcgen_temporaries(tmp_path, capsys):
    out = tmp_path / "rig"
    dead, live = dead_pid(), os.getpid()
    stale = [tmp_path / f".rig.tmp-{dead}-12345678", tmp_path / f".rig.old-{dead}-0badcafe", tmp_path / f".rig.tmp-{dead}-abcdef01"]
    stale[0].mkdir()
    stale[1].mkdir()
    stale[2].write_text("half a file")
    kept = [tmp_path / f".rig.tmp-{live}-12345678", tmp_path / ".rig.tmp-notapid", tmp_path / "rig.tmp-1",
            tmp_path / f".other.tmp-{dead}-12345678", tmp_path / ".rig.backup",
            tmp_path / f".rig.old-{dead}", tmp_path / f".rig.tmp-{dead}-ABCDEF01", tmp_path / f".rig.tmp-{dead}-1234567"]
    for k in kept:
        k.write_text("keep")
    assert compile_to(out) == 0
    assert not any(s.exists() for s in stale)
    assert all(k.read_text() == "keep" for k in kept)


def test_a_users_directory_with_a_temporary_like_name_survives(tmp_path, capsys):
    """Issue 20: the cleanup of `compile -o X` deleted a user's `.X.tmp-999999/`. Only names that
    vdcgen makes (`.X.tmp-<pid>-<8 hex>`) are removed; a dead run's real temporary still is."""
    out = tmp_path / "X"
    mine = tmp_path / ".X.tmp-999999"
    mine.mkdir()
    (mine / "thesis.tex").write_text("mine")
    dead = dead_pid()
    real_tmp = tmp_path / f".X.tmp-{dead}-{os.urandom(4).hex()}"
    real_tmp.mkdir()
    (real_tmp / "hydraulic_2dof.c").write_text("half")
    assert compile_to(out) == 0
    assert (mine / "thesis.tex").read_text() == "mine" and not real_tmp.exists()
    assert hidden(tmp_path) == [".X.tmp-999999"]


def test_failed_generation_leaves_no_temporary(tmp_path, capsys, monkeypatch):
    from vdcgen.emit import writer
    out = tmp_path / "rig"
    assert compile_to(out) == 0
    before = snapshot(out)
    monkeypatch.setattr(writer, "write_casadi", lambda *a: (_ for _ in ()).throw(OSError(28, "No space left on device")))
    assert compile_to(out) == 2
    assert "No space left on device" in one_error_line(capsys.readouterr().err)
    assert snapshot(out) == before and hidden(tmp_path) == []


# ---------------------------------------------------------------- single files
def test_atomic_write_replaces_keeps_the_mode_and_leaves_no_temporary(tmp_path):
    f = tmp_path / "spec.yaml"
    f.write_text("old")
    f.chmod(0o600)
    op.atomic_write(f, "new")
    assert f.read_text() == "new" and (f.stat().st_mode & 0o777) == 0o600 and hidden(tmp_path) == []


def test_atomic_write_failure_keeps_the_old_file(tmp_path, monkeypatch):
    f = tmp_path / "report.md"
    f.write_text("old")

    def refuse(*a):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(op.os, "replace", refuse)
    with pytest.raises(op.OutputPathError, match="No space left on device"):
        op.atomic_write(f, "new")
    assert f.read_text() == "old" and hidden(tmp_path) == []


def test_atomic_write_removes_a_dead_runs_temporary_and_writes_devices_directly(tmp_path):
    f = tmp_path / "g.dot"
    stale = tmp_path / f".g.dot.tmp-{dead_pid()}-0123abcd"
    stale.write_text("half")
    op.atomic_write(f, "digraph {}")
    assert f.read_text() == "digraph {}" and not stale.exists()
    op.atomic_write(os.devnull, "discarded")          # a device is written, not replaced
    assert os.path.exists(os.devnull) and not os.path.isfile(os.devnull)


def test_the_c_sources_of_a_directory_written_before_the_steps_own_unit(tmp_path):
    """A manifest without c_sources (written before issue 24 split off the step) names one file."""
    from vdcgen.emit.manifest import c_sources
    (tmp_path / "manifest.json").write_text(json.dumps({"spec": {"name": "rig", "sha256": ""}, "files": []}))
    assert c_sources(tmp_path) == [tmp_path / "rig.c"]


def test_a_loop_that_records_no_power_flows_links_without_the_diagnostics_unit(tmp_path):
    """The simulator's build leaves out <name>_diagnostics.c: the unit that holds the function and
    its typed API (the other units do not refer to it; tests/sim link such a library)."""
    from vdcgen.emit.manifest import c_sources
    units = ["rig.c", "rig_controller_step.c", "rig_diagnostics.c"]
    (tmp_path / "manifest.json").write_text(json.dumps({"spec": {"name": "rig"}, "c_sources": units}))
    assert c_sources(tmp_path) == [tmp_path / u for u in units]
    assert c_sources(tmp_path, diagnostics=False) == [tmp_path / u for u in units[:2]]
