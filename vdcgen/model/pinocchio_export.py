"""The same machine as a Pinocchio model, built from the raw spec (not from the VDC objects).

Fixed joints are folded with Pinocchio's own appendBodyToJoint, so the merging of bodies into
objects is checked independently by the tests.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..spec import BASE, Spec
from ..dynamics.spatial import rpy_matrix


def _se3(origin) -> pin.SE3:
    return pin.SE3(rpy_matrix(origin.rpy), np.array(origin.xyz, dtype=float))


def _joint_model(jtype: str, axis):
    a = np.asarray(axis, dtype=float)
    unit = {(1.0, 0.0, 0.0): "X", (0.0, 1.0, 0.0): "Y", (0.0, 0.0, 1.0): "Z"}.get(tuple(np.round(a, 15)))
    if jtype == "revolute":
        return getattr(pin, f"JointModelR{unit}")() if unit else pin.JointModelRevoluteUnaligned(a)
    return getattr(pin, f"JointModelP{unit}")() if unit else pin.JointModelPrismaticUnaligned(a)


def to_pinocchio(spec: Spec) -> pin.Model:
    model = pin.Model()
    model.name = spec.name
    model.gravity = pin.Motion(np.array(spec.gravity, dtype=float), np.zeros(3))
    # where each body sits: (pinocchio joint id, placement of the body frame in that joint frame)
    at = {BASE: (0, pin.SE3.Identity())}
    for j in spec.joints:
        parent_id, parent_pose = at[j.parent]
        placement = parent_pose * _se3(j.origin)
        if j.type == "fixed":
            at[j.child] = (parent_id, placement)
        else:
            jid = model.addJoint(parent_id, _joint_model(j.type, j.axis), placement, j.name)
            if j.lower is not None:
                model.lowerPositionLimit[model.joints[jid].idx_q] = j.lower
                model.upperPositionLimit[model.joints[jid].idx_q] = j.upper
            at[j.child] = (jid, pin.SE3.Identity())
        b = spec.body(j.child)
        jid, pose = at[j.child]
        inertia = pin.Inertia(b.mass, np.array(b.com, dtype=float), np.array(b.inertia.matrix()))
        if jid != 0:
            model.appendBodyToJoint(jid, inertia, pose)
        model.addFrame(pin.Frame(b.name, jid, model.getFrameId(model.names[jid]) if jid else 0,
                                 pose, pin.FrameType.BODY))
    for f in spec.frames:
        jid, pose = at[f.body]
        model.addFrame(pin.Frame(f.name, jid, 0, pose * _se3(f.origin), pin.FrameType.OP_FRAME))
    return model
