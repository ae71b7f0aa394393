"""CheckItem and CheckReport: the result of `run_checks`, as JSON (plain types) or markdown."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp


@dataclass
class CheckItem:
    """One statement of the stability argument, proven symbolically and/or evaluated at the spec.

    `required` items decide `CheckReport.ok`; an item that is not required and does not hold is a
    warning (e.g. gains that are stable but realise a different impedance than the spec's D_d, K_d).
    An item that could not be evaluated (`evaluated` false, `not_checked`) does not hold: a required
    one is a failure, reported as "not checked" with why.
    """
    name: str
    statement: str
    derived: str
    value_at_spec: Any
    holds: bool
    details: dict = field(default_factory=dict)
    required: bool = True
    time_s: float = 0.0
    headline: str | None = None     # what failed, for the report's result line (e.g. the unstable mode)
    evaluated: bool = True


def not_checked(name: str, statement: str, why: str, details: dict | None = None) -> CheckItem:
    """A required item that could not be evaluated: it does not hold, and says why."""
    return CheckItem(name=name, statement=statement, derived="not evaluated", value_at_spec=f"not checked: {why}",
                     holds=False, details={"not_checked": why, **(details or {})}, headline=f"not checked: {why}",
                     evaluated=False)


@dataclass
class CheckReport:
    spec: str
    file: str | None
    items: list[CheckItem]
    notes: list[str] = field(default_factory=list)
    run_time_s: float = 0.0

    @property
    def ok(self) -> bool:
        return all(i.holds for i in self.items if i.required)

    @property
    def failures(self) -> list[CheckItem]:
        return [i for i in self.items if i.required and not i.holds]

    @property
    def not_checked(self) -> list[CheckItem]:
        return [i for i in self.items if i.required and not i.evaluated]

    @property
    def warnings(self) -> list[CheckItem]:
        return [i for i in self.items if not i.required and not i.holds]

    def item(self, name: str) -> CheckItem:
        return next(i for i in self.items if i.name == name)

    def to_json(self) -> dict:
        return plain({
            "spec": self.spec,
            "file": self.file,
            "ok": self.ok,
            "failures": [i.name for i in self.failures],
            "not_checked": [i.name for i in self.not_checked],
            "warnings": [i.name for i in self.warnings],
            "notes": self.notes,
            "run_time_s": round(self.run_time_s, 4),
            "items": [{"name": i.name, "statement": i.statement, "derived": i.derived,
                       "value_at_spec": i.value_at_spec, "holds": i.holds, "required": i.required,
                       "evaluated": i.evaluated,
                       "headline": i.headline,
                       "time_s": round(i.time_s, 4), "details": i.details} for i in self.items],
        })

    def to_markdown(self) -> str:
        verdict = "all required conditions hold" if self.ok else \
            "FAILED: " + ", ".join(i.name + (f" ({i.headline})" if i.headline else "") for i in self.failures)
        out = [f"# Stability check: {self.spec}", ""]
        if self.file:
            out.append(f"Spec: `{self.file}`  ")
        out += [f"Result: **{verdict}**  ", f"Run time: {self.run_time_s:.2f} s", ""]
        out += [f"- Note: {n}" for n in self.notes]
        out += [f"- Warning: {i.name}: {i.value_at_spec}" for i in self.warnings]
        if self.notes or self.warnings:
            out.append("")
        out += ["| check | holds | required | statement |", "|---|---|---|---|"]
        for i in self.items:
            mark = "yes" if i.holds else "**NO**" if i.evaluated else "**not checked**"
            out.append(f"| {i.name} | {mark} | {'yes' if i.required else 'no'} | {_one_line(i.statement)} |")
        for i in self.items:
            head = "holds" if i.holds else "DOES NOT HOLD" if i.evaluated else "NOT CHECKED"
            out += ["", f"## {i.name}: {head}", "", i.statement, "",
                    "Derived:", "", "```", i.derived.strip(), "```", "",
                    f"At the spec: {format_value(i.value_at_spec)}"]
            if i.details:
                out += ["", "<details><summary>details</summary>", "", "```",
                        _details_text(plain(i.details)), "```", "", "</details>"]
        return "\n".join(out) + "\n"


# ---------------------------------------------------------------- formatting
def fmt_num(x: float) -> str:
    """Four significant digits; 1.0e-5 style outside [1e-3, 1e4)."""
    x = float(x)
    if x == 0 or not math.isfinite(x):
        return "0" if x == 0 else str(x)
    if 1e-3 <= abs(x) < 1e4:
        return f"{x:.4g}"
    mantissa, exponent = f"{x:.3e}".split("e")
    mantissa = mantissa.rstrip("0")
    if mantissa.endswith("."):
        mantissa += "0"
    return f"{mantissa}e{int(exponent)}"


def fmt_matrix(M) -> str:
    """diag(a, b) for a diagonal matrix, [[..], [..]] otherwise."""
    A = np.atleast_2d(np.asarray(M, float))
    A = np.where(np.abs(A) <= 1e-12 * np.abs(A).max(initial=0.0), 0.0, A)   # rounding noise
    if A.shape[0] == A.shape[1] and np.count_nonzero(A - np.diag(np.diag(A))) == 0:
        return "diag(" + ", ".join(fmt_num(v) for v in np.diag(A)) + ")"
    return "[" + ", ".join("[" + ", ".join(fmt_num(v) for v in row) + "]" for row in A) + "]"


def format_value(v) -> str:
    if isinstance(v, np.ndarray):
        return fmt_matrix(v) if v.ndim == 2 else "[" + ", ".join(fmt_num(a) for a in v) + "]"
    if isinstance(v, (float, np.floating)):
        return fmt_num(v)
    return str(v)


def _one_line(s: str) -> str:
    s = " ".join(s.split())
    return (s[:117] + "...") if len(s) > 120 else s.replace("|", "\\|")


def _details_text(d, indent: int = 0) -> str:
    pad = "  " * indent
    lines = []
    for k, v in d.items():
        if isinstance(v, dict) and v:
            lines.append(f"{pad}{k}:")
            lines.append(_details_text(v, indent + 1))
        else:
            lines.append(f"{pad}{k}: {v}")
    return "\n".join(lines)


def plain(obj):
    """Convert to plain JSON types: numpy → lists/floats, sympy → strings, tuples → lists."""
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return plain(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        return f if math.isfinite(f) else str(f)
    if isinstance(obj, (sp.Basic, sp.MatrixBase)):
        return str(obj)
    if obj is None or isinstance(obj, str):
        return obj
    return str(obj)
