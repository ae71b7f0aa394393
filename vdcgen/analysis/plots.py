"""The map's figures (matplotlib, Agg): the spectral radius against k with the stable bands shaded,
and the (D_d,n, K_d,n) plane at one k, n the compliant task axis."""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.colors import ListedColormap

from ..sim.plots import figure, save_png
from .point import STABLE, UNSOLVED
from .report import least_damped


def plot_radius(m, path: Path) -> Path:
    """ρ(k) of the pressing equilibrium, the free-space ρ, the stable bands, the points without an
    equilibrium (grey crosses on |z| = 1) and those solved by continuation (ringed), the scenario's k."""
    ks = np.array([p.k for p in m.points])
    rho = np.array([p.spectral_radius for p in m.points])
    fig = figure(figsize=(8, 4.5))
    ax = fig.subplots()
    for lo, hi in m.boundary.bands:
        ax.axvspan(lo, hi, color="tab:green", alpha=0.15, lw=0)
    osc = np.array([least_damped(p).magnitude if p.sides and least_damped(p) else np.nan for p in m.points])
    ax.semilogx(ks, rho, "o-", color="k", ms=4, label="ρ, pressing equilibrium")
    ax.semilogx(ks, osc, ".--", color="tab:orange", ms=4, label="|z| of the least-damped oscillation")
    unsolved = [p.k for p in m.points if not p.solved]
    if unsolved:                       # neither stable nor unstable: marked on the |z| = 1 line
        ax.semilogx(unsolved, np.ones(len(unsolved)), "X", color="tab:gray", ms=9, ls="none",
                    label=f"no equilibrium ({len(unsolved)} of {len(m.points)})")
    continued = [(p.k, p.spectral_radius) for p in m.points if p.continued_from is not None]
    if continued:
        ax.semilogx(*zip(*continued), "o", mfc="none", mec="tab:purple", ms=9, ls="none",
                    label="solved by continuation in k")
    if m.free_space.solved:
        ax.axhline(m.free_space.spectral_radius, color="tab:blue", ls=":", label="free-space hold")
    ax.axhline(1.0, color="tab:red", lw=1, label="|z| = 1")
    ax.axvline(m.case.k, color="gray", ls="--", label=f"scenario k = {m.case.k:.3g} N/m")
    if m.boundary.k_max_stable is not None and m.boundary.k_first_unstable is not None:
        ax.axvline(m.boundary.k_max_stable, color="tab:green", lw=1.5,
                   label=f"k_max_stable = {m.boundary.k_max_stable:.3g} N/m")
    ax.set_xlabel("contact stiffness k [N/m]")
    ax.set_ylabel("spectral radius ρ (quasi-static modes apart)")
    title = f"{m.case.controller_spec.name} / {m.case.name}: sampled loop, stable bands shaded"
    if m.boundary.mostly_unsolved:
        title += "\nno stability verdict: most points have no equilibrium"
    ax.set_title(title)
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    save_png(fig, path)
    return path


def plot_plane(m, path: Path) -> Path:
    """Stable (green), unstable (red) and no-equilibrium (grey) cells over D_d,n × K_d,n."""
    p = m.plane
    n = p.axis.name
    status = np.where(p.verdict == UNSOLVED, 1, np.where(p.verdict == STABLE, 2, 0)).astype(float)
    fig = figure(figsize=(6.5, 5.5))
    ax = fig.subplots()
    ax.pcolormesh(_edges(p.D), _edges(p.K), status, cmap=ListedColormap(["#e8a0a0", "#d0d0d0", "#a0d8a0"]),
                  vmin=-0.5, vmax=2.5, shading="flat")
    for i, K in enumerate(p.K):
        for j, D in enumerate(p.D):
            r = p.spectral_radius[i, j]
            ax.text(D, K, "—" if np.isnan(r) else f"{r:.3f}", ha="center", va="center", fontsize=7)
    ax.plot(*p.spec_point, "k*", ms=14, mfc="none", label=f"the case's D_d,{n}, K_d,{n}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(f"D_d,{n} [N s/m]")
    ax.set_ylabel(f"K_d,{n} [N/m]")
    along = "" if p.axis.exact else f", cos = {p.axis.alignment:.3f} to the normal"
    ax.set_title(f"Z-width plane on task axis {n}{along}, at k = {p.k:.3g} N/m: ρ per cell; green stable, red\n"
                 "unstable, grey: no equilibrium (as where the actuators cannot hold the pressing force)", fontsize=9)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    save_png(fig, path)
    return path


def _edges(v) -> np.ndarray:
    """Cell edges of log-spaced centres."""
    lv = np.log(np.asarray(v, float))
    step = np.diff(lv).mean() if len(lv) > 1 else 1.0
    return np.exp(np.concatenate([lv - step / 2, [lv[-1] + step / 2]]))
