"""A run's figures drawn by a process forked before the run (Linux), so that importing matplotlib
(≈ 0.5 s) overlaps the build and the loop instead of following them.

    plotter = Plotter()           # forks; the child imports vdcgen.sim.plots and waits
    ...                           # the build
    plotter.ready()               # the child has imported (the loop then has the CPU to itself)
    ...                           # the loop
    plotter.start(rec, out, info)  # the child draws joints.png, hydraulics.png (plots.start_others)
    ...                           # the summary
    plotter.plot_run(rec, summary, scenario, out, info)   # then tracking.png (plots.finish_run)
    plotter.close()               # always (a finally): a child still waiting exits

The child draws the same figures `vdcgen.sim.plots.plot_run` draws here, so the PNGs are the same
bytes. Without fork, if the arguments do not pickle, or if the child failed, `plot_run` draws
them in this process (its errors are raised here). This module does not import matplotlib.
"""
from __future__ import annotations

import pickle
import sys
from pathlib import Path


class Plotter:
    def __init__(self):
        self._conn = self._proc = None
        self._imported = self._sent = False
        if not sys.platform.startswith("linux"):
            return
        import multiprocessing as mp
        try:
            ctx = mp.get_context("fork")
            here, there = ctx.Pipe()
            proc = ctx.Process(target=_serve, args=(there, here))
            proc.start()
        except (OSError, ValueError, AssertionError):     # AssertionError: in a daemonic process
            return
        there.close()
        self._conn, self._proc = here, proc

    def ready(self, timeout: float = 10.0) -> None:
        """Wait until the child has imported matplotlib (at most `timeout` s), so that it does not
        compete with the loop for a CPU."""
        if self._conn is not None and not self._imported:
            try:
                if self._conn.poll(timeout):
                    self._imported = self._conn.recv() == "ready"
            except (OSError, EOFError):
                pass
            if not self._imported:
                self.close()

    def start(self, rec: dict, out: Path, info: dict) -> None:
        """Hand the run to the forked process, which starts the figures that need no summary
        (vdcgen.sim.plots.start_others) while the caller analyses the run; `plot_run` follows."""
        self.ready()
        if self._conn is not None and not self._sent:
            try:
                self._sent = True
                self._conn.send((rec, out, info))
            except (OSError, pickle.PicklingError, TypeError, AttributeError):
                self.close()

    def plot_run(self, rec: dict, summary: dict, scenario, out: Path, info: dict) -> list[Path]:
        """vdcgen.sim.plots.plot_run, drawn by the forked process when there is one."""
        files = None
        self.start(rec, out, info)
        if self._conn is not None:
            try:
                self._conn.send((rec, summary, scenario))    # rec again: the summary added to it
                files = self._conn.recv()
            except (OSError, EOFError, pickle.PicklingError, TypeError, AttributeError):
                files = None
            self.close()
        if files is None:
            from .plots import plot_run
            files = plot_run(rec, summary, scenario, out, info)
        return files

    def close(self) -> None:
        """End the forked process (before it was given a run: at once, e.g. after a SpecError)
        and wait for it."""
        if self._conn is not None:
            self._conn.close()
            if not self._sent:
                self._proc.terminate()
            self._proc.join()
            self._conn = self._proc = None


def _serve(conn, other) -> None:
    """The forked process: import the plots and draw a throwaway figure (the font and the PNG
    encoder loaded during the build), draw one run's figures, reply their paths (None: failed)."""
    other.close()
    try:
        from .plots import finish_run, start_others, warm_up
        warm_up()
        conn.send("ready")
        rec, out, info = conn.recv()
    except (EOFError, OSError):
        return
    files = None
    try:
        started = start_others(rec, info, out)
        rec, summary, scenario = conn.recv()
        files = finish_run(started, rec, summary, scenario, out, info)
    except (EOFError, OSError):
        return
    except Exception:          # noqa: BLE001 — the caller draws them again and raises the error
        files = None
    try:
        conn.send(files)
    except OSError:
        pass
