"""The runtime parameters of the step: every tunable in one vector of named blocks, the step's
`params` input, so that a controller is retuned on the target without regenerating it.

Blocks, in order (m task axes, per object and per cylinder):
    D_d, K_d                 m    the target impedance (P-30), diagonal
    Lambda_f, Lambda_chi     m    the gains of (P-31), diagonal; used when condition_1 is 0
    condition_1              1    1: the step uses Λ_f = D_d⁻¹ (P-32), Λ_χ = K_d D_d⁻¹ (P-33)
    <object>.K            6|36    K_A of (P-22): its diagonal when the spec's K_A is diagonal, however
                                  given (a 6-vector, a diagonal matrix, or bandwidth · M_A of a body
                                  whose COM is at its frame's origin with principal axes along it);
                                  else 6×6 column-major
    <object>.rho            13    ρ_A of (P-25)
    <object>.theta_lo/hi    13    the projection's bounds (P-3)
    <joint>.<gain>           1    every actuator's own gains (vdcgen.controller.actuators: GAINS); a
                                  hydraulic one's force-loop gains k_x, k_f (E-20) and its ḟ_pr
                                  filter's force_rate_cutoff [Hz] (E-25)
    filter_cutoff            1    Hz: the joint-rate and q̈_r low-passes (E-24), (E-25)
    force_filter_cutoff      1    Hz: the contact force's low-pass (E-25), only with `type: lowpass`
    jacobian_damping         1    λ of the damped inverse (E-23)
    plausible.q_lo, q_hi, rate   n    the sensors' plausible range and rate (E-40)-(E-44), in the q
                                  input's units; a cylinder joint's rate is its piston's [m/s]
    plausible.p_lo, p_hi, p_rate  per hydraulic actuator: chamber pressures [Pa], their rate [Pa/s]
    plausible.f_max, f_stiffness  m: |f_contact| [N, N m] and the stiffness of its rate bound
    hold_samples             1    bad samples in a row held at the last good value before a fault (E-44)
    <joint>.slew             1    the command's slew limit [u/s] (E-45), per actuator that has one
    recovery_time            1    s: the command's ramp from 0 after a fault (E-45)
    blend_time               1    s: a retuned gain's move to its new value (E-46)

What stays fixed in the code: the sample time Ts, the model (θ nominal, geometry, hydraulics), the
ramp filter (E-30) and the redundancy's posture. Gf_d is the step's `f_d` input, every sample.

`conditions(model, P)` is what `vdcgen check` proves for diagonal gains, as conditions on P
(1 = violated), written once over CasADi: `<name>_params_check` in the C is this expression.
It adds the arithmetic the step needs (the gains of (P-31) and the filter factors (E-25) stay in
double's range) and the retune box: `retune_box(model)`, the range of every runtime gain that
`vdcgen compile` verified (the spec's `retune:`; without it the spec's own value).
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ..errors import SpecError
from . import actuators as kinds
from . import fault
from .filters import lowpass_factor
from .impedance import A1 as A1_of, ROTATIONAL, condition_1_diagonal, gains
from .layout import Block, theta_bounds
from .plausibility import sensor_bounds, slew_bounds, slew_floors
from ..scalar import DOUBLE, Scalar

# the codes of <name>_params_check (bits; 0 = every condition holds)
CHECK = {
    "NONFINITE": (1, "a parameter is NaN or +-Inf"),
    "POSITIVITY": (2, "D_d, K_d, Lambda_f, Lambda_chi not > 0, a rho, k_x or k_f or the Jacobian damping < 0, "
                      "or a K_A not symmetric positive definite"),
    "LEMMA_6": (4, "neither Condition 1 (P-32), (P-33) nor Lemma 6's (P-35) Lambda_f >= D_d^-1 and "
                   "(P-36) Lambda_chi <= K_d Lambda_f"),
    "ORIENTATION": (8, "A1 = 2 D_d Lf K_d - Lchi D_d - K_d differs across the rotational axes ((P-47) unproved, E-35)"),
    "FILTER": (16, "a filter cutoff whose alpha = exp(-2 pi f_c Ts) of the low-pass (E-25) is not strictly "
                   "between 0 and 1 as the emitted type computes it (f_c <= 0, or so small or large that it rounds to 1 or 0)"),
    "BOUNDS": (32, "a projection bound theta_lo above theta_hi (P-3)"),
    "RETUNE_BOX": (64, "a gain outside the box vdcgen compile verified (the spec's retune:, default its own "
                       "values; condition_1 as the spec's)"),
    "OVERFLOW": (128, "Lambda_f (P-32) or Lambda_chi (P-33) so large that (P-31) at the largest errors the step "
                      "accepts leaves the step's finite range (e.g. a D_d near 0)"),
    "SUPERVISION": (256, "a plausibility range not in order or a rate, force bound or slew limit not > 0; "
                         "hold_samples, recovery_time or blend_time < 0 (E-40)-(E-46)"),
}
# the gains that a retune blends into the step over blend_time (E-46): those that act on u at
# once (ρ acts through θ̂, which moves continuously anyway)
GAIN_BLOCKS = ("D_d", "K_d", "Lambda_f", "Lambda_chi", ".K", "filter_cutoff", "force_filter_cutoff",
               "jacobian_damping", *sorted({f".{g}" for k in kinds.KINDS.values() for g in k.GAINS}))


def is_gain(block: str) -> bool:
    return any(block == g or (g.startswith(".") and block.endswith(g)) for g in GAIN_BLOCKS)

# The arithmetic the step needs comes from its type's range and epsilon (vdcgen.scalar: alpha_one,
# alpha_zero, finite_max, rtol, tiny; docs/equations.md, the step's arithmetic)

# The box (`retune:`, vdcgen.spec.parse.retune.gain_names) covers the gains (GAIN_BLOCKS and ρ) and
# condition_1 (a switch, held at the spec's); not the projection bounds (BOUNDS checks their order)
# nor the supervision's parameters (SUPERVISION checks them)


class ParamLayout:
    def __init__(self, blocks: tuple[Block, ...], objects: tuple[str, ...], actuator_gains: tuple[str, ...],
                 rotational: tuple[int, ...], Ts: float, box=None):
        self.blocks, self.objects, self.rotational = blocks, objects, rotational
        self.actuator_gains = actuator_gains      # every `<joint>.<gain>` block of the actuators
        self.Ts = Ts
        self.box: RetuneBox | None = box      # set by param_layout
        self.slew_floor: dict = {}            # joint → the least slew limit (set by param_layout)

    @property
    def size(self) -> int:
        return self.blocks[-1].start + self.blocks[-1].size

    def size_of(self, name: str) -> int:
        s = self[name]
        return s.stop - s.start

    def has(self, name: str) -> bool:
        return any(b.name == name for b in self.blocks)

    def __getitem__(self, name: str) -> slice:
        for b in self.blocks:
            if b.name == name:
                return b.slice
        raise KeyError(f"no parameter block '{name}'; the blocks are " + ", ".join(b.name for b in self.blocks))


def param_layout(model) -> ParamLayout:
    """The blocks of the params vector, with the retune box of the spec (`retune_box`); built once
    per model."""
    kept = model.__dict__.get("_param_layout")
    if kept is not None:
        return kept
    lay = _blocks(model)
    lay.box = _box(model, lay)
    lay.slew_floor = slew_floors(model)
    model.__dict__["_param_layout"] = lay
    return lay


def _blocks(model) -> ParamLayout:
    spec = model.spec
    m = len(spec.contact.axes)
    sizes = [("D_d", m), ("K_d", m), ("Lambda_f", m), ("Lambda_chi", m), ("condition_1", 1)]
    for o in model.objects:
        k_size = 6 if _is_diagonal(spec_object_gain(model, o)) else 36
        sizes += [(f"{o.name}.K", k_size), (f"{o.name}.rho", 13), (f"{o.name}.theta_lo", 13),
                  (f"{o.name}.theta_hi", 13)]
    actuator_gains = tuple(f"{j.name}.{g}" for j in model.joints for g in kinds.of(j).GAINS)
    sizes += [(g, 1) for g in actuator_gains]
    sizes += [("filter_cutoff", 1)]
    ff = spec.contact.force_filter
    if ff is not None and ff.type == "lowpass":
        sizes += [("force_filter_cutoff", 1)]
    sizes += [("jacobian_damping", 1)]
    n, npr = model.n_dof, len(kinds.reads_pressures(model))
    sizes += [("plausible.q_lo", n), ("plausible.q_hi", n), ("plausible.rate", n)]
    if npr:
        sizes += [("plausible.p_lo", npr), ("plausible.p_hi", npr), ("plausible.p_rate", npr)]
    sizes += [("plausible.f_max", m), ("plausible.f_stiffness", m), ("hold_samples", 1)]
    sizes += [(f"{j}.slew", 1) for j in slew_bounds(model)]
    sizes += [("recovery_time", 1), ("blend_time", 1)]
    blocks, k = [], 0
    for name, size in sizes:
        blocks.append(Block(name, k, size))
        k += size
    rot = tuple(i for i, a in enumerate(spec.contact.axes) if a in ROTATIONAL)
    return ParamLayout(tuple(blocks), tuple(o.name for o in model.objects), actuator_gains, rot, spec.sample_time)


def _is_diagonal(M) -> bool:
    M = np.asarray(M, float)
    return not np.count_nonzero(M - np.diag(np.diag(M)))


def _diagonal(name: str, M, spec) -> np.ndarray:
    M = np.asarray(M, float)
    if not _is_diagonal(M):
        raise SpecError(spec.file, f"impedance.{name}", "is not diagonal",
                        "diagonal gains: the step's runtime parameters hold their diagonals")
    return np.diag(M).copy()


def spec_object_gain(model, obj) -> np.ndarray:
    """K_A of (P-22): the spec's, or bandwidth · M_A at the object's nominal inertia (E-2)."""
    from ..dynamics.rigid_body import spatial_inertia
    c = model.spec.control.for_object(obj.name)
    if c.bandwidth is None:
        return np.array(c.K, float)
    return c.bandwidth * spatial_inertia(obj.mass, obj.com, obj.inertia)


def default_params(model) -> np.ndarray:
    """The parameter vector of the spec (`<name>_params_default`)."""
    return _default_params(model, _blocks(model))


def _default_params(model, lay: ParamLayout) -> np.ndarray:
    spec = model.spec
    z = spec.impedance
    Lf, Lx = gains(z)
    P = np.zeros(lay.size)
    P[lay["D_d"]], P[lay["K_d"]] = _diagonal("D_d", z.D_d, spec), _diagonal("K_d", z.K_d, spec)
    P[lay["Lambda_f"]], P[lay["Lambda_chi"]] = _diagonal("Lambda_f", Lf, spec), _diagonal("Lambda_chi", Lx, spec)
    P[lay["condition_1"]] = 1.0 if z.gains == "condition_1" else 0.0
    for o in model.objects:
        c = spec.control.for_object(o.name)
        lo, hi = theta_bounds(model, o)
        K = np.asarray(spec_object_gain(model, o), float)
        P[lay[f"{o.name}.K"]] = np.diag(K) if lay.size_of(f"{o.name}.K") == 6 else K.flatten(order="F")
        P[lay[f"{o.name}.rho"]] = np.broadcast_to(np.asarray(c.rho, float), 13)
        P[lay[f"{o.name}.theta_lo"]], P[lay[f"{o.name}.theta_hi"]] = lo, hi
    for j in model.joints:
        for g, v in kinds.of(j).gain_defaults(j.actuator).items():
            P[lay[f"{j.name}.{g}"]] = v
    P[lay["filter_cutoff"]] = spec.control.filter_cutoff
    if lay.has("force_filter_cutoff"):
        P[lay["force_filter_cutoff"]] = spec.contact.force_filter.cutoff
    P[lay["jacobian_damping"]] = spec.control.jacobian_damping
    b = sensor_bounds(model)
    for name in ("q_lo", "q_hi", "rate", "p_lo", "p_hi", "p_rate", "f_max", "f_stiffness"):
        if lay.has(f"plausible.{name}"):
            P[lay[f"plausible.{name}"]] = getattr(b, name)
    for j, s in slew_bounds(model).items():
        P[lay[f"{j}.slew"]] = s
    sup = spec.control.supervision
    P[lay["hold_samples"]], P[lay["recovery_time"]], P[lay["blend_time"]] = (
        sup.hold_samples, sup.recovery_time, sup.blend_time)
    return P


def gain_indices(lay: ParamLayout) -> list[int]:
    """The entries of the gain blocks (GAIN_BLOCKS) that the retune box lets change (lo < hi), in
    layout order: what the step blends (E-46). Any other gain can only be its spec value (the step
    refuses anything else), so it has nothing to blend."""
    box = lay.box
    if box is None:
        return []
    varied = {int(i) for i, a, b in zip(box.index, box.lo, box.hi) if a < b}
    return [i for blk in lay.blocks if is_gain(blk.name) for i in range(blk.start, blk.start + blk.size)
            if i in varied]


class RetuneBox:
    """The verified range [lo, hi] of the boxed entries `index` of the params vector (vdcgen compile
    verified the sampled loop there: vdcgen.analysis.retune); `blocks` the boxed blocks' names."""

    def __init__(self, index: np.ndarray, lo: np.ndarray, hi: np.ndarray, blocks: tuple[str, ...], spec_values):
        self.index, self.lo, self.hi, self.blocks = index, lo, hi, blocks
        self.spec_values = np.asarray(spec_values, float)     # the spec's params vector

    @property
    def varied(self) -> np.ndarray:
        """The positions (into index) of the entries that may change: lo < hi."""
        return np.flatnonzero(self.lo < self.hi)

    @property
    def degenerate(self) -> bool:
        """Only the spec's own values: nothing to verify beyond vdcgen check's."""
        return not len(self.varied)

    def of(self, block: slice) -> tuple[list, list] | None:
        """(lo, hi) of one block's entries, None for an unboxed block."""
        pos = [int(np.searchsorted(self.index, i)) for i in range(block.start, block.stop)]
        if not pos or pos[0] >= len(self.index) or self.index[pos[0]] != block.start:
            return None
        return [float(self.lo[k]) for k in pos], [float(self.hi[k]) for k in pos]


