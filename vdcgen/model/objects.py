"""From spec bodies and joints to VDC objects (rigid bodies) and the moving joints between them.

Bodies joined by fixed joints are merged into one object, expressed in the frame of the group's
root body (the parallel-axis theorem of vdcgen.dynamics.inertia). A moving joint's transform is
then taken from its parent *object* frame.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..spec import BASE, Spec
from ..spec.schema import Actuator
from ..dynamics import rigid_body
from ..dynamics.inertia import combine, moved
from ..dynamics.spatial import rpy_matrix


@dataclass(frozen=True)
class Pose:
    R: np.ndarray   # rotation of child coordinates into parent coordinates
    p: np.ndarray   # child origin in parent coordinates

    @staticmethod
    def identity() -> "Pose":
        return Pose(np.eye(3), np.zeros(3))

    @staticmethod
    def from_origin(origin) -> "Pose":
        return Pose(rpy_matrix(origin.rpy), np.array(origin.xyz, dtype=float))

    def __mul__(self, other: "Pose") -> "Pose":
        return Pose(self.R @ other.R, self.p + self.R @ other.p)


@dataclass(frozen=True)
class RigidObject:
    """A VDC object: one rigid body (possibly several spec bodies), frame {A} = its root body frame."""
    name: str
    bodies: tuple[str, ...]
    mass: float
    com: np.ndarray       # in {A}
    inertia: np.ndarray   # about the COM, axes of {A}

    @property
    def theta(self) -> np.ndarray:
        """θ_A (13), in the order of (E-3)."""
        return rigid_body.theta(self.mass, self.com, self.inertia)

    def regressor(self, omega, V_r, dV_r, g) -> np.ndarray:
        """Y_A(ω, V_r, dV_r, Ag), 6×13 (P-23)."""
        return np.array(rigid_body.regressor_function()(omega, V_r, dV_r, g))


@dataclass(frozen=True)
class MovingJoint:
    """A revolute or prismatic joint from a parent object (or base) to a child object."""
    name: str
    type: str
    index: int            # position in q
    parent: str           # object name or BASE
    child: str            # object name
    origin: Pose          # parent object frame → joint frame {T} (at q = 0)
    axis: np.ndarray      # unit axis in {T}
    lower: float | None
    upper: float | None
    actuator: Actuator | None


def build_objects(spec: Spec) -> tuple[tuple[RigidObject, ...], tuple[MovingJoint, ...], dict[str, tuple[str, Pose]]]:
    """Objects in tree order, moving joints in spec order, and each body's (object, pose in object)."""
    owner = {b: s.name for s in spec.subsystems for b in s.bodies}
    placement: dict[str, tuple[str, Pose]] = {BASE: (BASE, Pose.identity())}
    for j in spec.joints:   # spec order is parent-before-child (validated)
        if j.type == "fixed":
            obj, pose = placement[j.parent]
            placement[j.child] = (owner.get(j.child, BASE) if obj != BASE else BASE,
                                  pose * Pose.from_origin(j.origin))
        else:
            placement[j.child] = (owner[j.child], Pose.identity())
    objects = []
    for sub in spec.subsystems:
        members = []
        for bname in sub.bodies:
            b = spec.body(bname)
            _, pose = placement[bname]
            members.append(moved((b.mass, np.array(b.com), np.array(b.inertia.matrix())), pose.R, pose.p))
        m, com, I = combine(members)          # parallel-axis theorem about the combined COM
        objects.append(RigidObject(sub.name, sub.bodies, m, com, I))
    joints = []
    for j in spec.joints:
        if j.type == "fixed":
            continue
        pobj, ppose = placement[j.parent]
        joints.append(MovingJoint(j.name, j.type, len(joints), pobj, owner[j.child],
                                  ppose * Pose.from_origin(j.origin), np.array(j.axis, dtype=float),
                                  j.lower, j.upper, spec.actuator_of(j.name)))
    # objects in the order their joints appear (tree order)
    order = {jt.child: k for k, jt in enumerate(joints)}
    objects.sort(key=lambda o: order[o.name])
    return tuple(objects), tuple(joints), placement
