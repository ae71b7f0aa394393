"""One operating point of the loop: its equilibrium, modes and rendered impedance, on both sides of
the valve's switch (vdcgen.analysis.linearisation), the worse side deciding.

`LoopAnalysis` holds what does not change with the contact stiffness: the controller and its
step, and the manipulator alone (no surface) on both sides, which gives the free-space hold and
the impedance rendered at every contact equilibrium.
"""
from __future__ import annotations

import dataclasses
import hashlib
import math
from dataclasses import dataclass

import numpy as np

from ..controller.step import Controller
from ..model import Model
from ..plant.actuators import hydraulic
from ..plant.machine import Plant
from ..sim.preflight import joint_guess
from . import equilibrium
from .impedance import RenderedImpedance, rendered_impedance
from .linearisation import frozen_controller_state, linear_plant
from .loop import bind_params, bind_stiffness, build_loop
from .modes import Spectrum, spectrum

SIDES = (1, -1)
TIE = 1e-9                # spectral radii this close, relative, are one: `PointResult.worse`
STABLE, UNSTABLE, UNSOLVED = "stable", "unstable", "no equilibrium"     # a point's verdict


@dataclass
class SideResult:
    side: int
    spectrum: Spectrum
    equilibrium: equilibrium.Equilibrium


@dataclass
class PointResult:
    k: float | None                    # contact stiffness [N/m]; None: the free-space hold
    sides: tuple[SideResult, ...]
    impedance: RenderedImpedance | None
    error: str | None = None           # why there is no equilibrium (then `sides` is empty)
    continued_from: float | None = None   # the solved k whose equilibrium Newton started from, if the
                                          # static guess failed (vdcgen.analysis.continuation)
    unholdable: bool = False           # no equilibrium by the static balance (equilibrium.Unholdable)

    @property
    def solved(self) -> bool:
        return bool(self.sides)

    @property
    def verdict(self) -> str:
        """STABLE, UNSTABLE or UNSOLVED: a point without an equilibrium is neither stable nor unstable."""
        return UNSOLVED if not self.sides else STABLE if self.stable else UNSTABLE

    def guesses(self) -> dict:
        """side → the equilibrium's X: Newton's start for a neighbouring point (continuation)."""
        return {r.side: r.equilibrium.X for r in self.sides}

    @property
    def worse(self) -> SideResult | None:
        """The side with the larger spectral radius. Sides whose radii agree to TIE (a pole both
        share, such as a controller filter's, where rounding alone would choose) are told apart by
        their verdict (an unstable side is the worse), then by their least damped oscillatory mode,
        then by their order: the same side on every run."""
        if not self.sides:
            return None
        top = max(r.spectrum.spectral_radius for r in self.sides)
        tied = [r for r in self.sides if r.spectrum.spectral_radius >= top - TIE * abs(top)]
        return min(tied, key=lambda r: (r.spectrum.stable,
                                        min((m.damping for m in r.spectrum.modes if m.hz > 0), default=math.inf)))

    @property
    def stable(self) -> bool:
        """Every side stable; a point without an equilibrium is not (it is not approved: `verdict`
        tells it apart from an unstable one)."""
        return bool(self.sides) and all(r.spectrum.stable for r in self.sides)

    @property
    def spectral_radius(self) -> float:
        return self.worse.spectrum.spectral_radius if self.sides else float("nan")

    @property
    def side_dependent(self) -> bool:
        """The two sides of the valve disagree on stability."""
        return len({r.spectrum.stable for r in self.sides}) > 1


_CONTROLLERS: dict = {}      # (the spec's content, runtime) → (model, controller, step)
_CONTROLLERS_KEPT = 8


def controller(spec, runtime: bool):
    """(Model, Controller, step) of the controller spec: the step with the spec's runtime
    parameters bound in, or (runtime) with its params input kept. Built once per spec content in
    a process (a study's points that vary only the plant share it). The key is the whole parsed
    spec, as vdcgen.emit.cache keys it, not its text's hash: a spec replaced in memory (a retune
    box opened by vdcgen.analysis.margin.open_box or zwidth.plane_case) keeps its text's hash."""
    key = (hashlib.sha256(repr(dataclasses.replace(spec, file=None)).encode()).hexdigest(), runtime)
    if key not in _CONTROLLERS:
        model = Model(spec)
        ctrl = Controller(model)
        if len(_CONTROLLERS) >= _CONTROLLERS_KEPT:
            _CONTROLLERS.pop(next(iter(_CONTROLLERS)))
        _CONTROLLERS[key] = (model, ctrl, ctrl.step_function() if runtime else ctrl.step_function_at())
    return _CONTROLLERS[key]


