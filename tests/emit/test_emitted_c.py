"""Emitted C against CasADi, against the symbolic model and Pinocchio; build hygiene; sanitizers."""
import filecmp
import json
import shutil
import subprocess

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from vdcgen.emit.manifest import c_sources
from vdcgen.emit.function_set import function_set
from vdcgen.harness import Harness
from vdcgen.dynamics import rigid_body as rb
from vdcgen.controller.step import initial_state

from ..conftest import ROOT
from .conftest import SANITIZE, cc as _cc, operating_inputs

N_RANDOM = 1000


def _rel(a, b):
    """Largest error relative to the largest magnitude of the reference output."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1e-300, float(np.max(np.abs(b)))))


def random_inputs(model, f: ca.Function, rng):
    """Physically sensible random inputs for every emitted function, by input name."""
    x0 = initial_state(model) if f.name().endswith(("controller_step", "diagnostics")) else None
    args = []
    for i in range(f.n_in()):
        name, shape = f.name_in(i), f.size_in(i)
        if name == "state":
            v = x0 * (1 + 0.1 * rng.normal(size=x0.shape)) + 0.01 * rng.normal(size=x0.shape)
        elif name in ("pa", "pb"):
            v = rng.uniform(1.5e6, 18e6, size=shape)
        elif name == "q":
            lo = np.array([j.lower for j in model.joints])
            hi = np.array([j.upper for j in model.joints])
            v = rng.uniform(lo, hi).reshape(shape)
        elif name == "chi_d":
            v = rng.uniform(-0.5, 0.5, size=shape) + np.resize(np.array([2.0, -0.5, 0.3]), shape[0]).reshape(shape)
        elif name == "f_contact" or name == "f_d":
            v = rng.normal(size=shape) * 1e3
        else:
            v = rng.normal(size=shape)
        args.append(np.asarray(v, float).reshape(shape))
    return args


STEP_SHAPED = ("controller_step", "diagnostics")     # the step's inputs; a code to tell a fault


@pytest.fixture(scope="module")
def libraries(emitted):
    return {name: Harness.from_sources(c_sources(d)) for name, (model, d) in emitted.items()}


def test_committed_generated_is_up_to_date(emitted):
    """generated/<spec>/ equals a fresh generation byte for byte."""
    for name, (_, d) in emitted.items():
        committed = ROOT / "generated" / name
        assert committed.is_dir(), f"generated/{name} missing: run make generated"
        cmp = filecmp.dircmp(committed, d)
        assert not cmp.left_only and not cmp.right_only, (cmp.left_only, cmp.right_only)
        _, mismatch, errors = filecmp.cmpfiles(committed, d, cmp.common_files, shallow=False)
        assert not mismatch and not errors, f"stale generated/{name}: {mismatch}; run make generated"


def test_manifest_lists_every_function(emitted):
    for name, (model, d) in emitted.items():
        man = json.loads((d / "manifest.json").read_text())
        names = {f["name"] for f in man["functions"]}
        assert names == {e.function.name() for e in function_set(model)}
        assert man["spec"]["sha256"] == model.spec.source_sha256 and len(man["spec"]["sha256"]) == 64
        for f in man["functions"]:
            assert all(p["unit"] for p in f["inputs"] + f["outputs"])
            assert (d / f"{f['name']}.casadi").exists()


def test_c_equals_casadi_at_random_inputs(emitted, libraries):
    """≥ 1000 random inputs per function: compiled C ≡ the serialized CasADi function (≤ 1e-12)."""
    worst = {}
    for name, (model, d) in emitted.items():
        rng = np.random.default_rng(7)
        lib = libraries[name]
        ctl = None
        for e in function_set(model):
            f = ca.Function.load(str(d / f"{e.function.name()}.casadi"))
            cf = lib[e.function.name()]
            err, valid = 0.0, 0
            if e.short in STEP_SHAPED and ctl is None:
                from vdcgen.controller.step import Controller
                ctl = Controller(model)
            for k in range(N_RANDOM):
                # the step and its diagnostics: every other draw at a valid operating point
                args = (operating_inputs(model, f, rng, ctl) if e.short in STEP_SHAPED and k % 2 else
                        random_inputs(model, f, rng))
                ref = f.call([ca.DM(a) for a in args])
                got = cf(*args)
                for r, g in zip(ref, got):
                    r = np.array(r)
                    err = max(err, _rel(np.asarray(g).reshape(r.shape), r))
                if e.short in STEP_SHAPED:
                    valid += float(ref[f.name_out().index("fault")]) == 0
            worst[e.function.name()] = err
            if e.short in STEP_SHAPED:      # else the comparison would be of a fault's zeros
                assert valid >= 0.4 * N_RANDOM, f"{e.function.name()}: {valid} of {N_RANDOM} draws ran unfaulted"
    assert max(worst.values()) <= 1e-12, {k: v for k, v in worst.items() if v > 1e-12}


def test_c_equals_symbolic_and_pinocchio(emitted, libraries):
    """C regressor and body matrices against sympy; C inverse dynamics, FK, J against Pinocchio."""
    s = rb.symbols()
    args = list(s["w"]) + list(s["Vr"]) + list(s["dVr"]) + list(s["g"])
    Y_np = __import__("sympy").lambdify(args, rb.regressor_sympy(), "numpy")
    for name, (model, d) in emitted.items():
        lib = libraries[name]
        rng = np.random.default_rng(8)
        pm = model.to_pinocchio()
        data = pm.createData()
        frame = model.spec.contact.frame
        fid = pm.getFrameId(frame)
        errs = {"regressor": 0.0, "inverse_dynamics": 0.0, "fk": 0.0, "jacobian": 0.0, "MCG": 0.0}
        for _ in range(N_RANDOM):
            w, Vr, dVr, g = rng.normal(size=3), rng.normal(size=6), rng.normal(size=6), rng.normal(size=3) * 9.81
            Yc = lib[f"{name}_regressor"](w, Vr, dVr, g)[0]
            errs["regressor"] = max(errs["regressor"], _rel(Yc, Y_np(*w, *Vr, *dVr, *g)))
            q = rng.uniform([j.lower for j in model.joints], [j.upper for j in model.joints])
            dq, ddq = rng.normal(size=(2, model.n_dof))
            tau = lib[f"{name}_inverse_dynamics"](q, dq, ddq)[0]
            errs["inverse_dynamics"] = max(errs["inverse_dynamics"], _rel(tau, pin.rnea(pm, data, q, dq, ddq)))
            p, R = lib[f"{name}_forward_kinematics"](q)
            pin.forwardKinematics(pm, data, q)
            pin.updateFramePlacements(pm, data)
            errs["fk"] = max(errs["fk"], _rel(p, data.oMf[fid].translation), _rel(R, data.oMf[fid].rotation))
            J = lib[f"{name}_jacobian"](q)[0]
            errs["jacobian"] = max(errs["jacobian"], _rel(J, pin.computeFrameJacobian(pm, data, q, fid, pin.LOCAL_WORLD_ALIGNED)))
        for o in model.objects:   # M, C, G against the sympy definitions with the body's numbers
            subs = {s["m"]: o.mass, **{s["r"][i]: o.com[i] for i in range(3)},
                    **{s["I"][i, j]: o.inertia[i, j] for i, j in [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]}}
            M_ref = np.array(rb.mass_matrix(s["m"], s["r"], s["I"]).xreplace(subs), dtype=float)
            errs["MCG"] = max(errs["MCG"], _rel(lib[f"{name}_{o.name}_M"]()[0], M_ref))
            for _ in range(50):
                w, g = rng.normal(size=3), rng.normal(size=3)
                C_ref = rb.coriolis_matrix(s["m"], s["r"], s["I"], s["w"]).xreplace(subs).xreplace(dict(zip(s["w"], w)))
                G_ref = rb.gravity_vector(s["m"], s["r"], s["g"]).xreplace(subs).xreplace(dict(zip(s["g"], g)))
                errs["MCG"] = max(errs["MCG"], _rel(lib[f"{name}_{o.name}_C"](w)[0], np.array(C_ref, dtype=float)),
                                  _rel(lib[f"{name}_{o.name}_G"](g)[0], np.array(G_ref, dtype=float).ravel()))
        assert errs["regressor"] <= 1e-12 and errs["MCG"] <= 1e-12, errs
        assert errs["inverse_dynamics"] <= 1e-9 and errs["fk"] <= 1e-12 and errs["jacobian"] <= 1e-12, errs


def test_casadi_external_loads_every_function(emitted, libraries):
    for name, (model, d) in emitted.items():
        path = str(libraries[name].library.path)
        for e in function_set(model):
            f = ca.external(e.function.name(), path)
            assert f.n_in() == e.function.n_in() and f.n_out() == e.function.n_out()


def test_c_compiles_pedantic_and_header_as_cpp(emitted, tmp_path):
    """Every translation unit (the controller step's its own) compiles as C99 without a warning, the
    header as C++, and the objects call nothing but libm."""
    for name, (_, d) in emitted.items():
        units = c_sources(d)
        controller = (d / f"{name}_controller_step.c").exists()
        assert [u.name for u in units] == [f"{name}.c"] + controller * [f"{name}_controller_step.c",
                                                                         f"{name}_diagnostics.c"]
        for src in units:
            r = subprocess.run([_cc(), "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-c",
                                str(src), "-o", str(tmp_path / f"{src.stem}.o")], capture_output=True, text=True)
            assert r.returncode == 0, r.stderr
        cpp = tmp_path / f"{name}.cpp"
        cpp.write_text(f'#include "{name}.h"\nint main() {{ {name}_workspace ws; (void)ws; return 0; }}\n')
        cxx = shutil.which("g++") or shutil.which("c++")
        if cxx:
            r = subprocess.run([cxx, "-Wall", "-Wextra", "-Werror", "-pedantic", f"-I{d}", "-c", str(cpp),
                                "-o", str(tmp_path / f"{name}_cpp.o")], capture_output=True, text=True)
            assert r.returncode == 0, r.stderr
        nm = subprocess.run(["nm", *(str(tmp_path / f"{u.stem}.o") for u in units)], capture_output=True,
                            text=True).stdout
        defined = {l.split()[-1] for l in nm.splitlines() if len(l.split()) == 3}
        undefined = {l.split()[-1] for l in nm.splitlines() if " U " in l} - defined   # between the units: theirs
        assert undefined <= {"sin", "cos", "sqrt", "tanh", "fmin", "fmax", "exp", "fabs", "memcpy", "memset",
                             "pow", "atan2", "log"}, undefined   # libm only


def _sanitizer_driver(model, functions, calls: int) -> str:
    lines = ['#include <stdlib.h>', '#include <stdio.h>', f'#include "{model.name}.h"',
             "static double rnd(unsigned* s) { *s = *s * 1103515245u + 12345u; return ((*s >> 8) & 0xFFFF) / 65536.0; }",
             "int main(void) {", "  unsigned seed = 1u; int k, i;"]
    for e in functions:
        f, sym = e.function, e.function.name()
        lines.append("  {")
        for i in range(f.n_in()):
            lines.append(f"    double in{i}[{max(1, f.nnz_in(i))}];")
        for i in range(f.n_out()):
            lines.append(f"    double out{i}[{max(1, f.nnz_out(i))}];")
        lines += [f"    const casadi_real* arg[{max(1, f.sz_arg())}]; casadi_real* res[{max(1, f.sz_res())}];",
                  f"    casadi_int* iw = (casadi_int*)malloc(sizeof(casadi_int) * {max(1, f.sz_iw())});",
                  f"    casadi_real* w = (casadi_real*)malloc(sizeof(casadi_real) * {max(1, f.sz_w())});",
                  f"    for (k = 0; k < {calls}; ++k) {{"]
        for i in range(f.n_in()):
            scale = "1e7" if f.name_in(i) in ("pa", "pb") else "2.0"
            off = "1e6" if f.name_in(i) in ("pa", "pb") else "-1.0"
            lines.append(f"      for (i = 0; i < {max(1, f.nnz_in(i))}; ++i) in{i}[i] = {off} + {scale} * rnd(&seed);")
            lines.append(f"      arg[{i}] = in{i};")
        for i in range(f.n_out()):
            lines.append(f"      res[{i}] = out{i};")
        lines += [f"      if ({sym}(arg, res, iw, w, 0)) return 1;", "    }",
                  "    free(iw); free(w);", "  }"]
    lines += ['  printf("ok\\n");', "  return 0;", "}"]
    return "\n".join(lines) + "\n"


def test_sanitizers_10000_calls(emitted, sanitized_object, tmp_path):
    for name, (model, d) in emitted.items():
        fs = function_set(model)
        drv = tmp_path / f"{name}_asan.c"
        drv.write_text(_sanitizer_driver(model, fs, 10_000))
        exe = tmp_path / f"{name}_asan"
        r = subprocess.run([_cc(), *SANITIZE, f"-I{d}", str(drv), *map(str, sanitized_object(d, name)), "-lm", "-o", str(exe)],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=600)
        assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr[-3000:]
        assert "runtime error" not in run.stderr and "AddressSanitizer" not in run.stderr, run.stderr[-3000:]


def test_example_builds_with_its_makefile_and_runs(emitted, tmp_path):
    for name, (model, d) in emitted.items():
        work = tmp_path / name
        shutil.copytree(d, work)
        r = subprocess.run(["make", "-C", str(work), "example"], capture_output=True, text=True)
        assert r.returncode == 0, r.stdout + r.stderr
        run = subprocess.run([str(work / "example")], capture_output=True, text=True, timeout=120)
        assert run.returncode == 0, run.stderr
        taus = [float(l.split("=")[1]) for l in run.stdout.splitlines() if l.startswith("tau[")]
        loop = [l for l in run.stdout.splitlines() if l.startswith("control loop:")]
        assert loop and " 1000 steps, 0 faults," in loop[0], run.stdout
        q = np.array([0.1 * (k + 1) for k in range(model.n_dof)])
        dq = np.zeros(model.n_dof)
        dq[0] = 1e-6 * (100000 - 1)
        assert _rel(taus, model.inverse_dynamics(q, dq, np.zeros(model.n_dof))) <= 1e-5


def test_example_builds_as_plain_c99(emitted, tmp_path):
    """cc -std=c99 -Wall -Wextra -Werror -pedantic example_main.c <its C files> -lm, as its comment
    says: no Makefile, no defines."""
    for name, (model, d) in emitted.items():
        exe = tmp_path / f"{name}_example"
        units = [u.name for u in c_sources(d)]
        assert " ".join(["example_main.c", *units, "-lm"]) in (d / "example_main.c").read_text()
        r = subprocess.run([_cc(), "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", str(d / "example_main.c"),
                            *units, "-lm", "-o", str(exe)], capture_output=True, text=True, cwd=d)
        assert r.returncode == 0, r.stderr
        run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=120)
        assert run.returncode == 0 and "0 faults" in run.stdout, run.stdout + run.stderr


def test_generated_sources_are_ascii(emitted):
    for name, (_, d) in emitted.items():
        for f in (*(u.name for u in c_sources(d)), f"{name}.h", "example_main.c", "Makefile"):
            text = (d / f).read_bytes()
            bad = [i for i, b in enumerate(text) if b > 127]
            assert not bad, f"{name}/{f}: non-ASCII at byte {bad[0]}"
