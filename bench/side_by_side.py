"""Side by side: Pinocchio's C++ and the generated C in one process, same flags, interleaved rounds.

Per model (the three reference specs and the random chains N = 2, 4, 8, 16, 32 of bench/chains.py):

  1. `write_directory` generates the C (the default `vdcgen compile` output, EmitConfig());
     its codegen time and one `cc -O2 -std=c99 -c` are recorded.
  2. A data file carries `Model.to_pinocchio()` (joint kinds and axes, placements, inertias,
     gravity) and K = 64 input sets per function; bench/side_by_side.cpp builds the Pinocchio
     model from it with addJoint and appendBodyToJoint (no URDF). A glue file (C99) hands the
     generated inverse dynamics, regressor and controller step to the C++ side
     (bench/side_by_side.h); everything is linked into one executable (bench/cpp.py).
  3. Check, before any timing: C++ rnea, crba, aba and bodyRegressor equal Python's
     pin.rnea, pin.crba, pin.aba and pin.bodyRegressor; the generated inverse dynamics equals
     both rnea; the generated regressor times θ equals bodyRegressor times π (the same body, the
     same wrench); every generated output equals CasADi's evaluation of the same Function; the
     controller step returns fault 0 on every set.
  4. Timing: R interleaved rounds (default 21), every function once per round (the order rotates),
     each a loop of about `target_us` whose call i uses input set i % 64. min, median and max of
     the rounds' ns per call.
  5. Instructions per call: callgrind, each function through a non-inlined wrapper
     (`--toggle-collect=vdcb_call_*`), after a few uncounted calls.

The results (`run()`): per model the times, ratios, instruction counts and code size, and the
`side_by_side` list `{"model", "dof", "ns": {name: median ns per call}}` with the names in
FUNCTIONS. `python -m bench.side_by_side [MODEL ...]` runs it alone and prints the table.
"""
from __future__ import annotations

import re
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from . import cpp

ROOT = Path(__file__).resolve().parents[1]
SPEC_MODELS = ("hydraulic_2dof", "crane_3dof", "serial_6dof", "panda")
CHAIN_NS = (2, 4, 8, 16, 32)
MODELS = SPEC_MODELS + tuple(f"chain{n}" for n in CHAIN_NS)
K = 64                                   # input sets (bench/side_by_side.cpp: K)
GENERATED = {"vdcgen_inverse_dynamics": "inverse_dynamics", "vdcgen_regressor": "regressor",
             "vdcgen_controller_step": "controller_step"}
PINOCCHIO = ("pinocchio_rnea", "pinocchio_crba", "pinocchio_aba", "pinocchio_body_regressor")
FUNCTIONS = ("vdcgen_inverse_dynamics", "vdcgen_controller_step", "vdcgen_regressor", *PINOCCHIO)
RATIOS = {   # ratio name → (numerator, denominator)
    "inverse_dynamics_to_rnea": ("vdcgen_inverse_dynamics", "pinocchio_rnea"),
    "controller_step_to_rnea": ("vdcgen_controller_step", "pinocchio_rnea"),
    "regressor_to_body_regressor": ("vdcgen_regressor", "pinocchio_body_regressor"),
    "crba_to_rnea": ("pinocchio_crba", "pinocchio_rnea"),
    "aba_to_rnea": ("pinocchio_aba", "pinocchio_rnea"),
}
TARGETS = {"inverse_dynamics_to_rnea": 0.5, "controller_step_to_rnea": 1.5}
AXIS = {"x": 0, "y": 1, "z": 2}
TOL = {"pinocchio": 1e-12, "aba": 1e-9, "generated": 1e-9, "casadi": 1e-10}


# ------------------------------------------------------------------ models and inputs
def load_model(name: str):
    """A reference spec by name (specs/<name>.yaml) or `chain<N>` (bench/chains.py, seed 0)."""
    if name.startswith("chain"):
        from .chains import chain_model
        return chain_model(int(name[5:]))
    import vdcgen
    return vdcgen.load(ROOT / "specs" / f"{name}.yaml")


def _joint_kind(jm) -> tuple[str, np.ndarray]:
    short = jm.shortname()
    kinds = {"JointModelRX": "RX", "JointModelRY": "RY", "JointModelRZ": "RZ",
             "JointModelPX": "PX", "JointModelPY": "PY", "JointModelPZ": "PZ",
             "JointModelRevoluteUnaligned": "RU", "JointModelPrismaticUnaligned": "PU"}
    if short not in kinds:
        raise ValueError(f"joint model {short} is not supported by bench/side_by_side.cpp")
    axis = np.asarray(jm.extract().axis, dtype=float) if kinds[short] in ("RU", "PU") else np.zeros(3)
    return kinds[short], axis


