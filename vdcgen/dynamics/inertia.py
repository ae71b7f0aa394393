"""Mass properties of rigid bodies, defined once: a body seen from another frame, welded bodies
combined into one (the parallel-axis theorem), and the physical validity of an inertia tensor.

A body's mass properties are `(m, c, I)`: mass, centre of mass and inertia about the centre of
mass, both in the axes of one frame (the URDF convention of (P-17)). The model merges the
bodies on fixed joints into one VDC object with `moved` and `combine`, the URDF importer merges
links over fixed joints the same way, and the spec parser and the importer reject the same
tensors through `inertia_problem`.
"""
from __future__ import annotations

from typing import Iterable

import numpy as np

MassProperties = tuple[float, np.ndarray, np.ndarray]     # (m, c, I about c), one frame's axes

PD_TOLERANCE = 1e-12          # smallest eigenvalue > PD_TOLERANCE · max(1, largest)
TRIANGLE_TOLERANCE = 1e-9     # I1 + I2 >= I3 (1 − TRIANGLE_TOLERANCE)


def moved(body: MassProperties, R, p) -> MassProperties:
    """The body in a frame in which the body's own frame has rotation R and origin p:
    (m, p + R c, R I Rᵀ)."""
    m, c, I = body
    return m, p + R @ c, R @ I @ R.T


def combine(bodies: Iterable[MassProperties]) -> MassProperties:
    """Bodies welded together, each (m, c, I) in the same frame, as the one body they form:

        m = Σ mᵢ,   c = Σ mᵢ cᵢ / m,   I = Σ Iᵢ + mᵢ (|dᵢ|² 1 − dᵢ dᵢᵀ),   dᵢ = cᵢ − c

    (the parallel-axis theorem about the common centre of mass). Massless bodies only: (0, 0, 0).
    """
    bodies = list(bodies)
    m = sum(b[0] for b in bodies)
    if m <= 0:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    c = sum(b[0] * b[1] for b in bodies) / m
    I = np.zeros((3, 3))
    for mi, ci, Ii in bodies:
        d = ci - c
        I += Ii + mi * (d @ d * np.eye(3) - np.outer(d, d))
    return m, c, I


def inertia_problem(I) -> tuple[str, str] | None:
    """What makes I (about the centre of mass) unphysical, and what is expected; None if it is
    a rigid body's: positive-definite, and its principal moments I1 <= I2 <= I3 satisfy the
    triangle inequality I1 + I2 >= I3. The tensor is symmetrised first."""
    A = np.asarray(I, dtype=float)
    eig = np.linalg.eigvalsh(0.5 * (A + A.T))
    if eig.min() <= PD_TOLERANCE * max(1.0, eig.max()):
        return (f"inertia tensor is not positive-definite (eigenvalues {', '.join(f'{e:.4g}' for e in eig)})",
                "a symmetric positive-definite tensor about the COM")
    a, b, c = sorted(eig)
    if a + b < c * (1 - TRIANGLE_TOLERANCE):
        return (f"principal moments {a:.4g}, {b:.4g}, {c:.4g} break the triangle inequality "
                f"({a:.4g} + {b:.4g} < {c:.4g})", "I1 + I2 >= I3 for a physical rigid body")
    return None
