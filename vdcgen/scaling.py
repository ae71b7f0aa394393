"""The scaling benchmark: VDC against Pinocchio's RNEA and a Lagrangian closed form, N = 2 ... 32.

Chains. `chain_spec_text(n, seed)` writes the spec of a random, non-planar serial chain of n
moving joints: random origins (offsets and rpy), random unit joint axes (never axis-aligned on
purpose), about one prismatic joint in six, random masses, COMs and full (non-diagonal,
physically consistent) inertia tensors; a tool frame on the last link with a 3-axis contact, a
target impedance and ideal actuators, so `vdcgen compile` emits the controller step too.

Per N, measured in one process (`measure_vdc`):
  * codegen time: `write_directory` (symbolic model + CasADi codegen + files) in s;
  * C compile time of the emitted library (`cc -O2`, every function, uncached);
  * instructions per call of `<name>_inverse_dynamics` and `<name>_controller_step`, counted by
    `valgrind --tool=callgrind --toggle-collect=<function>` on vdcgen's C timing driver;
  * ns per call of both in a C loop (`vdcgen.harness.time_in_c`);
  * `pinocchio.rnea` on the same chain (`Model.to_pinocchio()`), timed through its Python
    binding with timeit: the time includes the binding's call overhead (~0.3-0.5 µs here).

The Lagrangian closed form (`lagrangian_function`) is built with CasADi SX from the same spec:
M(q) = Σ mᵢ J_vᵢᵀ J_vᵢ + J_ωᵢᵀ Rᵢ Iᵢ Rᵢᵀ J_ωᵢ (kinetic energy through the Jacobians of the link
velocities), C(q, q̇) from the Christoffel symbols of M, g(q) = ∂V/∂q, and τ = M q̈ + C q̇ + g;
one SX function (q, q̇, q̈) → (τ, M, C, g), with CasADi's common-subexpression elimination
(`casadi.cse`) applied, emitted by CasADi's C code generator and measured the same way. Each
Lagrangian N runs in a child process with a deadline; N grows while the total stays within the
budget (10 min) and stops after an N that took more than ~3 min, or one that did not finish.

Growth exponents: least squares of log(y) on log(N) (`fit_exponent`).
Results: `run()` → dict, stored by `vdcgen.bench` under "scaling" in bench/results.json, plot in
bench/scaling.png.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

NS = (2, 4, 8, 16, 32)
LAGRANGIAN_BUDGET_S = 600.0
LAGRANGIAN_STOP_S = 180.0


# ------------------------------------------------------------------ random chains
def _num(x: float) -> str:
    return f"{float(x):.12g}" if abs(x) >= 1e-4 or x == 0 else f"{float(x):.12e}"


def _vec(v) -> str:
    return "[" + ", ".join(_num(x) for x in v) + "]"


def _random_rotation(rng) -> np.ndarray:
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q @ np.diag(np.sign(np.diag(R)))
    return Q if np.linalg.det(Q) > 0 else -Q


def chain_spec_text(n: int, seed: int = 0, name: str | None = None) -> str:
    """YAML text of a random non-planar serial chain with n moving joints (see module doc)."""
    rng = np.random.default_rng([n, seed])
    name = name or f"chain{n}"
    bodies, joints, acts = [], [], []
    for k in range(n):
        m = rng.uniform(0.5, 3.0) * (1.0 - 0.5 * k / max(1, n))
        com = rng.uniform(-0.08, 0.08, size=3) + np.array([0.0, 0.0, 0.05])
        a, b = rng.uniform(0.004, 0.04, size=2)
        c = rng.uniform(abs(a - b) + 1e-3, a + b - 1e-4) if a + b - 1e-4 > abs(a - b) + 1e-3 else (a + b) / 2
        Rb = _random_rotation(rng)
        I = Rb @ np.diag([a, b, c]) * m @ Rb.T
        bodies.append(f"  - {{name: link{k + 1}, mass: {_num(m)}, com: {_vec(com)},\n"
                      f"     inertia: {{ixx: {_num(I[0, 0])}, iyy: {_num(I[1, 1])}, izz: {_num(I[2, 2])}, "
                      f"ixy: {_num(I[0, 1])}, ixz: {_num(I[0, 2])}, iyz: {_num(I[1, 2])}}}}}")
        prismatic = k > 0 and rng.uniform() < 1 / 6
        d = rng.normal(size=3)
        xyz = d / np.linalg.norm(d) * rng.uniform(0.08, 0.25) if k > 0 else np.array([0.0, 0.0, 0.1])
        rpy = rng.uniform(-math.pi, math.pi, size=3)
        ax = rng.normal(size=3)
        ax /= np.linalg.norm(ax)
        jt = "prismatic" if prismatic else "revolute"
        lim = "{lower: -0.2, upper: 0.2}" if prismatic else "{lower: -3.1, upper: 3.1}"
        joints.append(f"  - {{name: j{k + 1}, type: {jt}, parent: {'base' if k == 0 else f'link{k}'}, "
                      f"child: link{k + 1},\n     origin: {{xyz: {_vec(xyz)}, rpy: {_vec(rpy)}}}, "
                      f"axis: {_vec(ax)}, limits: {lim}}}")
        acts.append(f"  - {{name: m{k + 1}, joint: j{k + 1}, type: ideal}}")
    return "\n".join([
        f"# Random non-planar serial chain, {n} moving joints, seed {seed} (vdcgen/scaling.py).",
        f"name: {name}", "gravity: [0.0, 0.0, -9.81]", "sample_time: 0.001", "", "bodies:", *bodies,
        "", "joints:", *joints, "", "actuators:", *acts, "",
        "frames:", f"  - {{name: tool, body: link{n}, origin: {{xyz: [0.0, 0.0, 0.08]}}}}", "",
        "contact: {frame: tool, axes: [x, y, z], force: measured}", "",
        "impedance: {D_d: [400.0, 400.0, 400.0], K_d: [4000.0, 4000.0, 4000.0], gains: condition_1}", "",
        "control:", "  default: {K: [200.0, 200.0, 200.0, 20.0, 20.0, 20.0], rho: 1.0e-3}", ""])


def chain_model(n: int, seed: int = 0):
    from .model import Model
    from .spec import parse_spec
    return Model(parse_spec(chain_spec_text(n, seed), f"<chain{n}>"))


def random_state(model, seed: int = 0):
    rng = np.random.default_rng(seed)
    lo = np.array([j.lower for j in model.joints])
    hi = np.array([j.upper for j in model.joints])
    q = rng.uniform(lo, hi)
    dq, ddq = rng.normal(size=(2, model.n_dof))
    return q, dq, ddq


# ------------------------------------------------------------------ Lagrangian closed form
def lagrangian_function(spec, name: str | None = None, cse: bool = True):
    """CasADi SX Function (q, dq, ddq) → (tau, M, C, g) of the spec's machine, Euler-Lagrange.

    Forward kinematics as SX in q gives each body's pose (Rᵢ, pᵢ) and COM cᵢ in base axes;
    J_vᵢ = ∂cᵢ/∂q (AD), J_ωᵢ has the base-axes joint axes of the revolute ancestors as columns.
    M = Σ mᵢ J_vᵢᵀ J_vᵢ + J_ωᵢᵀ (Rᵢ Iᵢ Rᵢᵀ) J_ωᵢ, the Christoffel form
    C = ½ (Σₖ q̇ₖ ∂M/∂qₖ + B − Bᵀ), B = [∂M/∂q₁ q̇, ..., ∂M/∂qₙ q̇],  g = ∂V/∂q, V = −Σ mᵢ gᵀ cᵢ.
    """
    import casadi as ca

    from .spec import BASE
    from .dynamics.spatial import rpy_matrix
    moving = [j for j in spec.joints if j.type != "fixed"]
    n = len(moving)
    q, dq, ddq = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("ddq", n)
    index = {j.name: i for i, j in enumerate(moving)}
    pose = {BASE: (ca.SX.eye(3), ca.SX.zeros(3, 1), [])}     # R, p, [(index, axis in base) of revolute ancestors]
    g_vec = ca.DM(spec.gravity)
    M = ca.SX.zeros(n, n)
    V = 0
    for j in spec.joints:
        R0, p0, anc = pose[j.parent]
        Ro = ca.DM(rpy_matrix(j.origin.rpy))
        R1 = ca.mtimes(R0, Ro)
        p1 = p0 + ca.mtimes(R0, ca.DM(j.origin.xyz))
        a = ca.DM(j.axis)
        anc = list(anc)
        if j.type == "revolute":
            qi = q[index[j.name]]
            K = ca.DM(_skew(j.axis))
            Rq = ca.DM.eye(3) + ca.sin(qi) * K + (1 - ca.cos(qi)) * ca.mtimes(K, K)
            anc.append((index[j.name], ca.mtimes(R1, a)))
            R1 = ca.mtimes(R1, Rq)
        elif j.type == "prismatic":
            p1 = p1 + ca.mtimes(R1, a) * q[index[j.name]]
        pose[j.child] = (R1, p1, anc)
        b = spec.body(j.child)
        c = p1 + ca.mtimes(R1, ca.DM(b.com))
        Jv = ca.jacobian(c, q)
        Jw = ca.SX.zeros(3, n)
        for k, z in anc:
            Jw[:, k] = z
        Iw = ca.mtimes([R1, ca.DM(b.inertia.matrix()), R1.T])
        M += b.mass * ca.mtimes(Jv.T, Jv) + ca.mtimes([Jw.T, Iw, Jw])
        V -= b.mass * ca.dot(g_vec, c)
    A = ca.SX.zeros(n, n)
    Bcols = []
    for k in range(n):
        Dk = ca.jacobian(M, q[k])                    # n² x 1, column-major vec of ∂M/∂q_k
        Dk = ca.reshape(Dk, n, n)
        A += dq[k] * Dk
        Bcols.append(ca.mtimes(Dk, dq))
    B = ca.horzcat(*Bcols)
    C = 0.5 * (A + B - B.T)
    g = ca.gradient(V, q)
    tau = ca.mtimes(M, ddq) + ca.mtimes(C, dq) + g
    outs = [tau, M, C, g]
    if cse and hasattr(ca, "cse"):
        outs = ca.cse(outs)
    return ca.Function(name or f"{spec.name}_lagrangian", [q, dq, ddq], outs,
                       ["q", "dq", "ddq"], ["tau", "M", "C", "g"])


def _skew(a):
    x, y, z = (float(v) for v in a)
    return [[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]]


def write_lagrangian_c(f, out_dir: Path) -> Path:
    import casadi as ca
    out_dir.mkdir(parents=True, exist_ok=True)
    cg = ca.CodeGenerator(f.name(), {"with_header": False, "verbose": False})
    cg.add(f)
    cg.generate(str(out_dir) + "/")
    return out_dir / f"{f.name()}.c"


# ------------------------------------------------------------------ measuring
def compile_object(c_file: Path, timeout: float | None = None) -> tuple[Path, float]:
    """`cc -O2 -std=c99 -fPIC -c` (the harness's flags, without linking): (object file, seconds).

    The one real compilation per library: the shared library and the timing driver are then
    linked from this object (vdcgen.harness accepts it among its `c_files`), so a large
    generated file is not compiled twice.
    """
    from .harness.build import BASE_FLAGS, CompileError, compiler_command
    obj = c_file.with_suffix(".o")
    cmd = [*compiler_command(), *BASE_FLAGS, "-fPIC", "-c", str(c_file), "-o", str(obj)]
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        raise CompileError(f"C compilation timed out after {timeout} s", cmd=cmd) from exc
    if proc.returncode != 0:
        raise CompileError(f"C compilation of {c_file.name} failed: {proc.stderr[-2000:]}", cmd=cmd,
                           stderr=proc.stderr, returncode=proc.returncode)
    return obj, time.perf_counter() - t0


def valgrind_available() -> bool:
    return shutil.which("valgrind") is not None


def instruction_count(c_files, function: str, inputs, n_calls: int = 10, cache_dir=None,
                      timeout: float = 600) -> float | None:
    """Instructions per call of `function`, by callgrind on vdcgen's C timing driver.

    The driver (vdcgen.harness.run_c_loop's executable) runs under
    `valgrind --tool=callgrind --toggle-collect=<function>`, which counts only inside the
    function (and what it calls). It runs twice, with 2 and 2 + n_calls calls, and the difference
    of the two totals is divided by n_calls, so one-time costs (lazy symbol binding of sin and
    cos on the first call, cold paths) drop out. Returns None without valgrind.
    """
    if not valgrind_available():
        return None
    from .harness import run_c_loop
    from .harness.build import compile_library
    from .harness.cfunction import CFunction, load_library
    res = run_c_loop(c_files, function, inputs, 1, repeats=1, warmup=0, cache_dir=cache_dir)
    lib = load_library(compile_library(c_files, cache_dir=cache_dir), sources=c_files)
    f = CFunction(lib, function)
    try:
        f.load_inputs(list(inputs))
        payload = b"".join(np.ascontiguousarray(nz, dtype=np.float64).tobytes() for nz in f.nz_in)
    finally:
        f.close()

    def total(calls: int) -> float:
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "callgrind.out"
            cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                   f"--toggle-collect={function}", str(res.executable), str(calls), "1", "0"]
            proc = subprocess.run(cmd, input=payload, capture_output=True, timeout=timeout)
            if proc.returncode != 0:
                raise RuntimeError(f"callgrind failed: {proc.stderr.decode(errors='replace')[-500:]}")
            for line in out.read_text().splitlines():
                if line.startswith("summary:") or line.startswith("totals:"):
                    return float(line.split()[1])
        raise RuntimeError("callgrind output has no summary line")
    return (total(2 + n_calls) - total(2)) / n_calls


def _calls_for(ns_estimate: float, target_s: float = 0.15) -> int:
    return int(min(1_000_000, max(50, target_s * 1e9 / max(ns_estimate, 1.0))))


def time_c(c_files, function, inputs, cache_dir, instructions=None, target_s: float = 0.15):
    """vdcgen.harness's C loop (the time_in_c path), best of 3; returns the CLoopResult, whose
    `outputs` are the function's outputs after the last call (checked against Pinocchio)."""
    from .harness import run_c_loop
    est = instructions / 6.0 if instructions else 5_000.0      # ~6 instructions per ns here
    return run_c_loop(c_files, function, inputs, _calls_for(est, target_s), repeats=3, cache_dir=cache_dir)


def _rel(a, b) -> float:
    a, b = np.ravel(a), np.ravel(b)
    return float(np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b))))


