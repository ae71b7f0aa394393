"""Figures of a study: each chosen metric against each swept key (DIR/plots/<metric>.png), and for a
study with random draws its distribution per grid combination (DIR/plots/<metric>-distribution.png).

Against a key: one marker per point; points that differ only in that key are joined by a line
(a grid's curves), a legend when there are few of them. A numeric key that spans more than a
decade gets a log axis; other values (a filter's mapping, `none`) are categories. Failed and
diverged points have no value and are left out; the title says how many.
"""
from __future__ import annotations

import json
from pathlib import Path

from ..sim.plots import figure, save_png

MAX_LEGEND = 8
BINS = 30                # of a distribution's histogram
SAME = 1e-9              # values this close, relative to their size, are one value: one bin


def label(v) -> str:
    """A swept value as short text: 1e+05, none, {cutoff: 2.0, type: ramp, ...}."""
    if isinstance(v, float):
        return f"{v:.3g}"
    if isinstance(v, dict):
        return " ".join(f"{k}={label(x)}" for k, x in v.items())
    return json.dumps(v) if isinstance(v, list) else str(v)


def _numeric(values) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def _value(v):
    return float(v) if isinstance(v, bool) else v


def against(ax, rows: list[dict], metric: str, key: str, keys: list[str]) -> None:
    """`metric` against `key`, one line per combination of the other keys."""
    xs = [r[key] for r in rows]
    cats = None if _numeric(xs) else list(dict.fromkeys(label(x) for x in xs))
    groups: dict = {}
    for r in rows:
        other = tuple(label(r[k]) for k in keys if k != key)
        y = r.get(metric)
        if y is not None:
            x = cats.index(label(r[key])) if cats else r[key]
            groups.setdefault(other, []).append((x, _value(y)))
    for other, pts in groups.items():
        pts.sort(key=lambda p: p[0])
        name = ", ".join(f"{k.rsplit('.', 1)[-1]} = {v}" for k, v in zip([k for k in keys if k != key], other))
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-" if len(pts) > 1 and len(groups) < len(rows) else "o",
                ms=3, lw=0.8, label=name or None)
    if cats:
        ax.set_xticks(range(len(cats)), [c.replace(" ", "\n") for c in cats], fontsize=7)
    elif xs and min(xs) > 0 and max(xs) >= 10 * min(xs):
        ax.set_xscale("log")
    ax.set_xlabel(key, fontsize=8)
    ax.set_ylabel(metric, fontsize=8)
    ax.grid(True, alpha=0.3)
    if 1 < len(groups) <= MAX_LEGEND:
        ax.legend(fontsize=6)


def plot_metric(rows: list[dict], metric: str, keys: list[str], path: Path) -> Path:
    fig = figure(figsize=(4.5 * max(len(keys), 1), 3.6))
    axes = fig.subplots(1, max(len(keys), 1), squeeze=False)
    for ax, key in zip(axes[0], keys):
        against(ax, rows, metric, key, keys)
    missing = sum(1 for r in rows if r.get(metric) is None)
    fig.suptitle(f"{metric}: {len(rows) - missing} of {len(rows)} points" + (f" ({missing} without a value)"
                                                                              if missing else ""), fontsize=9)
    fig.tight_layout()
    save_png(fig, path)
    return path


def bin_edges(values, bins: int = BINS):
    """`bins` equal bins over the values' range, shared by the groups; values that agree to within
    rounding (a controller pole the plant draws do not move) get one bin around them, where
    equal bins would have no width (numpy refuses them)."""
    lo, hi = (min(values), max(values)) if values else (0.0, 1.0)
    if hi - lo <= SAME * max(abs(lo), abs(hi)):
        pad = SAME * abs(lo) * 1e3 or 0.5
        return [lo - pad, hi + pad]
    return [lo + (hi - lo) * i / bins for i in range(bins + 1)]


def plot_distribution(rows: list[dict], metric: str, group_keys: list[str], path: Path) -> Path:
    """Histograms of `metric`, one per combination of `group_keys` (the grid's keys)."""
    groups: dict = {}
    for r in rows:
        if r.get(metric) is not None:
            groups.setdefault(", ".join(f"{k} = {label(r[k])}" for k in group_keys), []).append(_value(r[metric]))
    fig = figure(figsize=(6, 3.6))
    ax = fig.subplots()
    edges = bin_edges([y for ys in groups.values() for y in ys])
    for name, ys in groups.items():
        ax.hist(ys, bins=edges, alpha=0.6, label=f"{name or 'all'} ({len(ys)})")
    ax.set_xlabel(metric, fontsize=8)
    ax.set_ylabel("points", fontsize=8)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_png(fig, path)
    return path


def plot_study(rows: list[dict], sweep, out: Path) -> list[Path]:
    """Every figure of the study into `out` (a directory)."""
    out.mkdir(parents=True, exist_ok=True)
    keys = (["base"] if len(sweep.scenarios) > 1 else []) + [a.key for a in sweep.axes]
    paths = []
    for metric in sweep.metrics:
        paths.append(plot_metric(rows, metric, keys, out / f"{metric}.png"))
        if sweep.samples:
            grid = (["base"] if len(sweep.scenarios) > 1 else []) + [a.key for a in sweep.grid]
            paths.append(plot_distribution(rows, metric, grid, out / f"{metric}-distribution.png"))
    return paths
