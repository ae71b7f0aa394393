"""The loop's equilibria: Φ(X) = X, solved by Newton's method with the exact Jacobian A − I.

An equilibrium need not be isolated: a hydraulic motor that holds no torque (a slew drive on a
vertical axis) has both chambers at one pressure, its valve closed, and their common level is
held by nothing but the closed valve (A − I singular along it). Where LU's step does not descend,
the step is the least-squares, minimum-norm solution (scipy's SVD, directions below RANK_CUTOFF of
the largest singular value left out), and a residual |Φ(X) − X| below RESIDUAL of what counts as
small is an equilibrium.

The start is a given X (a solved neighbour's equilibrium, vdcgen.analysis.continuation), else a
static guess (`solve`):

    χ       the impedance equilibrium along the compliant axis n (the plane's normal): with the
            depth s along n, K_n (s − s_d) + Gf_d·n = Fn(s) (bisection); the other axes as χ_d;
            no contact: χ = χ_d
    q       inverse kinematics on the task axes (vdcgen.sim.preflight)
    p_a,b   holding gravity and the contact force, at the pressure level where the open edges pass
            the same flow: c_in² (p_in − p) = c_out² (p − p_out) on each side of the piston (or a
            motor's vanes); a lagged ideal actuator delivers its joint's torque (each by its kind's `rest`);
            an effort beyond an ideal actuator's limit, or a force beyond the supply pressure, is no
            equilibrium (EquilibriumError)
    x_c     a few steps of the controller at that plant state: its bumpless first step starts every
            filter at rest; the delay holds the last command
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.linalg import LinAlgWarning, lu_factor, lu_solve, svd

from ..errors import VdcgenError
from ..plant.contact import contact_force
from ..sim.preflight import hanging, inverse_kinematics

MAX_ITERATIONS = 40
TOLERANCE = 1e-8          # on the scaled Newton step (`scales`)
STAGNATED = 1e-6          # a step still this small after MAX_ITERATIONS: the rounding floor, judged by the residual
RESIDUAL = 1e-7           # on the scaled residual |Φ(X) − X|: 1e-7 of what counts as small (`scales`)
NOT_AT_REST = 1e-2        # a scaled residual this large where the step has stopped: Φ moves an entry by 1 %
                          # of what counts as small in one sample: no equilibrium (the SVD's step leaves
                          # out the residual along the directions it drops)
CONTROLLER_STEPS = 5      # controller steps at the static plant state, for the guess


class EquilibriumError(VdcgenError):
    """Newton's method found no equilibrium of the loop."""


class Unholdable(EquilibriumError):
    """The static balance has no solution: an actuator cannot hold the effort at the impedance
    equilibrium (beyond the supply pressure, or an ideal actuator's limit). No start of Newton's
    method changes that, so continuation does not try (vdcgen.analysis.continuation)."""


@dataclass
class Equilibrium:
    X: np.ndarray
    residual: float            # max |Φ(X) − X| / scale
    iterations: int
    chi: np.ndarray            # the tool point
    F_env: np.ndarray          # the environment's force on the tool (base axes)
    f_d: np.ndarray            # Gf_d held there
    A: np.ndarray | None = None   # ∂Φ/∂X at X (and the solve's w), Newton's last: None where X moved after it


def contact_height(K_n: float, s_d: float, contact, f_n: float = 0.0) -> float:
    """The height s above the plane (along its normal; s_d that of χ_d) where the impedance and the
    contact agree at rest: K_n (s − s_d) − f_n = Fn(s), f_n = Gf_d·n ≤ 0 pressing (bisection)."""
    lo, hi = min(s_d, -(abs(f_n) / contact.k) ** (1.0 / contact.n)) - 1e-9, 0.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        fn = contact.k * max(-mid, 0.0) ** contact.n
        lo, hi = (mid, hi) if K_n * (mid - s_d) - f_n < fn else (lo, mid)
    return 0.5 * (lo + hi)


def holding_pressures(c, force: float) -> tuple[float, float]:
    """(pa, pb) giving the piston force `force` (a motor's torque) of hydraulic actuator `c` at the level where the spool, open on the edge that
    feeds the leakage cl (pa − pb), passes equal flows in and out (module docstring)."""
    h, v = c.chambers, c.valve
    pS, pR = h.p_supply, h.p_return
    M = lambda c_in, c_out: np.array([[h.Aa, -h.Ab], [c_in ** 2, c_out ** 2]])   # noqa: E731
    # forward (s > 0): c_in² (pS − pa) = c_out² (pb − pR); backward: c_in² (pa − pR) = c_out² (pS − pb)
    pa, pb = np.linalg.solve(M(v.cp1, v.cn2), [force, v.cp1 ** 2 * pS + v.cn2 ** 2 * pR])
    if h.leakage * (pa - pb) < 0:
        pa, pb = np.linalg.solve(M(v.cn1, v.cp2), [force, v.cn1 ** 2 * pR + v.cp2 ** 2 * pS])
    if not (pR <= pa <= pS and pR <= pb <= pS):
        raise Unholdable(f"{c.name} cannot hold {force:.4g} N between the return and supply pressures "
                               f"(it would need pa = {pa / 1e6:.3g} MPa, pb = {pb / 1e6:.3g} MPa)")
    return float(pa), float(pb)


