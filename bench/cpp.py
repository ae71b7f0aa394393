"""The C++ side of the side-by-side benchmark: Pinocchio's headers from the `pin` wheel, Eigen from
`cmeel-eigen` (a bench-only dependency: `pip install -e ".[bench]"`), the flags, and the builds.

The wheel installs Pinocchio's headers and `libpinocchio_default.so` under
`site-packages/cmeel.prefix/`; `cmeel-eigen` adds Eigen 3.4 at `cmeel.prefix/include/eigen3`.
The defines are those of the wheel's CMake files (lib/cmake/pinocchio). bench/side_by_side.cpp,
which instantiates Pinocchio's algorithms, is the same for every model: it is compiled once per
compiler, flags and Pinocchio version and cached (it takes one to two minutes). Each model then
costs one C compile of its generated code, a small glue file and a link.
"""
from __future__ import annotations

import hashlib
import os
import shlex
import shutil
import subprocess
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "side_by_side.cpp"
HEADER = HERE / "side_by_side.h"

OPT = ("-O2",)                                   # both sides
C_FLAGS = (*OPT, "-std=c99")                     # the generated C: vdcgen.harness's flags
DEFINES = ("-DNDEBUG", "-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
           "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12")
CXX_FLAGS = (*OPT, "-std=c++17", *DEFINES)       # Pinocchio's templates, instantiated in side_by_side.cpp
INSTALL_HINT = 'pip install cmeel-eigen  (or pip install -e ".[bench]"; make bench does it)'


class MissingDependency(RuntimeError):
    """Pinocchio's headers, Eigen or a compiler is missing."""


class EigenMissing(MissingDependency):
    """cmeel-eigen, a bench-only dependency, is not installed."""


@dataclass(frozen=True)
class Toolchain:
    prefix: Path           # site-packages/cmeel.prefix
    cc: tuple[str, ...]
    cxx: tuple[str, ...]

    @property
    def include_dirs(self) -> tuple[Path, ...]:
        return self.prefix / "include", self.prefix / "include" / "eigen3"

    @property
    def lib_dir(self) -> Path:
        return self.prefix / "lib"

    def cxx_command(self) -> list[str]:
        return [*self.cxx, *CXX_FLAGS, *(f"-I{d}" for d in self.include_dirs), f"-I{HERE}"]

    def link_flags(self) -> list[str]:
        return [f"-L{self.lib_dir}", "-lpinocchio_default", f"-Wl,-rpath,{self.lib_dir}", "-lm"]

    def flags_record(self) -> dict:
        """The flags as results.json records them."""
        return {"c": " ".join([*self.cc, *C_FLAGS]), "cxx": " ".join([*self.cxx, *CXX_FLAGS]),
                "include": [str(d) for d in self.include_dirs], "link": " ".join(self.link_flags())}


def cmeel_prefix() -> Path:
    """site-packages/cmeel.prefix of the `pin` wheel (where `pinocchio` is installed)."""
    import pinocchio
    return Path(pinocchio.__file__).resolve().parents[4]


def _command(env: str, default: str) -> tuple[str, ...]:
    v = os.environ.get(env, "").strip()
    return tuple(shlex.split(v)) if v else (default,)


def toolchain() -> Toolchain:
    """The toolchain, or MissingDependency saying what to install."""
    prefix = cmeel_prefix()
    if not (prefix / "include" / "pinocchio" / "multibody.hpp").is_file():
        raise MissingDependency(f"Pinocchio's headers are not in {prefix}/include (the `pin` wheel ships them)")
    if not (prefix / "include" / "eigen3" / "Eigen" / "Core").is_file():
        raise EigenMissing(f"Eigen is not in {prefix}/include/eigen3: {INSTALL_HINT}")
    if not (prefix / "lib" / "libpinocchio_default.so").is_file():
        raise MissingDependency(f"libpinocchio_default.so is not in {prefix}/lib")
    tc = Toolchain(prefix, _command("CC", "cc"), _command("CXX", "c++"))
    for c in (tc.cc[0], tc.cxx[0]):
        if shutil.which(c) is None:
            raise MissingDependency(f"compiler {c!r} not found on PATH")
    return tc


def _version(cmd) -> str:
    return subprocess.run([*cmd, "--version"], capture_output=True, text=True).stdout.splitlines()[0]


def versions(tc: Toolchain) -> dict:
    from importlib.metadata import PackageNotFoundError, version

    def v(name):
        try:
            return version(name)
        except PackageNotFoundError:
            return None
    return {"cc": _version(tc.cc), "cxx": _version(tc.cxx), "pin": v("pin"), "cmeel-eigen": v("cmeel-eigen")}


def _run(cmd, what: str, timeout: float | None = None) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0:
        raise RuntimeError(f"{what} failed (exit {proc.returncode}): {shlex.join(map(str, cmd))}\n"
                           f"{(proc.stderr or proc.stdout)[-3000:]}")
    return time.perf_counter() - t0


def cache_dir() -> Path:
    from vdcgen.harness import default_cache_dir
    d = default_cache_dir() / "side-by-side"
    d.mkdir(parents=True, exist_ok=True)
    return d


def pinocchio_object(tc: Toolchain, progress=print) -> tuple[Path, float]:
    """side_by_side.cpp compiled (cached by source, header, flags, compiler and pin version):
    (object, seconds spent compiling now; 0 when cached)."""
    h = hashlib.sha256()
    for part in (SOURCE.read_bytes(), HEADER.read_bytes(), "\0".join(tc.cxx_command()).encode(),
                 _version(tc.cxx).encode(), str(versions(tc)["pin"]).encode(),
                 str(versions(tc)["cmeel-eigen"]).encode()):
        h.update(part + b"\0")
    obj = cache_dir() / f"side_by_side-{h.hexdigest()[:20]}.o"
    if obj.is_file():
        return obj, 0.0
    progress("  compiling bench/side_by_side.cpp against Pinocchio (once per flags; 1-2 min) ...")
    tmp = obj.with_name(f".tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}.o")
    try:
        s = _run([*tc.cxx_command(), "-c", str(SOURCE), "-o", str(tmp)], "compiling side_by_side.cpp")
        os.replace(tmp, obj)
    finally:
        tmp.unlink(missing_ok=True)
    return obj, s


def compile_c(tc: Toolchain, c_file: Path, obj: Path, include_dirs=(), timeout: float | None = None) -> float:
    """`cc -O2 -std=c99 -c`: seconds."""
    return _run([*tc.cc, *C_FLAGS, *(f"-I{d}" for d in include_dirs), "-c", str(c_file), "-o", str(obj)],
                f"compiling {c_file.name}", timeout)


def link(tc: Toolchain, objects, exe: Path) -> float:
    return _run([*tc.cxx, *OPT, *map(str, objects), "-o", str(exe), *tc.link_flags()], "linking the benchmark")
