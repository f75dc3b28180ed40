"""The early-warning monitor against independent truth: synthetic phase-locked and independent signals,
scipy's Weibull likelihood and Gamma distribution, scipy's filters, the simulated ship, and the CLI's input
checks. All records are seeded: the tests are deterministic."""

from __future__ import annotations

import csv
import json
from dataclasses import replace

import numpy as np
import pytest
from scipy import optimize, signal, stats

from prctl.analysis.detection import (
    Monitor,
    MonitorConfig,
    calibrate,
    detect_record,
    envelope_alpha,
    glrt_threshold,
    normalised_phi2,
    null_indicator_samples,
    weibull_glrt,
)

FS = 2.0
WE = 0.58  # encounter frequency [rad/s] of the experiments' range


def _t(T):
    return np.arange(0, T, 1 / FS)


def test_glrt_statistic_is_the_maximised_weibull_likelihood_ratio():
    """Closed form M (r − 1 − ln r) against a numerical maximisation of scipy's Weibull log-likelihood."""
    rng = np.random.default_rng(0)
    k, lam0 = 3.2, 0.6
    for scale in (0.5, 0.6, 0.8, 1.2):
        x = stats.weibull_min.rvs(k, scale=scale, size=5, random_state=rng)

        def nll(lam, x=x):
            return -np.sum(stats.weibull_min.logpdf(x, k, scale=lam))

        best = optimize.minimize_scalar(nll, bounds=(lam0, 50 * lam0), method="bounded",
                                        options={"xatol": 1e-12})
        llr = nll(lam0) - min(best.fun, nll(lam0))
        assert weibull_glrt(x, k, lam0) == pytest.approx(llr, abs=1e-7)


@pytest.mark.parametrize("M,pf", [(1, 0.05), (2, 0.01), (4, 0.02)])
def test_glrt_threshold_gives_the_design_false_alarm_rate(M, pf):
    """Exact Weibull samples under H0 (scipy): the rejection rate lies in its 99.9 % binomial interval."""
    rng = np.random.default_rng(M)
    n = 20000
    x = stats.weibull_min.rvs(3.0, scale=0.6, size=(n, M), random_state=rng)
    h = glrt_threshold(M, pf)
    k = sum(weibull_glrt(row, 3.0, 0.6) >= h for row in x)
    lo, hi = stats.binom.ppf([0.0005, 0.9995], n, pf)
    assert lo <= k <= hi, (k, n * pf)


def test_monitor_filters_equal_scipy_batch_filters():
    """The per-sample biquads and running mean against scipy's sosfilt/lfilter on the same record."""
    cfg = MonitorConfig()
    rng = np.random.default_rng(3)
    t = _t(600)
    roll = np.radians(2) * np.cos(WE / 2 * t) + 0.002 * rng.standard_normal(t.size)
    mon = Monitor(cfg)
    got = []
    for tk, r in zip(t, roll, strict=True):
        mon.update(tk, r, 0.0)
        got.append(mon._phi2f.view(1)[0])
    nyq = np.pi * cfg.fs_hz
    sos = signal.butter(2, [cfg.band_rad_s[0] / nyq, cfg.band_rad_s[1] / nyq], btype="band", output="sos")
    want = normalised_phi2(roll, sos, envelope_alpha(cfg))
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)


def test_streaming_equals_batch():
    rng = np.random.default_rng(4)
    t = _t(900)
    a = np.radians(0.5) * np.exp(0.008 * t)
    roll = a * np.cos(WE / 2 * t + 0.3) + np.radians(0.05) * rng.standard_normal(t.size)
    pitch = np.radians(2) * np.cos(WE * t) + np.radians(0.05) * rng.standard_normal(t.size)
    batch = detect_record(t, roll, pitch)
    mon = Monitor()
    alarms = []
    for tk, r, p in zip(t, roll, pitch, strict=True):
        alarms += mon.update(tk, r, p)
    assert alarms == list(batch.alarms) and alarms  # identical, and not empty
    assert mon.first_alarm == batch.first_alarm


