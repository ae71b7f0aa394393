"""`vdcgen compile`: write the whole output directory crash-safely and deterministically."""
from __future__ import annotations

import hashlib
import json
import shutil
import sys
import time
from pathlib import Path

from .. import __version__
from ..errors import InternalError, VdcgenError
from ..model import Model
from ..output_paths import replace_dir
from . import cache
from .c_backend import generate_c
from .casadi_backend import write_casadi
from .config import as_config, check_representable, resolve
from .function_set import function_set
from .manifest import manifest
from .scaffold import build_products, cmake_lists, example_main, makefile, pkg_config

MANIFEST = "manifest.json"
EDITABLE = ("example_main.c",)      # templates the user may edit: kept, never overwritten


def _stderr_warning(msg: str) -> None:
    print(f"warning: {msg}", file=sys.stderr)


def write_directory(model: Model, out_dir: Path, progress=print, config="auto",
                    force: bool = False, warn=_stderr_warning, cache_dir: Path | None = None) -> dict:
    """Generate everything into a temporary sibling, then swap it into place (output_paths.replace_dir).

    `out_dir` must be absent, empty or a previous vdcgen output, unless `force`. On any failure
    the previous `out_dir` is left as it was. An edited example_main.c is kept (with a warning).
    With `cache_dir` (vdcgen.emit.cache), an output derived before from the same spec, config and
    code is copied from there, and a derived one is kept there; `timings` then says `cached`."""
    out_dir = Path(out_dir)
    timings = {}
    if as_config(config).real != "double":       # before anything is written: the spec's line
        check_representable(model.spec, as_config(config).scalar)
    entry_name = cache.key(model.spec, as_config(config)) if cache_dir is not None else None
    entry = cache.lookup(cache_dir, entry_name) if cache_dir is not None else None

    def build(tmp: Path) -> None:
        if entry is not None and _copy_cached(entry, out_dir, tmp, warn):
            timings.update(cached=True, composition=as_config(config).composition(model.n_dof))
            return
        derive(tmp)

    def derive(tmp: Path) -> None:
        t0 = time.perf_counter()
        functions = function_set(model, config)
        timings["symbolic_s"] = time.perf_counter() - t0
        timings["composition"] = as_config(config).composition(model.n_dof)
        progress(f"  {len(functions)} functions ({timings['composition']}): " + ", ".join(e.short for e in functions))
        t0 = time.perf_counter()
        state = None
        if any(e.short == "controller_step" for e in functions):
            from ..controller.layout import initial_state, state_layout
            from ..controller.params import default_params, param_layout
            state = (state_layout(model), initial_state(model), param_layout(model), default_params(model))
        c_srcs, h_src = generate_c(model.name, functions, state, as_config(config).scalar)
        units = list(c_srcs)
        files = {**c_srcs, f"{model.name}.h": h_src,
                 "example_main.c": example_main(model.name, functions, model.n_dof, model, as_config(config).scalar),
                 "Makefile": makefile(model.name, units),
                 "CMakeLists.txt": cmake_lists(model.name, __version__, units),
                 f"{model.name}.pc.in": pkg_config(model.name, __version__)}
        cfg = as_config(config)
        if cfg.target != "host":           # the board's compiler and flags for CMake (vdcgen.emit.targets)
            from .targets import target, toolchain_file
            files[f"toolchain-{cfg.target}.cmake"] = toolchain_file(target(cfg.target), cfg.real)
        for fname, text in files.items():
            (tmp / fname).write_text(text)
        footprint = _footprint(model.name, tmp, units, cfg, warn)
        if footprint.get("measured"):       # its #defines into the header
            from .footprint import with_header_lines
            files[f"{model.name}.h"] = with_header_lines(files[f"{model.name}.h"], model.name, footprint, cfg.target)
            (tmp / f"{model.name}.h").write_text(files[f"{model.name}.h"])
        written = list(files) + write_casadi(tmp, functions)
        kept = _keep_user_edits(out_dir, tmp, {f: _sha256(tmp / f) for f in written}, warn)
        if kept:
            timings["kept"] = kept                  # not the spec's pure output: not cached
        hashes = {f: _sha256(tmp / f) for f in sorted(written)}      # what is really in the directory
        (tmp / MANIFEST).write_text(manifest(model, functions, written + [MANIFEST], timings["composition"],
                                             hashes, build_products(model.name, units), kept, units,
                                             as_config(config).scalar, as_config(config).target, footprint))
        timings["codegen_s"] = time.perf_counter() - t0
        timings["c_lines"] = sum(c.count("\n") for c in c_srcs.values())

    try:
        replace_dir(out_dir, build, MANIFEST, force)
    except (VdcgenError, BrokenPipeError):
        raise
    except Exception as exc:  # an internal failure: keep the old output, report clearly
        raise InternalError(f"code generation failed for {model.name}: {type(exc).__name__}: {exc}") from exc
    if cache_dir is not None and entry is None and "kept" not in timings:
        cache.store(cache_dir, entry_name, out_dir)
    return timings


