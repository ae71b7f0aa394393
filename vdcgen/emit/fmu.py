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
t: the one-sample computation delay of the real controller.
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
    rows = []
    for vr, v in enumerate(variables):
        initial = ' initial="exact"' if v.causality in ("output", "parameter") else ""
        variability = {"input": "continuous", "output": "discrete", "parameter": "tunable"}[v.causality]
        start = f' start="{v.start!r}"' if v.causality != "output" else ' start="0"'
        rows.append(f'    <ScalarVariable name="{escape(v.name)}" valueReference="{vr}" causality="{v.causality}" '
                    f'variability="{variability}"{initial} description="{escape(v.unit)}">\n'
                    f'      <Real{start}/>\n    </ScalarVariable>')
    outputs = "\n".join(f'      <Unknown index="{vr + 1}"/>' for vr, v in enumerate(variables) if v.causality == "output")
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{name}" guid="{guid}"
  description="VDC controller step of {name}, generated by vdcgen {__version__}" generationTool="vdcgen {__version__}"
  variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{name}" canHandleVariableCommunicationStepSize="true"
    canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>
  <DefaultExperiment startTime="0" stepSize="{Ts!r}"/>
  <ModelVariables>
{chr(10).join(rows)}
  </ModelVariables>
  <ModelStructure>
    <Outputs>
{outputs}
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
"""


def wrapper_source(name: str, Ts: float, variables: list[Variable]) -> str:
    """fmu_wrapper.c: the FMI 2.0 co-simulation functions around <name>_step (types per FMI 2.0)."""
    from ..controller.step import DIAGNOSTICS
    struct = {"input": "in", "parameter": "in", "output": "out"}
    cases = "\n".join(f"    case {vr}: return &c->{'dout' if v.port in DIAGNOSTICS else struct[v.causality]}"
                      f".{v.port}[{v.index}];" for vr, v in enumerate(variables))
    params = [vr for vr, v in enumerate(variables) if v.causality == "parameter"]
    diagnostics = [vr for vr, v in enumerate(variables) if v.port in DIAGNOSTICS]
    kinds = ", ".join(f"'{set_rule(v)}'" for v in variables)
    return _WRAPPER.replace("@NAME@", name).replace("@TS@", repr(float(Ts))).replace("@CASES@", cases) \
        .replace("@N_VARS@", str(len(variables))).replace("@FIRST_PARAM@", str(params[0] if params else 0)) \
        .replace("@N_PARAMS@", str(len(params))) \
        .replace("@FIRST_DIAGNOSTIC@", str(diagnostics[0] if diagnostics else len(variables))).replace("@SET_RULES@", kinds).replace("@MAX_STEPS@", str(MAX_STEPS))


def set_rule(v: Variable) -> str:
    """What fmi2SetReal accepts for `v`: 'a' any value (an input the step's fault contract guards,
    and a parameter, which NAME_params_check sees before the next step), 'f' a finite value (an
    input the step does not guard), 'o' nothing (an output)."""
    if v.causality == "output":
        return "o"
    if v.causality == "input" and v.port not in STEP_GUARDED_INPUTS:
        return "f"
    return "a"


def export_fmu(model, out_path: Path, progress=print) -> Path:
    """Write the FMU (a zip) at out_path, atomically; returns out_path."""
    from ..output_paths import atomic_write, check_file_path
    from .function_set import function_set
    check_file_path(out_path, "the FMU")
    from ..spec.parse.controllable import require_controller
    require_controller(model.spec, "vdcgen export-fmu")
    emitted = {e.short: e for e in function_set(model)}
    e = emitted["controller_step"]
    Ts = model.spec.sample_time
    from ..controller.params import default_params, param_layout
    vars_ = variables(e.function, {**e.units, **emitted["diagnostics"].units}, param_layout(model),
                      default_params(model), emitted["diagnostics"].function)
    with tempfile.TemporaryDirectory() as tmp:
        gen = Path(tmp) / "gen"
        from .manifest import c_sources
        from .writer import write_directory
        write_directory(model, gen, progress=lambda *a: None)
        units = c_sources(gen)
        c_srcs, h_src = {u.name: u.read_text() for u in units}, (gen / f"{model.name}.h").read_text()
        wrapper = wrapper_source(model.name, Ts, vars_)
        guid = "{" + _uuid_like(hashlib.sha256(("".join(c_srcs.values()) + wrapper).encode()).hexdigest()) + "}"
        md = model_description(model.name, guid, Ts, vars_)
        so = Path(tmp) / f"{model.name}.so"
        (Path(tmp) / "fmu_wrapper.c").write_text(wrapper)
        cmd = ["cc", "-O2", "-std=c99", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror", f"-I{gen}",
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
    progress(f"wrote {out_path}: FMI 2.0 co-simulation, {sum(v.causality == 'input' for v in vars_)} inputs, "
             f"{sum(v.causality == 'output' for v in vars_)} outputs, "
             f"{sum(v.causality == 'parameter' for v in vars_)} tunable parameters, step {Ts:g} s")
    return Path(out_path)


def _uuid_like(h: str) -> str:
    return f"{h[:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:32]}"


_WRAPPER = r"""/* fmu_wrapper.c: FMI 2.0 co-simulation around @NAME@_step. Generated by vdcgen. */
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include "@NAME@.h"

