"""The Lagrangian closed form the scaling benchmark compares VDC with: τ = M q̈ + C q̇ + g.

Built with CasADi SX from the same spec: forward kinematics in q gives each body's pose (Rᵢ, pᵢ)
and COM cᵢ in base axes; J_vᵢ = ∂cᵢ/∂q (AD), J_ωᵢ has the base-axes joint axes of the revolute
ancestors as columns;

    M = Σ mᵢ J_vᵢᵀ J_vᵢ + J_ωᵢᵀ (Rᵢ Iᵢ Rᵢᵀ) J_ωᵢ        (kinetic energy through the Jacobians)
    C = ½ (Σₖ q̇ₖ ∂M/∂qₖ + B − Bᵀ),  B = [∂M/∂q₁ q̇, ..., ∂M/∂qₙ q̇]   (Christoffel symbols of M)
    g = ∂V/∂q,  V = −Σ mᵢ gᵀ cᵢ

One SX function (q, q̇, q̈) → (τ, M, C, g), with CasADi's common-subexpression elimination
(`casadi.cse`) applied, emitted by CasADi's C code generator.
"""
from __future__ import annotations

from pathlib import Path

from vdcgen.dynamics.spatial import axis_angle, rpy_matrix
from vdcgen.spec import BASE


def _mass_matrix_and_potential(spec, q):
    """M(q) and V(q) of the spec's machine, SX in the moving joints' q."""
    import casadi as ca
    moving = [j for j in spec.joints if j.type != "fixed"]
    n = len(moving)
    index = {j.name: i for i, j in enumerate(moving)}
    pose = {BASE: (ca.SX.eye(3), ca.SX.zeros(3, 1), [])}     # R, p, [(index, axis in base) of revolute ancestors]
    g_vec = ca.DM(spec.gravity)
    M = ca.SX.zeros(n, n)
    V = 0
    for j in spec.joints:
        R0, p0, anc = pose[j.parent]
        R1 = ca.mtimes(R0, ca.DM(rpy_matrix(j.origin.rpy)))
        p1 = p0 + ca.mtimes(R0, ca.DM(j.origin.xyz))
        a = ca.DM(j.axis)
        anc = list(anc)
        if j.type == "revolute":
            anc.append((index[j.name], ca.mtimes(R1, a)))
            R1 = ca.mtimes(R1, axis_angle(j.axis, q[index[j.name]]))
        elif j.type == "prismatic":
            p1 = p1 + ca.mtimes(R1, a) * q[index[j.name]]
        pose[j.child] = (R1, p1, anc)
        b = spec.body(j.child)
        c = p1 + ca.mtimes(R1, ca.DM(b.com))
        Jv = ca.jacobian(c, q)
        Jw = ca.SX.zeros(3, n)
        for k, z in anc:
            Jw[:, k] = z
        Iw = ca.mtimes([R1, ca.DM(b.inertia.matrix()), R1.T])
        M += b.mass * ca.mtimes(Jv.T, Jv) + ca.mtimes([Jw.T, Iw, Jw])
        V -= b.mass * ca.dot(g_vec, c)
    return M, V


def lagrangian_function(spec, name: str | None = None, cse: bool = True):
    """CasADi SX Function (q, dq, ddq) → (tau, M, C, g) of the spec's machine, Euler-Lagrange."""
    import casadi as ca
    n = sum(j.type != "fixed" for j in spec.joints)
    q, dq, ddq = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("ddq", n)
    M, V = _mass_matrix_and_potential(spec, q)
    A = ca.SX.zeros(n, n)
    Bcols = []
    for k in range(n):
        Dk = ca.jacobian(M, q[k])                    # n² x 1, column-major vec of ∂M/∂q_k
        Dk = ca.reshape(Dk, n, n)
        A += dq[k] * Dk
        Bcols.append(ca.mtimes(Dk, dq))
    B = ca.horzcat(*Bcols)
    C = 0.5 * (A + B - B.T)
    g = ca.gradient(V, q)
    tau = ca.mtimes(M, ddq) + ca.mtimes(C, dq) + g
    outs = [tau, M, C, g]
    if cse and hasattr(ca, "cse"):
        outs = ca.cse(outs)
    return ca.Function(name or f"{spec.name}_lagrangian", [q, dq, ddq], outs,
                       ["q", "dq", "ddq"], ["tau", "M", "C", "g"])


def write_lagrangian_c(f, out_dir: Path) -> Path:
    """CasADi's C code of `f` in out_dir/<name>.c."""
    import casadi as ca
    out_dir.mkdir(parents=True, exist_ok=True)
    cg = ca.CodeGenerator(f.name(), {"with_header": False, "verbose": False})
    cg.add(f)
    cg.generate(str(out_dir) + "/")
    return out_dir / f"{f.name()}.c"
