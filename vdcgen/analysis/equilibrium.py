"""The loop's equilibria: Φ(X) = X, solved by Newton's method with the exact Jacobian A − I.

The start is a static guess (`static_guess`):

    χ       the impedance equilibrium along the compliant axis: K_d,y (Y − Y_d) = Fn(Y), i.e.
            Y = (K_d,y Y_d + k Y_s) / (K_d,y + k) for a linear contact; X = X_d; no contact: χ = χ_d
    q       inverse kinematics (vdcgen.sim.preflight)
    p_a,b   holding gravity and the contact force, at the pressure level where the open edges pass
            the same flow: c_in² (p_in − p) = c_out² (p − p_out) on each side of the piston
    x_c     a few steps of the controller at that plant state: its bumpless first step starts every
            filter at rest; the delay holds the last command
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.linalg import lu_factor, lu_solve

from ..dynamics.cylinder import lever
from ..errors import VdcgenError
from ..plant.contact import contact_force
from ..sim.preflight import inverse_kinematics

MAX_ITERATIONS = 40
TOLERANCE = 1e-8          # on the scaled Newton step (`scales`)
CONTROLLER_STEPS = 5      # controller steps at the static plant state, for the guess


class EquilibriumError(VdcgenError):
    """Newton's method found no equilibrium of the loop."""


@dataclass
class Equilibrium:
    X: np.ndarray
    residual: float            # max |Φ(X) − X| / scale
    iterations: int
    chi: np.ndarray            # the tool point
    F_env: np.ndarray          # the environment's force on the tool


def contact_height(K_y: float, y_d: float, contact) -> float:
    """Y where K_d,y (Y − Y_d) = Fn(Y) at rest, by bisection between Y_d and the surface."""
    lo, hi = y_d, contact.y_surface
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        fn = contact.k * max(contact.y_surface - mid, 0.0) ** contact.n
        lo, hi = (mid, hi) if K_y * (mid - y_d) < fn else (lo, mid)
    return 0.5 * (lo + hi)


def holding_pressures(c, force: float) -> tuple[float, float]:
    """(pa, pb) giving the piston force `force` at the level where the spool, open on the edge that
    feeds the leakage cl (pa − pb), passes equal flows in and out (module docstring)."""
    h, v = c.chambers, c.valve
    pS, pR = h.p_supply, h.p_return
    M = lambda c_in, c_out: np.array([[h.Aa, -h.Ab], [c_in ** 2, c_out ** 2]])   # noqa: E731
    # forward (s > 0): c_in² (pS − pa) = c_out² (pb − pR); backward: c_in² (pa − pR) = c_out² (pS − pb)
    pa, pb = np.linalg.solve(M(v.cp1, v.cn2), [force, v.cp1 ** 2 * pS + v.cn2 ** 2 * pR])
    if h.leakage * (pa - pb) < 0:
        pa, pb = np.linalg.solve(M(v.cn1, v.cp2), [force, v.cn1 ** 2 * pR + v.cp2 ** 2 * pS])
    if not (pR <= pa <= pS and pR <= pb <= pS):
        raise EquilibriumError(f"{c.name} cannot hold {force:.4g} N between the return and supply pressures "
                               f"(it would need pa = {pa / 1e6:.3g} MPa, pb = {pb / 1e6:.3g} MPa)")
    return float(pa), float(pb)


def static_plant_state(plant, chi, q_guess, w) -> np.ndarray:
    """The plant at rest with the tool at χ, its cylinders holding gravity, contact and w."""
    q = inverse_kinematics(plant, chi, q_guess)
    p, _, J = plant.tool(q, np.zeros(plant.n))
    F = np.asarray(contact_force(plant.contact, p, np.zeros(2)), float) + w
    tau = pin.computeGeneralizedGravity(plant.pin, plant.data, q) - J.T @ F
    z = []
    for k, c in enumerate(plant.cylinders):
        pa, pb = holding_pressures(c, float(tau[k] / lever(c.linkage, q[k])))
        z += [0.0, 0.0, pa, pb]
    return np.concatenate([q, np.zeros(plant.n), z])


