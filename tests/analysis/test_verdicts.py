"""`zwidth`'s three verdicts (stable, unstable, no equilibrium), the bands, the continuation in k,
and the loops it reuses: the stiffness and the plane's gains bound into one build (vdcgen.analysis)."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from vdcgen.analysis import continuation, equilibrium
from vdcgen.analysis.case import load_case, with_impedance
from vdcgen.analysis.linearisation import linear_plant
from vdcgen.analysis.loop import build_loop
from vdcgen.analysis.modes import Spectrum, mode
from vdcgen.analysis.point import STABLE, UNSOLVED, UNSTABLE, LoopAnalysis, PointResult, SideResult
from vdcgen.analysis.zwidth import boundary, plane, plane_axes, stable_bands, sweep
from vdcgen.cli import main
from vdcgen.plant.machine import Plant

ROOT = Path(__file__).resolve().parents[2]
RIG = ROOT / "specs" / "hydraulic_2dof.yaml"


# ---- boundary() on made-up points: the solver is a rule of k, so the verdicts are known ----

def _point(k, rho) -> PointResult:
    """A point of radius rho (None: no equilibrium)."""
    if rho is None:
        return PointResult(k, (), None, "no equilibrium of the loop after 40 Newton steps")
    eq = equilibrium.Equilibrium(np.array([math.log(k)]), 0.0, 3, np.zeros(2), np.zeros(3), np.zeros(2))
    return PointResult(k, (SideResult(1, Spectrum((mode(rho, 0.003),), ()), eq),), None)


class Rule:
    """contact(k) by a rule: stable below k_edge, unstable above, no equilibrium inside `holes`
    (intervals of k) unless started from a guess (what continuation gives)."""

    def __init__(self, k_edge, holes=(), guess_helps=True):
        self.k_edge, self.holes, self.guess_helps, self.calls = k_edge, holes, guess_helps, []

    def contact(self, k, impedance=True, guesses=None):
        self.calls.append((k, guesses is not None))
        if any(a <= k <= b for a, b in self.holes) and not (guesses and self.guess_helps):
            return _point(k, None)
        return _point(k, 0.99 if k < self.k_edge else 1.01)


def _grid():
    return [float(k) for k in np.logspace(3, 7, 9)]         # 1e3, 3.16e3, ..., 1e7


def test_an_unsolved_point_breaks_no_band_and_is_not_the_edge():
    """The crane's case of the issue: one Newton failure inside a stable run (3.16e4 of a run
    stable to 3.16e5) must not end the band, nor give k_max_stable = the point below it."""
    rule = Rule(5e5)
    pts = [_point(k, None) if k == pytest.approx(3.162e4, rel=1e-3) else rule.contact(k) for k in _grid()]
    assert [p.verdict for p in pts].count(UNSOLVED) == 1
    b = boundary(rule, pts)
    assert b.bands == [[1e3, pytest.approx(3.162e5, rel=1e-3)]] and b.unsolved == [pytest.approx(3.162e4, rel=1e-3)]
    assert 3.162e5 < b.k_max_stable < 5e5 <= b.k_first_unstable < 1e6     # bisected between stable and unstable
    assert b.k_first_unstable / b.k_max_stable < 1.02 and not b.mostly_unsolved
    assert "1 of 9 points have no equilibrium" in b.headline()


def test_unstable_points_break_bands_unsolved_ones_neither_start_nor_end_them():
    pts = [_point(1e3, None), _point(2e3, 0.99), _point(3e3, None), _point(4e3, 1.02), _point(5e3, 0.98),
           _point(6e3, None)]
    assert stable_bands(pts) == [[2e3, 2e3], [5e3, 5e3]]
    assert [p.verdict for p in pts] == [UNSOLVED, STABLE, UNSOLVED, UNSTABLE, STABLE, UNSOLVED]


def test_the_bisection_brackets_stable_and_unstable_never_an_unsolved_midpoint():
    """Midpoints without an equilibrium (and none from continuation) stop the bisection: the bracket
    stays the last stable and unstable points, whose verdicts were evaluated."""
    rule = Rule(5e5, holes=[(3.3e5, 9e5)], guess_helps=False)
    pts = [rule.contact(k) for k in _grid()]
    b = boundary(rule, pts)
    lo, hi = b.k_max_stable, b.k_first_unstable
    assert rule.contact(lo).verdict == STABLE and rule.contact(hi).verdict == UNSTABLE
    assert b.note is not None and "no equilibrium" in b.note and "bisection stopped" in b.headline()


def test_continuation_recovers_a_midpoint_from_its_neighbours():
    rule = Rule(5e5, holes=[(3.3e5, 9e5)], guess_helps=True)
    b = boundary(rule, [rule.contact(k) for k in _grid()])
    assert b.note is None and 5e5 / 1.02 < b.k_max_stable < 5e5 <= b.k_first_unstable < 5e5 * 1.02
    assert any(g for _, g in rule.calls)                         # solved from a neighbour's X


def test_mostly_unsolved_is_no_verdict():
    rule = Rule(5e5)
    pts = [_point(k, None) if i % 4 else rule.contact(k) for i, k in enumerate(_grid())]
    b = boundary(rule, pts)
    assert b.mostly_unsolved and b.k_max_stable is None and b.headline().startswith("no stability verdict: 6 of 9")


# ---- the real loop ----

@pytest.fixture(scope="module")
def rig():
    return LoopAnalysis(load_case(RIG, "impedance-2"))


def test_the_stiffness_input_is_the_loop_built_at_that_stiffness(rig):
    """Φ with k an input, bound to k (the contact force k F₁ as a force in every substep), against
    Φ built from the simulator's plant at that k (vdcgen.plant.compiled): X⁺, A, B, χ and C."""
    c = rig.case
    for k, side in ((3e3, 1), (3e5, -1), (4e6, 1)):
        r = rig.contact(k, impedance=False)
        eq = next(s.equilibrium for s in r.sides if s.side == side)
        plant = Plant(c.plant_model, linear_plant(c.params, k, c.plane, side))
        built = build_loop(rig.ctrl, plant, c.substeps, c.scenario.delay, rig.frozen[side], rig.step)
        bound, _ = rig._loop(c.plane, side, k)
        X = eq.X + 1e-4 * equilibrium.scales(built) * np.random.default_rng(2).standard_normal(built.size)
        for a, b in zip(built.linear(X, np.zeros(3), c.hold, eq.f_d), bound.linear(X, np.zeros(3), c.hold, eq.f_d)):
            a, b = np.asarray(a), np.asarray(b)
            np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12 * np.abs(a).max())


