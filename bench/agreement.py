"""Issue 22's agreement target: does `vdcgen check --scenario` approve exactly the loops that
`vdcgen simulate` shows settle? Over every shipped spec (`vdcgen list`) and each named scenario its
task fits (the fault set `faults/*` and the 60 s `soak` left out), each in five variants:

- `spec`: the scenario as shipped;
- `gains×0.3`, `gains×3`: the controller's local gains scaled: K_A of every object (its `K`, or its
  `bandwidth`, K_A = bandwidth · M_A; the default 1e3 · I where neither is given) and each hydraulic
  actuator's force-loop gains `k_x`, `k_f` (their defaults 0 and 1e-9 where not given);
- `delay0`, `delay2`: the computation delay, 0 and 2 samples (the scenario's `delay`, 1 as shipped).

A variant is the scenario file rewritten into a temporary folder, its gains merged into its
`spec_overrides` (docs/simulation.md: the controller's spec, which `check --scenario` and
`simulate` both take from the scenario), its delay in `delay`; the gains scaled are the spec's as
the scenario's own overrides leave them. Each case runs, in fresh processes,

- `vdcgen check SPEC --scenario FILE --json`: the `closed_loop` item's verdict, `holds`, `fails`
  or `not checked` (an analysis that did not evaluate approves nothing);
- `vdcgen simulate SPEC --scenario FILE`: summary.json's `oscillating` (docs/simulation.md,
  Oscillation), `finite` and `unexplained_fault_samples`; the run *settles* when it stays finite,
  does not oscillate and the controller reports no fault.

`agree`: check approves (holds) exactly when the run settles. Writes bench/agreement.json and
bench/agreement.md (the table; a run over a subset says so in both). At most two cases at once
(`--jobs`). `--with-bench-machines` adds the machines of bench/machines/ (the excavator) and their
scenarios in bench/machines/scenarios/. `--list` prints the cases and runs nothing.

Run: `python -m bench.agreement --specs hydraulic_2dof crane_3dof --variants spec gains×3`, or
`python -m bench --only agreement` (every case: hours, see docs/benchmarks.md).
"""
from __future__ import annotations

import argparse
import copy
import json
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import yaml                                              # noqa: E402

from vdcgen.catalog import shipped_scenarios, shipped_specs   # noqa: E402
from vdcgen.resources import SPECS_DIR, SUFFIX          # noqa: E402

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS, TABLE = HERE / "agreement.json", HERE / "agreement.md"
MACHINES = HERE / "machines"
SKIPPED = ("soak",)                                      # and every scenario of a set (faults/*)
GAIN_FACTORS = {"gains×0.3": 0.3, "gains×3": 3.0}
DELAYS = {"delay0": 0, "delay2": 2}
VARIANTS = ("spec", *GAIN_FACTORS, *DELAYS)
DEFAULT_K = 1.0e3                                        # K_A's default, docs/spec.md (object control)
DEFAULT_GAINS = {"k_x": 0.0, "k_f": 1.0e-9}              # a hydraulic actuator's, docs/spec.md
HYDRAULIC = ("hydraulic_cylinder", "hydraulic_motor")
TIMEOUT_S = 3600


@dataclass(frozen=True)
class Case:
    spec: str            # the spec's name
    spec_file: Path
    scenario: str        # the scenario's name
    scenario_file: Path
    variant: str

    @property
    def key(self) -> str:
        return f"{self.spec} / {self.scenario} / {self.variant}"


# -- which cases ------------------------------------------------------------------------------

def _axes_of(spec_file: Path) -> tuple:
    from vdcgen.spec import load_spec
    spec = load_spec(spec_file)
    return tuple(spec.contact.axes) if spec.contact else ()


def _start_len(path: Path) -> int:
    return len(_read(path).get("start", ()))


def targets(with_bench_machines: bool = False) -> list[tuple[str, Path, str, Path]]:
    """(spec, its file, scenario, its file) of every shipped spec and named scenario its task fits
    (vdcgen.catalog's rule), the fault set and SKIPPED left out; with the bench machines and theirs."""
    specs, axes = shipped_specs()
    files = {e.name: SPECS_DIR / e.file for e in specs}
    out = []
    for sc in shipped_scenarios(axes):
        if "/" in sc.name or sc.name in SKIPPED:
            continue
        out += [(s, files[s], sc.name, SPECS_DIR / sc.file) for s in sc.specs]
    if with_bench_machines:
        for f in sorted(MACHINES.glob(f"*{SUFFIX}")):
            n = len(_axes_of(f))
            out += [(f.stem, f, p.stem, p) for p in sorted((MACHINES / "scenarios").glob(f"*{SUFFIX}"))
                    if _start_len(p) == n]
    return sorted(out, key=lambda t: (t[0], t[2]))