def test_phase_locked_signal_alarms_before_5_deg():
    """φ = a(t) cos(ω_e t / 2) with a growing 0.5° -> 12°, pitch = cos ω_e t, IMU-level noise."""
    rng = np.random.default_rng(5)
    t = _t(900)
    a = np.radians(np.minimum(0.5 * np.exp(0.01 * t), 12.0))
    roll = a * np.cos(WE / 2 * t) + np.radians(0.05) * rng.standard_normal(t.size)
    pitch = np.radians(2) * np.cos(WE * t) + np.radians(0.05) * rng.standard_normal(t.size)
    d = detect_record(t, roll, pitch)
    t5 = t[np.argmax(a > np.radians(5))]
    assert d.first_alarm["combined"] is not None and d.first_alarm["combined"] < t5
    assert d.first_alarm["glrt"] <= d.first_alarm["combined"]


@pytest.mark.parametrize("kind", ["independent sinusoids", "white noise", "forced at omega_e"])
def test_non_parametric_signals_do_not_alarm(kind):
    rng = np.random.default_rng(6)
    t = _t(1800)
    pitch = np.radians(2) * np.cos(WE * t + 0.4)
    if kind == "independent sinusoids":  # roll at a frequency unrelated to pitch (not 2:1)
        roll = np.radians(4) * np.cos(0.37 * t)
    elif kind == "white noise":
        roll = np.radians(1.0) * rng.standard_normal(t.size)
        pitch = np.radians(1.0) * rng.standard_normal(t.size)
    else:  # roll at the encounter frequency itself: φ² at 2 ω_e
        roll = np.radians(6) * np.cos(WE * t + 1.0)
    roll = roll + np.radians(0.05) * rng.standard_normal(t.size)
    d = detect_record(t, roll, pitch)
    assert d.first_alarm["combined"] is None, d.first_alarm


def test_false_alarm_rate_on_the_null_matches_the_design():
    """Tests on disjoint null windows (fresh seed, independent narrow-band roll and pitch): the GLRT's rejection
    rate at P_F = 0.05 lies in the 99.9 % binomial interval. This checks the Weibull model of the indicator
    and the calibration together (the Weibull fit is an approximation; P_F = 0.05 is tested because smaller
    rates need more windows than a unit test should run)."""
    cfg = replace(MonitorConfig(), p_false_alarm=0.05)
    k, lam = calibrate(null_indicator_samples(cfg, 400, seed=11))
    x = null_indicator_samples(cfg, 2400, seed=12).reshape(-1, cfg.glrt_samples)
    h = glrt_threshold(cfg.glrt_samples, cfg.p_false_alarm)
    n = x.shape[0]
    alarms = sum(weibull_glrt(row, k, lam) >= h for row in x)
    lo, hi = stats.binom.ppf([0.0005, 0.9995], n, cfg.p_false_alarm)
    assert lo <= alarms <= hi, (alarms, n * cfg.p_false_alarm)


def test_default_weibull_parameters_are_the_calibration():
    k, lam = calibrate(null_indicator_samples(MonitorConfig(), 400, seed=1))
    cfg = MonitorConfig()
    assert cfg.weibull_shape == pytest.approx(k, rel=1e-4) and cfg.weibull_scale == pytest.approx(lam, rel=1e-4)


def test_memory_is_bounded():
    mon = Monitor()
    rng = np.random.default_rng(7)
    for k in range(20000):
        mon.update(k / FS, 0.01 * rng.standard_normal(), 0.01 * rng.standard_normal())
    sizes = [b.a.size for b in (mon._roll, mon._ref, mon._phi2f, mon._reff, mon._ind)]
    assert sum(sizes) < 4 * mon._ns + 4 * mon._nw + 200 and not mon.trace.t


