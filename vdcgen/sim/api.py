"""Public entry points: `simulate` (one scenario) and `run_demo` (all scenarios + report)."""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..output_paths import atomic_write, carry_foreign, check_owned, claim_dir, replace_dir, write_marker
from ..resources import SPECS_DIR
from ..spec import load_spec
from ..logs import check_log_path, write_log
from .loop import run
from .replay import KeptBuilder, recorded
from .plot_process import Plotter        # vdcgen.sim.plots (matplotlib) is imported where it draws
from .scenario import Scenario, list_scenarios, load_scenario
from . import tables
from .summary import analyse, json_text, save_timeseries

DEFAULT_SPEC = SPECS_DIR / "hydraulic_2dof.yaml"

PAPER = {
    "free-space": "max Cartesian error (not given numerically); target < 5 mm",
    "collision-1s": "collision speed −0.52 m/s, force limited near −2.8 kN",
    "collision-3s": "collision speed −0.26 m/s, force limited near −2.8 kN",
    "collision-5s": "collision speed −0.18 m/s, force limited near −2.8 kN",
    "impedance-1": "X error < 4 mm, max abs(Gf_y − (P-40)) = 136 N, collision ≈ −0.22 m/s",
    "impedance-2": "X error < 4 mm, max abs(Gf_y − (P-40)) = 170 N, collision ≈ −0.27 m/s",
    "impedance-3": "X error < 4 mm, max abs(Gf_y − (P-40)) = 146 N, collision ≈ −0.28 m/s",
    "impedance-1-payload": "(issue) as impedance-1 with the payload 30 % off, adaptation on",
    "impedance-2-payload": "(issue) as impedance-2 with the payload 30 % off, adaptation on",
    "impedance-3-payload": "(issue) as impedance-3 with the payload 30 % off, adaptation on",
    "impedance-1-estimated": "the paper's sensing: force estimated from pressures (Fig. 7: 136 N, the estimate's deviation)",
    "impedance-2-estimated": "the paper's method: force estimated from pressures (Fig. 8: 170 N)",
    "impedance-3-estimated": "the paper's sensing: force estimated from pressures (Fig. 9: 146 N, the estimate's deviation)",
    "collision-1s-estimated": "the paper's sensing (Fig. 5): collision speed −0.52 m/s",
    "collision-3s-estimated": "the paper's sensing (Fig. 5): collision speed −0.26 m/s",
    "collision-5s-estimated": "the paper's sensing (Fig. 5): collision speed −0.18 m/s",
    "impedance-2-estimated-dynamic": "beyond the paper: the estimate with the model's dynamics and friction removed (E-31)",
    "impedance-1-estimated-friction": "beyond the paper: (E-31), the creep friction read from a valve dither (E-63); issue 23 target ≤ 300 N true-force deviation",
    "impedance-2-estimated-friction": "beyond the paper: (E-31), the creep friction read from a valve dither (E-63); issue 23 target ≤ 300 N true-force deviation",
    "impedance-3-estimated-friction": "beyond the paper: (E-31), the creep friction read from a valve dither (E-63); issue 23 target ≤ 300 N true-force deviation",
    "soak": "(not in the paper) no NaN, bounded pressures over 60 s",
    "free-space-6d": "(issue 12) 6-D free-space tracking: position < 1 mm, orientation < 0.01 rad",
    "press-table": "(issue 12) pressing a table with the force path: max (P-40) deviation < 2 % of the plateau",
    "slide-table": "(issue 12, no target) pressing while sliding: the table's friction through the velocity loop",
}

# issue 5 targets, checked per scenario kind in the report
TARGETS = ("impedance: max X error < 4 mm and max abs(Gf_y − (P-40)) < 100 N in the window; "
           "collision: steady force within 10 % of the (P-30) equilibrium K_d,y k/(K_d,y + k)·(desired penetration), peak < 1.5× that; "
           "free space: max Cartesian error < 5 mm; impedance-2: real-time factor ≥ 10")