def cases(specs=None, scenarios=None, variants=VARIANTS, with_bench_machines=False) -> list[Case]:
    return [Case(s, sf, n, nf, v) for s, sf, n, nf in targets(with_bench_machines)
            if (not specs or s in specs) and (not scenarios or n in scenarios) for v in variants]


# -- a variant's scenario file -----------------------------------------------------------------

def _read(path: Path) -> dict:
    data = yaml.safe_load(path.read_text())
    return data if isinstance(data, dict) else {}


def _merge(a, b):
    """b merged into a, mapping by mapping (a copy; any other value of b replaces a's)."""
    if not (isinstance(a, dict) and isinstance(b, dict)):
        return copy.deepcopy(b)
    out = copy.deepcopy(a)
    for k, v in b.items():
        out[k] = _merge(out[k], v) if k in out else copy.deepcopy(v)
    return out


def _scaled(v, f):
    """A number, a vector or a matrix times f."""
    return [_scaled(x, f) for x in v] if isinstance(v, list) else float(f"{float(v) * f:.12g}")


def _by_name(entries) -> dict:
    return {e["name"]: e for e in entries or [] if isinstance(e, dict) and "name" in e}


def _object_gain(entry: dict, f: float, default: bool) -> dict:
    """The scaled K_A of one object control entry (its K or its bandwidth), {} if it inherits."""
    if "bandwidth" in entry:
        return {"bandwidth": _scaled(entry["bandwidth"], f)}
    if "K" in entry:
        return {"K": _scaled(entry["K"], f)}
    return {"K": DEFAULT_K * f} if default else {}


def gain_overrides(spec: dict, overrides: dict, f: float) -> dict:
    """spec_overrides that scale the local gains of the controller's spec (the spec with the
    scenario's `overrides` merged) by f: K_A of `control.default` and of `control.objects`, and
    each hydraulic actuator's k_x, k_f (the module docstring). Lists of named entries are given as
    mappings by name, as spec_overrides merges them."""
    eff = _merge(spec, {k: v for k, v in overrides.items() if k != "actuators"})
    control = eff.get("control") or {}
    out: dict = {"control": {"default": _object_gain(control.get("default") or {}, f, True)}}
    objects = {name: g for name, e in (control.get("objects") or {}).items()
               if (g := _object_gain(e or {}, f, False))}
    if objects:
        out["control"]["objects"] = objects
    acts = {}
    act_ov = overrides.get("actuators") or {}
    for name, a in _by_name(spec.get("actuators")).items():
        if a.get("type") not in HYDRAULIC:
            continue
        c = _merge(a.get("control") or {}, (act_ov.get(name) or {}).get("control") or {})
        acts[name] = {"control": {k: _scaled(c.get(k, d), f) for k, d in DEFAULT_GAINS.items()}}
    if acts:
        out["actuators"] = acts
    return out


def variant_scenario(case: Case, folder: Path) -> Path:
    """The case's scenario file, written into `folder` (the module docstring)."""
    sc = _read(case.scenario_file)
    if case.variant in GAIN_FACTORS:
        ov = sc.get("spec_overrides") or {}
        sc["spec_overrides"] = _merge(ov, gain_overrides(_read(case.spec_file), ov, GAIN_FACTORS[case.variant]))
    elif case.variant in DELAYS:
        sc["delay"] = DELAYS[case.variant]
    elif case.variant != "spec":
        raise ValueError(f"unknown variant {case.variant!r}; expected one of {', '.join(VARIANTS)}")
    path = folder / f"{case.spec}--{case.scenario}--{VARIANTS.index(case.variant)}{SUFFIX}"
    path.write_text(f"# {case.key} (bench/agreement.py)\n" + yaml.safe_dump(sc, sort_keys=False, allow_unicode=True,
                                                                        default_flow_style=None, width=100))
    return path


# -- one case ----------------------------------------------------------------------------------

def _cli(args, env) -> tuple[subprocess.CompletedProcess, float]:
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "vdcgen.cli", *map(str, args)], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=TIMEOUT_S)
    return p, time.perf_counter() - t0


def _last_line(p) -> str:
    lines = [ln for ln in (p.stderr or p.stdout).splitlines() if ln.strip()]
    return lines[-1][:300] if lines else f"exit {p.returncode}"


def check_verdict(p) -> dict:
    """The closed_loop item of `check --json`'s output: holds, fails or not checked."""
    try:
        report = json.loads(p.stdout)
        item = next(i for i in report["items"] if i["name"] == "closed_loop")
    except (ValueError, KeyError, StopIteration):
        return {"verdict": "error", "exit": p.returncode, "message": _last_line(p)}
    verdict = "not checked" if not item.get("evaluated") else ("holds" if item.get("holds") else "fails")
    return {"verdict": verdict, "exit": p.returncode, "value": item.get("value_at_spec"), "ok": report.get("ok")}


