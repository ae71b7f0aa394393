"""One law, three evaluators: the elementary functions a law needs, for numpy, CasADi and sympy.

A physical law is written once as a function of its arguments and `ops(*args)`; called with numpy
arrays it evaluates numerically (the Python plant, the spec checks), called with CasADi SX/MX it
builds the expression that is emitted as C (the controller, the compiled plant), and called with
sympy it is what `vdcgen check` proves. Only this module dispatches on the type.

Besides the elementary functions: `where(cond, a, b)`, `clip`, `logic_and`, `logic_or`, `asarray`,
and `stack(xs)`, which stacks along a new first axis (numpy) or into a column (CasADi, sympy).

`sp` is sympy imported on its first use (`from ..mathops import sp`): the modules that build sympy
expressions for `vdcgen check` import it so, and `vdcgen simulate`, which never builds one, does
not import sympy (≈ 0.45 s). `sympy_version()` is its version without importing it.
"""
from __future__ import annotations

import sys
from types import SimpleNamespace

import numpy as np


def _is_casadi(*args) -> bool:
    import casadi
    return any(isinstance(a, (casadi.SX, casadi.MX, casadi.DM)) for a in args)


class _LazySympy:
    """The sympy module, imported when an attribute is first read (and that attribute kept)."""

    def __getattr__(self, name):
        import sympy
        value = getattr(sympy, name)
        setattr(self, name, value)
        return value


sp = _LazySympy()


def sympy_version() -> str:
    """sympy.__version__, read from the installed distribution while sympy is not imported."""
    module = sys.modules.get("sympy")
    if module is not None:
        return module.__version__
    from importlib.metadata import version
    return version("sympy")


def is_sympy(*args) -> bool:
    """Whether any argument is a sympy object (none can be while sympy is not imported)."""
    sympy = sys.modules.get("sympy")
    return sympy is not None and any(isinstance(a, sympy.Basic) for a in args)


def _where(select):
    """where(cond, a, b): a Python or numpy-scalar condition chooses a branch before any evaluation;
    otherwise `select` (np.where, ca.if_else, a Piecewise) chooses per entry."""
    def where(cond, a, b):
        if isinstance(cond, (bool, np.bool_)):
            return a if bool(cond) else b
        return select(cond, a, b)
    return where


def _casadi_ops():
    import casadi as ca

    return SimpleNamespace(
        name="casadi", sqrt=ca.sqrt, sin=ca.sin, cos=ca.cos, tanh=ca.tanh, exp=ca.exp, acos=ca.acos,
        fabs=ca.fabs, sign=ca.sign, fmin=ca.fmin, fmax=ca.fmax, where=_where(ca.if_else),
        clip=lambda x, lo, hi: ca.fmin(ca.fmax(x, lo), hi), asarray=lambda x: x,
        logic_and=ca.logic_and, logic_or=ca.logic_or, stack=lambda xs: ca.vertcat(*xs))


def _sympy_ops():
    import sympy as sp

    return SimpleNamespace(
        name="sympy", sqrt=sp.sqrt, sin=sp.sin, cos=sp.cos, tanh=sp.tanh, exp=sp.exp, acos=sp.acos,
        fabs=sp.Abs, sign=sp.sign, fmin=sp.Min, fmax=sp.Max, where=_where(lambda c, a, b: sp.Piecewise((a, c), (b, True))),
        clip=lambda x, lo, hi: sp.Min(sp.Max(x, lo), hi), asarray=lambda x: x,
        logic_and=sp.And, logic_or=sp.Or, stack=lambda xs: sp.Matrix(xs))


def _numpy_ops():
    return SimpleNamespace(
        name="numpy", sqrt=np.sqrt, sin=np.sin, cos=np.cos, tanh=np.tanh, exp=np.exp, acos=np.arccos,
        fabs=np.abs, sign=np.sign, fmin=np.minimum, fmax=np.maximum, where=_where(np.where), clip=np.clip,
        asarray=lambda x: np.asarray(x, dtype=float), logic_and=np.logical_and, logic_or=np.logical_or,
        stack=np.stack)


_NUMPY, _CASADI, _SYMPY = _numpy_ops(), None, None


_PLAIN = (float, int, np.ndarray, np.generic)   # never CasADi or sympy: the numpy fast path


def ops(*args) -> SimpleNamespace:
    """The namespace for these arguments: CasADi if any is CasADi, sympy if any is sympy, else numpy."""
    global _CASADI, _SYMPY
    if all(isinstance(a, _PLAIN) for a in args):
        return _NUMPY
    if _is_casadi(*args):
        _CASADI = _CASADI or _casadi_ops()
        return _CASADI
    if is_sympy(*args):
        _SYMPY = _SYMPY or _sympy_ops()
        return _SYMPY
    return _NUMPY
