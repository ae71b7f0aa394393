"""PNG plots in the style of the paper's figures (matplotlib, Agg backend), for any spec.

- tracking.png   the path (X–Y in {B} for a planar task), every task axis desired vs simulated,
                 the task errors (mm, mrad), and the normal contact force Gf_n against (P-40)
- joints.png     every joint's position against its limits, and every actuator's command and
                 delivered effort, labelled by joint and actuator names
- hydraulics.png (machines with hydraulic actuators: cylinders, motors) valve commands, pressures,
  f_pr vs the delivered f_p (a motor's τ_m), by actuator name
- fig5_collisions.png (demo) the collision runs of the reference rig
"""
from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure      # not pyplot: no GUI backend and 0.2 s less to import

from ..output_paths import atomic_write


def figure(**kwargs) -> Figure:
    """A figure of its own (no pyplot state); `save_png` renders it with Agg."""
    return Figure(**kwargs)


def warm_up() -> None:
    """Draw a small throwaway figure to PNG in memory: the first figure's one-time costs (the
    font file, the text and PNG machinery, ≈ 0.1 s) paid before a run's figures are asked for."""
    fig = figure(figsize=(2, 1))
    ax = fig.subplots()
    ax.plot([0.0, 1.0], label="warm-up")
    ax.legend(fontsize=8); ax.set_title("warm-up"); ax.set_xlabel("t [s]")
    fig.savefig(io.BytesIO(), format="png", dpi=90)


def _contact_idx(rec, normal):
    if normal is None:
        return None
    c = rec["F_env"] @ np.asarray(normal) > 0
    return int(np.argmax(c)) if np.any(c) else None


def _unit(axis: str) -> tuple[float, str]:
    return (1e3, "mrad") if axis.startswith("r") else (1e3, "mm")


def _path_panel(ax, rec, summary, scenario, ic):
    """X–Y of a planar task (the paper's Figs. 6–9), with the surface and the touch-down."""
    pd, p = rec["chi_d"], rec["p"]
    ax.plot(pd[:, 0], pd[:, 1], "k", label="desired")
    ax.plot(p[:, 0], p[:, 1], "r", label="simulated")
    if scenario.surface is not None:
        ax.axhline(scenario.surface, ls="--", color="gray", label="surface")
    if ic is not None:
        ax.plot(p[ic, 0], p[ic, 1], "bo", mfc="none", label="contact")
    ax.set_xlabel("X [m]"); ax.set_ylabel("Y [m]"); ax.legend(fontsize=8)
    ax.set_title(f"{scenario.name}: tool path in {{B}}")


def _axes_panels(ax_chi, ax_err, rec, axes, ic):
    t, e = rec["t"], rec["e"]
    for k, a in enumerate(axes):
        if a in "xyz":
            line, = ax_chi.plot(t, rec["chi_d"][:, k], "--", lw=0.8)
            ax_chi.plot(t, rec["p"][:, "xyz".index(a)], color=line.get_color(), label=a)
        scale, unit = _unit(a)
        ax_err.plot(t, e[:, k] * scale, label=f"{a} [{unit}]")
        if ic is not None:
            ax_err.plot(t[ic], e[ic, k] * scale, "bo", mfc="none")
    ax_chi.set_ylabel("χ [m] (dashed: desired)"); ax_chi.legend(fontsize=8, ncol=3)
    ax_err.set_ylabel("χ_d − χ [mm, mrad]"); ax_err.legend(fontsize=8, ncol=3)


def _force_panel(ax, rec, summary, normal, n_task, ic):
    t = rec["t"]
    if normal is None:
        ax.text(0.5, 0.5, "free space: no contact plane", ha="center", transform=ax.transAxes)
        return
    f_n = rec["Gf"] @ n_task
    ax.plot(t, f_n, "k", label="contact force Gf_n (along the normal)")
    inside = rec["F_env"] @ np.asarray(normal) > 0
    ax.plot(t, np.where(inside, rec["f_pred"] @ n_task, np.nan), "g", label="(P-40) prediction (in contact)")
    if str(summary.get("controller_force")).startswith("estimated"):
        ax.plot(t, rec["Gf_used"] @ n_task, "m", lw=0.6, label="controller's estimate")
    if ic is not None:
        ax.plot(t[ic], f_n[ic], "bo", mfc="none")
    for i, (a, b) in enumerate(summary.get("force_window_s") or []):
        ax.axvspan(a, b, color="g", alpha=0.07, label="(P-40) window" if i == 0 else None)
    ax.set_ylabel("Gf_n [N]"); ax.legend(fontsize=8)


