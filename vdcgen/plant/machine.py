"""The simulated machine in Python: rigid body by Pinocchio (ABA), hydraulic cylinders, contact.

State y = [θ (n), θ̇ (n), z (n × 4)], z per cylinder = [s, ṡ, pa, pb]
(vdcgen.plant.hydraulic_actuator.STATE_NAMES). The derivative:

    x, ẋ      = piston_position(θ), J_x(θ) θ̇                              (E-10), (E-11)
    ż, f      = actuator_rates(cyl, z, u, x, ẋ),   f = f_p − F(ẋ)          (E-13)-(E-18)
    F_env     = contact_force(p_G, v_G)                                    (E-27)
    τ         = J_x f + J_G,linᵀ F_env               J_G: LOCAL_WORLD_ALIGNED frame Jacobian
    θ̈         = ABA(θ, θ̇, τ)                         pinocchio, on model.to_pinocchio()

and `rk4` integrates it with the projection after each substep (E-28). The compiled plant
(vdcgen.plant.compiled) builds the same machine from the same law functions in CasADi.

Payload override: the payload body's mass m (and, with the same ratio, its rotational inertia) is
changed in the Pinocchio model: its inertia is linear in the dynamic parameters π (m, m c, I), so
the joint carrying it gets π_joint + (m_new/m_nom − 1) π_payload. (A `pin.Inertia` of the
difference would need a positive mass: every lighter payload used to fail.)
Joints without a cylinder are not supported by this plant (the reference rig has none).
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..dynamics.cylinder import joint_effort, lever, piston_force, piston_position, piston_velocity
from .chambers import stored_energy
from .contact import contact_force, elastic_energy
from .hydraulic_actuator import actuator_derivative, holding_state, project_state, stack
from .integrator import rk4
from .params import PlantParams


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
        cyl_by_joint = {c.joint: c for c in params.cylinders}
        missing = [nm for nm in names if nm not in cyl_by_joint]
        if missing:
            raise ValueError(f"joints without a hydraulic cylinder are not simulated: {missing}")
        self.cylinders = [cyl_by_joint[nm] for nm in names]
        self.cyl = stack(self.cylinders)
        self.link = self.cyl.linkage
        self.encoder_step = np.array([c.encoder_step for c in self.cylinders])
        self.contact = params.contact
        frame = spec.contact.frame if spec.contact is not None else spec.frames[-1].name
        self.fid = self.pin.getFrameId(frame)
        self.size = 2 * self.n + 4 * self.n

    # ---------------------------------------------------------------- setup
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
        n = self.n
        return y[:n], y[n:2 * n], y[2 * n:].reshape(n, 4)

    def rest_state(self, q0) -> np.ndarray:
        """At rest at joint angles q0, spool closed, pressures holding gravity (pb = return)."""
        q0 = np.asarray(q0, float)
        tau_g = pin.computeGeneralizedGravity(self.pin, self.data, q0)
        jx = lever(self.link, q0)
        z = holding_state(self.cyl, tau_g / jx)
        return np.concatenate([q0, np.zeros(self.n), z.ravel()])

    # ---------------------------------------------------------------- kinematics
    def tool(self, q, dq):
        """(p_G[:2], v_G[:2], J_G linear xy rows) at (q, dq)."""
        pin.forwardKinematics(self.pin, self.data, q)
        pin.updateFramePlacement(self.pin, self.data, self.fid)
        J = pin.computeFrameJacobian(self.pin, self.data, q, self.fid, pin.LOCAL_WORLD_ALIGNED)[:2]
        p = self.data.oMf[self.fid].translation[:2].copy()
        return p, J @ dq, J

    def env_force(self, q, dq):
        """Force of the environment on the tool point (base X, Y) and the tool kinematics."""
        p, v, J = self.tool(q, dq)
        if self.contact.y_surface is None:
            return np.zeros(2), p, v, J
        return np.asarray(contact_force(self.contact, p, v), float), p, v, J

    def outputs(self, y):
        """(p_G, v_G, F_env, f_p): tool position and velocity (base X, Y), contact force, piston forces."""
        q, dq, z = self.split(y)
        F, p, v, _ = self.env_force(q, dq)
        return p, v, F, piston_force(self.cyl.chambers.Aa, self.cyl.chambers.Ab, z[:, 2], z[:, 3])

    # ---------------------------------------------------------------- dynamics
    def derivative(self, y, u):
        q, dq, z = self.split(y)
        dz, f = actuator_derivative(self.cyl, z, u, piston_position(self.link, q),
                                    piston_velocity(self.link, q, dq))
        tau = joint_effort(self.link, q, f)
        if self.contact.y_surface is not None:
            F, _, _, J = self.env_force(q, dq)
            if F[1] != 0.0:
                tau = tau + J.T @ F
        ddq = pin.aba(self.pin, self.data, q, dq, tau)
        return np.concatenate([dq, ddq, dz.ravel()])

    def project(self, y):
        q, dq, z = self.split(y)
        return np.concatenate([q, dq, project_state(self.cyl, z).ravel()])

    def rk4(self, y, u, h, steps):
        """`steps` fixed RK4 substeps of size h with the ZOH command u, projection after each (E-28)."""
        return rk4(lambda x: self.derivative(x, u), y, h, steps, self.project)

    # ---------------------------------------------------------------- energy
    def energy(self, y) -> dict:
        """Kinetic, potential (gravity), hydraulic (chambers) and contact-spring energy [J]."""
        q, dq, z = self.split(y)
        M = pin.crba(self.pin, self.data, q)
        M = np.triu(M) + np.triu(M, 1).T
        kin = 0.5 * dq @ M @ dq
        pot = pin.computePotentialEnergy(self.pin, self.data, q)
        x = piston_position(self.link, q)
        hyd = float(np.sum(stored_energy(self.cyl.chambers, z[:, 2], z[:, 3], x)))
        spring = 0.0
        if self.contact.y_surface is not None:
            p, _, _ = self.tool(q, dq)
            spring = float(elastic_energy(self.contact, p[1]))
        return {"kinetic": kin, "potential": pot, "hydraulic": hyd, "contact": spring,
                "total": kin + pot + hyd + spring}
