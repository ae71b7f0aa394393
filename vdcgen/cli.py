"""One thin entry point: each subcommand calls the library and formats its result.

Exit codes: 0 success, 1 a condition failed or an internal error, 2 bad input (including an
output path that is the wrong kind, cannot be written or holds files vdcgen did not write),
141 (128 + SIGPIPE, as `cat` would) when stdout is a pipe closed early, e.g. `vdcgen … | head`.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from functools import partial
from pathlib import Path

from . import __version__
from .errors import SpecError, VdcgenError
from .resources import spec_file


def _load(path: str):
    from .spec import load_spec
    spec = load_spec(path)          # a bad spec: exit 2 before CasADi and SymPy are loaded
    from .model import Model
    return Model(spec)


def _spec(arg: str) -> str:
    """A SPEC argument: a path, or a shipped spec's name (vdcgen.resources.spec_file; exit 2 if neither)."""
    return str(spec_file(arg))


SPEC = {"type": _spec, "metavar": "SPEC", "help": "a spec YAML file, or a shipped spec's name (vdcgen list)"}


def _one_line(text: str, width: int) -> str:
    """`text` cut at a word to at most `width` characters, with '…' when cut."""
    if len(text) <= width:
        return text
    return text[:width - 1].rsplit(" ", 1)[0].rstrip(",;:") + "…"


def cmd_list(args) -> int:
    from .catalog import catalog
    c = catalog()
    if args.json:
        import json
        print(json.dumps(c, indent=2, ensure_ascii=False))
        return 0
    w = {kind: max((len(e["name"]) for e in c[kind]), default=0) + 2 for kind in ("specs", "scenarios", "studies")}
    print(f"specs in {c['folder']} (a SPEC argument takes the name):")
    for e in c["specs"]:
        print(f"  {e['name']:<{w['specs']}}{_one_line(e['description'], 100)} ({e['facts']})")
    print("\nscenarios (--scenario NAME: the spec's own folder first, then the shared one; for: the shipped specs "
          "that find it by that name and whose task has as many axes as its start):")
    group = None
    for e in c["scenarios"]:
        if e["group"] != group:
            group = e["group"]
            print("  " + ("shared, in scenarios/" if group == "shared" else f"the set {group} in scenarios/{group}"
                          if group.endswith("/") else f"{group}'s own, in scenarios/{group}/"))
        print(f"    {e['name']:<{w['scenarios']}}for {', '.join(e['for']) or 'no shipped spec'}: "
              f"{_one_line(e['description'], 100)}")
    print("\nstudies in sweeps/ (vdcgen sweep SPEC NAME):")
    for e in c["studies"]:
        print(f"  {e['name']:<{w['studies']}}{_one_line(e['description'], 100)}")
    return 0


def cmd_validate(args) -> int:
    import json
    docs = []
    for path in args.spec:
        t0 = time.perf_counter()
        model = _load(path)
        if model.spec.retune.gains:         # the box's entry counts and the spec's values inside it
            from .controller.params import retune_box
            retune_box(model)
        dt = time.perf_counter() - t0
        if args.json:
            docs.append({**model.summary_data(), "valid": True, "validate_ms": round(dt * 1e3, 1)})
            continue
        print(model.summary())
        print(f"ok: {path} is valid ({dt * 1e3:.0f} ms)")
    if args.json:
        print(json.dumps(docs if len(docs) > 1 else docs[0], indent=2))
    return 0


def cmd_graph(args) -> int:
    from .output_paths import atomic_write, check_file_path
    model = _load(args.spec)
    out = args.output or str(Path("build") / f"{model.name}.dot")
    check_file_path(out, "the DOT graph")
    print(f"simple oriented graph of {model.name}:")
    print(model.graph.to_text())
    atomic_write(out, model.graph.to_dot(model.name), "the DOT graph")
    print(f"wrote {out} (render with: dot -Tpng {out} -o {Path(out).with_suffix('.png')})")
    return 0


