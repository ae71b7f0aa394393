"""`vdcgen compile`: write the whole output directory atomically and deterministically."""
from __future__ import annotations

import os
import shutil
import tempfile
import time
from pathlib import Path

from ..errors import InternalError, VdcgenError
from ..model import Model
from .c_backend import generate_c
from .casadi_backend import write_casadi
from .function_set import function_set, inline_for
from .manifest import manifest
from .templates import example_main, makefile


def write_directory(model: Model, out_dir: Path, progress=print, inline: str = "auto") -> dict:
    """Generate everything into a temporary sibling, then swap it into place.

    On any failure the previous `out_dir` is left as it was.
    """
    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.tmp-", dir=out_dir.parent))
    timings = {}
    try:
        t0 = time.perf_counter()
        functions = function_set(model, inline)
        timings["symbolic_s"] = time.perf_counter() - t0
        flat = inline_for(model, inline)
        timings["composition"] = "inlined" if flat else "per-subsystem calls"
        progress(f"  {len(functions)} functions ({timings['composition']}): " + ", ".join(e.short for e in functions))
        t0 = time.perf_counter()
        init = None
        if any(e.short == "controller_step" for e in functions):
            from ..symbolic.controller import initial_state
            init = initial_state(model)
        c_src, h_src = generate_c(model.name, functions, init)
        files = {f"{model.name}.c": c_src, f"{model.name}.h": h_src,
                 "example_main.c": example_main(model.name, functions, model.n_dof),
                 "Makefile": makefile(model.name)}
        for fname, text in files.items():
            (tmp / fname).write_text(text)
        casadi_files = write_casadi(tmp, functions)
        all_files = list(files) + casadi_files + ["manifest.json"]
        (tmp / "manifest.json").write_text(manifest(model, functions, all_files, timings["composition"]))
        timings["codegen_s"] = time.perf_counter() - t0
        timings["c_lines"] = c_src.count("\n")
        _swap_into_place(tmp, out_dir)
    except VdcgenError:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    except Exception as exc:  # an internal failure: keep the old output, report clearly
        shutil.rmtree(tmp, ignore_errors=True)
        raise InternalError(f"code generation failed for {model.name}: {type(exc).__name__}: {exc}") from exc
    return timings


def _swap_into_place(tmp: Path, out_dir: Path) -> None:
    os.chmod(tmp, 0o755)
    if out_dir.exists():
        old = out_dir.with_name(f".{out_dir.name}.old-{os.getpid()}")
        os.replace(out_dir, old)
        try:
            os.replace(tmp, out_dir)
        except OSError:
            os.replace(old, out_dir)
            raise
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp, out_dir)


def compile_spec(spec_path, out_dir=None, progress=print, inline: str = "auto") -> tuple[Path, dict]:
    from ..spec import load_spec
    spec = load_spec(spec_path)
    model = Model(spec)
    out = Path(out_dir) if out_dir else Path("generated") / spec.name
    progress(f"compiling {spec_path} → {out}/")
    timings = write_directory(model, out, progress, inline)
    return out, timings
