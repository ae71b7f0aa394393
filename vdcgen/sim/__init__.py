"""Closed-loop simulation: the generated C controller against the hydraulic plant.

    from vdcgen.sim import simulate, run_demo
    summary = simulate("specs/hydraulic_2dof.yaml", "collision-1s", "out/collision-1s")
    readme = run_demo("report")

See docs/simulation.md.
"""
from .api import run_demo, simulate
from .scenario import Scenario, list_scenarios, load_scenario, parse_scenario

__all__ = ["simulate", "run_demo", "Scenario", "list_scenarios", "load_scenario", "parse_scenario"]
