"""A study's headline figures (sweep.json, stdout) and its tables (DIR/report.md).

A grid study is tabulated with its first grid key across (the columns) and every combination of
the other keys down (the rows); a cell gives the first two metrics, marks an oscillating run and
an unstable linearised loop. A study with random draws gets, per grid combination, the fraction
of runs that finished, oscillated and whose loop is stable, and the median, 90th percentile and
maximum of each metric.
"""
from __future__ import annotations

import numpy as np

from .plots import label


def _stats(values) -> dict | None:
    v = np.array([float(x) for x in values if x is not None], float)
    if not v.size:
        return None
    return {"n": int(v.size), "min": float(v.min()), "median": float(np.median(v)),
            "p90": float(np.percentile(v, 90)), "max": float(v.max())}


def _fraction(rows, key) -> float | None:
    vals = [r.get(key) for r in rows if r.get(key) is not None]
    return sum(bool(v) for v in vals) / len(vals) if vals else None


def figures(rows: list[dict], metrics) -> dict:
    """Counts by status, the oscillating and loop-stable fractions, and statistics per metric."""
    status = {s: sum(r["status"] == s for r in rows) for s in ("ok", "diverged", "failed", "lost")}
    ran = [r for r in rows if r["status"] in ("ok", "diverged")]
    return {"points": len(rows), "status": status, "oscillating_fraction": _fraction(ran, "oscillating"),
            "loop_stable_fraction": _fraction(ran, "loop_stable"),
            "metrics": {m: _stats(r.get(m) for r in ran) for m in metrics}}


def group_keys(sweep) -> list[str]:
    return (["base"] if len(sweep.scenarios) > 1 else []) + [a.key for a in sweep.grid]


def headline(rows: list[dict], sweep) -> dict:
    """`figures` of the whole study and, for a study with draws, of each grid combination."""
    out = figures(rows, sweep.metrics)
    if sweep.samples and group_keys(sweep):
        out["groups"] = {name: figures(g, sweep.metrics) for name, g in _groups(rows, group_keys(sweep)).items()}
    return out


def _groups(rows, keys) -> dict:
    groups: dict = {}
    for r in rows:
        groups.setdefault(", ".join(f"{k} = {label(r.get(k))}" for k in keys), []).append(r)
    return groups


def fmt(metric: str, v) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if metric.endswith("_m"):
        return f"{v * 1e3:.1f}"
    if metric.endswith("_N"):
        return f"{v:.0f}"
    return f"{v:.3g}"


def unit(metric: str) -> str:
    return " [mm]" if metric.endswith("_m") else " [N]" if metric.endswith("_N") else ""


def _cell(r: dict | None, metrics) -> str:
    if r is None:
        return ""
    if r["status"] in ("failed", "lost"):
        return r["status"]
    text = " / ".join(fmt(m, r.get(m)) for m in metrics[:2])
    if r.get("oscillating"):
        text += " *osc.*"
    if r.get("loop_stable") is False:
        text += f" ρ {r['loop_spectral_radius']:.3f}" if r.get("loop_spectral_radius") is not None else " no eq."
    return text + (" diverged" if r["status"] == "diverged" else "")


def grid_table(rows: list[dict], sweep) -> list[str]:
    across, down = sweep.grid[0], group_keys(sweep)
    down.remove(across.key)
    m = sweep.metrics
    lines = [f"Cells: {' / '.join(x + unit(x) for x in m[:2])}; *osc.*: a sustained oscillation; "
             "ρ: the spectral radius of a linearised loop that is not stable; *no eq.*: Newton found no "
             "equilibrium to linearise.", "",
             "| " + " | ".join(down + [f"{across.key} = {label(v)}" for v in across.values]) + " |",
             "|" + "---|" * (len(down) + len(across.values))]
    by = {tuple(label(r.get(k)) for k in down + [across.key]): r for r in rows}
    downs = list(dict.fromkeys(tuple(label(r.get(k)) for k in down) for r in rows))
    for d in downs:
        cells = [_cell(by.get(d + (label(v),)), m) for v in across.values]
        lines.append("| " + " | ".join(list(d) + cells) + " |")
    return lines


def distribution_table(head: dict, sweep) -> list[str]:
    m = sweep.metrics
    groups = head.get("groups") or {"all points": head}
    lines = ["| group | points | finished | oscillating | loop stable | "
             + " | ".join(f"{x}{unit(x)} median / p90 / max" for x in m) + " |",
             "|---|---|---|---|---|" + "---|" * len(m)]
    for name, g in groups.items():
        stats = [" / ".join(fmt(x, s[k]) for k in ("median", "p90", "max")) if s else "—"
                 for x, s in ((x, g["metrics"][x]) for x in m)]
        done = g["status"]["ok"] + g["status"]["diverged"]
        lines.append(f"| {name} | {g['points']} | {done} | {_pct(g['oscillating_fraction'])} | "
                     f"{_pct(g['loop_stable_fraction'])} | " + " | ".join(stats) + " |")
    return lines


def _pct(f) -> str:
    return "—" if f is None else f"{100 * f:.0f} %"


def markdown(rows: list[dict], sweep, head: dict, provenance: dict) -> str:
    lines = [f"# Sweep: {sweep.file}", ""] + ([sweep.description.strip(), ""] if sweep.description.strip() else []) + [
             f"{head['points']} points: " + ", ".join(f"{n} {s}" for s, n in head["status"].items() if n)
             + f". {provenance['vdcgen']}, spec {provenance['spec']} (sha256 {provenance['spec_sha256'][:12]}), "
             f"scheduler {provenance['scheduler']}.", ""]
    if sweep.samples:
        lines += distribution_table(head, sweep)
    elif sweep.grid:
        lines += grid_table(rows, sweep)
    lines += [""] + [f"![{x}](plots/{x}.png)" for x in sweep.metrics]
    if sweep.samples:
        lines += [f"![{x} distribution](plots/{x}-distribution.png)" for x in sweep.metrics]
    return "\n".join(lines + [""])