class LoopAnalysis:
    """The loop of one case (vdcgen.analysis.case.Case)."""

    def __init__(self, case, runtime: bool = False):
        """runtime: the step keeps its params input, bound per point (`contact_with`), so that one
        build per stiffness and side serves many gains (the plane, vdcgen.analysis.zwidth)."""
        self.case = case
        self.model, self.ctrl, self.step = controller(case.controller_spec, runtime)
        a = case.axis
        self.K_n = float(np.array(case.controller_spec.impedance.K_d, float)[a, a])
        self.q_guess = joint_guess(Plant(case.plant_model, case.params), case.plant_model)
        self.sides = SIDES if any(map(hydraulic, case.params.actuators)) else (1,)
        self.frozen = {s: frozen_controller_state(self.model, self.ctrl.layout, s) for s in self.sides}
        self._alone = {}
        self._pressing = {}

    def alone(self, side: int):
        """(loop, plant) of the manipulator alone, no surface, on `side`: built on first use."""
        if side not in self._alone:
            self._alone[side] = self._loop(None, side, self.case.k)
        return self._alone[side]

    def _loop(self, plane, side, k):
        """(loop, plant) at stiffness k against `plane` (None: no surface). Pressing, the loop is the
        one build per side with k an input (`pressing`), bound to k."""
        plant = Plant(self.case.plant_model, linear_plant(self.case.params, k, plane, side))
        if plane is not None:
            return bind_stiffness(self.pressing(side), k), plant
        return self._build(plant, side), plant

    def _build(self, plant, side, unit=None):
        return build_loop(self.ctrl, plant, self.case.substeps, self.case.scenario.delay, self.frozen[side],
                          self.step, unit, integrator=self.case.scenario.integrator)

    def pressing(self, side: int):
        """The loop pressing the case's plane on `side`, the contact stiffness its input k
        (vdcgen.analysis.loop.build_loop with `unit`): built on first use."""
        if side not in self._pressing:
            c, p = self.case, self.case.params
            free = Plant(c.plant_model, linear_plant(p, c.k, None, side))     # the plant of `alone`
            unit = Plant(c.plant_model, linear_plant(p, 1.0, c.plane, side))
            self._pressing[side] = self._build(free, side, unit)
        return self._pressing[side]

    def _side(self, loop, plant, side, chi_d, f_d, guess=None, K_n=None) -> SideResult:
        eq = equilibrium.solve(loop, plant, chi_d, self.K_n if K_n is None else K_n, self.case.axis, self.q_guess,
                               f_d=f_d, guess=guess)
        A = eq.A if eq.A is not None else np.asarray(loop.linear(eq.X, np.zeros(3), chi_d, eq.f_d)[1])  # w = 0, as solved
        return SideResult(side, spectrum(A, loop.Ts, loop.names, equilibrium.scales(loop)), eq)

    def _impedance(self, res: SideResult, chi_d) -> RenderedImpedance:
        """The manipulator alone at this equilibrium, the contact force held as w."""
        loop, _ = self.alone(res.side)
        _, A, B, _, C = loop.linear(res.equilibrium.X, res.equilibrium.F_env, chi_d, res.equilibrium.f_d)
        return rendered_impedance(A, B[:, loop.w_task], C, loop.Ts)

    def _point(self, k, chi_d, loops, impedance: bool, f_d=None, guesses=None, K_n=None) -> PointResult:
        guesses = guesses or {}
        try:
            sides = tuple(self._side(*loops(s), s, chi_d, f_d, guesses.get(s), K_n) for s in self.sides)
        except equilibrium.EquilibriumError as err:
            return PointResult(k, (), None, str(err), unholdable=isinstance(err, equilibrium.Unholdable))
        res = PointResult(k, sides, None)
        if impedance:
            res.impedance = self._impedance(res.worse, chi_d)
        return res

    def free_space(self) -> PointResult:
        return self._point(None, self.case.start, self.alone, True)

    def _hold(self):
        if self.case.hold is None:
            raise self.case.scenario.error("surface", "has no path segment that ends below it: no pressing "
                                           "equilibrium to linearise", "a surface and a segment that presses into it")
        return self.case.hold

    def contact(self, k: float, impedance: bool = True, guesses: dict | None = None) -> PointResult:
        """The pressing equilibrium at stiffness k, Newton from `guesses` (side → X) where given,
        else from the static guess."""
        return self._point(float(k), self._hold(), lambda s: self._loop(self.case.plane, s, k), impedance,
                           self.case.hold_force, guesses)

    def contact_loops(self, k: float) -> dict:
        """side → (loop, plant) pressing at stiffness k: built once, for `contact_with`."""
        return {s: self._loop(self.case.plane, s, k) for s in self.sides}

    def contact_with(self, k: float, built: dict, params, K_n: float, guesses: dict | None = None) -> PointResult:
        """The pressing equilibrium at k of the loops `built` (`contact_loops`, runtime=True) with the
        step's parameters `params` bound (vdcgen.analysis.loop.bind_params: no graph built again);
        K_n, the target stiffness along the compliant axis, places the static guess."""
        return self._point(float(k), self._hold(), lambda s: (bind_params(built[s][0], params), built[s][1]),
                           False, self.case.hold_force, guesses, K_n)
