"""The Z-width map as JSON (strict: no NaN) and as a short text table (docs/zwidth.md, Output)."""
from __future__ import annotations

import numpy as np

from ..sim.summary import json_text
from .modes import QUASI_STATIC_RATE, Mode
from .point import STABLE, UNSOLVED, UNSTABLE, PointResult

VERDICTS = (STABLE, UNSTABLE, UNSOLVED)
from .zwidth import ZWidthMap


def _mode(prefix: str, m: Mode | None) -> dict:
    if m is None:
        return {f"{prefix}_hz": None, f"{prefix}_damping": None, f"{prefix}_magnitude": None, f"{prefix}_state": None}
    return {f"{prefix}_hz": m.hz, f"{prefix}_damping": m.damping, f"{prefix}_magnitude": m.magnitude,
            f"{prefix}_state": m.state}


def least_damped(point: PointResult) -> Mode | None:
    """The oscillatory mode (f > 0) of the worse side with the smallest damping ratio."""
    modes = [m for m in point.worse.spectrum.modes if m.hz > 0] if point.sides else []
    return min(modes, key=lambda m: m.damping, default=None)


def point_json(point: PointResult) -> dict:
    out = {"k_N_per_m": point.k, "verdict": point.verdict, "stable": point.stable if point.solved else None,
           "spectral_radius": point.spectral_radius, "continued_from_k_N_per_m": point.continued_from}
    w = point.worse
    out.update(_mode("worst_mode", w.spectrum.worst if w else None))
    out.update(_mode("least_damped_mode", least_damped(point)))
    if w is None:
        return {**out, "error": point.error}
    eq = w.equilibrium
    out.update({
        "side_dependent": point.side_dependent,
        "sides": [{"side": r.side, "spectral_radius": r.spectrum.spectral_radius, "stable": r.spectrum.stable}
                  for r in point.sides],
        "quasi_static_modes": [{"z": m.z.real, "time_constant_s": 1.0 / m.rate if m.rate > 0 else None,
                                "growing": m.magnitude > 1.0, "state": m.state} for m in w.spectrum.quasi_static],
        "equilibrium": {"chi_m": eq.chi, "Gf_N": -eq.F_env, "newton_iterations": eq.iterations,
                        "scaled_residual": eq.residual}})
    if point.impedance is not None:
        out["rendered_stiffness_N_per_m"] = point.impedance.stiffness
        out["rendered_damping_N_s_per_m"] = point.impedance.damping
    return out


def map_json(m: ZWidthMap) -> dict:
    c, spec = m.case, m.case.controller_spec
    out = {"spec": str(c.spec_path), "scenario": c.name, "scenario_file": c.scenario.file,
           "scenario_k_N_per_m": c.k, "delay_samples": c.scenario.delay, "Ts_s": spec.sample_time,
           "compliant_axis": c.compliant.to_json(),
           "controller": {"force": spec.contact.force, "force_filter_hz": spec.contact.force_filter.cutoff if spec.contact.force_filter else None,
                          "force_filter_type": spec.contact.force_filter.type if spec.contact.force_filter else None,
                          "D_d": spec.impedance.D_d, "K_d": spec.impedance.K_d},
           "model": {"coulomb_friction": "off (plant, contact and compensation; docs/zwidth.md)",
                     "adaptation": "frozen at the initial θ̂", "sensors": "ideal",
                     "quasi_static_rate_rad_per_s": QUASI_STATIC_RATE},
           "free_space": point_json(m.free_space),
           "points": [point_json(p) for p in m.points],
           "headline": m.boundary.headline(), "stability_verdict": not m.boundary.mostly_unsolved,
           "k_max_stable_N_per_m": m.boundary.k_max_stable,
           "k_first_unstable_N_per_m": m.boundary.k_first_unstable,
           "stable_bands_N_per_m": m.boundary.bands, "unsolved_k_N_per_m": m.boundary.unsolved,
           "verdict_counts": {v: sum(p.verdict == v for p in m.points) for v in VERDICTS},
           "bisection_note": m.boundary.note}
    if m.plane is not None:
        p = m.plane
        out["plane"] = {"k_N_per_m": p.k, **p.axis.to_json(), "D_d_N_s_per_m": p.D, "K_d_N_per_m": p.K,
                        "spectral_radius": p.spectral_radius, "verdict": p.verdict.tolist(),
                        "stable": np.where(p.verdict == UNSOLVED, None, p.stable).tolist(),
                        "errors": [{"K_d_N_per_m": p.K[i], "D_d_N_s_per_m": p.D[j], "error": e}
                                   for (i, j), e in sorted(p.errors.items())],
                        "spec_point": {"D_d_N_s_per_m": p.spec_point[0], "K_d_N_per_m": p.spec_point[1]},
                        "rows": f"K_d,{p.axis.name}", "columns": f"D_d,{p.axis.name}", "null": "no equilibrium"}
    out["elapsed_s"] = m.elapsed_s
    return out


def map_text(m: ZWidthMap) -> str:
    def row(label, p):
        if not p.sides:
            return f"| {label} | no equilibrium | — | — | {p.error} |"
        label += f" (continued from {p.continued_from:.3g})" if p.continued_from is not None else ""
        w, ld = p.worse.spectrum.worst, least_damped(p)
        osc = f"{ld.hz:.1f} Hz, ζ = {ld.damping:.3f}" if ld else "—"
        return (f"| {label} | {'stable' if p.stable else '**unstable**'} | {p.spectral_radius:.5f} | "
                f"{w.hz:.1f} Hz, ζ = {w.damping:.3f} ({w.state}) | {osc} |")
    lines = [f"Z-width map of {m.case.spec_path} with {m.case.name} ({m.elapsed_s:.1f} s), pressing along "
             f"{m.case.compliant.describe()}", "",
             "| k [N/m] | loop | ρ | worst mode | least-damped oscillation |", "|---|---|---|---|---|",
             row("free space", m.free_space)] + [row(f"{p.k:.3g}", p) for p in m.points]
    lines += ["", f"k_max_stable: {m.boundary.headline()}"]
    if m.plane is not None:
        v, a = m.plane.verdict, m.plane.axis
        lines.append(f"plane at k = {m.plane.k:.3g} N/m: {int(np.sum(v == STABLE))}/{v.size} (D_d,{a.name}, K_d,{a.name}) "
                     f"stable, {int(np.sum(v == UNSTABLE))} unstable, {int(np.sum(v == UNSOLVED))} no equilibrium "
                     f"(the compliant axis: {a.describe()})")
    return "\n".join(lines) + "\n"


def map_json_text(m: ZWidthMap) -> str:
    return json_text(map_json(m))
