"""Compile C sources with the system compiler, cached by content.

The cache key covers the sources, the headers they include that live next to them or in
`include_dirs` (found by following `#include` lines), the compiler command, its `--version`
output, and every flag. The artefact's file name contains the key, so a changed library is
never written over, or reloaded from, a path that a process may already have dlopen'ed
(dlopen caches by path). Builds go to a temporary name in the cache directory and are moved
into place with `os.replace`, so a reader never sees a half-written file. The artefact's content
hash is recorded beside it first (vdcgen.caches) and checked before its path is returned, so a
library is dlopen'ed only when it is the one that was built: a truncated or replaced one is
removed and built again, with a one-line warning.
"""
from __future__ import annotations

import hashlib
import os
import re
import shlex
import shutil
import subprocess
import sys
import uuid
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Iterable, Sequence

from .. import caches
from ..errors import VdcgenError

BASE_FLAGS = ("-O2", "-std=c99")          # -O2: the generated Makefile's CFLAGS (emit/templates/Makefile.in)
SHARED_FLAGS = ("-fPIC", "-shared")
# Without it, -fPIC code may not inline or specialise calls between the library's own global
# functions (ELF lets another library interpose them): the Panda step 6.7 us against 3.2 us.
NO_INTERPOSITION = "-fno-semantic-interposition"
LINK_LIBS = ("-lm",)
SHARED_EXT = ".dylib" if sys.platform == "darwin" else ".so"
_SCHEME = "vdcgen-harness-build-2"   # bump to invalidate every cached artefact (2: with content records)
_STDERR_LIMIT = 4000                 # characters of compiler output kept in a CompileError

_INCLUDE_RE = re.compile(r'^[ \t]*#[ \t]*include[ \t]*([<"])([^>"]+)[>"]', re.MULTILINE)


class CompileError(VdcgenError):
    """The C compiler failed (or could not be run). Carries the command and trimmed stderr."""

    exit_code = 1

    def __init__(self, message: str, *, cmd: Sequence[str] = (), stderr: str = "",
                 returncode: int | None = None):
        self.cmd, self.stderr, self.returncode = list(cmd), stderr, returncode
        super().__init__(message)


def compiler_command() -> list[str]:
    """`$CC` (split like a shell would, so `ccache gcc` works) or `cc`."""
    cc = os.environ.get("CC", "").strip()
    return shlex.split(cc) if cc else ["cc"]


_VERSION_CACHE: dict[tuple[str, ...], str] = {}


def compiler_version(cc: Sequence[str]) -> str:
    """The compiler's `--version` output (memoised per process); part of the cache key."""
    key = tuple(cc)
    if key not in _VERSION_CACHE:
        if shutil.which(cc[0]) is None:
            raise CompileError(f"C compiler {cc[0]!r} not found on PATH (set $CC to a C compiler)",
                               cmd=cc)
        try:
            out = subprocess.run([*cc, "--version"], capture_output=True, text=True, timeout=60)
        except (OSError, subprocess.SubprocessError) as exc:
            raise CompileError(f"cannot run C compiler {' '.join(cc)!r}: {exc}", cmd=cc) from exc
        _VERSION_CACHE[key] = out.stdout + out.stderr
    return _VERSION_CACHE[key]


_ACCEPTS_CACHE: dict[tuple[tuple[str, ...], str, str], bool] = {}


def accepts_flag(cc: Sequence[str], flag: str) -> bool:
    """Whether `cc` compiles a trivial C file with `flag` without an error or a warning
    (`-Werror`: clang warns on some flags it ignores). Probed once per compiler and version in
    a process."""
    key = (tuple(cc), compiler_version(cc), flag)
    if key not in _ACCEPTS_CACHE:
        try:
            proc = subprocess.run([*cc, flag, "-Werror", "-fPIC", "-x", "c", "-c", "-", "-o", os.devnull],
                                  input="int vdcgen_probe(void) { return 0; }\n",
                                  capture_output=True, text=True, timeout=60)
            _ACCEPTS_CACHE[key] = proc.returncode == 0
        except (OSError, subprocess.SubprocessError):
            _ACCEPTS_CACHE[key] = False
    return _ACCEPTS_CACHE[key]