def _step_inputs(model, f, rng, q):
    """Valid inputs of the controller step at joint positions q (angles), the state after one step."""
    names = [f.name_in(i) for i in range(f.n_in())]
    vals = {}
    for i, n in enumerate(names):
        size = f.size_in(i)[0] * f.size_in(i)[1]
        if n == "q":
            vals[n] = q
        elif n == "dq":
            vals[n] = 0.05 * rng.normal(size=size)
        elif n in ("pa", "pb"):
            vals[n] = 5e6 * (1 + 0.1 * rng.normal(size=size))
        elif n in ("f_d", "f_contact"):
            vals[n] = 20.0 * rng.normal(size=size)
        elif n == "state":
            vals[n] = None
        elif n == "params":                      # the spec's runtime parameters (vdcgen.controller.params)
            from vdcgen.controller.params import default_params
            vals[n] = default_params(model)
        else:                                    # chi_d, dchi_d, ddchi_d: set below
            vals[n] = 0.01 * rng.normal(size=size)
    return names, vals


def input_sets(model, fs: dict, seed: int = 0) -> dict:
    """K input sets: q within the joint limits (the middle 60 %), q̇, q̈ standard normal, τ for aba
    = rnea(q, q̇, q̈), body motion (v, a, g); the generated functions' inputs follow from these."""
    import pinocchio as pin
    from vdcgen.controller.step import initial_state
    rng = np.random.default_rng([seed, model.n_dof])
    pm = model.to_pinocchio()
    pd = pm.createData()
    lo = np.array([j.lower for j in model.joints])
    hi = np.array([j.upper for j in model.joints])
    mid, half = (lo + hi) / 2, (hi - lo) / 2
    sets = {"q": [], "v": [], "a": [], "tau": [], "body_v": [], "body_a": [], "g": []}
    for _ in range(K):
        q = mid + 0.6 * half * rng.uniform(-1, 1, size=model.n_dof)
        v, a = rng.normal(size=(2, model.n_dof))
        bv, ba = rng.normal(size=(2, 6))
        g = rng.normal(size=3) * 9.81 / np.sqrt(3)
        sets["q"].append(q)
        sets["v"].append(v)
        sets["a"].append(a)
        sets["tau"].append(np.array(pin.rnea(pm, pd, q, v, a)))
        sets["body_v"].append(bv)
        sets["body_a"].append(ba)
        sets["g"].append(g)
    sets = {k: np.array(v) for k, v in sets.items()}
    gen = {"vdcgen_inverse_dynamics": [sets["q"], sets["v"], sets["a"]],
           "vdcgen_regressor": [sets["body_v"][:, 3:], sets["body_v"], sets["body_a"], sets["g"]]}
    if "controller_step" in fs:
        f = fs["controller_step"]
        x0 = np.asarray(initial_state(model), dtype=float)
        per_input: dict[str, list] = {f.name_in(i): [] for i in range(f.n_in())}
        axes = list(model.spec.contact.axes)

        def chi_of(q):
            """χ at q: the frame's position components, and for a rotational axis (E-35) the
            component of the rotation vector log(R) (χ_d = that: no orientation error)."""
            p, R = (np.array(x) for x in fs["forward_kinematics"](q))
            phi = np.asarray(pin.log3(R.reshape(3, 3, order="F")))
            return np.array([phi[AXIS[a[1]]] if a.startswith("r") else p.ravel()[AXIS[a]] for a in axes])
        for k in range(K):
            names, vals = _step_inputs(model, f, rng, sets["q"][k])
            # chi_d a few mm from the contact frame's position; the timed step starts from the state
            # after a first step from the initial state (the filters started)
            vals["chi_d"] = chi_of(sets["q"][k]) + vals["chi_d"]
            vals["state"] = x0
            out = f.call({n: vals[n] for n in names})
            if float(out["fault"]) != 0:
                raise RuntimeError(f"{model.name}: the controller step faults ({float(out['fault']):g}) "
                                   f"on input set {k}")
            vals["state"] = np.array(out["state_next"]).ravel()
            for n in names:
                per_input[n].append(np.ravel(vals[n]))
        gen["vdcgen_controller_step"] = [np.array(per_input[f.name_in(i)]) for i in range(f.n_in())]
    sets["generated"] = gen
    return sets


