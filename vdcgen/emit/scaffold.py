"""The files around the generated code, for embedding it: example_main.c, its Makefile, the
CMakeLists.txt and NAME.pc.in. Their text is in vdcgen/emit/templates/ (vdcgen.emit.render);
this module computes their values."""
from __future__ import annotations

from ..scalar import DOUBLE, Scalar
from .c_backend import c_units
from .function_set import EmittedFunction
from .render import render, render_each


def example_main(name: str, functions: list[EmittedFunction], n_dof: int, model=None,
                 scalar: Scalar = DOUBLE) -> str:
    """A standard-C99 example: the inverse dynamics once (a check against the spec), then, for a
    controller, the real control loop: init, a step every Ts, the state copy, fault handling.
    Every conversion between casadi_real (`scalar`) and double is explicit, so that it compiles
    clean under -Wdouble-promotion -Wfloat-conversion in either type."""
    shorts = {e.short for e in functions}
    controller = model is not None and "controller_step" in shorts
    return render("example_main.c.in", name=name, units=" ".join(c_units(name, shorts)), n_dof=n_dof,
                  controller=controller, **(_control_loop(model, scalar) if controller else {}))


def _c_list(values, scalar: Scalar) -> str:
    return ", ".join(scalar.literal(v) for v in values)


def _control_loop(model, scalar: Scalar) -> dict:
    """The control loop's values for a controller spec: the rest posture q0, the chambers' held
    pressures, the task axes (0-2 position, 3-5 rotation vector (E-35))."""
    import numpy as np
    from ..controller.impedance import AXES
    spec = model.spec
    lo = [j.lower if j.lower is not None else 0.0 for j in model.joints]
    hi = [j.upper if j.upper is not None else 0.0 for j in model.joints]
    q0 = list(0.5 * (np.array(lo) + np.array(hi)))
    if spec.control.redundancy is not None:
        q0 = list(spec.control.redundancy.posture)
    p_hold = [0.5 * j.actuator.hydraulics.p_supply for j in model.joints if j.actuator.pressures]
    axes = [AXES.index(a) for a in spec.contact.axes]
    Ts = spec.sample_time
    return {"duration": f"{1000 * Ts:g}", "Ts": f"{Ts:g}", "n_q0": len(q0), "q0": _c_list(q0, scalar),
            "pressures": bool(p_hold), "n_p_hold": len(p_hold), "p_hold": _c_list(p_hold, scalar),
            "rotational": any(a >= 3 for a in axes), "n_axes": len(axes), "axes": ", ".join(map(str, axes))}


def _objects(units) -> list[str]:
    return [u[:-2] + ".o" for u in units]


def build_products(name: str, units=None) -> list[str]:
    """The files `make` writes next to the sources (the manifest lists them as vdcgen's); `units`:
    the C files (vdcgen.emit.c_backend.c_units; default NAME.c alone)."""
    return [*_objects(units or [f"{name}.c"]), f"lib{name}.a", "example"]


def makefile(name: str, units=None) -> str:
    """The Makefile of lib NAME.a from its C files `units` (default NAME.c alone): one object
    each, so that `make -j` compiles them at once."""
    units = units or [f"{name}.c"]
    rows = [{"name": name, "object": o, "source": u} for u, o in zip(units, _objects(units))]
    rules = render_each("make_rule.in", rows, sep="\n")
    return render("Makefile.in", name=name, n_units=len(units), plural=len(units) > 1,
                  objects=" ".join(_objects(units)), rules=rules, products=" ".join(build_products(name, units)))


def cmake_lists(name: str, version: str, units=None) -> str:
    """CMakeLists.txt: the static library NAME::NAME and, built on its own, the example. Works
    through add_subdirectory and, installed, through find_package(NAME); installs NAME.pc.
    Without CMAKE_BUILD_TYPE (single-config generators) it builds Release, compiled like the
    Makefile (`-O2`, warnings) plus `-fno-semantic-interposition` (the target is PIC) when the
    compiler accepts it: an unoptimised controller step is about 6x slower."""
    return render("CMakeLists.txt.in", name=name, version=version, sources=" ".join(units or [f"{name}.c"]))


def pkg_config(name: str, version: str) -> str:
    """NAME.pc.in: configured and installed by the CMakeLists; the prefix is found from where the
    .pc file lies, so the installed tree can move."""
    return render("pkg.pc.in", name=name, version=version)
