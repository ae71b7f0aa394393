"""`vdcgen sweep SPEC SWEEP.yaml --out DIR [--scheduler ADDRESS] [--workers N]` (docs/sweep.md).

In order: the sweep file and every point are checked (exit 2, nothing started); DIR is claimed
(owned through outputs.json, as `simulate --out`); the points DIR's journal already holds for this
vdcgen and spec are skipped; the rest run on the cluster, each recorded as it finishes; then
results.csv, sweep.json, the figures and report.md. An interrupted sweep still writes the rows it
has (sweep.json: "complete": false); a rerun with the same DIR runs only the rest.
"""
from __future__ import annotations

import datetime
import hashlib
import json
import socket
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from ..guards import read_text
from ..output_paths import atomic_write, claim_dir
from . import cluster, results
from .identity import describe, identity
from .plots import plot_study
from .points import Point, check, expand
from .progress import Bar
from .report import headline, markdown
from .run import PointTask
from .spec import Sweep, load_sweep

MARKER = "outputs.json"
SAVE_EVERY = 5.0          # s between rewrites of results.csv (and fsyncs of the journal) while running


@dataclass
class Study:
    sweep: Sweep
    points: list[Point]
    spec_path: Path
    spec_text: str
    spec_sha256: str


@dataclass
class SweepResult:
    out: Path
    rows: list[dict]
    headline: dict
    provenance: dict
    skipped: int              # points the journal already held
    ran: int


def _stderr(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def load_study(spec_path, sweep_file) -> Study:
    """The sweep file, its points and the spec, every one checked (SpecError: exit 2)."""
    sweep = load_sweep(sweep_file, spec_path)
    points = expand(sweep)
    check(points, spec_path, sweep)
    text, raw = read_text(spec_path, "a YAML spec")
    return Study(sweep, points, Path(spec_path), text, hashlib.sha256(raw).hexdigest())


def provenance(study: Study, info: cluster.ClusterInfo | None, scheduler: str | None) -> dict:
    ident = info.identity if info else identity()
    import dask
    import distributed
    return {"vdcgen": describe(ident), "version": ident["version"], "sources_sha256": ident["sources_sha256"],
            "spec": str(study.spec_path), "spec_sha256": study.spec_sha256, "sweep_sha256": study.sweep.sha256,
            "scheduler": scheduler or "local", "scheduler_address": info.address if info else None,
            "workers": info.workers if info else 0, "python": ident["python"], "dask": dask.__version__,
            "distributed": distributed.__version__, "host": socket.gethostname()}


def journal_key(study: Study) -> str:
    """What a journal line must match to count: vdcgen's sources, the spec, the analysis switch."""
    doc = [identity()["sources_sha256"], study.spec_sha256, study.sweep.analysis]
    return hashlib.sha256(json.dumps(doc).encode()).hexdigest()[:16]


def tasks(study: Study, points: list[Point]) -> list[PointTask]:
    return [PointTask(p.id, study.spec_path.name, study.spec_text, p.scenario_file, p.scenario_text,
                      study.sweep.analysis) for p in points]


def sweep(spec_path, sweep_file, out_dir, scheduler: str | None = None, workers: int | None = None,
          force: bool = False, progress=_stderr) -> SweepResult:
    study = load_study(spec_path, sweep_file)
    if scheduler is not None:
        cluster.check_address(scheduler)
    out = claim_dir(out_dir, MARKER, results.OUTPUTS, force)
    results.write_scenarios(out, study.points)
    journal = results.Journal(out / results.JOURNAL, journal_key(study))
    ids = {p.id for p in study.points}
    done = {k: r for k, r in journal.load().items() if k in ids}
    todo = [p for p in study.points if p.id not in done]
    progress(f"sweep: {len(study.points)} points of {study.sweep.file}, {len(done)} already in {out}, "
             f"{len(todo)} to run")
    started, info, complete = _now(), None, False
    try:
        if todo:
            with cluster.connect(scheduler, workers) as (client, info):
                progress(f"sweep: {info.workers} worker(s) at {info.address} ({describe(info.identity)})")
                _run(client, study, todo, journal, done, out)
        complete = True
    finally:
        prov = {**provenance(study, info, scheduler), "started": started, "finished": _now()}
        rows = _finish(out, study, done, prov, complete, len(study.points) - len(todo), journal)
    return SweepResult(out, rows, headline(rows, study.sweep), prov, len(study.points) - len(todo), len(todo))


def _run(client, study: Study, todo: list[Point], journal: results.Journal, done: dict, out: Path) -> None:
    bar = Bar(len(study.points), len(study.points) - len(todo))
    by_id = {p.id: p for p in study.points}
    last_save = time.perf_counter()
    try:
        for task, result in cluster.execute(client, tasks(study, todo)):
            journal.append(result)
            done[task.id] = result
            bar.advance(result["status"])
            if time.perf_counter() - last_save > SAVE_EVERY:
                rows = [results.row(by_id[k], done[k]) for k in sorted(done, key=lambda k: by_id[k].index)]
                atomic_write(out / results.CSV, results.csv_text(rows))
                results.fsync(journal.path)
                last_save = time.perf_counter()
    finally:
        bar.close()
        results.fsync(journal.path)


def _finish(out: Path, study: Study, done: dict, prov: dict, complete: bool, skipped: int,
            journal: results.Journal) -> list[dict]:
    """results.csv and sweep.json; when every point has a row, the compacted journal, the figures
    and report.md. → the rows."""
    finished = [p for p in study.points if p.id in done]
    rows = [results.row(p, done[p.id]) for p in finished]
    head = headline(rows, study.sweep)
    atomic_write(out / results.CSV, results.csv_text(rows))
    doc = {"generator": prov["vdcgen"], "complete": complete and len(rows) == len(study.points),
           "study": _study_json(study.sweep, len(study.points)), "provenance": prov,
           "run": {"points": len(study.points), "rows": len(rows), "skipped": skipped}, "headline": head}
    results.write_study(out, doc)
    if doc["complete"]:
        journal.compact([done[p.id] for p in finished])
        plot_study(rows, study.sweep, out / results.PLOTS)
        atomic_write(out / results.REPORT, markdown(rows, study.sweep, head, prov))
    return rows


def _study_json(s: Sweep, n: int) -> dict:
    return {"file": s.file, "description": s.description, "scenarios": [b.label for b in s.scenarios],
            "grid": {a.key: list(a.values) for a in s.grid},
            "random": {a.key: {a.distribution: list(a.params)} for a in s.random},
            "samples": s.samples, "seed": s.seed, "metrics": list(s.metrics), "analysis": s.analysis, "points": n}


def _now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
