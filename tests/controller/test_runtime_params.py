"""The runtime parameters of the step (vdcgen.controller.params):
- the compiled step of one spec, given another spec's parameters at run time, equals the compiled
  step of that other spec (≤ 1e-12), and equals the direct numpy evaluation of its equations;
- `<name>_params_check`, compiled, agrees with `vdcgen check` (the sympy proofs and their values
  at the spec) on random gain sets inside and outside the proven region;
- non-finite or invalid parameters give the PARAMS_INVALID fault with zero commands."""
import numpy as np
import pytest

from .fault_state import kept_state
from vdcgen.emit.manifest import c_sources
from vdcgen.check import run_checks
from vdcgen.controller import fault
from vdcgen.controller.params import CHECK, default_params, param_layout
from vdcgen.controller.step import initial_state
from vdcgen.emit.writer import write_directory
from vdcgen.harness import Harness

from .test_step_numeric import _variant, operating_point, reference_step, variant_changes
from .variants import covering, variant

# every tunable changed: the impedance, K_A, ρ, the θ bounds, k_x, k_f, the cutoffs, λ
RETUNE = {"impedance.D_d": [6.0e4, 3.1e3], "impedance.K_d": [1.5e6, 2.0e4],
          "control.default.K": [3.0e4, 1.0e4, 2.5e4, 1.5e4, 2.0e4, 4.0e4],
          "control.default.rho": 3.0e-2, "control.theta_bounds": {"relative": 0.3, "absolute": 0.5},
          "actuators.*.control.k_x": 2.0e-2, "actuators.*.control.k_f": 8.0e-10,
          "control.filter_cutoff": 90.0, "contact.force_filter": 6.0, "control.jacobian_damping": 3.0e-3}


BOX = CHECK["RETUNE_BOX"][0]      # a gain outside the spec's retune box: tests/controller/test_retune_box.py


def _compiled(model, d):
    write_directory(model, d / model.name, progress=lambda *a: None)
    return Harness.from_sources(c_sources(d / model.name, diagnostics=False))      # the default build cache: shared


def test_retuned_at_run_time_equals_compiled_with_those_values(tmp_path):
    retuned = variant("hydraulic_2dof", {**{"contact.force": "measured", "control.derivative": "filtered",
                                            "actuators.*.control.rho_friction": 1.0e-3,
                                            "actuators.*.control.rho_pressure": 1.0e-20,
                                            "actuators.*.control.rho_valve": 1.0e-17}, **RETUNE})
    P = default_params(retuned)
    base = covering("hydraulic_2dof", variant_changes("measured"), P)           # its retune box holds P
    assert np.count_nonzero(P != default_params(base)) > 20          # the retune reaches every kind of block
    step_base = _compiled(base, tmp_path / "a")[f"{base.name}_controller_step"]
    step_new = _compiled(retuned, tmp_path / "b")[f"{retuned.name}_controller_step"]
    names = step_base.output_names
    rng = np.random.default_rng(5)
    worst_c, worst_ref, steps = 0.0, 0.0, 0
    from vdcgen.controller.params import gain_indices, param_layout
    from vdcgen.controller.step import state_layout
    lay_b, lay_n = state_layout(base), state_layout(retuned)
    # the two boxes let different gains change, so the two states blend different gains (E-46): the
    # same state in each layout has its blend at rest at P
    blend = {"b": gain_indices(param_layout(base)), "n": gain_indices(param_layout(retuned))}
    resting = ("params_lag", "params_used")

    def to_base(x):
        xb = np.zeros(lay_b.size)
        for b in lay_b.blocks:
            xb[b.slice] = P[blend["b"]] if b.name in resting else x[lay_n[b.name]]
        return xb

    def to_new(xb):
        xb = np.asarray(xb).ravel()
        return np.concatenate([P[blend["n"]] if b.name in resting else xb[lay_b[b.name]] for b in lay_n.blocks])

    for _ in range(100):
        x, a = operating_point(retuned, rng)
        rest = (a["chi_d"], a["dchi_d"], np.zeros(2), a["f_d"], a["q"], a["dq"], a["pa"], a["pb"], a["f_meas"])
        out_runtime = list(step_base(to_base(x), *rest, P))
        out_runtime[names.index("state_next")] = to_new(out_runtime[names.index("state_next")])
        out_compiled = step_new(x, *rest, P)
        assert int(np.asarray(out_runtime[names.index("fault")]).ravel()[0]) == 0
        ref = reference_step(retuned, x, **a)               # the equations in numpy, with the retuned spec
        for i, key in enumerate(names):
            got, want = np.asarray(out_runtime[i], float).ravel(), np.asarray(out_compiled[i], float).ravel()
            scale = np.maximum(np.abs(want), 1e-300)
            worst_c = max(worst_c, float(np.max(np.abs(got - want) / np.maximum(scale, 1e-12 * np.max(scale)))))
            if key in ref and not key.startswith("scale:"):
                r = np.asarray(ref[key], float).ravel()
                s = np.maximum(np.abs(r), np.abs(initial_state(retuned)) if key == "state_next" else 0.0)
                s = np.maximum(s + 1e-12 * np.max(np.abs(r)), ref.get(f"scale:{key}", 0.0))
                worst_ref = max(worst_ref, float(np.max(np.abs(got - r) / s)))
        steps += 1
    assert steps == 100
    assert worst_c <= 1e-12, worst_c
    assert worst_ref <= 1e-9, worst_ref       # another evaluation order: rounding through the valve inversion