def _check_compile_output(spec, args) -> None:
    """compile's emit configuration and output directory, checked (exit 2) before the retune box
    is verified."""
    from .emit.config import check_representable, resolve
    from .emit.writer import MANIFEST
    from .output_paths import check_owned, probe_writable
    cfg = resolve(spec, args.inline, args.real, args.target, args.footprint)    # the spec's emit: section
    if cfg.real != "double":
        check_representable(spec, cfg.scalar)
    out = Path(args.output) if args.output else Path("generated") / spec.name
    check_owned(out, MANIFEST, args.force)
    probe_writable(out)


def _retune_verified(spec_path, check_output=lambda spec: None) -> bool:
    """The spec's retune box verified (vdcgen.analysis.retune), or its failing point on stderr;
    `check_output(spec)` first, so that a bad output path is one line before minutes of work.
    A spec without a `retune:` section imports nothing of the analysis."""
    from .spec import load_spec
    spec = load_spec(spec_path)
    if not spec.retune.gains:
        return True
    check_output(spec)
    from .analysis.retune import box_failure
    err = partial(print, file=sys.stderr)
    failure = box_failure(spec_path, progress=err, warn=err)
    if failure:
        err(failure)
    return failure is None


def cmd_compile(args) -> int:
    from .emit import compile_spec
    t0 = time.perf_counter()
    if not _retune_verified(args.spec, lambda spec: _check_compile_output(spec, args)):
        return 1
    quiet = (lambda *a: None) if args.json else print
    out, timings = compile_spec(args.spec, args.output, progress=quiet, force=args.force,
                                options={"inline": args.inline, "real": args.real, "target": args.target,
                                         "footprint": args.footprint})
    if args.json:
        import json
        manifest = json.loads((Path(out) / "manifest.json").read_text(encoding="utf-8"))
        print(json.dumps({"output": str(out), "files": manifest["files"], "seconds": round(time.perf_counter() - t0, 3),
                          **{k: timings[k] for k in ("symbolic_s", "codegen_s", "c_lines", "composition")}}, indent=2))
        return 0
    print(f"wrote {out}/ in {time.perf_counter() - t0:.2f} s "
          f"(symbolic {timings['symbolic_s']:.2f} s, codegen {timings['codegen_s']:.2f} s, "
          f"{timings['c_lines']} C lines)")
    return 0


def cmd_check(args) -> int:
    from .check import cli_check
    return cli_check(args.spec, json_out=args.json, report_path=args.report, scenario=args.scenario,
                     remedies=not args.no_remedy)


def _oscillation_warning(s: dict, out: str) -> str:
    """One line on a run that oscillates (vdcgen.sim.oscillation)."""
    force = "—" if s["force_hf_rms_N"] is None else f"{s['force_hf_rms_N']:.0f} N"
    return (f"warning: {s['scenario']}: sustained {s['oscillation_hz']:.1f} Hz oscillation (HF rms: valve "
            f"{s['valve_hf_rms'] or 0:.3f}, force {force}); {out}/summary.json has \"oscillating\": true")


def cmd_simulate(args) -> int:
    from .sim import load_scenario
    scenario = load_scenario(args.scenario, args.spec)   # a bad scenario: exit 2 before anything is loaded
    from .sim import simulate
    from .sim.summary import json_text
    out = args.out or str(Path("build") / "sim" / Path(args.scenario).stem)
    summary = simulate(args.spec, scenario, out, force=args.force, real=args.real, log_out=args.log_out)
    print(json_text(summary))
    print(f"wrote {out}/")
    if summary.get("oscillating"):   # reported, not a failure: the run itself is valid
        print(_oscillation_warning(summary, out), file=sys.stderr)
    if not summary["finite"]:   # a diverged run is a failed run, whatever it wrote
        print(f"error: {summary['scenario']}: the simulation went non-finite at t = {summary['simulated_s']:.4g} s "
              f"and stopped; {out}/summary.json has \"finite\": false", file=sys.stderr)
        return 1
    from .sim.response import unexplained_message
    faulted = unexplained_message(summary, out)
    if faulted:                 # the controller stopped the machine for no injected reason: a failed run
        print(faulted, file=sys.stderr)
        return 1
    return 0