def plot_tracking(rec: dict, summary: dict, scenario, info: dict, out: Path) -> Path:
    axes = info["axes"]
    plane = info.get("plane")
    normal = None if plane is None else np.asarray(plane["normal"])
    n_task = None if normal is None else np.array([normal["xyz".index(a)] if a in "xyz" else 0.0 for a in axes])
    ic = _contact_idx(rec, normal)
    planar = tuple(axes) == ("x", "y")
    fig = figure(figsize=(8, 11 if planar else 9))
    ax = fig.subplots(4 if planar else 3, 1)
    if planar:
        _path_panel(ax[0], rec, summary, scenario, ic)
    _axes_panels(ax[-3], ax[-2], rec, axes, ic)
    _force_panel(ax[-1], rec, summary, normal, n_task, ic)
    ax[-1].set_xlabel("t [s]")
    ax[-3].set_title(f"{scenario.name}: task axes {', '.join(axes)}")
    return _finish(fig, ax[-3:], Path(out) / "tracking.png", top=0.4, gap=0.8)


def plot_joints(rec: dict, info: dict, out: Path) -> Path:
    """Joint positions against their limits, commands and delivered efforts, by name."""
    t, joints, acts = rec["t"], info["joints"], info["actuators"]
    fig = figure(figsize=(8, 7))
    ax = fig.subplots(2, 1, sharex=True)
    for k, name in enumerate(joints):
        line, = ax[0].plot(t, rec["q"][:, k], label=name)
        lo, hi = info["joint_limits"][k]
        if lo is not None:
            for v in (lo, hi):
                ax[0].axhline(v, ls=":", lw=0.7, color=line.get_color())
    ax[0].set_ylabel("q [rad | m] (dotted: limits)"); ax[0].legend(fontsize=7, ncol=4)
    controlled = info.get("controlled", range(len(acts)))      # a passive joint takes no command
    ideal = [k for k, a in enumerate(acts) if a not in info["hydraulic"] and k in controlled]
    for k in ideal:
        line, = ax[1].plot(t, rec["u"][:, k], lw=0.6, label=f"{acts[k]} command")
        ax[1].plot(t, rec["effort"][:, k], "--", color=line.get_color(), lw=0.9)
    if not ideal:
        passive = [joints[k] for k in range(len(acts)) if k not in controlled]
        note = "hydraulic actuators: hydraulics.png" + (f"; passive: {', '.join(passive)}" if passive else "")
        ax[1].text(0.5, 0.5, note, ha="center", transform=ax[1].transAxes)
    ax[1].set_ylabel("effort [N m | N] (dashed: delivered)"); ax[1].set_xlabel("t [s]")
    if ideal:
        ax[1].legend(fontsize=7, ncol=3)
    return _finish(fig, ax, Path(out) / "joints.png")


def plot_hydraulics(rec: dict, info: dict, out: Path) -> Path:
    """Valve commands, chamber pressures and f_pr vs the delivered effort (f_p, τ_m), labelled by
    hydraulic actuator."""
    t, names = rec["t"], info["hydraulic"]
    cols = [info["actuators"].index(c) for c in names]
    efforts = [info["efforts"][k] for k in cols]          # (name, unit) of each one's effort
    fig = figure(figsize=(8, 8))
    ax = fig.subplots(3, 1, sharex=True)
    ax[0].plot(t, rec["u"][:, cols]); ax[0].set_ylabel("valve u"); ax[0].legend(names, fontsize=8)
    for k, name in enumerate(names):
        line, = ax[1].plot(t, rec["pa"][:, k] / 1e6, label=f"{name} pa")
        ax[1].plot(t, rec["pb"][:, k] / 1e6, "--", color=line.get_color(), label=f"{name} pb")
        line, = ax[2].plot(t, rec["f_pr"][:, k] / 1e3, label=f"{name} f_pr")
        ax[2].plot(t, rec["f_p"][:, k] / 1e3, "--", color=line.get_color(), label=f"{name} {efforts[k][0]}")
    units = " | ".join(dict.fromkeys(f"k{unit}" for _, unit in efforts))
    ax[1].set_ylabel("pa, pb [MPa]"); ax[1].legend(fontsize=7, ncol=2)
    ax[2].set_ylabel(f"f_pr, {', '.join(dict.fromkeys(e for e, _ in efforts))} [{units}]"); ax[2].set_xlabel("t [s]")
    ax[2].legend(fontsize=7, ncol=2)
    return _finish(fig, ax, Path(out) / "hydraulics.png")


