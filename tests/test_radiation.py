"""Cummins' radiation model (prctl.model.radiation): rational fit of the S175 BEM kernels, closed-form truth, energy."""

from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from scipy import signal

from prctl.model import radiation as rad

BEM = Path(__file__).resolve().parents[1] / "data" / "ships" / "s175" / "bem.nc"
ENTRIES = {"33": (0, 0), "35": (0, 2), "53": (2, 0), "55": (2, 2), "44": (1, 1)}


@pytest.fixture(scope="module")
def table():
    with xr.open_dataset(BEM, engine="h5netcdf") as ds:
        return ds.omega.values.copy(), ds.added_mass.values.copy(), ds.radiation_damping.values.copy()


@pytest.fixture(scope="module")
def model(table):
    return rad.fit_radiation(*table)


def _kept(model, label):
    return ~np.isin(model.omega, model.excluded_omega[label])


def test_s175_fit_reproduces_the_table(table, model):
    w, A, B = table
    assert set(model.order) == set(ENTRIES)
    A_fit, B_fit = model.added_mass(w), model.damping(w)
    for label, (i, j) in ENTRIES.items():
        m = _kept(model, label)
        # the outliers rejected are few, and only in the top of the grid where the panels are too coarse
        assert m.sum() >= len(w) - 4 and np.all(model.excluded_omega[label] > 1.5), label
        # error definition of the module: max deviation over the kept points / peak magnitude of the entry; 5 %
        # is the tolerance of the brief (the BEM points themselves scatter by ~1-3 % near 1.4-1.8 rad/s)
        eA = np.max(np.abs(A_fit[m, i, j] - A[m, i, j])) / np.max(np.abs(A[m, i, j]))
        eB = np.max(np.abs(B_fit[m, i, j] - B[m, i, j])) / np.max(np.abs(B[m, i, j]))
        assert eA <= 0.05 and eB <= 0.05, (label, eA, eB)
        assert model.fit_error[label]["A"] == pytest.approx(eA, rel=1e-6)
        assert model.fit_error[label]["B"] == pytest.approx(eB, rel=1e-6)
    # entries not fitted (roll-heave, roll-pitch) are zero by symmetry in the model
    K = model.transfer(w)
    assert np.all(K[:, 0, 1] == 0) and np.all(K[:, 1, 2] == 0)


def test_s175_stable_and_passive(model):
    assert model.is_stable
    for e in model.entries:
        assert np.all(np.linalg.eigvals(e.A).real < 0), e.label
    p = model.passivity
    assert p.omega[0] <= 0.01 and p.omega[-1] >= 20.0
    # Re K_ii(jω) ≥ 0 on 0.01..20 rad/s; -1e-6 of the peak: round-off of the passivity rows of the fit
    for label in ("33", "55", "44"):
        assert p.min_re_diagonal_relative[label] >= -1e-6, (label, p.min_re_diagonal_relative)
    assert p.min_eig_heave_pitch >= -1e-6 and p.is_passive


def test_impulse_response_equals_direct_transform(model):
    t = np.linspace(0.0, 60.0, 241)
    Kss = model.kernel(t)
    for label in ("33", "55", "44"):
        i, j = ENTRIES[label]
        m = _kept(model, label)
        # tail ω^-2 beyond 1.8 rad/s: the asymptote of a rational kernel of relative degree one
        Kd = rad.retardation_function(model.omega[m], model.B_data[m, i, j], t, tail=2.0)
        err = np.abs(Kss[:, i, j] - Kd) / np.max(np.abs(Kd))
        # t ≥ 2 s: 5 % of max|K| (the fit error of B is ≤ 5 % of max B; measured 1-2 %)
        assert np.max(err[t >= 2.0]) <= 0.05, (label, np.max(err[t >= 2.0]))
        # t < 2 s: K(0) = (2/π) ∫ B dω is set by B beyond the table (no data there); the model and the
        # transform differ there by up to ~18 % of max|K| (44, 55), so only 25 % is asserted
        assert np.max(err) <= 0.25, (label, np.max(err))


def _second_order(omega, g, zeta, wn, a_inf):
    s = 1j * omega
    K = g * s / (s * s + 2 * zeta * wn * s + wn * wn)
    return a_inf + K.imag / omega, K.real


