"""What a user waits for, each in a fresh process: `vdcgen compile` plus one `cc -O2` of the
generated C (the rig, and the random chain of N = 32), and `vdcgen simulate` of the rig's
impedance-2 scenario end to end, with the real-time factor of its loop (summary.json).

Every command runs as `python -m vdcgen.cli ...` with this repository first on PYTHONPATH, so
the imports, the symbolic model and the build cache are what a user's command meets (the
compiled controller and plant are cached by content in ~/.cache/vdcgen after the first run;
`cold_cache` runs one simulate with an empty cache too).

The simulate measurements (end to end, imports, plots) run the command as a user's machine does:
with Python's bytecode cache, i.e. PYTHONDONTWRITEBYTECODE removed from the child's environment
(`_user_env`), so vdcgen's .py files are compiled once, not in every process (with the variable
set and no __pycache__ there, as in a sandbox, every run compiles them again: ≈ 0.1–0.2 s more).
"""
from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RIG = ROOT / "specs" / "hydraulic_2dof.yaml"
SCENARIO = "impedance-2"
TARGETS = {"rig_compile_s": 5.0, "chain32_compile_s": 60.0, "simulate_s": 1.5, "simulate_realtime_factor": 50.0}


def _env(extra: dict | None = None) -> dict:
    path = [str(ROOT)] + ([os.environ["PYTHONPATH"]] if os.environ.get("PYTHONPATH") else [])
    return dict(os.environ, PYTHONPATH=os.pathsep.join(path), **(extra or {}))


def _user_env(extra: dict | None = None) -> dict:
    """`_env` as a user's shell has it: bytecode cached (no PYTHONDONTWRITEBYTECODE)."""
    env = _env(extra)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def _timed(cmd, env=None, timeout: float = 1800) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env or _env(), timeout=timeout, cwd=ROOT)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} failed (exit {proc.returncode}): {proc.stderr[-2000:]}")
    return wall


def compile_time(spec_path: Path, name: str) -> dict:
    """`vdcgen compile` in a fresh process, then `cc -O2 -std=c99 -c` of the generated C."""
    from vdcgen.harness.build import BASE_FLAGS, compiler_command
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / name
        gen_s = _timed([sys.executable, "-m", "vdcgen.cli", "compile", str(spec_path), "-o", str(out)])
        from bench.timing import compile_objects       # its translation units at once, as the harness builds them
        from vdcgen.emit.manifest import c_sources
        _, cc_s = compile_objects(c_sources(out))
        manifest = json.loads((out / "manifest.json").read_text())
    return {"vdcgen_compile_s": gen_s, "cc_s": cc_s, "total_s": gen_s + cc_s,
            "composition": manifest.get("composition"), "cc": " ".join([*compiler_command(), *BASE_FLAGS])}


def chain_compile_time(n: int = 32) -> dict:
    from .chains import chain_spec_text
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / f"chain{n}.yaml"
        spec.write_text(chain_spec_text(n))
        return compile_time(spec, f"chain{n}")


def import_time(env=None) -> float:
    """`import vdcgen.sim.api` (what `vdcgen simulate` imports) in a fresh process, less an empty one."""
    env = env or _user_env()
    return (_timed([sys.executable, "-c", "import vdcgen.sim.api"], env)
            - _timed([sys.executable, "-c", "pass"], env))


def plot_time(env=None) -> float:
    """The three figures of impedance-2 (`plot_run`) from a finished run, in a fresh process."""
    env = env or _user_env()
    code = ("import sys, time; from pathlib import Path; from vdcgen.sim import loop, plots, summary, scenario;"
            f"sc = scenario.load_scenario({SCENARIO!r}, {str(RIG)!r}); out = Path(sys.argv[1]);"
            "rec, info = loop.run(%r, sc, out / 'generated', progress=lambda *a: None); sc = info.pop('scenario');"
            "s = summary.analyse(rec, info, sc); t = time.perf_counter(); plots.plot_run(rec, s, sc, out, info);"
            "print(time.perf_counter() - t)") % str(RIG)
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.run([sys.executable, "-c", code, tmp], capture_output=True, text=True, env=env or _env(),
                              cwd=ROOT, timeout=600)
    if proc.returncode != 0:
        raise RuntimeError(f"plot timing failed: {proc.stderr[-2000:]}")
    return float(proc.stdout.split()[-1])


def simulate_once(env=None) -> dict:
    env = env or _user_env()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "sim"
        wall = _timed([sys.executable, "-m", "vdcgen.cli", "simulate", str(RIG), "--scenario", SCENARIO,
                       "--out", str(out)], env)
        s = json.loads((out / "summary.json").read_text())
    return {"end_to_end_s": wall, "loop_s": s["wall_s"], "simulated_s": s["simulated_s"],
            "realtime_factor": s["realtime_factor"]}


