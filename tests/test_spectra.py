"""The Spectrum base: a spectrum defined in this file alone runs through the exceedance study unchanged; the measured
spectrum from a file against the JONSWAP it samples.

Independent truths: the Gaussian spectrum's energy in a band is scipy's normal CDF; the JONSWAP's m0 is Hs²/16
by its own normalisation (quadrature), which the measured spectrum recovers from samples by the trapezoid rule.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from scipy import stats

from prctl.analysis.exceedance import ExceedanceSpec, exceedance
from prctl.errors import ConditionError
from prctl.model.third_order import ShipModel
from prctl.seas.spectra import RETAINED_ENERGY, Jonswap, MeasuredSpectrum, Spectrum


@dataclass(frozen=True)
class Gaussian(Spectrum):
    """A toy narrow-band sea: S(ω) = m0 N(ω; ω_p, σ), m0 = Hs²/16 (defined here only)."""

    Hs: float
    Tp: float
    sigma: float = 0.05
    kind = "gaussian"

    def spectrum(self, omega):
        return self.Hs**2 / 16 * stats.norm.pdf(np.asarray(omega, float), self.omega_peak, self.sigma)

    def parameters(self):
        return {"Hs_m": self.Hs, "Tp_s": self.Tp, "sigma_rad_s": self.sigma}


@pytest.fixture(scope="module")
def model():
    return ShipModel()


def test_a_spectrum_of_ones_own_is_realised_and_accounted_by_the_base():
    g = Gaussian(4.0, 2 * np.pi / 0.46)
    # m0 on the base's grid (0.2-20 ω_p, trapezoid of 40001 points) against the closed form, 1e-6 relative
    assert g.m0 == pytest.approx(1.0, rel=1e-6)
    # the energy in a band is the normal CDF's difference (scipy), to the grid's trapezoid error (1e-6)
    a, b = 0.4425, 0.4893
    exact = stats.norm.cdf(b, 0.46, 0.05) - stats.norm.cdf(a, 0.46, 0.05)
    assert g.energy_between(a, b) == pytest.approx(exact, rel=1e-6)
    sea = g.realise(20, seed=3)
    assert (sea.amplitude**2 / 2).sum() == pytest.approx(RETAINED_ENERGY * g.m0, rel=1e-12)  # equal-energy bins
    assert sea.kind == "gaussian" and sea.parameters["sigma_rad_s"] == 0.05 and sea.parameters["seed"] == 3


def test_a_spectrum_of_ones_own_runs_through_the_exceedance_study(model):
    g = Gaussian(4.0, 2 * np.pi / 0.46)
    spec = ExceedanceSpec(spectrum=g, U=5.4806, hours=0.05, realisations=3, n_components=6, band="extrapolate")
    res = exceedance(model, spec, compiled=False)
    row = res.row()
    assert row["spectrum"] == "gaussian" and row["Hs_m"] == 4.0 and row["gamma"] is None
    r = model.coefficients.range
    exact = stats.norm.cdf(r.omega_max, 0.46, 0.05) - stats.norm.cdf(r.omega_min, 0.46, 0.05)
    assert res.band_energy_fraction == pytest.approx(exact, rel=1e-6)
    assert 0 <= res.max_roll_median_deg < 90 and res.p_exceed.shape == (len(spec.levels_deg),)
    # the JONSWAP path is the same study: Hs, Tp given, no spectrum column
    j = exceedance(model, ExceedanceSpec(Hs=4.0, Tp=13.5, U=5.4806, hours=0.05, realisations=3, n_components=6),
                   compiled=False).row()
    assert "spectrum" not in j and j["gamma"] == 3.3


def test_a_study_takes_a_spectrum_or_hs_tp_not_both(model):
    g = Gaussian(4.0, 13.5)
    with pytest.raises(ConditionError, match="not both"):
        ExceedanceSpec(spectrum=g, Hs=4.0, U=5.4806).validate(model)
    with pytest.raises(ConditionError, match="needs Hs and Tp"):
        ExceedanceSpec(Hs=4.0, U=5.4806).validate(model)


def test_measured_spectrum_from_a_file_recovers_the_jonswap_it_samples(tmp_path):
    J = Jonswap(6.0, 10.6)
    w = np.linspace(0.05, 4.0, 4000)
    f = tmp_path / "buoy.csv"
    rows = "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(w, J.spectrum(w), strict=True))
    f.write_text("omega_rad_s,S_m2_s_rad\n" + rows)
    M = MeasuredSpectrum.from_csv(f)
    # m0 of the samples (trapezoid, energy beyond 4 rad/s = 3 ω_p dropped: ~ (ω_p/ω)^4 / 5 of PM's tail, 0.3 %)
    assert M.m0 == pytest.approx(J.m0, rel=4e-3)
    assert M.Hs == pytest.approx(6.0, rel=2e-3)
    assert M.Tp == pytest.approx(10.6, rel=2e-3)  # the grid's spacing at the peak: 1e-3 rad/s of 0.593
    assert M.energy_between(0.4, 0.8) == pytest.approx(J.energy_between(0.4, 0.8), rel=1e-4)
    sea = M.realise(25, seed=1)
    assert sea.omega.min() >= w[0] and sea.omega.max() <= w[-1]  # nothing outside the numbers
    assert sea.parameters["source"] == "buoy.csv" and sea.kind == "measured"


@pytest.mark.parametrize("text, match", [
    ("omega,S\n0.1,1\n0.2,2\n0.3,1\n", "header row omega_rad_s,S_m2_s_rad"),
    ("omega_rad_s,S_m2_s_rad\n0.1,1\n0.2,x\n0.3,1\n", "must be a number"),
    ("omega_rad_s,S_m2_s_rad\n0.3,1\n0.2,2\n0.4,1\n", "strictly increasing"),
    ("omega_rad_s,S_m2_s_rad\n0.1,1\n0.2,-2\n0.3,1\n", ">= 0"),
    ("omega_rad_s,S_m2_s_rad\n0.1,1\n0.2,2\n", "at least 3"),
    ("omega_rad_s,S_m2_s_rad\n0.5,0\n0.6,400\n0.7,0\n", "it would break"),
])
def test_measured_spectrum_refuses_bad_files(tmp_path, text, match):
    f = tmp_path / "s.csv"
    f.write_text(text)
    with pytest.raises(ConditionError, match=match):
        MeasuredSpectrum.from_csv(f)
