"""Rigid body in its own frame {A}: (E-2), (E-3), (P-17), (P-23).

The 6×13 regressor Y_A is *derived*, not typed: sympy builds M dV_r + C(ω) V_r + G from the
primitive inertial parameters, rewrites the inertia products by θ8..θ10, and reads off the
coefficient of every θ_i. The derivation fails loudly if the result were not linear in θ.
The exact expression is then carried into CasADi SX for code generation.

The CasADi function is kept, serialized by CasADi, in `$VDCGEN_CACHE/regressor` (else
~/.cache/vdcgen/regressor) under a key of this file's source and the CasADi and sympy versions:
a process that finds it there (`vdcgen simulate`) reads it instead of deriving it (≈ 0.16 s) and
never imports sympy; a new key derives it from sympy again. tests/model/test_regressor_cache.py
checks that the kept function is the derived one. Its content hash is recorded beside it and
checked before it is read (vdcgen.caches): an edited or truncated one is derived again, with a
one-line warning.
"""
from __future__ import annotations

import hashlib
import os
import uuid
from functools import lru_cache
from pathlib import Path

import casadi as ca
import numpy as np

from .. import caches
from ..errors import VdcgenError
from ..mathops import sp, sympy_version

THETA_NAMES = ("m", "m_rx", "m_ry", "m_rz", "m_rx2", "m_ry2", "m_rz2",
               "m_rxry-Ixy", "m_rxrz-Ixz", "m_ryrz-Iyz", "Ixx", "Iyy", "Izz")


def theta(mass: float, com, inertia) -> np.ndarray:
    """θ_A in the order of (E-3) (inertia about the COM, URDF convention)."""
    m = float(mass)
    rx, ry, rz = (float(c) for c in com)
    I = np.asarray(inertia, dtype=float)
    return np.array([m, m * rx, m * ry, m * rz, m * rx * rx, m * ry * ry, m * rz * rz,
                     m * rx * ry - I[0, 1], m * rx * rz - I[0, 2], m * ry * rz - I[1, 2],
                     I[0, 0], I[1, 1], I[2, 2]])


def spatial_inertia(mass: float, com, inertia) -> np.ndarray:
    """M_A of (E-2), numeric: [[m I3, −m r×], [m r×, I − m r× r×]] about the frame origin."""
    m, r, I = float(mass), np.asarray(com, float), np.asarray(inertia, float)
    rx = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    return np.block([[m * np.eye(3), -m * rx], [m * rx, I - m * rx @ rx]])