def static_plant_state(plant, chi, q_guess, w) -> np.ndarray:
    """The plant at rest with the tool at χ, the passive joints hanging (vdcgen.sim.preflight), its
    actuators holding gravity, contact (at the touch point) and w."""
    q = hanging(plant, inverse_kinematics(plant, chi, q_guess))
    p, _, _, J = plant.tool(q, np.zeros(plant.n), plant.tid)
    F = np.asarray(contact_force(plant.contact, p, np.zeros(3)), float) + w
    tau = pin.computeGeneralizedGravity(plant.pin, plant.data, q) - J[:3].T @ F
    for d in plant.drives:
        limit = d.kind.effort_limit(d.params)                  # an ideal actuator's (E-36)
        if limit is not None and abs(tau[d.joint]) > limit:
            raise Unholdable(f"{d.params.name} cannot hold {tau[d.joint]:.4g} (its effort limit is {limit:g}): "
                                   "the saturated actuator holds no isolated equilibrium")
    z = [v for d in plant.drives for v in d.kind.rest(d.params, tau[d.joint], q[d.joint], holding_pressures)]
    return np.concatenate([q, np.zeros(plant.n), z])


def touch_offset(plant, chi, q_guess) -> np.ndarray:
    """p_touch − p_G at the pose of χ with the passive joints hanging: 0 when the plant touches
    at {G}; a grapple's tip hangs below it (contact.touch_frame)."""
    if plant.tid == plant.fid:
        return np.zeros(3)
    q = hanging(plant, inverse_kinematics(plant, chi, q_guess))
    zero = np.zeros(plant.n)
    return plant.tool(q, zero, plant.tid)[0] - plant.tool(q, zero)[0]


def controller_guess(loop, y, chi_d, w, f_d) -> np.ndarray:
    """X at the plant state y: the controller's bumpless first step, CONTROLLER_STEPS more with
    the plant held, and the last command in every delay slot."""
    readings = dict(zip(["q", "dq", "pa", "pb", "f_contact"], (np.asarray(v, float).ravel() for v in loop.readings(y, w)[:5])))
    names = loop.step.name_out()
    xc = loop.frozen.copy()
    xc[loop.started] = 0.0
    zero = np.zeros(len(chi_d))
    for _ in range(CONTROLLER_STEPS + 1):
        inputs = {"state": xc, "chi_d": chi_d, "dchi_d": zero, "ddchi_d": zero, "f_d": f_d, **readings}
        out = dict(zip(names, loop.step(*[inputs[k] for k in loop.step.name_in()])))
        xc = loop.frozen.copy()
        xc[loop.free] = np.asarray(out["state_next"]).ravel()[loop.free]
    return loop.pack(y, xc, np.asarray(out["u"]).ravel())


SCALES = {"q": 1e-3, "dq": 1e-3, "spool": 1e-3, "spool_velocity": 1e-1, "pa": 1e4, "pb": 1e4, "effort": 1e-2,
          "f_pr_prev": 10.0, "df_pr_filtered": 1e3, "f_filt": 10.0, "f_filt_rate": 10.0, "dq_prev": 1e-3,
          "ddq_filt": 1e-2, "delayed_u": 1e-4}


def scales(loop) -> np.ndarray:
    """What counts as small in each entry of X, by its name: 1 mrad (mm), 1 mrad/s, 1e-3 of the
    spool stroke, 10 kPa, 10 N (and 10 N/s of the force filter), 1 kN/s (ḟ_pr), 10 mrad/s², 1e-4 of a
    command, 0.01 N m of a lagged effort; 1e-3 otherwise."""
    def scale(name: str) -> float:
        head = name.split("[")[0]
        head = head.split(".")[-1] if "." in head else head
        return SCALES.get("delayed_u" if head.startswith("delayed_u") else head, 1e-3)
    return np.array([scale(nm) for nm in loop.names])


RANK_CUTOFF = 1e-11        # singular values of the scaled A − I below this share of the largest: a
                           # marginal direction (module docstring), left out of the Newton step


def _solvers(M):
    """x ↦ M⁻¹ b by LU, then x ↦ the least-squares, minimum-norm solution of M x = b (scipy's SVD,
    made only if asked for): on an equilibrium that is not isolated along a marginal direction (a
    motor holding no torque, whose chambers' common pressure level only the closed valve's flows
    hold) Newton moves along the other directions."""
    with warnings.catch_warnings():            # a singular M: LU's step is not finite, the SVD's is taken
        warnings.simplefilter("ignore", LinAlgWarning)
        lu = lu_factor(M, check_finite=False)
    yield lambda b: lu_solve(lu, b, check_finite=False)
    U, sv, Vt = svd(M, check_finite=False)
    keep = sv > RANK_CUTOFF * sv[0]
    yield lambda b: Vt[keep].T @ ((U[:, keep].T @ b) / sv[keep])