def _fmt(x) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(x))


def data_text(pm, sets: dict) -> str:
    """The data file bench/side_by_side.cpp reads: the Pinocchio model and the input sets."""
    lines = ["vdcgen-side-by-side 1", f"gravity {_fmt(pm.gravity.linear)}", f"joints {pm.njoints - 1}"]
    for i in range(1, pm.njoints):
        kind, axis = _joint_kind(pm.joints[i])
        M, I = pm.jointPlacements[i], pm.inertias[i]
        lines.append(f"joint {kind} {pm.parents[i]} {_fmt(axis)} {_fmt(M.rotation)} {_fmt(M.translation)} "
                     f"{I.mass!r} {_fmt(I.lever)} {_fmt(I.inertia)}")
    lines.append(f"sets {K}")
    for k in range(K):
        lines.append(" ".join(_fmt(sets[n][k]) for n in ("q", "v", "a", "tau", "body_v")) + " "
                     + _fmt(sets["body_a"][k] - np.r_[sets["g"][k], np.zeros(3)]))
    gen = sets["generated"]
    lines.append(f"generated {len(gen)}")
    for name, inputs in gen.items():
        lines.append(f"function {name} {len(inputs)}")
        for arr in inputs:
            arr = np.asarray(arr, dtype=float).reshape(K, -1)
            lines.append(f"{arr.shape[1]} {_fmt(arr)}")
    lines.append("end")
    return "\n".join(lines) + "\n"


def glue_source(name: str, shorts) -> str:
    """The C99 table of the generated functions (bench/side_by_side.h)."""
    rows = []
    for label, short in shorts:
        s = f"{name}_{short}"
        rows.append(f'  {{"{label}", {s}, {s}_work, {s}_n_in, {s}_n_out, {s}_sparsity_in, {s}_sparsity_out, '
                    f"{s}_checkout, {s}_release}}")
    return "\n".join([
        f"/* The generated functions of {name} for bench/side_by_side.cpp (written by bench/side_by_side.py). */",
        f'#include "{name}.h"', '#include "side_by_side.h"', "",
        "typedef char vdcb_int_is_casadi_int[sizeof(casadi_int) == sizeof(vdcb_int) ? 1 : -1];",
        "typedef char vdcb_real_is_double[sizeof(casadi_real) == sizeof(double) ? 1 : -1];", "",
        "const vdcb_function vdcb_functions[] = {", ",\n".join(rows), "};",
        f"const int vdcb_n_functions = {len(rows)};", ""])


# ------------------------------------------------------------------ code size
def _function_bodies(c_src: str) -> dict[str, str]:
    """casadi_fK and exported function bodies of the generated C, by name."""
    out, name, buf = {}, None, []
    for line in c_src.splitlines():
        m = re.match(r"^(?:static |CASADI_SYMBOL_EXPORT )?int (\w+)\(const casadi_real\*\* arg", line)
        if m and line.rstrip().endswith("{"):
            name, buf = m.group(1), []
            continue
        if name is not None:
            if line.startswith("}"):
                out[name] = "\n".join(buf)
                name = None
            else:
                buf.append(line)
    return out


def code_bytes(obj: Path, c_src: str, symbol: str) -> int:
    """Machine-code bytes of `symbol` and every generated function it reaches (nm -S)."""
    sizes = {}
    for line in subprocess.run(["nm", "-S", str(obj)], capture_output=True, text=True).stdout.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2] in "tT":       # gcc's clones (f0.constprop.0.isra.0) count too
            base = parts[3].split(".")[0]
            sizes[base] = sizes.get(base, 0) + int(parts[1], 16)
    m = re.search(r"#define CASADI_PREFIX\(ID\) (\w+?)_ ## ID", c_src)
    prefix = m.group(1) if m else symbol.split("_")[0]
    bodies = _function_bodies(c_src)
    seen, stack = set(), [symbol]
    while stack:
        s = stack.pop()
        if s in seen:
            continue
        seen.add(s)
        stack += re.findall(r"\b(casadi_f\d+)\(", bodies.get(s, ""))
    # a static casadi_fK is the object's <prefix>_fK (CASADI_PREFIX)
    return sum(sizes.get(f"{prefix}_{s[len('casadi_'):]}" if s.startswith("casadi_f") else s, 0) for s in seen)


