"""The valve dither of `force: estimated_friction`, the period mean of the estimate and the
friction's dissipation read from the dither's response (E-63). CasADi (MX), elementwise.

The valves are dithered so that the tool moves along one task axis n (the spec's
`contact.dither.axis`, by default the most compliant one, the smallest K_d):

    u_i  += a d_i sin(2π k / N)        k = the sample count mod N, frequency 1 / (N Ts)
    d_i   = J_x,i w_i / max_l |J_x,l w_l|,   w = J⁺ e_n         each piston as the tool's motion along n

Over the last N samples (one period, newest first, j = 0 … N − 1):

    mean(s)   = (1/N) Σ_j s_j                               zero for every harmonic of 1 / (N Ts)
    S(s)      = Σ_j s_j exp(+i 2π j / N)                     the dither's harmonic (one DFT bin)
    D_n       = Re(S(Gf_n) conj S(χ̇_n)) / |S(χ̇_n)|²          the in-phase (dissipative) slope
    A_n       = 2 |S(χ̇_n)| / N                               the tool's dither speed along n

Inertia, gravity, the oil columns and the contact's stiffness act in quadrature with χ̇ and drop
out of D_n; what remains is the dissipation along n, mostly the pistons' friction (the contact's
tangential friction acts across n).
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

SLOPE_POWER_FLOOR = 1e-18   # |S(χ̇_n)|² [(m/s)²] below which no slope is read (a dither that does not move)


def dither_axis(spec) -> int:
    """The index, among the task axes, of the axis the dither moves the tool along: the spec's
    `contact.dither.axis`, else the most compliant linear one (smallest K_d diagonal)."""
    c = spec.contact
    if c.dither.axis is not None:
        return c.axes.index(c.dither.axis)
    K = np.diag(np.asarray(spec.impedance.K_d, float))
    linear = [i for i, a in enumerate(c.axes) if not a.startswith("r")]
    return min(linear, key=lambda i: K[i])


def dither_gate(tool_rate, speed: float):
    """g = exp(−(|mean χ̇|∞ / v_g)²): the dither's share, 1 while the tool stands, fading out as its
    speed over the last period exceeds v_g (the spec's dither.speed), where the pistons slide anyway   (E-63)"""
    return ca.exp(-(ca.mmax(ca.fabs(tool_rate)) / speed) ** 2)


def dither_command(k, amplitude, N: int):
    """a sin(2π k / N) at the sample count k   (E-63)"""
    return amplitude * ca.sin(2.0 * math.pi * k / N)


def dither_direction(piston_rates, tiny: float):
    """d = J_x w / max |J_x w|: the valves' share of the dither, from the pistons' rates J_x w for
    a unit tool speed along n (0 when no piston moves; `tiny`: the type's smallest normal)   (E-63)"""
    top = ca.mmax(ca.fabs(piston_rates))
    return ca.if_else(top > 0, piston_rates / ca.fmax(top, tiny), 0 * piston_rates)


def phase_index(phase, N: int):
    """The state's phase as a whole k in [0, N − 1], however corrupted the state (a NaN stays NaN:
    the step's STATE_NONFINITE)."""
    return ca.floor(ca.fmin(ca.fmax(phase, 0.0), N - 1.0))


def next_phase(k, N: int):
    """k + 1 mod N"""
    return ca.if_else(k + 1 >= N, 0.0, k + 1)


def window_samples(window, s, first, N: int):
    """([s, s_−1, …, s_−(N−1)], the next window): the window holds the N − 1 samples before s (s's
    size each), newest first; the first step fills it with s   (E-63)"""
    m = s.shape[0]
    past = [ca.if_else(first, s, window[i * m:(i + 1) * m]) for i in range(N - 1)]
    return [s] + past, ca.vertcat(s, *past[:-1])


def period_mean(samples):
    """(1/N) Σ_j s_j over one period   (E-63)"""
    return sum(samples[1:], samples[0]) / len(samples)


def _bin(samples):
    N = len(samples)
    c = sum(math.cos(2.0 * math.pi * j / N) * s for j, s in enumerate(samples))
    s_ = sum(math.sin(2.0 * math.pi * j / N) * s for j, s in enumerate(samples))
    return c, s_


def in_phase_slope(effort, rate):
    """(D, A): D = Re(S(effort) conj S(rate)) / |S(rate)|², 0 where |S(rate)|² is below
    SLOPE_POWER_FLOOR; A = 2 |S(rate)| / N, the rate's amplitude at the dither's frequency   (E-63)"""
    ec, es = _bin(effort)
    rc, rs = _bin(rate)
    power = rc * rc + rs * rs
    D = ca.if_else(power > SLOPE_POWER_FLOOR, (ec * rc + es * rs) / ca.fmax(power, SLOPE_POWER_FLOOR), 0.0)
    return D, 2.0 * ca.sqrt(power) / len(rate)
