"""The VDC model of one machine: objects, open chains, VCPs, the graph and its functions."""
from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

from ..errors import shown
from ..spec import BASE, Spec
from ..dynamics import rigid_body
from ..dynamics.kinematics import frame_kinematics_function
from ..dynamics.recursion import Recursion, vcp_transform_function
from .graph import Graph, build_graph
from .objects import RigidObject, build_objects
from .passive import controlled_spec, passive_joints


class Model:
    """Built from a validated Spec. Numeric methods take and return numpy arrays.

    Joint order is the spec's order of moving joints; τ holds torques (N m) for revolute and
    forces (N) for prismatic joints.
    """

    def __init__(self, spec: Spec, whole: bool = False):
        """The controller's model of the machine: its passive subtrees lumped at their pivots
        (vdcgen.model.passive); `whole`: every joint, as the plant simulates it."""
        self.machine_spec = spec
        if not whole:
            spec = controlled_spec(spec)
        self.spec = spec
        self.objects, self.joints, self._placement = build_objects(spec)
        self.contact_object = None
        if spec.contact is not None:
            self.contact_object, _ = self.frame_in_object(spec.contact.frame)
        self.graph: Graph = build_graph(self.objects, self.joints, self.contact_object,
                                        spec.contact.frame if spec.contact else None)
        self.recursion = Recursion(self.objects, self.joints, spec.gravity)
        check_finite_dynamics(self)

    # ---------------------------------------------------------- structure
    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def n_dof(self) -> int:
        return len(self.joints)

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.joints]

    def body(self, name: str) -> RigidObject:
        """The VDC object with this name (a subsystem name, or any spec body it contains)."""
        for o in self.objects:
            if o.name == name or name in o.bodies:
                return o
        raise KeyError(f"no object or body named '{name}'")

    def frame_in_object(self, frame: str):
        """(object name, pose of the frame in that object's frame {A})."""
        f = self.spec.frame(frame)
        obj, pose = self._placement[f.body]
        from .objects import Pose
        return obj, pose * Pose.from_origin(f.origin)

    # ---------------------------------------------------------- functions
    @cached_property
    def inverse_dynamics_function(self) -> ca.Function:
        return self.recursion.inverse_dynamics()

    def inverse_dynamics(self, q, dq, ddq) -> np.ndarray:
        """τ = VDC forward/backward recursion with V_r = V, θ̂ = θ, (E-7), (E-8)."""
        q, dq, ddq = (np.asarray(v, dtype=float).reshape(self.n_dof) for v in (q, dq, ddq))
        return np.array(self.inverse_dynamics_function(q, dq, ddq)).ravel()

    def frame_functions(self, frame: str):
        obj, pose = self.frame_in_object(frame)
        return frame_kinematics_function(self.joints, self.n_dof, obj, pose, frame)

    def forward_kinematics(self, frame: str, q):
        fk, _ = self.frame_functions(frame)
        p, R = fk(np.asarray(q, dtype=float))
        return np.array(p).ravel(), np.array(R)

    def jacobian(self, frame: str, q) -> np.ndarray:
        _, jac = self.frame_functions(frame)
        return np.array(jac(np.asarray(q, dtype=float)))

    def vcp_transform(self, vcp: str, q) -> np.ndarray:
        """The U matrix of a VCP, (P-1), (P-2): parent object frame → VCP frame at pose q."""
        for j in self.joints:
            if vcp == f"B_{j.name}":
                return np.array(vcp_transform_function(j)(float(np.asarray(q)[j.index])))
            if vcp == f"T_{j.name}":
                from ..dynamics.spatial import U
                return U(j.origin.R, j.origin.p)
        raise KeyError(f"no VCP named '{vcp}'")

    def body_matrices(self, name: str):
        """Numeric M_A, C_A(ω), G_A(g) of an object, as CasADi functions of ω and g."""
        o = self.body(name)
        M, C, G, w, g = rigid_body.body_matrices(o.mass, o.com, o.inertia)
        return (ca.Function(f"{o.name}_M", [], [M], [], ["M"]),
                ca.Function(f"{o.name}_C", [w], [C], ["omega"], ["C"]),
                ca.Function(f"{o.name}_G", [g], [G], ["g"], ["G"]))

    def to_pinocchio(self):
        from .pinocchio_export import to_pinocchio
        return to_pinocchio(self.spec)

    # ---------------------------------------------------------- reporting
    def summary_data(self) -> dict:
        """The summary as plain data (vdcgen validate --json)."""
        s = self.spec
        return {"name": s.name, "file": s.file, "sha256": s.source_sha256, "sample_time_s": s.sample_time,
                "n_dof": self.n_dof, "bodies": [b.name for b in s.bodies],
                "joints": [{"name": j.name, "index": j.index, "type": j.type, "parent": j.parent, "child": j.child,
                            "limits": None if j.lower is None else [j.lower, j.upper],
                            "actuator": None if j.actuator is None else {"name": j.actuator.name,
                                                                         "type": j.actuator.type}}
                           for j in self.joints],
                "objects": [{"name": o.name, "bodies": list(o.bodies), "mass_kg": float(o.mass)} for o in self.objects],
                "passive_joints": [j.name for j in passive_joints(self.machine_spec)],
                "vcps": len(self.graph.vcps),
                "contact": None if s.contact is None else {"frame": s.contact.frame, "axes": list(s.contact.axes),
                                                           "force": s.contact.force}}

    def summary(self) -> str:
        s = self.spec
        lines = [f"{s.name}: {len(s.bodies)} bodies, {self.n_dof} moving joints, "
                 f"{len(self.objects)} objects, {len(self.graph.vcps)} VCPs, Ts = {s.sample_time * 1e3:g} ms",
                 "bodies:"]
        for b in s.bodies:
            lines.append(f"  {b.name:<14} m = {b.mass:g} kg, com = {list(b.com)}")
        lines.append("joints (q order):")
        for j in self.joints:
            a = j.actuator
            act = f"{a.name} ({a.type})" if a else "unactuated"
            lim = f"[{j.lower:g}, {j.upper:g}]" if j.lower is not None else "unlimited"
            lines.append(f"  q[{j.index}] {j.name:<10} {j.type:<9} {j.parent} → {j.child}, "
                         f"axis {np.round(j.axis, 4).tolist()}, limits {lim}, {act}")
        fixed = [j for j in s.joints if j.type == "fixed"]
        for j in fixed:
            lines.append(f"  fixed  {j.name:<10} {j.parent} → {j.child} (merged)")
        for j in passive_joints(self.machine_spec):
            lines.append(f"  passive {j.name:<9} {j.type:<9} {j.parent} → {j.child}, damping {j.damping:g}: the plant "
                         "swings it; the controller sees its subtree's mass at the first passive pivot")
        lines.append("subsystems:")
        for o in self.objects:
            lines.append(f"  {o.name:<14} object of {', '.join(o.bodies)}: m = {o.mass:g} kg, "
                         f"com = {np.round(o.com, 4).tolist()}")
        for j in self.joints:
            lines.append(f"  chain_{j.name:<8} open chain: joint {j.name}"
                         + (f" + {j.actuator.name}" if j.actuator else ""))
        if s.contact:
            lines.append(f"contact: frame {{{s.contact.frame}}} on {self.contact_object}, axes "
                         f"{', '.join(s.contact.axes)}, force {s.contact.force}")
        lines.append("simple oriented graph:")
        lines.append(self.graph.to_text())
        return "\n".join(lines)


