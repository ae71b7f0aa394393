"""The scaling study's plot (bench/scaling.png): time, instructions and build time against N,
log-log, each curve labelled with its fitted growth exponent."""
from __future__ import annotations

from pathlib import Path


def plot(res: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(16, 5))
    v = res["vdc"]
    L = [r for r in res["lagrangian"] if r.get("finished")]
    n = [r["n"] for r in v]
    nl = [r["n"] for r in L]

    def line(ax, x, y, label, style, fitkey=None):
        pts = [(a, b) for a, b in zip(x, y) if b is not None]
        if not pts:
            return
        fit = res["fits"].get(fitkey) if fitkey else None
        lab = label + (f"  (N^{fit['exponent']:.2f})" if fit else "")
        ax.plot([p[0] for p in pts], [p[1] for p in pts], style, label=lab)
    ax = axes[0]
    line(ax, n, [r["controller_step_ns"] for r in v], "VDC controller step (C)", "o-", "vdc_controller_step_ns")
    line(ax, n, [r["inverse_dynamics_ns"] for r in v], "VDC inverse dynamics (C)", "s-", "vdc_inverse_dynamics_ns")
    line(ax, n, [r["pinocchio_rnea_python_ns"] for r in v], "pinocchio.rnea (via Python)", "^--",
         "pinocchio_rnea_python_ns")
    line(ax, nl, [r["ns"] for r in L], "Lagrangian M, C, g, τ (C)", "d-", "lagrangian_ns")
    ax.set(title="time per call", xlabel="N (DOF)", ylabel="ns")
    ax = axes[1]
    line(ax, n, [r["controller_step_instructions"] for r in v], "VDC controller step", "o-",
         "vdc_controller_step_instructions")
    line(ax, n, [r["inverse_dynamics_instructions"] for r in v], "VDC inverse dynamics", "s-",
         "vdc_inverse_dynamics_instructions")
    line(ax, nl, [r["instructions"] for r in L], "Lagrangian M, C, g, τ", "d-", "lagrangian_instructions")
    ax.set(title="instructions per call (callgrind)", xlabel="N (DOF)", ylabel="instructions")
    ax = axes[2]
    line(ax, n, [r["codegen_s"] for r in v], "VDC codegen", "o-", "vdc_codegen_s")
    line(ax, n, [r["c_compile_s"] for r in v], "VDC C compile", "o--", "vdc_c_compile_s")
    line(ax, nl, [r["codegen_s"] for r in L], "Lagrangian codegen", "d-", "lagrangian_codegen_s")
    line(ax, nl, [r["c_compile_s"] for r in L], "Lagrangian C compile", "d--", "lagrangian_c_compile_s")
    ax.set(title="build time", xlabel="N (DOF)", ylabel="s")
    from matplotlib.ticker import FixedLocator, NullFormatter, NullLocator
    for ax in axes:
        ax.set_xscale("log", base=2)
        ax.set_yscale("log", base=10)
        ax.xaxis.set_major_locator(FixedLocator(n))
        ax.xaxis.set_minor_locator(NullLocator())
        ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda x, _: f"{x:g}"))
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"vdcgen scaling on random non-planar chains (Lagrangian stops: {res['lagrangian_stopped']})",
                 fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