def cmd_replay(args) -> int:
    from .sim import load_scenario
    scenario = load_scenario(args.scenario, args.spec) if args.scenario else None
    from .replay import replay_log
    out = args.output or str(Path("build") / "replay" / Path(args.log).stem)
    r = replay_log(args.spec, args.log, out, scenario, force=args.force, real=args.real)
    if "commands" in r:
        worst = max(r["commands"], key=lambda c: c["max_du_full_scale"])
        print(f"max abs(du)/full scale {worst['max_du_full_scale']:.3g} (u[{worst['joint']}] at t = "
              f"{worst['at_s']:.4g} s); bit for bit: {'yes' if r['bit_for_bit'] else 'no'}")
    print(f"replayed faults at {int((r['fault'] != 0).sum())} of {r['samples']} samples; wrote {out}/report.md")
    logged = r["log_meta"].get("controller_spec_sha256")
    if logged and logged != r["spec_sha256"]:
        print(f"warning: {args.log} was written by another controller spec (sha256 {str(logged)[:12]}, this one "
              f"{r['spec_sha256'][:12]}; a simulate log replays with its --scenario)", file=sys.stderr)
    return 0


def _stiffness(text: str, option: str) -> float:
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not 0 < v < float("inf"):
        raise SpecError("command line", option, f"is {text!r}", "a stiffness in N/m greater than 0")
    return v


def _k_range(text: str) -> tuple[float, float]:
    parts = text.split(":")
    lo, hi = (_stiffness(v, "--k") for v in parts) if len(parts) == 2 else (0.0, 0.0)
    if not 0 < lo < hi:
        raise SpecError("command line", "--k", f"is {text!r}", "MIN:MAX, two stiffnesses in N/m with 0 < MIN < MAX")
    return lo, hi


def _count(text: str, option: str, lo: int, hi: int) -> int:
    if not (text.isdigit() and lo <= int(text) <= hi):
        raise SpecError("command line", option, f"is {text!r}", f"a whole number from {lo} to {hi}")
    return int(text)


def cmd_zwidth(args) -> int:
    k_range = _k_range(args.k) if args.k is not None else None
    points = _count(args.points, "--points", 1, 200) if args.points is not None else None
    plane_points = _count(args.plane_points, "--plane-points", 0, 25)
    plane_k = _stiffness(args.plane_k, "--plane-k") if args.plane_k is not None else None
    from .analysis.api import zwidth
    from .analysis.report import map_text
    m = zwidth(args.spec, args.scenario, args.out, k_range, points, args.json, plane_k, plane_points, args.force)
    print(map_text(m), end="")
    if m.boundary.mostly_unsolved:                 # not a stability verdict (docs/zwidth.md, The map)
        print(f"error: {m.boundary.headline()}", file=sys.stderr)
        return 1
    return 0


def _positive(text: str, option: str, lo: float = 0.0, hi: float = float("inf")) -> float:
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not lo < v < hi:
        raise SpecError("command line", option, f"is {text!r}", f"a number greater than {lo:g}"
                        + (f" and less than {hi:g}" if hi < float("inf") else ""))
    return v


def cmd_excite(args) -> int:
    from .identify.trajectory import MAX_DURATION
    duration = _positive(args.duration, "--duration", 0.0, MAX_DURATION - 1.0)
    harmonics = _count(args.harmonics, "--harmonics", 1, 50)
    seed = _count(args.seed, "--seed", 0, 2 ** 32 - 1)
    floor = _positive(args.floor, "--floor", float("-inf")) if args.floor is not None else None
    from .output_paths import check_file_path
    check_file_path(args.output, "the trajectory")           # before the optimisation
    from .spec import load_spec
    spec = load_spec(args.spec)
    from .sim.preflight import check_simulable
    check_simulable(spec)                                    # the scenario drives its contact frame
    from .model import Model
    from .identify.excite import excite
    from .identify.trajectory import write
    model = Model(spec)
    ex = excite(model, duration, harmonics, seed, floor)
    out = write(args.output, model, ex, Path(args.spec).stem)
    print(f"{ex.base.rank} base parameters; condition number {ex.cond_initial:.4g} -> {ex.cond:.4g} "
          f"({ex.iterations} iterations, {ex.seconds:.1f} s)")
    print(f"wrote {out}")
    return 0