def pinocchio_rnea_ns(pm, q, dq, ddq, target_s: float = 0.2) -> float:
    """pinocchio.rnea timed through its Python binding (timeit, best of 5): includes call overhead."""
    import pinocchio as pin
    data = pm.createData()
    t1 = timeit.timeit(lambda: pin.rnea(pm, data, q, dq, ddq), number=200) / 200
    number = int(min(200_000, max(100, target_s / max(t1, 1e-9))))
    best = min(timeit.repeat(lambda: pin.rnea(pm, data, q, dq, ddq), number=number, repeat=5))
    return best / number * 1e9


def python_call_overhead_ns() -> float:
    """A no-op Python call through timeit, for scale (the binding adds its own on top)."""
    f = (lambda: None)
    return min(timeit.repeat(f, number=200_000, repeat=5)) / 200_000 * 1e9


def measure_vdc(n: int, seed: int = 0, workdir: Path | None = None, progress=print,
                count_instructions: bool = True, target_s: float = 0.15) -> dict:
    """One VDC chain: codegen, compile, instructions and C-loop time of inverse dynamics and
    controller step, pinocchio.rnea's time; the timed C outputs are checked against rnea."""
    import pinocchio as pin
    from .emit.writer import write_directory
    from .controller.step import initial_state
    model = chain_model(n, seed)
    q, dq, ddq = random_state(model, seed)
    tmp_ctx = tempfile.TemporaryDirectory() if workdir is None else None
    root = Path(tmp_ctx.name) if tmp_ctx else Path(workdir)
    try:
        out = root / model.name
        cache = root / "cache"
        progress(f"  VDC N={n}: codegen ...")
        t0 = time.perf_counter()
        # per-subsystem calls at every N, so that the growth fit measures one kind of code
        timings = write_directory(model, out, progress=lambda *a: None, config="never")
        codegen_s = time.perf_counter() - t0
        c_file = out / f"{model.name}.c"
        progress(f"  VDC N={n}: codegen {codegen_s:.2f} s, {timings['c_lines']} C lines; compiling ...")
        obj, compile_s = compile_object(c_file)
        from .emit.function_set import function_set
        fs = {e.short: e.function for e in function_set(model, "never")}
        f = fs["controller_step"]
        step_in = [initial_state(model)] + [np.full(f.size_in(i), 0.1) for i in range(1, f.n_in())]
        id_fn, step_fn = f"{model.name}_inverse_dynamics", f"{model.name}_controller_step"
        progress(f"  VDC N={n}: compile {compile_s:.2f} s; counting and timing ...")
        id_ir = instruction_count([obj], id_fn, [q, dq, ddq], cache_dir=cache) if count_instructions else None
        step_ir = instruction_count([obj], step_fn, step_in, cache_dir=cache) if count_instructions else None
        id_run = time_c([obj], id_fn, [q, dq, ddq], cache, id_ir, target_s)
        step_run = time_c([obj], step_fn, step_in, cache, step_ir, target_s)
        id_ns, step_ns = id_run.ns_per_call, step_run.ns_per_call
    finally:
        if tmp_ctx:
            tmp_ctx.cleanup()
    pm = model.to_pinocchio()
    rnea_ns = pinocchio_rnea_ns(pm, q, dq, ddq, target_s)
    tau_rnea = pin.rnea(pm, pm.createData(), q, dq, ddq)
    id_err = _rel(id_run.outputs[0], tau_rnea)
    if not id_err <= 1e-9:
        raise RuntimeError(f"chain{n}: emitted inverse dynamics differ from pinocchio.rnea ({id_err:.3g})")
    if not all(np.all(np.isfinite(o)) for o in step_run.outputs):
        raise RuntimeError(f"chain{n}: the controller step returned non-finite outputs")
    return {"n": n, "seed": seed, "codegen_s": codegen_s, "symbolic_s": timings["symbolic_s"],
            "c_lines": timings["c_lines"], "c_compile_s": compile_s,
            "inverse_dynamics_instructions": id_ir, "controller_step_instructions": step_ir,
            "inverse_dynamics_ns": id_ns, "controller_step_ns": step_ns,
            "pinocchio_rnea_python_ns": rnea_ns, "inverse_dynamics_rel_err_vs_rnea": id_err}