# -------------------------------------------------------------- derived quantities are finite
MAX_DERIVED = 1e100     # inputs are within ±1e15; a θ or τ beyond this is an overflow in waiting

def sample_state(model: Model):
    """(q, q̇, q̈) at which the model is checked: mid-range joints (0 without limits), rates 1."""
    q = np.array([0.5 * (j.lower + j.upper) if j.lower is not None else 0.0 for j in model.joints])
    return q, np.ones(model.n_dof), np.ones(model.n_dof)


def _finite(x) -> bool:
    """Finite with headroom: |x| <= MAX_DERIVED, so later products (M⁻¹, gains, C code) stay finite."""
    return bool(np.all(np.abs(np.asarray(x, float)) <= MAX_DERIVED))


def check_finite_dynamics(model: Model) -> None:
    """θ of every object and the inverse dynamics at `sample_state` are finite, with headroom.
    Every spec number is within ±1e15 (vdcgen.guards), so a parsed spec passes; this catches what
    overflows anyway (a Spec built in Python, extreme values combined) before anything is emitted."""
    for o in model.objects:
        if not _finite(o.theta):
            raise _overflow(model.spec, f"θ of object {o.name} is beyond ±{MAX_DERIVED:g} "
                            f"({shown(o.theta.tolist())})", o.bodies)
    q, dq, ddq = sample_state(model)
    tau = model.inverse_dynamics(q, dq, ddq)
    if not _finite(tau):
        raise _overflow(model.spec, f"the inverse dynamics at mid-range q, q̇ = q̈ = 1 are beyond "
                        f"±{MAX_DERIVED:g} (τ = {shown(tau.tolist())})", [b.name for b in model.spec.bodies])


def _overflow(spec: Spec, problem: str, bodies):
    """The error names the largest-magnitude mass, COM or inertia entry of `bodies`: the likely cause."""
    candidates = []
    for i, b in enumerate(spec.bodies):
        if b.name in bodies:
            candidates.append((abs(b.mass), f"bodies[{i}].mass"))
            candidates += [(abs(c), f"bodies[{i}].com[{k}]") for k, c in enumerate(b.com)]
            candidates += [(abs(getattr(b.inertia, k)), f"bodies[{i}].inertia.{k}")
                           for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")]
    size, path = max(candidates, key=lambda c: (c[0] if np.isfinite(c[0]) else np.inf))
    return spec.error(path, problem, "masses, lengths and inertias whose products stay finite",
                      f"the largest of them is {path} = {size:g}")
