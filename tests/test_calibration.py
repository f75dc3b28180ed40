"""Calibration to the tank tests (issue 20): the batch simulator against the simulator, the folds' independence,
reproducibility, the calibrated ship as data, the ``calibrated`` mismatch profile and the CLI's checks."""

from __future__ import annotations

import json

import numpy as np
import pytest

from prctl.analysis.calibration import CalibrationSettings, _Problem, calibrate, fit_factors
from prctl.errors import DataError, PrctlError
from prctl.factors import FACTOR_GROUPS, apply_factors, wavelength_scale
from prctl.hull.ship import load_model
from prctl.model import ShipModel
from prctl.mpc.mismatch import calibrated_replicates, draw_mismatch
from prctl.simulate import simulate_batch

EXPS = (1172, 1176, 1183, 1192)  # resonant and not, three amplitudes, two speeds


@pytest.fixture(scope="module")
def paper():
    return ShipModel()


def test_batch_equals_the_simulator_on_the_perturbed_model(paper):
    """FactorBatch (factors as parameters of one compiled function, the wavelength group folded into per-test
    K_ζφ factors by the problem) against simulate_batch of the model with the factors applied to its
    coefficients (apply_factors, which rewrites the K_ζφ splines for the wavelength group): the same RK4
    arithmetic, so equal to rounding (1e-9 deg: the two graphs order the multiplications differently)."""
    f = {"B44": 0.6, "B44q": 1.7, "K_zeta_phi": 0.8, "K_ph": 0.97, "K_phphph": 1.4, "A44": 1.1,
         "K_coupling": 1.3, "K_zeta_phi_wavelength": 1.5}
    assert set(f) == set(FACTOR_GROUPS)
    s = CalibrationSettings(factors=tuple(f), t_final=400.0, window=100.0)
    prob = _Problem(paper, s)
    tests = np.array([[e.exp for e in prob.experiments].index(x) for x in EXPS])
    conds = [prob.conditions[i] for i in tests]
    got = prob.simulate(np.array([list(f.values()), [1.0] * len(f)]), tests)
    for k, model in enumerate((apply_factors(paper, f), paper)):
        sims = simulate_batch(model, conds, t_final=400.0, h=1.0)
        want_max = [np.degrees(r.max_abs("phi")) for r in sims]
        want_late = [np.degrees(r.max_abs("phi", t_from=300.0)) for r in sims]
        np.testing.assert_allclose(got[0, k], want_max, rtol=0, atol=1e-9)
        np.testing.assert_allclose(got[1, k], want_late, rtol=0, atol=1e-9)
    assert np.max(np.abs(got[0, 0] - got[0, 1])) > 0.1  # the factors do change the answer


def test_wavelength_factor_is_a_power_of_the_wavelength(paper):
    """s^(ln(λ/λ_ref)/ln 1.1): 1 at the reference wave and for s = 1, 1/s for a wave 1.1 times shorter;
    ω clamped to the tables (no extrapolation beyond the data's wavelengths); and
    apply_factors scales exactly K_wph_c and K_wph_s by it at the tables' frequencies, nothing else."""
    om_ref = paper.coefficients.centre[0]
    assert wavelength_scale(paper, 1.7, om_ref) == pytest.approx(1.0, abs=1e-15)
    assert wavelength_scale(paper, 1.0, 0.45) == pytest.approx(1.0, abs=1e-15)
    # a wave 1.1 times shorter (ω √1.1 = 0.4866 rad/s, inside the tables): 1/s
    assert wavelength_scale(paper, 1.7, om_ref * np.sqrt(1.1)) == pytest.approx(1 / 1.7, rel=1e-12)
    r = paper.coefficients.range
    assert wavelength_scale(paper, 1.7, 0.1) == wavelength_scale(paper, 1.7, r.omega_min)
    m = apply_factors(paper, {"K_zeta_phi_wavelength": 1.4})
    for om in (0.4425, 0.4583, 0.4893):
        a, b = paper.coefficients.as_dict(om, 5.48), m.coefficients.as_dict(om, 5.48)
        k = wavelength_scale(paper, 1.4, om)
        for n in a:
            want = a[n] * k if n in ("K_wph_c", "K_wph_s") else a[n]
            assert b[n] == pytest.approx(want, rel=1e-12, abs=0), n


