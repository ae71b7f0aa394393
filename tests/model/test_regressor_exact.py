"""Exact sympy identities of the derived regressor (P-23) for every body of both specs."""
import pytest
import sympy as sp

from vdcgen.dynamics import rigid_body as rb

from ..conftest import REFERENCE_SPECS


def _exact(x: float) -> sp.Rational:
    return sp.Rational(repr(float(x)))


def _numeric_subs(obj):
    s = rb.symbols()
    subs = {s["m"]: _exact(obj.mass)}
    subs.update({s["r"][i]: _exact(obj.com[i]) for i in range(3)})
    for i, j in [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]:
        subs[s["I"][i, j]] = _exact(obj.inertia[i, j])
    return subs


def test_regressor_generic_identity():
    """Y(ω, V_r, dV_r, g) θ(m, r, I) − (M dV_r + C(ω) V_r + G) ≡ 0 for symbolic parameters."""
    s = rb.symbols()
    residual = rb.regressor_sympy() * rb.theta_symbolic(s["m"], s["r"], s["I"]) - rb.dynamics_expression()
    assert residual.shape == (6, 1)
    assert all(sp.expand(e) == 0 for e in residual)


def test_regressor_does_not_depend_on_parameters():
    s = rb.symbols()
    params = {s["m"], *s["r"], *s["I"], *s["theta"]}
    assert not (rb.regressor_sympy().free_symbols & params)


@pytest.mark.parametrize("spec_path", REFERENCE_SPECS, ids=lambda p: p.stem)
def test_every_body_exact(spec_path):
    import vdcgen
    model = vdcgen.load(spec_path)
    s = rb.symbols()
    for obj in model.objects:
        subs = _numeric_subs(obj)
        th = rb.theta_symbolic(s["m"], s["r"], s["I"]).xreplace(subs)
        rhs = rb.dynamics_expression().xreplace(subs)
        residual = rb.regressor_sympy() * th - rhs
        assert all(sp.expand(e) == 0 for e in residual), obj.name
        C = rb.coriolis_matrix(s["m"], s["r"], s["I"], s["w"]).xreplace(subs)
        assert sp.expand(C + C.T) == sp.zeros(6, 6), obj.name   # C_A skew-symmetric
        M = rb.mass_matrix(s["m"], s["r"], s["I"]).xreplace(subs)
        assert M == M.T and all(ev > 0 for ev in M.evalf().eigenvals()), obj.name
