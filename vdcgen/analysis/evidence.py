"""Nonlinear evidence for the closed-loop item of `vdcgen check` (docs/check.md, Nonlinear evidence):
what the linearisation (E-32) leaves out, Coulomb friction (E-18) and its adapted compensation (E-19),
examined two ways.

The run. The scenario simulated as `vdcgen simulate` runs it (vdcgen.sim.loop: the compiled plant,
the emitted step compiled once, the scenario's delay and noise; no plots, its files in a temporary
directory) and its summary's sustained oscillation (vdcgen.sim.oscillation).

The describing function (E-55). Each nonlinear force of a hydraulic actuator is replaced by its
describing-function gain at the amplitude of the velocity it acts on,

    N(a) = (1/(π a)) ∫₀^{2π} F(a sin φ) sin φ dφ           (Coulomb, F = F_c sign v: N = 4 F_c/(π a))

    plant friction   F(ẋ) of (E-18) without its viscous part: a viscous coefficient N_p(a) added
                     to the linear plant's (a = the amplitude of the piston's ẋ)
    compensation     F̂_c tanh(ẋ_r/ε) of (E-19): N_c(b) added to θ̂_f,2, the compensation's viscous
                     coefficient (b = the amplitude of ẋ_r); F̂_c the largest the projection lets
                     the adaptation reach (its bound; the spec's F̂_c where ρ_f = 0)

so the loop with the gains is the linear sampled loop Φ of vdcgen.analysis.loop, built exactly.
Harmonic balance: an oscillation of amplitudes (a, b) exists where that loop has a mode in the
oscillation band (≥ F_LO) on the unit circle whose eigenvector has those amplitudes. With the
compensation alone, A(N) = A + N b cᵀ, which is the SISO statement 1 − N G(e^{jωTs}) = 0,
G(z) = cᵀ (zI − A)⁻¹ b from the compensation's force to ẋ_r: −1/N meets −G.
The loop is self-excited when the small-amplitude gains (a, b → 0: F_s/v_ε, F̂_c/ε) leave a band
mode outside the unit circle; the amplitude grows until the gains fall to the crossing, found by
bisection on the amplitude scale with the eigenvector's amplitude ratios iterated. The predicted
valve command amplitude is the eigenvector's (the delay slots hold the commands), capped at 1.
"""
from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..controller.actuators.hydraulic import friction_bounds
from ..plant.actuators import hydraulic
from ..plant.friction import friction_force
from ..plant.machine import Plant
from ..sim import loop as sim_loop
from ..sim.oscillation import F_LO, VALVE_THRESHOLD
from ..sim.summary import analyse
from .linearisation import linear_plant
from .loop import build_loop

QUADRATURE = 4096        # points of the periodic trapezoid rule of (E-55): within 1e-6 of quad while a < 100 ε
SMALL = 1e-6             # m/s: the amplitude scale of the small-amplitude (self-excitation) test
LARGE = 10.0             # m/s: beyond it the cycle is taken to grow to saturation
RATIO_ITERATIONS = 3     # fixed-point passes of the eigenvector's amplitude ratios per amplitude
LOCK_RETRIES = 5         # the plant friction's gain divided by 10 while the loop's RK4 is not finite with it
BISECTIONS = 14          # on log amplitude: the crossing to 2^-14 of the decade span


# ---- the run ------------------------------------------------------------------------------------

def run_scenario(spec_path, scenario) -> dict:
    """The oscillation keys of simulate's summary.json for `scenario` (vdcgen.sim.summary), with the
    actuators' names, the run's times and whether it stayed finite."""
    with tempfile.TemporaryDirectory(prefix="vdcgen-evidence-") as tmp:
        rec, info = sim_loop.run(spec_path, scenario, Path(tmp) / "generated", lambda *a: None)
        s = analyse(rec, info, info.pop("scenario"))
    keys = ("oscillating", "oscillation_hz", "valve_hf_rms", "valve_hf_rms_each", "force_hf_rms_N",
            "oscillation_band_hz", "simulated_s", "wall_s", "controller_faults")
    out = {k: s.get(k) for k in keys}
    out.update(actuators=info["actuators"], build_s=info["build_s"], finite=info["finite"])
    return out


