"""C backend: CasADi's code generator, made -Wall -Wextra -pedantic clean, plus a typed API.

The CasADi calling convention (arg/res/iw/w/mem, _work, _n_in, _sparsity_in, ...) is kept
unchanged so that casadi.external loads every function. On top, per function, an `_in`/`_out`
struct with named fields and an `_eval` wrapper that uses a caller-owned workspace: nothing is
allocated, and the code is reentrant (no static mutable state). The typed API's text is in
vdcgen/emit/templates/ (api.h.in, function.h.in, function.c.in, controller.h.in, ...), rendered
by vdcgen.emit.render; this module computes its values.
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
from .render import render, render_each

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
    apis = [(e.short, *_typed_api(name, e)) for e in functions]      # (short, header, definition)
    controller = None                   # (header, C) of a controller's API
    if state is not None:
        cond = next(e.function for e in functions if e.short == "params_conditions")
        controller = _controller_api(name, *state, {k: getattr(cond, f"sz_{k}")() for k in ("arg", "res", "iw", "w")},
                                     scalar)
    header = render("api.h.in", name=name, NAME=name.upper(), version=__version__,
                    casadi_declarations="".join(_strip_header_comment(h) + "\n\n" for _, h in parts),
                    **{f"ws_{k}": v for k, v in sz.items()}, functions="".join(h for _, h, _ in apis),
                    controller=controller[0] if controller else "")

    def typed_api(definitions: list[str]) -> str:
        return render("api.c.in", name=name, definitions="\n".join(definitions))

    banner = "/* {}: generated by vdcgen {} (tool versions in manifest.json). Do not edit. */\n".format
    main = [c for short, _, c in apis if short != DIAGNOSTICS_FN] + ([controller[1]] if controller else [])
    sources = {units[0]: banner(units[0], __version__) + csrc + typed_api(main)}
    for unit, (c, _) in zip(units[1:], parts[1:]):          # the diagnostics' typed API: in their own unit
        own = [c for short, _, c in apis if short == DIAGNOSTICS_FN] if unit == optional_unit(name) else None
        sources[unit] = banner(unit, __version__) + c + (typed_api(own) if own is not None else "")
    return sources, header


def _typed_api(name: str, e: EmittedFunction) -> tuple[str, str]:
    """The _in / _out structs and the _eval wrapper of one function: (header, C)."""
    f = e.function
    sym = f.name()
    n_in, n_out = f.n_in(), f.n_out()
    inputs = _members((f.name_in(i), _c_array(f.nnz_in(i)), f"{_shape(f.size_in(i))}, {e.units_in[i]}")
                      for i in range(n_in))
    outputs = _members((f.name_out(i), _c_array(f.nnz_out(i)), f"{_shape(f.size_out(i))}, {e.units_out[i]}")
                       for i in range(n_out))
    bindings = [{"slot": "arg", "i": i, "side": "in", "port": f.name_in(i)} for i in range(n_in)]
    bindings += [{"slot": "res", "i": i, "side": "out", "port": f.name_out(i)} for i in range(n_out)]
    common = {"name": name, "sym": sym, "has_in": n_in > 0}
    # the diagnostics take the step's inputs, as they are: one struct for both calls
    hdr = render("function.h.in", **common, short=e.short, doc=e.doc, step_inputs=e.short == DIAGNOSTICS_FN,
                 step=STEP, inputs=inputs, outputs=outputs)
    # the fault contract: the code is an output of the expression graph
    body = render("function.c.in", **common, bindings=render_each("ws_binding.c.in", bindings),
                  fault="fault" in f.name_out())
    return hdr, body


def _controller_api(name: str, layout, init_state, params_layout, params_default,
                    conditions_sizes: dict, scalar: Scalar = DOUBLE) -> tuple[str, str]:
    """The fault codes, the state struct, <name>_init and <name>_step, the runtime parameters'
    struct, <name>_params_default and <name>_params_check (`conditions_sizes`: the work array
    sizes of <name>_params_conditions, so the check needs no workspace): (header, C)."""
    from ..controller.fault import FAULTS
    from ..controller.params import CHECK
    from ..controller.step import STATUS

    def bits(group: str, rows) -> str:
        return render_each("bit.h.in", [{"NAME": name.upper(), "group": group, "key": key, "bit": bit,
                                         "described": meaning is not None, "meaning": meaning}
                                        for key, bit, meaning in rows])

    def members(blocks) -> str:
        return _members((b.c_name, b.size, f"offset {b.start}") for b in blocks)

    values = {"name": name, "NAME": name.upper()}
    hdr = render("controller.h.in", **values, state_size=len(init_state), params_size=len(params_default),
                 real=scalar.name, finite_max=scalar.literal(scalar.finite_max),
                 fault_bits=bits("FAULT", [(f.name, f.bit, f.meaning) for f in FAULTS]),
                 status_bits=bits("STATUS", [(k.upper(), b, None) for k, b in STATUS.items()]),
                 state_members=members(layout.blocks), params_members=members(params_layout.blocks),
                 check_bits=bits("PARAMS", [(k, bit, meaning) for k, (bit, meaning) in CHECK.items()]))
    impl = render("controller.c.in", **values, initial_state=_literals(init_state, scalar),
                  params_default=_literals(params_default, scalar),
                  params_lo=_literals(_box_ends(params_layout, 0), scalar),
                  params_hi=_literals(_box_ends(params_layout, 1), scalar),
                  **{f"check_{k}": max(1, v) for k, v in conditions_sizes.items()}, minus_one=scalar.literal(-1.0))
    return hdr, impl


def _members(rows) -> str:
    """The members of a struct of casadi_real arrays, one (name, size, comment) a row."""
    return render_each("struct_member.h.in", [{"member": m, "size": n, "note": note} for m, n, note in rows])


def _literals(values, scalar: Scalar = DOUBLE) -> str:
    """The lines of a C array initialiser, four values a line: each value as a literal of the
    type (exact), or -+INFINITY."""
    def c(v: float) -> str:
        return scalar.literal(v) if math.isfinite(v) else ("INFINITY" if v > 0 else "-INFINITY")
    return "  " + ",\n  ".join(", ".join(c(v) for v in values[i:i + 4]) for i in range(0, len(values), 4)) + "\n"


def _box_ends(layout, end: int) -> list[float]:
    """lo (end 0) or hi (1) of every params entry: the retune box, -+inf where it is not boxed."""
    out = [(-math.inf, math.inf)[end]] * layout.size
    box = layout.box
    for i, v in zip(box.index, (box.lo, box.hi)[end]):
        out[int(i)] = float(v)
    return out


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
