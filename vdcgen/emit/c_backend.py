"""C backend: CasADi's code generator, made -Wall -Wextra -pedantic clean, plus a typed API.

The CasADi calling convention (arg/res/iw/w/mem, _work, _n_in, _sparsity_in, ...) is kept
unchanged so that casadi.external loads every function. On top, per function, an `_in`/`_out`
struct with named fields and an `_eval` wrapper that uses a caller-owned workspace: nothing is
allocated, and the code is reentrant (no static mutable state).
"""
from __future__ import annotations

import math

import re
import tempfile
from pathlib import Path

import casadi as ca

from .. import __version__
from ..scalar import DOUBLE, Scalar
from .function_set import EmittedFunction

_DEF = re.compile(r"^(static |CASADI_SYMBOL_EXPORT )?([A-Za-z_][\w \*]*?)\b(\w+)\(([^;{}]*)\)\s*\{\s*$")


def _param_names(params: str) -> list[str]:
    if params.strip() in ("", "void"):
        return []
    return [re.findall(r"(\w+)\s*(?:\[\w*\])?\s*$", p.strip())[0] for p in params.split(",")]


def _harden(src: str) -> str:
    """Mark every parameter used ((void)p;) and make CasADi's untagged helpers static."""
    out = []
    for line in src.splitlines():
        m = _DEF.match(line)
        if m and not line.startswith((" ", "\t")):
            storage, _, _, params = m.groups()
            if storage is None and not line.startswith("int main"):
                line = "static " + line
            out.append(line)
            names = _param_names(params)
            if names:
                out.append("  " + " ".join(f"(void){n};" for n in names))
            continue
        out.append(line)
    return "\n".join(out) + "\n"


# C99's fmax/fmin as a comparison: the same result (a NaN argument gives the other one), but no
# call into libm, which gcc keeps at -O2 and which makes every live floating-point value of a
# straight-line function a spill (every xmm register is caller-saved)
_MIN_MAX = {"  return fmax(x, y);\n": "  return (x >= y || y != y) ? x : y;\n",
            "  return fmin(x, y);\n": "  return (x <= y || y != y) ? x : y;\n"}


def _inline_min_max(src: str) -> str:
    for call, comparison in _MIN_MAX.items():
        src = src.replace(call, comparison)
    return src


# a float build: every floating literal a float literal (its value rounded to float: a bound the
# type cannot hold, such as 1e300, fails the build as an overflowing constant), every libm call
# its float variant
_LITERAL = re.compile(r"(?<![\w.])(\d+\.\d*(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+|\.\d+(?:[eE][+-]?\d+)?)(?![\w.])")
_LIBM = re.compile(r"(?<![\w.])(sqrt|sin|cos|tan|asin|acos|atan|atan2|sinh|cosh|tanh|exp|log|log1p|expm1|pow|fabs|"
                   r"floor|ceil|fmod|fmin|fmax|erf|copysign|round|trunc|hypot|cbrt)\(")


def _single(src: str) -> str:
    """CasADi's C (computing in float through `casadi_real`) with float literals and float libm
    calls, so that it compiles clean under -Wdouble-promotion -Wfloat-conversion."""
    out = []
    for line in src.splitlines(keepends=True):
        if line.lstrip().startswith(("#include", "/*", "*", "//")):
            out.append(line)
            continue
        out.append(_LIBM.sub(lambda m: m.group(1) + "f(", _LITERAL.sub(lambda m: m.group(1) + "f", line)))
    return "".join(out)


def _c_array(n: int) -> int:
    return max(1, int(n))


STEP = "controller_step"          # the functions with a translation unit of their own
DIAGNOSTICS_FN = "diagnostics"     # (not the step's DIAGNOSTICS ports: the emitted function)
OWN_UNITS = (STEP, DIAGNOSTICS_FN)


def c_units(name: str, shorts) -> list[str]:
    """The C files of an emitted machine whose functions are `shorts`, in link order: NAME.c (every
    other function, and the typed API), then with a controller NAME_controller_step.c (the step
    alone, the largest function by far: 44,000 of a 32-joint chain's 90,000 lines, so that a build
    compiles them at once) and NAME_diagnostics.c (the step's power flows, with its own typed API:
    a loop that does not record them links without it)."""
    return [f"{name}.c"] + [f"{name}_{short}.c" for short in OWN_UNITS if short in shorts]


