"""commands.png: each command, logged against replayed (vdcgen.sim.plots' figures)."""
from __future__ import annotations

from pathlib import Path

from ..sim.plots import _finish, figure


def plot_commands(model, log, rp, path: Path) -> Path:
    t = log.series["t"][:, 0]
    n = len(model.joints)
    fig = figure(figsize=(8, 1.0 + 1.9 * n))
    axes = [fig.add_subplot(n, 1, i + 1) for i in range(n)]
    has_u = log.has("u")
    for i, (a, j) in enumerate(zip(axes, model.joints)):
        if has_u:
            a.plot(t, log.series["u"][:, i], lw=1.6, label="logged")
        a.plot(t, rp.u[:, i], lw=0.9, ls="--", label="replayed")
        a.set_title(f"u[{j.name}]", fontsize=9)
        a.legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("t (s)")
    return _finish(fig, axes, path, top=0.3, gap=0.45)