def measure_lagrangian(n: int, seed: int = 0, workdir: Path | None = None, progress=print,
                       compile_timeout: float | None = None, count_instructions: bool = True,
                       target_s: float = 0.15) -> dict:
    """One Lagrangian closed form: SX build + codegen, compile, instructions and C-loop time;
    the timed C τ = M q̈ + C q̇ + g is checked against pinocchio.rnea."""
    import pinocchio as pin
    model = chain_model(n, seed)
    q, dq, ddq = random_state(model, seed)
    tmp_ctx = tempfile.TemporaryDirectory() if workdir is None else None
    root = Path(tmp_ctx.name) if tmp_ctx else Path(workdir)
    try:
        progress(f"  Lagrangian N={n}: building SX ...")
        t0 = time.perf_counter()
        f = lagrangian_function(model.spec, f"{model.name}_lagrangian")
        symbolic_s = time.perf_counter() - t0
        c_file = write_lagrangian_c(f, root / "lagrangian")
        codegen_s = time.perf_counter() - t0
        c_lines = c_file.read_text().count("\n")
        progress(f"  Lagrangian N={n}: codegen {codegen_s:.2f} s ({f.n_nodes()} SX nodes, {c_lines} C lines); "
                 "compiling ...")
        cache = root / "cache"
        obj, compile_s = compile_object(c_file, compile_timeout)
        fn = f.name()
        progress(f"  Lagrangian N={n}: compile {compile_s:.2f} s; counting and timing ...")
        ir = instruction_count([obj], fn, [q, dq, ddq], n_calls=4, cache_dir=cache) \
            if count_instructions else None
        run_ = time_c([obj], fn, [q, dq, ddq], cache, ir, target_s)
        ns = run_.ns_per_call
    finally:
        if tmp_ctx:
            tmp_ctx.cleanup()
    pm = model.to_pinocchio()
    err = _rel(run_.outputs[0], pin.rnea(pm, pm.createData(), q, dq, ddq))
    if not err <= 1e-9:
        raise RuntimeError(f"chain{n}: the Lagrangian M q̈ + C q̇ + g differs from pinocchio.rnea ({err:.3g})")
    return {"n": n, "seed": seed, "codegen_s": codegen_s, "symbolic_s": symbolic_s, "sx_nodes": f.n_nodes(),
            "c_lines": c_lines, "c_compile_s": compile_s, "instructions": ir, "ns": ns,
            "tau_rel_err_vs_rnea": err}


