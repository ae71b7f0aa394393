"""A scenario's joint-space path: a finite Fourier series per controlled joint (`vdcgen excite`).

    path:
      joints:                     # instead of a list of task-space segments
        period: 10.0              # T [s]: the fundamental ω_f = 2π / T
        cycles: 1                 # the series is driven this many periods, then held
        q0: [0.6, -1.6]           # per joint [rad or m]
        a: [[...], [...]]         # per joint, per harmonic k = 1..N [rad/s or m/s]
        b: [[...], [...]]

    q_i(t)  = q0_i + Σ_k (a_ik / (ω_f k)) sin(ω_f k t) − (b_ik / (ω_f k)) cos(ω_f k t)     (E-67)
    q̇_i(t)  = Σ_k a_ik cos(ω_f k t) + b_ik sin(ω_f k t)
    q̈_i(t)  = Σ_k ω_f k (b_ik cos(ω_f k t) − a_ik sin(ω_f k t))

The controller tracks a task path, so the scenario's χ_d is the joint path through the plant's own
forward kinematics (Pinocchio, as the start pose is found): χ_d = χ(q(t)), χ̇_d = J q̇ and
χ̈_d = J q̈ + J̇ q̇ of the task frame ({G}'s classical acceleration; on rotational axes ω and ω̇
as vdcgen.sim.path carries them). A machine whose task has as many axes as it has controlled
joints follows q(t) itself; a redundant one follows χ_d with its own null-space motion. A rig
can play q(t) from the coefficients directly. The series holds still at t = 0 when Σ_k a_ik = 0
and Σ_k k b_ik = 0 (`vdcgen excite` writes it so): the machine starts at rest at `start`, which
must be χ(q(0)) (vdcgen.sim.preflight checks it).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

KEYS = ["period", "cycles", "q0", "a", "b"]
MAX_HARMONICS = 50
MAX_CYCLES = 100


@dataclass(frozen=True)
class FourierPath:
    period: float
    q0: np.ndarray            # n
    a: np.ndarray             # n × N
    b: np.ndarray             # n × N
    cycles: int = 1

    @property
    def omega(self) -> float:
        return 2.0 * np.pi / self.period

    @property
    def duration(self) -> float:
        return self.cycles * self.period

    @property
    def harmonics(self) -> int:
        return self.a.shape[1]

    def series(self, t):
        """q, q̇, q̈ at every time of t → three (len(t), n) arrays (E-67); before 0 and after the
        last cycle the pose at t = 0 (the series' rest), with q̇ = q̈ = 0."""
        t = np.atleast_1d(np.asarray(t, float))
        on = (t >= 0.0) & (t <= self.duration)
        P0, P1, P2 = basis(np.where(on, t, 0.0), self.omega, self.harmonics)
        x = coefficients(self.q0, self.a, self.b)                # n × (2N + 1)
        q, dq, ddq = P0 @ x.T, P1 @ x.T, P2 @ x.T
        dq[~on], ddq[~on] = 0.0, 0.0
        return q, dq, ddq


def coefficients(q0, a, b) -> np.ndarray:
    """x_i = [q0_i, a_i1..a_iN, b_i1..b_iN] per joint (rows)."""
    return np.hstack([np.asarray(q0, float)[:, None], np.asarray(a, float), np.asarray(b, float)])


def basis(t, omega: float, N: int):
    """Φ0, Φ1, Φ2 (len(t) × (2N + 1)) with q_i = Φ0 x_i, q̇_i = Φ1 x_i, q̈_i = Φ2 x_i (E-67)."""
    t = np.atleast_1d(np.asarray(t, float))
    w = omega * np.arange(1, N + 1)
    s, c = np.sin(np.outer(t, w)), np.cos(np.outer(t, w))
    one, zero = np.ones((len(t), 1)), np.zeros((len(t), 1))
    return (np.hstack([one, s / w, -c / w]), np.hstack([zero, c, s]), np.hstack([zero, -w * s, w * c]))


def parse(node, max_duration: float) -> FourierPath:
    """`path: {joints: ...}` (the module docstring); errors at the key and its line."""
    node.mapping(KEYS)
    period = node.get("period").number(positive=True, unit="s", hi=max_duration)
    cycles_node = node.get("cycles", 1)
    cycles = cycles_node.number(lo=1, hi=MAX_CYCLES)
    if cycles != int(cycles):
        raise cycles_node.error(f"is {cycles:g}", f"a whole number from 1 to {MAX_CYCLES}")
    if cycles * period > max_duration:
        raise cycles_node.error(f"{int(cycles)} × {period:g} s is more than {max_duration:g} s",
                                f"a path of at most {max_duration:g} s")
    q0 = np.array(node.get("q0").vector(unit="rad or m"))
    rows = {}
    for key in ("a", "b"):
        items = node.get(key).items()
        if len(items) != len(q0):
            raise node.get(key).error(f"has {len(items)} rows, but q0 has {len(q0)} joints",
                                      f"{len(q0)} rows, one per controlled joint")
        rows[key] = [it.vector(unit="rad/s or m/s") for it in items]
        sizes = {len(r) for r in rows[key]}
        if len(sizes) != 1 or not 1 <= sizes.pop() <= MAX_HARMONICS:
            raise node.get(key).error(f"has rows of {sorted({len(r) for r in rows[key]})} harmonics",
                                      f"rows of one length, 1 to {MAX_HARMONICS} harmonics")
    a, b = np.array(rows["a"], float), np.array(rows["b"], float)
    if a.shape != b.shape:
        raise node.get("b").error(f"has {b.shape[1]} harmonics per joint, 'a' has {a.shape[1]}", "as many as 'a'")
    return FourierPath(float(period), q0, a, b, int(cycles))


class TaskReference:
    """χ_d, χ̇_d, χ̈_d of a FourierPath through the plant's kinematics (the module docstring)."""

    def __init__(self, path: FourierPath, plant, q_rest, axes):
        import pinocchio as pin

        from ..controller.impedance import AXES
        from .path import rotational_axes, task_coordinates
        self.path, self.plant, self.axes = path, plant, tuple(axes)
        self._pin, self._task, self._rot = pin, task_coordinates, rotational_axes(axes)
        self.rows = [AXES.index(a) for a in self.axes]
        self.q_rest = np.array(q_rest, float)

    def joints(self, q_controlled) -> np.ndarray:
        """The plant's q: the controlled joints as given, the passive ones at rest (below {G})."""
        q = np.tile(self.q_rest, (len(q_controlled), 1))
        q[:, self.plant.controlled] = q_controlled
        return q

    def series(self, t):
        pin, pl = self._pin, self.plant
        qc, dqc, ddqc = self.path.series(t)
        Q, dQ, ddQ = (self.joints(x) for x in (qc, dqc, ddqc))
        dQ[:, pl.passive], ddQ[:, pl.passive] = 0.0, 0.0
        m = len(self.axes)
        chi, dchi, ddchi = np.zeros((len(Q), m)), np.zeros((len(Q), m)), np.zeros((len(Q), m))
        frame = pin.LOCAL_WORLD_ALIGNED
        for k, (q, dq, ddq) in enumerate(zip(Q, dQ, ddQ)):
            pin.forwardKinematics(pl.pin, pl.data, q, dq, ddq)
            M = pin.updateFramePlacement(pl.pin, pl.data, pl.fid)
            v = pin.getFrameVelocity(pl.pin, pl.data, pl.fid, frame).vector
            acc = pin.getFrameClassicalAcceleration(pl.pin, pl.data, pl.fid, frame).vector
            chi[k] = self._task(self.axes, M.translation, M.rotation)
            dchi[k], ddchi[k] = v[self.rows], acc[self.rows]
        return chi, dchi, ddchi
