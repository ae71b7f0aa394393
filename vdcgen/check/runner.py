"""run_checks: every item of the stability argument for one spec; cli_check: the CLI's entry."""
from __future__ import annotations

import json
import time

from .gains import gains_item, spec_gains
from .graph import virtual_stability_item
from .lemma5 import lemma_5_item
from .lemma6 import lemma_6_item
from .passivity import passivity_item
from .projection import projection_item
from .report import CheckItem, CheckReport, not_checked
from .theorem1 import target_impedance_item, theorem_1_item
from .theorem2 import theorem_2_item


def _timed(make, *args) -> CheckItem:
    t0 = time.perf_counter()
    item = make(*args)
    item.time_s = time.perf_counter() - t0
    return item


def run_checks(spec, graph=None) -> CheckReport:
    """Check the spec's contact/impedance layer (Theorem 1, Lemmas 5–6, Theorem 2, passivity; a
    spec without one: "not checked", a failure), the projection of the adaptation (P-4) and,
    given a graph, VPF cancellation across it (without one: a note)."""
    t0 = time.perf_counter()
    items, notes = [], []
    if spec.impedance is not None:
        g = spec_gains(spec)
        for make in (gains_item, theorem_1_item, target_impedance_item, lemma_5_item, lemma_6_item,
                     theorem_2_item, passivity_item):
            items.append(_timed(make, g))
        if any(a.startswith("r") for a in g.axes):
            from .orientation import orientation_item
            items.append(_timed(orientation_item, g))
    else:
        items.append(not_checked("impedance_layer", "Theorem 1, Lemmas 5–6, Theorem 2 and passivity of the "
                                 "contact and impedance layer, (P-30)–(P-37)", "the spec has no impedance section"))
    if graph is not None:
        items.append(_timed(virtual_stability_item, graph))
    else:
        notes.append("no subsystem graph given: VPF cancellation across the graph not checked")
    items.append(_timed(projection_item, spec))
    if spec.contact is not None and spec.contact.force_filter is not None:
        from .force_filter import force_filter_item
        items.append(_timed(force_filter_item, spec))
    from vdcgen.model.passive import passive_joints
    controlled = sum(j.type != "fixed" for j in spec.joints) - len(passive_joints(spec))
    if spec.contact is not None and controlled > len(spec.contact.axes):         # passive joints aside
        from vdcgen.model import Model
        from .redundancy import redundancy_item
        items.append(_timed(redundancy_item, spec, Model(spec)))
    return CheckReport(spec.name, spec.file, items, notes, time.perf_counter() - t0)


def model_graph(spec):
    """The spec's simple oriented graph (vdcgen.model)."""
    from vdcgen.model import Model
    return Model(spec).graph


def add_closed_loop(report: CheckReport, spec_path, spec, scenario=None, remedies: bool = True) -> None:
    """The required closed-loop item, with a scenario or at the spec's default pressing case.
    Where it cannot be evaluated (a spec the closed loop cannot run or the analysis does not model,
    no default case), the item is "not checked", with why, and fails; a scenario's own errors are
    the caller's (exit 2)."""
    from ..errors import SpecError
    from ..sim.preflight import check_simulable
    from .closed_loop import NAME, STATEMENT, closed_loop_item
    try:
        check_simulable(spec)
    except SpecError as err:
        report.items.append(not_checked(NAME, STATEMENT, err.problem))
        return
    from ..analysis.case import NoStandIn, NotAnalysable
    try:
        item = _timed(closed_loop_item, spec_path, scenario, remedies)
    except NotAnalysable as err:
        why = f"no default case: {err}" if isinstance(err, NoStandIn) else err.problem
        report.items.append(not_checked(NAME, STATEMENT, why))
        return
    except SpecError as err:
        if scenario is not None:
            raise
        report.items.append(not_checked(NAME, STATEMENT, f"no default case: {err}"))
        return
    report.items.append(item)
    report.run_time_s += item.time_s


def cli_check(spec_path: str, json_out: bool = False, report_path: str | None = None, scenario=None,
              remedies: bool = True) -> int:
    """Print the report (markdown, or JSON with json_out) and return 0 if every required
    condition holds, 1 otherwise (a required item not checked is not a pass). `scenario` (a name or path) gives the closed-loop item its plant
    and environment; remedies: a failing closed_loop item's sensitivities and suggestion (up to a
    minute, vdcgen.check.remedy). A SpecError from loading propagates to the caller."""
    from vdcgen.output_paths import atomic_write, check_file_path
    from vdcgen.spec import load_spec
    if report_path:
        check_file_path(report_path, "the report")    # before the checks, not after them
    spec = load_spec(spec_path)
    if scenario is not None:
        from vdcgen.sim.scenario import load_scenario
        scenario = load_scenario(scenario, spec_path)   # a bad scenario: exit 2 before the checks
    report = run_checks(spec, model_graph(spec))
    add_closed_loop(report, spec_path, spec, scenario, remedies)
    print(json.dumps(report.to_json(), indent=2, ensure_ascii=False) if json_out else report.to_markdown())
    if report_path:
        atomic_write(report_path, report.to_markdown(), "the report")
    return 0 if report.ok else 1
