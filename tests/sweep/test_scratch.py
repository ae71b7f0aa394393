"""The sweep worker's scratch directory (issue 20): its own per process, made by mkdtemp (mode
0700); a directory of the old predictable name made by someone else is never entered; the
cleanup removes only this user's dead workers' directories of the name vdcgen makes."""
import os
import stat
import subprocess
import sys

import pytest

from vdcgen.sweep import run


@pytest.fixture
def tmpdir_base(tmp_path, monkeypatch):
    monkeypatch.setattr(run.tempfile, "tempdir", str(tmp_path))
    monkeypatch.setattr(run, "_PROCESS", run._Process())
    return tmp_path


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_scratch_is_private_and_not_a_shared_predictable_directory(tmpdir_base):
    uid = os.getuid()
    planted = tmpdir_base / f"vdcgen-sweep-{uid}"              # the old predictable name
    planted.mkdir(mode=0o777)
    planted.chmod(0o777)
    if os.geteuid() == 0:
        os.chown(planted, 12345, 12345)                     # as if another user had made it
    d = run._scratch()
    st = os.lstat(d)
    assert d.parent == tmpdir_base and d.name.startswith(f"vdcgen-sweep-{uid}-{os.getpid()}-")
    assert stat.S_ISDIR(st.st_mode) and stat.S_IMODE(st.st_mode) == 0o700 and st.st_uid == uid
    assert os.listdir(planted) == [] and run._scratch() == d   # the same one for the process


def test_cleanup_takes_only_dead_workers_directories_of_this_user(tmpdir_base):
    uid, dead = os.getuid(), _dead_pid()
    stale = tmpdir_base / f"vdcgen-sweep-{uid}-{dead}-abcd_123"
    stale.mkdir()
    (stale / "spec.yaml").write_text("x")
    kept = [tmpdir_base / f"vdcgen-sweep-{uid}-{os.getpid()}-live0000",     # a live process's
            tmpdir_base / f"vdcgen-sweep-{uid}-{dead}",                       # not a name vdcgen makes
            tmpdir_base / f"vdcgen-sweep-{uid}-{dead}-mine",
            tmpdir_base / f"vdcgen-sweep-{uid + 1}-{dead}-abcd_123"]          # another user's name
    for k in kept:
        k.mkdir()
        (k / "keep").write_text("keep")
    target = tmpdir_base / "elsewhere"
    target.mkdir()
    (target / "keep").write_text("keep")
    link = tmpdir_base / f"vdcgen-sweep-{uid}-{dead}-link_000"
    link.symlink_to(target, target_is_directory=True)
    if os.geteuid() == 0:
        foreign = tmpdir_base / f"vdcgen-sweep-{uid}-{dead}-other00"
        foreign.mkdir()
        (foreign / "keep").write_text("keep")
        os.chown(foreign, 12345, 12345)
        kept.append(foreign)
    run._scratch()
    assert not stale.exists()
    assert all((k / "keep").read_text() == "keep" for k in kept)
    assert link.is_symlink() and (target / "keep").read_text() == "keep"
