"""What the sensors of this machine can plausibly read: bounds derived from the spec, per sensor
and per axis, evaluated once in numpy when the controller is built and handed to the step as
runtime parameters (their defaults; docs/c-api.md, "Plausibility").

    pressures     p ∈ [−PRESSURE_OFFSET p_max, (1 + PRESSURE_OFFSET) p_max], p_max the relief   (E-40)
    piston rate   |ẋ| ≤ SAFETY c_max √(p_max − p_R) / min(A_a, A_b)                               (E-41)
    joint rate    |q̇| ≤ ẋ_max / |J_x(q)| on a cylinder (at the step's pose), else limits.velocity
    pressure rate |ṗ| ≤ SAFETY β (Q_max + A_a ẋ_max) / min(V_a0, V_b0)                            (E-42)
    position      q within its limits ± POSITION_MARGIN of the range; |Δq| ≤ q̇_max Ts per sample
    contact force |f_i| ≤ SAFETY × the largest force the actuators balance along axis i          (E-43)
    force rate    |ḟ_i| ≤ k_max Σ_j |J_ij(q)| q̇_max,j(q), k_max of contact.stiffness_range: the
                  contact's stiffness times the tool's top speed along i at the step's pose       (E-43)

A rate bound applies between a sample and the last good one k samples before: |s − s_held| ≤
rate · k Ts (vdcgen.controller.supervision). SAFETY covers what the spec does not know exactly
(the valve's real flow coefficient, sensor noise); it is the one factor, and docs/equations.md
states it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


SAFETY = 1.25              # over the physics: the valve's real flow and the sensors' noise
PRESSURE_OFFSET = 0.02     # × p_max: a transmitter's offset and noise, below 0 and above the relief
POSITION_MARGIN = 0.02     # × the joint's range (the stroke for a piston reading), beyond either limit
UNDECLARED_RATE = 10.0     # rad/s or m/s: a joint with neither a cylinder nor limits.velocity
LEVER_SHARE = 0.05         # a joint whose |J_ij| is below this share of the row's largest does not bound f_i
POSES = 256                # poses sampled inside the joint limits for the workspace maxima
SEED = 0


@dataclass(frozen=True)
class SensorBounds:
    """The defaults of the plausibility parameter blocks (vdcgen.controller.params)."""
    q_lo: np.ndarray         # n, the q input's units (piston x on a cylinder joint with joint_sensors: pistons)
    q_hi: np.ndarray
    rate: np.ndarray         # n: |rate| bound; a cylinder joint's is its piston's [m/s]
    p_lo: np.ndarray         # per cylinder, Pa
    p_hi: np.ndarray
    p_rate: np.ndarray       # Pa/s
    f_max: np.ndarray        # per task axis, N or N m
    f_stiffness: np.ndarray  # per task axis, N/m (N m/rad): k_max of the force's rate bound


def piston_rate_bound(h) -> float:
    """ẋ_max: the widest edge at the relief's pressure drop, into the smaller area   (E-41)"""
    v = h.valve
    c_max = max(v.cp1, v.cn1, v.cp2, v.cn2)
    return SAFETY * c_max * math.sqrt(h.p_max - h.p_return) / min(h.Aa, h.Ab)


def pressure_rate_bound(h) -> float:
    """ṗ_max of (E-16) at full flow and full piston speed in the smallest chamber   (E-42)"""
    v = h.valve
    Q_max = max(v.cp1, v.cn1, v.cp2, v.cn2) * math.sqrt(h.p_max - h.p_return)
    return SAFETY * h.beta * (Q_max + h.Aa * piston_rate_bound(h)) / min(h.Va0, h.Vb0)


def _kind(j):
    from .actuators import of     # the kinds import this module's bounds
    return of(j)


def _poses(model) -> np.ndarray:
    rng = np.random.default_rng(SEED)
    lo = np.array([j.lower if j.lower is not None else -math.pi for j in model.joints])
    hi = np.array([j.upper if j.upper is not None else math.pi for j in model.joints])
    return lo + (hi - lo) * rng.random((POSES, len(lo)))


def joint_rate_bounds(model, Q) -> np.ndarray:
    """q̇_max,j at the poses Q (poses × n): the joint's actuator's bound from its rate default
    (a revolute cylinder's ẋ_max / |J_x(q)|, a motor's, limits.velocity with SAFETY on it or
    UNDECLARED_RATE for an ideal actuator). The step evaluates the same at its own pose."""
    Q = np.atleast_2d(Q)
    out = np.empty_like(Q, dtype=float)
    for j in model.joints:
        k = _kind(j)
        out[:, j.index] = k.joint_rate(j.actuator, j, Q[:, j.index], k.rate_default(j.actuator, j, model.spec))
    return out


