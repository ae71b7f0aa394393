"""A command in a child process with a deadline: the child runs in its own session, so at the
deadline it is killed together with what it started (a compiler)."""
from __future__ import annotations

import os
import signal
import subprocess
import threading
import time
from dataclasses import dataclass


@dataclass(frozen=True)
class ChildRun:
    finished: bool           # exited before the deadline
    returncode: int | None   # None if killed at the deadline
    lines: tuple[str, ...]   # its output (stdout and stderr), line by line
    wall_s: float


def run_with_deadline(cmd, deadline_s: float, progress=print, label: str = "child", env=None) -> ChildRun:
    """Run `cmd`, passing each line of its output to `progress`; a line every 30 s says how long
    it has run; killed (with its process group) after `deadline_s`."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True, env=env)
    lines: list[str] = []

    def pump():
        for line in proc.stdout:
            lines.append(line.rstrip())
            progress(line.rstrip())
    th = threading.Thread(target=pump, daemon=True)
    th.start()
    rc = None
    while rc is None:
        left = deadline_s - (time.perf_counter() - t0)
        if left <= 0:
            break
        try:
            rc = proc.wait(timeout=min(30.0, left))
        except subprocess.TimeoutExpired:
            progress(f"  {label}: {time.perf_counter() - t0:.0f} s so far (deadline {deadline_s:.0f} s)")
    if rc is None:
        os.killpg(proc.pid, signal.SIGKILL)         # the child and its compiler
        proc.wait()
    th.join(timeout=5)
    return ChildRun(rc is not None, rc, tuple(lines), time.perf_counter() - t0)
