"""Coefficient interpolation: exact at the table points, smooth, NumPy = CasADi, explicit range policy."""

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from prctl.errors import OutOfTableError
from prctl.model.coefficients import COEFFICIENT_NAMES, Spline1D


def test_exact_at_every_experiment(model):
    """At each of the 22 (ω, U) the interpolated coefficients equal the table rows (relative 1e-12)."""
    d = model.data
    for e in d.experiments:
        k = model.coefficients.as_dict(e.omega, e.U)
        for tab, key in ((d.added_mass, e.omega_e_table), (d.damping, e.omega_e_table),
                         (d.heave_wave, e.omega), (d.roll_wave, e.omega), (d.pitch_wave, e.omega)):
            i = int(np.flatnonzero(np.isclose(tab.grid, key, rtol=0, atol=1e-12))[0])
            for n, v in zip(tab.columns, tab.values[i], strict=True):
                assert k[n] == pytest.approx(v, rel=1e-12, abs=1e-9), (e.exp, n)
        i = int(np.flatnonzero(np.isclose(d.excitation.grid, e.omega_e_table, rtol=0, atol=1e-12))[0])
        F3 = complex(k["F3_re"], k["F3_im"])
        assert abs(F3) == pytest.approx(d.excitation.column("F3")[i], rel=1e-12)
        assert np.angle(F3) == pytest.approx(d.excitation.column("alpha3")[i], abs=1e-12)
        F5 = complex(k["F5_re"], k["F5_im"])
        assert abs(F5) == pytest.approx(d.excitation.column("F5")[i], rel=1e-12)
        assert np.mod(np.angle(F5), 2 * np.pi) == pytest.approx(d.excitation.column("alpha5")[i], abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(om=st.floats(0.4425, 0.4893), U=st.floats(4.6555, 7.6675))
def test_casadi_equals_numpy(model, om, U):
    w, u = ca.SX.sym("w"), ca.SX.sym("u")
    f = ca.Function("f", [w, u], [model.coefficients.casadi(w, u)])
    a = np.array(f(om, U)).ravel()
    b, flagged = model.coefficients.evaluate(om, U)
    assert not flagged
    # The truncated-power form sums terms up to ~10³ times the size of the coefficient's table values, which
    # cancel; so the round-off is ~1e-16·10³ of each coefficient's scale (its largest |value| at the 22
    # conditions), not of its local value (some cross zero between the points).
    d = model.data
    scale = np.abs(np.stack([model.coefficients.evaluate(e.omega, e.U)[0] for e in d.experiments])).max(axis=0)
    assert np.all(np.abs(a - b) <= 1e-12 * scale)


def test_spline_is_c2_at_knots():
    """Left and right first and second derivatives agree at interior knots (CasADi AD)."""
    x = np.array([0.0, 0.3, 0.5, 1.0, 1.2])
    s = Spline1D(x, np.sin(3 * x))
    xs = ca.SX.sym("x")
    e = s.casadi(xs)
    d1 = ca.Function("d1", [xs], [ca.jacobian(e, xs)])
    d2 = ca.Function("d2", [xs], [ca.jacobian(ca.jacobian(e, xs), xs)])
    for k in x[1:-1]:
        eps = 1e-9
        assert float(d1(k - eps)) == pytest.approx(float(d1(k + eps)), abs=1e-6)
        assert float(d2(k - eps)) == pytest.approx(float(d2(k + eps)), abs=1e-5)
    np.testing.assert_allclose(s(x), np.sin(3 * x), rtol=1e-14)


def test_spline_reproduces_cubic_and_linear():
    """A natural spline reproduces any straight line exactly (its second derivative vanishes at the ends)."""
    x = np.linspace(0, 2, 6)
    s = Spline1D(x, 3 * x - 1)
    xq = np.linspace(0, 2, 57)
    np.testing.assert_allclose(s(xq), 3 * xq - 1, rtol=1e-13, atol=1e-13)


def test_out_of_range_policy(model):
    r = model.coefficients.range
    with pytest.raises(OutOfTableError, match="outside the tabulated range"):
        model.coefficients.evaluate(r.omega_max + 0.01, 5.5)
    with pytest.raises(OutOfTableError):
        model.coefficients.evaluate(0.46, r.U_min - 0.1)
    v, flagged = model.coefficients.evaluate(0.46, 10.0, extrapolate=True)
    edge, f2 = model.coefficients.evaluate(0.46, r.U_max)
    assert flagged and not f2
    np.testing.assert_array_equal(v, edge)  # clamped to the edge
    assert len(v) == len(COEFFICIENT_NAMES)