def targets(name: str, s: dict) -> list[tuple[str, float, float]]:
    """(label, value, limit) of the issue-5 (and later issues') targets that apply to scenario `name`:
    met when value < limit. A yes/no target is 0 (met) or 1 against 0.5; a missing value is inf."""
    def v(x):
        return float(x) if x is not None else float("inf")
    out = []
    if name.startswith("impedance"):
        out.append(("X < 4 mm", v(s["max_x_error_m"]), 4e-3))
        out.append(("(P-40) < 100 N", v(s.get("max_force_deviation_N")), 100.0))
    if "settle_error_frac" in s:
        out.append(("settle ±10 %", abs(v(s["settle_error_frac"])), 0.10 + 1e-15))
        out.append(("overshoot < 50 %", v(s["overshoot_frac"]), 0.50))
    if name.endswith("-6d"):                 # issue 12: the 6-D free-space tracking
        out.append(("position < 1 mm", v(s["max_cartesian_error_m"]), 1e-3))
        out.append(("orientation < 0.01 rad", v(s.get("max_orientation_error_rad") or 0.0), 0.01))
    elif name in ("free-move", "slew-stop"):   # issue 21: the timber crane's 3-D slews
        if name == "free-move":
            out.append(("Cartesian < 10 mm", v(s["max_cartesian_error_m"]), 10e-3))
        out.append(("not oscillating", float(bool(s["oscillating"])), 0.5))
        out.append(("fault-free", float(s["controller_faults"] != 0), 0.5))
    elif s.get("plane") is None:
        out.append(("Cartesian < 5 mm", v(s["max_cartesian_error_m"]), 5e-3))
    if name == "press-table":                # issue 12: (P-40) along the table's normal
        dev, steady = s.get("max_force_deviation_N"), abs(s.get("steady_contact_force_N") or 0.0)
        out.append(("(P-40) < 2 % of steady", v(dev) / steady if steady > 0 else float("inf"), 0.02))
    if name == "log-press":                  # issue 21: the grapple presses a log with Gf_d
        want, steady = s.get("plateau_prediction_N"), s.get("steady_contact_force_N")
        out.append(("(P-30) force within 5 %", abs(v(steady) - v(want)) / abs(v(want)) if want else float("inf"), 0.05))
    if name == "impedance-2":
        out.append(("RT ≥ 10", 10.0 / max(s.get("realtime_factor") or 0.0, 1e-300), 1.0 + 1e-15))
    return out


WALL_CLOCK = ("RT ≥ 10",)     # the targets the run's wall time decides (the machine's load, the loop), not its numbers


def target_checks(name: str, s: dict) -> list[tuple[str, bool]]:
    """(label, met) of the targets that apply to scenario `name` (`targets`)."""
    return [(label, value < limit) for label, value, limit in targets(name, s)]


MARKER = "outputs.json"     # lists what simulate / demo wrote in their directories (vdcgen.output_paths)
RUN_OUTPUTS = ("generated", "summary.json", "timeseries.npz", "tracking.png", "joints.png", "hydraulics.png")
DEMO_OUTPUTS = ("README.md", "fig5_collisions.png", "study.json")
# and one directory <spec>/ per other shipped spec (vdcgen.sim.demo), each with a scenario directory per run