/* FMI 2.0 types (fmi2TypesPlatform.h, fmi2FunctionTypes.h of the standard) */
typedef void* fmi2Component;
typedef void* fmi2ComponentEnvironment;
typedef void* fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char* fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated } fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef void* (*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void*);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);
typedef struct {
  const fmi2CallbackLogger logger;
  const fmi2CallbackAllocateMemory allocateMemory;
  const fmi2CallbackFreeMemory freeMemory;
  const fmi2StepFinished stepFinished;
  const fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#if defined(_WIN32)
#define FMI2_EXPORT __declspec(dllexport)
#else
#define FMI2_EXPORT __attribute__((visibility("default")))
#endif

#define TS @TS@
#define N_VARS @N_VARS@
#define FIRST_PARAM @FIRST_PARAM@u   /* the tunable parameters: value references FIRST_PARAM ... + N_PARAMS - 1 */
#define N_PARAMS @N_PARAMS@u
#define FIRST_DIAGNOSTIC @FIRST_DIAGNOSTIC@u  /* the diagnostics' outputs: value references from here on */
#define MAX_STEPS @MAX_STEPS@.0  /* controller periods one fmi2DoStep may run */

/* What fmi2SetReal accepts, per value reference: 'a' any value (an input the step's fault
   contract guards, or a parameter, checked before the next step), 'f' a finite value, 'o' none
   (an output). */
static const char SET_RULE[N_VARS] = { @SET_RULES@ };

typedef struct {
  @NAME@_controller_step_in in;
  @NAME@_controller_step_out out;
  @NAME@_controller_step_in last;      /* the inputs of the last period of a DoStep */
  @NAME@_diagnostics_out dout;         /* the power flows of that period, evaluated when first read */
  int diagnostics_stale;
  @NAME@_workspace ws;
  double time;
  int params_changed;
  const fmi2CallbackFunctions* cb;
} instance;

static fmi2Real* ref(instance* c, fmi2ValueReference vr) {
  switch (vr) {
@CASES@
    default: return 0;
  }
}

FMI2_EXPORT const char* fmi2GetTypesPlatform(void) { return "default"; }
FMI2_EXPORT const char* fmi2GetVersion(void) { return "2.0"; }
FMI2_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) {
  (void)c; (void)on; (void)n; (void)cats; return fmi2OK;
}

FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String location,
                                          const fmi2CallbackFunctions* cb, fmi2Boolean visible, fmi2Boolean logging) {
  instance* c;
  (void)name; (void)guid; (void)location; (void)visible; (void)logging;
  if (type != fmi2CoSimulation) return 0;
  c = (instance*)((cb && cb->allocateMemory) ? cb->allocateMemory(1, sizeof(instance)) : calloc(1, sizeof(instance)));
  if (!c) return 0;
  memset(c, 0, sizeof(instance));
  c->cb = cb;
  @NAME@_init(c->in.state);
  @NAME@_params_default((@NAME@_params*)c->in.params);
  return c;
}

FMI2_EXPORT void fmi2FreeInstance(fmi2Component c) {
  instance* i = (instance*)c;
  if (!i) return;
  if (i->cb && i->cb->freeMemory) i->cb->freeMemory(i); else free(i);
}

