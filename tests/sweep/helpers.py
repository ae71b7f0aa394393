"""A real dask cluster on 127.0.0.1: `dask scheduler` and `dask worker` processes (the command-line
tools of distributed) on free ports, each stopped by `Cluster.stop`; a short study (a 1.6 s press
into a surface, 3 stiffnesses × 2 force filters); the sweep command as a process."""
from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

import vdcgen

ROOT = Path(__file__).resolve().parents[2]
RIG = ROOT / "specs" / "hydraulic_2dof.yaml"
SOURCE = str(Path(vdcgen.__file__).resolve().parents[1])      # the vdcgen these tests import
START_TIMEOUT = 60.0

PRESS = """name: press
description: "5 cm above the surface, 10 cm into it in 0.5 s, hold"
start: [2.0, -0.70]
duration: 1.6
path:
  - {duration: 0.5, delta: [0.0, -0.1]}
  - {duration: 1.0}
surface: -0.75
contact: {k: 1.0e+5, n: 1.0, damping: 1.5, mu: 0.3}
force: measured
spec_overrides:
  contact: {force_filter: {cutoff: 2.0, type: ramp, damping: 0.5}}
force_window_delay: 0.3
"""

GRID = """description: the tests' study
scenario: press.yaml
grid:
  contact.k: [3.0e+4, 1.0e+5, 3.0e+5]
  spec_overrides.contact.force_filter: [{cutoff: 2.0, type: ramp, damping: 0.5}, 0.8]
metrics: [max_force_deviation_N, loop_spectral_radius]
"""


def dask_cli() -> str:
    exe = Path(sys.executable).parent / "dask"
    found = str(exe) if exe.is_file() else shutil.which("dask")
    if found is None:
        pytest.fail("the `dask` command of distributed is not installed (pip install 'dask[distributed]')")
    return found


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def env(pythonpath: str = SOURCE) -> dict:
    return {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (pythonpath, os.environ.get("PYTHONPATH")) if p)}


class Cluster:
    """A scheduler and its workers, each a process this fixture started and will stop."""

    def __init__(self, logs: Path):
        self.logs, self.port = logs, free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.scheduler = self._start("scheduler", ["scheduler", "--host", "127.0.0.1", "--port", str(self.port),
                                                   "--no-dashboard"])
        self.workers: list[subprocess.Popen] = []

    def _start(self, name: str, args: list[str], pythonpath: str = SOURCE) -> subprocess.Popen:
        log = open(self.logs / f"{name}-{time.monotonic_ns()}.log", "w")
        return subprocess.Popen([dask_cli(), *args], stdout=log, stderr=subprocess.STDOUT, env=env(pythonpath))

    def start_worker(self, pythonpath: str = SOURCE) -> subprocess.Popen:
        w = self._start("worker", ["worker", self.address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                                   "--host", "127.0.0.1", "--memory-limit", "0"], pythonpath)
        self.workers.append(w)
        return w

    def wait_for(self, n: int) -> None:
        from distributed import Client
        with Client(self.address, timeout=START_TIMEOUT) as c:
            c.wait_for_workers(n, timeout=START_TIMEOUT)
            deadline = time.monotonic() + START_TIMEOUT      # and not more: a killed one must have left
            while len(c.scheduler_info(n_workers=-1)["workers"]) != n and time.monotonic() < deadline:
                time.sleep(0.1)

    def kill(self, w: subprocess.Popen) -> None:
        w.kill()
        w.wait(timeout=30)
        self.workers.remove(w)

    def stop(self) -> None:
        """The workers first, then the scheduler: a worker that loses its scheduler while closing
        waits for distributed's connect timeout (30 s) before it exits."""
        for group in (self.workers, [self.scheduler]):
            for p in group:
                if p.poll() is None:
                    p.terminate()
            for p in group:
                try:
                    p.wait(timeout=15)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait(timeout=15)


def start_cluster(logs: Path, workers: int) -> Cluster:
    c = Cluster(logs)
    try:
        for _ in range(workers):
            c.start_worker()
        if workers:
            c.wait_for(workers)
    except BaseException:
        c.stop()
        raise
    return c


def sweep_cmd(sweep_file, out, *extra, spec=RIG) -> list[str]:
    return [sys.executable, "-m", "vdcgen.cli", "sweep", str(spec), str(sweep_file), "--out", str(out), *extra]


def run_sweep(sweep_file, out, *extra, spec=RIG, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(sweep_cmd(sweep_file, out, *extra, spec=spec), capture_output=True, text=True, env=env(),
                          timeout=timeout)


def journal_lines(out: Path) -> int:
    try:
        return len((out / "points.jsonl").read_text().splitlines())
    except FileNotFoundError:
        return 0


def wait_for_lines(out: Path, n: int, proc: subprocess.Popen, timeout: float = 120) -> None:
    deadline = time.monotonic() + timeout
    while journal_lines(out) < n:
        assert proc.poll() is None, "the sweep ended before the journal had the lines awaited"
        assert time.monotonic() < deadline, f"no {n} finished points after {timeout} s"
        time.sleep(0.02)
