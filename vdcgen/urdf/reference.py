"""Pinocchio's side of the import: its own model of the URDF (the reference), the map from spec
joint positions to its configuration, and the check that the imported spec's inverse dynamics
(the VDC recursion) equal `pinocchio.rnea` on that model."""
from __future__ import annotations

import math

import numpy as np

from ..errors import InternalError, SpecError


def pinocchio_model(text: str, file: str):
    """Pinocchio's own model of the URDF (the reference), without meshes.

    urdfdom prints its complaints to the C stderr; they are captured and the first one becomes
    the message of the SpecError.
    """
    import os
    import tempfile

    import pinocchio as pin
    with tempfile.TemporaryFile() as cap:
        try:
            saved = os.dup(2)
        except OSError:
            saved = None
        if saved is not None:
            os.dup2(cap.fileno(), 2)
        try:
            return pin.buildModelFromXML(text)
        except Exception as exc:   # pinocchio raises ValueError / RuntimeError with its parser's text
            err = exc
        finally:
            if saved is not None:
                os.dup2(saved, 2)
                os.close(saved)
        cap.seek(0)
        lines = [ln.strip() for ln in cap.read().decode(errors="replace").splitlines()]
    said = [ln[len("Error:"):].strip() for ln in lines if ln.startswith("Error:")]
    msg = said[0] if said else (str(err).strip().splitlines() or [type(err).__name__])[0]
    raise SpecError(file, "<document>", f"Pinocchio's URDF parser rejected it: {msg}",
                    "a URDF that pinocchio.buildModelFromXML accepts") from None


def urdf_configuration(pm, spec_joint_order: list[str], q, joint_names: dict):
    """Spec joint positions q → Pinocchio's q (continuous joints: cos, sin) and the index map.

    Returns (q_pin, idx_v): idx_v[k] is the spec index of Pinocchio's velocity index k.
    """
    spec_index = {n: i for i, n in enumerate(spec_joint_order)}
    q_pin = np.zeros(pm.nq)
    idx_v = np.zeros(pm.nv, dtype=int)
    for jid in range(1, pm.njoints):
        jm = pm.joints[jid]
        k = spec_index[joint_names[pm.names[jid]]]
        idx_v[jm.idx_v] = k
        if jm.nq == 2:
            q_pin[jm.idx_q:jm.idx_q + 2] = [math.cos(q[k]), math.sin(q[k])]
        elif jm.nq == 1:
            q_pin[jm.idx_q] = q[k]
        else:
            raise InternalError(f"unexpected Pinocchio joint {jm.shortname()} for '{pm.names[jid]}'")
    return q_pin, idx_v


def check_against_pinocchio(result, pm, n: int = 20, seed: int = 0) -> float:
    """Max relative error of the spec's VDC inverse dynamics against pinocchio.rnea on `pm`;
    `result` is an ImportResult (its YAML text, name and joint names)."""
    import pinocchio as pin

    from ..model import Model
    from ..spec import parse_spec
    model = Model(parse_spec(result.yaml, f"<import of {result.name}>"))
    data = pm.createData()
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(n):
        q, dq, ddq = rng.uniform(-2, 2, size=(3, model.n_dof))
        q_pin, idx = urdf_configuration(pm, model.joint_names, q, result.joint_names)
        tau_pin = pin.rnea(pm, data, q_pin, dq[idx], ddq[idx])
        tau = model.inverse_dynamics(q, dq, ddq)[idx]
        worst = max(worst, float(np.max(np.abs(tau - tau_pin)) / max(1.0, np.max(np.abs(tau_pin)))))
    return worst
