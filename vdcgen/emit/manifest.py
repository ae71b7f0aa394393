"""manifest.json: every emitted function with its inputs and outputs, the spec hash, the version."""
from __future__ import annotations

import json
from pathlib import Path

import casadi as ca

from .. import __version__
from ..mathops import sympy_version
from .function_set import EmittedFunction


def _ports(f: ca.Function, kind: str, units) -> list[dict]:
    n = f.n_in() if kind == "in" else f.n_out()
    out = []
    for i in range(n):
        name = f.name_in(i) if kind == "in" else f.name_out(i)
        size = f.size_in(i) if kind == "in" else f.size_out(i)
        out.append({"name": name, "shape": list(size), "unit": units[i], "storage": "column-major"})
    return out


def state_layout_doc(model) -> dict:
    from ..controller.layout import initial_state, state_layout
    lay = state_layout(model)
    entries = [{"name": b.name, "start": b.start, "size": b.size} for b in lay.blocks]
    return {"size": lay.size, "entries": entries, "initial": [float(v) for v in initial_state(model)]}


def params_layout_doc(model) -> dict:
    from ..controller.params import CHECK, block_form, default_params, param_layout
    lay = param_layout(model)
    entries = []
    for b in lay.blocks:
        form = block_form(lay, b.name)
        ends = lay.box.of(b.slice)
        entries.append({"name": b.name, "start": b.start, "size": b.size, **({"form": form} if form else {}),
                        "lo": ends[0] if ends else None, "hi": ends[1] if ends else None})
    return {"size": lay.size, "entries": entries, "default": [float(v) for v in default_params(model)],
            "retune_box": "lo <= params <= hi entry by entry, verified by vdcgen compile (the sampled loop over "
                          "contact.stiffness_range and in free space); lo, hi null: not boxed",
            "check_bits": [{"name": k, "bit": b, "meaning": m} for k, (b, m) in CHECK.items()]}


def _faults_doc(model) -> dict:
    from ..controller.fault import FAULTS
    from ..controller.layout import state_layout
    from ..controller.step import STATUS
    return {"rule": "the step returns the sum of these bits (also output 'fault'); on a fault every actuator "
                    "command is 0, every other output is 0 and state_next is the kept state: the input state "
                    "with the bridging blocks re-initialised and started, recovery, u_prev 0 (the initial "
                    "state, recovery 0, if the input state is not finite)",
            "bits": [{"name": f.name, "bit": f.bit, "meaning": f.meaning} for f in FAULTS],
            "bridging": state_layout(model).bridging_blocks(),
            "status_bits": [{"name": k, "bit": b} for k, b in STATUS.items()]}


def manifest(model, functions: list[EmittedFunction], files: list[str], composition: str,
             sha256: dict[str, str] | None = None, build_products: list[str] | None = None,
             user_edited: list[str] | None = None, c_sources: list[str] | None = None, scalar=None,
             target: str = "host", footprint: dict | None = None) -> str:
    """The manifest text. `files`: everything vdcgen wrote (the ownership record of the directory);
    `sha256`: each of those files' hash but the manifest's (to tell a user's edit);
    `build_products`: what the Makefile builds there (also vdcgen's to replace); `c_sources`: the
    C files to compile, in link order (vdcgen.emit.c_backend.c_units); `scalar`: the C type
    (vdcgen.scalar; default double) and the bounds derived from it; `footprint`: the stack and sizes
    on the target (vdcgen.emit.footprint)."""
    from ..scalar import DOUBLE
    spec = model.spec
    scalar = scalar or DOUBLE
    doc = {
        "generator": f"vdcgen {__version__}",
        "casadi": ca.__version__,
        "sympy": sympy_version(),
        "spec": {"name": spec.name, "sha256": spec.source_sha256},
        "sample_time_s": spec.sample_time,
        "composition": composition,
        "target": target,
        "real": {"type": scalar.name, "bytes": scalar.size, "finite_max": scalar.finite_max, "tiny": scalar.tiny,
                 "epsilon": scalar.eps, "rtol": scalar.rtol},
        "footprint": footprint or {"measured": False, "why": "not asked for"},
        "functions": [{
            "name": e.function.name(),
            "short": e.short,
            "doc": e.doc,
            "inputs": _ports(e.function, "in", e.units_in),
            "outputs": _ports(e.function, "out", e.units_out),
            "work": {"sz_arg": int(e.function.sz_arg()), "sz_res": int(e.function.sz_res()),
                     "sz_iw": int(e.function.sz_iw()), "sz_w": int(e.function.sz_w())},
        } for e in functions],
        "state_layout": state_layout_doc(model) if any(e.short == "controller_step" for e in functions) else None,
        "faults": _faults_doc(model) if any(e.short == "controller_step" for e in functions) else None,
        "params_layout": params_layout_doc(model) if any(e.short == "controller_step" for e in functions) else None,
        "c_sources": list(c_sources or [f"{model.name}.c"]),
        "files": sorted(files),
        "build_products": sorted(build_products or []),
        "sha256": {k: sha256[k] for k in sorted(sha256 or {})},
        "user_edited": sorted(user_edited or []),
    }
    return json.dumps(doc, indent=2, ensure_ascii=False) + "\n"


def c_sources(out_dir, diagnostics: bool = True) -> list:
    """The C files of an emitted directory, in link order, as its manifest lists them (a
    directory written before the step had a translation unit of its own: its one <name>.c).
    `diagnostics=False`: without <name>_diagnostics.c, for a loop that does not call it."""
    from .c_backend import optional_unit
    out = Path(out_dir)
    doc = json.loads((out / "manifest.json").read_text(encoding="utf-8"))
    files = doc.get("c_sources") or [f"{doc['spec']['name']}.c"]
    return [out / f for f in files if diagnostics or f != optional_unit(doc["spec"]["name"])]
