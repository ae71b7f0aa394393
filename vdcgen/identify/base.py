"""The base parameters of a machine: the identifiable linear combinations of its objects' θ_A.

The joint torques are linear in the stacked θ = [θ_A1; θ_A2; ...] of (E-3) (13 per VDC object):

    τ(q, q̇, q̈) = W(q, q̇, q̈) θ                                                    (E-65)

W is vdcgen's own (P-23) regressor Y_A of every object, carried to the joints by the backward
recursion (P-18), (E-8) (`joint_regressor_function`). Stacked over random states, the columns of
W that are linearly independent are found by QR with column pivoting, W_s P = Q R; with r the
numerical rank (|R_kk| > RANK_TOLERANCE |R_11|), the first r pivoted columns are independent and
the others are combinations of them, R_12 = R_11 K:

    W θ = W_1 θ_b,   θ_b = θ_1 + K θ_2 = B θ                                        (E-66)

θ_1, θ_2 the independent and dependent entries of θ, W_1 the independent columns. θ_b is what
any experiment can identify; `vdcgen excite` conditions W_1 over a trajectory, `identify` fits θ_b.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.linalg

from ..dynamics.rigid_body import THETA_NAMES

RANK_TOLERANCE = 1e-8      # |R_kk| / |R_11| below this: a dependent column (W scaled per column first)
SAMPLES = 40               # random states stacked
SEED = 0


@dataclass(frozen=True)
class BaseParameters:
    """The base-parameter map (E-66) of one model."""
    names: tuple            # every entry of θ: "<object>.<θ name>"
    independent: np.ndarray  # indices into θ of the r independent columns (the pivoted order)
    dependent: np.ndarray    # indices of the others
    K: np.ndarray            # r × (p − r): θ_b = θ[independent] + K θ[dependent]
    tolerance: float

    @property
    def rank(self) -> int:
        return len(self.independent)

    @property
    def B(self) -> np.ndarray:
        """r × p: θ_b = B θ."""
        B = np.zeros((self.rank, len(self.names)))
        B[:, self.independent] = np.eye(self.rank)
        B[:, self.dependent] = self.K
        return B

    def base_theta(self, theta) -> np.ndarray:
        return self.B @ np.asarray(theta, float)

    def base_regressor(self, W) -> np.ndarray:
        """W_1: the independent columns of W (rows × p, or states × n × p)."""
        return np.asarray(W)[..., self.independent]

    def combinations(self, digits: int = 4) -> list[str]:
        """Each θ_b entry as text: `name + k name + ...` (coefficients below 1e-12 left out)."""
        out = []
        for i, c in enumerate(self.independent):
            terms = [self.names[c]] + [f"{self.K[i, k]:+.{digits}g} {self.names[d]}"
                                       for k, d in enumerate(self.dependent) if abs(self.K[i, k]) > 1e-12]
            out.append(" ".join(terms))
        return out


def theta_names(model) -> tuple:
    return tuple(f"{o.name}.{t}" for o in model.objects for t in THETA_NAMES)


def theta_vector(model) -> np.ndarray:
    """θ of the model: every object's θ_A (E-3), in model.objects' order."""
    return np.concatenate([np.asarray(o.theta, float) for o in model.objects])


def joint_regressor_function(model) -> ca.Function:
    """(q, q̇, q̈) → W (n × 13 objects) of (E-65): τ = W θ by the recursion with V_r = V, the Y_A θ_A
    of (P-23) per object carried to the joints by (P-18), (E-8). Linear in θ, so W is its
    exact Jacobian."""
    kept = model.__dict__.get("_joint_regressor")
    if kept is not None:
        return kept
    rec, n = model.recursion, model.n_dof
    q, dq, ddq = ca.MX.sym("q", n), ca.MX.sym("dq", n), ca.MX.sym("ddq", n)
    th = ca.MX.sym("theta", 13 * len(model.objects))
    V, dV, g = rec.forward_pass(q, dq, dq, ddq)
    Fstar = {o.name: ca.mtimes(rec.regressor(V[o.name][3:], V[o.name], dV[o.name], g[o.name]), th[13 * i:13 * i + 13])
             for i, o in enumerate(model.objects)}
    _, tau = rec.backward_pass(q, Fstar)
    W = ca.Function("W_theta", [q, dq, ddq, th], [ca.jacobian(tau, th)])      # free of θ in value: linear
    f = ca.Function("joint_regressor", [q, dq, ddq], [W(q, dq, ddq, ca.DM.zeros(th.shape))], ["q", "dq", "ddq"], ["W"])
    model.__dict__["_joint_regressor"] = f
    return f


def random_states(model, samples: int, seed: int = SEED):
    """(Q, dQ, ddQ), each samples × n: q uniform within the joint limits (±π without), q̇ and q̈
    standard normal."""
    rng = np.random.default_rng(seed)
    lo = np.array([j.lower if j.lower is not None else -np.pi for j in model.joints])
    hi = np.array([j.upper if j.upper is not None else np.pi for j in model.joints])
    n = model.n_dof
    return lo + (hi - lo) * rng.random((samples, n)), rng.standard_normal((samples, n)), rng.standard_normal((samples, n))


def stacked_regressor(model, Q, dQ, ddQ) -> np.ndarray:
    """W at every state, stacked: (states · n) × p."""
    N = len(Q)
    f = joint_regressor_function(model).map(N)
    W = np.array(f(np.asarray(Q, float).T, np.asarray(dQ, float).T, np.asarray(ddQ, float).T))  # n × (N·p)
    p = 13 * len(model.objects)
    return W.reshape(model.n_dof, N, p).transpose(1, 0, 2).reshape(N * model.n_dof, p)


def reduce(W: np.ndarray, names, tol: float = RANK_TOLERANCE) -> BaseParameters:
    """(E-66) of a stacked regressor W: QR with column pivoting (scipy.linalg.qr) of W scaled to
    unit column norms (zero columns left at zero), rank r by |R_kk| > tol |R_11|."""
    W = np.asarray(W, float)
    norms = np.linalg.norm(W, axis=0)
    scale = np.where(norms > 0, norms, 1.0)
    _, R, P = scipy.linalg.qr(W / scale, mode="economic", pivoting=True)
    d = np.abs(np.diag(R))
    r = int(np.sum(d > tol * d[0])) if d.size and d[0] > 0 else 0
    ind, dep = P[:r], P[r:]
    # R_11 K_s = R_12 in the scaled columns; back to θ's units: θ_b = θ_1 + K θ_2
    Ks = scipy.linalg.solve_triangular(R[:r, :r], R[:r, r:]) if r else np.zeros((0, len(dep)))
    K = Ks * scale[ind][:, None] ** -1 * scale[dep][None, :]
    # zero columns are dependent with coefficient 0 (already: R_12's columns are 0)
    return BaseParameters(tuple(names), np.asarray(ind), np.asarray(dep), K, tol)


def base_parameters(model, samples: int = SAMPLES, seed: int = SEED, tol: float = RANK_TOLERANCE) -> BaseParameters:
    """The base-parameter map (E-66) of `model` from its regressor (E-65) at `samples` random
    states (`random_states`)."""
    return reduce(stacked_regressor(model, *random_states(model, samples, seed)), theta_names(model), tol)
