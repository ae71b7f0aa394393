"""What a sweep writes into --out (docs/sweep.md, Output):

    points.jsonl   the journal: one JSON line per finished point, appended as it finishes, so that a
                   sweep that is killed loses no finished point and a rerun skips them (resume)
    results.csv    one row per point, in the study's order: index, id, status, error, base scenario,
                   the swept values, every scalar of summary.json (its mappings flattened to
                   dotted keys, its lists left out: `scalars`), the closed-loop analysis, and how
                   the point ran (built_controller, point_s, worker)
    sweep.json     the study and its provenance (vdcgen version and source hash, spec hash,
                   scheduler, workers), the run's counts and the headline figures
    scenarios/     every point as a scenario file: `vdcgen simulate SPEC --scenario
                   DIR/scenarios/<id>.yaml` gives the row's summary

A row equals that summary.json in every scalar but the timings (NONDETERMINISTIC). A journal line
counts for a rerun when its provenance (vdcgen's sources, the spec, the analysis switch) is this
run's and its status is not "lost" (a point a worker's death or a lost result left unfinished).
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import re
from pathlib import Path

from ..output_paths import OutputPathError, atomic_write
from ..sim.summary import NESTED, strict

JOURNAL, CSV, STUDY, SCENARIOS, PLOTS, REPORT = ("points.jsonl", "results.csv", "sweep.json", "scenarios",
                                                 "plots", "report.md")
OUTPUTS = (JOURNAL, CSV, STUDY, SCENARIOS, PLOTS, REPORT)
HEAD = ("index", "id", "status", "error", "base")
TAIL = ("built_controller", "point_s", "worker")
NONDETERMINISTIC = ("wall_s", "realtime_factor") + TAIL
FINISHED = ("ok", "diverged", "failed")       # what a rerun skips; "lost" points run again
POINT_FILE = re.compile(r"[0-9a-f]{10}\.yaml")   # vdcgen.sweep.points.ID_CHARS hex digits


class Journal:
    """points.jsonl: {"id", "provenance", "result"} per line, appended and flushed per point."""

    def __init__(self, path: Path, provenance: str):
        self.path, self.provenance = Path(path), provenance

    def load(self) -> dict:
        """{id: result} of this provenance's finished points (the last line of an id wins)."""
        done = {}
        try:
            lines = self.path.read_text(encoding="utf-8").splitlines()
        except FileNotFoundError:
            return done
        for line in lines:
            try:
                doc = json.loads(line)
            except ValueError:              # the last line of a run killed mid-write
                continue
            if isinstance(doc, dict) and doc.get("provenance") == self.provenance and isinstance(doc.get("result"), dict):
                done[doc.get("id")] = doc["result"]
        return {k: r for k, r in done.items() if r.get("status") in FINISHED}

    def append(self, result: dict) -> None:
        line = json.dumps({"id": result["id"], "provenance": self.provenance, "result": strict(result)},
                          allow_nan=False)
        try:                            # appended, never through a symlink (claim_dir replaced any)
            fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0), 0o666)
        except OSError as err:
            raise OutputPathError(self.path, f"cannot be appended to ({err.strerror or err})",
                                  "a regular file that vdcgen wrote") from None
        with os.fdopen(fd, "a", encoding="utf-8") as f:
            f.write(line + "\n")
            f.flush()

    def compact(self, results: list[dict]) -> None:
        """Rewrite the journal with just these results (the study's, in order)."""
        atomic_write(self.path, "".join(json.dumps({"id": r["id"], "provenance": self.provenance,
                                                    "result": strict(r)}, allow_nan=False) + "\n" for r in results))


def row(point, result: dict) -> dict:
    """The CSV row of a point and its result: HEAD, swept values, summary scalars, loop, TAIL.
    A swept key keeps its column when summary.json has a key of the same name (`noise`, `plane`)."""
    out = {"index": point.index, "id": point.id, "status": result.get("status"), "error": result.get("error"),
           "base": point.base}
    out.update(point.values)
    for k, v in {**scalars(result.get("summary") or {}), **(result.get("loop") or {})}.items():
        out.setdefault(k, v)
    out.update({k: result.get(k) for k in TAIL})
    return out


def scalars(summary: dict) -> dict:
    """summary.json as one value per column: its numbers, flags and text as they are; a mapping
    flattened to dotted keys (limit_violations.j2.excursion, ...); lists (time windows, vectors,
    per-actuator values) and a null list or mapping (summary.NESTED) left out."""
    out = {}

    def walk(prefix: str, d: dict) -> None:
        for k, v in d.items():
            if isinstance(v, dict):
                walk(f"{prefix}{k}.", v)
            elif not isinstance(v, list) and not (v is None and not prefix and k in NESTED):
                out[prefix + k] = v
    walk("", summary)
    return out


def columns(rows: list[dict]) -> list[str]:
    """Every key of the rows, in first-seen order, with TAIL last."""
    seen = dict.fromkeys(HEAD)
    for r in rows:
        seen.update(dict.fromkeys(k for k in r if k not in TAIL))
    return list(seen) + list(TAIL)


def cell(v) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (dict, list)):
        return json.dumps(v, separators=(", ", ": "))
    return str(v)


def csv_text(rows: list[dict]) -> str:
    buf = io.StringIO()
    cols = columns(rows)
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([cell(r.get(c)) for c in cols])
    return buf.getvalue()


def parse_cell(text: str):
    """The value `cell` wrote: None, a bool, an int, a float, JSON data or the text."""
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    if text[0] in "[{":
        try:
            return json.loads(text)
        except ValueError:
            pass
    return text


def read_csv(path) -> list[dict]:
    """results.csv back as typed rows (tests, plots of an earlier run)."""
    with open(path, newline="", encoding="utf-8") as f:
        return [{k: parse_cell(v) for k, v in r.items()} for r in csv.DictReader(f)]


def write_scenarios(out: Path, points) -> None:
    """DIR/scenarios/<id>.yaml, each written once (its name is its content's id); the point files
    of an earlier study that this one does not have go (other files stay)."""
    d = out / SCENARIOS
    d.mkdir(exist_ok=True)
    wanted = {Path(p.scenario_file).name for p in points}
    for f in d.iterdir():
        if POINT_FILE.fullmatch(f.name) and f.name not in wanted and f.is_file():
            f.unlink()
    for p in points:
        f = out / p.scenario_file
        if not f.is_file() or f.read_text(encoding="utf-8") != p.scenario_text:
            atomic_write(f, p.scenario_text, "a point's scenario")


def write_study(out: Path, doc: dict) -> None:
    atomic_write(out / STUDY, json.dumps(strict(doc), indent=2, allow_nan=False) + "\n")


def fsync(path: Path) -> None:
    """Make what was appended to `path` durable (once in a while, not per point)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except FileNotFoundError:
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