def retune_box(model) -> RetuneBox:
    """The box of the spec's `retune:` (vdcgen.spec.schema.Retune) over the params vector."""
    return param_layout(model).box


def _box(model, lay: ParamLayout) -> RetuneBox:
    spec = model.spec
    P = _default_params(model, lay)
    explicit = P[lay["condition_1"]] < 0.5
    index, lo, hi, names = [], [], [], []
    for b in lay.blocks:
        if not (is_gain(b.name) or b.name.endswith(".rho") or b.name == "condition_1") or (
                b.name.startswith("Lambda_") and not explicit):
            continue        # the projection's bounds, the supervision's, and Λ the step does not read under Condition 1
        v, g, path = P[b.slice], spec.retune.range_of(b.name), f"retune.{b.name}"
        a, c = (_per_entry(t, b, spec, path) for t in (g.lo, g.hi))
        if g.kind == "scale":
            a, c = np.minimum(a * v, c * v), np.maximum(a * v, c * v)
        elif np.any(v < a) or np.any(v > c):
            raise spec.error(path, f"[{_shown(a)}, {_shown(c)}] does not contain the spec's value {_shown(v)}",
                             "a range around the spec's own value (it is verified too)")
        index += range(b.start, b.start + b.size)
        lo += list(a)
        hi += list(c)
        names.append(b.name)
    return RetuneBox(np.array(index, int), np.array(lo, float), np.array(hi, float), tuple(names), P)