def test_the_plane_binds_each_cells_gains_into_one_loop(rig):
    """ρ of plane cells (one loop per side, the cell's D_d,y and K_d,y its params) against the loop
    rebuilt for each cell's spec (with_impedance), the way the plane was computed before."""
    case, k = rig.case, 1e5
    D, K, spec_point = plane_axes(case, 3)
    p = plane(case, k, D[[0, 2]], K[[1, 2]], spec_point, progress=lambda *a: None)
    for i, Kv in enumerate(K[[1, 2]]):
        for j, Dv in enumerate(D[[0, 2]]):
            r = LoopAnalysis(with_impedance(case, Dv, Kv)).contact(k, impedance=False)
            assert p.verdict[i, j] == r.verdict
            if r.solved:
                assert p.spectral_radius[i, j] == pytest.approx(r.spectral_radius, rel=1e-9, abs=1e-12)


def test_continuation_recovers_what_the_static_guess_misses(rig, monkeypatch):
    """No shipped spec's grid has a Newton failure on today's code (the issue's were at an earlier
    state), so the static guess is made to fail at three stiffnesses (as it did on the excavator of
    the issue: a start Newton cannot converge from). From a solved neighbour's equilibrium each is
    solved, stable as by the unrestricted solve, and the sweep reports it as continued. Its ρ is
    that solve's to 0.2 %: the pressure levels, held only by the leakage, leave the equilibrium
    nearly unpinned, and Newton from another start lands elsewhere along them (docs/zwidth.md)."""
    ks = [1e3, 1e4, 3e4, 1e5, 3e5]
    before = [rig.contact(k, impedance=False).spectral_radius for k in ks]
    static = equilibrium.static_plant_state

    def failing(plant, *args):
        if plant.contact.active and plant.contact.k in (1e4, 3e4, 3e5):
            raise equilibrium.EquilibriumError("no equilibrium of the loop after 40 Newton steps (made up)")
        return static(plant, *args)
    monkeypatch.setattr(equilibrium, "static_plant_state", failing)
    assert rig.contact(1e4, impedance=False).verdict == UNSOLVED
    pts = sweep(rig, ks, progress=lambda *a: None)
    assert [p.verdict for p in pts] == [STABLE] * 5
    assert [p.continued_from for p in pts] == [None, 1e3, 1e4, None, 1e5]
    assert [p.spectral_radius for p in pts] == pytest.approx(before, rel=2e-3)