def cmd_tune(args) -> int:
    k_range = _k_range(args.k) if args.k is not None else None
    points = _count(args.points, "--points", 1, 25)
    span = _positive(args.span, "--span", 1.0, 1e3)
    target = _positive(args.target, "--target", 0.0, 1.0)
    bandwidth = _positive(args.bandwidth, "--bandwidth") if args.bandwidth is not None else None
    evals = _count(args.max_evals, "--max-evals", 1, 10000)
    names = [n.strip() for n in args.tunables.split(",") if n.strip()] if args.tunables else None
    from .tune.api import tune
    res = tune(args.spec, args.output, args.scenario or (), k_range, points, names, span, bandwidth, target,
               evals, args.report, args.force, track=not args.no_tracking)
    for k, a, b in res.changes:
        print(f"{k}: {a} -> {b}")
    if not res.changes:
        print("no key changed")
    from .analysis.margin import worst
    print(f"least margin: {worst(res.before).margin:.3f} -> {worst(res.after).margin:.3f}; "
          + "; ".join(f"check {s}: {'holds' if h else 'FAILS'}" for s, (h, _) in res.checks.items()))
    print(f"wrote {res.output}")
    return 0 if res.ok else 1


def cmd_sweep(args) -> int:
    workers = _count(args.workers, "--workers", 1, 4096) if args.workers is not None else None
    from .sweep.spec import load_sweep
    load_sweep(args.sweep, args.spec)             # a bad sweep file: exit 2 before dask is loaded
    from .sweep import sweep
    from .sweep.report import fmt
    res = sweep(args.spec, args.sweep, args.out, args.scheduler, workers, args.force)
    head = res.headline
    print(f"wrote {res.out}/ ({head['points']} points: {res.skipped} from an earlier run, {res.ran} run)")
    print("status: " + ", ".join(f"{n} {s}" for s, n in head["status"].items()))
    for key in ("oscillating_fraction", "loop_stable_fraction"):
        if head[key] is not None:
            print(f"{key.replace('_', ' ')}: {head[key]:.3f}")
    for m, st in head["metrics"].items():
        if st:
            print(f"{m}: median {fmt(m, st['median'])}, p90 {fmt(m, st['p90'])}, max {fmt(m, st['max'])}"
                  f"{' (mm)' if m.endswith('_m') else ''} over {st['n']} points")
    bad = head["status"]["failed"] + head["status"]["lost"]
    if bad:
        print(f"error: {bad} of {head['points']} points failed; {res.out}/results.csv has their errors",
              file=sys.stderr)
        return 1
    return 0


def cmd_demo(args) -> int:
    from .sim import run_demo
    rig = None                        # the default rig
    if args.spec:                     # the paper's experiments need cylinders: the first hydraulic spec, or none
        rig = next((p for p in args.spec if any(j.actuator is not None and j.actuator.pressures
                                                for j in _load(p).joints)), False)
    print(f"wrote {run_demo(args.out, rig, force=args.force, study=not args.no_study, specs=args.spec)}")
    return 0


def cmd_export_fmu(args) -> int:
    from .emit.fmu import export_fmu
    from .output_paths import check_file_path
    from .emit.config import check_representable, resolve

    def real(spec) -> str:                    # the board's type (the spec's emit:), on the host
        cfg = resolve(spec, real=args.real, footprint=False)
        if cfg.real != "double":
            check_representable(spec, cfg.scalar)
        return cfg.real

    def check(spec) -> None:
        real(spec)
        check_file_path(args.output, "the FMU")
    if not _retune_verified(args.spec, check):
        return 1
    model = _load(args.spec)
    export_fmu(model, Path(args.output), real=real(model.spec))
    return 0


def cmd_import_urdf(args) -> int:
    from .urdf import import_urdf_file
    t0 = time.perf_counter()
    res = import_urdf_file(args.urdf, args.output, name=args.name, sample_time=args.sample_time,
                           check=not args.no_check)
    for note in res.notes:
        print(f"note: {note}")
    if res.check_error is not None:
        print(f"checked: inverse dynamics equal pinocchio.rnea on the URDF model at 20 random states "
              f"(max relative error {res.check_error:.2g})")
    print(f"wrote {args.output}: spec '{res.name}', {res.n_dof} moving joints, ideal actuators "
          f"({time.perf_counter() - t0:.2f} s)")
    return 0