def test_factors_at_one_reproduce_the_paper_model_exactly(tmp_path, paper):
    """A calibrated ship whose factors are all 1 is the paper's model: identical trajectories."""
    (tmp_path / "ship.toml").write_text(
        'name = "ones"\nkind = "tables"\n[calibration]\nfactors = { '
        + ", ".join(f"{g} = 1.0" for g in FACTOR_GROUPS) + " }\n")
    m = load_model(tmp_path)
    assert m.ship == "ones" and m.is_nominal
    conds = [paper.condition(e) for e in EXPS]
    for a, b in zip(simulate_batch(m, conds, t_final=300.0), simulate_batch(paper, conds, t_final=300.0),
                    strict=True):
        assert np.array_equal(a.states, b.states)


def test_the_committed_calibrated_ship_is_the_paper_times_its_factors(paper):
    m = load_model("container-2007-calibrated")
    from prctl.ships import load_ship

    s = load_ship("container-2007-calibrated")
    want = apply_factors(paper, s.factors)
    c = paper.condition(1172)
    a = simulate_batch(m, [c], t_final=200.0)[0]
    b = simulate_batch(want, [c], t_final=200.0)[0]
    assert np.array_equal(a.states, b.states)
    assert any("calibrate" in n for n in m.source.notes)
    assert len(calibrated_replicates()) >= 10


def test_ship_toml_calibration_errors(tmp_path):
    (tmp_path / "ship.toml").write_text('name = "x"\nkind = "tables"\n[calibration]\nfactors = { B45 = 1.0 }\n')
    with pytest.raises(DataError, match="unknown factor 'B45'"):
        load_model(tmp_path)
    (tmp_path / "ship.toml").write_text('name = "x"\nkind = "tables"\n[calibration]\nfactors = { B44 = -1.0 }\n')
    with pytest.raises(DataError, match="positive"):
        load_model(tmp_path)
    (tmp_path / "ship.toml").write_text(
        'name = "x"\nkind = "tables"\n[calibration]\nfactors = { B44 = 0.5 }\nbootstrap = "none.csv"\n')
    with pytest.raises(DataError, match="bootstrap file"):
        load_model(tmp_path)


_CHEAP = dict(samples=32, starts=1, generations=0, bootstrap=2, t_final=300.0, window=100.0,
              factors=("B44", "K_zeta_phi"))


def test_objective_by_hand(paper):
    """J from its definition: a resonant test predicted exactly and well inside the margin costs nothing; a
    non-resonant one predicted at 5° costs ln²(m); a resonant one predicted at half its size ln²(2)."""
    s = CalibrationSettings(**_CHEAP)
    prob = _Problem(paper, s)
    meas = np.array([20.0, 1.0, 20.0])
    sims = np.array([[[20.0, 5.0, 10.0]], [[20.0, 5.0, 10.0]]])
    J = prob.objective_from(sims, np.arange(3), meas)
    np.testing.assert_allclose(J, [np.log(1.3) ** 2 + np.log(2.0) ** 2], rtol=1e-12)