FMI2_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol, fmi2Real start,
                                           fmi2Boolean stopDefined, fmi2Real stop) {
  (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
  ((instance*)c)->time = start;
  return fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
/* Parameters NAME_params_check refuses (outside what vdcgen check proves, outside the retune box vdcgen
   compile verified, or values the step's arithmetic cannot carry) are an error, not a run. */
FMI2_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  return @NAME@_params_check((const @NAME@_params*)((instance*)c)->in.params) == 0 ? fmi2OK : fmi2Error;
}
FMI2_EXPORT fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component c) {
  instance* i = (instance*)c;
  const fmi2CallbackFunctions* cb = i->cb;
  memset(i, 0, sizeof(instance));
  i->cb = cb;
  @NAME@_init(i->in.state);
  @NAME@_params_default((@NAME@_params*)i->in.params);
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
  instance* i = (instance*)c;
  size_t k;
  for (k = 0; k < n; ++k) {            /* the diagnostics cost a step: only when one is read */
    if (vr[k] >= FIRST_DIAGNOSTIC && vr[k] < N_VARS && i->diagnostics_stale) {
      (void)@NAME@_diagnostics_eval(&i->last, &i->dout, &i->ws);
      i->diagnostics_stale = 0;
    }
  }
  for (k = 0; k < n; ++k) {
    fmi2Real* p = ref((instance*)c, vr[k]);
    if (!p) return fmi2Error;
    v[k] = *p;
  }
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
  size_t k;
  for (k = 0; k < n; ++k) {            /* all checked first: a refused call sets nothing */
    if (vr[k] >= N_VARS || SET_RULE[vr[k]] == 'o') return fmi2Error;
    if (SET_RULE[vr[k]] == 'f' && !isfinite(v[k])) return fmi2Error;
  }
  for (k = 0; k < n; ++k) {
    fmi2Real* p = ref((instance*)c, vr[k]);
    if (!p) return fmi2Error;
    *p = v[k];
    if (vr[k] >= FIRST_PARAM && vr[k] < FIRST_PARAM + N_PARAMS) ((instance*)c)->params_changed = 1;
  }
  return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
  (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
  (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
  (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
  (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
  (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
  (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* s) { (void)c; (void)s; return fmi2Error; }
FMI2_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)c; (void)s; return fmi2Error; }
FMI2_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* s) { (void)c; (void)s; return fmi2Error; }
FMI2_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t* n) {
  (void)c; (void)s; (void)n; return fmi2Error;
}
FMI2_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
  (void)c; (void)s; (void)b; (void)n; return fmi2Error;
}
FMI2_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate* s) {
  (void)c; (void)b; (void)n; (void)s; return fmi2Error;
}
FMI2_EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                                    const fmi2ValueReference z[], size_t nz, const fmi2Real dv[],
                                                    fmi2Real dz[]) {
  (void)c; (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz; return fmi2Error;
}
FMI2_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                                   const fmi2Integer order[], const fmi2Real v[]) {
  (void)c; (void)vr; (void)n; (void)order; (void)v; return fmi2Error;
}
FMI2_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                                    const fmi2Integer order[], fmi2Real v[]) {
  (void)c; (void)vr; (void)n; (void)order; (void)v; return fmi2Error;
}

/* One step of the controller per Ts; h must be a whole number of Ts (the controller's fixed period). */
FMI2_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
  instance* i = (instance*)c;
  double steps;
  long k;
  (void)noSetPrior;
  if (!(h > 0.0 && h <= (MAX_STEPS + 0.5) * TS)) return fmi2Error;   /* NaN, +-Inf, h <= 0 or huge */
  steps = floor(h / TS + 0.5);
  if (steps < 1.0 || fabs(h - steps * TS) > 1e-9 * TS) return fmi2Error;
  if (i->params_changed) {             /* retuned between steps: checked once before they act */
    if (@NAME@_params_check((const @NAME@_params*)i->in.params) != 0) return fmi2Error;
    i->params_changed = 0;
  }
  for (k = 0; k < (long)steps; ++k) {
    (void)@NAME@_step(&i->in, &i->out, &i->ws);      /* a fault code is an output, not an FMI error */
    if (k + 1 == (long)steps) {
      memcpy(&i->last, &i->in, sizeof i->last);
      i->diagnostics_stale = 1;
    }
    memcpy(i->in.state, i->out.state_next, sizeof i->in.state);
  }
  i->time = t + h;
  return fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }
FMI2_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* v) {
  (void)c; (void)s; (void)v; return fmi2Discard;
}
FMI2_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* v) {
  if (s != fmi2LastSuccessfulTime) return fmi2Discard;
  *v = ((instance*)c)->time;
  return fmi2OK;
}
FMI2_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer* v) {
  (void)c; (void)s; (void)v; return fmi2Discard;
}
FMI2_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* v) {
  (void)c; (void)s; (void)v; return fmi2Discard;
}
FMI2_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* v) {
  (void)c; (void)s; (void)v; return fmi2Discard;
}
"""
