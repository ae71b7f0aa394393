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
