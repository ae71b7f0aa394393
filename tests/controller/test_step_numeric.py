"""The emitted controller step against a direct numpy evaluation of the same equations.

The reference below is written from the paper and equations.md alone, on Pinocchio's frames
and spatial algebra (liMi, Motion.cross, Force transforms) and the sympy regressor; it shares
no code with vdcgen.controller.step, the recursion or the actuator control.
"""
import numpy as np
import pinocchio as pin
import pytest
import sympy as sp

from vdcgen.emit.manifest import c_sources
from vdcgen.harness import Harness
from vdcgen.model import Model
from vdcgen.spec import parse_spec
from vdcgen.controller.actuators import hydraulic as hyd_constants
from vdcgen.dynamics import rigid_body as rb
from vdcgen.controller.params import default_params
from vdcgen.controller.step import initial_state, state_layout, theta_bounds

from .variants import variant

_s = rb.symbols()
_Y = sp.lambdify(list(_s["w"]) + list(_s["Vr"]) + list(_s["dVr"]) + list(_s["g"]), rb.regressor_sympy(), "numpy")


def regressor(w, Vr, dVr, g):
    return np.array(_Y(*w, *Vr, *dVr, *g), dtype=float)


def reference_step(model, x, chi_d, dchi_d, f_d, q, dq, pa, pb, f_meas):
    """(P-31) → q̇_r → V_r, d/dt V_r → (P-22, P-24, P-25) → (P-26) → f_cr → equations.md §5."""
    spec, lay, n = model.spec, state_layout(model), model.n_dof
    Ts = spec.sample_time
    pm = model.to_pinocchio()
    data = pm.createData()
    fid = pm.getFrameId(spec.contact.frame)
    axes = ["xyz".index(a) for a in spec.contact.axes]
    m = len(axes)
    pin.forwardKinematics(pm, data, q, dq)
    pin.updateFramePlacements(pm, data)
    J = pin.computeFrameJacobian(pm, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[axes]
    chi = data.oMf[fid].translation[axes]
    x = np.array(x, float)
    # contact force fed into (P-31): measured or from pressures with gravity removed, then filtered
    if spec.contact.force == "estimated":
        tau_act = np.zeros(n)
        for k, j in enumerate(model.joints):
            a = j.actuator
            tau_act[j.index] = _lever(a.geometry, q[j.index]) * (a.hydraulics.Aa * pa[k] - a.hydraulics.Ab * pb[k])
        tau_g = pin.computeGeneralizedGravity(pm, data, q)
        lam = spec.control.jacobian_damping
        Gf = np.linalg.solve(J @ J.T + lam ** 2 * np.eye(m), J @ (tau_act - tau_g))
        pin.forwardKinematics(pm, data, q, dq)
    else:
        Gf = np.asarray(f_meas, float)
    if spec.contact.force_filter is not None:
        b = np.exp(-2 * np.pi * spec.contact.force_filter.cutoff * Ts)
        Gf = b * x[lay["f_filt"]] + (1 - b) * Gf
    D, K = np.array(spec.impedance.D_d), np.array(spec.impedance.K_d)
    Lf = np.linalg.inv(D)                                    # (P-32)
    Lx = K @ Lf                                              # (P-33)
    dchi = J @ dq
    dchi_r = dchi_d + Lx @ (chi_d - chi) + Lf @ (f_d - Gf)   # (P-31)
    lam = spec.control.jacobian_damping
    J_inv = J.T @ np.linalg.inv(J @ J.T + lam ** 2 * np.eye(m))
    dq_r = J_inv @ dchi_r
    # (P-31) sums terms that nearly cancel near the path: judge it on the size of its terms
    dchi_r_scale = np.abs(dchi_d) + np.abs(Lx) @ np.abs(chi_d - chi) + np.abs(Lf) @ np.abs(f_d - Gf) + 1e-9 * np.abs(chi)
    alpha = np.exp(-2 * np.pi * spec.control.filter_cutoff * Ts)
    assert spec.control.derivative == "filtered"
    ddq_r = alpha * x[lay["ddq_r_filt"]] + (1 - alpha) * (dq_r - x[lay["dq_r_prev"]]) / Ts
    # velocities in Pinocchio's joint frames (= the VDC object frames for these specs)
    g0 = np.array(spec.gravity)
    V, Vr, dVr, F = {}, {}, {}, {}
    Vr_p, dVr_p = pin.Motion.Zero(), pin.Motion.Zero()
    theta_next = x.copy()
    for j in model.joints:
        i = pm.getJointId(j.name)
        S = pin.Motion(np.concatenate([np.zeros(3), j.axis]))
        X = data.liMi[i]
        parent = pm.parents[i]
        vp, ap = (Vr[parent], dVr[parent]) if parent > 0 else (Vr_p, dVr_p)
        Vr[i] = X.actInv(vp) + S * dq_r[j.index]
        dVr[i] = X.actInv(ap) - (S * dq[j.index]).cross(X.actInv(vp)) + S * ddq_r[j.index]
        V[i] = data.v[i]
        o = model.body(j.child)
        c = spec.control.for_object(o.name)
        g = data.oMi[i].rotation.T @ g0
        Y = regressor(V[i].angular, Vr[i].vector, dVr[i].vector, g)
        th = x[lay.theta[o.name]]
        e = Vr[i].vector - V[i].vector
        F[i] = Y @ th + np.array(c.K) @ e                                   # (P-22)
        lo, hi = theta_bounds(model, o)
        theta_next[lay.theta[o.name]] = np.clip(th + Ts * np.array(c.rho) * (Y.T @ e), lo, hi)   # (P-24, P-25)
        if o.name == model.contact_object:                                  # GF_r = N_c Gf_d (P-21)
            Nc = np.zeros((3, m))
            Nc[axes, range(m)] = 1.0
            f_obj = data.oMi[i].rotation.T @ (Nc @ f_d)
            r_G = data.oMi[i].actInv(data.oMf[fid]).translation
            F[i] = F[i] + np.concatenate([f_obj, np.cross(r_G, f_obj)])
    tau_r = np.zeros(n)
    for j in reversed(model.joints):                                        # (P-26)
        i = pm.getJointId(j.name)
        tau_r[j.index] = np.concatenate([np.zeros(3), j.axis]) @ F[i]
        if pm.parents[i] > 0:
            F[pm.parents[i]] = F[pm.parents[i]] + data.liMi[i].act(pin.Force(F[i])).vector
    # actuators (equations.md §4, §5)
    u = np.zeros(n)
    vpf, vpf_scale = [], []
    u_scale = np.zeros(n)
    state_scale = np.zeros_like(x)
    for k, j in enumerate(model.joints):
        a = j.actuator
        if a.type != "hydraulic_cylinder":
            u[j.index] = np.clip(tau_r[j.index], -a.effort_limit, a.effort_limit) if a.effort_limit else tau_r[j.index]
            continue
        h, ctl = a.hydraulics, a.control
        b = {k: lay[f"{j.name}.{k}"] for k in ("theta_f", "theta_d", "f_pr_prev", "df_pr_filtered", "theta_v")}
        th_f, th_d, fpr_prev, dfpr_prev = x[b["theta_f"]], x[b["theta_d"]], x[b["f_pr_prev"]][0], x[b["df_pr_filtered"]][0]
        Jx, xp = _lever(a.geometry, q[j.index]), _position(a.geometry, q[j.index])
        f_cr = tau_r[j.index] / Jx
        dx, dx_r = Jx * dq[j.index], Jx * dq_r[j.index]
        Y_f = np.array([np.tanh(dx_r / ctl.friction_smoothing), dx_r])
        f_pr = f_cr + Y_f @ th_f
        f_hi = 0.1 * h.Aa * h.p_supply
        th_f_n = np.clip(th_f + Ts * ctl.rho_friction * Y_f * (dx_r - dx), [0, 0], [f_hi, f_hi / 0.1])
        a_f = np.exp(-2 * np.pi * ctl.force_rate_cutoff * Ts)
        dfpr = a_f * dfpr_prev + (1 - a_f) * (f_pr - fpr_prev) / Ts
        f_p = h.Aa * pa[k] - h.Ab * pb[k]
        ha, hb = h.Va0 / h.Aa + xp, h.Vb0 / h.Ab + h.stroke - xp
        Y_d = np.array([dfpr, dx / ha, dx / hb, (pa[k] - pb[k]) * (h.Aa * h.Vb0 + h.Ab * h.Va0 + h.Aa * h.Ab * h.stroke)
                        / ((h.Va0 + h.Aa * xp) * (h.Vb0 + h.Ab * (h.stroke - xp)))])
        uf = Y_d @ th_d + ctl.k_x * (dx_r - dx) + ctl.k_f * (f_pr - f_p)
        d_nom = np.array([1 / h.beta, h.Aa, h.Ab, h.leakage])
        th_d_n = np.clip(th_d + Ts * ctl.rho_pressure * Y_d * (f_pr - f_p), 0.5 * d_nom, 1.5 * d_nom + 1e-30)
        nu = lambda dp: np.sqrt(max(dp, hyd_constants.DP_MIN))
        th_v = x[b["theta_v"]]                      # ĉp1, ĉn1, ĉp2, ĉn2
        if uf >= 0:
            Y_v = np.array([nu(h.p_supply - pa[k]) / ha, 0.0, 0.0, nu(pb[k] - h.p_return) / hb])
        else:
            Y_v = np.array([0.0, nu(pa[k] - h.p_return) / ha, nu(h.p_supply - pb[k]) / hb, 0.0])
        den = Y_v @ th_v
        u[j.index] = np.clip(uf / den, -1, 1)
        v = h.valve
        v_nom = np.array([v.cp1, v.cn1, v.cp2, v.cn2])
        th_v_n = np.clip(th_v - Ts * ctl.rho_valve * u[j.index] * Y_v * (f_pr - f_p), 0.5 * v_nom, 1.5 * v_nom)
        u_scale[j.index] = (np.abs(Y_d) @ np.abs(th_d) + abs(ctl.k_x * (dx_r - dx)) + abs(ctl.k_f) * (abs(f_pr) + abs(f_p))) / den
        vpf.append((dx_r - dx) * (f_pr - f_p))        # actuator VPF with its link (§5)
        vpf_scale.append((abs(dx_r) + abs(dx)) * (abs(f_pr) + abs(f_p)))   # a product of differences
        theta_next[b["theta_f"]], theta_next[b["theta_d"]], theta_next[b["theta_v"]] = th_f_n, th_d_n, th_v_n
        theta_next[b["f_pr_prev"]], theta_next[b["df_pr_filtered"]] = f_pr, dfpr
        # ḟ_pr is a difference of two large forces over Ts: judge it on their scale
        state_scale[b["df_pr_filtered"]] = a_f * abs(dfpr_prev) + (1 - a_f) * (abs(f_pr) + abs(fpr_prev)) / Ts
    theta_next[lay["dq_r_prev"]], theta_next[lay["ddq_r_filt"]] = dq_r, ddq_r
    if spec.contact.force_filter is not None:
        theta_next[lay["f_filt"]] = Gf
    # the spec's measured q̇, first-order force filter and static force estimate need no other state
    assert not any(lay.has(b) for b in ("q_prev", "dq_filt", "f_filt_rate", "dq_prev", "ddq_filt"))
    # supervision (equations.md (E-44)-(E-46)) at plausible samples: each is used and becomes the hold;
    # the command ramps by λ and is slew-limited at 2π f_spool; θ̂ waits while λ < 1
    level = x[lay["recovery"]][0]
    if level < 1:
        for blk in lay.blocks:
            if blk.name.endswith(("theta_hat", "theta_f", "theta_d", "theta_v")):
                theta_next[blk.slice] = x[blk.slice]
    for j in model.joints:
        d = 2 * np.pi * j.actuator.hydraulics.valve.spool_frequency * Ts
        u_prev = x[lay["u_prev"]][j.index]
        u[j.index] = u_prev + np.clip(level * u[j.index] - u_prev, -d, d)
        u_scale[j.index] = max(u_scale[j.index], abs(u_prev))
    for name, value in (("q", q), ("dq", dq), ("pa", pa), ("pb", pb), ("f_contact", f_meas)):
        theta_next[lay[f"held.{name}"]], theta_next[lay[f"age.{name}"]] = value, 0.0
    theta_next[lay["u_prev"]] = u
    theta_next[lay["recovery"]] = min(1.0, level + Ts / spec.control.supervision.recovery_time)
    theta_next[lay["started"]] = 1.0
    return {"state_next": theta_next, "u": u, "tau_r": tau_r, "dq_r": dq_r, "dchi_r": dchi_r, "f_contact_used": Gf,
            "actuator_vpf": np.array(vpf), "scale:actuator_vpf": np.array(vpf_scale),
            "scale:u": u_scale, "scale:state_next": state_scale,
            "scale:dchi_r": dchi_r_scale, "scale:dq_r": np.abs(J_inv) @ dchi_r_scale}


def _position(g, theta):
    """The distance between the two pins, at L1 and L11 on sides q apart, less x0."""
    q = g.offset + g.sign * theta
    vx, vy = g.L1 + g.L11 * np.cos(q), g.L11 * np.sin(q)
    return np.sqrt(vx * vx + vy * vy) - g.x0


def _lever(g, theta, h=1e-30):
    """dx/dθ by the complex step, exact to rounding."""
    return float(np.imag(_position(g, theta + 1j * h)) / h)


def variant_changes(force: str) -> dict:
    return {"contact.force": force, "contact.force_filter": 10.0,
            "control.derivative": "filtered", "control.default.rho": 1.0e-2,
            "actuators.*.control.rho_friction": 1.0e-3,
            "actuators.*.control.rho_pressure": 1.0e-20,
            "actuators.*.control.rho_valve": 1.0e-17}


def _variant(force: str):
    return variant("hydraulic_2dof", variant_changes(force))


def operating_point(model, rng):
    """A running controller of the rig near its operating point, so that the valve commands are
    mostly unsaturated: (state, the inputs of reference_step)."""
    lay = state_layout(model)
    q = rng.uniform([0.2, -2.2], [1.1, -0.9])
    p, _ = model.forward_kinematics("G", q)
    x = initial_state(model)
    x[lay["started"]] = 1.0                      # a running controller (the first step is tested apart)
    x[:26] *= 1 + 0.05 * rng.normal(size=26)
    tau_g = model.inverse_dynamics(q, np.zeros(2), np.zeros(2))
    pb = rng.uniform(1.5e6, 6e6, 2)
    pa = np.empty(2)
    for k, j in enumerate(model.joints):
        h = j.actuator.hydraulics
        f_hold = tau_g[j.index] / _lever(j.actuator.geometry, q[j.index])
        pa[k] = (f_hold + h.Ab * pb[k]) / h.Aa + rng.normal() * 2e5
        x[lay[f"{j.name}.f_pr_prev"]] = f_hold * (1 + 0.02 * rng.normal())
        x[lay[f"{j.name}.theta_f"]] = rng.uniform([200.0, 500.0], [1500.0, 5000.0])   # Coulomb, viscous
        x[lay[f"{j.name}.theta_v"]] *= rng.uniform(0.7, 1.3, 4)                       # θ̂_v off nominal
    x[lay["u_prev"]] = rng.uniform(-1, 1, 2)          # the slew limit binds on some samples, not on others
    x[lay["recovery"]] = rng.choice([1.0, 1.0, 0.6])  # and some samples are in a recovery ramp (E-45)
    return x, dict(chi_d=p[:2] + 1e-4 * rng.normal(size=2), dchi_d=1e-3 * rng.normal(size=2),
                   f_d=10 * rng.normal(size=2), q=q, dq=1e-3 * rng.normal(size=2), pa=pa, pb=pb,
                   f_meas=10 * rng.normal(size=2))


@pytest.mark.parametrize("force", ["measured", "estimated"])
def test_compiled_step_equals_numpy_reference(force, tmp_path):
    from vdcgen.emit.writer import write_directory
    model = _variant(force)
    write_directory(model, tmp_path / model.name, progress=lambda *a: None)
    lib = Harness.from_sources(c_sources(tmp_path / model.name))
    step, diagnostics = lib[f"{model.name}_controller_step"], lib[f"{model.name}_diagnostics"]
    rng = np.random.default_rng(21)
    x0 = initial_state(model)
    worst = {}
    saturated = []
    for _ in range(200):
        x, args = operating_point(model, rng)
        q = args["q"]
        ref = reference_step(model, x, **args)
        inputs = (x, args["chi_d"], args["dchi_d"], np.zeros(2), args["f_d"], q, args["dq"], args["pa"],
                  args["pb"], args["f_meas"], default_params(model))
        out = {**dict(zip(step.output_names, step(*inputs))),          # the VPFs from <name>_diagnostics
               **dict(zip(diagnostics.output_names, diagnostics(*inputs)))}
        saturated.append(np.abs(ref["u"]) >= 1.0)
        for key, r in ref.items():
            if key.startswith("scale:"):
                continue
            got = np.asarray(out[key], float).ravel()
            # each entry on its own scale (θ̂_d holds 1/β ≈ 1e-9 next to forces of 1e4 N)
            scale = np.maximum(np.abs(r), np.abs(x0) if key == "state_next" else 0.0) + 1e-12 * np.max(np.abs(r))
            scale = np.maximum(scale, ref.get(f"scale:{key}", 0.0))
            err = np.abs(got - r) / scale
            if np.max(err) > worst.get(key, (0.0,))[0]:
                worst[key] = (float(np.max(err)), int(np.argmax(err)), float(r[np.argmax(err)]))
    assert np.mean(saturated) < 0.5, "valve commands mostly saturated: the comparison would prove little"
    assert max(w[0] for w in worst.values()) <= 1e-10, sorted(worst.items(), key=lambda kv: -kv[1][0])[:3]