def optional_unit(name: str) -> str:
    """The file a library links only when it calls NAME_diagnostics."""
    return f"{name}_{DIAGNOSTICS_FN}.c"


def _casadi_c(unit: str, functions: list[EmittedFunction], scalar: Scalar = DOUBLE) -> tuple[str, str]:
    """(C, header) of CasADi's code generator for `functions`, its internal symbols prefixed by
    `unit` (static: one translation unit's own), made -Wall -Wextra -pedantic clean, computing in
    `scalar`'s type."""
    options = {"with_header": True, "verbose": False}
    if scalar is not DOUBLE:
        options["casadi_real"] = scalar.name
    cg = ca.CodeGenerator(unit, options)
    for e in functions:
        cg.add(e.function)
    with tempfile.TemporaryDirectory() as tmp:
        cg.generate(str(Path(tmp)) + "/")
        csrc = (Path(tmp) / f"{unit}.c").read_text()
        hsrc = (Path(tmp) / f"{unit}.h").read_text()
    csrc = _inline_min_max(_harden(csrc))
    return (csrc, hsrc) if scalar is DOUBLE else (_single(csrc), hsrc)


def generate_c(name: str, functions: list[EmittedFunction], state=None,
               scalar: Scalar = DOUBLE) -> tuple[dict[str, str], str]:
    """Return ({file name: C source} in `c_units` order, <name>.h). `state`: (StateLayout,
    initial state) of a controller; `scalar`: the type `casadi_real` is (vdcgen.scalar)."""
    units = c_units(name, [e.short for e in functions])
    own = {short: [e for e in functions if e.short == short] for short in OWN_UNITS}
    parts = [_casadi_c(name, [e for e in functions if e.short not in OWN_UNITS], scalar)]
    parts += [_casadi_c(f"{name}_{short}", own[short], scalar) for short in OWN_UNITS if own[short]]
    csrc = parts[0][0]
    fs = [e.function for e in functions]
    sz = {k: _c_array(max(getattr(f, f"sz_{k}")() for f in fs)) for k in ("arg", "res", "iw", "w")}
    guard = f"{name.upper()}_H"
    hdr = [f"/* {name}.h: generated by vdcgen {__version__}. Do not edit.",
           " *",
           " * Two interfaces to the same code:",
           " *  1) CasADi's calling convention: NAME(arg, res, iw, w, mem), NAME_work, NAME_n_in, ...",
           " *     loadable with casadi.external(\"NAME\", \"lib.so\").",
           " *  2) A typed API: NAME_in / NAME_out structs with named fields and NAME_eval(in, out, ws).",
           " *     Matrices are stored column-major. The caller owns the workspace; nothing allocates,",
           " *     and every function is reentrant (one workspace per concurrent caller).",
           " */",
           f"#ifndef {guard}", f"#define {guard}", "",
           *[_strip_header_comment(h) + "\n" for _, h in parts],
           "#ifdef __cplusplus", 'extern "C" {', "#endif", "",
           f"/* Workspace large enough for every function in this file. */",
           f"#define {name.upper()}_WS_ARG {sz['arg']}",
           f"#define {name.upper()}_WS_RES {sz['res']}",
           f"#define {name.upper()}_WS_IW {sz['iw']}",
           f"#define {name.upper()}_WS_W {sz['w']}",
           "typedef struct {",
           f"  const casadi_real* arg[{name.upper()}_WS_ARG];",
           f"  casadi_real* res[{name.upper()}_WS_RES];",
           f"  casadi_int iw[{name.upper()}_WS_IW];",
           f"  casadi_real w[{name.upper()}_WS_W];",
           f"}} {name}_workspace;", ""]
    impl = ["", f"/* ---- typed API (vdcgen) ---- */", f'#include "{name}.h"', ""]
    impl_own = list(impl)                  # the diagnostics' typed API: in their own unit
    for e in functions:
        h, c = _typed_api(name, e)
        hdr = hdr + h
        if e.short == DIAGNOSTICS_FN:
            impl_own += c
        else:
            impl += c
    if state is not None:
        cond = next(e.function for e in functions if e.short == "params_conditions")
        h, c = _controller_api(name, *state, {k: getattr(cond, f"sz_{k}")() for k in ("arg", "res", "iw", "w")},
                               scalar)
        hdr, impl = hdr + h, impl + c
    hdr += ["#ifdef __cplusplus", '} /* extern "C" */', "#endif", f"#endif /* {guard} */", ""]
    banner = "/* {}: generated by vdcgen {} (tool versions in manifest.json). Do not edit. */\n".format
    sources = {units[0]: banner(units[0], __version__) + csrc + "\n".join(impl)}
    for unit, (c, _) in zip(units[1:], parts[1:]):
        sources[unit] = banner(unit, __version__) + c + ("\n".join(impl_own) if unit == optional_unit(name) else "")
    return sources, "\n".join(hdr)