def _simulate(spec_path, scenario, out_dir, progress, plots=True, force=False, real="double", log_out=None):
    """One run into a temporary sibling of `out_dir`, swapped in when it is complete (as compile
    does: output_paths.replace_dir), so a failure (a full disk, a kill) leaves the previous output
    whole. With `force`, entries vdcgen did not write are carried into the new directory. `real`:
    the type the controller step computes in (vdcgen.sim.loop.run), the plant double. `log_out`:
    also the run's log (vdcgen.logs), written after the swap."""
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario, spec_path)
    out = Path(out_dir)
    check_owned(out, MARKER, force, hint="use --force to write into it anyway")    # before the run
    builder = None
    if log_out is not None:
        check_log_path(log_out)
        if sc.retunes:
            raise sc.error("retune", "changes the step's params during the run, which a log does not carry",
                           "a scenario without retune for --log-out (vdcgen replay runs the spec's params)")
        builder = KeptBuilder(real)
    progress(f"simulating {sc.name} ({sc.duration:g} s) with {spec_path}" + (f", the controller in {real}"
                                                                            if real != "double" else ""))
    plotter = Plotter() if plots else None     # forked now: it imports matplotlib during the build
    done = {}

    def build(tmp: Path) -> None:
        write_marker(tmp, MARKER, RUN_OUTPUTS)
        if force:
            carry_foreign(out, tmp, MARKER, RUN_OUTPUTS)
        def final(path: str) -> str:               # a path in `tmp` as it is named after the swap
            return path.replace(str(tmp), str(out))
        rec, info = run(spec_path, sc, tmp / "generated", lambda msg: progress(final(msg)),
                        before_loop=plotter and plotter.ready, real=real, builder=builder)
        run_sc = info.pop("scenario")              # bound to the spec's task axes and gravity
        if plots:
            plotter.start(rec, tmp, info)          # joints.png, hydraulics.png drawn during the analysis
        s = analyse(rec, info, run_sc)
        s["controller_spec"] = final(str(info["controller_spec"]))
        atomic_write(tmp / "summary.json", json_text(s))
        save_timeseries(rec, tmp / "timeseries.npz")
        if plots:
            plotter.plot_run(rec, s, run_sc, tmp, info)
        done.update(rec=rec, s=s, sc=run_sc, info=info)

    try:
        replace_dir(out, build, MARKER, force)
    finally:
        if plotter is not None:
            plotter.close()
    s = done["s"]
    if log_out is not None:
        model = builder.built[0]
        write_log(log_out, model, log_series(done["rec"], done["info"], model),
                  {"generator": f"vdcgen simulate {sc.name}", "spec": model.name,
                   "controller_spec_sha256": model.spec.source_sha256, "sample_time": model.spec.sample_time,
                   "u": "the command the step output at t, before the scenario's delay"})
        progress(f"  log: {log_out}")
    progress(f"  done: {s['simulated_s']:.2f} s simulated in {s['wall_s']:.1f} s "
             f"(×{s['realtime_factor'] or 0:.2f} real time) → {out}/summary.json")
    return done["rec"], s, done["sc"]


def simulate(spec_path, scenario_name_or_path, out_dir, progress=print, force=False, real="double",
             log_out=None) -> dict:
    """Simulate one scenario; writes summary.json, timeseries.npz, tracking.png, hydraulics.png
    into out_dir and returns the summary dict. out_dir must be absent, empty or a previous
    simulate output (its outputs.json lists every entry), unless `force`. `real` ("double",
    "float"): the C type of the controller step (vdcgen compile --real); the plant stays double;
    summary.json's `controller_real` says which ran. `log_out` (FILE.csv or FILE.npz): also the
    run's log, vdcgen.logs's format (what `vdcgen replay` reads)."""
    return _simulate(spec_path, scenario_name_or_path, out_dir, progress, force=force, real=real, log_out=log_out)[1]


def log_series(rec: dict, info: dict, model) -> dict:
    """A run's log (vdcgen.logs): the step's inputs as it read them (vdcgen.sim.replay.recorded),
    t, and the command u it output (the controller's joints, before the delay) and its fault code."""
    series = dict(recorded(rec, info).series)
    series.pop("params")
    series.update(t=rec["t"], u=np.asarray(rec["u"])[:, info["controlled"]], fault=rec["fault"])
    return series


