"""The CasADi model and simulator against independent truth."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from prctl.errors import ConditionError, OutOfTableError
from prctl.model.linearisation import linearize, natural_modes
from prctl.model.third_order import Condition
from prctl.seas.waves import encounter_frequency
from prctl.simulation.integrators import rk4_step
from prctl.simulation.simulator import simulate, simulate_batch

from reference_model import ReferenceShip

EXPS = (1172, 1176, 1181, 1189, 1192)

state = st.tuples(
    st.floats(-2, 2), st.floats(-0.7, 0.7), st.floats(-0.1, 0.1),
    st.floats(-2, 2), st.floats(-0.3, 0.3), st.floats(-0.05, 0.05), st.floats(0, 2 * np.pi),
)  # fmt: skip


@settings(max_examples=60, deadline=None)
@given(x=state, exp=st.sampled_from(EXPS))
def test_rhs_matches_independent_numpy_model(model, x, exp):
    """CasADi ẋ equals the NumPy reference (table rows, np.linalg.solve) to round-off (1e-11 relative
    to the size of each acceleration's terms, which can cancel)."""
    c = model.condition(exp)
    p, _ = model.parameters(c)
    x = np.array(x)
    t = x[6] / c.omega_e
    ref = ReferenceShip(model.data, exp, c.omega_e)
    a = np.array(model.f(x, 0.0, p)).ravel()
    b = ref(t, x[:6])
    scale = np.abs(ref.Minv) @ (np.abs(ref.restoring(x[:3], t)) + np.abs(ref.excitation(t))
                                + np.abs(ref.B @ x[3:6]) + 1.0)
    np.testing.assert_allclose(a[:6], b, rtol=0, atol=1e-11 * max(scale.max(), 1.0))
    assert a[6] == c.omega_e


@settings(max_examples=60, deadline=None)
@given(x=state, exp=st.sampled_from(EXPS), u=st.floats(-1e9, 1e9))
def test_model_is_odd_in_roll(model, x, exp, u):
    """Flipping φ, φ̇ and the roll moment flips roll accelerations and leaves heave and pitch unchanged."""
    p, _ = model.parameters(model.condition(exp))
    x = np.array(x)
    S = np.diag([1, -1, 1, 1, -1, 1, 1.0])
    a = np.array(model.f(x, u, p)).ravel()
    b = np.array(model.f(S @ x, -u, p)).ravel()
    np.testing.assert_allclose(S @ a, b, rtol=1e-13, atol=1e-15)


def test_roll_symmetry_of_trajectories(model):
    """Simulations from ±φ0 give φ(t) and −φ(t) with identical heave and pitch (exact in IEEE arithmetic
    up to round-off; 1e-12 of the signal size)."""
    c = model.condition(1172)
    cm = Condition(omega=c.omega, U=c.U, A_w=c.A_w, z0=c.z0, phi0=-c.phi0)
    a, b = simulate_batch(model, [c, cm], t_final=600)
    assert a.ok and b.ok
    np.testing.assert_allclose(a.phi, -b.phi, atol=1e-12 * np.abs(a.phi).max())
    np.testing.assert_allclose(a.z, b.z, atol=1e-12 * np.abs(a.z).max())
    np.testing.assert_allclose(a.theta, b.theta, atol=1e-12 * np.abs(a.theta).max())


def test_calm_water_at_rest_stays_at_rest(model):
    for method in ("rk4", "cvodes"):
        r = simulate(model, Condition(omega=0.464, U=5.4806, A_w=0.0), t_final=200, method=method)
        assert r.ok
        assert np.all(r.states[:, :6] == 0.0)


def test_roll_without_initial_roll_stays_zero(model):
    """φ = φ̇ = 0 is invariant (the roll equation is odd in φ): heave-pitch are excited, roll is not."""
    r = simulate(model, Condition(omega=0.464, U=5.4806, A_w=2.5, z0=0.05), t_final=500)
    assert np.all(r.phi == 0.0) and r.max_abs("z") > 0.1


def _roll_decay_closed_form(model, cond, t, phi0):
    c = model.coefficients.as_dict(cond.omega, cond.U)
    I = model.rigid["I_x"] + c["A44"]
    wn = np.sqrt(model.restoring["K_ph"] / I)
    zeta = c["B44"] / (2 * I * wn)
    wd = wn * np.sqrt(1 - zeta**2)
    return phi0 * np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t))