def _typed_api(name: str, e: EmittedFunction) -> tuple[list[str], list[str]]:
    """The _in / _out structs and the _eval wrapper of one function: (header lines, C lines)."""
    f = e.function
    sym = f.name()
    hdr = [f"/* {e.short}: {e.doc} */"]
    if e.short == DIAGNOSTICS_FN:        # the step's inputs, as they are: one struct for both calls
        hdr.append(f"typedef {name}_{STEP}_in {sym}_in;")
    elif f.n_in():
        hdr.append("typedef struct {")
        for i in range(f.n_in()):
            hdr.append(f"  casadi_real {f.name_in(i)}[{_c_array(f.nnz_in(i))}];  /* {_shape(f.size_in(i))}, {e.units_in[i]} */")
        hdr.append(f"}} {sym}_in;")
    hdr.append("typedef struct {")
    for i in range(f.n_out()):
        hdr.append(f"  casadi_real {f.name_out(i)}[{_c_array(f.nnz_out(i))}];  /* {_shape(f.size_out(i))}, {e.units_out[i]} */")
    hdr.append(f"}} {sym}_out;")
    in_param = f"const {sym}_in* in, " if f.n_in() else ""
    proto = f"int {sym}_eval({in_param}{sym}_out* out, {name}_workspace* ws)"
    hdr += [proto + ";", ""]
    body = [proto + " {"]
    body += [f"  ws->arg[{i}] = in->{f.name_in(i)};" for i in range(f.n_in())]
    body += [f"  ws->res[{i}] = out->{f.name_out(i)};" for i in range(f.n_out())]
    if "fault" in f.name_out():   # the fault contract: the code is an output of the expression graph
        body += [f"  if ({sym}(ws->arg, ws->res, ws->iw, ws->w, 0) != 0) return -1;",
                 "  return (int)out->fault[0];", "}", ""]
    else:
        body += [f"  return {sym}(ws->arg, ws->res, ws->iw, ws->w, 0);", "}", ""]
    return hdr, body


def _controller_api(name: str, layout, init_state, params_layout, params_default,
                    conditions_sizes: dict, scalar: Scalar = DOUBLE) -> tuple[list[str], list[str]]:
    """The fault codes, the state struct, <name>_init and <name>_step, the runtime parameters'
    struct, <name>_params_default and <name>_params_check: (header lines, C lines)."""
    N = f"{name.upper()}_STATE_SIZE"
    hdr = _fault_doc(name, scalar)
    hdr += [f"/* Controller: state layout in manifest.json (state_layout). */", f"#define {N} {len(init_state)}"]
    hdr += _state_struct(name, layout)
    hdr += [f"/* Initial state: theta_hat at the nominal parameters, filters at rest. */",
            f"void {name}_init(casadi_real state[{N}]);",
            f"/* One control step at Ts; copy out->state_next into in->state before the next call.",
            f" * Returns 0, or a sum of {name.upper()}_FAULT_* bits (the command is then 0; see above). */",
            f"int {name}_step(const {name}_controller_step_in* in, {name}_controller_step_out* out, "
            f"{name}_workspace* ws);", ""]
    impl = [_array(f"static const casadi_real {name}_initial_state[{N}]", init_state, scalar), "",
            f"void {name}_init(casadi_real state[{N}]) {{",
            f"  int i;", f"  for (i = 0; i < {N}; ++i) state[i] = {name}_initial_state[i];", "}", "",
            f"int {name}_step(const {name}_controller_step_in* in, {name}_controller_step_out* out, "
            f"{name}_workspace* ws) {{",
            f"  return {name}_controller_step_eval(in, out, ws);", "}", ""]
    h, c = _params_api(name, params_layout, params_default, conditions_sizes, scalar)
    return hdr + h, impl + c


