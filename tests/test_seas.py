"""Irregular seas: spectra, discretisation, the multi-component model, batched statistics, exceedance.

Independent truths: the Pierson-Moskowitz closed forms (m0 = Hs²/16, cumulative energy), scipy's quadrature,
scipy.signal.welch on the elevation record, today's regular-wave model (simulate), the reduction of equal
frequencies to one wave, the roll symmetry φ -> −φ, statistics recomputed in NumPy from stored time series,
and scipy.stats' exact binomial interval.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import integrate, signal, stats

from prctl.analysis.exceedance import ExceedanceSpec, clopper_pearson, exceedance, poisson_interval
from prctl.errors import ConditionError
from prctl.seas import spectra as seas
from prctl.simulation.sea_runs import SeaRun, sea_statistics, simulate_sea
from prctl.simulation.simulator import simulate

TP = 2 * np.pi / 0.464


@pytest.fixture(scope="module")
def table(model):
    return model.coefficients.range


# ---------------------------------------------------------------------------------------------- spectra
@pytest.mark.parametrize("Hs,Tp", [(3.0, 10.0), (8.0, TP), (12.0, 16.0)])
def test_pm_m0_closed_form_and_quadrature(Hs, Tp):
    pm = seas.PiersonMoskowitz(Hs, Tp)
    # scipy's adaptive quadrature of the spectrum against the closed form Hs^2/16 (rel. 1e-8: quad's tolerance)
    m0 = integrate.quad(pm.spectrum, 0, np.inf, limit=400)[0]
    assert m0 == pytest.approx(Hs**2 / 16, rel=1e-8)
    # cumulative energy: closed form E(w) = m0 exp(-5/4 (wp/w)^4) against quadrature
    w = 1.2 * pm.omega_peak
    assert pm.energy_between(0, w) == pytest.approx(integrate.quad(pm.spectrum, 0, w)[0], rel=1e-7)


def test_jonswap_normalisation_and_dnv_approximation():
    J = seas.Jonswap(5.0, TP, 3.3)
    assert integrate.quad(J.spectrum, 0, np.inf, limit=400)[0] == pytest.approx(J.m0, rel=1e-7)
    # the numerically found C(γ) against DNV-RP-C205's closed approximation 1 − 0.287 ln γ (stated within 1 %)
    assert J._norm == pytest.approx(1 - 0.287 * np.log(3.3), rel=0.01)
    # energy of the trapezoid-tabulated cumulative against quadrature over the coefficients' band
    assert J.energy_between(0.4425, 0.4893) == pytest.approx(integrate.quad(J.spectrum, 0.4425, 0.4893)[0], rel=1e-5)
    # γ = 1 is Pierson-Moskowitz
    w = np.linspace(0.2, 2.0, 50)
    np.testing.assert_allclose(seas.Jonswap(5.0, TP, 1.0).spectrum(w), seas.PiersonMoskowitz(5.0, TP).spectrum(w))


def test_sampled_variance_equals_m0_within_the_discretisation_error():
    J = seas.Jonswap(6.0, TP)
    for n in (10, 30, 200):
        s = J.realise(n, seed=3, band="extrapolate")
        # equal-energy bins: sum A²/2 is the retained share of m0 exactly; the stated discretisation error is
        # the 0.2 % of the energy in the two cut tails
        assert s.variance == pytest.approx(seas.RETAINED_ENERGY * J.m0, rel=1e-9)
        assert abs(s.variance / (J.Hs**2 / 16) - 1) <= 1 - seas.RETAINED_ENERGY + 1e-12
        assert np.all(np.diff(s.omega) > 0)  # one component per bin, bins in order


def test_elevation_spectrum_matches_the_target_welch():
    """The elevation record of one 200-component realisation (3 h at 2 Hz, ship at rest) against S(ω).

    Welch (Hann, 2048 samples, 50 % overlap: 41 segments) has ~16 % relative scatter per bin; energies in
    0.05 rad/s bands (8 bins) scatter ~6 %; the tolerance 20 % is > 3 sigma."""
    J = seas.Jonswap(6.0, TP)
    s = J.realise(200, seed=11, band="extrapolate")
    fs = 2.0
    t = np.arange(0, 6 * 3600, 1 / fs)
    eta = s.elevation(t, U=0.0)
    assert np.var(eta) == pytest.approx(s.variance, rel=0.05)
    f, P = signal.welch(eta, fs=fs, nperseg=2048)
    w, Sw = 2 * np.pi * f, P / (2 * np.pi)  # one-sided PSD per rad/s
    wp = J.omega_peak
    for a in np.arange(0.8 * wp, 1.6 * wp, 0.05):
        sel = (w >= a) & (w < a + 0.05)
        got = np.trapezoid(Sw[sel], w[sel])
        want = integrate.quad(J.spectrum, w[sel][0], w[sel][-1])[0]
        assert got == pytest.approx(want, rel=0.2), a


def test_band_policies(table):
    J = seas.Jonswap(6.0, TP)
    with pytest.raises(seas.BandError, match="outside the tabulated band"):
        J.realise(20, band=None, table=table)
    tr = J.realise(20, band="truncate", table=table)
    assert np.all((tr.omega >= table.omega_min) & (tr.omega <= table.omega_max)) and not tr.extrapolated
    assert tr.represented_energy_fraction == pytest.approx(tr.band_energy_fraction, rel=1e-9)
    assert tr.variance == pytest.approx(tr.band_energy_fraction * J.m0, rel=1e-6)
    ex = J.realise(20, band="extrapolate", table=table)
    assert ex.extrapolated and ex.band_energy_fraction == pytest.approx(tr.band_energy_fraction)
    with pytest.raises(seas.BandError):
        seas.components([1.0, 1.0], [0.40, 0.46], table=table)
    c = seas.components([1.0, 1.0], [0.40, 0.46], band="truncate", table=table)
    assert c.n_components == 1 and c.band_energy_fraction == pytest.approx(0.5)
    with pytest.raises(ConditionError, match="break"):
        seas.Jonswap(14.0, TP)  # steeper than DNV's limit


# ---------------------------------------------------------------------------------------------- the model
def test_regular_sea_reproduces_the_regular_model(model, table):
    c = model.condition(1172)
    ref = simulate(model, c, t_final=600)
    r = simulate_sea(model, SeaRun(sea=seas.regular(c.A_w, c.omega, table=table), U=c.U, phi0=c.phi0, z0=c.z0),
                     t_final=600)
    # the same terms evaluated in another order and cos(ω_e t) by phasor rotation: round-off only
    scale = np.max(np.abs(ref.states), axis=0)
    assert np.max(np.abs(ref.states - r.states) / scale) < 1e-10


def test_equal_frequencies_sum_to_one_wave(model, table):
    c = model.condition(1172)
    one = simulate_sea(model, SeaRun(sea=seas.regular(c.A_w, c.omega, table=table), U=c.U), t_final=400)
    two = simulate_sea(model, SeaRun(sea=seas.components([0.3 * c.A_w, 0.7 * c.A_w], [c.omega, c.omega], table=table),
                                     U=c.U), t_final=400)
    np.testing.assert_allclose(two.states[:, :6], one.states[:, :6], rtol=0, atol=1e-12)


def test_roll_symmetry_in_an_irregular_sea(model, table):
    s = seas.Jonswap(8.0, TP).realise(30, seed=2, band="extrapolate", table=table)
    a = simulate_sea(model, SeaRun(sea=s, U=5.4806, phi0=np.radians(1.0)), t_final=1200)
    b = simulate_sea(model, SeaRun(sea=s, U=5.4806, phi0=np.radians(-1.0)), t_final=1200)
    assert np.max(np.abs(a.phi)) > np.radians(5)  # the test is about a resonant record
    np.testing.assert_allclose(b.phi, -a.phi, atol=1e-12)
    np.testing.assert_allclose(b.z, a.z, atol=1e-12)
    np.testing.assert_allclose(b.theta, a.theta, atol=1e-12)


def test_batched_statistics_equal_those_of_the_time_series(model, table):
    """Running max, up-crossings of +a, time above a and first exceedance, recomputed in NumPy."""
    J = seas.Jonswap(9.0, TP)
    runs = [SeaRun(sea=J.realise(12, seed=k, band="extrapolate", table=table), U=5.4806) for k in range(6)]
    levels = (5.0, 10.0, 20.0)
    st = sea_statistics(model, runs, duration=1800, levels_deg=levels, chunk_s=700, capsize_deg=1e3)
    assert st.exceeded().any()  # non-trivial
    for i, r in enumerate(runs):
        ts = simulate_sea(model, r, t_final=1800, capsize_deg=1e3)
        ph = np.degrees(ts.phi)
        assert st.max_roll_deg[i] == pytest.approx(np.max(np.abs(ph)), abs=1e-9)
        for k, a in enumerate(levels):
            assert st.upcrossings[i, k] == np.sum((ph[:-1] < a) & (ph[1:] >= a))
            assert st.time_above_s[i, k] == pytest.approx(np.sum(np.abs(ph[1:]) > a) * 1.0)
            idx = np.flatnonzero(np.abs(ph) > a)
            want = ts.time[idx[0]] if idx.size else np.nan
            np.testing.assert_equal(st.first_exceedance_s[i, k], want)


def test_capsize_freezes_and_is_timed(model, table):
    J = seas.Jonswap(12.0, TP)
    runs = [SeaRun(sea=J.realise(10, seed=k, band="extrapolate", table=table), U=5.4806) for k in range(4)]
    st = sea_statistics(model, runs, duration=3600, capsize_deg=25.0, levels_deg=(5.0,))
    ts = simulate_sea(model, runs[0], t_final=3600, capsize_deg=25.0)
    assert ts.status == "capsized"
    assert st.capsize_s[0] == pytest.approx(ts.t_event)
    # frozen at the first sample beyond the capsize angle: the running max is that sample's |φ|, as the series'
    assert st.max_roll_deg[0] == pytest.approx(np.degrees(np.max(np.abs(ts.phi))), abs=1e-9)


# ---------------------------------------------------------------------------------------------- exceedance
@pytest.mark.parametrize("k,n", [(0, 10), (3, 10), (10, 10), (57, 400)])
def test_clopper_pearson_against_scipy(k, n):
    lo, hi = clopper_pearson(k, n)
    ci = stats.binomtest(k, n).proportion_ci(0.95, method="exact")
    assert float(lo) == pytest.approx(ci.low, abs=1e-12) and float(hi) == pytest.approx(ci.high, abs=1e-12)


def test_poisson_interval_known_values():
    lo, hi = poisson_interval(0, 1.0)
    assert float(lo) == 0 and float(hi) == pytest.approx(3.6889, abs=1e-4)  # Garwood, 0 events
    lo, hi = poisson_interval(10, 2.0)
    assert float(lo) == pytest.approx(4.7954 / 2, abs=1e-4) and float(hi) == pytest.approx(18.3904 / 2, abs=1e-4)


def test_exceedance_monotone_in_height_and_interval_narrows(model):
    lo = exceedance(model, ExceedanceSpec(Hs=7.0, Tp=TP, U=5.4806, hours=0.5, realisations=120, n_components=12))
    hi = exceedance(model, ExceedanceSpec(Hs=10.0, Tp=TP, U=5.4806, hours=0.5, realisations=120, n_components=12))
    assert hi.p_exceed[1] > lo.p_exceed[1]  # same seeds (common random numbers), higher sea
    assert np.all(np.diff(hi.p_exceed) <= 0)  # P(>a) decreases with the level a
    c = hi.convergence([30, 120])
    w30, w120 = c["high"][0, 0] - c["low"][0, 0], c["high"][1, 0] - c["low"][1, 0]
    assert 0.35 < w120 / w30 < 0.65  # ~ 1/2 = sqrt(30/120) for a binomial interval
    assert hi.extrapolated and hi.band_energy_fraction == pytest.approx(0.2884, abs=1e-3)


def test_cli_sea_errors(run_cli, tmp_path):
    out = tmp_path / "o"
    cases = [
        (["simulate", "--sea", "jonswap", "--Hs", "6", "--Tp", "13.5", "--U", "5.48"], "band policy"),
        (["simulate", "--sea", "jonswap", "--Hs", "6", "--U", "5.48", "--band", "truncate"], "--Tp"),
        (["simulate", "--sea", "jonswap", "--Hs", "14", "--Tp", "13.5", "--U", "5.48", "--band", "truncate"], "break"),
        (["simulate", "--sea", "components", "--A-w", "1,1", "--omega", "0.45", "--U", "5.48"], "equally many"),
        (["simulate", "--omega", "0.464", "--A-w", "2", "--U", "5.48", "--Hs", "3"], "irregular sea"),
        (["simulate", "--omega", "0.45,0.46", "--A-w", "2,1", "--U", "5.48"], "--sea components"),
        (["exceedance", "--Hs", "6", "--Tp", "13.5", "--U", "5.48"], "--band"),
        (["exceedance", "--Hs", "6", "--Tp", "13.5", "--U", "9.5", "--band", "truncate"], "tabulated speeds"),
    ]
    for args, msg in cases:
        rc, err = run_cli([*args, "--out", str(out)])
        assert rc == 2 and err.startswith("prctl: error:") and msg in err and "Traceback" not in err, (args, err)
        assert not out.exists()


def test_cli_simulate_jonswap_summary(run_cli, tmp_path):
    out = tmp_path / "j"
    rc, err = run_cli(["simulate", "--sea", "jonswap", "--Hs", "8", "--Tp", f"{TP}", "--U", "5.4806",
                       "--components", "20", "--band", "extrapolate", "--t-final", "300", "--out", str(out)])
    assert rc == 0, err
    s = json.loads((out / "summary.json").read_text())
    assert s["sea"]["kind"] == "jonswap" and s["n_components"] == 20 and s["extrapolated"] is True
    assert s["band_energy_fraction"] == pytest.approx(0.2884, abs=1e-3) and "max_roll_deg" in s


def test_cli_exceedance_and_sweep_agree(run_cli, tmp_path):
    """`prctl exceedance` and the sweep evaluation run the same point to the same numbers; NetCDF = CSV."""
    import csv

    import xarray as xr

    from prctl.app.sweep import SweepSpec, run_sweep

    out = tmp_path / "e"
    rc, err = run_cli(["exceedance", "--Hs", "9", "--Tp", f"{TP}", "--U", "5.4806", "--hours", "0.25",
                       "--realisations", "24", "--components", "8", "--band", "truncate", "--quiet", "--out", str(out)])
    assert rc == 0, err
    row = next(csv.DictReader((out / "exceedance.csv").open()))
    ds = xr.open_dataset(out / "exceedance.nc", engine="h5netcdf")
    assert float(ds.p_exceed.sel(level_deg=10.0).values.ravel()[0]) == pytest.approx(float(row["p_exceed_10deg"]))
    assert float(ds.band_energy_fraction.values.ravel()[0]) == pytest.approx(float(row["band_energy_fraction"]))
    ds.close()
    assert (out / "exceedance.png").stat().st_size > 1000
    spec = SweepSpec(evaluation="exceedance", points=({"Hs": 9.0, "Tp": TP, "U": 5.4806, "hours": 0.25,
                                                       "realisations": 24,
                                            "components": 8, "band": "truncate"},))
    rows = run_sweep(spec, tmp_path / "s", scheduler="serial")
    assert rows[0]["status"] == "ok"
    for k in ("p_exceed_5deg", "p_exceed_10deg", "upcrossings_per_hour_5deg", "max_roll_median_deg"):
        assert float(rows[0][k]) == pytest.approx(float(row[k]), rel=1e-12)


def test_speed_outside_the_tables_needs_extrapolate_even_with_a_band_policy(model, table):
    """The band policy is about wave frequencies; a speed outside the tables is its own error."""
    from prctl.errors import OutOfTableError

    s = seas.Jonswap(6.0, TP).realise(5, band="extrapolate", table=table)
    with pytest.raises(OutOfTableError):
        simulate_sea(model, SeaRun(sea=s, U=9.0), t_final=10)
    assert simulate_sea(model, SeaRun(sea=s, U=9.0), t_final=10, extrapolate=True).extrapolated
