"""One operating point of the loop: its equilibrium, modes and rendered impedance, on both sides of
the valve's switch (vdcgen.analysis.linearisation), the worse side deciding.

`LoopAnalysis` holds what does not change with the contact stiffness: the controller and its
step, and the manipulator alone (no surface) on both sides, which gives the free-space hold and
the impedance rendered at every contact equilibrium.
"""
from __future__ import annotations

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
from .loop import build_loop
from .modes import Spectrum, spectrum

SIDES = (1, -1)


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

    @property
    def worse(self) -> SideResult | None:
        return max(self.sides, key=lambda r: r.spectrum.spectral_radius) if self.sides else None

    @property
    def stable(self) -> bool:
        """Every side stable; a point without an equilibrium is not."""
        return bool(self.sides) and all(r.spectrum.stable for r in self.sides)

    @property
    def spectral_radius(self) -> float:
        return self.worse.spectrum.spectral_radius if self.sides else float("nan")

    @property
    def side_dependent(self) -> bool:
        """The two sides of the valve disagree on stability."""
        return len({r.spectrum.stable for r in self.sides}) > 1


class LoopAnalysis:
    """The loop of one case (vdcgen.analysis.case.Case)."""

    def __init__(self, case):
        self.case = case
        self.model = Model(case.controller_spec)
        self.ctrl = Controller(self.model)
        self.step = self.ctrl.step_function_at()      # the spec's runtime parameters
        a = case.axis
        self.K_n = float(np.array(case.controller_spec.impedance.K_d, float)[a, a])
        self.q_guess = joint_guess(Plant(case.plant_model, case.params), case.plant_model)
        self.sides = SIDES if any(map(hydraulic, case.params.actuators)) else (1,)
        self.frozen = {s: frozen_controller_state(self.model, self.ctrl.layout, s) for s in self.sides}
        self._alone = {}

    def alone(self, side: int):
        """(loop, plant) of the manipulator alone, no surface, on `side`: built on first use."""
        if side not in self._alone:
            self._alone[side] = self._loop(None, side, self.case.k)
        return self._alone[side]

    def _loop(self, plane, side, k):
        plant = Plant(self.case.plant_model, linear_plant(self.case.params, k, plane, side))
        loop = build_loop(self.ctrl, plant, self.case.substeps, self.case.scenario.delay, self.frozen[side], self.step)
        return loop, plant

    def _side(self, loop, plant, side, chi_d, f_d) -> SideResult:
        eq = equilibrium.solve(loop, plant, chi_d, self.K_n, self.case.axis, self.q_guess, f_d=f_d)
        A = np.asarray(loop.linear(eq.X, np.zeros(3), chi_d, eq.f_d)[1])
        return SideResult(side, spectrum(A, loop.Ts, loop.names, equilibrium.scales(loop)), eq)

    def _impedance(self, res: SideResult, chi_d) -> RenderedImpedance:
        """The manipulator alone at this equilibrium, the contact force held as w."""
        loop, _ = self.alone(res.side)
        _, A, B, _, C = loop.linear(res.equilibrium.X, res.equilibrium.F_env, chi_d, res.equilibrium.f_d)
        return rendered_impedance(A, B[:, loop.w_task], C, loop.Ts)

    def _point(self, k, chi_d, loops, impedance: bool, f_d=None) -> PointResult:
        try:
            sides = tuple(self._side(*loops(s), s, chi_d, f_d) for s in self.sides)
        except equilibrium.EquilibriumError as err:
            return PointResult(k, (), None, str(err))
        res = PointResult(k, sides, None)
        if impedance:
            res.impedance = self._impedance(res.worse, chi_d)
        return res

    def free_space(self) -> PointResult:
        return self._point(None, self.case.start, self.alone, True)

    def contact(self, k: float, impedance: bool = True) -> PointResult:
        chi_d = self.case.hold
        if chi_d is None:
            raise self.case.scenario.error("surface", "has no path segment that ends below it: no pressing "
                                           "equilibrium to linearise", "a surface and a segment that presses into it")
        return self._point(float(k), chi_d, lambda s: self._loop(self.case.plane, s, k), impedance,
                           self.case.hold_force)