def controller_guess(loop, y, chi_d, w) -> np.ndarray:
    """X at the plant state y: the controller's bumpless first step, CONTROLLER_STEPS more with
    the plant held, and the last command in every delay slot."""
    inputs = [np.asarray(v, float).ravel() for v in loop.readings(y, w)[:5]]
    names = loop.step.name_out()
    xc = loop.frozen.copy()
    xc[loop.started] = 0.0
    zero = np.zeros(len(chi_d))
    for _ in range(CONTROLLER_STEPS + 1):
        out = dict(zip(names, loop.step(xc, chi_d, zero, zero, loop.f_d, *inputs)))
        xc = loop.frozen.copy()
        xc[loop.free] = np.asarray(out["state_next"]).ravel()[loop.free]
    return loop.pack(y, xc, np.asarray(out["u"]).ravel())


SCALES = {"q": 1e-3, "dq": 1e-3, "spool": 1e-3, "spool_rate": 1e-1, "pa": 1e4, "pb": 1e4,
          "f_pr_prev": 10.0, "df_pr_filtered": 1e3, "f_filt": 10.0, "f_filt_rate": 10.0, "dq_prev": 1e-3,
          "ddq_filt": 1e-2, "delayed_u": 1e-4}


def scales(loop) -> np.ndarray:
    """What counts as small in each entry of X, by its name: 1 mrad (mm), 1 mrad/s, 1e-3 of the
    spool stroke, 10 kPa, 10 N (and 10 N/s of the force filter), 1 kN/s (ḟ_pr), 10 mrad/s², 1e-4 of a
    command; 1e-3 otherwise."""
    def scale(name: str) -> float:
        head = name.split("[")[0]
        head = head.split(".")[-1] if "." in head else head
        return SCALES.get("delayed_u" if head.startswith("delayed_u") else head, 1e-3)
    return np.array([scale(nm) for nm in loop.names])


def _correction(loop, lu, Z, w, chi_d, S) -> float:
    """The size of the simplified Newton correction at Z (inf where Φ is not finite)."""
    G = (np.asarray(loop.phi(Z, w, chi_d)).ravel() - Z) / S
    return float(np.abs(lu_solve(lu, G, check_finite=False)).max()) if np.all(np.isfinite(G)) else np.inf


def newton(loop, X0, w, chi_d) -> Equilibrium:
    """Φ(X, w, χ_d) = X from X0 by Newton's method on the scaled system, each step damped by the natural
    monotonicity test (the next simplified Newton correction must be smaller than this one), which
    does not depend on how the entries are scaled."""
    X, S = np.array(X0, float), scales(loop)
    I = np.eye(len(X))
    for it in range(MAX_ITERATIONS):
        Xn, A = (np.asarray(v) for v in loop.linear(X, w, chi_d)[:2])
        M = (A - I) * S[None, :] / S[:, None]
        if not (np.all(np.isfinite(M)) and np.all(np.isfinite(Xn))):
            raise EquilibriumError("the loop is not finite on the way to its equilibrium")
        lu = lu_factor(M, check_finite=False)
        dX = lu_solve(lu, -(Xn.ravel() - X) / S)
        size = np.abs(dX).max()
        if not np.isfinite(size):
            raise EquilibriumError("the loop's Jacobian is singular: no isolated equilibrium")
        if size < TOLERANCE:
            break
        t = 1.0
        while t > 1e-3 and not _correction(loop, lu, X + t * S * dX, w, chi_d, S) < size:
            t *= 0.5
        X = X + t * S * dX
    else:
        raise EquilibriumError(f"no equilibrium of the loop after {MAX_ITERATIONS} Newton steps "
                               f"(scaled Newton step {size:.3g})")
    r = np.abs((np.asarray(loop.phi(X, w, chi_d)).ravel() - X) / S).max()
    p, _, F, _ = (np.asarray(v).ravel() for v in loop.outputs(X[loop.parts["plant"]]))
    return Equilibrium(X, float(r), it, p, F)


def solve(loop, plant, chi_d, K_y: float, q_guess, w=None) -> Equilibrium:
    """The equilibrium of `loop` (whose plant is `plant`) holding χ_d: the static guess of the
    module docstring, then `newton`. K_y is the target stiffness along the compliant axis Y."""
    w = np.zeros(2) if w is None else np.asarray(w, float)
    chi_d = np.asarray(chi_d, float)
    chi = chi_d.copy()
    surface = plant.contact.y_surface
    if surface is not None and chi_d[1] < surface:
        chi[1] = contact_height(K_y, chi_d[1], plant.contact)
    y0 = static_plant_state(plant, chi, q_guess, w)
    return newton(loop, controller_guess(loop, y0, chi_d, w), w, chi_d)
