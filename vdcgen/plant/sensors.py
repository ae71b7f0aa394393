"""Sensors: joint encoders (quantisation) and chamber-pressure transmitters (noise, range clamp).

Encoder. The reference rig's joint encoders resolve less than 1.2e-3 mm of piston travel. A
joint encoder has a fixed angular step, so the plant picks the step from the largest lever
over the joint range:  Δθ = Δx / max|J_x(θ)|,  which keeps the piston-travel equivalent at or
below Δx everywhere. Readings are  θ_meas = Δθ · round(θ / Δθ)  (error ≤ Δθ/2, no noise).

A joint driven by an ideal actuator has an encoder of `joint_resolution` (≈ 2π / 2²⁰ rad, a
20-bit absolute encoder; a prismatic one reads `piston_resolution`).

Pressure transmitter. p_meas = clip(p + N(0, σ²), 0, full scale) with σ = 0.1 % of the 25 MPa
full scale = 25 kPa. The noise comes from a numpy Generator the caller owns (`make_rng(seed)`),
so a run is reproducible from its seed and independent of any other random stream.

Transmitter bandwidth. With `pressure_bandwidth` f_p > 0 [Hz] the transmitter is a first-order
lag on the pressure, τ ṗ_out = p − p_out with τ = 1/(2π f_p), before the noise (the noise is the
output's, its level the datasheet's). The loop samples it at Ts; between two samples the pressure
is taken to move linearly, so the lag is advanced by its exact solution for a ramp input:

    a = exp(−Ts/τ),   c = 1 − (τ/Ts)(1 − a)
    p_out,k = a p_out,k−1 + (1 − a − c) p_k−1 + c p_k

(c → 1 as τ → 0: the reading is the pressure; the default 0 is that ideal transmitter). It starts
at rest, p_out,0 = p_0. The rig's transmitters have no stated bandwidth; 0 keeps them ideal.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .linkage import CylinderMounts, mechanism


@dataclass(frozen=True)
class SensorParams:
    piston_resolution: float = 1.2e-6      # m of piston travel per encoder count (upper bound)
    joint_resolution: float = 6.0e-6       # rad per count of an ideal actuator's joint encoder (20 bits)
    pressure_full_scale: float = 25.0e6    # Pa, transmitter span 0 … full scale
    pressure_noise: float = 1.0e-3         # 1σ noise as a fraction of full scale
    pressure_bandwidth: float = 0.0        # Hz, first-order lag of the transmitter (0: none, ideal)
    seed: int = 0                          # default seed of the sensor noise stream

    @property
    def pressure_sigma(self) -> float:
        return self.pressure_noise * self.pressure_full_scale


def make_rng(seed: int) -> np.random.Generator:
    """The seeded generator of the sensor noise."""
    return np.random.default_rng(seed)


def quantiser(step):
    """q(value, out=None) → step · round(value/step), where step ≤ 0 means no quantisation; the
    path chosen once for these steps (the simulation loop calls it every sample). With `out`, the
    result is written there."""
    step = np.asarray(step, dtype=float)
    if step.size and step.min() > 0.0:                      # the same numbers, without the selection
        def q(value, out=None):
            if out is None:
                return np.asarray(step * np.round(np.asarray(value, dtype=float) / step))
            np.divide(value, step, out=out)
            return np.multiply(step, np.rint(out, out=out), out=out)
        return q
    positive, safe = step > 0.0, np.where(step > 0.0, step, 1.0)

    def q(value, out=None):
        value = np.asarray(value, dtype=float)
        result = np.where(positive, safe * np.round(value / safe), value)
        if out is None:
            return result
        out[...] = result
        return out
    return q


def quantise(value, step):
    """step · round(value/step); step ≤ 0 means no quantisation (quantiser)."""
    return quantiser(step)(value)


def encoder_step(k: CylinderMounts, lower: float, upper: float, piston_resolution: float,
                 samples: int = 721) -> float:
    """Angular step Δθ = Δx / max|J_x| over [lower, upper] (prismatic: Δx / |sign|)."""
    thetas = np.linspace(lower, upper, samples)
    return float(piston_resolution / np.max(np.abs(mechanism(k).lever(k, thetas))))


def encoder_reading(theta, step):
    """Quantised joint angle (or position)."""
    return quantise(theta, step)


def pressure_reading(s: SensorParams, p, rng: np.random.Generator):
    """Noisy, range-clamped transmitter reading of pressure(s) p [Pa]."""
    p = np.asarray(p, dtype=float)
    return noisy_pressure_reading(s, p, pressure_noise(s, p.shape, rng))


def pressure_noise(s: SensorParams, shape, rng: np.random.Generator) -> np.ndarray:
    """The transmitters' noise N(0, σ²) of readings of this shape; drawn for many samples at once
    (shape (samples, ...)) it is the same numbers, in the same order, as one draw per sample."""
    return rng.normal(0.0, s.pressure_sigma, size=shape)


def noisy_pressure_reading(s: SensorParams, p, noise, out=None):
    """The transmitter reading of pressure(s) p [Pa] with the given noise, clamped to its range
    (with `out`, written there)."""
    return np.add(p, noise, out=out).clip(0.0, s.pressure_full_scale, out=out)


def pressure_lag(s: SensorParams, Ts: float):
    """lag(p, out) → the transmitters' lagged readings of the pressures p at this sample (module
    docstring: the first-order lag advanced exactly over a ramp between samples), written into
    `out`; the first call returns p itself (the lag at rest). None when the bandwidth is 0."""
    if s.pressure_bandwidth <= 0.0:
        return None
    a, c = lag_coefficients(s.pressure_bandwidth, Ts)
    last: list = []                                    # [p_out,k−1, p_k−1] once started

    def lag(p, out):
        p = np.asarray(p, dtype=float)
        if not last:
            last.extend([p.copy(), p.copy()])
        else:
            y_prev, p_prev = last
            y_prev *= a
            y_prev += (1.0 - a - c) * p_prev + c * p
            p_prev[...] = p
        out[...] = last[0]
        return out
    return lag


def lag_coefficients(bandwidth: float, Ts: float) -> tuple[float, float]:
    """(a, c) of the ramp-invariant first-order lag of `bandwidth` [Hz] at the sample time Ts."""
    r = 2.0 * np.pi * bandwidth * Ts                    # Ts / τ
    return float(np.exp(-r)), float(1.0 + np.expm1(-r) / r)     # expm1: c ≈ r/2 for a slow lag