def _gain_spec(text: str, D, K, Lf, Lx, explicit: bool) -> str:
    """The spec text with its impedance section replaced."""
    def row(v):
        return "[" + ", ".join(repr(float(x)) for x in v) + "]"
    imp = f"impedance:\n  D_d: {row(D)}\n  K_d: {row(K)}\n  f_d: {row(np.zeros(len(D)))}\n"
    imp += (f"  gains: explicit\n  Lambda_f: {row(Lf)}\n  Lambda_chi: {row(Lx)}\n" if explicit
            else "  gains: condition_1\n")
    start = text.index("impedance:")
    end = text.index("\n\n", start)
    return text[:start] + imp.rstrip("\n") + text[end:]


def test_params_check_agrees_with_vdcgen_check_on_rotational_axes():
    """The 6-D arm: anisotropic rotational gains under Condition 1 (A1 = 0: passes) and explicit
    (A1 differs across the rotational axes: check's orientation item fails), against vdcgen check."""
    import casadi as ca
    from vdcgen.controller.params import check_function
    from vdcgen.spec import parse_spec
    from vdcgen.model import Model
    from ..conftest import SPECS
    text = (SPECS / "serial_6dof.yaml").read_text()
    base = Model(parse_spec(text, "serial_6dof.yaml"))
    check, lay, P0 = check_function(base), param_layout(base), default_params(base)
    rng = np.random.default_rng(23)
    verdicts = set()
    for trial in range(24):
        D = np.concatenate([10 ** rng.uniform(2, 3, 3), 10 ** rng.uniform(-0.5, 0.5, 3)])
        K = np.concatenate([10 ** rng.uniform(3, 4, 3), 10 ** rng.uniform(1, 2, 3)])
        explicit = trial % 3 != 0
        Lf = 1.0 / D * (1.0 + 0.5 * rng.uniform(size=6) * (trial % 2))
        Lx = K * Lf
        if trial % 4 == 1:                      # isotropic rotational gains: A1 = a I there
            D[3:], K[3:], Lf[3:], Lx[3:] = D[3], K[3], Lf[3], Lx[3]
        P = P0.copy()
        P[lay["D_d"]], P[lay["K_d"]], P[lay["Lambda_f"]], P[lay["Lambda_chi"]] = D, K, Lf, Lx
        P[lay["condition_1"]] = 0.0 if explicit else 1.0
        code = int(check(ca.DM(P))) & ~BOX           # the proofs' part (the box: test_retune_box.py)
        ok = run_checks(parse_spec(_gain_spec(text, D, K, Lf, Lx, explicit), "random6.yaml")).ok
        assert (code == 0) == ok, (trial, code, D, K, Lf, Lx)
        verdicts.add((explicit, ok))
    assert verdicts == {(False, True), (True, True), (True, False)}


