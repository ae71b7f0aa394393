"""Closed-loop simulation: the generated C controller against the hydraulic plant.

    from vdcgen.sim import simulate, run_demo
    summary = simulate("specs/hydraulic_2dof.yaml", "collision-1s", "out/collision-1s")
    readme = run_demo("report")

See docs/simulation.md.
"""
from .scenario import Scenario, list_scenarios, load_scenario, parse_scenario


def __getattr__(name):
    """`simulate` and `run_demo` import the compiler and the plotting on first use, so that a bad
    scenario is reported before any of that is loaded."""
    if name in ("simulate", "run_demo"):
        from . import api
        return getattr(api, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = ["simulate", "run_demo", "Scenario", "list_scenarios", "load_scenario", "parse_scenario"]
