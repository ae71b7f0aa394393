"""One point, on a worker: the simulation `vdcgen simulate` runs (without plots) and the closed-loop
analysis of the point's scenario where it has one. `run_point` never raises for the point's own
failure: it returns a result with status "failed" and the error, so a failed point is recorded.

The worker needs no file of the client: the task carries the spec's text and the point's
scenario. Each worker process keeps the controllers it built, by the controller spec's content
hash, so a study builds one per distinct controller and process, not one per point (the C
compiler's output is cached on disk by content as well, vdcgen.harness.build).
"""
from __future__ import annotations

import atexit
import hashlib
import math
import os
import re
import shutil
import socket
import stat
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..analysis.case import load_case
from ..analysis.point import LoopAnalysis
from ..analysis.report import least_damped
from ..errors import clip
from ..output_paths import _alive, atomic_write
from ..sim import loop
from ..sim.scenario import parse_scenario
from ..sim.summary import analyse, strict
from .spec import LOOP_METRICS

ERROR_CHARS = 500
LOOP_KEYS = ("loop_at",) + LOOP_METRICS + ("loop_error",)


@dataclass(frozen=True)
class PointTask:
    id: str
    spec_name: str               # the spec's file name (its stem names a spec without `name`)
    spec_text: str
    scenario_file: str           # how errors name the point's scenario
    scenario_text: str
    analysis: bool


@dataclass
class _Process:
    """What a worker process keeps between points."""
    scratch: Path | None = None
    controllers: dict = field(default_factory=dict)


_PROCESS = _Process()
_LOCK = threading.Lock()


def _scratch_prefix() -> str:
    return f"vdcgen-sweep-{os.getuid() if hasattr(os, 'getuid') else 0}-"


def _scratch() -> Path:
    """This process's directory for the spec, the merged specs and the emitted C: its own
    `$TMPDIR/vdcgen-sweep-<uid>-<pid>-<random>`, made by tempfile.mkdtemp (mode 0700, a name no
    one can take first); removed at exit, and by the next worker of this user if the process was
    killed. No shared directory: one made by another user is never entered."""
    with _LOCK:
        if _PROCESS.scratch is None:
            base = Path(tempfile.gettempdir())
            _remove_dead_scratch(base)
            _PROCESS.scratch = Path(tempfile.mkdtemp(prefix=f"{_scratch_prefix()}{os.getpid()}-", dir=base))
            atexit.register(shutil.rmtree, _PROCESS.scratch, True)
        return _PROCESS.scratch


def _remove_dead_scratch(base: Path) -> None:
    """The scratch directories of this user's killed workers: a name `_scratch` makes, a dead
    pid, a directory (not a symlink) owned by this user."""
    name = re.compile(re.escape(_scratch_prefix()) + r"(\d+)-[a-z0-9_]{8}")
    try:
        names = os.listdir(base)
    except OSError:
        return
    for n in names:
        m = name.fullmatch(n)
        if not m or _alive(int(m[1])):
            continue
        try:
            st = os.lstat(base / n)
        except OSError:
            continue
        if stat.S_ISDIR(st.st_mode) and st.st_uid == (os.getuid() if hasattr(os, "getuid") else st.st_uid):
            shutil.rmtree(base / n, ignore_errors=True)


def _spec_file(task: PointTask) -> Path:
    path = _scratch() / "specs" / hashlib.sha256(task.spec_text.encode()).hexdigest()[:16] / task.spec_name
    if not path.is_file():
        atomic_write(path, task.spec_text, "the spec")
    return path


def _builder(built: list):
    """loop.build_controller, keeping what it built per thread (a CFunction has its own buffers)."""
    def build(spec, gen_dir, progress):
        key = (threading.get_ident(), spec.name, spec.source_sha256)
        if not spec.source_sha256:
            return loop.build_controller(spec, gen_dir, progress)
        with _LOCK:
            hit = _PROCESS.controllers.get(key)
        if hit is None:
            hit = loop.build_controller(spec, Path(gen_dir) / spec.source_sha256[:16], progress)
            built.append(True)
            with _LOCK:
                _PROCESS.controllers[key] = hit
        return hit
    return build


def simulate(spec_path, scenario, built: list) -> dict:
    """The summary.json of `vdcgen simulate` (its scalars and lists), without the files."""
    rec, info = loop.run(spec_path, scenario, _scratch() / "generated", lambda *a: None, builder=_builder(built))
    return strict(analyse(rec, info, info.pop("scenario")))     # bound to the spec's task axes, as simulate


def closed_loop(spec_path, scenario) -> dict:
    """The linearised loop (docs/zwidth.md) at the scenario's pressing hold and k, else in free space."""
    out = dict.fromkeys(LOOP_KEYS)
    try:
        case = load_case(spec_path, scenario)
        la = LoopAnalysis(case)
        res = la.contact(case.k, impedance=False) if case.hold is not None else la.free_space()
    except Exception as err:           # the analysis is extra: its failure is noted, the point stands
        return {**out, "loop_error": _one_line(err)}
    worst, slow = (res.worse.spectrum.worst if res.sides else None), least_damped(res)
    rho = res.spectral_radius
    return {**out, "loop_at": "contact" if case.hold is not None else "free space", "loop_stable": res.stable,
            "loop_spectral_radius": rho if math.isfinite(rho) else None,
            "loop_worst_mode_hz": worst.hz if worst else None,
            "loop_least_damped_mode_hz": slow.hz if slow else None,
            "loop_least_damped_mode_damping": slow.damping if slow else None, "loop_error": res.error}


def run_point(task: PointTask) -> dict:
    """{"id", "status" (ok | diverged | failed), "error", "summary", "loop", "built_controller",
    "point_s", "worker"}."""
    t0, built = time.perf_counter(), []
    out = {"id": task.id, "status": "ok", "error": None, "summary": {}, "loop": {}}
    try:
        spec_path = _spec_file(task)
        scenario = parse_scenario(task.scenario_text, task.scenario_file)
        out["summary"] = simulate(spec_path, scenario, built)
        if not out["summary"]["finite"]:
            out.update(status="diverged", error=f"the simulation went non-finite at t = "
                       f"{out['summary']['simulated_s']:.4g} s and stopped")
        if task.analysis:
            out["loop"] = closed_loop(spec_path, scenario)
    except Exception as err:           # the point's own failure is data: recorded, never raised
        out.update(status="failed", error=_one_line(err))
    out.update(built_controller=bool(built), point_s=time.perf_counter() - t0,
               worker=f"{socket.gethostname()}:{os.getpid()}")
    return out


def _one_line(err: BaseException) -> str:
    return clip(" ".join(f"{type(err).__name__}: {err}".split()), ERROR_CHARS)