def run_headline(r: dict) -> str | None:
    """'closed-loop run: sustained 26.0 Hz oscillation, valve HF rms lift_cylinder 0.51, ...' or None."""
    if r["finite"] and not r["oscillating"]:
        return None
    if not r["finite"]:
        return "closed-loop run: the state became non-finite"
    each = [(n, v) for n, v in zip(r["actuators"], r["valve_hf_rms_each"]) if v is not None]
    each.sort(key=lambda nv: -nv[1])
    valves = ", ".join(f"{n} {v:.2f}" for n, v in each if v >= VALVE_THRESHOLD) or "none above threshold"
    return (f"closed-loop run: sustained {r['oscillation_hz']:.1f} Hz oscillation, valve HF rms {valves} "
            f"(threshold {VALVE_THRESHOLD:g}), force HF rms {r['force_hf_rms_N'] or 0:.0f} N")


# ---- the describing function (E-55) ----------------------------------------------------------------

def describing_function(force, a: float, n: int = QUADRATURE) -> float:
    """N(a) = (1/(π a)) ∫₀^{2π} F(a sin φ) sin φ dφ of an odd memoryless force law F(v)   (E-55)"""
    if a <= 0:
        raise ValueError("the amplitude must be positive")
    phi = 2.0 * np.pi * np.arange(n) / n
    s = np.sin(phi)
    return float(2.0 * np.mean(np.asarray(force(a * s), float) * s) / a)


def coulomb_part(f):
    """The plant friction (E-18) without its viscous term (the linear plant keeps that)."""
    g = replace(f, viscous=0.0)
    return lambda v: friction_force(g, v)


def compensation(F_c: float, smoothing: float):
    """The compensation's Coulomb term F̂_c tanh(v/ε) of (E-19), ε the actuator's friction_smoothing."""
    return lambda v: F_c * np.tanh(np.asarray(v) / smoothing)


def compensation_bound(actuator) -> float:
    """The largest F̂_c of (E-19) the adaptation can reach: the projection's bound, or the spec's
    value when it does not adapt (ρ_f = 0)."""
    c = actuator.control
    return float(friction_bounds(actuator.hydraulics)[1][0]) if c.rho_friction > 0 else float(c.friction_coulomb)


def frequency_response(A, b, c, omega, Ts: float) -> np.ndarray:
    """G(e^{jωTs}) = cᵀ (e^{jωTs} I − A)⁻¹ b at each ω [rad/s]."""
    A, b, c = np.asarray(A, float), np.asarray(b, float).ravel(), np.asarray(c, float).ravel()
    eye = np.eye(len(A))
    return np.array([c @ np.linalg.solve(np.exp(1j * w * Ts) * eye - A, b) for w in np.atleast_1d(omega)])


@dataclass
class Prediction:
    """The harmonic balance at one operating point."""
    where: str
    self_excited: bool
    small_radius: float                  # |z| of the band's largest mode at the small amplitudes
    hz: float | None = None              # the cycle's frequency
    actuator: str | None = None          # the actuator whose valve moves most in it
    amplitudes: dict = field(default_factory=dict)    # per actuator: ẋ_r, ẋ amplitudes [m/s], valve
    compensation_N: dict = field(default_factory=dict)   # F̂_c used, per actuator
    G_at_cycle: complex | None = None    # G of the actuator's compensation channel at the cycle (E-55)
    saturates: bool = False              # no crossing below LARGE: the cycle grows to the valve's limit
    error: str | None = None             # why it could not be evaluated (then it fails: not approved)

    @property
    def valve_rms(self) -> float | None:
        v = [a["valve"] for a in self.amplitudes.values() if a.get("valve") is not None]
        return max(v) / math.sqrt(2.0) if v else None

    @property
    def oscillates(self) -> bool:
        """Self-excited, and its valve rms reaches the detector's threshold (unknown: it does); or
        not evaluated."""
        return self.error is not None or self.self_excited and (self.valve_rms is None or self.valve_rms >= VALVE_THRESHOLD)

    def headline(self) -> str:
        if self.error is not None:
            return f"describing function (E-55), {self.where}: not evaluated ({self.error})"
        a = self.amplitudes.get(self.actuator, {})
        valve = "saturating" if self.saturates else (f"valve amplitude ≈ {a['valve']:.2f}" if a.get("valve") is not None
                                                    else "valve amplitude not modelled (no delay slot)")
        return (f"describing function (E-55), {self.where}: a self-excited {self.hz:.1f} Hz limit cycle in "
                f"{self.actuator} (ẋ_r amplitude {a.get('x_r', float('nan')) * 1e3:.1f} mm/s, {valve}; "
                f"F̂_c = {self.compensation_N.get(self.actuator, float('nan')):.0f} N)")

    def to_json(self) -> dict:
        G = self.G_at_cycle
        return {"where": self.where, "self_excited": self.self_excited, "oscillates": self.oscillates,
                "small_amplitude_radius": self.small_radius, "hz": self.hz, "actuator": self.actuator,
                "valve_rms": self.valve_rms, "saturates": self.saturates, "amplitudes": self.amplitudes,
                "compensation_coulomb_N": self.compensation_N,
                "G_at_cycle": None if G is None else [G.real, G.imag], "error": self.error}


