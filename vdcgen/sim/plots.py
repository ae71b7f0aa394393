"""PNG plots in the style of the paper's figures (matplotlib, Agg backend).

- collision runs (Fig. 5):  tool path Y(t) vs desired with the surface, and the contact force Gf_y
- other runs (Figs. 7–9):   desired vs actual path (X–Y and Y(t)) with the contact point, X error,
                            and the contact force Gf_y vs the force predicted by (P-40)
"""
from __future__ import annotations

import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..output_paths import atomic_write  # noqa: E402


def _contact_idx(rec):
    c = rec["F_env"][:, 1] > 0
    return int(np.argmax(c)) if np.any(c) else None


def plot_run(rec: dict, summary: dict, scenario, out: Path) -> list[Path]:
    out = Path(out)
    t, p, pd = rec["t"], rec["p"], rec["chi_d"]
    ic = _contact_idx(rec)
    files = []
    fig, ax = plt.subplots(4, 1, figsize=(8, 11), sharex=False)
    ax[0].plot(pd[:, 0], pd[:, 1], "k", label="desired")
    ax[0].plot(p[:, 0], p[:, 1], "r", label="simulated")
    if scenario.surface is not None:
        ax[0].axhline(scenario.surface, ls="--", color="gray", label="surface")
    if ic is not None:
        ax[0].plot(p[ic, 0], p[ic, 1], "bo", mfc="none", label="contact")
    ax[0].set_xlabel("X [m]"); ax[0].set_ylabel("Y [m]"); ax[0].legend(fontsize=8)
    ax[0].set_title(f"{scenario.name}: tool path in {{B}}")
    ax[1].plot(t, pd[:, 1], "k", label="Y desired")
    ax[1].plot(t, p[:, 1], "r", label="Y")
    if scenario.surface is not None:
        ax[1].axhline(scenario.surface, ls="--", color="gray")
    if ic is not None:
        ax[1].plot(t[ic], p[ic, 1], "bo", mfc="none")
    ax[1].set_ylabel("Y [m]"); ax[1].legend(fontsize=8)
    ax[2].plot(t, (pd[:, 0] - p[:, 0]) * 1e3, "r")
    if ic is not None:
        ax[2].plot(t[ic], (pd[ic, 0] - p[ic, 0]) * 1e3, "bo", mfc="none")
    ax[2].set_ylabel("X error [mm]")
    ax[3].plot(t, rec["Gf"][:, 1], "k", label="contact force Gf_y")
    if scenario.surface is not None:
        ax[3].plot(t, np.where(rec["F_env"][:, 1] > 0, rec["f_pred"][:, 1], np.nan), "g",
                   label="(P-40) prediction (in contact)")
    if str(summary.get("controller_force")).startswith("estimated"):
        ax[3].plot(t, rec["Gf_used"][:, 1], "m", lw=0.6, label="controller's estimate")
    if ic is not None:
        ax[3].plot(t[ic], rec["Gf"][ic, 1], "bo", mfc="none")
    for i, (a, b) in enumerate(summary.get("force_window_s") or []):
        ax[3].axvspan(a, b, color="g", alpha=0.07, label="(P-40) window" if i == 0 else None)
    ax[3].set_ylabel("Gf_y [N]"); ax[3].set_xlabel("t [s]"); ax[3].legend(fontsize=8)
    for a in ax[1:]:
        a.grid(alpha=0.3)
    fig.tight_layout()
    f = out / "tracking.png"
    save_png(fig, f)
    files.append(f)
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    ax[0].plot(t, rec["u"]); ax[0].set_ylabel("valve u"); ax[0].legend(["lift", "tilt"], fontsize=8)
    ax[1].plot(t, rec["pa"] / 1e6); ax[1].plot(t, rec["pb"] / 1e6, "--"); ax[1].set_ylabel("pa, pb [MPa]")
    ax[2].plot(t, rec["f_pr"] / 1e3); ax[2].plot(t, rec["f_p"] / 1e3, "--")
    ax[2].set_ylabel("f_pr, f_p [kN]"); ax[2].set_xlabel("t [s]")
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    f = out / "hydraulics.png"
    save_png(fig, f)
    files.append(f)
    return files


def save_png(fig, path: Path) -> None:
    """The figure as PNG at `path`, written atomically; the figure is closed."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    atomic_write(path, buf.getvalue())


def plot_collisions(runs: list, out: Path) -> Path | None:
    """Fig. 5 style: the collision runs' Y paths (one panel each) and their forces together."""
    runs = [r for r in runs if r[2].name.startswith("collision")]
    if not runs:
        return None
    fig = plt.figure(figsize=(11, 7))
    colors = ["b", "r", "g", "m"]
    for i, (rec, s, sc) in enumerate(runs):
        a = fig.add_subplot(2, len(runs), i + 1)
        a.plot(rec["t"], rec["chi_d"][:, 1], "k")
        a.plot(rec["t"], rec["p"][:, 1], colors[i % 4])
        if sc.surface is not None:
            a.axhline(sc.surface, ls="--", color="gray")
        a.set_title(sc.name); a.set_xlabel("t [s]"); a.set_ylabel("Y [m]")
    a = fig.add_subplot(2, 1, 2)
    for i, (rec, s, sc) in enumerate(runs):
        a.plot(rec["t"], rec["Gf"][:, 1], colors[i % 4], label=sc.name)
        ic = _contact_idx(rec)
        if ic is not None:
            a.plot(rec["t"][ic], rec["Gf"][ic, 1], "bo", mfc="none")
    a.axhline(-2800, ls=":", color="k", label="paper: ≈ −2.8 kN")
    a.set_xlabel("t [s]"); a.set_ylabel("Gf_y [N]"); a.legend(fontsize=8); a.grid(alpha=0.3)
    fig.tight_layout()
    f = Path(out) / "fig5_collisions.png"
    save_png(fig, f)
    return f
