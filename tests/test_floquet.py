"""Floquet solver: Mathieu/Hill oracles, then the ship against direct simulations."""

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import mathieu_a, mathieu_b

from prctl.model.third_order import Condition
from prctl.simulation.simulator import simulate
from prctl.stability.floquet import HillMap, classify, floquet_multipliers, hill_monodromy
from prctl.stability.ship_floquet import ship_floquet, ship_floquet_batch

QS = (0.25, 1.0, 3.0)


# ----------------------------------------------------------------------------------------- Mathieu
@pytest.mark.parametrize("q", QS)
@pytest.mark.parametrize("n,fn,sign", [(1, mathieu_a, -1), (1, mathieu_b, -1), (2, mathieu_a, 1), (2, mathieu_b, 1)])
@pytest.mark.parametrize("method", ["rk4", "cvodes"])
def test_trace_is_pm2_on_transition_curves(q, n, fn, sign, method):
    """On 4δ = a_n(q) or b_n(q), ε = q/2, the undamped monodromy trace is −2 (n odd) or +2 (n even) to 1e-6.
    (RK4: 1000 steps per period, error ~ (2π/1000)⁴ ≈ 1.6e-9 × a problem constant; CVODES rtol 1e-12.)"""
    M, q_int = hill_monodromy(fn(n, q) / 4, q / 2, 0.0, method=method)
    assert np.trace(M) == pytest.approx(2 * sign, abs=1e-6)
    assert np.linalg.det(M) == pytest.approx(1.0, abs=1e-9)  # Liouville, undamped
    assert q_int == pytest.approx(0.0, abs=1e-14)


@pytest.mark.parametrize("q", QS)
def test_tongue_classification_on_both_sides(q):
    """Just inside [b1, a1] the orbit is unstable with a real negative multiplier (flip, period 2T); just
    inside [b2, a2] unstable with a real positive one (fold, period T); just outside both, stable."""
    d = 1e-3
    b1, a1, b2, a2 = (f(n, q) / 4 for n, f in ((1, mathieu_b), (1, mathieu_a), (2, mathieu_b), (2, mathieu_a)))
    expect = [(b1 - d, "stable"), (b1 + d, "flip"), (a1 - d, "flip"), (a1 + d, "stable"),
              (b2 - d, "stable"), (b2 + d, "fold"), (a2 - d, "fold"), (a2 + d, "stable")]
    hill = HillMap()
    for delta, kind in expect:
        M, _ = hill(delta, q / 2, 0.0)
        v = classify(floquet_multipliers(M), 2 * np.pi, imag_tol=1e-6)
        # undamped stable multipliers lie on the unit circle: |μ| = 1 up to the integration error
        if kind == "stable":
            assert v.max_abs < 1 + 1e-7 and abs(np.trace(M)) < 2, (q, delta)
        else:
            assert v.kind == kind and v.max_abs > 1 + 1e-4, (q, delta, v)


@pytest.mark.parametrize("c", [0.01, 0.03, 0.1])
def test_damped_principal_threshold(c):
    """With damping c, the principal tongue at δ = 1/4 opens at ε* = c to first order (ship form: h = 4ζ).
    ε* is found here by bisection on max|μ| = 1; perturbation theory gives ε*/c − 1 = O(c²), and we bound
    it by 0.5c². Liouville: det M = exp(−2πc)."""
    hill = HillMap()

    def g(e):
        return np.abs(np.linalg.eigvals(hill(0.25, e, c)[0])).max() - 1

    eps = brentq(g, 1e-6, 1.0, xtol=1e-13)
    assert abs(eps / c - 1) < 0.5 * c**2
    M, q_int = hill(0.25, eps, c)
    assert np.linalg.det(M) == pytest.approx(np.exp(-2 * np.pi * c), rel=1e-9)
    assert q_int == pytest.approx(-2 * np.pi * c, rel=1e-12)
    # ship form x'' + 2ζω0 x' + ω0²(1 + h cos ω_e t)x = 0 at ω_e = 2ω0: δ = 1/4, ε = h/4, c = ζ
    zeta = c
    assert 4 * eps == pytest.approx(4 * zeta, rel=0.5 * c**2)


def test_perturbation_series_principal_tongue():
    """Small ε: the edges δ = 1/4 ± ε/2 − ε²/8 ∓ ε³/32 (Levy-Keller) agree with b1/4, a1/4 to O(ε⁴)."""
    for eps in (0.02, 0.05):
        q = 2 * eps
        lo, hi = mathieu_b(1, q) / 4, mathieu_a(1, q) / 4
        assert lo == pytest.approx(0.25 - eps / 2 - eps**2 / 8 + eps**3 / 32, abs=2 * eps**4)
        assert hi == pytest.approx(0.25 + eps / 2 - eps**2 / 8 - eps**3 / 32, abs=2 * eps**4)


# ----------------------------------------------------------------------------------------- the ship
@pytest.fixture(scope="module")
def fl_1180(model):
    return ship_floquet(model, model.condition(1180), method="cvodes")


def test_periodic_orbit_against_long_simulation(model, fl_1180):
    """The shooting orbit equals the state after 40 encounter periods of an independent CVODES simulation
    from rest (transients decay like exp(−ζωt), ζω ≈ 0.15/s: e^-60 after 40 periods). Tolerance 1e-7 of the
    orbit's size (CVODES at rtol 1e-11 on both sides)."""
    c = model.condition(1180)
    T = fl_1180.period
    r = simulate(model, Condition(omega=c.omega, U=c.U, A_w=c.A_w), t_final=40 * T, h=T / 16, method="cvodes",
                 rtol=1e-11,
                 atol=1e-13)
    x_end = r.states[-1, :6]
    scale = np.abs(fl_1180.orbit_x0).max()
    assert fl_1180.residual < 1e-9
    assert np.max(np.abs(x_end - fl_1180.orbit_x0)) < 1e-7 * scale
    assert fl_1180.orbit_x0[1] == 0 and fl_1180.orbit_x0[4] == 0


