"""`vdcgen tune`'s report: tune.json, tune.md (margins before and after, the sensitivities, each
changed key, the check and the zwidth map) and margins.png."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..output_paths import atomic_write, write_marker
from .api import OUTPUTS, MARKER, TuneResult, result_json


BAR_CAP = 1.0          # a margin above this (inf: nothing rings) is drawn at it


def write_report(res: TuneResult, out: Path, floor, target: float) -> None:
    atomic_write(out / "tune.json", result_json(res))
    atomic_write(out / "tune.md", markdown(res, floor, target))
    plot_margins(res, out / "margins.png")
    write_marker(out, MARKER, OUTPUTS)


def _row(r) -> str:
    if r.error:
        return f"| {r.condition.describe()} | — | — | {r.error} |"
    m = r.mode
    mode = f"{m.hz:.1f} Hz, ζ = {m.damping:.3f} ({m.state})" if m is not None else "none rings"
    return f"| {r.condition.describe()} | {r.margin:.3f} | {r.spectral_radius:.4f} | {mode} |"


def markdown(res: TuneResult, floor, target: float) -> str:
    L = [f"# vdcgen tune: {res.spec_path.name} → {res.output.name}", "",
         f"Scenarios: {', '.join(res.scenarios)}; contact stiffnesses "
         + (", ".join(f"{k:.3g}" for k in res.stiffnesses) + " N/m" if res.stiffnesses else "none (free space)")
         + f". Target margin (E-60): {target:g}. Result: **{'passes' if res.ok else 'FALLS SHORT'}** "
         f"({res.seconds:.0f} s).", ""]
    for title, rs in (("Before (the spec's values)", res.before), ("After (the tuned spec, read back)", res.after)):
        L += [f"## {title}", "", "| condition | margin | ρ | the weakest mode |", "|---|---|---|---|"]
        L += [_row(r) for r in rs] + [""]
        b = [r.bandwidth for r in rs if r.bandwidth is not None]
        if b:
            L += ["Tracking bandwidth (E-61), per linear task axis: "
                  + ", ".join(f"{x:.2f} Hz" for x in np.min(np.array(b), axis=0))
                  + ("" if floor is None or title.startswith("Before") else
                     " (floor " + ", ".join(f"{x:.2f}" for x in floor) + " Hz)"), ""]
    L += ["## Sensitivities at the spec's values (E-62)", "", "| tunable | spec key | value | ∂m/∂ln s | move |",
          "|---|---|---|---|---|"]
    L += [f"| {s.name} | `{s.key}` | {s.value:g} {s.unit} | {s.slope:+.4f} | {s.direction} |" for s in res.sensitivities]
    if res.excluded:
        L += ["", "Not tuned: " + "; ".join(f"{n} ({w})" for n, w in res.excluded)]
    L += ["", "## Changes", ""]
    if res.structure:
        L += [f"- {res.structure} (the largest margin of the filters tried; docs/tune.md)"]
    L += [f"- `{k}`: {a} → {b}" for k, a, b in res.changes] or ["- none"]
    o = res.outcome
    if o is not None:
        L += ["", f"Optimiser: scipy.optimize.minimize (Powell, bounded) over {', '.join(o.names)}: {o.message}, "
              f"{o.evaluations} evaluations, {o.seconds:.0f} s."]
    tr = res.tracking
    if tr:
        L += ["", f"## Tracking stage (the scenarios' tracking targets in simulation): excess {tr['excess']:.3f} "
              f"({'met' if tr['excess'] < 1 else 'NOT met'})", "", "| scenario | target | value | limit |", "|---|---|---|---|"]
        L += [f"| {sc} | {lbl} | {v:.4g} | {lim:g} |" for sc, lbl, v, lim in tr["rows"]]
        L += ["", "Trials: " + "; ".join(f"{w}: {e:.3f}" for w, e in tr["trials"])]
    L += ["", "## vdcgen check, closed_loop item of the tuned spec", ""]
    L += [f"- {s}: {'holds' if h else 'FAILS'} — {t}" for s, (h, t) in res.checks.items()]
    L += [f"- the retune box (what `vdcgen compile` verifies): {'FAILS — ' + res.box_failure if res.box_failure else 'holds'}"]
    for w, m in res.maps.items():
        if m:
            st = [k for k, _, s in m if s]
            L += ["", f"zwidth map {w}: {len(st)}/{len(m)} points stable"
                  + (f", from {min(st):.3g} to {max(st):.3g} N/m" if st else "")
                  + (f"; {sum(1 for _, _, s in m if s is None)} without an equilibrium" if any(s is None for _, _, s in m) else "")]
    return "\n".join(L) + "\n"


def plot_margins(res: TuneResult, path: Path) -> Path:
    from ..sim.plots import figure, save_png
    fig = figure(figsize=(10, 4.5))
    a1, a2 = fig.subplots(1, 2)
    names = [r.condition.describe() for r in res.before]
    x = np.arange(len(names))
    for off, rs, lab in ((-0.2, res.before, "before"), (0.2, res.after, "after")):
        a1.bar(x + off, [min(r.margin, BAR_CAP) if r.error is None else np.nan for r in rs], 0.4, label=lab)
    a1.axhline(0.0, color="tab:red", lw=1)
    a1.set_xticks(x, names, rotation=20, ha="right", fontsize=7)
    a1.set_ylabel(f"least damping margin (E-60), shown up to {BAR_CAP:g}")
    a1.legend(fontsize=8)
    for w, m in res.maps.items():
        if m:
            a2.semilogx([k for k, _, _ in m], [r for _, r, _ in m], "o-", ms=4, label=w)
    a2.axhline(1.0, color="tab:red", lw=1, label="|z| = 1")
    a2.set_xlabel("contact stiffness k [N/m]")
    a2.set_ylabel("spectral radius ρ")
    a2.set_title("zwidth map", fontsize=9)
    a2.legend(fontsize=8)
    a2.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    save_png(fig, path)
    return path