def _params_api(name: str, layout, default, sizes: dict, scalar: Scalar = DOUBLE) -> tuple[list[str], list[str]]:
    """The runtime parameters (vdcgen.controller.params): the struct, its defaults and its check
    (`sizes`: the work array sizes of <name>_params_conditions, so the check needs no workspace)."""
    from ..controller.params import CHECK
    N, U = f"{name.upper()}_PARAMS_SIZE", name.upper()
    hdr = [f"/* Runtime parameters: every tunable gain, the step's input in->params (a flat array laid out",
           f" * as {name}_params). Fill them with {name}_params_default, change them, verify them with",
           f" * {name}_params_check, then copy them into in->params. Ts and the model stay fixed in the code. */",
           f"#define {N} {len(default)}",
           "typedef struct {"]
    hdr += [f"  casadi_real {b.c_name}[{b.size}];  /* offset {b.start} */" for b in layout.blocks]
    hdr += [f"}} {name}_params;",
            f"typedef char {name}_params_size_check[(sizeof({name}_params) == {N} * sizeof(casadi_real)) ? 1 : -1];",
            f"/* {name}_params_check codes (a sum of these bits; 0: every condition holds): */"]
    hdr += [f"#define {U}_PARAMS_{k} {bit}  /* {meaning} */" for k, (bit, meaning) in CHECK.items()]
    hdr += [f"/* The spec's parameters. */",
            f"void {name}_params_default({name}_params* p);",
            f"/* What vdcgen check proves for diagonal gains, evaluated on p: Condition 1 or Lemma 6's (P-35)",
            f" * and (P-36), positivity, filter cutoffs, the projection bounds. Returns 0 or a sum of",
            f" * {U}_PARAMS_* bits. Reentrant; it uses a workspace on the stack. */",
            f"int {name}_params_check(const {name}_params* p);",
            f"/* The retune box vdcgen compile verified (the spec's retune:; without it the spec's values):",
            f" * {name}_params_check returns {U}_PARAMS_RETUNE_BOX, and the step faults PARAMS_INVALID, for",
            f" * an entry i outside [{name}_params_lo[i], {name}_params_hi[i]]; -+INFINITY: not boxed (the",
            f" * projection bounds theta_lo/hi, and Lambda_f/Lambda_chi under Condition 1). */",
            f"extern const casadi_real {name}_params_lo[{N}];",
            f"extern const casadi_real {name}_params_hi[{N}];", ""]
    impl = [_array(f"static const casadi_real {name}_params_defaults[{N}]", default, scalar),
            _array(f"const casadi_real {name}_params_lo[{N}]", _box_ends(layout, 0), scalar),
            _array(f"const casadi_real {name}_params_hi[{N}]", _box_ends(layout, 1), scalar), "",
            f"void {name}_params_default({name}_params* p) {{",
            f"  int i;",
            f"  for (i = 0; i < {N}; ++i) ((casadi_real*)p)[i] = {name}_params_defaults[i];", "}", "",
            f"int {name}_params_check(const {name}_params* p) {{",
            f"  const casadi_real* arg[{max(1, sizes['arg'])}];",
            f"  casadi_real* res[{max(1, sizes['res'])}];",
            f"  casadi_int iw[{max(1, sizes['iw'])}];",
            f"  casadi_real w[{max(1, sizes['w'])}];",
            f"  casadi_real code = {scalar.literal(-1.0)};",
            f"  arg[0] = (const casadi_real*)p;",
            f"  res[0] = &code;",
            f"  if ({name}_params_conditions(arg, res, iw, w, 0) != 0) return -1;",
            f"  return (int)code;", "}", ""]
    return hdr, impl