def pinocchio_code_bytes(obj: Path) -> dict:
    """Machine-code bytes of Pinocchio's algorithms in the benchmark's object: the wrapper the
    algorithm is inlined into and the visitor steps it instantiates for every joint type of the
    variant (most never run here). Constant in N: the same code serves every model."""
    patterns = {"pinocchio_rnea": r"Rnea(Forward|Backward)Step|vdcb_call_pinocchio_rnea\b",
                "pinocchio_crba": r"Crba\w*Step|vdcb_call_pinocchio_crba\b",
                "pinocchio_aba": r"Aba\w*Step|vdcb_call_pinocchio_aba\b",
                "pinocchio_body_regressor": r"bodyRegressor|vdcb_call_pinocchio_body_regressor\b"}
    out = {k: 0 for k in patterns}
    proc = subprocess.run(["nm", "-S", "-C", str(obj)], capture_output=True, text=True)
    for line in proc.stdout.splitlines():
        parts = line.split(maxsplit=3)
        if len(parts) == 4 and parts[2] in "tTwW":
            for k, pat in patterns.items():
                if re.search(pat, parts[3]):
                    out[k] += int(parts[1], 16)
    return out


# ------------------------------------------------------------------ build, check, time, count
def build_model(name: str, workdir: Path, tc, pin_obj: Path, config="auto", progress=print) -> dict:
    """Generate, compile and link one model's benchmark; returns what the later steps need."""
    from vdcgen.emit.function_set import function_set
    from vdcgen.emit.manifest import c_sources
    from vdcgen.emit.writer import write_directory
    model = load_model(name)
    gen_dir = workdir / model.name
    t0 = time.perf_counter()
    timings = write_directory(model, gen_dir, lambda *a: None, config)
    codegen_s = time.perf_counter() - t0
    fs = {e.short: e.function for e in function_set(model, config)}
    shorts = [(label, short) for label, short in GENERATED.items() if short in fs]
    units = c_sources(gen_dir)                    # the controller step is a translation unit of its own
    objs = {u: workdir / f"{u.stem}.o" for u in units}
    progress(f"  {name}: codegen {codegen_s:.2f} s ({timings['composition']}, {timings['c_lines']} C lines); cc -O2 ...")
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=len(units)) as pool:       # at once, as the harness builds them
        list(pool.map(lambda u: cpp.compile_c(tc, u, objs[u]), units))
    cc_s = time.perf_counter() - t0
    glue = workdir / f"{model.name}_glue.c"
    glue.write_text(glue_source(model.name, shorts))
    glue_obj = workdir / f"{model.name}_glue.o"
    cpp.compile_c(tc, glue, glue_obj, include_dirs=(gen_dir, cpp.HERE))
    exe = workdir / f"side_by_side_{model.name}"
    cpp.link(tc, [pin_obj, *objs.values(), glue_obj], exe)
    pm = model.to_pinocchio()
    sets = input_sets(model, fs)
    data = workdir / f"{model.name}.data"
    data.write_text(data_text(pm, sets))
    srcs = {u: u.read_text() for u in units}
    code = {}
    for label, short in shorts:
        symbol = f"{model.name}_{short}"
        unit = next(u for u, text in srcs.items() if f"CASADI_SYMBOL_EXPORT int {symbol}(" in text)
        code[label] = code_bytes(objs[unit], srcs[unit], symbol)
    return {"name": name, "model": model, "pm": pm, "fs": fs, "shorts": shorts, "exe": exe, "data": data,
            "sets": sets, "codegen_s": codegen_s, "c_compile_s": cc_s, "c_lines": timings["c_lines"],
            "composition": timings["composition"], "code_bytes": code}


def _run_exe(b: dict, *args, timeout: float = 900) -> list[str]:
    proc = subprocess.run([str(b["exe"]), str(b["data"]), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)
    if proc.returncode != 0:
        raise RuntimeError(f"{b['name']}: side_by_side {' '.join(map(str, args))} failed (exit {proc.returncode}): "
                           f"{proc.stderr[-2000:]}")
    return proc.stdout.splitlines()


def rel_err(a, b) -> float:
    """max |a − b| / max(1, max |b|)."""
    a, b = np.ravel(a), np.ravel(b)
    return float(np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b))))