def _per_entry(t, b: Block, spec, path: str) -> np.ndarray:
    if len(t) not in (1, b.size):
        raise spec.error(path, f"has {len(t)} entries", f"one number for the block or {b.size} (one per entry)")
    return np.broadcast_to(np.asarray(t, float), b.size).copy()


def _shown(v) -> str:
    v = np.atleast_1d(v)
    return f"{v[0]:g}" if len(v) == 1 else "[" + ", ".join(f"{x:g}" for x in v) + "]"


def impedance_gains(lay: ParamLayout, P):
    """(Λ_f, Λ_χ) diagonals the step uses: Condition 1 from D_d, K_d (P-32), (P-33), or as given."""
    Lf1, Lx1 = condition_1_diagonal(P[lay["D_d"]], P[lay["K_d"]])
    c1 = P[lay["condition_1"]] > 0.5
    return ca.if_else(c1, Lf1, P[lay["Lambda_f"]]), ca.if_else(c1, Lx1, P[lay["Lambda_chi"]])


def block_form(lay: ParamLayout, name: str) -> str | None:
    """How a block holds a matrix (the manifest and the FMU say it): K_A is "diagonal" (6 entries)
    or "6x6 column-major" (36); None for the other blocks."""
    if name.endswith(".K"):
        return "diagonal" if lay.size_of(name) == 6 else "6x6 column-major"
    return None


