"""The log format of a spec: its columns, their units, and what a log must satisfy (docs/identify.md,
The log format).

A log is a table with one row per controller sample: `t` (s), then, by the spec's joint and task
axis names, the step's sensor inputs `q[<joint>]`, `dq[<joint>]` (a cylinder joint's `x_p[<joint>]`,
`dx_p[<joint>]` instead with control.joint_sensors: pistons), `pa[<joint>]`, `pb[<joint>]` of the
actuators that read chamber pressures, `f_contact[<axis>]`; the references `chi_d[<axis>]`,
`dchi_d[…]`, `ddchi_d[…]`, `f_d[…]`; the command the step output at that sample, before any
delay, `u[<joint>]`; and its fault code `fault`. Units are SI (UNITS); a few named ones convert
(CONVERSIONS).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..controller import actuators as kinds
from ..errors import SpecError
from ..spec.reader import did_you_mean

SENSORS = ("q", "dq", "pa", "pb", "f_contact")          # the step's sensor inputs, by port name
REFERENCES = ("chi_d", "dchi_d", "ddchi_d", "f_d")      # the step's reference inputs
COMMANDS = ("u", "fault")                               # what the step output (compared by replay)
MAX_DROPOUT_S = 1.0      # a sensor's NaN run longer than this is a dead sensor, not a dropout
# a unit → (the SI unit, its factor); exact powers of ten and π/180
CONVERSIONS = {"bar": ("Pa", 1e5), "MPa": ("Pa", 1e6), "kPa": ("Pa", 1e3), "mm": ("m", 1e-3),
               "mm/s": ("m/s", 1e-3), "mm/s^2": ("m/s^2", 1e-3), "deg": ("rad", math.pi / 180),
               "deg/s": ("rad/s", math.pi / 180), "deg/s^2": ("rad/s^2", math.pi / 180), "kN": ("N", 1e3),
               "ms": ("s", 1e-3)}


@dataclass(frozen=True)
class Column:
    """One column: its name, the step port it feeds (`port`, entry `index`), its SI unit, whether a
    log must have it (`required`: replay's inputs) and why not (`optional`)."""
    name: str
    port: str
    index: int
    unit: str
    required: bool = True


def _linear(axis: str) -> bool:
    return not axis.startswith("r")


def columns(model) -> list[Column]:
    """Every column of the spec's log, in the order `simulate --log-out` writes them."""
    spec = model.spec
    pistons = spec.control.joint_sensors == "pistons"
    axes = spec.contact.axes
    out = [Column("t", "t", 0, "s")]
    for port in ("q", "dq"):
        rate = port == "dq"
        for i, j in enumerate(model.joints):
            piston = pistons and kinds.of(j).reading_range(j.actuator, j) is not None
            unit = "m" if piston or j.type == "prismatic" else "rad"
            name = f"{'dx_p' if rate else 'x_p'}[{j.name}]" if piston else f"{port}[{j.name}]"
            out.append(Column(name, port, i, unit + ("/s" if rate else "")))
    for port in ("pa", "pb"):
        out += [Column(f"{port}[{j.name}]", port, i, "Pa") for i, j in enumerate(kinds.reads_pressures(model))]
    force = spec.contact.force == "measured"          # else the step estimates it: the column may be absent
    out += [Column(f"f_contact[{a}]", "f_contact", i, "N" if _linear(a) else "N m", force) for i, a in enumerate(axes)]
    units = {"chi_d": ("m", "rad"), "dchi_d": ("m/s", "rad/s"), "ddchi_d": ("m/s^2", "rad/s^2"), "f_d": ("N", "N m")}
    for port in REFERENCES:
        lin, rot = units[port]
        out += [Column(f"{port}[{a}]", port, i, lin if _linear(a) else rot) for i, a in enumerate(axes)]
    for i, j in enumerate(model.joints):
        unit = "1" if j.actuator.pressures else kinds.of(j).command_unit(j.actuator, j)   # a valve: 1 = fully open
        out.append(Column(f"u[{j.name}]", "u", i, unit, False))
    out.append(Column("fault", "fault", 0, "1", False))
    return out


def port_sizes(model) -> dict:
    """The number of entries of every port a log carries."""
    sizes: dict = {}
    for c in columns(model):
        sizes[c.port] = max(sizes.get(c.port, 0), c.index + 1)
    return sizes


@dataclass(frozen=True)
class Log:
    """A validated log: `series[port]` (rows, size) in SI units, the file it came from, its
    metadata (`meta`: what wrote it), the columns it had."""
    file: str
    series: dict
    present: tuple
    meta: dict

    @property
    def samples(self) -> int:
        return len(self.series["t"])

    def has(self, port: str) -> bool:
        """Whether the log had a column of `port` (u, fault, f_contact, ...)."""
        return any(c == port or c.startswith(port + "[") for c in self.present)


def _error(file, row, column, problem, expected=None, hint=None) -> SpecError:
    return SpecError(file, column, problem, expected, line=row, hint=hint)


def si_unit(file, column: Column, unit: str | None, row=None) -> float:
    """The factor from `unit` to the column's SI unit (1 when absent or the same); a wrong unit is
    an error naming the column."""
    if unit is None or unit == column.unit:
        return 1.0
    si, factor = CONVERSIONS.get(unit, (None, None))
    if si == column.unit:
        return factor
    named = sorted(u for u, (s, _) in CONVERSIONS.items() if s == column.unit)
    raise _error(file, row, column.name, f"unit {unit!r} is not {column.unit!r}",
                 f"{column.unit!r}" + (f" or one of {', '.join(named)}" if named else ""))


def validate(model, file: str, names: list, units: dict, data: np.ndarray, meta: dict, header_row=1,
             first_row=2) -> Log:
    """The log of `names` (its columns), `units` (name → unit or None) and `data` (rows, columns)
    against the spec's columns: an unknown or repeated column, a missing required one, a wrong unit,
    a time that is not the spec's sample time apart, NaN in t, the references or the commands, and a
    sensor's NaN run longer than MAX_DROPOUT_S are one-line errors naming the column and row
    (`first_row`: the file's row of data row 0; None: rows are data indices, from 0)."""
    spec = model.spec
    known = {c.name: c for c in columns(model)}
    extra = {f"x_p[{j.name}]" for j in model.joints} - set(known)     # a piston's reading the step does not read
    seen = set()
    for name in names:
        if name in seen:
            raise _error(file, header_row, name, "appears twice", "each column once")
        seen.add(name)
        if name not in known and name not in extra:
            raise _error(file, header_row, name, "is not a column of this spec's log",
                         f"one of t, {', '.join(list(known)[1:6])}, … (docs/identify.md, The log format)",
                         did_you_mean(name, list(known)))
    for c in known.values():
        if c.required and c.name not in seen:
            why = "replay needs the references" if c.port in REFERENCES else "the step reads it"
            raise _error(file, header_row, c.name, f"is missing ({why})", f"a column {c.name!r} in {c.unit}")

    def row_of(k: int):
        return None if first_row is None else first_row + k

    col = {nm: i for i, nm in enumerate(names)}
    ts = spec.sample_time
    series = {}
    for port, size in port_sizes(model).items():
        series[port] = np.zeros((len(data), size))
    for c in known.values():
        if c.name not in col:
            continue
        x = data[:, col[c.name]]
        factor = si_unit(file, c, units.get(c.name), header_row)
        series[c.port][:, c.index] = x if factor == 1.0 else x * factor
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size == 0:
            continue
        if c.port not in SENSORS:
            raise _error(file, row_of(int(bad[0])), c.name, f"is {x[bad[0]]!r}", "a finite number (only a "
                         "sensor may drop out)")
        if np.isinf(x[bad]).any():
            k = int(bad[np.isinf(x[bad])][0])
            raise _error(file, row_of(k), c.name, f"is {x[k]!r}", "a finite number, or NaN for a dropout")
        starts = np.flatnonzero(np.diff(np.concatenate(([-2], bad))) != 1)
        runs = np.diff(np.concatenate((starts, [len(bad)])))
        longest = int(np.argmax(runs))
        if runs[longest] * ts > MAX_DROPOUT_S:
            k = int(bad[starts[longest]])
            raise _error(file, row_of(k), c.name, f"is NaN for {runs[longest]} samples ({runs[longest] * ts:g} s)",
                         f"a dropout of at most {MAX_DROPOUT_S:g} s (a longer run is a dead sensor)")
    _check_time(file, series["t"][:, 0], ts, row_of)
    series["fault"] = series["fault"][:, 0].astype(np.int64) if "fault" in seen else None
    return Log(file, series, tuple(names), dict(meta))


def _check_time(file, t: np.ndarray, ts: float, row_of) -> None:
    """t increases by the spec's sample time Ts every row (to 1e-6 Ts, plus the rounding of t)."""
    if len(t) < 2:
        raise _error(file, row_of(0), "t", f"has {len(t)} row(s)", "at least two samples")
    dt = np.diff(t)
    k = int(np.argmin(dt))
    if not dt[k] > 0:
        raise _error(file, row_of(k + 1), "t", f"is {t[k + 1]!r} after {t[k]!r}: not increasing",
                     "a strictly increasing time")
    tol = 1e-6 * ts + 4 * np.finfo(float).eps * np.abs(t[1:])
    off = np.flatnonzero(np.abs(dt - ts) > tol)
    if off.size:
        k = int(off[0])
        raise _error(file, row_of(k + 1), "t", f"steps by {dt[k]:.9g} s from {t[k]!r}",
                     f"the spec's sample time {ts:g} s every row (a log at another rate is not replayed)")
