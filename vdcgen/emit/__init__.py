"""Emitters: the symbolic definitions (function_set) are kept apart from the backends
(CasADi serialization, C source), in the manner of SymForce."""
from .function_set import EmittedFunction, function_set
from .writer import compile_spec

__all__ = ["EmittedFunction", "function_set", "compile_spec"]
