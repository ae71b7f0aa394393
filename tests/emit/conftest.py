import hashlib
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from vdcgen.emit.writer import write_directory

from ..conftest import REFERENCE_SPECS, made_once, session_dir
from vdcgen.emit.manifest import c_sources

# the generated C under AddressSanitizer and UndefinedBehaviorSanitizer, warnings as errors
SANITIZE = ("-std=c99", "-O1", "-g", "-fsanitize=address,undefined", "-fno-omit-frame-pointer",
            "-fno-sanitize-recover=all")
PEDANTIC = ("-Wall", "-Wextra", "-Werror", "-pedantic")


@pytest.fixture(scope="session")
def emitted(tmp_path_factory, models):
    """Fresh output of both reference specs: {name: (model, directory)}."""
    root = tmp_path_factory.mktemp("emit")
    out = {}
    for p in REFERENCE_SPECS:
        model = models[p.stem]
        d = root / model.name
        write_directory(model, d, progress=lambda *a: None)
        out[model.name] = (model, d)
    return out


FLOAT_SPECS = ("hydraulic_2dof", "panda")    # cylinders and pressures; torque actuators and rotations


@pytest.fixture(scope="session")
def float_emitted(tmp_path_factory, models):
    """The float builds (`vdcgen compile --real float`) of FLOAT_SPECS: {name: (model, directory)},
    written once per session (made_once: every worker takes the same directories)."""
    from vdcgen.emit.config import EmitConfig
    root = session_dir(tmp_path_factory, "float")
    out = {}
    for name in FLOAT_SPECS:
        def make(tmp: Path, model=models[name]) -> None:
            write_directory(model, tmp, progress=lambda *a: None, config=EmitConfig(real="float"))
        out[name] = (models[name], made_once(root / name, make))
    return out


def cc() -> str:
    return shutil.which("cc") or shutil.which("gcc")


def need_cc():
    if shutil.which("cc") is None and shutil.which("gcc") is None:
        pytest.skip("no C compiler")


@pytest.fixture(scope="session")
def sanitized_object(tmp_path_factory):
    """sanitized_object(directory, name) → the C files of `directory` (its manifest's
    c_sources) compiled with SANITIZE and PEDANTIC into objects for a test's driver to link (with
    SANITIZE). Compiled once per session for the same bytes of each file and `<name>.h`: the
    sanitizer test and the fault contract of a spec (or of an unchanged variant of it) link the
    same objects."""
    root = session_dir(tmp_path_factory, "sanitized")

    def one(src: Path, header: Path) -> Path:
        key = hashlib.sha256(src.read_bytes() + b"\0" + header.read_bytes()).hexdigest()[:24]

        def make(tmp: Path) -> None:
            r = subprocess.run([cc(), *SANITIZE, *PEDANTIC, "-c", str(src), "-o", str(tmp)],
                               capture_output=True, text=True)
            assert r.returncode == 0, r.stderr
        return made_once(root / f"{src.stem}-{key}.o", make)

    def get(d: Path, name: str) -> list[Path]:
        return [one(src, d / f"{name}.h") for src in c_sources(d)]
    return get


def operating_inputs(model, f, rng, ctl):
    """Random inputs of the CasADi function f (the step or its diagnostics) about a valid operating point (the spec's params, the state near
    the initial one, q about mid-range, the desired pose on the measured one, plausible pressures):
    the step runs its laws there instead of failing safe, so its outputs are not the zeros of a
    fault."""
    from vdcgen.controller.params import default_params, param_layout
    from .test_fault_contract import task_pose
    lo, hi = (np.array([getattr(j, k) for j in model.joints]) for k in ("lower", "upper"))
    q = 0.5 * (lo + hi) + rng.uniform(-0.05, 0.05, lo.shape) * (hi - lo)
    dq = 0.01 * rng.normal(size=lo.shape) * (hi - lo)
    m = ctl.m
    P = default_params(model)
    f_max = P[param_layout(model)["plausible.f_max"]]         # per task axis (E-43)
    from vdcgen.controller.layout import initial_state
    x0 = initial_state(model)
    v = {"state": x0 * (1 + 1e-3 * rng.normal(size=x0.shape)), "chi_d": task_pose(ctl, q) + 1e-3 * rng.normal(size=m),
         "dchi_d": 1e-2 * rng.normal(size=m), "ddchi_d": 1e-1 * rng.normal(size=m), "f_d": 0.1 * f_max * rng.normal(size=m),
         "q": q, "dq": dq, "pa": rng.uniform(4e6, 8e6, len(ctl.pressured)), "pb": rng.uniform(2e6, 6e6, len(ctl.pressured)),
         "f_contact": 0.1 * f_max * rng.normal(size=m), "params": P}
    if model.spec.control.joint_sensors == "pistons":
        from vdcgen.dynamics.cylinder import Linkage, lever, piston_position
        for j in model.joints:
            k = Linkage.from_geometry(j.actuator.geometry)
            v["q"][j.index], v["dq"][j.index] = piston_position(k, q[j.index]), lever(k, q[j.index]) * dq[j.index]
    return [np.asarray(v[f.name_in(i)], float).reshape(f.size_in(i)) for i in range(f.n_in())]