def test_params_check_agrees_with_vdcgen_check_on_random_gains(tmp_path):
    """240 gain sets of the rig: Condition 1, Lemma 6's region near its boundary, outside it, and a few
    non-positive gains. `vdcgen check`'s verdict (its required items; the sampled closed loop is a
    separate analysis) equals params_check's code == 0, and a violation of (P-35)/(P-36) gives LEMMA_6."""
    from vdcgen.spec import parse_spec
    from vdcgen.model import Model
    from ..conftest import SPECS
    text = (SPECS / "hydraulic_2dof.yaml").read_text()
    base = Model(parse_spec(text, "hydraulic_2dof.yaml"))
    check = _compiled(base, tmp_path)[f"{base.name}_params_conditions"]
    lay = param_layout(base)
    P0 = default_params(base)
    rng = np.random.default_rng(17)
    agree, inside, outside, kinds = 0, 0, 0, set()
    for trial in range(240):
        D = 10 ** rng.uniform([4.0, 2.5], [5.5, 4.0])
        K = 10 ** rng.uniform([5.0, 3.5], [6.5, 5.0])
        explicit = trial % 6 != 0
        # Λ_f around D⁻¹ and Λ_χ around K Λ_f: each side of (P-35), (P-36) in turn
        Lf = (1.0 / D) * rng.choice([0.8, 0.999, 1.0, 1.2, 3.0], size=2)
        Lx = K * Lf * rng.choice([0.5, 1.0, 1.001, 1.3], size=2)
        if trial % 40 == 7:
            D = D * np.array([-1.0, 1.0])             # a non-positive gain
        spec = parse_spec(_gain_spec(text, D, K, Lf, Lx, explicit), "random.yaml") if np.all(D > 0) else None
        P = P0.copy()
        P[lay["D_d"]], P[lay["K_d"]], P[lay["Lambda_f"]], P[lay["Lambda_chi"]] = D, K, Lf, Lx
        P[lay["condition_1"]] = 0.0 if explicit else 1.0
        code = int(np.asarray(check(P)[0]).ravel()[0]) & ~BOX     # the proofs' part, without the box
        if spec is None:                            # the parser refuses it; the target must too
            assert code & CHECK["POSITIVITY"][0], (D, code)
            kinds.add("non-positive")
            agree += 1
            continue
        report = run_checks(spec)
        assert (code == 0) == report.ok, (trial, code, [(i.name, i.value_at_spec[:200]) for i in report.items if i.required and not i.holds])
        if not report.ok:
            assert code & CHECK["LEMMA_6"][0]
            outside += 1
        else:
            inside += 1
        kinds.add("condition_1" if not explicit else ("explicit inside" if report.ok else "explicit outside"))
        agree += 1
    assert agree == 240 and inside >= 60 and outside >= 60, (inside, outside)
    assert kinds == {"condition_1", "explicit inside", "explicit outside", "non-positive"}


def test_params_check_codes_for_each_kind_of_bad_value(tmp_path):
    model = _variant("measured")
    check = _compiled(model, tmp_path)[f"{model.name}_params_conditions"]
    lay, P0 = param_layout(model), default_params(model)
    assert int(np.asarray(check(P0)[0]).ravel()[0]) == 0
    obj = lay.objects[0]
    cases = {"NONFINITE": ("Lambda_f", 0, np.nan), "POSITIVITY": (f"{obj}.rho", 3, -1.0),
             "FILTER": ("filter_cutoff", 0, 0.0), "BOUNDS": (f"{obj}.theta_lo", 0, 1e9)}
    for name, (block, k, value) in cases.items():
        P = P0.copy()
        P[lay[block].start + k] = value
        code = int(np.asarray(check(P)[0]).ravel()[0])
        assert code & CHECK[name][0], (name, code)
    P = P0.copy()
    assert lay.size_of(f"{obj}.K") == 6                  # the spec's K_A is diagonal: its diagonal is the block
    P[lay[f"{obj}.K"].start] *= -1.0                     # not positive definite
    assert int(np.asarray(check(P)[0]).ravel()[0]) & CHECK["POSITIVITY"][0]


