"""The sampled-data closed loop, linearised (beyond the paper, whose theorems are about the
continuous-time law): stable at the free-space hold and at the steady pressing equilibrium (E-32).

The loop is the plant over one Ts with the command held, the computation delay and the emitted
step (vdcgen.analysis, docs/zwidth.md). It is stable when every mode outside the quasi-static
cluster of the chamber pressure levels lies strictly inside the unit circle. A failure names the
mode: its frequency, damping, |z| and the state it lives in most.

The pressing equilibrium is along the contact plane's normal, whatever the task axes and the
plane's orientation (E-27) (vdcgen.analysis.case). What cannot be evaluated is "not checked",
which fails the item: no stand-in case for the spec, or a scenario with a plane its path never
presses into. A scenario without a plane (free space) has no pressing equilibrium to check; the
item then says it covers the free-space hold only.

Nonlinear evidence (vdcgen.analysis.evidence, docs/check.md): the scenario's run through simulate's
oscillation detector, and the describing function of the friction and its compensation (E-55) at
the evaluated points; either showing a sustained oscillation fails the item, and the headline
names its frequency and actuators.
"""
from __future__ import annotations

from .report import CheckItem, not_checked

NAME = "closed_loop"
STATEMENT = ("The sampled closed loop (the plant over Ts with the command held, the scenario's computation delay, "
             "the emitted step) is linearised exactly at the free-space hold and at the steady pressing "
             "equilibrium; every mode outside the quasi-static cluster lies inside the unit circle (docs/zwidth.md); "
             "the scenario's run and the describing function of the friction and its compensation (E-55) show no "
             "sustained oscillation (docs/check.md).")


def _verdict(where: str, point) -> str:
    if not point.sides:
        return f"{where}: no equilibrium ({point.error})"
    m = point.worse.spectrum.worst
    head = "stable" if point.stable else "UNSTABLE"
    return (f"{where}: {head}, ρ = {point.spectral_radius:.4f}; worst mode {m.hz:.1f} Hz, ζ = {m.damping:.3f}, "
            f"|z| = {m.magnitude:.4f} ({m.state})")


def _details(point) -> dict:
    if not point.sides:
        return {"stable": False, "error": point.error}
    m = point.worse.spectrum.worst
    return {"stable": point.stable, "spectral_radius": point.spectral_radius, "worst_mode_hz": m.hz,
            "worst_mode_damping": m.damping, "worst_mode_magnitude": m.magnitude, "worst_mode_state": m.state,
            "side_dependent": point.side_dependent,
            "quasi_static_modes": [{"z": q.z.real, "state": q.state} for q in point.worse.spectrum.quasi_static]}


def _nonlinear_evidence(spec_path, case, analysis, points) -> dict:
    """The run and the describing function (vdcgen.analysis.evidence): their verdicts, the failures'
    headlines and the details."""
    from ..analysis.evidence import predictions, run_headline, run_scenario
    run = run_scenario(spec_path, case.scenario)
    df = predictions(analysis, points)
    failing = [h for h in [run_headline(run)] if h] + [p.headline() for p in df if p.oscillates]
    verdicts = [run_headline(run) or (f"closed-loop run ({run['simulated_s']:.1f} s): no sustained oscillation, "
                                      f"valve HF rms {run['valve_hf_rms'] or 0:.3f}")]
    verdicts += [p.headline() if p.oscillates else f"describing function (E-55), {p.where}: "
                 + ("self-excited below the detector's threshold" if p.self_excited else
                    f"no self-excited cycle (|z| = {p.small_radius:.4f} at small amplitude)") for p in df]
    return {"failing": failing, "verdicts": verdicts,
            "details": {"run": run, "describing_function": [p.to_json() for p in df]}}


def closed_loop_item(spec_path, scenario=None, remedies: bool = True) -> CheckItem:
    """The item for `spec_path` with `scenario` (a name, path or Scenario; None: the spec's
    default pressing case, vdcgen.analysis.case.default_scenario). A failing item says which spec
    keys move its weakest mode and suggests a value (vdcgen.check.remedy), unless `remedies` is False."""
    from ..analysis import LoopAnalysis, load_case
    case = load_case(spec_path, scenario)
    analysis = LoopAnalysis(case)
    points = {"free space": analysis.free_space()}
    where = f"in contact at k = {case.k:.3g} N/m"
    if case.hold is not None:
        points[where] = analysis.contact(case.k, impedance=False)
    failing = [f"{w}: {p.worse.spectrum.worst.hz:.1f} Hz mode, |z| = {p.spectral_radius:.4f}" if p.sides
               else f"{w}: no equilibrium ({p.error})" for w, p in points.items() if not p.stable]
    evidence = _nonlinear_evidence(spec_path, case, analysis, points)
    failing += evidence["failing"]
    d = case.scenario.delay
    c = case.compliant
    details = {"scenario": case.name, "k_N_per_m": case.k, "delay_samples": d,
               **({"compliant_axis": c.to_json()} if c is not None and case.plane is not None else {}),
               **{w: _details(p) for w, p in points.items()}, "nonlinear_evidence": evidence["details"]}
    statement = (f"The sampled closed loop of {case.name} (the plant over Ts = {case.controller_spec.sample_time:g} s "
                 f"with the command held, {d} sample{'s' if d != 1 else ''} of computation delay, the emitted "
                 "step) is linearised exactly at the free-space hold and at the steady pressing equilibrium"
                 + (f", pressing along {c.describe()}" if c is not None and case.plane is not None else "")
                 + "; every mode outside the quasi-static cluster lies inside the unit circle. Coulomb friction "
                 "and the adaptation are left out of the linear model (docs/zwidth.md); nonlinear evidence: the "
                 "scenario run as simulate runs it, through its oscillation detector, and a describing-function "
                 "harmonic balance of the friction and its compensation (E-55) find no sustained oscillation.")
    if case.controller_spec.contact.force == "estimated_friction":
        statement += (" The valve dither of estimated_friction (E-63) is off in the linear model (its phase held "
                      "at 0: a periodic excitation has no equilibrium), so the linear model runs the estimate's (E-31) branch "
                      "and not the creep branch's period mean, about N/2 samples of delay more; the nonlinear run has "
                      "both.")
    value = "; ".join([_verdict(w, p) for w, p in points.items()] + evidence["verdicts"])
    if case.plane is None:
        statement += " The scenario has no contact plane: the free-space hold only."
    elif case.hold is None:
        why = f"{where}: {case.why_no_hold()}"
        item = not_checked(NAME, statement, why, details)
        item.value_at_spec = f"{value}; not checked: {why}"
        if failing:
            item.headline = "; ".join(failing) + f"; not checked: {why}"
        return item
    if failing and remedies:
        from .remedy import remedy
        details["remedy"] = remedy(spec_path, case)
        failing.append(details["remedy"]["headline"])
    return CheckItem(
        name=NAME, statement=statement,
        derived="X_k+1 = Φ(X_k), X = [plant, controller state without θ̂, delayed commands]; A = ∂Φ/∂X at Φ(X) = X; "
                "stable ⇔ ρ(A) < 1 over the modes with |ln z| / Ts ≥ 0.05 rad/s, on both sides of the valve",
        value_at_spec=value, holds=not failing, details=details, headline="; ".join(failing) or None)