def test_simulated_ship_resonant_alarms_decaying_and_forced_silent(model):
    """Noisy records of the model: 1172 (resonant) alarms before 5°, 1173 (decaying) and a steady forced roll
    at ω_e in 1173's waves stay silent."""
    from prctl.analysis.monitor_eval import FORCED_WARMUP_S, forced_roll_function, measure_record
    from prctl.simulation.simulator import simulate

    out = {}
    for e in (1172, 1173):
        r = simulate(model, model.condition(e), t_final=1000, h=0.5)
        out[e] = measure_record(str(e), "experiment", r.time, r.states, seed=e)
    c = model.condition(1173)
    n, nw = 2000, int(FORCED_WARMUP_S / 0.5)
    p, _ = model.parameters(c)
    x0 = np.r_[c.initial_state(), 0.0]
    x0[1] = 0.0
    X = np.array(forced_roll_function(model, 0.5, n + nw)(x0, [3e8, c.omega_e], p)).T[nw:]
    forced = measure_record("forced", "forced", np.arange(1, n + 1) * 0.5, X, seed=9)
    assert forced.true_max_roll_deg > 5  # a large roll, yet not parametric
    d = {k: detect_record(r.time_s, r.roll, r.pitch, r.heave) for k, r in {**out, "forced": forced}.items()}
    assert d[1172].first_alarm["combined"] is not None and d[1172].first_alarm["combined"] < out[1172].t5_s
    assert d[1173].first_alarm["combined"] is None
    assert d["forced"].first_alarm["combined"] is None


# ------------------------------------------------------------------------------------------------ CLI
def _write(path, header, rows):
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)


def test_cli_detect_plain_csv(run_cli, tmp_path):
    """A CSV prctl did not write (other column order, an extra column, 1 Hz) is accepted."""
    rng = np.random.default_rng(8)
    t = np.arange(0, 900, 1.0)
    a = np.minimum(0.5 * np.exp(0.01 * t), 12.0)
    roll = a * np.cos(WE / 2 * t) + 0.05 * rng.standard_normal(t.size)
    pitch = 2 * np.cos(WE * t) + 0.05 * rng.standard_normal(t.size)
    src = tmp_path / "log.csv"
    _write(src, ["pitch_deg", "gps_knots", "time_s", "heave_m", "roll_deg"],
           [[f"{p:.4f}", "12.0", f"{tt:g}", "0.0", f"{r:.4f}"] for p, tt, r in zip(pitch, t, roll, strict=True)])
    out = tmp_path / "o"
    rc, err = run_cli(["detect", str(src), "--out", str(out)])
    assert rc == 0, err
    s = json.loads((out / "summary.json").read_text())
    assert s["sample_rate_hz"] == pytest.approx(1.0) and s["first_alarm_s"] is not None
    assert s["first_alarm_s"] < t[np.argmax(a > 5)]
    rows = list(csv.DictReader((out / "alarms.csv").open()))
    assert set(rows[0]) == {"time_s", "detector", "statistic", "threshold"}
    assert (out / "detect.png").stat().st_size > 1000


def test_cli_detect_accepts_prctl_simulate_output(run_cli, tmp_path):
    sim = tmp_path / "sim"
    assert run_cli(["simulate", "--exp", "1172", "--h", "0.5", "--out", str(sim)])[0] == 0
    rc, err = run_cli(["detect", str(sim / "simulation.csv"), "--out", str(tmp_path / "d")])
    assert rc == 0, err
    assert json.loads((tmp_path / "d" / "summary.json").read_text())["first_alarm_s"] is not None


@pytest.mark.parametrize("case,needle", [
    ("nan", "NaN"), ("unsorted", "increase"), ("gap", "not uniform"), ("slow", "at least 1 Hz"),
    ("column", "needs a column"), ("text", "not a number"), ("missing", "no such file"), ("short", "fewer than"),
])
def test_cli_detect_bad_input(run_cli, tmp_path, case, needle):
    t = np.arange(0, 400, 0.5)
    rows = [[f"{v:g}", "1.0", "0.5", "0.1"] for v in t]
    header = ["time_s", "roll_deg", "pitch_deg", "heave_m"]
    if case == "nan":
        rows[10][1] = "nan"
    elif case == "unsorted":
        rows[20][0], rows[21][0] = rows[21][0], rows[20][0]
    elif case == "gap":
        del rows[30:35]
    elif case == "slow":
        rows = rows[::4]
    elif case == "column":
        header[2] = "pitch"
    elif case == "text":
        rows[5][3] = "n/a"
    elif case == "short":
        rows = rows[:100]
    src = tmp_path / "in.csv"
    if case != "missing":
        _write(src, header, rows)
    out = tmp_path / "o"
    rc, err = run_cli(["detect", str(src), "--out", str(out)])
    assert rc == 2 and err.startswith("prctl: error:") and needle in err and "Traceback" not in err, err
    assert err.count("\n") == 1 and not out.exists()