# ---------------------------------------------------------------- sympy definitions
def _skew(a):
    return sp.Matrix([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


@lru_cache(maxsize=None)
def symbols():
    """Symbols of the generic body: primitive parameters and the motion arguments."""
    m = sp.Symbol("m", positive=True)
    r = sp.Matrix(sp.symbols("r_x r_y r_z", real=True))
    Ixx, Iyy, Izz, Ixy, Ixz, Iyz = sp.symbols("I_xx I_yy I_zz I_xy I_xz I_yz", real=True)
    I = sp.Matrix([[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]])
    w = sp.Matrix(sp.symbols("omega_x omega_y omega_z", real=True))
    Vr = sp.Matrix(sp.symbols("Vr_0:6", real=True))
    dVr = sp.Matrix(sp.symbols("dVr_0:6", real=True))
    g = sp.Matrix(sp.symbols("g_x g_y g_z", real=True))
    th = sp.Matrix(sp.symbols("theta_1:14", real=True))
    return dict(m=m, r=r, I=I, w=w, Vr=Vr, dVr=dVr, g=g, theta=th)


def mass_matrix(m, r, I):
    """M_A = [[m I3, −m r×], [m r×, I − m r× r×]]."""
    rx = _skew(r)
    return sp.BlockMatrix([[m * sp.eye(3), -m * rx], [m * rx, I - m * rx * rx]]).as_explicit()


def coriolis_matrix(m, r, I, w):
    """C_A(ω) = [[m ω×, −m ω× r×], [m r× ω×, ω× I + I ω× − m r× ω× r×]]  (skew-symmetric)."""
    rx, wx = _skew(r), _skew(w)
    return sp.BlockMatrix([[m * wx, -m * wx * rx],
                           [m * rx * wx, wx * I + I * wx - m * rx * wx * rx]]).as_explicit()


def gravity_vector(m, r, g):
    """G_A = −[m Ag; m r× Ag]."""
    return -sp.Matrix.vstack(m * g, m * _skew(r) * g)


def theta_symbolic(m, r, I):
    return sp.Matrix([m, m * r[0], m * r[1], m * r[2], m * r[0] ** 2, m * r[1] ** 2, m * r[2] ** 2,
                      m * r[0] * r[1] - I[0, 1], m * r[0] * r[2] - I[0, 2], m * r[1] * r[2] - I[1, 2],
                      I[0, 0], I[1, 1], I[2, 2]])


def dynamics_expression():
    """M dV_r + C(ω) V_r + G (P-23, right-hand side) in the primitive parameters."""
    s = symbols()
    return (mass_matrix(s["m"], s["r"], s["I"]) * s["dVr"]
            + coriolis_matrix(s["m"], s["r"], s["I"], s["w"]) * s["Vr"]
            + gravity_vector(s["m"], s["r"], s["g"]))


@lru_cache(maxsize=None)
def regressor_sympy() -> sp.Matrix:
    """Derive Y_A (6×13) with Y_A θ_A ≡ M dV_r + C(ω) V_r + G (P-23)."""
    s = symbols()
    m, r, I, th = s["m"], s["r"], s["I"], s["theta"]
    # products of inertia only enter through θ8..θ10 = m r_i r_j − I_ij
    t8, t9, t10, t11, t12, t13 = th[7], th[8], th[9], th[10], th[11], th[12]
    subs = {I[0, 1]: m * r[0] * r[1] - t8, I[0, 2]: m * r[0] * r[2] - t9,
            I[1, 2]: m * r[1] * r[2] - t10, I[0, 0]: t11, I[1, 1]: t12, I[2, 2]: t13}
    expr = dynamics_expression().xreplace(subs).expand()
    gens = [m, r[0], r[1], r[2], t8, t9, t10, t11, t12, t13]
    # monomial (exponents in gens) → θ index
    e = lambda **k: tuple(k.get(n, 0) for n in ("m", "x", "y", "z", "t8", "t9", "t10", "t11", "t12", "t13"))
    monomial_to_theta = {
        e(m=1): 0, e(m=1, x=1): 1, e(m=1, y=1): 2, e(m=1, z=1): 3,
        e(m=1, x=2): 4, e(m=1, y=2): 5, e(m=1, z=2): 6,
        e(t8=1): 7, e(t9=1): 8, e(t10=1): 9, e(t11=1): 10, e(t12=1): 11, e(t13=1): 12,
    }
    Y = sp.zeros(6, 13)
    for i in range(6):
        poly = sp.Poly(expr[i], *gens)
        for monom, coeff in poly.terms():
            if monom not in monomial_to_theta:
                raise ArithmeticError(f"row {i}: term {sp.Mul(*[g**k for g, k in zip(gens, monom)])} "
                                      "is not linear in θ_A; the 13-parameter form does not hold")
            Y[i, monomial_to_theta[monom]] += coeff
    return Y


# ---------------------------------------------------------------- CasADi carriers
def _to_casadi(exprs, args_sym, args_sx):
    f = sp.lambdify(args_sym, exprs, modules=[{"sin": ca.sin, "cos": ca.cos, "sqrt": ca.sqrt}])
    return f(*args_sx)


CACHE_SCHEME = "vdcgen-regressor-1"     # bump to invalidate every kept regressor


def regressor_cache_path() -> Path:
    """Where the derived regressor is kept for this source and these CasADi and sympy versions."""
    parts = [CACHE_SCHEME.encode(), Path(__file__).read_bytes(), ca.__version__.encode(),
             sympy_version().encode()]
    name = hashlib.sha256(b"\0".join(parts)).hexdigest()[:32]
    return caches.directory("regressor") / f"{name}.casadi"


@lru_cache(maxsize=None)
def regressor_function() -> ca.Function:
    """regressor(omega[3], V_r[6], dV_r[6], g[3]) → Y[6×13], generic for every body: the kept one
    (regressor_cache_path) if it is there, else derived (derive_regressor_function) and kept."""
    path = regressor_cache_path()
    if caches.verified(path, "regressor"):          # its content hash checked before it is read
        try:
            return ca.Function.deserialize(caches.read_bytes(path).decode())
        except (OSError, RuntimeError, UnicodeDecodeError):
            pass                        # unreadable: derive it
    f = derive_regressor_function()
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        text = f.serialize().encode()
        with open(tmp, "xb") as out:
            out.write(text)
        caches.seal(path, hashlib.sha256(text).hexdigest())     # the record first, then the entry
        os.replace(tmp, path)
    except (OSError, VdcgenError):
        pass                            # a cache that cannot be written only costs the next run time
    finally:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass
    return f


def derive_regressor_function() -> ca.Function:
    """The regressor function from Y_A of sympy (regressor_sympy), carried into CasADi SX."""
    s = symbols()
    Y = regressor_sympy()
    w, Vr, dVr, g = ca.SX.sym("omega", 3), ca.SX.sym("V_r", 6), ca.SX.sym("dV_r", 6), ca.SX.sym("g", 3)
    args_sym = list(s["w"]) + list(s["Vr"]) + list(s["dVr"]) + list(s["g"])
    args_sx = [w[i] for i in range(3)] + [Vr[i] for i in range(6)] + [dVr[i] for i in range(6)] + [g[i] for i in range(3)]
    entries = _to_casadi([Y[i, j] for j in range(13) for i in range(6)], args_sym, args_sx)
    Ysx = ca.reshape(ca.vertcat(*[ca.SX(e) for e in entries]), 6, 13)
    return ca.Function("regressor", [w, Vr, dVr, g], [Ysx], ["omega", "V_r", "dV_r", "g"], ["Y"])


def body_matrices(mass: float, com, inertia):
    """Numeric-parameter CasADi functions M_A(), C_A(ω), G_A(g) for one body."""
    s = symbols()
    num = {s["m"]: sp.Float(mass)}
    num.update({s["r"][i]: sp.Float(float(com[i])) for i in range(3)})
    I = np.asarray(inertia, dtype=float)
    for (i, j) in [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]:
        num[s["I"][i, j]] = sp.Float(I[i, j])
    M = mass_matrix(s["m"], s["r"], s["I"]).xreplace(num)
    C = coriolis_matrix(s["m"], s["r"], s["I"], s["w"]).xreplace(num)
    G = gravity_vector(s["m"], s["r"], s["g"]).xreplace(num)
    w, g = ca.SX.sym("omega", 3), ca.SX.sym("g", 3)
    conv = lambda Mx, args_sym, args_sx: ca.reshape(ca.vertcat(*[ca.SX(e) for e in _to_casadi(
        [Mx[i, j] for j in range(Mx.shape[1]) for i in range(Mx.shape[0])], args_sym, args_sx)]),
        Mx.shape[0], Mx.shape[1])
    return (conv(M, [], []), conv(C, list(s["w"]), [w[i] for i in range(3)]),
            conv(G, list(s["g"]), [g[i] for i in range(3)]), w, g)
