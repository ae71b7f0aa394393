"""SIGKILL `vdcgen compile` (tests/emit/kill_helper.py) before every file-system step and at
random moments. Right after the kill DIR is absent only if it never existed, else the complete
old output or the complete new one, checked against its manifest (every entry, every sha256).
With the two-rename fallback a kill between the renames may leave no DIR, and then `recover`
(the first step of the next run) must restore the complete old one. The next compile removes
every temporary of a dead run and touches nothing else."""
import hashlib
import json
import os
import random
import shutil
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

from vdcgen.cli import main
from vdcgen.output_paths import recover

from ..conftest import ROOT, SPECS

HELPER = Path(__file__).with_name("kill_helper.py")
SPEC_A, SPEC_B = SPECS / "hydraulic_2dof.yaml", SPECS / "crane_3dof.yaml"
DELAY = 0.02          # s slept around each file-system step in the random trials
RANDOM_TRIALS = 16


def output_state(d: Path) -> str | None:
    """The spec name of the complete output in `d`, None if `d` is absent. Fails if incomplete:
    an entry missing or extra, or a file whose sha256 differs from the manifest's."""
    if not os.path.lexists(d):
        return None
    man = json.loads((d / "manifest.json").read_text())
    assert set(os.listdir(d)) == set(man["files"]), f"{d} does not match its manifest"
    for f, h in man["sha256"].items():
        assert hashlib.sha256((d / f).read_bytes()).hexdigest() == h, f"{d / f} differs from its manifest"
    return man["spec"]["name"]


def temporaries(d: Path) -> list[str]:
    return sorted(p.name for p in d.parent.iterdir() if p.name.startswith(f".{d.name}."))


def start(spec: Path, out: Path, delay: float, exchange: bool, kill_at: int | None = None):
    args = [sys.executable, str(HELPER), str(spec), str(out), str(delay)]
    args += ([] if exchange else ["--no-exchange"]) + ([] if kill_at is None else ["--kill-at", str(kill_at)])
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert p.stdout.readline() == b"ready\n", p.stderr.read().decode()
    return p


def prepare(out: Path, fresh: bool) -> str | None:
    """DIR absent (it never existed), or holding a complete output; returns its spec name."""
    if fresh:
        shutil.rmtree(out, ignore_errors=True)
    elif not out.exists():
        assert main(["compile", str(SPEC_A), "-o", str(out)]) == 0
    return output_state(out)


def judge(p, out: Path, before: str | None, new: str, exchange: bool, seen: Counter) -> None:
    """After the helper ended (killed or not): DIR is old, new, or absent only if it never existed."""
    p.wait()
    p.stdout.close()
    p.stderr.close()
    after = output_state(out)                  # right after the kill, before any recovery
    if after is None and before is not None:
        assert not exchange, f"the atomic exchange left no {out}"
        recover(out, "manifest.json")          # what the next run does first
        after = output_state(out)
        assert after == before, "the old output was not restored"
        seen["restored"] += 1
    assert after in (before, new), (before, after, new)
    seen["absent" if after is None else "old" if after == before else "new"] += 1
    seen["left temporaries"] += any(f"-{p.pid}-" in t for t in temporaries(out))


def other(state: str | None) -> Path:
    return SPEC_B if state == SPEC_A.stem else SPEC_A


def guarded_neighbours(tmp: Path) -> list[Path]:
    """Siblings the cleanup must leave: a live run's temporary (ours) and files vdcgen did not name."""
    live = tmp / f".fw.tmp-{os.getpid()}-0123abcd"
    live.mkdir()
    others = [tmp / "fw.bak", tmp / ".fw.notes", tmp / ".fw.tmp-x"]
    for f in others:
        f.write_text("mine")
    return [live] + others


def assert_tidy_after_next_compile(out: Path, neighbours: list[Path]) -> None:
    assert main(["compile", str(SPEC_A), "-o", str(out)]) == 0
    assert output_state(out) == SPEC_A.stem
    assert temporaries(out) == sorted(n.name for n in neighbours if n.name.startswith(".fw."))
    assert all(n.is_dir() or n.read_text() == "mine" for n in neighbours)


def test_kill_before_every_file_system_step(tmp_path, capsys):
    out = tmp_path / "fw"
    neighbours = guarded_neighbours(tmp_path)
    seen, runs = Counter(), 0
    for exchange in (True, False):
        for step in range(1, 100):
            before = prepare(out, fresh=False)
            spec = other(before)
            p = start(spec, out, 0.0, exchange, kill_at=step)
            judge(p, out, before, spec.stem, exchange, seen)
            runs += 1
            if p.returncode == 0:             # ran to the end: every step has been cut once
                break
        assert p.returncode == 0 and step > 5, step
    assert_tidy_after_next_compile(out, neighbours)
    with capsys.disabled():
        print(f"\n  kill before every step: {runs} runs: {dict(seen)}")
    assert seen["old"] and seen["new"] and seen["restored"] and seen["left temporaries"], seen


def test_kill_at_random_moments(tmp_path, capsys):
    rng = random.Random(9)
    p = start(SPEC_A, tmp_path / "calibration", DELAY, True)
    t0 = time.perf_counter()
    assert p.wait() == 0, p.stderr.read().decode()
    window = time.perf_counter() - t0        # from "ready" to exit of an uncut run
    out = tmp_path / "fw"
    neighbours = guarded_neighbours(tmp_path)
    seen = Counter()
    for i in range(RANDOM_TRIALS):
        exchange = i % 2 == 0                # every other run takes the two-rename fallback
        before = prepare(out, fresh=i % 5 == 0)
        spec = other(before)
        p = start(spec, out, DELAY, exchange)
        time.sleep((i + rng.random()) / RANDOM_TRIALS * window * 1.2)    # stratified over the run
        p.kill()
        judge(p, out, before, spec.stem, exchange, seen)
    assert_tidy_after_next_compile(out, neighbours)
    with capsys.disabled():
        print(f"\n  kill at random: {RANDOM_TRIALS} trials over a {window:.2f} s run: {dict(seen)}")
    assert seen["old"] and seen["new"] and seen["left temporaries"], seen