def check(b: dict, count: int = 16) -> dict:
    """Every output of the executable on the first `count` sets against Python's Pinocchio and
    CasADi; raises on a mismatch. Returns the largest relative error of each comparison."""
    import pinocchio as pin
    from vdcgen.dynamics.rigid_body import theta
    pm, sets, fs = b["pm"], b["sets"], b["fs"]
    pd = pm.createData()
    got: dict = {}
    for line in _run_exe(b, "check", count):
        p = line.split()
        if p[0] in ("rnea", "crba", "aba", "body_regressor"):
            got[(p[0], int(p[1]))] = np.array(p[2:], dtype=float)
        elif p[0] == "out":
            got[(p[1], int(p[2]), int(p[3]))] = np.array(p[4:], dtype=float)
    errs: dict[str, float] = {}

    def note(key, a, ref, tol):
        e = rel_err(a, ref)
        errs[key] = max(errs.get(key, 0.0), e)
        if not e <= tol:
            raise RuntimeError(f"{b['name']}: {key} differs ({e:.3g} > {tol:g})")
    I1 = pm.inertias[1]
    pi = I1.toDynamicParameters()
    th = theta(I1.mass, I1.lever, I1.inertia)
    n = pm.nv
    iu = np.triu_indices(n)
    for k in range(count):
        q, v, a, tau = (sets[x][k] for x in ("q", "v", "a", "tau"))
        rnea_py = pin.rnea(pm, pd, q, v, a)
        note("cpp_rnea_vs_python_rnea", got[("rnea", k)], rnea_py, TOL["pinocchio"])
        M_py = np.array(pin.crba(pm, pd, q))
        M_cpp = got[("crba", k)].reshape(n, n, order="F")
        note("cpp_crba_vs_python_crba", M_cpp[iu], M_py[iu], TOL["pinocchio"])
        note("cpp_aba_vs_python_aba", got[("aba", k)], pin.aba(pm, pd, q, v, tau), TOL["aba"])
        note("cpp_aba_vs_ddq", got[("aba", k)], a, TOL["aba"])
        ba = sets["body_a"][k] - np.r_[sets["g"][k], np.zeros(3)]
        Yp = np.array(pin.bodyRegressor(pin.Motion(sets["body_v"][k]), pin.Motion(ba)))
        Yc = got[("body_regressor", k)].reshape(6, 10, order="F")
        note("cpp_body_regressor_vs_python", Yc, Yp, TOL["pinocchio"])
        tau_id = got[("vdcgen_inverse_dynamics", 0, k)]
        note("vdcgen_inverse_dynamics_vs_python_rnea", tau_id, rnea_py, TOL["generated"])
        note("vdcgen_inverse_dynamics_vs_cpp_rnea", tau_id, got[("rnea", k)], TOL["generated"])
        Yv = got[("vdcgen_regressor", 0, k)].reshape(6, 13, order="F")
        note("vdcgen_regressor_theta_vs_body_regressor_pi", Yv @ th, Yc @ pi, TOL["generated"])
        for label, short in b["shorts"]:
            f = fs[short]
            ref = f(*[inp[k] for inp in sets["generated"][label]])
            ref = ref if isinstance(ref, tuple) else (ref,)
            for o in range(f.n_out()):
                note(f"{label}_vs_casadi", got[(label, o, k)], np.array(ref[o]).ravel(order="F"), TOL["casadi"])
            if short == "controller_step":
                fault = got[(label, f.name_out().index("fault"), k)]
                if np.any(fault != 0):
                    raise RuntimeError(f"{b['name']}: the controller step faults on input set {k} ({fault})")
    return errs


def time_model(b: dict, rounds: int = 21, target_us: float = 3000.0) -> dict:
    """min, median, max ns per call over the interleaved rounds, and the calls per timed loop."""
    per: dict[str, list[float]] = {}
    calls: dict[str, int] = {}
    for line in _run_exe(b, "time", rounds, target_us):
        p = line.split()
        if p[0] == "round":
            per.setdefault(p[2], []).append(float(p[3]))
        elif p[0] == "calls":
            calls[p[1]] = int(p[2])
    return {f: {"min": min(v), "median": statistics.median(v), "max": max(v), "rounds": len(v),
                "calls_per_round": calls.get(f)} for f, v in per.items()}