def _lagrangian_child(n: int, seed: int, out_json: str, target_s: float) -> int:
    res = measure_lagrangian(n, seed, progress=lambda m: print(m, flush=True), target_s=target_s)
    Path(out_json).write_text(json.dumps(res))
    return 0


def measure_lagrangian_bounded(n: int, seed: int, deadline_s: float, progress=print,
                               target_s: float = 0.15) -> dict:
    """measure_lagrangian in a child process (own session); killed with its compiler after deadline_s."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "res.json"
        cmd = [sys.executable, "-m", "vdcgen.scaling", "--lagrangian-child", str(n), str(seed), str(out),
               str(target_s)]
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                start_new_session=True)
        lines = []
        import threading

        def pump():
            for line in proc.stdout:
                lines.append(line.rstrip())
                progress(line.rstrip())
        th = threading.Thread(target=pump, daemon=True)
        th.start()
        rc = None
        while rc is None:
            left = deadline_s - (time.perf_counter() - t0)
            if left <= 0:
                break
            try:
                rc = proc.wait(timeout=min(30.0, left))
            except subprocess.TimeoutExpired:
                progress(f"  Lagrangian N={n}: {time.perf_counter() - t0:.0f} s so far "
                         f"(deadline {deadline_s:.0f} s)")
        if rc is None:
            os.killpg(proc.pid, signal.SIGKILL)         # the child and its compiler
            proc.wait()
            th.join(timeout=5)
            stage = lines[-1].strip() if lines else "start"
            return {"n": n, "seed": seed, "finished": False, "wall_s": time.perf_counter() - t0,
                    "stopped": f"did not finish within {deadline_s:.0f} s (last stage: {stage})"}
        th.join(timeout=5)
        wall = time.perf_counter() - t0
        if rc != 0 or not out.is_file():
            return {"n": n, "seed": seed, "finished": False, "wall_s": wall,
                    "stopped": f"child failed (exit {rc}): " + " | ".join(lines[-3:])}
        res = json.loads(out.read_text())
        res.update(finished=True, wall_s=wall)
        return res


# ------------------------------------------------------------------ fitting, the run, the plot
def fit_exponent(ns, ys) -> dict | None:
    """Least squares of log y = log c + p log N; returns {"exponent": p, "coefficient": c, "points": k}."""
    pts = [(float(n), float(y)) for n, y in zip(ns, ys) if y is not None and y > 0]
    if len(pts) < 2:
        return None
    x = np.log([p[0] for p in pts])
    y = np.log([p[1] for p in pts])
    p, logc = np.polyfit(x, y, 1)
    return {"exponent": float(p), "coefficient": float(math.exp(logc)), "points": len(pts)}


def crossover(ns, lag, vdc) -> dict:
    """First N where the Lagrangian form costs more than the VDC step (measured), and the N where
    the fitted power laws cross."""
    first = next((n for n, a, b in zip(ns, lag, vdc) if a is not None and b is not None and a > b), None)
    fa, fb = fit_exponent(ns, lag), fit_exponent(ns, vdc)
    fitted = None
    if fa and fb and fa["exponent"] != fb["exponent"]:
        fitted = (fb["coefficient"] / fa["coefficient"]) ** (1.0 / (fa["exponent"] - fb["exponent"]))
    return {"first_measured_n_lagrangian_slower": first, "fitted_crossover_n": fitted}


def run(ns=NS, seed: int = 0, lagrangian_budget_s: float = LAGRANGIAN_BUDGET_S,
        lagrangian_stop_s: float = LAGRANGIAN_STOP_S, progress=print, target_s: float = 0.15) -> dict:
    """The whole benchmark; `target_s` is the length of one timed C loop (tests pass a tiny one)."""
    t_start = time.perf_counter()
    vdc = []
    for n in ns:
        progress(f"scaling: VDC chain N={n}")
        vdc.append(measure_vdc(n, seed, progress=progress, target_s=target_s))
    lag = []
    used = 0.0
    stop = None
    for n in ns:
        remaining = lagrangian_budget_s - used
        if remaining <= 1:
            stop = f"budget of {lagrangian_budget_s:.0f} s used up before N={n}"
            break
        progress(f"scaling: Lagrangian chain N={n} (budget left {remaining:.0f} s)")
        r = measure_lagrangian_bounded(n, seed, remaining, progress, target_s)
        used += r["wall_s"]
        lag.append(r)
        if not r["finished"]:
            stop = f"N={n} {r['stopped']}"
            break
        if r["wall_s"] > lagrangian_stop_s:
            if n != ns[-1]:
                stop = f"N={n} took {r['wall_s']:.0f} s (> {lagrangian_stop_s:.0f} s): larger N not attempted"
            break
    done = [r for r in lag if r["finished"]]
    nsv = [r["n"] for r in vdc]
    nsl = [r["n"] for r in done]
    fits = {
        "vdc_controller_step_instructions": fit_exponent(nsv, [r["controller_step_instructions"] for r in vdc]),
        "vdc_controller_step_ns": fit_exponent(nsv, [r["controller_step_ns"] for r in vdc]),
        "vdc_inverse_dynamics_instructions": fit_exponent(nsv, [r["inverse_dynamics_instructions"] for r in vdc]),
        "vdc_inverse_dynamics_ns": fit_exponent(nsv, [r["inverse_dynamics_ns"] for r in vdc]),
        "vdc_codegen_s": fit_exponent(nsv, [r["codegen_s"] for r in vdc]),
        "vdc_c_compile_s": fit_exponent(nsv, [r["c_compile_s"] for r in vdc]),
        "pinocchio_rnea_python_ns": fit_exponent(nsv, [r["pinocchio_rnea_python_ns"] for r in vdc]),
        "lagrangian_instructions": fit_exponent(nsl, [r["instructions"] for r in done]),
        "lagrangian_ns": fit_exponent(nsl, [r["ns"] for r in done]),
        "lagrangian_codegen_s": fit_exponent(nsl, [r["codegen_s"] for r in done]),
        "lagrangian_c_compile_s": fit_exponent(nsl, [r["c_compile_s"] for r in done]),
    }
    # the Pinocchio time carries a constant per-call cost (the Python binding): a + b N shows it
    ovh = python_call_overhead_ns()
    lin = np.polyfit(nsv, [r["pinocchio_rnea_python_ns"] for r in vdc], 1) if len(nsv) >= 2 else None
    rnea_linear = {"intercept_ns": float(lin[1]), "ns_per_dof": float(lin[0])} if lin is not None else None
    by_n = {r["n"]: r for r in vdc}
    lag_ns, lag_ir = [r["ns"] for r in done], [r["instructions"] for r in done]
    cross = {
        "time_vs_controller_step": crossover(nsl, lag_ns, [by_n[n]["controller_step_ns"] for n in nsl]),
        "time_vs_inverse_dynamics": crossover(nsl, lag_ns, [by_n[n]["inverse_dynamics_ns"] for n in nsl]),
        "instructions_vs_controller_step": crossover(
            nsl, lag_ir, [by_n[n]["controller_step_instructions"] for n in nsl]),
        "instructions_vs_inverse_dynamics": crossover(
            nsl, lag_ir, [by_n[n]["inverse_dynamics_instructions"] for n in nsl]),
    }
    return {
        "note": __doc__.strip(),
        "machine": _machine(),
        "ns": list(ns), "seed": seed, "valgrind": valgrind_available(),
        "python_noop_call_ns": ovh,
        "vdc": vdc, "lagrangian": lag,
        "lagrangian_largest_n": max(nsl) if nsl else None,
        "lagrangian_stopped": stop or "every N finished",
        "lagrangian_budget_s": lagrangian_budget_s, "lagrangian_wall_s": used,
        "fits": fits, "pinocchio_rnea_linear_fit": rnea_linear,
        "crossover": cross,
        "goal": {
            "controller_step_exponent_le_1_2": (fits["vdc_controller_step_instructions"] or {}).get("exponent", 99) <= 1.2,
            "controller_step_le_rnea_at_every_n": all(r["controller_step_ns"] <= r["pinocchio_rnea_python_ns"]
                                                      for r in vdc),
            "inverse_dynamics_le_rnea_at_every_n": all(r["inverse_dynamics_ns"] <= r["pinocchio_rnea_python_ns"]
                                                       for r in vdc),
        },
        "total_wall_s": time.perf_counter() - t_start,
    }


def _machine() -> dict:
    import platform
    cpu = ""
    try:
        cpu = next((ln.split(":", 1)[1].strip() for ln in Path("/proc/cpuinfo").read_text().splitlines()
                    if ln.startswith("model name")), "")
    except OSError:
        pass
    from .harness.build import compiler_command, compiler_version
    try:
        cc = compiler_version(compiler_command()).splitlines()[0]
    except Exception:   # noqa: BLE001 - informational only
        cc = "?"
    return {"cpu": cpu or platform.processor(), "cores": os.cpu_count(), "platform": platform.platform(),
            "cc": cc, "python": platform.python_version()}


def table(res: dict) -> str:
    lag = {r["n"]: r for r in res["lagrangian"]}
    hdr = (f"{'N':>3} {'gen s':>7} {'cc s':>7} {'ID Ir':>9} {'step Ir':>9} {'ID ns':>8} {'step ns':>9} "
           f"{'rnea ns':>8} | {'L gen s':>8} {'L cc s':>8} {'L Ir':>10} {'L ns':>9}")
    lines = [hdr, "-" * len(hdr)]

    def f(x, fmt):
        return format(x, fmt) if x is not None else "-"
    for r in res["vdc"]:
        L = lag.get(r["n"])
        if L and L.get("finished"):
            ltxt = (f"{L['codegen_s']:>8.2f} {L['c_compile_s']:>8.2f} {f(L['instructions'], '>10.0f')} "
                    f"{L['ns']:>9.0f}")
        elif L:
            ltxt = f"{'stopped: ' + L['stopped'][:60]}"
        else:
            ltxt = f"{'not run':>8}"
        lines.append(f"{r['n']:>3} {r['codegen_s']:>7.2f} {r['c_compile_s']:>7.2f} "
                     f"{f(r['inverse_dynamics_instructions'], '>9.0f')} {f(r['controller_step_instructions'], '>9.0f')} "
                     f"{r['inverse_dynamics_ns']:>8.0f} {r['controller_step_ns']:>9.0f} "
                     f"{r['pinocchio_rnea_python_ns']:>8.0f} | {ltxt}")
    lines.append("growth exponents (least squares on log-log):")
    for k, v in res["fits"].items():
        if v:
            lines.append(f"  {k:<44} N^{v['exponent']:.2f}   ({v['points']} points)")
    lines.append(f"Lagrangian form: largest N {res['lagrangian_largest_n']}; {res['lagrangian_stopped']}")
    for key, what in (("controller_step", "VDC controller step"), ("inverse_dynamics", "VDC inverse dynamics")):
        parts = []
        for kind in ("instructions", "time"):
            c = res["crossover"][f"{kind}_vs_{key}"]
            first = c["first_measured_n_lagrangian_slower"]
            fit = c["fitted_crossover_n"]
            parts.append(f"{kind}: " + (f"from N = {first}" if first else "not within the measured N")
                         + (f", fitted laws cross at N = {fit:.1f}" if fit else ""))
        lines.append(f"Lagrangian form costlier than the {what} - " + "; ".join(parts))
    lf = res.get("pinocchio_rnea_linear_fit")
    if lf:
        lines.append(f"pinocchio.rnea via Python, linear fit: {lf['intercept_ns']:.0f} ns + "
                     f"{lf['ns_per_dof']:.0f} ns/DOF (the intercept is mostly the binding's call cost)")
    lines.append("rnea is pinocchio.rnea through its Python binding (timeit; includes a call overhead, a no-op "
                 f"Python call is {res['python_noop_call_ns']:.0f} ns); C through a C loop; Ir = instructions per "
                 "call (callgrind).")
    return "\n".join(lines)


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


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "--lagrangian-child":
        return _lagrangian_child(int(argv[1]), int(argv[2]), argv[3], float(argv[4]))
    ns = tuple(int(a) for a in argv) if argv else NS
    res = run(ns, progress=lambda m: print(m, flush=True))
    print(table(res))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
