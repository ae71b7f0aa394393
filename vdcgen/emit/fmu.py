"""`vdcgen export-fmu`: the controller step as an FMI 2.0 co-simulation FMU.

The FMU holds modelDescription.xml, its sources (the generated C and a wrapper, fmu_wrapper.c,
that implements the FMI 2.0 co-simulation functions around `<name>_step`) and a linux64 binary.
Its variables are the step's ports by name, one scalar per entry ("q[0]", ...): the inputs
(sensors and the desired trajectory) and the outputs (the commands and the monitored signals,
`fault` among them), then <name>_diagnostics' outputs (p_G, the VCP signals, the actuators'
VPFs) of the last period of a DoStep, evaluated when one of them is first read: a DoStep costs one
step per period, not two. The controller state lives inside the instance. The step size is the spec's
Ts; fmi2DoStep accepts any whole number of Ts up to MAX_STEPS (a NaN, infinite, non-positive or
larger h is fmi2Error) and runs the step once per Ts, with the inputs set before the call.
fmi2SetReal refuses outputs, and non-finite values for an input the step does not guard itself. An output read after fmi2DoStep(t, h) is the step computed from the inputs at
t: the one-sample computation delay of the real controller. The wrapper's and the model
description's text is in vdcgen/emit/templates/ (fmu_wrapper.c.in, modelDescription.xml.in, and
their per-variable pieces), rendered by vdcgen.emit.render.
"""
from __future__ import annotations

import hashlib
import subprocess
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import escape

from .. import __version__
from ..errors import InternalError
from .render import render, render_each

STATE_PORTS = ("state", "state_next")
# The inputs whose every value the step's fault contract handles (controller/step.py: fault_guard,
# SENSOR_NONFINITE and REFERENCE_NONFINITE): NaN or ±Inf there is a fault output, not an FMI error.
# Any other input must be finite to be set (fmi2SetReal), and outputs are never set.
STEP_GUARDED_INPUTS = ("q", "dq", "pa", "pb", "f_contact", "chi_d", "dchi_d", "ddchi_d", "f_d")
MAX_STEPS = 1000000     # controller periods one fmi2DoStep may run (a larger h is refused)
NO_INTERPOSITION = "-fno-semantic-interposition"   # the binary's calls between its own functions stay direct


@dataclass(frozen=True)
class Variable:
    name: str
    port: str
    index: int
    causality: str      # input | output | parameter
    unit: str
    start: float = 0.0


def _param_description(params_layout, name: str, k: int) -> str:
    """The block, its form, and the entry's verified retune range (NAME_params_check refuses others)."""
    from ..controller.params import block_form
    form = block_form(params_layout, name)
    ends = params_layout.box.of(params_layout[name])
    box = f"; verified range [{ends[0][k]:.17g}, {ends[1][k]:.17g}]" if ends else ""
    return f"runtime parameter {name}" + (f" ({form})" if form else "") + box


def variables(step, units: dict, params_layout=None, params_default=None, diagnostics=None) -> list[Variable]:
    """One scalar per entry of every port but the state, inputs first, in port order, then the
    outputs of `diagnostics` (<name>_diagnostics: the power flows); the `params` port as tunable
    parameters named by block ("D_d[0]", "link1.K[0]"), started at the spec's values."""
    out = []
    ports = [("input", step.name_in(), step.nnz_in, ()), ("output", step.name_out(), step.nnz_out, ())]
    if diagnostics is not None:          # their fault code is the step's, or the step's output reads 0
        ports.append(("output", diagnostics.name_out(), diagnostics.nnz_out, ("fault",)))
    for causality, names, nnz, skip in ports:
        for i, port in enumerate(names):
            if port in STATE_PORTS or port in skip:
                continue
            if port == "params":
                out += [Variable(f"{b.name}[{k}]", port, b.start + k, "parameter", _param_description(params_layout, b.name, k),
                                 float(params_default[b.start + k]))
                        for b in params_layout.blocks for k in range(b.size)]
                continue
            out += [Variable(f"{port}[{k}]", port, k, causality, units.get(port, "")) for k in range(nnz(i))]
    return out


def model_description(name: str, guid: str, Ts: float, variables: list[Variable]) -> str:
    """modelDescription.xml of an FMI 2.0 co-simulation FMU with a fixed step Ts."""
    variability = {"input": "continuous", "output": "discrete", "parameter": "tunable"}
    rows = [{"name": escape(v.name), "vr": vr, "causality": v.causality, "variability": variability[v.causality],
             "exact": v.causality in ("output", "parameter"), "description": escape(v.unit),
             "start": repr(v.start) if v.causality != "output" else "0"} for vr, v in enumerate(variables)]
    outputs = [{"index": vr + 1} for vr, v in enumerate(variables) if v.causality == "output"]
    return render("modelDescription.xml.in", name=name, guid=guid, version=__version__, Ts=repr(Ts),
                  variables=render_each("fmu_variable.xml.in", rows), outputs=render_each("fmu_output.xml.in", outputs))


