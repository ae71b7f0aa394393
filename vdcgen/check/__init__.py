"""Symbolic stability checks of the paper's impedance layer (Theorem 1, Lemmas 5–6, Theorem 2),
VPF cancellation over the graph, the projection property (P-4) and a passivity test beyond it."""
from .report import CheckItem, CheckReport
from .runner import cli_check, run_checks

__all__ = ["CheckItem", "CheckReport", "cli_check", "run_checks"]