def test_fold_never_reads_its_test_and_the_fit_is_reproducible(paper):
    """Fold k's prediction is unchanged when test k's measured value is corrupted; the same settings give the
    same numbers twice (seeded Sobol sample, deterministic Nelder-Mead, seeded bootstrap)."""
    s = CalibrationSettings(**_CHEAP)
    k = 3  # any test; the check is on fold k
    a = calibrate(paper, s, folds=[k])
    meas = np.array([e.max_roll_exp_deg for e in paper.experiments])
    bad = meas.copy()
    bad[k] = meas[k] * 3.0 + 10.0
    b = calibrate(paper, s, measured=bad, folds=[k])
    assert a.rows[k]["loo_max_roll_deg"] == b.rows[k]["loo_max_roll_deg"]
    assert a.fit.factors != b.fit.factors or a.fit.objective != b.fit.objective  # the full fit did see it
    a2 = calibrate(paper, s, folds=[k])
    assert a2.fit == a.fit and json.dumps(a2.rows) == json.dumps(a.rows) and a2.bootstrap == a.bootstrap
    # the fit on the other tests alone is the same function of the same numbers
    prob = _Problem(paper, s)
    others = np.delete(np.arange(len(meas)), k)
    assert fit_factors(prob, others, seed=1) == fit_factors(prob, others, seed=1, measured=bad)


def test_calibrated_mismatch_draws_a_replicate(paper):
    reps = calibrated_replicates()
    d = draw_mismatch("calibrated", seed=5)
    assert d.factors in reps
    plant = d.plant_model(paper)
    assert not plant.is_nominal
    again = draw_mismatch("calibrated", seed=5)
    assert again.factors == d.factors
    # the plant is the paper's tables times the replicate, also when the controller's model is calibrated
    cal = load_model("container-2007-calibrated")
    c = paper.condition(1172)
    a = simulate_batch(d.plant_model(cal), [c], t_final=100.0)[0]
    b = simulate_batch(apply_factors(paper, d.factors), [c], t_final=100.0)[0]
    assert np.array_equal(a.states, b.states)
    from dataclasses import replace

    with pytest.raises(PrctlError, match="tables ship"):  # a ship without the paper's tables (e.g. a hull ship)
        d.plant_model(ShipModel(source=replace(paper.source, ship="a-hull", data=None)))


def test_cli_calibrate_small_run(tmp_path):
    from prctl.app.cli import main

    out = tmp_path / "cal"
    rc = main(["calibrate", "--out", str(out), "--factors", "B44", "--samples", "8", "--starts", "1",
               "--generations", "0", "--bootstrap", "0", "--no-figures", "--quiet"])
    assert rc == 0
    s = json.loads((out / "summary.json").read_text())
    for key in ("loo", "paper_model"):
        for f in ("mean_abs_error_pct", "true_positives", "false_positives", "true_negatives", "false_negatives",
                  "factors"):
            assert f in s[key]
    # the paper's model against Table 8, as the validation gives it (its README numbers)
    assert s["paper_model"]["false_positives"] == 5 and s["paper_model"]["false_negatives"] == 0
    assert abs(s["paper_model"]["mean_abs_error_pct"] - 23.7) < 0.05
    assert sum(s["loo"][f] for f in ("true_positives", "false_positives", "true_negatives", "false_negatives")) == 22
    assert (out / "loo.csv").read_text().count("\n") == 23
    m = load_model(out / "ship")
    assert m.ship == "container-2007-calibrated" and not m.is_nominal


@pytest.mark.parametrize("argv, msg", [
    (["--factors", "B44,foo"], "unknown factor groups foo"),
    (["--bound", "B44=0.9"], "expected NAME=LOWER:UPPER"),
    (["--bound", "B44q=0.5:2"], "not one of the fitted"),
    (["--bound", "B44=1.1:2"], "0 < lower < 1 < upper"),
    (["--ship", "s175"], "tank experiments"),
    (["--ship", "container-2007-calibrated"], "already calibrated"),
])
def test_cli_calibrate_bad_input(tmp_path, capsys, argv, msg):
    from prctl.app.cli import main

    with pytest.raises(SystemExit) if argv[0] == "--factors" else _nothing():
        rc = main(["calibrate", "--out", str(tmp_path / "o"), *argv])
        assert rc == 2
    err = capsys.readouterr().err
    assert msg in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False
