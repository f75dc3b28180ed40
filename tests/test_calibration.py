"""Calibration to the tank tests (issue 20): the batch simulator against the simulator, the folds' independence,
reproducibility, the calibrated ship as data, the ``calibrated`` mismatch profile and the CLI's checks."""

from __future__ import annotations

import json

import numpy as np
import pytest

from prctl.analysis.calibration import CalibrationSettings, _Problem, calibrate, fit_factors
from prctl.errors import DataError, PrctlError
from prctl.hull.ship import load_model
from prctl.model.factors import FACTOR_GROUPS, apply_factors, wavelength_scale
from prctl.model.third_order import ShipModel
from prctl.mpc.mismatch import calibrated_replicates, draw_mismatch
from prctl.simulation.simulator import simulate_batch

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
    from prctl.model.ships import load_ship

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
              factors=("B44", "K_zeta_phi"), nested_folds=0)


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
               "--generations", "0", "--bootstrap", "0", "--no-figures", "--quiet", "--nested-folds", "2",
               "--inner-folds", "2", "--candidate", "B44"])
    assert rc == 0
    s = json.loads((out / "summary.json").read_text())
    for key in ("loo", "paper_model", "nested_cv"):
        for f in ("mean_abs_error_pct", "true_positives", "false_positives", "true_negatives", "false_negatives",
                  *(("factors",) if key != "nested_cv" else ("fitted_to_tank", "folds"))):
            assert f in s[key]
    # the paper's model against Table 8, as the validation gives it (its README numbers)
    assert s["paper_model"]["false_positives"] == 5 and s["paper_model"]["false_negatives"] == 0
    assert abs(s["paper_model"]["mean_abs_error_pct"] - 23.7) < 0.05
    assert sum(s["loo"][f] for f in ("true_positives", "false_positives", "true_negatives", "false_negatives")) == 22
    n = s["nested_cv"]
    assert n["fitted_to_tank"] is True and n["chosen"] == ["B44", "B44"] and len(n["folds"]) == 2
    assert sorted(t for f in n["folds"] for t in f["tests"]) == sorted(n["tests"])  # every test once
    assert sum(n[f] for f in ("true_positives", "false_positives", "true_negatives", "false_negatives")) == 22
    p = s["paired_test"]
    assert p["predictions"] == "nested_cv" and p["n"] == 13 and 0 <= p["p_value"] <= 1
    assert set(p["all"]) == {"in_sample", "loo", "nested_cv"}
    assert s["settings"]["bounds_source"]["B44"]["physical"] is True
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
    (["--seeds", "0"], "must be a positive integer"),
    (["--nested-folds", "1"], "must be 0 or an integer >= 2"),
    (["--inner-folds", "1"], "must be an integer >= 2"),
    (["--candidate", "B44,foo"], "unknown factor groups foo"),
    (["--nested-folds", "23"], "at most the 22 tests"),
    (["--nested-folds", "5", "--inner-folds", "18"], "inner_folds must be at most 17"),
    (["--bound", "K_phphph=0.5:1.5", "--nested-folds", "0"], "not one of the fitted"),
])
def test_cli_calibrate_bad_input(tmp_path, capsys, argv, msg):
    from prctl.app.cli import main

    parse_time = argv[0] in ("--factors", "--seeds", "--candidate") or argv[:2] in (["--nested-folds", "1"],
                                                                                 ["--inner-folds", "1"])
    with pytest.raises(SystemExit) if parse_time else _nothing() as e:
        rc = main(["calibrate", "--out", str(tmp_path / "o"), *argv])
        assert rc == 2
    if parse_time:
        assert e.value.code == 2
    err = capsys.readouterr().err
    assert msg in err and "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("prctl: error:"), lines
    assert not (tmp_path / "o").exists()


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


# ---------------------------------------------------------------------------------------------- issue 29, item 3
_TINY = dict(samples=8, starts=1, generations=0, bootstrap=0, t_final=300.0, window=100.0, factors=("B44",),
             candidates=(("B44",), ("B44", "K_zeta_phi")), nested_folds=3, inner_folds=2)