class HarmonicBalance:
    """(E-55) at one equilibrium of a vdcgen.analysis.point.LoopAnalysis (its `side`, `plane`, `k`)."""

    def __init__(self, analysis, eq, side: int, plane, k: float, chi_d):
        self.la, self.eq, self.side, self.chi_d = analysis, eq, side, chi_d
        case = analysis.case
        self.params = linear_plant(case.params, k, plane, side)
        self.hyd = [i for i, a in enumerate(self.params.actuators) if hydraulic(a)]
        joints = {j.name: j for j in analysis.model.joints}
        self.names = [self.params.actuators[i].name for i in self.hyd]
        self.joints = [joints[self.params.actuators[i].joint] for i in self.hyd]
        self.F_c = {n: compensation_bound(j.actuator) for n, j in zip(self.names, self.joints)}
        self.smoothing = {n: j.actuator.control.friction_smoothing for n, j in zip(self.names, self.joints)}
        self.plant_friction = [case.params.actuators[i].friction for i in self.hyd]   # as simulated (E-18)
        lay = analysis.ctrl.layout
        self.theta_v = [lay[f"{j.name}.theta_f"].start + 1 for j in self.joints]      # θ̂_f,2
        loop, A0 = self._A(np.zeros(len(self.hyd)), np.zeros(len(self.hyd)))
        self.Ts, self.loop, self.A0 = loop.Ts, loop, A0
        names = list(loop.names)
        rows = [names.index(f"{j.name}.f_pr_prev") for j in self.joints]
        # f_pr = … + θ̂_f,2 ẋ_r: A is affine in θ̂_f,2 of rank one, A(δ) − A = δ b cᵀ, and the f_pr row of b is 1
        self.C_r, self.B_r = [], []
        for k_, r in enumerate(rows):
            dA = self._A(np.eye(len(self.hyd))[k_], np.zeros(len(self.hyd)))[1] - A0
            c = dA[r]
            j = int(np.argmax(np.abs(c)))
            self.C_r.append(c)
            self.B_r.append(dA[:, j] / c[j] if c[j] != 0 else np.zeros(len(c)))
        plant = Plant(case.plant_model, self.params)
        q = np.asarray(eq.X)[:plant.n]
        self.C_x = np.zeros((len(self.hyd), len(names)))
        for k_, i in enumerate(self.hyd):
            d = plant.drives[i]
            self.C_x[k_, plant.n + d.joint] = _lever(d, q[d.joint])
        self.u_rows = [names.index(f"delayed_u1[{j.name}]") if f"delayed_u1[{j.name}]" in names else None
                       for j in self.joints]

    def _A(self, g, c):
        """(loop, A) with N_c = g added to θ̂_f,2 and N_p = c to the plant's viscous friction."""
        la = self.la
        frozen = la.frozen[self.side].copy()
        frozen[self.theta_v] += g
        acts = list(self.params.actuators)
        for i, ci in zip(self.hyd, c):
            f = acts[i].friction
            acts[i] = replace(acts[i], friction=replace(f, viscous=f.viscous + float(ci)))
        plant = Plant(la.case.plant_model, replace(self.params, actuators=tuple(acts)))
        loop = build_loop(la.ctrl, plant, la.case.substeps, la.case.scenario.delay, frozen, la.step,
                          integrator=la.case.scenario.integrator)
        return loop, np.asarray(loop.linear(self.eq.X, np.zeros(3), self.chi_d, self.eq.f_d)[1])

    def _band_mode(self, scale, ratio):
        """(z, eigenvector, amplitudes of ẋ_r and ẋ) of the band's largest mode at amplitudes scale·ratio."""
        n = len(self.hyd)
        g = [describing_function(compensation(self.F_c[nm], self.smoothing[nm]), scale * r) for nm, r in zip(self.names, ratio[:n])]
        c = [describing_function(coulomb_part(f), scale * r) for f, r in zip(self.plant_friction, ratio[n:])]
        c = np.array(c)
        for _ in range(LOCK_RETRIES):        # a locked piston: the largest damping the plant's RK4 carries
            A = self._A(np.array(g), c)[1]
            if np.isfinite(A).all():
                break
            c = c / 10.0
        else:
            raise np.linalg.LinAlgError(f"the loop with the gains at amplitude {scale:.3g} m/s is not finite")
        z, V = np.linalg.eig(A)
        hz = np.abs(np.angle(z)) / (2 * np.pi * self.Ts)
        k = int(np.argmax(np.where(hz >= F_LO, np.abs(z), -1.0)))
        v = V[:, k]
        amp = np.concatenate([np.abs(np.array(self.C_r) @ v), np.abs(self.C_x @ v)])
        return z[k], v, amp

    def _balanced(self, scale, ratio):
        """The band mode with the amplitude ratios iterated to the eigenvector's (largest ẋ_r = scale)."""
        for _ in range(RATIO_ITERATIONS):
            z, v, amp = self._band_mode(scale, ratio)
            top = amp[:len(self.hyd)].max()
            if top <= 0:
                break
            ratio = np.maximum(amp / top, 1e-9)
        return z, v, amp, ratio

    def predict(self, where: str) -> Prediction:
        n = len(self.hyd)
        if not n:
            return Prediction(where, False, float("nan"))
        ratio = np.ones(2 * n)
        z, v, amp, ratio = self._balanced(SMALL, ratio)
        out = Prediction(where, abs(z) > 1.0, float(abs(z)), compensation_N=dict(self.F_c))
        if not out.self_excited:
            return out
        lo, hi = math.log(SMALL), math.log(LARGE)
        z_hi, *_ = self._balanced(LARGE, ratio)
        if abs(z_hi) > 1.0:
            out.saturates, s = True, LARGE
        else:
            for _ in range(BISECTIONS):
                mid = 0.5 * (lo + hi)
                z_m, v_m, amp_m, r_m = self._balanced(math.exp(mid), ratio)
                if abs(z_m) > 1.0:
                    lo, z, v, amp, ratio = mid, z_m, v_m, amp_m, r_m
                else:
                    hi = mid
            s = math.exp(lo)
        top = amp[:n].max()
        scale = s / top if top > 0 else 0.0
        for k_, nm in enumerate(self.names):
            r = self.u_rows[k_]
            valve = None if r is None else min(1.0, float(abs(v[r]) * scale)) if not out.saturates else 1.0
            out.amplitudes[nm] = {"x_r": float(amp[k_] * scale), "x": float(amp[n + k_] * scale), "valve": valve}
        out.hz = float(abs(np.angle(z)) / (2 * np.pi * self.Ts))
        key = (lambda nm: out.amplitudes[nm]["valve"] or 0.0) if any(r is not None for r in self.u_rows) else \
            (lambda nm: out.amplitudes[nm]["x_r"])
        out.actuator = max(self.names, key=key)
        k_ = self.names.index(out.actuator)
        out.G_at_cycle = complex(frequency_response(self.A0, self.B_r[k_], self.C_r[k_], 2 * np.pi * out.hz, self.Ts)[0])
        return out


def _lever(drive, q: float) -> float:
    """dẋ/dθ̇ of a hydraulic drive at q: its piston's lever (the reading with piston sensors, (E-38)),
    else a motor's gear ratio (E-54)."""
    reading = drive.kind.sensed(drive.params, True)
    return float(reading[1](q, 1.0)) if reading is not None else float(drive.params.ratio)


def predictions(analysis, points: dict) -> list[Prediction]:
    """(E-55) at every evaluated point of the closed-loop item ({where: PointResult}), its worse side."""
    case = analysis.case
    out = []
    for where, p in points.items():
        if not p.sides:
            continue
        res = p.worse
        contact = p.k is not None
        hb = HarmonicBalance(analysis, res.equilibrium, res.side, case.plane if contact else None,
                             case.k, case.hold if contact else case.start)
        try:
            out.append(hb.predict(where))
        except np.linalg.LinAlgError as err:
            out.append(Prediction(where, False, float("nan"), error=str(err)))
    return out