def _stiff_target(tmp_path) -> Path:
    """impedance-2 with K_d,y = 8e4: above k ≈ 2e5 the lift cylinder cannot hold the force its
    target asks at the hold pose (a force no actuator can hold: no equilibrium)."""
    text = (ROOT / "specs" / "scenarios" / "impedance-2.yaml").read_text()
    text = text.replace("name: impedance-2\n", "name: stiff-target\n").replace(
        "  contact: {force_filter: {cutoff: 2.0, type: ramp, damping: 0.5}}\n",
        "  contact: {force_filter: {cutoff: 2.0, type: ramp, damping: 0.5}}\n"
        "  impedance: {K_d: [1.0e+6, 8.0e+4], gains: condition_1}\n")
    path = tmp_path / "stiff-target.yaml"
    path.write_text(text)
    return path


def test_a_force_no_actuator_holds_is_no_equilibrium_not_instability(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["zwidth", str(RIG), "--scenario", str(_stiff_target(tmp_path)), "--k", "1e3:1e6", "--points", "4",
                 "--plane-points", "0", "--out", str(out)]) == 0
    doc = json.loads((out / "zwidth.json").read_text())
    verdicts = [p["verdict"] for p in doc["points"]]
    assert verdicts[0] == STABLE and verdicts[-1] == UNSOLVED
    top = doc["points"][-1]
    assert top["stable"] is None and "cannot hold" in top["error"] and top["spectral_radius"] is None
    assert doc["unsolved_k_N_per_m"] == [pytest.approx(1e6)] and doc["verdict_counts"][UNSOLVED] == 1
    assert doc["stability_verdict"] is True and doc["k_max_stable_N_per_m"] is not None
    text = capsys.readouterr()
    assert "| 1e+06 | no equilibrium |" in text.out and "UNSTABLE ρ = nan" not in text.err


def test_a_study_that_mostly_fails_to_solve_exits_1(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["zwidth", str(RIG), "--scenario", str(_stiff_target(tmp_path)), "--k", "3e5:1e6", "--points", "3",
                 "--plane-points", "0", "--out", str(out)]) == 1
    doc = json.loads((out / "zwidth.json").read_text())
    assert doc["stability_verdict"] is False and doc["k_max_stable_N_per_m"] is None
    assert doc["headline"].startswith("no stability verdict: 2 of 3 points have no equilibrium")
    captured = capsys.readouterr()
    assert "k_max_stable: no stability verdict" in captured.out and "error: no stability verdict" in captured.err
    assert (out / "spectral_radius.png").stat().st_size > 0
