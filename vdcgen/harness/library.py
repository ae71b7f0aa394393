"""A shared library of CasADi-generated functions: dlopen, its symbols, the functions it exports.

`Harness` is the compile-and-load entry: `Harness.from_sources(files)["f"]` is a `CFunction`
(vdcgen.harness.cfunction) owned by the library.
"""
from __future__ import annotations

import ctypes
import functools
import re
import shutil
import subprocess
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import numpy as np

from .build import compile_library
from .errors import HarnessError

if TYPE_CHECKING:
    from .cfunction import CFunction

_N_IN_RE = re.compile(r"\b([A-Za-z_]\w*)_n_in\s*\(\s*(?:void)?\s*\)\s*\{")
_INT_SIZE_RE = re.compile(r"\b([A-Za-z_]\w*_casadi_int_size)\s*\(")
REQUIRED = ("", "_work", "_n_in", "_n_out", "_sparsity_in", "_sparsity_out")


class Library:
    """A loaded shared library of CasADi-generated functions."""

    def __init__(self, path: Path | str, *, sources: Sequence[Path | str] | None = None):
        self.path = Path(path)
        try:
            self.cdll = ctypes.CDLL(str(self.path))
        except OSError as exc:
            raise HarnessError(f"cannot load shared library {self.path}: {exc}") from exc
        self.sources = tuple(Path(s) for s in sources) if sources else ()
        self._functions: dict[str, CFunction] = {}
        self._names: list[str] | None = None
        self.int_size, self.real_size = self._detect_sizes()
        self.real_dtype = {8: np.float64, 4: np.float32}[self.real_size]
        self.c_int_t = {8: ctypes.c_longlong, 4: ctypes.c_int}.get(self.int_size)
        if self.c_int_t is None:
            raise HarnessError(f"{self.path.name}: unsupported casadi_int size {self.int_size}")

    # ---- symbols -------------------------------------------------------------------------
    def has_symbol(self, sym: str) -> bool:
        try:
            getattr(self.cdll, sym)
            return True
        except AttributeError:
            return False

    def symbol(self, sym: str):
        return getattr(self.cdll, sym)

    @functools.cached_property
    def _exported(self) -> list[str] | None:
        """Dynamic symbols defined by the library (via `nm -D`), or None if unavailable."""
        nm = shutil.which("nm")
        if nm is None:
            return None
        args = [nm, "-g", "-U", str(self.path)] if _is_macho(self.path) else \
               [nm, "-D", "--defined-only", str(self.path)]
        try:
            out = subprocess.run(args, capture_output=True, text=True, timeout=60)
        except (OSError, subprocess.SubprocessError):
            return None
        if out.returncode != 0:
            return None
        syms = []
        for line in out.stdout.splitlines():
            parts = line.split()
            if len(parts) >= 2:
                s = parts[-1]
                syms.append(s[1:] if _is_macho(self.path) and s.startswith("_") else s)
        return syms

    def _candidates(self) -> list[str] | None:
        if self.sources:
            text = "\n".join(Path(s).read_text(errors="replace") for s in self.sources)
            return sorted(set(_N_IN_RE.findall(text))) + \
                [m for m in set(_INT_SIZE_RE.findall(text))]
        syms = self._exported
        if syms is None:
            return None
        return [s[: -len("_n_in")] for s in syms if s.endswith("_n_in")] + \
               [s for s in syms if s.endswith("_casadi_int_size")]

    def _detect_sizes(self) -> tuple[int, int]:
        """(sizeof casadi_int, sizeof casadi_real): double or float (a float build, vdcgen compile
        --real float); anything else is refused."""
        cands = self._candidates() or []
        for sym in cands:
            if sym.endswith("_casadi_int_size") and self.has_symbol(sym):
                fn = self.symbol(sym)
                fn.restype, fn.argtypes = ctypes.c_int, []
                size = int(fn())
                real_sym = sym[: -len("_int_size")] + "_real_size"
                real = 8
                if self.has_symbol(real_sym):
                    rf = self.symbol(real_sym)
                    rf.restype, rf.argtypes = ctypes.c_int, []
                    real = int(rf())
                    if real not in (4, 8):
                        raise HarnessError(f"{self.path.name}: casadi_real of {real} bytes; only double "
                                           f"and float are supported")
                return size, real
        return 8, 8    # CasADi's defaults: long long int, double

    def names(self) -> list[str]:
        """Names of the CasADi functions the library exports (from the sources it was built
        from, else from `nm`). Raises HarnessError if they cannot be discovered."""
        if self._names is None:
            cands = self._candidates()
            if cands is None:
                raise HarnessError(f"{self.path.name}: cannot list functions (no sources known "
                                   "and `nm` unavailable); ask for functions by name")
            self._names = sorted({c for c in cands if not c.endswith("_casadi_int_size")
                                  and all(self.has_symbol(c + s) for s in REQUIRED)})
        return list(self._names)

    def __contains__(self, name: str) -> bool:
        return all(self.has_symbol(name + s) for s in REQUIRED)

    def function(self, name: str) -> "CFunction":
        """The (cached, shared) CFunction for `name`. For an independent instance with its
        own buffers (e.g. one per thread) construct `CFunction(library, name)`."""
        from .cfunction import CFunction      # the callable needs the library first
        f = self._functions.get(name)
        if f is None or f.closed:
            f = self._functions[name] = CFunction(self, name)
        return f

    def __repr__(self) -> str:
        return f"Library({str(self.path)!r})"


def _is_macho(path: Path) -> bool:
    return path.suffix == ".dylib"


def load_library(path: Path | str, *, sources: Sequence[Path | str] | None = None) -> Library:
    """Load a shared library of CasADi-generated code. `sources` (optional) lets `names()`
    work without `nm`."""
    return Library(path, sources=sources)


class Harness:
    """Compiled-and-loaded generated code: `Harness.from_sources(files)["f"](x, ...)`."""

    def __init__(self, library: Library):
        self.library = library

    @classmethod
    def from_sources(cls, c_files: Sequence[Path | str], **compile_kwargs) -> "Harness":
        """Compile (cached, see `compile_library`) and load; kwargs go to `compile_library`."""
        path = compile_library(c_files, **compile_kwargs)
        return cls(load_library(path, sources=c_files))

    @classmethod
    def from_library(cls, path: Path | str) -> "Harness":
        return cls(load_library(path))

    @property
    def path(self) -> Path:
        return self.library.path

    def __getitem__(self, name: str) -> CFunction:
        if name not in self.library:
            raise KeyError(name)
        return self.library.function(name)

    def __contains__(self, name: str) -> bool:
        return name in self.library

    def names(self) -> list[str]:
        return self.library.names()

    def __repr__(self) -> str:
        return f"Harness({str(self.library.path)!r})"