def simulate_outcome(p, out: Path) -> dict:
    """summary.json's oscillation, finiteness and unexplained faults; `settles` (module docstring)."""
    try:
        s = json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        return {"settles": None, "oscillating": None, "exit": p.returncode, "message": _last_line(p)}
    faults = s.get("unexplained_fault_samples") or 0
    osc = bool(s.get("oscillating"))
    return {"settles": bool(s.get("finite")) and not osc and faults == 0, "oscillating": osc,
            "oscillation_hz": s.get("oscillation_hz"), "valve_hf_rms": s.get("valve_hf_rms"),
            "finite": s.get("finite"), "unexplained_fault_samples": faults,
            "max_cartesian_error_m": s.get("max_cartesian_error_m"), "exit": p.returncode}


def run_case(case: Case, work: Path, env) -> dict:
    folder = Path(tempfile.mkdtemp(prefix="case-", dir=work))
    scenario = variant_scenario(case, folder)
    pc, tc = _cli(["check", case.spec_file, "--scenario", scenario, "--json", "--no-remedy"], env)
    out = folder / "sim"
    ps, ts = _cli(["simulate", case.spec_file, "--scenario", scenario, "--out", out], env)
    chk, sim = check_verdict(pc), simulate_outcome(ps, out)
    agree = None if chk["verdict"] == "error" or sim["settles"] is None else (chk["verdict"] == "holds") == sim["settles"]
    return {"spec": case.spec, "scenario": case.scenario, "variant": case.variant,
            "spec_file": _shown(case.spec_file), "scenario_file": _shown(case.scenario_file),
            "check": chk, "simulate": sim, "agree": agree, "check_s": round(tc, 2), "simulate_s": round(ts, 2)}


def _shown(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


# -- the run -----------------------------------------------------------------------------------

def run(todo: list[Case], jobs: int = 2, progress=print) -> dict:
    """Every case, at most `jobs` at once (fresh processes each), in the order given."""
    if not 1 <= jobs <= 2:
        raise ValueError("jobs: 1 or 2 (the machine's two cores are shared)")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    rows, t0 = [], time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="vdcgen-bench-agreement-") as tmp, ThreadPoolExecutor(jobs) as pool:
        futures = {pool.submit(run_case, c, Path(tmp), env): c for c in todo}
        for n, fut in enumerate(as_completed(futures), 1):
            c = futures[fut]
            try:
                row = fut.result()
            except Exception as exc:                     # noqa: BLE001: a case's failure is a row, not the end
                row = {"spec": c.spec, "scenario": c.scenario, "variant": c.variant, "agree": None,
                       "check": {"verdict": "error", "message": repr(exc)[:300]},
                       "simulate": {"settles": None, "oscillating": None}, "check_s": None, "simulate_s": None}
            rows.append(row)
            el = time.perf_counter() - t0
            progress(f"  [{n}/{len(todo)}] {c.key}: check {row['check']['verdict']}, "
                     f"simulate {_sim_word(row['simulate'])}, agree {_yes(row['agree'])} "
                     f"({row['check_s']} s + {row['simulate_s']} s; {el:.0f} s, about "
                     f"{el / n * (len(todo) - n):.0f} s left)")
    order = {c.key: i for i, c in enumerate(todo)}
    rows.sort(key=lambda r: order.get(f"{r['spec']} / {r['scenario']} / {r['variant']}", 0))
    return summarise(rows, time.perf_counter() - t0, jobs)


def summarise(rows: list[dict], wall_s: float, jobs: int) -> dict:
    judged = [r for r in rows if r["agree"] is not None]
    per_spec = {}
    for r in rows:
        if r["check_s"] is not None:
            per_spec.setdefault(r["spec"], []).append(r["check_s"] + r["simulate_s"])
    return {"cases": rows, "tried": len(rows), "judged": len(judged), "agree": sum(r["agree"] for r in judged),
            "approved_but_unsettled": sum(r["check"]["verdict"] == "holds" and r["simulate"]["settles"] is False for r in rows),
            "refused_but_settled": sum(r["check"]["verdict"] != "holds" and r["simulate"]["settles"] is True for r in judged),
            "case_s_mean": {s: sum(v) / len(v) for s, v in per_spec.items()}, "wall_s": wall_s, "jobs": jobs}


def full_count(with_bench_machines: bool = False) -> dict:
    """How many cases the full run has, per spec."""
    counts: dict = {}
    for c in cases(with_bench_machines=with_bench_machines):
        counts[c.spec] = counts.get(c.spec, 0) + 1
    return counts