def simulate_time(repeats: int = 3, cold_cache: bool = True) -> dict:
    """`vdcgen simulate specs/hydraulic_2dof.yaml --scenario impedance-2`, fresh processes: one
    with an empty build cache (when `cold_cache`), then `repeats` with the user's cache."""
    cold = None
    if cold_cache:
        with tempfile.TemporaryDirectory() as cache:
            cold = simulate_once(_user_env({"VDCGEN_CACHE": cache}))
    runs = [simulate_once() for _ in range(repeats)]
    for r in runs:
        r.update(imports_s=import_time(), plots_s=plot_time())
    med = {k: statistics.median(r[k] for r in runs)
           for k in ("end_to_end_s", "loop_s", "realtime_factor", "imports_s", "plots_s")}
    return {"command": f"vdcgen simulate specs/hydraulic_2dof.yaml --scenario {SCENARIO}",
            "bytecode": "cached (PYTHONDONTWRITEBYTECODE unset for the child, as on a user's machine)",
            "cold_cache": cold, "runs": runs, "median": med,
            "best": {"end_to_end_s": min(r["end_to_end_s"] for r in runs),
                     "realtime_factor": max(r["realtime_factor"] for r in runs)}}


def run_simulate(progress=print) -> dict:
    """Only the simulate part (`python -m bench --only simulate`): stored as end_to_end.simulate."""
    load0 = os.getloadavg()[0]
    progress(f"end to end: vdcgen simulate {SCENARIO} ...")
    sim = simulate_time()
    return {"simulate": sim, "load_average_1min": {"start": load0, "end": os.getloadavg()[0]},
            "met": {"simulate_s": sim["median"]["end_to_end_s"] <= TARGETS["simulate_s"],
                    "simulate_realtime_factor": sim["median"]["realtime_factor"] >= TARGETS["simulate_realtime_factor"]}}


def simulate_table(res: dict) -> str:
    s, met = res["simulate"], res["met"]
    ok = lambda k: "met" if met[k] else "MISSED"
    m = s["median"]
    return (f"{s['command']}, fresh process: median {m['end_to_end_s']:.2f} s end to end over {len(s['runs'])} runs "
            f"(target <= 1.5 s: {ok('simulate_s')}), loop x{m['realtime_factor']:.0f} real time (target >= x50: "
            f"{ok('simulate_realtime_factor')}); imports {m['imports_s']:.2f} s, plots {m['plots_s']:.2f} s"
            + (f"; empty build cache: {s['cold_cache']['end_to_end_s']:.2f} s" if s.get("cold_cache") else "")
            + f"\nload average {res['load_average_1min']['start']:.1f} -> {res['load_average_1min']['end']:.1f}")


def run(progress=print) -> dict:
    load0 = os.getloadavg()[0]
    progress("end to end: vdcgen compile + cc -O2, the rig ...")
    rig = compile_time(RIG, "hydraulic_2dof")
    progress(f"  rig: {rig['vdcgen_compile_s']:.2f} s + cc {rig['cc_s']:.2f} s; chain N = 32 ...")
    c32 = chain_compile_time(32)
    progress(f"  N = 32: {c32['vdcgen_compile_s']:.2f} s + cc {c32['cc_s']:.2f} s; vdcgen simulate impedance-2 ...")
    sim = simulate_time()
    met = {"rig_compile_s": rig["total_s"] <= TARGETS["rig_compile_s"],
           "chain32_compile_s": c32["total_s"] <= TARGETS["chain32_compile_s"],
           "simulate_s": sim["median"]["end_to_end_s"] <= TARGETS["simulate_s"],
           "simulate_realtime_factor": sim["median"]["realtime_factor"] >= TARGETS["simulate_realtime_factor"]}
    return {"note": __doc__.strip(), "rig_compile": rig, "chain32_compile": c32, "simulate": sim,
            "targets": TARGETS, "met": met, "load_average_1min": {"start": load0, "end": os.getloadavg()[0]}}


def table(res: dict) -> str:
    r, c, s = res["rig_compile"], res["chain32_compile"], res["simulate"]
    ok = lambda k: "met" if res["met"][k] else "MISSED"
    lines = [f"vdcgen compile + cc -O2, fresh process: rig {r['vdcgen_compile_s']:.2f} + {r['cc_s']:.2f} = "
             f"{r['total_s']:.2f} s (target <= 5 s: {ok('rig_compile_s')}); chain N = 32 ({c['composition']}) "
             f"{c['vdcgen_compile_s']:.2f} + {c['cc_s']:.2f} = {c['total_s']:.2f} s (target <= 60 s: "
             f"{ok('chain32_compile_s')})",
             f"{s['command']}, fresh process: median {s['median']['end_to_end_s']:.2f} s end to end over "
             f"{len(s['runs'])} runs (target <= 1.5 s: {ok('simulate_s')}), loop x{s['median']['realtime_factor']:.0f} "
             f"real time (target >= x50: {ok('simulate_realtime_factor')}); imports {s['median']['imports_s']:.2f} s, "
             f"plots {s['median']['plots_s']:.2f} s"
             + (f"; empty build cache: {s['cold_cache']['end_to_end_s']:.2f} s" if s.get("cold_cache") else ""),
             f"load average {res['load_average_1min']['start']:.1f} -> {res['load_average_1min']['end']:.1f}"]
    return "\n".join(lines)


if __name__ == "__main__":
    res = run()
    print(table(res))