def test_linear_roll_decay_closed_form_adaptive(model):
    """Calm-water roll decay from φ0 = 1e-6 rad against φ0 e^{-ζω_n t}(cos ω_d t + ζ/√(1-ζ²) sin ω_d t).

    Nonlinear terms are O(φ0): B44q|φ̇|/B44 ≈ 3e-7, K_φφφφ²/K_φ ≈ 1e-11, heave/pitch coupling O(φ0²);
    CVODES at rtol 1e-11. So |error| ≤ 2e-6·φ0 is a test the linear solution must pass and a wrong
    ω_0 or ζ (e.g. the added inertia missing, 13 % in ω_n) would fail by orders of magnitude.
    """
    cond = Condition(omega=0.464, U=5.4806, A_w=0.0, phi0=1e-6)
    r = simulate(model, cond, t_final=300, method="cvodes", rtol=1e-11, atol=1e-16)
    exact = _roll_decay_closed_form(model, cond, r.time, 1e-6)
    assert np.max(np.abs(r.phi - exact)) < 2e-6 * 1e-6


def test_rk4_is_exactly_the_discrete_map_on_linear_roll(model):
    """On the (almost) linear roll decay, h = 1 s RK4 equals x_n = R(hA)^n x_0 with
    R(Z) = I + Z + Z²/2 + Z³/6 + Z⁴/24: checks the integrator's coefficients, not just its order."""
    cond = Condition(omega=0.464, U=5.4806, A_w=0.0, phi0=1e-6)
    r = simulate(model, cond, t_final=300, h=1.0)
    A = linearize(model, cond.omega, cond.U).A[np.ix_([1, 4], [1, 4])]
    Z = A * 1.0
    R = np.eye(2) + Z + Z @ Z / 2 + Z @ Z @ Z / 6 + Z @ Z @ Z @ Z / 24
    x = np.array([1e-6, 0.0])
    ref = [x[0]]
    for _ in range(300):
        x = R @ x
        ref.append(x[0])
    assert np.max(np.abs(r.phi - np.array(ref))) < 2e-6 * 1e-6