def _footprint(name: str, tmp: Path, units: list[str], cfg, warn) -> dict:
    """The manifest's `footprint` (vdcgen.emit.footprint): measured on a board by default."""
    if not cfg.measures_footprint:
        return {"measured": False, "why": "not asked for on the host (vdcgen compile --footprint)"}
    from .footprint import measure
    from .targets import target
    doc = measure(tmp, name, units, target(cfg.target), cfg.real)
    if not doc["measured"]:
        warn(f"the footprint on {cfg.target} was not measured: {doc['why']}")
    return doc


def _copy_cached(entry: Path, out_dir: Path, tmp: Path, warn) -> bool:
    """The cached output into `tmp`, as deriving it would have written it; False (nothing
    copied) when the previous output holds an edited example_main.c, whose keeping changes the
    manifest: then the output is derived."""
    hashes = json.loads((entry / MANIFEST).read_text(encoding="utf-8"))["sha256"]
    if any(keep for _, keep in _user_edits(out_dir, hashes)):
        return False
    cache.copy_into(entry, tmp)
    _keep_user_edits(out_dir, tmp, hashes, warn)          # the warnings of replaced edited files
    return True


def _sha256(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def _recorded(out_dir: Path) -> tuple[dict, set]:
    """The sha256 map and the user-edited files of the previous output's manifest (empty if none)."""
    try:
        doc = json.loads((out_dir / MANIFEST).read_text(encoding="utf-8"))
        return dict(doc.get("sha256") or {}), set(doc.get("user_edited") or [])
    except (OSError, ValueError, TypeError, AttributeError):
        return {}, set()


def _user_edits(out_dir: Path, hashes: dict) -> list[tuple[str, bool]]:
    """(name, kept) of the previous output's files that differ from the new ones (`hashes`) and
    from what vdcgen wrote there (the manifest's sha256): an editable file is kept, a generated
    one that vdcgen wrote is replaced."""
    recorded, user_edited = _recorded(out_dir)
    edits = []
    for name, new in hashes.items():
        old = out_dir / name
        if not old.is_file():
            continue
        current = _sha256(old)
        if current == new or (current == recorded.get(name) and name not in user_edited):
            continue                                  # unchanged, or vdcgen's own previous version
        if name in EDITABLE or name in recorded:
            edits.append((name, name in EDITABLE))
    return edits


def _keep_user_edits(out_dir: Path, tmp: Path, hashes: dict, warn) -> list[str]:
    """Compare the previous output with what vdcgen wrote there (`_user_edits`): an edited
    example_main.c is copied into the new output, and stays the user's in the new manifest; an
    edited generated file is replaced, with a warning. Returns the names kept."""
    recorded, _ = _recorded(out_dir)
    kept = []
    for name, keep in _user_edits(out_dir, hashes):
        old = out_dir / name
        if keep:
            shutil.copy2(old, tmp / name)
            kept.append(name)
            why = "edited since vdcgen wrote it" if name in recorded else \
                "differs from the new template and the old manifest has no checksum to tell an edit"
            warn(f"{old}: {why}; kept, the new template was not written (delete the file to get it)")
        else:
            warn(f"{old}: edited since vdcgen wrote it; replaced (it is generated and says 'Do not edit': "
                 "change the spec instead)")
    return sorted(kept)


def compile_spec(spec_path, out_dir=None, progress=print, config="auto",
                 force: bool = False, options: dict | None = None) -> tuple[Path, dict]:
    """`vdcgen compile`: `options` (inline, real, target, footprint; None: not given) resolved with
    the spec's `emit:` section (vdcgen.emit.config.resolve), else `config`."""
    from ..spec import load_spec
    from ..spec.parse.controllable import require_controller
    spec = load_spec(spec_path)
    require_controller(spec)         # a spec that gives no controller step: exit 2, nothing written
    if options is not None:
        config = resolve(spec, **options)
    model = Model(spec)
    out = Path(out_dir) if out_dir else Path("generated") / spec.name
    progress(f"compiling {spec_path} → {out}/")
    timings = write_directory(model, out, progress, config, force)
    return out, timings