def wrapper_source(name: str, Ts: float, variables: list[Variable], real: str = "double") -> str:
    """fmu_wrapper.c: the FMI 2.0 co-simulation functions around <name>_step (types per FMI 2.0),
    for a step computing in `real`: the interface stays double (fmi2Real)."""
    from ..controller.step import DIAGNOSTICS
    struct = {"input": "in", "parameter": "in", "output": "out"}
    cases = [{"vr": vr, "struct": "dout" if v.port in DIAGNOSTICS else struct[v.causality], "port": v.port,
              "index": v.index} for vr, v in enumerate(variables)]
    params = [vr for vr, v in enumerate(variables) if v.causality == "parameter"]
    diagnostics = [vr for vr, v in enumerate(variables) if v.port in DIAGNOSTICS]
    return render("fmu_wrapper.c.in", name=name, real=real, Ts=repr(float(Ts)), cases=render_each("fmu_ref_case.c.in", cases),
                  n_vars=len(variables), first_param=params[0] if params else 0, n_params=len(params),
                  first_diagnostic=diagnostics[0] if diagnostics else len(variables),
                  set_rules=", ".join(f"'{set_rule(v)}'" for v in variables), max_steps=MAX_STEPS)


def set_rule(v: Variable) -> str:
    """What fmi2SetReal accepts for `v`: 'a' any value (an input the step's fault contract guards,
    and a parameter, which NAME_params_check sees before the next step), 'f' a finite value (an
    input the step does not guard), 'o' nothing (an output)."""
    if v.causality == "output":
        return "o"
    if v.causality == "input" and v.port not in STEP_GUARDED_INPUTS:
        return "f"
    return "a"


def fmu_wrapper(model, real: str = "double") -> tuple[list[Variable], str]:
    """(the FMU's variables, its fmu_wrapper.c) for `model`'s step computing in `real`."""
    from ..controller.params import default_params, param_layout
    from .function_set import function_set
    emitted = {e.short: e for e in function_set(model)}
    e = emitted["controller_step"]
    vars_ = variables(e.function, {**e.units, **emitted["diagnostics"].units}, param_layout(model),
                      default_params(model), emitted["diagnostics"].function)
    return vars_, wrapper_source(model.name, model.spec.sample_time, vars_, real)


def export_fmu(model, out_path: Path, progress=print, real: str = "double") -> Path:
    """Write the FMU (a zip) at out_path, atomically; returns out_path. `real`: the type the step
    computes in (vdcgen.scalar); the FMU's interface is double either way."""
    from ..output_paths import atomic_write, check_file_path
    check_file_path(out_path, "the FMU")
    from ..spec.parse.controllable import require_controller
    require_controller(model.spec, "vdcgen export-fmu")
    Ts = model.spec.sample_time
    vars_, wrapper = fmu_wrapper(model, real)
    with tempfile.TemporaryDirectory() as tmp:
        gen = Path(tmp) / "gen"
        from .config import EmitConfig
        from .manifest import c_sources
        from .writer import write_directory
        write_directory(model, gen, progress=lambda *a: None, config=EmitConfig(real=real))
        units = c_sources(gen)
        c_srcs, h_src = {u.name: u.read_text() for u in units}, (gen / f"{model.name}.h").read_text()
        guid = "{" + _uuid_like(hashlib.sha256(("".join(c_srcs.values()) + wrapper).encode()).hexdigest()) + "}"
        md = model_description(model.name, guid, Ts, vars_)
        so = Path(tmp) / f"{model.name}.so"
        (Path(tmp) / "fmu_wrapper.c").write_text(wrapper)
        cmd = ["cc", "-O2", "-std=c99", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror", *CONVERSIONS, f"-I{gen}",
               *map(str, units), str(Path(tmp) / "fmu_wrapper.c"), "-lm", "-o", str(so)]
        # as the harness builds its libraries: without -fno-semantic-interposition a -fPIC library keeps
        # calls between its own functions indirect (the step ≈ 2× slower); a compiler that refuses
        # the flag (gcc < 5, clang < 9) builds without it
        r = subprocess.run(cmd[:1] + [NO_INTERPOSITION] + cmd[1:], capture_output=True, text=True)
        if r.returncode != 0 and NO_INTERPOSITION in r.stderr:
            r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise InternalError(f"the FMU's binary did not compile: {r.stderr[-2000:]}")
        zpath = Path(tmp) / "out.fmu"
        with zipfile.ZipFile(zpath, "w", zipfile.ZIP_DEFLATED) as z:
            for arc, data in (("modelDescription.xml", md.encode()),
                              *((f"sources/{u}", c.encode()) for u, c in c_srcs.items()),
                              (f"sources/{model.name}.h", h_src.encode()), ("sources/fmu_wrapper.c", wrapper.encode()),
                              (f"binaries/linux64/{model.name}.so", so.read_bytes())):
                info = zipfile.ZipInfo(arc, date_time=(2020, 1, 1, 0, 0, 0))   # deterministic
                info.compress_type = zipfile.ZIP_DEFLATED
                z.writestr(info, data)
        atomic_write(out_path, zpath.read_bytes(), "the FMU")
    progress(f"wrote {out_path}: FMI 2.0 co-simulation (the step in {real}), {sum(v.causality == 'input' for v in vars_)} inputs, "
             f"{sum(v.causality == 'output' for v in vars_)} outputs, "
             f"{sum(v.causality == 'parameter' for v in vars_)} tunable parameters, step {Ts:g} s")
    return Path(out_path)


# every conversion between fmi2Real and a float casadi_real explicit (a float FMU's wrapper)
CONVERSIONS = ("-Wdouble-promotion", "-Wfloat-conversion")


def _uuid_like(h: str) -> str:
    return f"{h[:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:32]}"