def object_gain(lay: ParamLayout, P, obj: str):
    """K_A of (P-22) from its block: diagonal (6 entries) or full (36, column-major)."""
    k = P[lay[f"{obj}.K"]]
    return ca.diag(k) if lay.size_of(f"{obj}.K") == 6 else ca.reshape(k, 6, 6)


def filter_factor(P, block: slice, Ts: float):
    """α = exp(−2π f_c Ts) of a cutoff parameter   (E-25)"""
    return lowpass_factor(P[block], Ts)


def _leading_pivots(K, tiny: float):
    """The pivots of the Cholesky factorisation of a symmetric 6×6 K: all > 0 iff K ≻ 0 (`tiny`:
    the floor of a square root's argument, the type's smallest normal)."""
    n = K.shape[0]
    L = [[None] * n for _ in range(n)]
    pivots = []
    for j in range(n):
        d = K[j, j] - sum(L[j][k] * L[j][k] for k in range(j))
        pivots.append(d)
        r = ca.sqrt(ca.fmax(d, tiny))
        L[j][j] = r
        for i in range(j + 1, n):
            L[i][j] = (K[i, j] - sum(L[i][k] * L[j][k] for k in range(j))) / r
    return pivots


def conditions(lay: ParamLayout, P, cheap: bool = False, gains=None, scalar: Scalar = DOUBLE) -> dict[str, list]:
    """Each code of CHECK → its conditions (1 = violated) on the parameter vector P (CasADi).

    cheap: only the elementwise domain conditions (positive impedance gains and K_A diagonals; ρ,
    k_x, k_f and the damping not negative; cutoffs with 0 < α < 1; bounds in order; Λ within double's
    range; every gain inside the retune box), the part the step
    itself evaluates every sample (fault PARAMS_INVALID); the full check adds finiteness (the step
    has its own), a full K_A ≻ 0 (a diagonal one is its diagonal > 0), Lemma 6 and the rotational A1. gains: (Λ_f, Λ_χ) if the caller has them already."""
    D, K = P[lay["D_d"]], P[lay["K_d"]]
    Lf, Lx = gains if gains is not None else impedance_gains(lay, P)
    out = {k: [] for k in CHECK}
    out["POSITIVITY"] += [D <= 0, K <= 0, Lf <= 0, Lx <= 0, P[lay["jacobian_damping"]] < 0]
    # one comparison of the smallest: ρ of every object, every actuator's gains ≥ 0
    nonneg = [P[lay[f"{o}.rho"]] for o in lay.objects] + [P[lay[g]] for g in lay.actuator_gains]
    out["POSITIVITY"] += [ca.mmin(ca.vertcat(*nonneg)) < 0]
    # the diagonal of every K_A > 0: all of K_A ≻ 0 for a diagonal block, necessary for a full one
    diagonals = [P[lay[f"{o}.K"]] if lay.size_of(f"{o}.K") == 6 else P[lay[f"{o}.K"]][::7] for o in lay.objects]
    out["POSITIVITY"] += [ca.mmin(ca.vertcat(*diagonals)) <= 0]
    out["BOUNDS"] += [P[lay[f"{o}.theta_lo"]] > P[lay[f"{o}.theta_hi"]] for o in lay.objects]
    cut = [P[lay["filter_cutoff"]]] + ([P[lay["force_filter_cutoff"]]] if lay.has("force_filter_cutoff") else [])
    cut += [P[lay[g]] for g in lay.actuator_gains if g.endswith(".force_rate_cutoff")]
    # 0 < α < 1 of (E-25) as double computes it: x = 2π f_c Ts above ε/4 and below 1075 ln 2   (E-50)
    x = [2.0 * math.pi * c * lay.Ts for c in cut]               # the product of lowpass_factor
    out["FILTER"] += [v <= scalar.alpha_one for v in x] + [v >= scalar.alpha_zero for v in x]
    # (P-31) at the largest force and task errors the step accepts, and their difference over Ts (E-24),
    # inside the finiteness bound: Λ_f · 2 F_max / Ts and Λ_χ · e_max / Ts at most the type's finite_max   (E-50)
    out["OVERFLOW"] += [Lf * (2.0 * P[lay["plausible.f_max"]] / lay.Ts) > scalar.finite_max,
                        Lx * (fault.TASK_ERROR_MAX / lay.Ts) > scalar.finite_max]
    out["SUPERVISION"] += supervision_conditions(lay, P)
    box = lay.box
    if box is not None and len(box.index):
        fixed = box.lo == box.hi               # the spec's value only: one comparison
        same, free = box.index[fixed].tolist(), box.index[~fixed].tolist()
        if same:
            out["RETUNE_BOX"].append(P[same] != ca.DM(box.lo[fixed]))
        if free:
            out["RETUNE_BOX"] += [P[free] < ca.DM(box.lo[~fixed]), P[free] > ca.DM(box.hi[~fixed])]
    if cheap:
        return out
    out["NONFINITE"].append(ca.logic_not(ca.fabs(ca.dot(P, P)) < scalar.finite_bound))
    for o in lay.objects:
        if lay.size_of(f"{o}.K") == 6:          # diagonal: its entries > 0 (above) is K_A ≻ 0
            continue
        KA = object_gain(lay, P, o)
        scale = ca.fmax(ca.mmax(ca.fabs(KA)), scalar.tiny)
        out["POSITIVITY"] += [ca.mmax(ca.fabs(KA - KA.T)) > scalar.rtol * scale]
        out["POSITIVITY"] += [p <= 0 for p in _leading_pivots(0.5 * (KA + KA.T), scalar.tiny)]
    # (P-35) Λ_f ⪰ D_d⁻¹ and (P-36) Λ_χ ⪯ K_d Λ_f, diagonal; Condition 1 meets both with equality
    m35 = Lf - 1.0 / D
    m36 = K * Lf - Lx
    out["LEMMA_6"] += [m35 < -scalar.rtol * ca.fmax(ca.fabs(Lf), ca.fabs(1.0 / D)),
                       m36 < -scalar.rtol * ca.fmax(ca.fabs(K * Lf), ca.fabs(Lx))]
    if len(lay.rotational) > 1:
        # (P-47) on the rotational axes needs A1 there a multiple of I, as vdcgen check's orientation
        # item decides it (|a_i − mean| ≤ rtol max(|a|, 1), 1e-9 in double); under Condition 1 A1 is exactly 0
        A1 = ca.diag(A1_of(ca.diag(D), ca.diag(K), ca.diag(Lf), ca.diag(Lx)))        # (P-46)
        a = [A1[i] for i in lay.rotational]
        mean = sum(a) / len(a)
        tol = scalar.rtol * ca.fmax(ca.mmax(ca.fabs(ca.vertcat(*a))), 1.0)
        c1 = P[lay["condition_1"]] > 0.5
        out["ORIENTATION"] += [ca.logic_and(ca.logic_not(c1), ca.fabs(v - mean) > tol) for v in a]
    return out


