"""Virtual stability across the simple oriented graph (Section V, Definitions 2, 3 and 6).

Each VCP is a directed edge: the driving VCP of one subsystem and the driven VCP of the next.
Summing (Σ driven p − Σ driving p) of Definition 6 over the subsystems, every VPF between two
subsystems appears once with each sign and cancels; only the VPFs at the terminal nodes remain:
the base and the contact with the environment (p_G): the telescoping sum (E-9). A graph without an environment node (a spec
without contact: free motion, e.g. an unedited import-urdf skeleton) leaves the base term only.

`graph` is duck-typed: `.subsystems` with `.name`, `.driven`, `.driving` (lists of VCP names) and
optionally `.kind`; `.vcps` with `.name`, `.driving_subsystem`, `.driven_subsystem`
(vdcgen.model.Graph is one). A node is terminal when its kind (or, without one, its name) is
"base" or "environment", and so is any node a VCP points to that is not among the subsystems.
"""
from __future__ import annotations

import sympy as sp

from vdcgen.spec import BASE

from .report import CheckItem

TERMINALS = (BASE, "environment")


def vpf_symbol(vcp_name: str) -> sp.Symbol:
    return sp.Symbol(f"p_{vcp_name}", real=True)


def _is_terminal(node) -> bool:
    return getattr(node, "kind", node.name) in TERMINALS


def _directed_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """A directed loop among subsystems (Definition 3 forbids one), or None."""
    state: dict[str, int] = {}
    path: list[str] = []

    def visit(u):
        state[u] = 1
        path.append(u)
        for v in sorted(edges.get(u, ())):
            if state.get(v) == 1:
                return path[path.index(v):] + [v]
            if v not in state and (c := visit(v)):
                return c
        state[u] = 2
        path.pop()
        return None

    for u in sorted(edges):
        if u not in state and (c := visit(u)):
            return c
    return None


def virtual_stability_item(graph) -> CheckItem:
    subsystems, vcps = list(graph.subsystems), list(graph.vcps)
    nodes = {s.name: s for s in subsystems}
    terminal = {s.name for s in subsystems if _is_terminal(s)}
    terminal |= {end for v in vcps for end in (v.driving_subsystem, v.driven_subsystem) if end not in nodes}
    vcp_names = [v.name for v in vcps]
    problems = [f"VCP '{n}' is declared more than once" for n in sorted(set(vcp_names))
                if vcp_names.count(n) > 1]
    for v in vcps:
        if v.driving_subsystem == v.driven_subsystem:
            problems.append(f"VCP '{v.name}' drives its own subsystem '{v.driven_subsystem}'")
        for end, role in ((v.driving_subsystem, "driving"), (v.driven_subsystem, "driven")):
            if end in nodes and v.name not in getattr(nodes[end], role):
                problems.append(f"subsystem '{end}' does not list VCP '{v.name}' as {role}")
    for s in subsystems:
        for role, attr in (("driven", "driven_subsystem"), ("driving", "driving_subsystem")):
            for name in getattr(s, role):
                v = next((v for v in vcps if v.name == name), None)
                if v is None:
                    problems.append(f"subsystem '{s.name}' lists unknown {role} VCP '{name}'")
                elif getattr(v, attr) != s.name:
                    problems.append(f"subsystem '{s.name}' lists VCP '{name}' as {role}, "
                                    f"but its {attr} is '{getattr(v, attr)}'")
    edges: dict[str, set[str]] = {}
    for v in vcps:
        edges.setdefault(v.driving_subsystem, set()).add(v.driven_subsystem)
    cycle = _directed_cycle(edges)
    if cycle:
        problems.append("the graph has a loop " + " → ".join(cycle) + " (Definition 3: none allowed)")

    # Σ over subsystems of Definition 6's (p_driven − p_driving)
    per_subsystem, total = {}, sp.Integer(0)
    for s in subsystems:
        flow = sum((vpf_symbol(n) for n in s.driven), sp.Integer(0)) - \
            sum((vpf_symbol(n) for n in s.driving), sp.Integer(0))
        per_subsystem[s.name] = {"driven": list(s.driven), "driving": list(s.driving),
                                 "terminal": s.name in terminal, "p_in_minus_p_out": str(flow)}
        if s.name not in terminal:
            total += flow
    total = sp.expand(total)
    inflow = [v.name for v in vcps if v.driving_subsystem in terminal and v.driven_subsystem not in terminal]
    outflow = [v.name for v in vcps if v.driven_subsystem in terminal and v.driving_subsystem not in terminal]
    internal = [v.name for v in vcps if v.driving_subsystem not in terminal and v.driven_subsystem not in terminal]
    boundary = sum((vpf_symbol(n) for n in inflow), sp.Integer(0)) - sum((vpf_symbol(n) for n in outflow), sp.Integer(0))
    cancels = sp.expand(total - boundary) == 0
    left = sorted(str(s) for s in total.free_symbols)
    internal_left = [n for n in internal if vpf_symbol(n) in total.free_symbols]
    has_environment = any(getattr(s, "kind", s.name) == "environment" for s in subsystems) or \
        any("environment" in (v.driving_subsystem, v.driven_subsystem) for v in vcps)
    if has_environment and not outflow:
        problems.append("no VCP leads to a terminal node (the contact with the environment)")
    if internal_left:
        problems.append("internal VPFs left: " + ", ".join(f"p_{n}" for n in internal_left))
    holds = not problems and cancels
    lines = [f"  {name}: {d['p_in_minus_p_out']}" + ("   (terminal node, not summed)" if d["terminal"] else "")
             for name, d in per_subsystem.items()]
    derived = ("Σ over subsystems of (Σ driven p − Σ driving p), Definition 6:\n" + "\n".join(lines)
               + f"\n  sum = {total}\n  internal VPFs cancelled: "
               + (", ".join(f"p_{n}" for n in internal) or "none")
               + f"\n  left: {boundary} (base and contact terms only: {cancels and not internal_left})")
    value = (f"Σ = {total}: only the terminal VPFs remain" if holds else
             f"Σ = {total}; problems: " + "; ".join(problems or ["the sum is not the boundary terms"]))
    return CheckItem(
        "virtual_stability",
        "Virtual stability across the simple oriented graph: summed over all subsystems, the internal "
        "VPFs cancel at every VCP, leaving only the base and the contact (environment) terms",
        derived, value, bool(holds),
        {"subsystems": per_subsystem, "terminal_nodes": sorted(terminal), "internal_vcps": internal,
         "boundary_in": inflow, "boundary_out": outflow, "sum": str(total), "symbols_left": left,
         "problems": problems})