def test_rk4_monodromy_converges_to_cvodes(model, fl_1180):
    """The RK4-map monodromy converges to the sensitivity-based one at order 4 (ratio 16 from 48 to 96
    steps; 12-20 accepted) and is within 1e-5 at the default 96 steps."""
    c = model.condition(1180)
    mu_cv = fl_1180.verdict.max_abs
    e48 = abs(ship_floquet(model, c, n_steps=48).verdict.max_abs - mu_cv)
    e96 = abs(ship_floquet(model, c, n_steps=96).verdict.max_abs - mu_cv)
    assert 12 < e48 / e96 < 20 and e96 < 1e-5


def test_block_structure_and_liouville(model, fl_1180):
    """At φ = 0 the variational equation decouples roll from heave-pitch (the model is odd in roll), so
    the off-diagonal blocks of M vanish (to CVODES round-off; exactly for the RK4 map);
    det M = exp(∫tr A) to 1e-8 with sensitivities."""
    M = fl_1180.monodromy
    roll, hp = [1, 4], [0, 2, 3, 5]
    scale = np.abs(M).max()
    assert np.abs(M[np.ix_(roll, hp)]).max() < 1e-15 * scale and np.abs(M[np.ix_(hp, roll)]).max() < 1e-15 * scale
    Mr = ship_floquet(model, model.condition(1180)).monodromy  # RK4 map: exactly zero
    assert np.all(Mr[np.ix_(roll, hp)] == 0) and np.all(Mr[np.ix_(hp, roll)] == 0)
    assert fl_1180.liouville_error < 1e-8
    assert fl_1180.verdict.kind == "flip"  # the principal parametric resonance: period 2T roll


def _growth_rate(r, t1, t2, T):
    """ln of the ratio of max|φ| over two windows of two periods (the roll response has period 2T)."""
    def m(t):
        sel = (r.time >= t) & (r.time < t + 2 * T)
        return np.abs(r.phi[sel]).max()

    return np.log(m(t2) / m(t1)) / (t2 - t1)


@pytest.mark.parametrize("exp", [1180, 1192, 1173])
def test_floquet_exponent_against_linearised_simulation(model, exp):
    """The Floquet exponent ln|μ|/T against the growth (or decay) rate of an infinitesimal roll disturbance
    (φ0 = 1e-12 rad, the linearised roll dynamics) in a long CVODES run of the full model. The window
    estimate is exact for a dominant real multiplier up to the ratio of the next one (≤ 0.6 per period,
    negligible after 35 periods); for the stable complex pair (1173) the envelope over 2T windows ripples,
    so 5 % there, 0.5 % for the unstable cases."""
    c = model.condition(exp)
    f = ship_floquet(model, c, method="cvodes")
    T = f.period
    r = simulate(model, Condition(omega=c.omega, U=c.U, A_w=c.A_w, z0=c.z0, phi0=1e-12), t_final=80 * T, h=T / 32,
                 method="cvodes", rtol=1e-10, atol=1e-22)
    sig = _growth_rate(r, 35 * T, 75 * T, T)
    tol = 0.05 if not f.verdict.unstable else 0.005
    assert sig == pytest.approx(f.verdict.exponent, rel=tol)


@pytest.mark.parametrize("exp,unstable", [(1180, True), (1182, True), (1173, False), (1181, False)])
def test_verdict_against_full_nonlinear_simulation(model, exp, unstable):
    """Finite disturbance φ0 = 1°: where Floquet says unstable, the full model's roll grows past 5°; where
    stable, it decays below 0.5° within 1000 s."""
    c = model.condition(exp)
    f = ship_floquet(model, c)
    assert f.verdict.unstable is unstable
    r = simulate(model, Condition(omega=c.omega, U=c.U, A_w=c.A_w, z0=c.z0, phi0=np.radians(1.0)), t_final=1000)
    late = np.degrees(r.max_abs("phi", 800))
    assert (late > 5) if unstable else (late < 0.5)


def test_batch_equals_single(model):
    conds = [model.condition(e) for e in (1172, 1176, 1181)]
    b = ship_floquet_batch(model, conds)
    for c, x in zip(conds, b, strict=True):
        s = ship_floquet(model, c)
        np.testing.assert_allclose(s.multipliers, x.multipliers, rtol=1e-12)
        assert s.status == "ok"


def test_calm_water_multipliers_are_free_decay(model):
    """A_w = 0: the orbit is rest and the roll multipliers are exp(λT) of the calm-water roll eigenvalues."""
    from prctl.model.linearisation import linearize

    c = Condition(omega=0.464, U=5.4806, A_w=0.0)
    f = ship_floquet(model, c, method="cvodes")
    assert np.max(np.abs(f.orbit_x0)) < 1e-14
    lam = np.linalg.eigvals(linearize(model, c.omega, c.U).A[np.ix_([1, 4], [1, 4])])
    np.testing.assert_allclose(np.sort_complex(f.roll_multipliers), np.sort_complex(np.exp(lam * f.period)),
                               rtol=1e-9)