def test_rk4_converges_with_order_four_to_scipy(model):
    """CasADi RK4 against scipy's DOP853 (rtol 1e-12) on the independent NumPy model, exp 1176 over
    the first 120 s: errors at h = 1 and h = 0.5 s must shrink by 2⁴ = 16 (accept 12-20, the asymptotic
    regime at ω h ≈ 0.7 is not yet exact), and CVODES must agree with scipy to 1e-6 of the signal."""
    exp = 1176
    c = model.condition(exp)
    ref = ReferenceShip(model.data, exp, c.omega_e)
    x0 = c.initial_state()[:6]
    T = 120.0
    sol = solve_ivp(ref, (0, T), x0, method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
    errs = []
    for h in (1.0, 0.5):
        r = simulate(model, c, t_final=T, h=h)
        errs.append(np.max(np.abs(r.states[:, :6] - sol.sol(r.time).T) / np.abs(sol.sol(r.time)).max(axis=1)))
    assert 12 < errs[0] / errs[1] < 20
    cv = simulate(model, c, t_final=T, h=1.0, method="cvodes", rtol=1e-11, atol=1e-13)
    truth = sol.sol(cv.time).T
    assert np.max(np.abs(cv.states[:, :6] - truth) / np.abs(truth).max(axis=0)) < 1e-6


def test_batch_equals_single_runs(model):
    conds = [model.condition(e) for e in (1172, 1180, 1189)]
    batch = simulate_batch(model, conds, t_final=300)
    for c, b in zip(conds, batch, strict=True):
        s = simulate(model, c, t_final=300)
        np.testing.assert_array_equal(s.states, b.states)


def test_compiled_and_interpreted_agree(model):
    c = model.condition(1172)
    a = simulate(model, c, t_final=400, compiled=True)
    b = simulate(model, c, t_final=400, compiled=False)
    np.testing.assert_allclose(a.states, b.states, rtol=1e-9, atol=1e-12)


def test_capsize_stops_with_status_and_time(model):
    c = model.condition(1172)
    full = simulate(model, c, t_final=1000)
    r = simulate(model, c, t_final=1000, capsize_deg=10.0)
    assert r.status == "capsized"
    k = int(np.argmax(np.abs(full.phi) > np.radians(10)))
    assert r.t_event == full.time[k]
    assert r.time[-1] == r.t_event and abs(r.phi[-1]) > np.radians(10)
    np.testing.assert_array_equal(r.states, full.states[: k + 1])  # nothing computed is lost
    rc = simulate(model, c, t_final=1000, capsize_deg=10.0, method="cvodes")
    assert rc.status == "capsized" and abs(rc.t_event - r.t_event) < 30


def test_divergence_is_reported(model):
    """RK4 with h = 10 s is unstable for heave (ω_n h ≈ 7 > 2.8): the run stops as 'diverged'."""
    r = simulate(model, model.condition(1172), t_final=20000, h=10.0, capsize_deg=np.inf)
    assert r.status == "diverged" and r.t_event is not None
    assert np.all(np.isfinite(r.states)) and r.time[-1] < r.t_event


def test_bad_conditions():
    with pytest.raises(ConditionError, match="non-negative"):
        Condition(omega=0.464, U=5.0, A_w=-1.0)
    with pytest.raises(ConditionError, match="finite"):
        Condition(omega=float("nan"), U=5.0, A_w=1.0)
    with pytest.raises(ConditionError, match="positive"):
        Condition(omega=0.0, U=5.0, A_w=1.0)
    with pytest.raises(ConditionError, match="non-negative"):
        Condition(omega=0.46, U=-1.0, A_w=1.0)


def test_bad_simulation_options(model):
    c = model.condition(1172)
    with pytest.raises(ConditionError, match="whole number"):
        simulate(model, c, t_final=10.5, h=1.0)
    with pytest.raises(ConditionError, match="unknown method"):
        simulate(model, c, method="euler")
    with pytest.raises(ConditionError, match="initial state"):
        simulate(model, c, x0=[0, np.nan, 0, 0, 0, 0])
    with pytest.raises(OutOfTableError, match="outside the tabulated range"):
        simulate(model, Condition(omega=0.30, U=5.48, A_w=2.5, phi0=0.01))
    r = simulate(model, Condition(omega=0.464, U=9.0, A_w=2.5, phi0=0.01), t_final=50, extrapolate=True)
    assert r.extrapolated and r.ok


def test_encounter_frequency():
    assert encounter_frequency(0.464, 5.4806) == pytest.approx(0.464 + 0.464**2 * 5.4806 / 9.81, rel=1e-15)
    assert encounter_frequency(0.464, 5.0, np.pi / 2) == pytest.approx(0.464, rel=1e-15)
    assert encounter_frequency(0.464, 5.0, 0.0) == pytest.approx(0.464 - 0.464**2 * 5 / 9.81, rel=1e-15)


def test_rk4_step_on_exponential():
    """rk4_step on ẋ = λx reproduces R(λh) = 1 + λh + (λh)²/2 + (λh)³/6 + (λh)⁴/24 exactly."""
    import casadi as ca

    x, u, p = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("p")
    f = ca.Function("f", [x, u, p], [p * x])
    step = rk4_step(f, 0.3)
    z = -1.7 * 0.3
    assert float(step(1.0, 0, -1.7)) == pytest.approx(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24, rel=1e-15)


def test_natural_modes_and_linearization(model):
    """The calm-water StateSpace: roll pair gives ω_n = sqrt(K_φ/(I_x+A44)) and ζ = B44/(2 I ω_n)."""
    modes = {m.dof: m for m in natural_modes(model, 0.464, 5.4806)}
    c = model.coefficients.as_dict(0.464, 5.4806)
    I = model.rigid["I_x"] + c["A44"]
    wn = np.sqrt(model.restoring["K_ph"] / I)
    assert modes["roll"].omega_n == pytest.approx(wn, rel=1e-12)
    assert modes["roll"].zeta == pytest.approx(c["B44"] / (2 * I * wn), rel=1e-12)
    assert modes["roll"].omega_n == pytest.approx(model.roll_natural_frequency(), rel=1e-12)
    # heave-pitch: coupled modes near the uncoupled ones, positively damped
    for d in ("heave", "pitch"):
        assert modes[d].zeta > 0 and abs(modes[d].omega_n / modes[d].omega_uncoupled - 1) < 0.05
    sys = linearize(model, 0.464, 5.4806)
    assert sys.nstates == 6 and sys.ninputs == 1
    assert np.all(np.linalg.eigvals(sys.A).real < 0)