def effort_bounds(model, Q) -> np.ndarray:
    """τ_max,j at the poses Q: each actuator's largest joint effort (a cylinder's relief force
    through J_x, an ideal actuator's effort limit or inf)."""
    Q = np.atleast_2d(Q)
    out = np.empty_like(Q, dtype=float)
    for j in model.joints:
        out[:, j.index] = _kind(j).effort_bound(j.actuator, j, Q[:, j.index])
    return out


def force_bound(model) -> np.ndarray:
    """f_max per task axis over POSES poses inside the joint limits   (E-43)

    Along axis i alone, J_iᵀ f_i = τ − g, so |f_i| ≤ (τ_max,j + |g_j|) / |J_ij| for every joint j
    with a lever on it (|J_ij| at least LEVER_SHARE of the row's largest); the least of these at a
    pose, the largest over the poses, × SAFETY."""
    from .impedance import AXES
    spec = model.spec
    rows = [AXES.index(a) for a in spec.contact.axes]
    Q = _poses(model)
    _, jac = model.frame_functions(spec.contact.frame)
    J = np.array(jac.map(POSES)(Q.T)).reshape(6, POSES, model.n_dof)[rows]   # axis, pose, joint
    Z = np.zeros_like(Q.T)
    g = np.abs(np.array(model.inverse_dynamics_function.map(POSES)(Q.T, Z, Z))).T            # pose, joint
    tau = effort_bounds(model, Q) + g
    a = np.abs(J)
    lever_ok = a >= LEVER_SHARE * a.max(axis=2, keepdims=True)
    cap = np.where(lever_ok & (a > 0), tau[None] / np.where(a > 0, a, 1.0), np.inf).min(axis=2)
    cap = np.where(np.isfinite(cap), cap, 0.0)
    return SAFETY * cap.max(axis=1)


def contact_stiffness_bound(model) -> np.ndarray:
    """k_max per task axis for the force's rate bound |ḟ_i| ≤ k_max,i Σ_j |J_ij| q̇_max,j   (E-43):
    contact.stiffness_range's k_max on a linear axis [N/m]; on a rotational one k_max · (1 m)²
    [N m/rad], a contact of that stiffness on a lever of 1 m."""
    k = model.spec.contact.stiffness_range[1]
    return np.array([k * 1.0 if a.startswith("r") else k for a in model.spec.contact.axes])


def sensor_bounds(model) -> SensorBounds:
    """Every plausibility bound of the machine (the module docstring); computed once per model
    (the workspace maxima sample 256 poses)."""
    kept = model.__dict__.get("_sensor_bounds")
    if kept is None:
        kept = model.__dict__["_sensor_bounds"] = _sensor_bounds(model)
    return kept


def _sensor_bounds(model) -> SensorBounds:
    spec = model.spec
    pistons = spec.control.joint_sensors == "pistons"
    q_lo, q_hi, rate, pressures = [], [], [], []
    for j in model.joints:
        k, a = _kind(j), j.actuator
        reading = k.reading_range(a, j) if pistons else None
        if reading is not None:
            lo, hi = reading
        else:
            lo = j.lower if j.lower is not None else -1e6
            hi = j.upper if j.upper is not None else 1e6
        m = POSITION_MARGIN * (hi - lo)
        q_lo.append(lo - m)
        q_hi.append(hi + m)
        rate.append(k.rate_default(a, j, spec))
        if a.pressures:
            pressures.append(k.pressure_bounds(a))
    p = np.array(pressures, float).reshape(-1, 3).T
    return SensorBounds(np.array(q_lo), np.array(q_hi), np.array(rate), p[0], p[1], p[2], force_bound(model),
                        contact_stiffness_bound(model))


def slew_bounds(model) -> dict[str, float]:
    """The command slew limit per actuator that has one (joint name → units of u per second):
    a valve's 2π f_spool (a command faster than the spool's bandwidth only excites it); an ideal
    actuator with an effort limit and a lag τ: limit / max(τ, Ts); none without an effort limit."""
    out = {}
    for j in model.joints:
        s = _kind(j).slew(j.actuator, model.spec.sample_time)
        if s is not None:
            out[j.name] = s
    return out


def slew_floors(model) -> dict[str, float]:
    """The least slew limit a runtime parameter may set, per actuator that has one: full scale (1)
    per second for a valve, the effort limit per second for an ideal actuator; a slower limit
    would hold a valve where it is while the law asks for the opposite."""
    return {j.name: _kind(j).slew_floor(j.actuator) for j in model.joints if j.name in slew_bounds(model)}