def run_demo(out_dir="report", spec_path=None, scenarios=None, progress=print, force=False,
             study: bool = True, specs=None) -> Path:
    """Run every scenario (or `scenarios`) of the rig, write <out_dir>/<scenario>/… and
    <out_dir>/README.md; then every other spec of `specs` (default: every shipped spec,
    vdcgen.sim.demo.SHIPPED) into <out_dir>/<spec>/<scenario>/ with a section of the README each.
    spec_path=False leaves out the rig's section (the paper's experiments need cylinders).

    out_dir is shared with other commands (make demo puts check.md there): only README.md and
    the figure must be absent or vdcgen's; each <scenario>/ follows the simulate rule."""
    from . import demo
    rig_section = spec_path is not False
    spec_path = Path(spec_path) if spec_path else DEFAULT_SPEC
    out = Path(out_dir)
    names = (scenarios or list_scenarios(spec_path)) if rig_section else []
    others = demo.other_specs(specs, spec_path if rig_section else None)
    check_owned(out, MARKER, force, DEMO_OUTPUTS, "use --force to overwrite it")
    for d in [out / name for name in names] + demo.run_dirs(out, others):   # fail now, not after minutes
        check_owned(d, MARKER, force, hint="use --force to write into it anyway")
    claim_dir(out, MARKER, DEMO_OUTPUTS, force, exclusive=False)
    runs, t0 = [], time.perf_counter()
    for name in names:
        runs.append(_simulate(spec_path, name, out / name, progress, force=force))
    from .plots import plot_collisions
    fig5 = plot_collisions(runs, out)
    lines = ["# vdcgen closed-loop simulation report", "",
             f"Spec: `{spec_path.name}`. Controller: the generated C `*_controller_step`, "
             f"Ts = {load_spec(spec_path).sample_time * 1e3:g} ms, ZOH. "
             f"Plant: the Pinocchio model's rigid-body dynamics + vdcgen.plant's actuators, compiled to C "
             f"(vdcgen.plant.compiled, checked against the Python plant), each scenario's integrator and "
             f"substep (summary.json `integrator`, `substep_s`; docs/simulation.md, Integrator). "
             f"Total wall time {time.perf_counter() - t0:.0f} s.", ""]
    lines += tables.results_table([(sc.name, s) for rec, s, sc in runs])
    by_name = {sc.name: s for rec, s, sc in runs}
    if any(e in by_name for e in tables.EXPERIMENTS):
        lines += ["", "### The paper's experiments, side by side", "", *tables.paper_table(by_name), "",
                  tables.PAPER_TABLE_NOTE]
    lines += ["", f"Targets (issue 5): {TARGETS}.", "",
              "(P-40) window: every in-contact sample at least `force_window_delay` (0.5 s) after the start "
              "of its contact episode (bounces shorter than 50 ms do not start a new episode). Gf is the "
              "force the manipulator exerts on the environment (negative = pressing down). Max Cart. err "
              "includes Y, which in contact is the impedance's intended offset. The controller runs with a "
              "one-sample computation delay; see docs/simulation.md for the tuning and for the targets "
              "this rig cannot meet.", "",
              "Oscillating: the valve command u or the normal force Gf_y keeps a high-frequency rms (2 Hz to "
              "the 167 Hz Nyquist rate) of at least 0.05 of full command or 50 N for 1 s, where the reference "
              "is steady-ish and (force) in contact away from touch-down and lift-off; the figures are those "
              "sustained levels, the worst valve's first (docs/simulation.md, Oscillation).", "",
              *tables.rendered_impedance_table(s for _, s, _ in runs)]
    if not rig_section:
        lines = ["# vdcgen closed-loop simulation report", ""]
    if fig5:
        lines += [f"![collisions]({fig5.name})", ""]
    if study and rig_section:
        lines += _stiffness_study(spec_path, out, progress, force)
    for rec, s, sc in runs:
        lines += [f"## {sc.name}", "", sc.description, "", f"![{sc.name}]({sc.name}/tracking.png)",
                  f"![{sc.name} hydraulics]({sc.name}/hydraulics.png)", ""]
    for other, other_names in others:
        lines += demo.spec_section(other, other_names, out, progress, force)
    readme = out / "README.md"
    atomic_write(readme, "\n".join(lines) + "\n")
    progress(f"report: {readme}")
    return readme


def _stiffness_study(spec_path, out: Path, progress, force: bool) -> list[str]:
    """The (P-40) table against k, paper's controller beside vdcgen's, and the zwidth map of impedance-2."""
    from ..analysis.api import zwidth
    from .study import run_study, study_markdown
    progress("stiffness study: the three impedance cases at k = 1e4 ... 1e6, two controllers")
    st = run_study(spec_path, out / "study-generated", progress)
    atomic_write(out / "study.json", json_text(st))
    zw = out / "zwidth-impedance-2"
    zwidth(spec_path, "impedance-2", zw, plane_points=5, force=force, progress=lambda *a: None)
    return study_markdown(st) + [
        "The linearised sampled loop of impedance-2 (vdcgen zwidth, docs/zwidth.md): spectral radius "
        "against k, and the stable (D_d,y, K_d,y) region at the scenario's k.", "",
        f"![spectral radius]({zw.name}/spectral_radius.png)", f"![Z-width plane]({zw.name}/plane.png)", ""]