def test_invalid_params_fault_with_zero_commands(tmp_path):
    model = _variant("measured")
    step = _compiled(model, tmp_path)[f"{model.name}_controller_step"]
    names = step.output_names
    x, a = operating_point(model, np.random.default_rng(2))
    P = default_params(model)
    lay = param_layout(model)
    obj, cyl = lay.objects[0], lay.actuator_gains[0].split(".")[0]
    assert lay.size_of(f"{obj}.K") == 6                  # a diagonal K_A: its block is the diagonal
    for block, k, bad in (("K_d", 0, np.nan), ("K_d", 0, np.inf), ("filter_cutoff", 0, -50.0), ("D_d", 0, 0.0),
                          (f"{obj}.rho", 0, -1.0), (f"{obj}.theta_lo", 0, 1e9), (f"{cyl}.k_f", 0, -1e-9),
                          (f"{obj}.K", 0, 0.0), (f"{obj}.K", 4, -2.0e4),
                          # the ḟ_pr filter's cutoff, a runtime parameter since issue 22 (E-25), (E-50)
                          (f"{cyl}.force_rate_cutoff", 0, np.nan), (f"{cyl}.force_rate_cutoff", 0, 0.0),
                          (f"{cyl}.force_rate_cutoff", 0, -150.0), (f"{cyl}.force_rate_cutoff", 0, 1e300)):
        Pb = P.copy()
        Pb[lay[block].start + k] = bad
        out = step(x, a["chi_d"], a["dchi_d"], np.zeros(2), a["f_d"], a["q"], a["dq"], a["pa"], a["pb"], a["f_meas"], Pb)
        assert int(np.asarray(out[names.index("fault")]).ravel()[0]) & fault.BIT["PARAMS_INVALID"]
        assert np.all(np.asarray(out[names.index("u")]) == 0.0)
        kept = kept_state(model, x, {"q": a["q"], "dq": a["dq"], "pa": a["pa"], "pb": a["pb"], "f_contact": a["f_meas"]})
        np.testing.assert_array_equal(np.asarray(out[names.index("state_next")]).ravel(), kept)


def test_the_steps_own_check_sees_every_diagonal_entry_of_a_full_K_A():
    """A full (6 × 6) K_A block: the step's per-sample domain check (the cheap conditions) faults on
    any diagonal entry not > 0, and on no off-diagonal entry (those are params_check's)."""
    import casadi as ca

    from vdcgen.controller.params import check_code
    from vdcgen.model import Model
    from vdcgen.resources import SPECS_DIR
    from vdcgen.spec import load_spec
    model = Model(load_spec(SPECS_DIR / "serial_6dof.yaml"))         # bandwidth · M_A: a full K_A
    lay, P0 = param_layout(model), default_params(model)
    obj = lay.objects[-1]
    assert lay.size_of(f"{obj}.K") == 36
    Ps = ca.SX.sym("P", lay.size)
    cheap = ca.Function("cheap", [Ps], [check_code(lay, Ps, cheap=True)])
    assert int(cheap(P0)) == 0
    start = lay[f"{obj}.K"].start
    for i in range(6):
        for j in range(6):
            P = P0.copy()
            P[start + 6 * j + i] = 0.0 if i == j else -1.0e9
            assert (int(cheap(P)) & CHECK["POSITIVITY"][0] != 0) == (i == j), (i, j)