def count_model(b: dict, n: int = 20) -> dict | None:
    """Instructions per call of every function by callgrind (None without valgrind)."""
    import shutil
    if shutil.which("valgrind") is None or shutil.which("callgrind_annotate") is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "callgrind.out"
        proc = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                               "--toggle-collect=vdcb_call_*", str(b["exe"]), str(b["data"]), "count", str(n)],
                              capture_output=True, text=True, timeout=1800)
        if proc.returncode != 0:
            raise RuntimeError(f"{b['name']}: callgrind failed: {proc.stderr[-1500:]}")
        ann = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(out)],
                             capture_output=True, text=True).stdout
    res = {}
    for line in ann.splitlines():
        m = re.match(r"^\s*([\d,]+)\s.*\bvdcb_call_(\w+?)(?:\(|\s|$|\[)", line)
        if m:
            res[m.group(2)] = int(m.group(1).replace(",", "")) / n
    return res


def measure(name: str, workdir: Path, tc, pin_obj: Path, rounds: int, target_us: float,
            count_instructions: bool = True, config="auto", progress=print) -> dict:
    b = build_model(name, workdir, tc, pin_obj, config, progress)
    progress(f"  {name}: cc {b['c_compile_s']:.2f} s; checking against Python's Pinocchio and CasADi ...")
    errs = check(b)
    progress(f"  {name}: agrees (largest relative error {max(errs.values()):.1e}); timing {rounds} rounds ...")
    times = time_model(b, rounds, target_us)
    ir = None
    if count_instructions:
        progress(f"  {name}: counting instructions (callgrind) ...")
        ir = count_model(b)
    med = {f: times[f]["median"] for f in FUNCTIONS if f in times}
    ratios = {r: med[a] / med[d] for r, (a, d) in RATIOS.items() if a in med and d in med}
    return {"model": name, "dof": b["model"].n_dof, "composition": b["composition"],
            "codegen_s": b["codegen_s"], "c_compile_s": b["c_compile_s"], "c_lines": b["c_lines"],
            "code_bytes": b["code_bytes"], "ns": times, "ratios": ratios, "instructions": ir,
            "instruction_ratios": ({r: ir[a] / ir[d] for r, (a, d) in RATIOS.items() if a in ir and d in ir}
                                   if ir else None),
            "max_rel_err": errs}


def _commit() -> dict:
    def git(*a):
        return subprocess.run(["git", "-C", str(ROOT), *a], capture_output=True, text=True).stdout.strip()
    return {"commit": git("rev-parse", "HEAD"), "dirty": bool(git("status", "--porcelain", "--untracked-files=no"))}


def run(models=MODELS, rounds: int = 21, target_us: float = 3000.0, count_instructions: bool = True,
        config="auto", progress=print) -> dict:
    """The side-by-side benchmark of `models`; see the module docstring."""
    from .fits import fit_exponent
    from .timing import machine
    import os
    tc = cpp.toolchain()
    pin_obj, pin_compile_s = cpp.pinocchio_object(tc, progress)
    t_start = time.perf_counter()
    load0 = os.getloadavg()[0]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in models:
            progress(f"side by side: {name}")
            wd = Path(tmp) / name
            wd.mkdir()
            rows.append(measure(name, wd, tc, pin_obj, rounds, target_us, count_instructions, config, progress))
    chains = [r for r in rows if r["model"].startswith("chain")]
    fits = {}
    for f in FUNCTIONS:
        ns = [r["dof"] for r in chains if f in r["ns"]]
        fits[f"{f}_ns"] = fit_exponent(ns, [r["ns"][f]["median"] for r in chains if f in r["ns"]])
        if all(r["instructions"] for r in chains):
            fits[f"{f}_instructions"] = fit_exponent(ns, [r["instructions"].get(f) for r in chains if f in r["ns"]])
    targets = {t: {"limit": lim, "met_everywhere": all(r["ratios"].get(t, 0) <= lim for r in rows),
                   "missed": [r["model"] for r in rows if r["ratios"].get(t, 0) > lim]}
               for t, lim in TARGETS.items()}
    return {
        "note": __doc__.strip(),
        **_commit(),
        "machine": machine(), "versions": cpp.versions(tc), "flags": tc.flags_record(),
        "rounds": rounds, "target_us_per_loop": target_us, "input_sets": K, "inline": str(config),
        "pinocchio_object_compile_s": pin_compile_s or None,
        "pinocchio_code_bytes": pinocchio_code_bytes(pin_obj),
        "load_average_1min": {"start": load0, "end": os.getloadavg()[0]},
        "models": rows,
        "side_by_side": [{"model": r["model"], "dof": r["dof"],
                          "ns": {f: r["ns"][f]["median"] for f in FUNCTIONS if f in r["ns"]}} for r in rows],
        "fits": fits, "targets": targets,
        "wall_s": time.perf_counter() - t_start,
    }