def test_nested_cv_selection_never_sees_the_outer_test_fold(paper):
    """By construction: a selector that records what it was given. For each outer fold, the training tests it
    receives, the measured values visible to it and the values its problems hold are exactly the outer training
    tests' (the outer test fold's are NaN); the outer folds partition the 22 tests; the chosen set predicts the
    fold; and corrupting an outer test's measured value changes neither that fold's choice nor its prediction."""
    from prctl.analysis.calibration import nested_cv

    s = CalibrationSettings(**_TINY)
    seen = []

    def recording(problems, train, visible):
        held = {nm: set(np.flatnonzero(np.isfinite(p.measured)).tolist()) for nm, p in problems.items()}
        seen.append((set(train.tolist()), set(np.flatnonzero(np.isfinite(visible)).tolist()), held))
        # choose by the training values only: the candidate named by the parity of the visible sum
        names = list(problems)
        return names[int(np.nansum(visible)) % len(names)], {n: 0.0 for n in names}

    a = nested_cv(paper, s, select=recording)
    tests = [[a["tests"].index(t) for t in f["tests"]] for f in a["folds"]]
    assert sorted(i for t in tests for i in t) == list(range(22))  # a partition
    assert len(seen) == 3
    for (train, vis, held), test in zip(seen, tests, strict=True):
        assert not train & set(test) and train | set(test) == set(range(22))
        assert vis == train and all(h == train for h in held.values())
    # the outer test fold never influences its fold: corrupt a resonant test of fold 0 (keeping it resonant: the
    # folds are stratified by the outcomes, so a flipped outcome may regroup the tests)
    meas = np.array([e.max_roll_exp_deg for e in paper.experiments])
    bad = meas.copy()
    k = next(i for i in tests[0] if meas[i] >= 5.0)
    bad[k] = meas[k] * 1.7
    b = nested_cv(paper, s, measured=bad, select=recording)
    assert b["folds"][0]["chosen"] == a["folds"][0]["chosen"]
    assert b["folds"][0]["predicted_max_roll_deg"] == a["folds"][0]["predicted_max_roll_deg"]
    assert b["folds"][1]["factors"] != a["folds"][1]["factors"]  # fold 1 did train on it


def test_inner_selection_reads_only_its_training_tests(paper):
    """inner_cv_select on problems that hold NaN outside the training tests gives finite held-out objectives (a
    single NaN read would make them NaN), the same whatever values the other tests had."""
    from prctl.analysis.calibration import inner_cv_select

    s = CalibrationSettings(**{**_TINY, "candidates": (("B44",),)})
    meas = np.array([e.max_roll_exp_deg for e in paper.experiments])
    train = np.arange(0, 22, 3)
    vis = np.full(22, np.nan)
    vis[train] = meas[train]
    name, scores = inner_cv_select({"B44": _Problem(paper, s, measured=vis)}, train, vis, folds=2, seed=1)
    assert name == "B44" and np.isfinite(scores["B44"])
    other = meas * 7.0
    other[train] = meas[train]
    _, again = inner_cv_select({"B44": _Problem(paper, s, measured=other)}, train, other, folds=2, seed=1)
    assert again == scores


def test_stratified_folds_partition_and_balance():
    from prctl.analysis.calibration import stratified_folds

    lab = np.array([True] * 13 + [False] * 9)
    f = stratified_folds(lab, 5, np.random.default_rng(3))
    assert sorted(np.concatenate(f).tolist()) == list(range(22))
    assert max(len(x) for x in f) - min(len(x) for x in f) <= 1
    pos = [int(lab[x].sum()) for x in f]
    assert max(pos) - min(pos) <= 1