def shared_flags(cc: Sequence[str]) -> tuple[str, ...]:
    """`-fPIC -shared`, with `-fno-semantic-interposition` when `cc` accepts it (gcc >= 5, clang >= 9)."""
    return (*SHARED_FLAGS, *((NO_INTERPOSITION,) if accepts_flag(cc, NO_INTERPOSITION) else ()))


def default_cache_dir() -> Path:
    """`$VDCGEN_CACHE/build`, else ~/.cache/vdcgen/build."""
    return caches.directory("build")


def local_headers(sources: Iterable[Path], include_dirs: Sequence[Path]) -> list[Path]:
    """Headers reached from `sources` through #include lines that resolve next to the including
    file (quoted form) or in `include_dirs` (both forms). System headers are not followed."""
    seen: set[Path] = set()
    found: list[Path] = []
    stack = [Path(s) for s in sources]
    while stack:
        f = stack.pop()
        try:
            text = f.read_text(errors="replace")
        except OSError:
            continue
        for kind, name in _INCLUDE_RE.findall(text):
            dirs = ([f.parent] if kind == '"' else []) + list(include_dirs)
            for d in dirs:
                cand = (d / name).resolve()
                if cand.is_file():
                    if cand not in seen:
                        seen.add(cand)
                        found.append(cand)
                        stack.append(cand)
                    break
    return sorted(found)


def _cache_key(cc, version, flags, sources, include_dirs, kind) -> str:
    h = hashlib.sha256()

    def put(tag: str, data: bytes) -> None:
        h.update(tag.encode() + b"\0" + str(len(data)).encode() + b"\0" + data)

    put("scheme", _SCHEME.encode())
    put("kind", kind.encode())
    put("cc", "\0".join(cc).encode())
    put("version", version.encode())
    put("flags", "\0".join(flags).encode())
    put("include_dirs", "\0".join(str(d) for d in include_dirs).encode())
    for s in sources:                       # order matters to the linker: keep it
        put("source", s.read_bytes())
    for hdr in local_headers(sources, include_dirs):
        put("header-name", hdr.name.encode())
        put("header", hdr.read_bytes())
    return h.hexdigest()[:24]


