"""Symbolic VDC: spatial algebra, rigid bodies, recursions (CasADi SX), exact proofs (sympy)."""