# -- the table ---------------------------------------------------------------------------------

def _yes(v) -> str:
    return "—" if v is None else ("yes" if v else "NO")


def _sim_word(s: dict) -> str:
    if s.get("settles") is None:
        return "error"
    if s["oscillating"]:
        return f"oscillating ({s['oscillation_hz']:.1f} Hz)" if s.get("oscillation_hz") else "oscillating"
    if not s.get("finite"):
        return "not finite"
    return f"{s['unexplained_fault_samples']} faulted samples" if s.get("unexplained_fault_samples") else "settles"


def table(res: dict) -> str:
    lines = ["| spec | scenario | variant | check closed_loop | simulate oscillating | faults / finite | agree |",
             "|---|---|---|---|---|---|---|"]
    for r in res["cases"]:
        c, s = r["check"], r["simulate"]
        osc = "—" if s.get("oscillating") is None else (
            f"yes, {s['oscillation_hz']:.1f} Hz" if s["oscillating"] and s.get("oscillation_hz") else _yes(s["oscillating"]).lower())
        extra = "—" if s.get("settles") is None else (
            f"{s['unexplained_fault_samples']} samples" if s["unexplained_fault_samples"] else "none") + (
            "" if s.get("finite", True) else ", not finite")
        lines.append(f"| {r['spec']} | {r['scenario']} | {r['variant']} | {c['verdict']} | {osc} | {extra} | {_yes(r['agree'])} |")
    lines += ["", f"{res['agree']} of {res['judged']} judged cases agree ({res['tried']} tried); check approved "
              f"{res['approved_but_unsettled']} runs that did not settle and refused {res['refused_but_settled']} that did. "
              f"{res['wall_s']:.0f} s on {res['jobs']} process{'es' if res['jobs'] > 1 else ''}."]
    if res.get("subset"):
        lines += ["", f"A subset: {res['subset']}. The full run has {sum(res['full_cases'].values())} cases "
                  f"({', '.join(f'{k} {v}' for k, v in res['full_cases'].items())})."]
    return "\n".join(lines)


def save(res: dict, folder: Path = HERE) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / RESULTS.name).write_text(json.dumps(res, indent=2, allow_nan=False, ensure_ascii=False) + "\n")
    (folder / TABLE.name).write_text("# bench/agreement.py: `check --scenario` against `simulate` (issue 22)\n\n" + table(res) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench.agreement", description=__doc__.splitlines()[0])
    ap.add_argument("--specs", nargs="+", help="only these specs (names)")
    ap.add_argument("--scenarios", nargs="+", help="only these scenarios (names)")
    ap.add_argument("--variants", nargs="+", choices=VARIANTS, default=list(VARIANTS))
    ap.add_argument("--with-bench-machines", action="store_true", help="add bench/machines/ (the excavator)")
    ap.add_argument("--jobs", type=int, choices=(1, 2), default=2, help="cases at once (default 2)")
    ap.add_argument("--list", action="store_true", help="print the cases and run nothing")
    ap.add_argument("--out", type=Path, default=HERE, help=f"where {RESULTS.name} and {TABLE.name} go (default bench/)")
    a = ap.parse_args(argv)
    known = targets(a.with_bench_machines)
    for flag, given, names in (("--specs", a.specs, {t[0] for t in known}), ("--scenarios", a.scenarios, {t[2] for t in known})):
        if unknown := sorted(set(given or ()) - names):
            print(f"python -m bench.agreement: {flag}: no case has {', '.join(unknown)}; expected any of: "
                  f"{', '.join(sorted(names))}", file=sys.stderr)
            return 2
    todo = cases(a.specs, a.scenarios, a.variants, a.with_bench_machines)
    full = full_count(a.with_bench_machines)
    if a.list or not todo:
        for c in todo:
            print(c.key)
        print(f"{len(todo)} cases (the full run: {sum(full.values())}: {full})")
        return 0
    print(f"agreement: {len(todo)} cases on {a.jobs} process{'es' if a.jobs > 1 else ''} ...", flush=True)
    res = run(todo, a.jobs, progress=lambda m: print(m, flush=True))
    res["full_cases"] = full
    if len(todo) < sum(full.values()):
        res["subset"] = " ".join(f"{k} {' '.join(v)}" for k, v in
                                 (("--specs", a.specs or []), ("--scenarios", a.scenarios or []),
                                  ("--variants", a.variants)) if v) + (" --with-bench-machines" if a.with_bench_machines else "")
    save(res, a.out)
    print(table(res))
    print(f"wrote {_shown(a.out / RESULTS.name)}, {_shown(a.out / TABLE.name)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