EXAMPLES = {
    None: "vdcgen list                                  # the shipped specs, scenarios and studies by name\n"
          "  vdcgen validate hydraulic_2dof                # a shipped spec by name, or a file:\n"
          "  vdcgen validate specs/hydraulic_2dof.yaml\n  vdcgen compile specs/hydraulic_2dof.yaml -o fw/\n"
          "  vdcgen check specs/hydraulic_2dof.yaml --scenario impedance-2\n"
          "  vdcgen simulate specs/hydraulic_2dof.yaml --scenario impedance-2 --out build/i2",
    "list": "vdcgen list                    # every shipped spec, scenario and study, by name\n"
            "  vdcgen list --json | python -m json.tool",
    "validate": "vdcgen validate hydraulic_2dof specs/crane_3dof.yaml  # a shipped spec's name, or a file\n"
                "  vdcgen validate --json specs/serial_6dof.yaml",
    "graph": "vdcgen graph specs/hydraulic_2dof.yaml -o build/rig.dot && dot -Tpng build/rig.dot -o build/rig.png",
    "compile": "vdcgen compile specs/hydraulic_2dof.yaml              # writes generated/hydraulic_2dof/\n"
               "  vdcgen compile specs/hydraulic_2dof.yaml -o fw/ --json  # the files written, as JSON\n"
               "  cmake -S fw -B fw/build && cmake --build fw/build        # the library and the example",
    "check": "vdcgen check specs/hydraulic_2dof.yaml --report report/check.md\n"
             "  vdcgen check hydraulic_2dof --scenario impedance-2 --json",
    "simulate": "vdcgen simulate specs/hydraulic_2dof.yaml --scenario impedance-2 --out build/i2\n"
                "  vdcgen simulate specs/crane_3dof.yaml --scenario my-scenario.yaml --out build/mine --force",
    "replay": "vdcgen simulate hydraulic_2dof --scenario impedance-2 --out build/i2 --log-out build/i2.csv\n"
              "  vdcgen replay hydraulic_2dof build/i2.csv --scenario impedance-2 -o build/i2-replay",
    "excite": "vdcgen excite hydraulic_2dof -o build/excite.yaml --duration 10 --floor -1.5\n"
              "  vdcgen simulate hydraulic_2dof --scenario build/excite.yaml --out build/excite",
    "tune": "vdcgen tune specs/hydraulic_2dof.yaml --scenario impedance-2-estimated -o tuned.yaml\n"
            "  vdcgen tune serial_6dof --scenario press-table --k 1e3:1e7 --points 5 -o arm.yaml",
    "zwidth": "vdcgen zwidth specs/hydraulic_2dof.yaml --scenario impedance-2 --out build/zw --json zw.json\n"
              "  vdcgen zwidth specs/hydraulic_2dof.yaml --scenario impedance-1 --k 1e4:1e6 --points 9 --plane-points 0",
    "sweep": "vdcgen sweep specs/hydraulic_2dof.yaml specs/sweeps/stiffness-filter.yaml --out build/sf\n"
             "  vdcgen sweep specs/hydraulic_2dof.yaml robustness --out build/rb "
             "--scheduler tcp://HOST:8786 --workers 8",
    "demo": "vdcgen demo --out report            # every scenario, the stiffness study, report/README.md",
    "export-fmu": "vdcgen export-fmu specs/hydraulic_2dof.yaml -o rig.fmu && python -m fmpy info rig.fmu",
    "import-urdf": "vdcgen import-urdf robot.urdf -o specs/robot.yaml --name robot --sample-time 0.001",
}


def _examples(command=None) -> str:
    return "examples:\n  " + EXAMPLES[command]


def _command(sub, name: str, **kw) -> argparse.ArgumentParser:
    """A subcommand whose --help ends with examples."""
    return sub.add_parser(name, epilog=_examples(name), formatter_class=argparse.RawDescriptionHelpFormatter, **kw)