def test_paired_test_agrees_with_scipy():
    """Against scipy directly on a known array (the Wilcoxon statistic and exact p, the one-sided p, and the t
    interval of the mean from ttest_1samp): equal to 1e-12."""
    from scipy import stats

    from prctl.analysis.calibration import paired_test

    paper = np.array([-36.3, -35.0, -30.9, -53.1, 12.0, -5.2, 3.3, -8.8, 20.1, -15.5, 9.9, -2.4, 30.2])
    model = np.array([-30.1, -38.2, -20.0, -40.3, 10.5, -9.0, 1.1, -4.2, 25.0, -10.0, 8.1, -5.0, 21.7])
    r = paired_test(paper, model)
    d = np.abs(paper) - np.abs(model)
    w = stats.wilcoxon(d)
    ci = stats.ttest_1samp(d, 0.0).confidence_interval(0.95)
    assert r["n"] == 13 and r["statistic"] == pytest.approx(float(w.statistic), abs=1e-12)
    assert r["p_value"] == pytest.approx(float(w.pvalue), rel=1e-12)
    assert r["p_value_improvement"] == pytest.approx(float(stats.wilcoxon(d, alternative="greater").pvalue),
                                                     rel=1e-12)
    assert r["mean_improvement_pct_points"] == pytest.approx(float(d.mean()), rel=1e-12)
    np.testing.assert_allclose(r["interval"], [ci.low, ci.high], rtol=1e-12)
    assert paired_test(paper, paper)["p_value"] == 1.0  # no difference at all


def test_physical_bounds_are_stated_and_enforced(paper):
    """Every factor has a bound with a source; the defaults are those bounds; a fit never leaves its box (a box
    that excludes the unconstrained optimum ends on its edge); the best of several seeds is the lowest of their
    own objectives."""
    from prctl.analysis.calibration import DEFAULT_BOUNDS, PHYSICAL_BOUNDS, bound_sources, fit_best

    assert set(PHYSICAL_BOUNDS) == set(FACTOR_GROUPS)
    for k, b in PHYSICAL_BOUNDS.items():
        assert 0 < b.lower < 1 < b.upper and len(b.source) > 20 and DEFAULT_BOUNDS[k] == (b.lower, b.upper)
    assert bound_sources(DEFAULT_BOUNDS, ["B44"])["B44"]["physical"]
    assert not bound_sources({**DEFAULT_BOUNDS, "B44": (0.1, 2.0)}, ["B44"])["B44"]["physical"]
    s = CalibrationSettings(**{**_CHEAP, "factors": ("B44",), "bounds": {**DEFAULT_BOUNDS, "B44": (0.9, 1.1)},
                               "samples": 8})
    prob = _Problem(paper, s)
    f = fit_factors(prob, np.arange(22), seed=1)
    assert 0.9 <= f.factors["B44"] <= 1.1
    s2 = CalibrationSettings(**{**_CHEAP, "factors": ("B44",), "samples": 8, "seeds": 2})
    prob2 = _Problem(paper, s2)
    best = fit_best(prob2, np.arange(22), seed=1)
    each = [fit_factors(prob2, np.arange(22), seed=q) for q in (1, 2)]
    assert best.objective == min(e.objective for e in each)
    lo, hi = PHYSICAL_BOUNDS["B44"].lower, PHYSICAL_BOUNDS["B44"].upper
    assert lo <= best.factors["B44"] <= hi


def test_bound_numbers_are_the_projects_own_computations(paper):
    """The stated Ikeda floor and K_ζφ wavelength trends recomputed from prctl's Ikeda and hull code (rel 1e-3:
    they are stated to 4 digits)."""
    from prctl.analysis import calibration as c

    assert c.ikeda_damping_floor(paper) == pytest.approx(c.IKEDA_FRICTION_EDDY_FLOOR, rel=1e-3)
    assert c.ikeda_damping_floor(paper, lift=True) == pytest.approx(c.IKEDA_WITH_LIFT_FLOOR, rel=1e-3)
    tp, ts = c.kzp_wavelength_trends(paper)
    assert tp == pytest.approx(c.PAPER_KZP_TREND, rel=1e-3) and ts == pytest.approx(c.S175_KZP_TREND, rel=1e-3)
    b = c.PHYSICAL_BOUNDS["K_zeta_phi_wavelength"]
    # at the bounds the corrected trend is flat and the S175's
    assert c.PAPER_KZP_TREND * b.upper ** -c.TEST_WAVELENGTH_STEPS == pytest.approx(1.0, rel=1e-12)
    assert c.PAPER_KZP_TREND * b.lower ** -c.TEST_WAVELENGTH_STEPS == pytest.approx(c.S175_KZP_TREND, rel=1e-12)