def _correction(loop, solve, Z, w, chi_d, f_d, S) -> float:
    """The size of the simplified Newton correction at Z (inf where Φ is not finite)."""
    G = (np.asarray(loop.phi(Z, w, chi_d, f_d)).ravel() - Z) / S
    return float(np.abs(solve(G)).max()) if np.all(np.isfinite(G)) else np.inf


def newton(loop, X0, w, chi_d, f_d) -> Equilibrium:
    """Φ(X, w, χ_d) = X from X0 by Newton's method on the scaled system, each step damped by the natural
    monotonicity test (the next simplified Newton correction must be smaller than this one), which
    does not depend on how the entries are scaled."""
    X, S = np.array(X0, float), scales(loop)
    I = np.eye(len(X))
    A_at_X = None
    for it in range(MAX_ITERATIONS):
        Xn, A = (np.asarray(v) for v in loop.linear(X, w, chi_d, f_d)[:2])
        A_at_X = A
        M = (A - I) * S[None, :] / S[:, None]
        if not (np.all(np.isfinite(M)) and np.all(np.isfinite(Xn))):
            raise EquilibriumError("the loop is not finite on the way to its equilibrium")
        G = (Xn.ravel() - X) / S
        if np.abs(G).max() < RESIDUAL:        # Φ(X) = X: along a marginal direction the
            size = 0.0                        # step may stay above TOLERANCE without moving Φ
            break
        for solve in _solvers(M):            # LU's exact step; where it does not descend, the SVD's
            dX = solve(-G)
            size = np.abs(dX).max()
            if not np.isfinite(size):
                continue
            if size < TOLERANCE:
                break
            t = 1.0
            while t > 1e-3 and not _correction(loop, solve, X + t * S * dX, w, chi_d, f_d, S) < size:
                t *= 0.5
            if t > 1e-3:
                break
        if not np.isfinite(size):
            raise EquilibriumError("the loop's Jacobian is singular: no isolated equilibrium")
        if size < TOLERANCE:
            break
        X, A_at_X = X + t * S * dX, None
    else:
        if not size < STAGNATED:
            raise EquilibriumError(f"no equilibrium of the loop after {MAX_ITERATIONS} Newton steps "
                                   f"(scaled Newton step {size:.3g})")
        # Newton stalls above TOLERANCE at the rounding floor of a stiff loop (k = 1e7 N/m on a torque
        # arm: steps of 4e-8 that no longer shrink); the residual test below still decides
    G = np.abs((np.asarray(loop.phi(X, w, chi_d, f_d)).ravel() - X) / S)
    r = G.max()
    if not r < NOT_AT_REST:
        raise EquilibriumError(f"Newton's step vanished with Φ(X) − X = {r:.3g} of what counts as small in "
                               f"{loop.names[int(np.argmax(G))]}: no equilibrium")
    y = X[loop.parts["plant"]]
    p, _, F, _, _ = (np.asarray(v).ravel() for v in loop.outputs(y, np.zeros(loop.outputs.size1_in(1))))
    return Equilibrium(X, float(r), it, p, F, np.asarray(f_d, float), A_at_X)


def solve(loop, plant, chi_d, K_n: float, axis: int, q_guess, w=None, f_d=None, guess=None) -> Equilibrium:
    """The equilibrium of `loop` (whose plant is `plant`) holding χ_d and Gf_d (default the spec's):
    `newton` from `guess` (an X, such as a neighbouring stiffness's equilibrium: continuation,
    vdcgen.analysis.continuation), else from the static guess of the module docstring. K_n is the
    target stiffness along the compliant task axis `axis`, the one along the plane's normal."""
    w = np.zeros(3) if w is None else np.asarray(w, float)
    f_d = loop.f_d if f_d is None else np.asarray(f_d, float)
    chi_d = np.asarray(chi_d, float)
    if guess is not None:
        return newton(loop, guess, w, chi_d, f_d)
    chi = chi_d.copy()
    c = plant.contact
    if c.active:
        axes = plant.model.spec.contact.axes
        n = np.asarray(c.normal)[["xyz".index(a) for a in axes if a in "xyz"]]
        lin = [k for k, a in enumerate(axes) if a in "xyz"]
        p0 = np.asarray(c.point)[["xyz".index(a) for a in axes if a in "xyz"]]
        s_d = float((chi_d[lin] - p0) @ n) + touch_offset(plant, chi_d, q_guess) @ np.asarray(c.normal)
        if s_d < 0 or f_d[lin] @ n < 0:
            s = contact_height(K_n, s_d, c, float(f_d[lin] @ n))
            chi[lin] = chi_d[lin] + (s - s_d) * n
    y0 = static_plant_state(plant, chi, q_guess, w)
    return newton(loop, controller_guess(loop, y0, chi_d, w, f_d), w, chi_d, f_d)
