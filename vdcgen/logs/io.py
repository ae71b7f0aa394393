"""Logs read and written: CSV (a header cell `name (unit)`, a first comment line `# vdcgen-log
{json}` with what wrote it) and .npz (one array per column, `units` and `meta` as JSON text), or
either with a sidecar `<log>.units.yaml` (column → unit). Floats are written as repr, the shortest
text that reads back to the same double, so a simulate log replays bit for bit.
"""
from __future__ import annotations

import csv
import io
import json
import re
import zipfile
from pathlib import Path

import numpy as np
import yaml

from ..errors import SpecError
from ..output_paths import atomic_write, check_file_path
from .format import Log, columns, validate

MAX_LOG_BYTES = 2 ** 30
META_PREFIX = "# vdcgen-log "
_CELL = re.compile(r"^\s*(?P<name>[^\s()]+)\s*(?:\((?P<unit>[^()]*)\))?\s*$")
SUFFIXES = (".csv", ".npz")


def check_log_path(path) -> Path:
    """A log file to write: .csv or .npz (exit 2 otherwise), a path that can become a file."""
    if Path(path).suffix not in SUFFIXES:
        raise SpecError(str(path), "--log-out", f"has the suffix {Path(path).suffix!r}", "a .csv or .npz file")
    return check_file_path(path, "the log")


def write_log(path, model, series: dict, meta: dict) -> Path:
    """Write `series` (port → (rows, size) in SI units; `fault` (rows,)) as the spec's log, every
    column of vdcgen.logs.format.columns whose port is in `series`."""
    path = Path(path)
    cols = [c for c in columns(model) if series.get(c.port) is not None]
    data = [np.asarray(series[c.port], float).reshape(len(series["t"]), -1)[:, c.index] for c in cols]
    if path.suffix == ".npz":
        buf = io.BytesIO()
        arrays = {c.name: d for c, d in zip(cols, data)}
        arrays.update(units=np.array(json.dumps({c.name: c.unit for c in cols})), meta=np.array(json.dumps(meta)))
        np.savez(buf, **arrays)
        return atomic_write(path, buf.getvalue(), "the log")
    lines = [META_PREFIX + json.dumps(meta, sort_keys=True), ",".join(f"{c.name} ({c.unit})" for c in cols)]
    fmt = [(lambda v: str(int(v))) if c.port == "fault" else repr for c in cols]
    for row in zip(*(d.tolist() for d in data)):
        lines.append(",".join(f(v) for f, v in zip(fmt, row)))
    return atomic_write(path, "\n".join(lines) + "\n", "the log")


def read_log(path, model) -> Log:
    """The validated log at `path` (vdcgen.logs.format.validate): one SpecError naming the file,
    the row and the column when it is not the spec's log."""
    path = Path(path)
    file = str(path)
    try:
        size = path.stat().st_size
    except OSError as err:
        raise SpecError(file, "<file>", f"cannot be read ({err.strerror})", "a log file (.csv or .npz)") from None
    if size > MAX_LOG_BYTES:
        raise SpecError(file, "<file>", f"is {size} bytes", f"a log of at most {MAX_LOG_BYTES} bytes")
    sidecar = _sidecar(path)
    if path.suffix == ".npz":
        names, units, data, meta = _read_npz(path)
        return validate(model, file, names, {**units, **sidecar}, data, meta, header_row=None, first_row=0)
    names, units, data, meta, header_row = _read_csv(path)
    return validate(model, file, names, {**units, **sidecar}, data, meta, header_row, header_row + 1)


def _sidecar(path: Path) -> dict:
    """`<log>.units.yaml`: column → unit, when present."""
    side = path.with_name(path.name + ".units.yaml")
    if not side.exists():
        return {}
    try:
        doc = yaml.safe_load(side.read_text(encoding="utf-8"))
    except (OSError, UnicodeError, yaml.YAMLError) as err:
        raise SpecError(str(side), "<file>", f"cannot be read: {str(err).splitlines()[0]}",
                        "a YAML mapping of column → unit") from None
    if not isinstance(doc, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in doc.items()):
        raise SpecError(str(side), "<document>", "is not a mapping of column names to unit strings",
                        "e.g. {'pa[boom]': bar}")
    return doc


def _read_csv(path: Path):
    file = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeError:
        raise SpecError(file, "<file>", "is not UTF-8 text", "a CSV log") from None
    lines = text.splitlines()
    meta, header_row = {}, None
    for i, line in enumerate(lines):
        if line.startswith(META_PREFIX) and not meta:
            try:
                meta = json.loads(line[len(META_PREFIX):])
            except ValueError:
                meta = {}
        elif line.strip() and not line.startswith("#"):
            header_row = i
            break
    if header_row is None:
        raise SpecError(file, "<file>", "has no header row", "a first row of column names `name (unit)`")
    names, units = [], {}
    for cell in next(csv.reader([lines[header_row]])):
        m = _CELL.match(cell)
        if not m:
            raise SpecError(file, cell.strip() or "<empty>", "is not a column heading", "`name` or `name (unit)`",
                            line=header_row + 1)
        names.append(m["name"])
        units[m["name"]] = m["unit"].strip() if m["unit"] is not None else None
    rows = []
    for i, cells in enumerate(csv.reader(lines[header_row + 1:]), start=header_row + 2):
        if not cells or (len(cells) == 1 and not cells[0].strip()):
            continue
        if len(cells) != len(names):
            short = len(cells) < len(names)       # the first column it lacks, or the last it overruns
            raise SpecError(file, names[len(cells)] if short else names[-1], f"the row has {len(cells)} cells",
                            f"{len(names)}, one per column of the header", line=i)
        try:
            rows.append([float(c) if c.strip() else float("nan") for c in cells])
        except ValueError:
            k = next(k for k, c in enumerate(cells) if not _is_float(c))
            raise SpecError(file, names[k], f"{cells[k].strip()!r} is not a number", "a number (empty or nan: "
                            "a dropout)", line=i) from None
    data = np.array(rows, float).reshape(len(rows), len(names))
    return names, units, data, meta, header_row + 1


def _is_float(text: str) -> bool:
    try:
        float(text) if text.strip() else None
        return True
    except ValueError:
        return False


def _read_npz(path: Path):
    file = str(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            entries = {k: z[k] for k in z.files}
    except (OSError, ValueError, zipfile.BadZipFile) as err:
        raise SpecError(file, "<file>", f"is not a readable .npz ({err})", "numpy's .npz of one array per "
                        "column") from None

    def text(key):
        v = entries.pop(key, None)
        try:
            return {} if v is None else json.loads(str(v))
        except ValueError:
            raise SpecError(file, key, "is not JSON text", "a JSON object") from None
    units, meta = text("units"), text("meta")
    names = list(entries)
    lengths = {k: np.asarray(v).shape for k, v in entries.items()}
    n = lengths.get("t", (0,))
    for k, shape in lengths.items():
        if len(shape) != 1 or shape != n:
            raise SpecError(file, k, f"has shape {shape}", f"one value per row, shape {n} as t's",
                            line=min(shape[0] if shape else 0, n[0] if n else 0))
        if not np.issubdtype(entries[k].dtype, np.number):
            raise SpecError(file, k, f"has dtype {entries[k].dtype}", "numbers")
    data = np.column_stack([np.asarray(entries[k], float) for k in names]) if names else np.zeros((0, 0))
    return names, units, data, meta