def _array(declaration: str, values, scalar: Scalar = DOUBLE) -> str:
    """A C array initialiser, four values a line: each value as a literal of the type (exact), or
    -+INFINITY."""
    def c(v: float) -> str:
        return scalar.literal(v) if math.isfinite(v) else ("INFINITY" if v > 0 else "-INFINITY")
    vals = ",\n  ".join(", ".join(c(v) for v in values[i:i + 4]) for i in range(0, len(values), 4))
    return f"{declaration} = {{\n  {vals}\n}};"


def _box_ends(layout, end: int) -> list[float]:
    """lo (end 0) or hi (1) of every params entry: the retune box, -+inf where it is not boxed."""
    out = [(-math.inf, math.inf)[end]] * layout.size
    box = layout.box
    for i, v in zip(box.index, (box.lo, box.hi)[end]):
        out[int(i)] = float(v)
    return out


def _state_struct(name: str, layout) -> list[str]:
    """The controller state as a struct with one member per named block (vdcgen.controller.layout).
    It has the layout of the flat state array: view in->state as (const NAME_state*)in->state."""
    N = f"{name.upper()}_STATE_SIZE"
    lines = [f"/* The controller state by block, laid out exactly as the flat array of {N} doubles:",
             f" * read it through (const {name}_state*)in->state. Blocks in manifest.json (state_layout). */",
             "typedef struct {"]
    lines += [f"  casadi_real {b.c_name}[{b.size}];  /* offset {b.start} */" for b in layout.blocks]
    lines += [f"}} {name}_state;",
              f"/* compile-time check that the struct has no padding: */",
              f"typedef char {name}_state_size_check[(sizeof({name}_state) == {N} * sizeof(casadi_real)) ? 1 : -1];",
              ""]
    return lines


def _fault_doc(name: str, scalar: Scalar = DOUBLE) -> list[str]:
    """The fault codes and the safe-output rule, as comments and #defines."""
    from ..controller.fault import FAULTS
    lines = ["/* Fault contract of NAME_step and NAME_controller_step_eval. They return 0 when every",
             " * input is valid, otherwise the sum of the bits below (also in out->fault). On a fault",
             " * every actuator command is exactly 0 (a centred spool holds the load; an ideal actuator",
             " * then delivers no effort, so brake the machine on a fault), every",
             " * other output is 0, and state_next is the kept state: the input state with every filter",
             " * and difference re-initialised and the command's recovery ramp at 0 (the initial state",
             " * when the input state is not finite). No output or state_next entry is ever non-finite.",
             " * When the inputs are valid again, the next step returns 0 and ramps the command in.",
             " * A bad sensor sample is held at its last good value for up to hold_samples samples",
             " * before it is a fault (out->status says so).",
             " * -1 means the CasADi-level call itself failed (it does not, for this code). */"]
    lines = [ln.replace("NAME", name) for ln in lines]
    lines += [f"/* casadi_real is {scalar.name}: an input, state or computed entry beyond FINITE_MAX in magnitude",
              f" * counts as non-finite (the bounds of the type, vdcgen.scalar; also in manifest.json real) */",
              f"#define {name.upper()}_FINITE_MAX {scalar.literal(scalar.finite_max)}"]
    for f in FAULTS:
        lines.append(f"#define {name.upper()}_FAULT_{f.name} {f.bit}  /* {f.meaning} */")
    from ..controller.step import STATUS
    lines.append("/* the bits of out->status: what the supervision did this sample (0 on a fault) */")
    lines += [f"#define {name.upper()}_STATUS_{k.upper()} {b}" for k, b in STATUS.items()]
    return lines + [""]


def _shape(size) -> str:
    r, c = size
    return f"{r}" if c == 1 else f"{r}x{c}"


def _strip_header_comment(h: str) -> str:
    """CasADi's header has its own extern "C" block; keep just the declarations."""
    h = re.sub(r"/\*.*?\*/\s*", "", h, count=1, flags=re.S)
    h = h.replace('#ifdef __cplusplus\nextern "C" {\n#endif\n', "")
    h = h.replace('#ifdef __cplusplus\n} /* extern "C" */\n#endif\n', "")
    return ('#ifdef __cplusplus\nextern "C" {\n#endif\n' + h.strip() +
            '\n#ifdef __cplusplus\n} /* extern "C" */\n#endif')