# ------------------------------------------------------------------ the table
def _form(composition: str) -> str:
    return {"inlined": "inlined", "per-subsystem calls": "composed"}.get(composition, "ID inlined, step composed")


def table(res: dict) -> str:
    cols = [("ID", "vdcgen_inverse_dynamics"), ("step", "vdcgen_controller_step"), ("Y", "vdcgen_regressor"),
            ("rnea", "pinocchio_rnea"), ("crba", "pinocchio_crba"), ("aba", "pinocchio_aba"),
            ("bodyY", "pinocchio_body_regressor")]
    hdr = (f"{'model':<16}{'dof':>4} " + "".join(f"{c:>8}" for c, _ in cols)
           + f"{'ID/rnea':>9}{'step/rnea':>10}{'Y/bodyY':>9}  form")
    lines = ["median ns per call (C++ Pinocchio and generated C in one process, "
             f"{res['flags']['cxx'].split()[1]}, {res['rounds']} interleaved rounds)", hdr, "-" * len(hdr)]
    for r in res["models"]:
        ns = r["ns"]
        cells = "".join(f"{ns[f]['median']:>8.0f}" if f in ns else f"{'-':>8}" for _, f in cols)
        ra = r["ratios"]

        def rc(key, width):
            if key not in ra:
                return f"{'-':>{width}}"
            mark = "*" if key in TARGETS and ra[key] > TARGETS[key] else " "
            return f"{ra[key]:>{width - 1}.2f}{mark}"
        lines.append(f"{r['model']:<16}{r['dof']:>4} {cells}{rc('inverse_dynamics_to_rnea', 9)}"
                     f"{rc('controller_step_to_rnea', 10)}{rc('regressor_to_body_regressor', 9)}  "
                     f"{_form(r['composition'])}")
    t = res["targets"]
    lines.append("targets: ID/rnea <= 0.5 " + ("met everywhere" if t["inverse_dynamics_to_rnea"]["met_everywhere"]
                                                else "missed at " + ", ".join(t["inverse_dynamics_to_rnea"]["missed"]))
                 + "; step/rnea <= 1.5 " + ("met everywhere" if t["controller_step_to_rnea"]["met_everywhere"]
                                             else "missed at " + ", ".join(t["controller_step_to_rnea"]["missed"]))
                 + " (* = missed)")
    if any(r["instructions"] for r in res["models"]):
        lines.append("instructions per call (callgrind):")
        lines.append(f"{'model':<16}{'dof':>4} " + "".join(f"{c:>8}" for c, _ in cols) + f"{'ID/rnea':>9}{'step/rnea':>10}")
        for r in res["models"]:
            ir = r["instructions"] or {}
            cells = "".join(f"{ir[f]:>8.0f}" if f in ir else f"{'-':>8}" for _, f in cols)
            q = r["instruction_ratios"] or {}
            lines.append(f"{r['model']:<16}{r['dof']:>4} {cells}{q.get('inverse_dynamics_to_rnea', 0):>9.2f}"
                         f"{q.get('controller_step_to_rnea', 0):>10.2f}")
    lines.append(f"commit {res['commit'][:10]}{' (dirty)' if res['dirty'] else ''}; load average "
                 f"{res['load_average_1min']['start']:.1f} -> {res['load_average_1min']['end']:.1f}")
    return "\n".join(lines)


def main(argv=None) -> int:
    import argparse
    ap = argparse.ArgumentParser(prog="python -m bench.side_by_side", description=__doc__.splitlines()[0])
    ap.add_argument("models", nargs="*", default=list(MODELS), help=f"default: {' '.join(MODELS)}")
    ap.add_argument("--rounds", type=int, default=21)
    ap.add_argument("--target-us", type=float, default=3000.0)
    ap.add_argument("--no-callgrind", action="store_true")
    ap.add_argument("--inline", default="auto", choices=("auto", "always", "never"))
    a = ap.parse_args(argv)
    res = run(tuple(a.models), a.rounds, a.target_us, not a.no_callgrind, a.inline,
              progress=lambda m: print(m, flush=True))
    print(table(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