HOLD_MAX = 1.0      # s: a held value is never older than this (hold_samples · Ts at most)


def supervision_conditions(lay: ParamLayout, P) -> list:
    """(E-40)-(E-46): ranges in order; rates and force bounds > 0; each slew limit at least its
    floor (full scale, or the effort limit, per second: a slower one would freeze the valve);
    hold_samples · Ts in [0, HOLD_MAX]; the times >= 0."""
    out = [P[lay["plausible.q_lo"]] >= P[lay["plausible.q_hi"]]]
    positive = [P[lay["plausible.rate"]], P[lay["plausible.f_max"]], P[lay["plausible.f_stiffness"]]]
    if lay.has("plausible.p_lo"):
        out.append(P[lay["plausible.p_lo"]] >= P[lay["plausible.p_hi"]])
        positive.append(P[lay["plausible.p_rate"]])
    out.append(ca.mmin(ca.vertcat(*positive)) <= 0)
    out += [P[lay[f"{j}.slew"]] < floor for j, floor in lay.slew_floor.items()]
    times = ca.vertcat(P[lay["hold_samples"]], P[lay["recovery_time"]], P[lay["blend_time"]])
    out += [ca.mmin(times) < 0, P[lay["hold_samples"]] * lay.Ts > HOLD_MAX]
    return out


def check_code(lay: ParamLayout, P, cheap: bool = False, gains=None, scalar: Scalar = DOUBLE):
    """The code of <name>_params_check: the sum of the CHECK bits whose conditions are violated,
    with the bounds of the type it runs in (vdcgen.scalar)."""
    code = 0
    for name, conds in conditions(lay, P, cheap, gains, scalar).items():
        if conds:
            code = code + ca.if_else(_count(conds) > 0, CHECK[name][0], 0)
    return code


def _count(conds):
    """How many of the 0/1 conditions hold, summed as a balanced tree: a short dependency chain where
    an fmax chain over the hundreds of boxed entries of a 7-joint arm costs microseconds."""
    terms = [e for c in conds for e in ca.vertsplit(ca.vec(c))]
    while len(terms) > 1:
        terms = [terms[i] + terms[i + 1] if i + 1 < len(terms) else terms[i] for i in range(0, len(terms), 2)]
    return terms[0]


def check_function(model, scalar: Scalar = DOUBLE) -> ca.Function:
    lay = param_layout(model)
    P = ca.SX.sym("params", lay.size)
    return ca.Function(f"{model.name}_params_check", [P], [check_code(lay, P, scalar=scalar)], ["params"], ["code"])