def _trim(text: str, limit: int = _STDERR_LIMIT) -> str:
    text = text.strip()
    if len(text) <= limit:
        return text
    head, tail = text[: limit // 4], text[-(3 * limit) // 4:]
    return f"{head}\n[... {len(text) - len(head) - len(tail)} characters omitted ...]\n{tail}"


def _safe_stem(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name) or "lib"


def build(sources: Sequence[Path | str], *, kind: str = "shared", include_dirs=(),
          extra_flags=(), cache_dir=None, stem: str | None = None,
          timeout: float | None = None) -> Path:
    """Compile `sources` into a shared library (`kind="shared"`) or an executable
    (`kind="exe"`) in the cache; return its path. See `compile_library`."""
    if kind not in ("shared", "exe"):
        raise ValueError(f"kind must be 'shared' or 'exe', not {kind!r}")
    srcs = [Path(s).resolve() for s in sources]
    if not srcs:
        raise CompileError("no C sources given")
    for s in srcs:
        if not s.is_file():
            raise CompileError(f"C source not found: {s}")
    incs = [Path(d).resolve() for d in include_dirs]
    extra = [str(f) for f in extra_flags]
    cc = compiler_command()
    flags = [*BASE_FLAGS, *(shared_flags(cc) if kind == "shared" else ()), *extra]   # all in the key
    key = _cache_key(cc, compiler_version(cc), flags, srcs, incs, kind)

    out_dir = Path(cache_dir).expanduser() if cache_dir is not None else default_cache_dir()
    out_dir.mkdir(parents=True, exist_ok=True)
    base = _safe_stem(stem or srcs[0].stem)
    if kind == "shared":
        out = out_dir / f"lib{base}-{key}{SHARED_EXT}"
    else:
        out = out_dir / f"{base}-{key}"
    if caches.verified(out, "compiled library" if kind == "shared" else "compiled executable"):
        return out

    # A unique name the compiler creates itself (so it gets the usual permissions).
    tmp = out_dir / f".tmp-{base}-{os.getpid()}-{uuid.uuid4().hex[:12]}{out.suffix}"
    incl = [f"-I{d}" for d in incs]
    units = [s for s in srcs if s.suffix == ".c"]              # objects among the inputs are linked as they are
    parallel = len(units) > 1 and sum(s.stat().st_size for s in units) >= PARALLEL_BYTES
    objects = {s: tmp.with_name(f"{tmp.name}.{i}.o") for i, s in enumerate(units)} if parallel else {}
    try:
        if objects:             # translation units compiled at once (a machine's step is one of them)
            with ThreadPoolExecutor(max_workers=min(len(units), os.cpu_count() or 1)) as pool:
                list(pool.map(lambda s: _run([*cc, *flags, *incl, "-c", str(s), "-o", str(objects[s])], [s], timeout),
                              units))
            _run([*cc, *flags, *(str(objects.get(s, s)) for s in srcs), "-o", str(tmp), *LINK_LIBS], srcs, timeout)
        else:
            _run([*cc, *flags, *incl, *map(str, srcs), "-o", str(tmp), *LINK_LIBS], srcs, timeout)
        caches.seal(out, caches.digest(tmp))   # the record first: a reader that sees `out` sees it
        os.replace(tmp, out)
    finally:
        for f in [tmp, *objects.values()]:
            if f.exists():
                f.unlink()
    return out


PARALLEL_BYTES = 2_000_000   # C sources this large compile one compiler per file at once (a 32-joint
                             # chain: 5 MB); below it one compiler for all (its start-up is the cost)


def _run(cmd: list[str], srcs: Sequence[Path], timeout: float | None) -> None:
    """Run one compiler command; CompileError (the trimmed stderr) on a failure or a timeout."""
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        raise CompileError(f"C compilation timed out after {timeout} s: {shlex.join(cmd)}",
                           cmd=cmd) from exc
    except OSError as exc:
        raise CompileError(f"cannot run C compiler: {exc}", cmd=cmd) from exc
    if proc.returncode != 0:
        err = _trim(proc.stderr or proc.stdout)
        names = ", ".join(s.name for s in srcs)
        raise CompileError(
            f"C compilation of {names} failed (exit {proc.returncode}).\n"
            f"command: {shlex.join(cmd)}\n{err}",
            cmd=cmd, stderr=err, returncode=proc.returncode)


def compile_library(c_files: Sequence[Path | str], *, include_dirs=(), extra_flags=(),
                    cache_dir=None) -> Path:
    """Compile C files into a shared library with `$CC` (or `cc`) using
    `-O2 -std=c99 -fPIC -shared [-fno-semantic-interposition] ... -lm` (the last flag when the
    compiler accepts it, see `shared_flags`); return the cached library's path.

    Several files of PARALLEL_BYTES or more in all are compiled to objects at once (one compiler
    per core), then linked: an emitted machine's controller step is a translation unit of its own.
    Cached in `cache_dir` (default `$VDCGEN_CACHE/build`, else `~/.cache/vdcgen/build`) under a name
    containing a hash of the sources, locally included headers, flags and compiler version:
    same inputs → same path, without recompiling; any change → a new path. Raises
    `CompileError` (with the compiler's trimmed stderr) when compilation fails.
    """
    return build(c_files, kind="shared", include_dirs=include_dirs, extra_flags=extra_flags,
                 cache_dir=cache_dir)