def test_closed_form_kernel_recovered():
    # K(s) = g s / (s² + 2ζω_n s + ω_n²): B = Re K(jω), A − A∞ = Im K(jω)/ω in closed form
    g, zeta, wn, a_inf = 3.0e7, 0.35, 0.7, 2.0e7
    w = np.linspace(0.2, 1.8, 30)
    A, B = _second_order(w, g, zeta, wn, a_inf)
    e = rad.fit_entry(w, A, B, None, orders=[2], outlier_tol=None)  # A∞ identified jointly
    assert e.order == 2
    # exact data of an order-2 kernel: recovered to round-off (1e-6 relative)
    assert e.A_inf == pytest.approx(a_inf, rel=1e-6)
    assert e.error_A < 1e-6 and e.error_B < 1e-6
    assert np.sort_complex(e.poles) == pytest.approx(np.sort_complex(np.roots([1, 2 * zeta * wn, wn * wn])), rel=1e-6)
    wd = np.geomspace(0.01, 20, 50)
    assert e.transfer(wd) == pytest.approx(g * 1j * wd / (-(wd**2) + 2j * zeta * wn * wd + wn * wn), rel=1e-6)
    # with A∞ given, the order search stops at 2 as well
    e2 = rad.fit_entry(w, A, B, a_inf, tol=1e-6, outlier_tol=None)
    assert e2.order == 2 and max(e2.error_A, e2.error_B) < 1e-6
    # Kramers-Kronig estimate on the same grid: the tail beyond 1.8 rad/s (ω^-2, exact for this kernel) and
    # the interpolation of B between points limit it to ~1e-3; 1 % of A∞ asserted
    est = rad.estimate_A_inf(w, A, B, tail=2.0)
    assert est == pytest.approx(a_inf, rel=1e-2)


def test_retardation_function_closed_form():
    # K(t) of g s/(s² + 2ζω_n s + ω_n²) (underdamped): g e^{-ζω_n t} (cos ω_d t − ζω_n/ω_d sin ω_d t)
    g, zeta, wn = 1.0, 0.35, 0.7
    w = np.linspace(0.01, 30.0, 3000)
    _, B = _second_order(w, g, zeta, wn, 0.0)
    t = np.linspace(0.0, 40.0, 81)
    wd = wn * np.sqrt(1 - zeta**2)
    exact = g * np.exp(-zeta * wn * t) * (np.cos(wd * t) - zeta * wn / wd * np.sin(wd * t))
    K = rad.retardation_function(w, B, t, tail=2.0)
    # the kernel jumps at t = 0 (K(0+) = g): the transform converges there like the ω^-2 tail, 1e-3 of g
    assert np.max(np.abs(K - exact)) < 1e-3 * g


def test_radiation_force_never_injects_energy(model):
    Ar, Br, Cr, A_inf = model.matrices()
    assert Ar.shape == (model.n_states, model.n_states) and Br.shape == (model.n_states, 3)
    assert Cr.shape == (3, model.n_states) and A_inf.shape == (3, 3)
    rng = np.random.default_rng(20240601)
    dt = 0.25
    t = np.arange(0.0, 1200.0, dt)
    # band-limited random velocities (heave m/s, roll and pitch rad/s) covering 0.05..2 rad/s
    b, a = signal.butter(2, [0.05 / np.pi * dt, 2.0 / np.pi * dt], btype="band")
    u = signal.lfilter(b, a, rng.standard_normal((t.size, 3)), axis=0) * np.array([1.0, 0.1, 0.05])
    sys = signal.StateSpace(Ar, Br, Cr, np.zeros((3, 3)))
    _, mu, _ = signal.lsim(sys, u, t)
    power = np.sum(mu * u, axis=1)
    energy = np.cumsum(0.5 * (power[1:] + power[:-1])) * dt
    # passive kernel (Hermitian part of K(jω) PSD): the energy absorbed is ≥ 0 at every time, not only at the
    # end; -1e-9 of the final value allows the round-off of lsim
    assert energy[-1] > 0
    assert np.min(energy) >= -1e-9 * energy[-1]


def test_casadi_matrices(model):
    ca = pytest.importorskip("casadi")
    Ar, Br, Cr, A_inf = rad.to_casadi(model)
    assert isinstance(Ar, ca.DM) and Ar.shape == (model.n_states, model.n_states)
    xi = ca.MX.sym("xi", model.n_states)
    sdot = ca.MX.sym("sdot", 3)
    f = ca.Function("rad", [xi, sdot], [Ar @ xi + Br @ sdot, Cr @ xi])
    x0 = np.ones(model.n_states)
    dx, mu = f(x0, np.zeros(3))
    assert np.allclose(np.asarray(dx).ravel(), model.Ar @ x0) and np.allclose(np.asarray(mu).ravel(), model.Cr @ x0)