def build_parser() -> argparse.ArgumentParser:
    fmt = argparse.RawDescriptionHelpFormatter
    p = argparse.ArgumentParser(prog="vdcgen", description="Virtual Decomposition Control generator",
                                epilog=_examples(), formatter_class=fmt)
    p.add_argument("--version", action="version", version=f"vdcgen {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    n = _command(sub, "list", help="the shipped specs, scenarios and design studies, by name")
    n.add_argument("--json", action="store_true", help="print them as JSON (with each file and full description)")
    n.set_defaults(func=cmd_list)
    v = _command(sub, "validate", help="validate specs and print a summary")
    v.add_argument("spec", nargs="+", **SPEC)
    v.add_argument("--json", action="store_true", help="print the summary as JSON")
    v.set_defaults(func=cmd_validate)
    g = _command(sub, "graph", help="print the simple oriented graph and write Graphviz DOT")
    g.add_argument("spec", **SPEC)
    g.add_argument("-o", "--output", help="DOT file (default build/<name>.dot)")
    g.set_defaults(func=cmd_graph)
    c = _command(sub, "compile", help="emit CasADi functions, C99 source, header, manifest, example")
    c.add_argument("spec", **SPEC)
    c.add_argument("-o", "--output", help="output directory (default generated/<spec name>/)")
    c.add_argument("--inline", choices=["auto", "always", "never"], default="auto",
                   help="expand whole-machine functions into straight-line code (auto: up to 32 joints, the inverse dynamics up to 64)")
    c.add_argument("--real", choices=["double", "float"], default=None,
                   help="the C type the code computes in (casadi_real; default: the spec's emit.real, else the "
                        "target's); every bound of "
                        "the step follows it (docs/c-api.md, On a microcontroller)")
    c.add_argument("--target", choices=["host", "armhf", "cortex-m4f"], default=None,
                   help="the board: also writes its CMake toolchain file, toolchain-TARGET.cmake (cortex-m4f: "
                        "float by default; default: the spec's emit.target, else host)")
    c.add_argument("--footprint", action=argparse.BooleanOptionalAction, default=None,
                   help="measure the step's stack, code and data on the target with its compiler, into "
                        "manifest.json and the header (default: on a board, not on the host; docs/c-api.md)")
    c.add_argument("--force", action="store_true",
                   help="replace the output directory even if it holds files vdcgen did not write")
    c.add_argument("--json", action="store_true", help="print the output directory and its files as JSON")
    c.set_defaults(func=cmd_compile)
    k = _command(sub, "check", help="symbolic checks of the stability argument (Theorem 1, Lemmas 5-6, Theorem 2)")
    k.add_argument("spec", **SPEC)
    k.add_argument("--json", action="store_true", help="print the report as JSON")
    k.add_argument("--report", metavar="FILE.md", help="also write the report as Markdown")
    k.add_argument("--scenario", help="the plant and environment of the closed-loop item: a name in specs/scenarios/ "
                   "or a scenario file (default: the spec's posture pressing a surface, docs/zwidth.md)")
    k.add_argument("--no-remedy", action="store_true", help="a failing closed_loop item without its sensitivities "
                   "and suggestion (they take up to a minute, docs/check.md)")
    k.set_defaults(func=cmd_check)
    m = _command(sub, "simulate", help="closed loop: the compiled C controller against the hydraulic plant")
    m.add_argument("spec", **SPEC)
    m.add_argument("--scenario", required=True, help="a name in specs/scenarios/ or a scenario file")
    m.add_argument("--out", help="output directory (default build/sim/<scenario>)")
    m.add_argument("--force", action="store_true",
                   help="write into --out even if it holds files vdcgen did not write")
    m.add_argument("--real", choices=["double", "float"], default="double",
                   help="the C type the controller step computes in (vdcgen compile --real; the plant stays double; "
                        "summary.json controller_real)")
    m.add_argument("--log-out", metavar="FILE.csv|FILE.npz", help="also write the run's log: t, the sensors and "
                   "references as the step read them, its commands (docs/identify.md; what vdcgen replay reads)")
    m.set_defaults(func=cmd_simulate)
    r = _command(sub, "replay", help="the generated step on a log's sensors and references: its commands and "
                 "faults beside the logged ones (docs/identify.md)")
    r.add_argument("spec", **SPEC)
    r.add_argument("log", help="the log: FILE.csv or FILE.npz (docs/identify.md, The log format)")
    r.add_argument("-o", "--output", help="output directory (default build/replay/<log name>)")
    r.add_argument("--scenario", help="compile the step with this scenario's spec_overrides, as simulate did")
    r.add_argument("--real", choices=["double", "float"], default="double",
                   help="the type the step computes in (a simulate --real float log: float; default double)")
    r.add_argument("--force", action="store_true", help="write into -o even if it holds files vdcgen did not write")
    r.set_defaults(func=cmd_replay)
    z = _command(sub, "zwidth", help="the sampled loop linearised: stability against contact stiffness (Z-width map)")
    z.add_argument("spec", **SPEC)
    z.add_argument("--scenario", help="a name in specs/scenarios/ or a scenario file (default: the spec's posture "
                   "pressing a surface, docs/zwidth.md)")
    z.add_argument("--k", metavar="MIN:MAX", help="contact stiffness range of the grid in N/m (default 1e3:1e7)")
    z.add_argument("--points", help="points of the log grid (default 25)")
    z.add_argument("--plane-k", metavar="K",
                   help="contact stiffness of the (D_d, K_d) plane on the task axis along the "
                   "contact normal (default: the scenario's)")
    z.add_argument("--plane-points", default="7", help="points per axis of the plane, 0: no plane (default 7)")
    z.add_argument("--json", metavar="FILE", help="also write the map's JSON to FILE")
    z.add_argument("--out", help="output directory (default build/zwidth/<scenario>)")
    z.add_argument("--force", action="store_true", help="write into --out even if it holds files vdcgen did not write")
    z.set_defaults(func=cmd_zwidth)
    x = _command(sub, "excite", help="an excitation trajectory for identifying the base parameters (docs/identify.md)")
    x.add_argument("spec", **SPEC)
    x.add_argument("-o", "--output", required=True, help="the trajectory: a scenario TRAJ.yaml that simulate runs")
    x.add_argument("--duration", default="10", help="the period in s (default 10): the fundamental 2 pi / S")
    x.add_argument("--harmonics", default="5", help="harmonics per joint (default 5)")
    x.add_argument("--seed", default="0", help="the initial guess's seed (default 0): one seed, one trajectory")
    x.add_argument("--floor", metavar="H", help="the least height of {G} along -gravity in base coordinates, m "
                   "(default: none, the joint limits bound the workspace)")
    x.set_defaults(func=cmd_excite)
    t = _command(sub, "tune", help="choose the controller's tunables for the sampled loop's stability margin (docs/tune.md)")
    t.add_argument("spec", **SPEC)
    t.add_argument("--scenario", action="append", help="a scenario to tune for (repeatable; default: the spec's "
                   "pressing case, as check uses)")
    t.add_argument("-o", "--output", required=True, help="the tuned spec to write (replaced if it exists; never the spec)")
    t.add_argument("--k", metavar="MIN:MAX", help="contact stiffness range in N/m (default: the spec's "
                   "contact.stiffness_range)")
    t.add_argument("--points", default="3", help="stiffnesses in that range, log-spaced (default 3)")
    t.add_argument("--tunables", metavar="A,B", help="the tunables to choose (default: the 4 the weakest mode is "
                   "most sensitive to)")
    t.add_argument("--span", default="10", help="each tunable within 1/SPAN to SPAN times its spec value (default 10)")
    t.add_argument("--target", default="0.2", help="the least damping margin to reach (E-60) (default 0.2)")
    t.add_argument("--bandwidth", metavar="HZ", help="the free-space tracking bandwidth to keep on every linear "
                   "task axis (default: 0.9 of the spec's)")
    t.add_argument("--max-evals", default="120", help="loop evaluations the optimiser may use (default 120)")
    t.add_argument("--no-tracking", action="store_true", help="leave out the tracking stage (the scenarios' "
                   "tracking targets in simulation, docs/tune.md)")
    t.add_argument("--report", metavar="DIR", help="report directory (default build/tune/<output name>)")
    t.add_argument("--force", action="store_true", help="write into --report even if it holds files vdcgen did not write")
    t.set_defaults(func=cmd_tune)
    w = _command(sub, "sweep", help="a design study: a grid or random sample of scenario variants on dask (docs/sweep.md)")
    w.add_argument("spec", **SPEC)
    w.add_argument("sweep", help="the sweep file (SWEEP.yaml), or the name of a shipped study (stiffness-filter, robustness)")
    w.add_argument("--out", required=True, help="output directory; a rerun with the same one resumes")
    w.add_argument("--scheduler", metavar="ADDRESS", help="tcp://HOST:PORT of a running dask scheduler "
                   "(default: a local cluster started and stopped by the command)")
    w.add_argument("--workers", help="local worker processes (default: one per core); with --scheduler, "
                   "the workers to wait for (default 1)")
    w.add_argument("--force", action="store_true", help="write into --out even if it holds files vdcgen did not write")
    w.set_defaults(func=cmd_sweep)
    d = _command(sub, "demo", help="simulate every shipped spec's scenarios and write report/README.md")
    d.add_argument("--out", default="report")
    d.add_argument("--spec", action="append", type=_spec, metavar="SPEC", help="only this spec, a file or a shipped "
                   "spec's name (repeatable; the first hydraulic one runs "
                   "the paper's experiments, the others their own scenarios; default: the rig, then every "
                   "other shipped spec)")
    d.add_argument("--force", action="store_true",
                   help="overwrite README.md and the figure in --out even if vdcgen did not write them")
    d.add_argument("--no-study", action="store_true",
                   help="leave out the (P-40) table against the contact stiffness and the zwidth map (about 40 s)")
    d.set_defaults(func=cmd_demo)
    f = _command(sub, "export-fmu", help="the controller step as an FMI 2.0 co-simulation FMU")
    f.add_argument("spec", **SPEC)
    f.add_argument("-o", "--output", required=True, help="the .fmu file to write (replaced if it exists)")
    f.add_argument("--real", choices=["double", "float"], default=None,
                   help="the type the step computes in (default: the spec's emit.real, else its emit.target's, "
                        "else double); the "
                        "FMU's interface is double either way")
    f.set_defaults(func=cmd_export_fmu)
    u = _command(sub, "import-urdf", help="write a spec skeleton from a URDF (Pinocchio's URDF parser)")
    u.add_argument("urdf")
    u.add_argument("-o", "--output", required=True, help="the spec YAML to write (replaced if it exists)")
    u.add_argument("--name", help="spec name (default: the URDF robot name)")
    u.add_argument("--sample-time", type=float, default=1e-3, help="controller period Ts in s (default 0.001)")
    u.add_argument("--no-check", action="store_true",
                   help="skip the check of the inverse dynamics against pinocchio.rnea")
    u.set_defaults(func=cmd_import_urdf)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        try:
            args = parser.parse_args(argv)      # a SPEC that is no file and no shipped name: SpecError
        except SystemExit as exc:       # argparse: usage errors are bad input
            return 2 if exc.code not in (0, None) else 0
        from .caches import follow_matplotlib
        follow_matplotlib()
        _one_blas_thread(args.command)
        code = args.func(args)
        sys.stdout.flush()          # a closed pipe shows here, not in Python's exit-time flush
        return code
    except BrokenPipeError:
        return _broken_pipe()
    except SpecError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except VdcgenError as err:
        print(f"error: {err}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except OSError as err:          # a safety net: a file-system failure is one line, never a traceback
        where = f"{err.filename}: " if err.filename else ""
        print(f"error: {where}{err.strerror or err}", file=sys.stderr)
        return 2


LINEARISING = ("zwidth", "check", "compile", "export-fmu")     # the commands that run vdcgen.analysis


def _one_blas_thread(command: str) -> None:
    """OPENBLAS_NUM_THREADS=1 (unless the user set it) for the commands that linearise the loop:
    its matrices are about 100 × 100, where OpenBLAS's threads only cost, and on a busy machine a
    threaded SVD or eigensolve of one takes up to 200 times as long (docs/zwidth.md, Cost). Only
    before numpy is loaded, which reads it once."""
    if command in LINEARISING and "numpy" not in sys.modules:
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def _broken_pipe() -> int:
    """stdout was closed early (`vdcgen … | head`): stop quietly, and keep Python's exit-time
    flush of stdout from failing again."""
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError):
        pass
    return 141


if __name__ == "__main__":
    sys.exit(main())
