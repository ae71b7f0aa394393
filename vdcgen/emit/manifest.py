"""manifest.json: every emitted function with its inputs and outputs, the spec hash, the version."""
from __future__ import annotations

import json

import casadi as ca

from .. import __version__
from .function_set import EmittedFunction


def _ports(f: ca.Function, kind: str, units) -> list[dict]:
    n = f.n_in() if kind == "in" else f.n_out()
    out = []
    for i in range(n):
        name = f.name_in(i) if kind == "in" else f.name_out(i)
        size = f.size_in(i) if kind == "in" else f.size_out(i)
        out.append({"name": name, "shape": list(size), "unit": units[i], "storage": "column-major"})
    return out


def manifest(spec, functions: list[EmittedFunction], files: list[str]) -> str:
    doc = {
        "generator": f"vdcgen {__version__}",
        "casadi": ca.__version__,
        "spec": {"name": spec.name, "sha256": spec.source_sha256},
        "sample_time_s": spec.sample_time,
        "functions": [{
            "name": e.function.name(),
            "short": e.short,
            "doc": e.doc,
            "inputs": _ports(e.function, "in", e.units_in),
            "outputs": _ports(e.function, "out", e.units_out),
            "work": {"sz_arg": int(e.function.sz_arg()), "sz_res": int(e.function.sz_res()),
                     "sz_iw": int(e.function.sz_iw()), "sz_w": int(e.function.sz_w())},
        } for e in functions],
        "files": sorted(files),
    }
    return json.dumps(doc, indent=2, ensure_ascii=False) + "\n"