def plot_run(rec: dict, summary: dict, scenario, out: Path, info: dict) -> list[Path]:
    """tracking.png, joints.png and (with hydraulic actuators) hydraulics.png; the last two drawn in a
    forked process while this one draws the first (`start_others`, `finish_run`)."""
    return finish_run(start_others(rec, info, out), rec, summary, scenario, out, info)


def start_others(rec: dict, info: dict, out: Path):
    """joints.png and (with hydraulic actuators) hydraulics.png, which need no summary, started in one forked
    process (Linux; None elsewhere, in a daemonic process, or if the fork failed): so they can be
    drawn while the caller still analyses the run. Hand the result to `finish_run`."""
    import multiprocessing as mp
    import sys
    jobs = [lambda: plot_joints(rec, info, out)]
    if info["hydraulic"]:
        jobs.append(lambda: plot_hydraulics(rec, info, out))
    child = None
    if sys.platform.startswith("linux"):
        try:
            child = mp.get_context("fork").Process(target=_run_all, args=(jobs,), daemon=True)
            child.start()
        except (OSError, ValueError, AssertionError):    # AssertionError: in a daemonic process
            child = None
    return jobs, child


def finish_run(started, rec: dict, summary: dict, scenario, out: Path, info: dict) -> list[Path]:
    """tracking.png drawn here, then the figures of `start_others` waited for; if their process
    failed (or there was none) they are drawn here (so their errors are raised here). The same
    files either way: each figure is drawn on its own."""
    jobs, child = started
    try:
        plot_tracking(rec, summary, scenario, info, out)
    finally:
        if child is not None:
            child.join()
    if child is None or child.exitcode != 0:
        _run_all(jobs)
    files = [Path(out) / "tracking.png", Path(out) / "joints.png"]
    return files + ([Path(out) / "hydraulics.png"] if info["hydraulic"] else [])


def _run_all(jobs) -> None:
    for job in jobs:
        job()


def _finish(fig, axes, path: Path, top: float = 0.15, gap: float = 0.15) -> Path:
    """Grid on the panels, the fixed layout (`fixed_layout`), the PNG at `path`."""
    for a in axes:
        a.grid(alpha=0.3)
    fixed_layout(fig, top=top, gap=gap)
    save_png(fig, path)
    return path


def fixed_layout(fig, top: float, gap: float, left: float = 0.95, right: float = 0.2,
                 bottom: float = 0.55) -> None:
    """Margins and the gap between stacked panels in inches, set once: room for the tick labels,
    the y label, a title (`top`) and, between panels with their own x axis, an x label and the
    next title (`gap`). Not tight_layout, which lays the text out once more before savefig draws
    it (≈ 0.2 s a figure)."""
    w, h = fig.get_size_inches()
    n = len(fig.axes)
    axes_h = (h - top - bottom - (n - 1) * gap) / n
    fig.subplots_adjust(left=left / w, right=1 - right / w, bottom=bottom / h, top=1 - top / h,
                        hspace=gap / axes_h)


def save_png(fig, path: Path) -> None:
    """The figure as PNG at `path` (Agg), written atomically."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    atomic_write(path, buf.getvalue())


def plot_collisions(runs: list, out: Path) -> Path | None:
    """Fig. 5 style: the collision runs' Y paths (one panel each) and their forces together."""
    runs = [r for r in runs if r[2].name.startswith("collision")]
    if not runs:
        return None
    fig = figure(figsize=(11, 7))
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
        ic = _contact_idx(rec, sc.plane.normal if sc.plane is not None else None)
        if ic is not None:
            a.plot(rec["t"][ic], rec["Gf"][ic, 1], "bo", mfc="none")
    a.axhline(-2800, ls=":", color="k", label="paper: ≈ −2.8 kN")
    a.set_xlabel("t [s]"); a.set_ylabel("Gf_y [N]"); a.legend(fontsize=8); a.grid(alpha=0.3)
    fig.tight_layout()
    f = Path(out) / "fig5_collisions.png"
    save_png(fig, f)
    return f
