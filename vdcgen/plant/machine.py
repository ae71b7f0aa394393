"""The simulated machine in Python: rigid body by Pinocchio (ABA), its actuators (every kind of
vdcgen.plant.actuators: hydraulic cylinders, hydraulic motors, ideal sources), end stops, contact.

State y (vdcgen.plant.layout) = [θ (n), θ̇ (n), each actuator's state in joint order]. The derivative:

    τ, ż      = joint_efforts(θ, θ̇, z, u)           each actuator by its kind: cylinder (E-38),
                                                    (E-13)-(E-18), motor (E-54), ideal (E-36); stops (E-37)
    F_env     = contact_force(p_G, v_G)              (E-27), a plane of any orientation
    τ        += J_G,linᵀ F_env                       J_G: LOCAL_WORLD_ALIGNED frame Jacobian
    θ̈         = ABA(θ, θ̇, τ)                         pinocchio, on model.to_pinocchio()

and `rk4` integrates it with the projection after each substep (E-28). The compiled plant
(vdcgen.plant.compiled) builds the same machine from the same functions in CasADi.

The end stops are tuned per joint against M_jj at mid-range (the inertia the joint moves with
the others held): k = M_jj (2π f)², d = 2 ζ sqrt(k M_jj) (vdcgen.plant.stops); an actuator's own
stops (a cylinder's stroke end, against M_jj / J_x²) by its kind, at the same pose.

Payload override: the payload body's mass m (and, with the same ratio, its rotational inertia) is
changed in the Pinocchio model: its inertia is linear in the dynamic parameters π (m, m c, I), so
the joint carrying it gets π_joint + (m_new/m_nom − 1) π_payload. (A `pin.Inertia` of the
difference would need a positive mass: every lighter payload used to fail.)
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from .actuation import actuator_efforts, joint_efforts, mount, project
from .contact import contact_force, elastic_energy
from .integrator import rk4
from .params import PlantParams
from .stops import stop_energy, stop_gains


class Plant:
    def __init__(self, model, params: PlantParams):
        self.model, self.params = model, params
        spec = model.spec
        self.pin = model.to_pinocchio()
        self._apply_payload(spec, params)
        self.data = self.pin.createData()
        self.n = model.n_dof
        if self.pin.nq != self.n or self.pin.nv != self.n:
            raise ValueError("plant supports only revolute/prismatic joints (nq = nv = n_dof)")
        names = [j.name for j in model.joints]
        self.q_index = np.array([self.pin.joints[self.pin.getJointId(nm)].idx_q for nm in names])
        if not np.array_equal(self.q_index, np.arange(self.n)):
            raise ValueError("Pinocchio joint order differs from the model's joint order")
        self.contact = params.contact
        frame = spec.contact.frame if spec.contact is not None else spec.frames[-1].name
        self.fid = self.pin.getFrameId(frame)           # {G}: the tool's outputs
        touch = spec.contact.touch_frame if spec.contact is not None else None
        self.tid = self.pin.getFrameId(touch or frame)  # where the environment's force acts
        self._mount(model, names, params)
        # the joints the controller sees (every joint with an actuator), in the controller's order;
        # the others are passive (below {G}, vdcgen.model.passive)
        self.controlled = np.array([j.index for j in model.joints if j.actuator is not None], np.intp)
        self.passive = np.array([j.index for j in model.joints if j.actuator is None], np.intp)

    # ---------------------------------------------------------------- setup
    def _mount(self, model, names, params):
        """Every moving joint's actuator in joint order (`drives`, `layout`), and the end stops:
        (lo, hi, k, d) of every limited joint, each actuator's own by its kind (E-37)."""
        acts = [params.actuator(nm) for nm in names]      # a passive joint's is its damping
        missing = [nm for nm, a in zip(names, acts) if a is None]
        if missing:
            raise ValueError(f"the plant's parameters have no actuator for the joints {missing}: the plant "
                             "needs the whole machine, Model(spec, whole=True)")
        q_mid = np.array([0.5 * (j.lower + j.upper) if j.lower is not None else 0.0 for j in model.joints])
        M = pin.crba(self.pin, self.data, q_mid)
        self.joint_stops = {j.index: (j.lower, j.upper, *map(float, stop_gains(self.params.stops, M[j.index, j.index])))
                            for j in model.joints if j.lower is not None}
        self.layout, self.drives = mount(acts, self.params.stops, np.diag(M), q_mid)
        self.size = self.layout.size

    def _apply_payload(self, spec, params):
        if params.payload_body is None or params.payload_mass is None:
            return
        m_nom, m_new = params.nominal_payload_mass, params.payload_mass
        if m_nom is None or abs(m_new - m_nom) < 1e-12:
            return
        b = spec.body(params.payload_body)
        fr = self.pin.frames[self.pin.getFrameId(b.name)]
        nominal = fr.placement.act(pin.Inertia(m_nom, np.array(b.com, float), np.array(b.inertia.matrix())))
        jid = fr.parentJoint
        pi = self.pin.inertias[jid].toDynamicParameters() + (m_new / m_nom - 1.0) * nominal.toDynamicParameters()
        self.pin.inertias[jid] = pin.Inertia.FromDynamicParameters(pi)

    def split(self, y):
        """(θ, θ̇, [each actuator's state, in joint order])."""
        n = self.n
        return y[:n], y[n:2 * n], [np.asarray(y[d.part.start:d.part.stop]) for d in self.drives]

    def gravity(self, q) -> np.ndarray:
        return pin.computeGeneralizedGravity(self.pin, self.data, np.asarray(q, float))

    def rest_state(self, q0, tau=None) -> np.ndarray:
        """At rest at joint angles q0, holding τ (default gravity), each actuator by its kind
        (`rest`): spools closed, pressures holding it (the low side at return), the lags
        delivering it. HoldingError (naming the actuator) if one cannot."""
        q0 = np.asarray(q0, float)
        tau = self.gravity(q0) if tau is None else np.asarray(tau, float)
        parts = [q0, np.zeros(self.n)]
        parts += [np.asarray(d.kind.rest(d.params, tau[d.joint], q0[d.joint]), float) for d in self.drives]
        return np.concatenate(parts)

    # ---------------------------------------------------------------- kinematics
    def tool(self, q, dq, fid=None):
        """(p_G, R_G, V_G, J_G) at (q, dq): position, rotation, [v; ω] and the 6×n Jacobian, base
        axes, of {G} (or of the frame fid)."""
        fid = self.fid if fid is None else fid
        pin.forwardKinematics(self.pin, self.data, q)
        pin.updateFramePlacement(self.pin, self.data, fid)
        J = pin.computeFrameJacobian(self.pin, self.data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        M = self.data.oMf[fid]
        return M.translation.copy(), M.rotation.copy(), J @ dq, J

    def env_force(self, q, dq):
        """(F_env, p, R, V, J): the environment's force at the touch point (base axes; {G} unless the
        spec's contact.touch_frame), and that point's position, rotation, velocity and Jacobian."""
        p, R, V, J = self.tool(q, dq, self.tid)
        return np.asarray(contact_force(self.contact, p, V[:3]), float), p, R, V, J

    def outputs(self, y, u):
        """(p_G, V_G, F_env, R_G, effort) with the command u applied: tool position, [v; ω], contact
        force, rotation (column-major) and the actuator efforts (each in its own coordinate: the
        piston force f_p (E-17) of a cylinder, the motor torque τ_m (E-54), the delivered torque or
        force of an ideal actuator (E-36))."""
        q, dq = y[:self.n], y[self.n:2 * self.n]
        F, p, R, V, _ = self.env_force(q, dq)
        if self.tid != self.fid:                     # the outputs are {G}'s, the force the touch point's
            p, R, V, _ = self.tool(q, dq)
        return p, V, F, R.ravel(order="F"), np.asarray(actuator_efforts(self, y, u), float)

    # ---------------------------------------------------------------- dynamics
    def derivative(self, y, u):
        q, dq = y[:self.n], y[self.n:2 * self.n]
        tau, rates = joint_efforts(self, y, u, q, dq)
        tau = np.asarray(tau, float)
        if self.contact.active:
            F, _, _, _, J = self.env_force(q, dq)
            if np.any(F != 0.0):
                tau = tau + J[:3].T @ F
        ddq = pin.aba(self.pin, self.data, q, dq, tau)
        return np.concatenate([dq, ddq, np.asarray(rates, float)])

    def project(self, y):
        return np.asarray(project(self, y), float)

    def rk4(self, y, u, h, steps):
        """`steps` fixed RK4 substeps of size h with the ZOH command u, projection after each (E-28)."""
        return rk4(lambda x: self.derivative(x, u), y, h, steps, self.project)

    # ---------------------------------------------------------------- energy
    def energy(self, y) -> dict:
        """Kinetic, potential (gravity), hydraulic (chambers), contact-spring and end-stop energy [J]."""
        q, dq = y[:self.n], y[self.n:2 * self.n]
        M = pin.crba(self.pin, self.data, q)
        M = np.triu(M) + np.triu(M, 1).T
        kin = 0.5 * dq @ M @ dq
        pot = pin.computePotentialEnergy(self.pin, self.data, q)
        hyd, stops = 0.0, 0.0
        for d in self.drives:
            stored, stop = d.kind.energy(d.params, d.gains, d.part.of(y), q[d.joint])
            hyd, stops = hyd + stored, stops + stop
        for j, (lo, hi, ks, _) in self.joint_stops.items():
            stops += float(stop_energy(q[j], lo, hi, ks))
        spring = float(elastic_energy(self.contact, self.tool(q, dq, self.tid)[0])) if self.contact.active else 0.0
        return {"kinetic": kin, "potential": pot, "hydraulic": hyd, "contact": spring, "stops": stops,
                "total": kin + pot + hyd + spring + stops}
