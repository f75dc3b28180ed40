"""Actuators, plant and controller as separate objects, sensors and the EKF, the NMPC's bounds and fallbacks,
the closed loops."""

import gc
import json

import numpy as np
import pytest
import scipy.stats as st

from prctl.app.cli import main
from prctl.errors import ConditionError, PrctlError
from prctl.mpc.closed_loop import Scenario, run_closed_loop
from prctl.mpc.controllers import EKFObserver, NoControl
from prctl.mpc.estimator import EKFTuning, WaveEKF
from prctl.mpc.mismatch import draw_mismatch
from prctl.mpc.nmpc import NMPCConfig
from prctl.mpc.studies import Loops, judge_run
from prctl.plant.actuated_ship import ControlledShip
from prctl.plant.actuators import default_utank
from prctl.plant.sensors import Measurement, SensorSuite
from prctl.seas.waves import encounter_frequency
from prctl.simulation.simulator import simulate


@pytest.fixture(scope="module")
def cond(model):
    return model.condition(1172)


@pytest.fixture(scope="module")
def tank_loops(model):
    return Loops(model, "tank", compiled=False)


def test_utank_sizing(model):
    """The default U-tank: fluid 1-2 % of displacement, tuned to ω_0, physical bounds, GM loss < 10 %."""
    t = default_utank(model.roll_natural_frequency())
    m = model.rigid["m"]
    assert 0.01 <= t.fluid_mass / m <= 0.02
    assert t.omega_t == pytest.approx(model.roll_natural_frequency(), rel=1e-12)
    assert t.W < model.data.particulars["B"]
    assert t.gm_loss(model.data.particulars["displacement"]) < 0.1 * model.data.particulars["GM_t"]
    # static equilibrium of the tank fluid: its surface stays level in the earth frame, tau = -phi at rest
    assert t.c_tt * (-0.1) + t.c_t4 * 0.1 == pytest.approx(0.0, abs=1e-9 * t.c_tt)
    assert t.max_moment > 0 and t.tau_max < 0.5 * t.tau_stop  # the controller's limit well clear of the end stop


def test_utank_is_a_manometer_when_duct_and_reservoirs_match():
    """Independent truth: a U-tube of uniform cross-section oscillates at ω² = 2 g / ℓ, ℓ the length of its fluid
    column (2 h_r + W); the tank's energy-derived a_ττ, c_ττ must give it when the duct is as wide as a reservoir
    (A_d = A_r), for any geometry. And the reservoir empties (τ_stop) when the level drop (W/2) tan τ ≈ (W/2) τ
    reaches h_r."""
    from dataclasses import replace

    from prctl.plant.actuators import UTank
    from prctl.seas.waves import G

    for W, w_r, h_r in ((20.0, 1.5, 1.0), (26.0, 2.0, 2.5), (10.0, 0.5, 0.3)):
        t = replace(UTank(), W=W, w_r=w_r, h_d=w_r, h_r=h_r)
        assert t.A_d == pytest.approx(t.A_r)
        assert t.omega_t == pytest.approx(np.sqrt(2 * G / (2 * h_r + W)), rel=1e-12)
        assert (W / 2) * t.tau_stop == pytest.approx(h_r, rel=1e-12)


def test_plant_is_the_model(model, cond):
    """With no input the 'tank' plant integrates exactly the foundation's model (same expression)."""
    pl = ControlledShip(model, "tank")
    F = pl.step_function(2.0, 1.0, compiled=False)
    p = pl.parameters(cond)
    x = pl.initial_state(cond)
    xs = [x]
    for _ in range(100):
        xs.append(np.array(F(xs[-1], np.zeros(1), p)).ravel())
    r = simulate(model, cond, t_final=200, h=1.0, compiled=False)
    np.testing.assert_allclose(np.array(xs), r.states[::2], rtol=1e-12, atol=1e-15)


def test_ideal_tank_rate_matches_a_21_s_tank(model):
    """The ideal tank reverses its full moment in half the fluid period (≈ 10.6 s for T_t ≈ 21 s)."""
    pl = ControlledShip(model, "tank")
    T_t = 2 * np.pi / pl.utank.omega_t
    assert 20 < T_t < 22
    assert pl.tank.rate_max == pytest.approx(2 * pl.tank.max_moment / (T_t / 2), rel=1e-12)


def test_speed_and_heading_kinematics(model, cond):
    """ψ' = ω_e(U) follows the speed state; U' saturates asymmetrically at +a_acc / −a_dec; heading by
    Nomoto: χ' = r, r' = (K δ − r)/T."""
    pl = ControlledShip(model, "speed")
    p = pl.parameters(cond)
    x = pl.initial_state(cond)
    x[7] = 6.3
    xd = np.array(pl.f(x, [100.0], p)).ravel()
    assert xd[6] == pytest.approx(encounter_frequency(cond.omega, 6.3), rel=1e-14)
    assert xd[7] == pytest.approx(pl.speed.a_acc, rel=1e-14)
    assert np.array(pl.f(x, [0.0], p)).ravel()[7] == pytest.approx(-pl.speed.a_dec, rel=1e-14)
    xd = np.array(pl.f(x, [6.2], p)).ravel()
    assert xd[7] == pytest.approx((6.2 - 6.3) / pl.speed.T_U, rel=1e-12)
    assert pl.speed.a_dec < pl.speed.a_acc and 400 <= pl.speed.T_U <= 450
    ph = ControlledShip(model, "heading")
    xh = ph.initial_state(cond)
    xh[7], xh[8] = np.pi - np.radians(20), 0.002
    xdh = np.array(ph.f(xh, [np.radians(10)], ph.parameters(cond))).ravel()
    assert xdh[6] == pytest.approx(encounter_frequency(cond.omega, cond.U, np.pi - np.radians(20)), rel=1e-14)
    h = ph.heading
    assert xdh[7] == pytest.approx(0.002) and xdh[8] == pytest.approx((h.K_N * np.radians(10) - 0.002) / h.T_N)
    assert h.K_N * h.delta_max == pytest.approx(h.r_max)


def test_mismatch_draws(model):
    """tank-test draws stay in their documented ranges, are reproducible by seed, and give a plant that
    differs from the controller's model (ω_0 moves with K_ph and A44)."""
    ranges = {"B44": (0.7, 1.3), "K_ph": (0.93, 1.07), "K_zeta_phi": (0.8, 1.2), "A44": (0.9, 1.1)}
    draws = [draw_mismatch("tank-test", s) for s in range(50)]
    for d in draws:
        for g, (lo, hi) in ranges.items():
            assert lo <= d.factors[g] <= hi
    assert draw_mismatch("tank-test", 3) == draw_mismatch("tank-test", 3)
    d = draws[0]
    true = d.plant_model(model)
    assert true is not model and model.is_nominal and not true.is_nominal
    w_ratio = true.roll_natural_frequency() / model.roll_natural_frequency()
    I = model.rigid["I_x"] + model.coefficients.as_dict(*model.coefficients.centre)["A44"]
    A44 = model.coefficients.as_dict(*model.coefficients.centre)["A44"]
    expect = np.sqrt(d.factors["K_ph"] / ((model.rigid["I_x"] + d.factors["A44"] * A44) / I))
    assert w_ratio == pytest.approx(expect, rel=1e-12)
    assert draw_mismatch("none").plant_model(model) is model
    with pytest.raises(PrctlError):
        draw_mismatch("bogus")


def test_sensor_noise_statistics(model, cond):
    """The sensors see only their channels; the noise's sample variance matches σ² (χ² interval, 99.9 %)."""
    pl = ControlledShip(model, "utank")
    s = SensorSuite(pl.state_labels, noise="imu", seed=5)
    assert set(s.labels) == {"z", "phi", "theta", "phi_dot", "theta_dot", "tau"}
    assert "psi" not in s.labels and "z_dot" not in s.labels
    x = pl.initial_state(cond)
    n = 4000
    Y = np.array([s.measure(0.0, x).y for _ in range(n)]) - x[[0, 1, 2, 4, 5, 7]]
    for j, sig in enumerate(s.sigma):
        lo, hi = st.chi2.ppf([0.0005, 0.9995], n - 1) / (n - 1)
        assert lo <= np.var(Y[:, j], ddof=1) / sig**2 <= hi
    assert np.all(SensorSuite(pl.state_labels, noise="none").measure(0.0, x).y == x[[0, 1, 2, 4, 5, 7]])


def test_ekf_converges_on_the_22_experiments(model):
    """From ω_e +10 % and A_w −50 % (and the phase unknown), 400 s of noisy sensors without control: the
    EKF's ω_e within 1 %, A_w within 5 %, phase rms over the last 100 s below 5°, on every experiment."""
    cm = ControlledShip(model, "tank")
    for e in model.data.experiments:
        cond = model.condition(e.exp)
        pl = ControlledShip(model, "tank")
        F = pl.step_function(1.0, 0.25)
        p = pl.parameters(cond, extrapolate=True)
        x = pl.initial_state(cond)
        sens = SensorSuite(pl.state_labels, noise="imu", seed=e.exp)
        ekf = WaveEKF(cm, sens)
        ekf.start(sens.measure(0, x), omega_e_prior=1.1 * cond.omega_e, A_w_prior=0.5 * cond.A_w, U=cond.U)
        dpsi = []
        for k in range(1, 401):
            x = np.array(F(x, np.zeros(1), p)).ravel()
            if abs(x[1]) > np.radians(40):
                break
            ekf.update(sens.measure(k, x), np.zeros(1))
            dpsi.append((ekf.x[6] - x[6] + np.pi) % (2 * np.pi) - np.pi)
        assert abs(ekf.omega_e() / cond.omega_e - 1) < 0.01, e.exp
        assert abs(ekf.A_w / cond.A_w - 1) < 0.05, e.exp
        assert np.degrees(np.sqrt(np.mean(np.square(dpsi[-100:])))) < 5.0, e.exp


def test_ekf_is_consistent_nees(model):
    """NEES on a stochastic truth drawn from the filter's own model (process noise Q, sensor noise R): the
    Monte-Carlo average over M = 24 runs lies in its two-sided 95 % χ²(M n)/M interval at ≥ 85 % of the
    300 steps (95 % expected; the steps are correlated), and its mean is n within 10 %."""
    cm = ControlledShip(model, "tank")
    cond = model.condition(1172)
    M, K = 24, 300
    nees = np.zeros((M, K))
    tu = EKFTuning(p0_psi=0.05, p0_omega_frac=0.01, p0_A_frac=0.05)
    for r in range(M):
        rng = np.random.default_rng(100 + r)
        sens = SensorSuite(cm.state_labels, noise="imu", seed=1000 + r)
        ekf = WaveEKF(cm, sens, tuning=tu)
        x = cm.initial_state(cond)
        ekf.start(sens.measure(0, x), omega_e_prior=cond.omega_e, A_w_prior=cond.A_w, U=cond.U)
        xt = ekf.x + np.linalg.cholesky(ekf.P) @ rng.standard_normal(ekf.n)  # truth from the prior
        Lq = np.sqrt(np.diag(ekf.Q))
        for k in range(K):
            xn, _ = ekf._pred(xt, np.zeros(1), ekf.q)
            xt = np.array(xn).ravel() + Lq * rng.standard_normal(ekf.n)
            ekf.update(sens.measure(k + 1, xt[:7]), np.zeros(1))
            e = ekf.x - xt
            nees[r, k] = e @ np.linalg.solve(ekf.P, e)
    n = ekf.n
    avg = nees.mean(axis=0)
    lo, hi = st.chi2.ppf([0.025, 0.975], M * n) / M
    assert np.mean((avg >= lo) & (avg <= hi)) >= 0.85
    assert abs(avg.mean() / n - 1) < 0.10


class _Spy:
    """Wraps a controller and records every argument the closed loop hands it."""

    def __init__(self, inner):
        self.inner, self.seen = inner, []
        self.name, self.Ts, self.observer = inner.name, inner.Ts, inner.observer

    def start(self, meas, info):
        self.seen.append(meas)
        self.inner.start(meas, info)

    def observe(self, meas, u):
        self.seen.append(meas)
        self.inner.observe(meas, u)

    def control(self, t, u_prev):
        self.seen.append(("control", t))
        return self.inner.control(t, u_prev)

    def idle(self):
        return self.inner.idle()


def _refers_to(root, target, depth=6) -> bool:
    """Whether ``target`` is reachable from ``root`` through object references (breadth-first)."""
    seen, frontier = {id(root)}, [root]
    for _ in range(depth):
        nxt = []
        for o in frontier:
            for r in gc.get_referents(o):
                if r is target:
                    return True
                if id(r) not in seen and not isinstance(r, type | int | float | str | bytes):
                    seen.add(id(r))
                    nxt.append(r)
        frontier = nxt
    return False


def test_output_feedback_loop_cannot_read_the_plant(model, cond, tank_loops):
    """Output feedback: the controller receives Measurement samples of the sensor channels only (no ψ, no
    wave, no heave rate), holds no reference to the plant or the plant's ship, and the plant differs."""
    sc = Scenario(condition=cond, t_final=60, mismatch=draw_mismatch("tank-test", 2), seed=2)
    plant = tank_loops.plant(sc)
    ctl = tank_loops.controller("lqr", sc, plant)
    spy = _Spy(ctl)
    r = run_closed_loop(plant, spy, sc, sensors=ctl.observer.ekf.sensors)
    meas = [m for m in spy.seen if isinstance(m, Measurement)]
    assert len(meas) == 61 and all(m.labels == ("z", "phi", "theta", "phi_dot", "theta_dot") for m in meas)
    assert all(isinstance(m, Measurement) or m[0] == "control" for m in spy.seen)
    assert not _refers_to(ctl, plant) and not _refers_to(ctl, plant.model)
    assert plant.model is not ctl.model.model and not plant.model.is_nominal and ctl.model.model.is_nominal
    assert r.summary()["feedback"] == "output" and r.summary()["mismatch"]["factors"]["B44"] > 0


def test_tank_nmpc_output_feedback_prevents_roll_within_bounds(model, cond, tank_loops):
    """Prevention, ideal tank, output feedback, 300 s: roll stays below 0.5° while the uncontrolled plant's
    grows past 1°; inputs within magnitude and rate bounds; the loop's sample time is the controller's."""
    sc = Scenario(condition=cond, t_final=300, seed=1)
    r = tank_loops.run("nmpc", sc)
    u0 = tank_loops.run("none", sc)
    s = r.summary()
    assert s["max_roll_deg"] < 0.5 and u0.summary()["max_roll_deg"] > 1.0
    assert s["failures"] == 0 and s["estimator"]["omega_e_error_pct_final"] < 1.0
    b = tank_loops.ctl_model.input_bounds()
    assert np.all(r.inputs <= b.upper * (1 + 1e-6)) and np.all(r.inputs >= b.lower * (1 + 1e-6))
    du = np.abs(np.diff(np.vstack([np.zeros((1, 1)), r.inputs]), axis=0))
    assert np.all(du <= b.rate * tank_loops.Ts * (1 + 1e-6))
    assert tank_loops.nmpc().cfg.Ts == tank_loops.Ts and np.all(np.diff(r.sample_time) == tank_loops.Ts)


def test_tank_nmpc_with_mismatch(model, cond, tank_loops):
    """The done-when case: exp 1172, tank, tank-test mismatch, seed 1, output feedback: below 5°."""
    sc = Scenario(condition=cond, t_final=400, mismatch=draw_mismatch("tank-test", 1), seed=1)
    assert tank_loops.run("nmpc", sc).summary()["max_roll_deg"] < 5.0


def test_fallback_path(model, cond, monkeypatch):
    """A failing solver is reported; the stored plan is used for at most max_plan_age samples, then the safe
    input; the loop runs to the end and every fallback is counted."""
    loops = Loops(model, "tank", compiled=False)
    loops.cfg = NMPCConfig.for_kind("tank", compiled=False, N=10, max_plan_age=4)
    nm = loops.nmpc()
    real = nm.solver
    calls = {"n": 0}

    def flaky(**kw):
        calls["n"] += 1
        if calls["n"] > 3:
            raise RuntimeError("injected solver failure")
        return real(**kw)

    flaky.stats = real.stats
    monkeypatch.setattr(nm, "solver", flaky)
    r = loops.run("nmpc", Scenario(condition=cond, t_final=40, seed=0))
    st_ = list(r.status)
    assert len(st_) == 20 and st_[:3] == ["ok"] * 3
    assert st_[3:7] == ["fallback_shifted"] * 4  # max_plan_age = 4 moves of the last plan
    assert set(st_[7:]) == {"fallback_safe"}
    assert np.all(r.inputs[7:] == 0)  # safe input: no tank moment
    assert r.summary()["failures"] == 17


def test_max_iter_failure_is_reported(model, cond):
    """IPOPT stopped after one iteration does not 'succeed': the solve says so."""
    loops = Loops(model, "tank", compiled=False)
    loops.cfg = NMPCConfig.for_kind("tank", compiled=False, N=5, max_iter=1)
    cm = loops.ctl_model
    ok, plan, _, msg, _ = loops.nmpc().solve(cm.initial_state(cond), cm.parameters(cond), np.zeros(1),
                                             U_ord=cond.U, chi_ord=cond.chi)
    assert not ok and plan is None and "Maximum" in msg


def test_speed_fallback_orders_each_runs_own_stable_speed(model, monkeypatch):
    """One compiled speed NMPC shared by two experiments, every solve failing: each run's safe order comes
    from its own condition (hold its own speed where stable, else the nearest stable speed of its own
    Floquet line) — never the other experiment's speed, never back into the tongue."""
    loops = Loops(model, "speed", compiled=False)
    nm = loops.nmpc()
    monkeypatch.setattr(nm, "solver", lambda **kw: (_ for _ in ()).throw(RuntimeError("injected")))
    orders = {}
    for exp in (1172, 1188):
        c = model.condition(exp)
        r = loops.run("nmpc", Scenario(condition=c, t_final=20, feedback="state"))
        assert set(r.status) == {"fallback_safe"}
        U_c = r.inputs[0, 0]
        if loops.map.max_abs_multiplier(c.U, c.omega, c.A_w) <= 0.97:
            assert U_c == pytest.approx(c.U, abs=1e-9)
        else:
            assert U_c == pytest.approx(loops.map.nearest_stable(c.U, c.omega, c.A_w))
        assert loops.map.max_abs_multiplier(U_c, c.omega, c.A_w) <= 0.97
        orders[exp] = U_c
    assert model.condition(1172).U != model.condition(1188).U and orders[1172] != orders[1188]


def test_speed_nmpc_leaves_the_tongue_without_crossing(model):
    """Exp 1172 (inside the tongue), output feedback, prevention: the speed NMPC respects the asymmetric
    acceleration limits, ends at max|μ| < 0.99 (Floquet of the model) and never crosses the tongue."""
    loops = Loops(model, "speed", compiled=False)
    c = model.condition(1172)
    r = loops.run("nmpc", Scenario(condition=c, t_final=400, seed=1))
    U = r.state("U")
    sp = loops.ctl_model.speed
    assert np.all(np.diff(U) <= sp.a_acc * 1.0 * (1 + 1e-6)) and np.all(np.diff(U) >= -sp.a_dec * (1 + 1e-6))
    j = judge_run(r, model, loops.map)
    assert j["final_max_abs_multiplier"] < 0.99 and j["crossed_unstable_region"] is False
    assert r.summary()["max_roll_deg"] < 2.0
    assert r.extrapolated == bool(U.min() < model.coefficients.range.U_min or U.max() > model.coefficients.range.U_max)


def test_utank_end_stop_and_nmpc_angle_limit(model):
    """Recovery of 1182 (A_w = 3.5 m): the passive tank's fluid meets the end stop (τ ≤ τ_stop + 2°); the
    U-tank NMPC keeps |τ| ≤ τ_max + 0.5° everywhere along the plant's trajectory."""
    loops = Loops(model, "utank", compiled=False)
    c = model.condition(1182)
    sc = Scenario(condition=c, mode="recovery", t_final=500, t_engage=300, seed=0)
    passive = loops.run("none", sc)
    t = loops.ctl_model.utank
    tau = np.abs(passive.state("tau"))
    assert tau.max() <= t.tau_stop + np.radians(2.0)
    r = loops.run("nmpc", sc)
    assert np.degrees(np.abs(r.state("tau")).max()) <= np.degrees(t.tau_max) + 0.5
    s = r.summary()
    assert s["tank_angle_limit_deg"] == pytest.approx(np.degrees(t.tau_max))


def test_baselines_and_capsize(model, cond, tank_loops):
    spl = Loops(model, "speed", compiled=False)
    rule = spl.run("rule", Scenario(condition=cond, t_final=600, seed=0))
    assert rule.state("U").min() < cond.U - 1.0  # the rule fired and slowed the ship
    lqr = tank_loops.run("lqr", Scenario(condition=cond, t_final=600, seed=0))
    assert lqr.summary()["max_roll_deg"] < 1.0
    cap = tank_loops.run("none", Scenario(condition=cond, t_final=800, capsize_deg=5.0))
    assert cap.plant_status == "capsized" and cap.t_event is not None
    assert cap.time[-1] == cap.t_event and abs(np.degrees(cap.state("phi")[-1])) > 5.0
    assert len(cap.inputs) == len(cap.sample_time) == int(np.ceil(cap.t_event / 2.0))
    with pytest.raises(ConditionError):
        Scenario(condition=cond, mode="sometimes")
    with pytest.raises(ConditionError):
        Scenario(condition=cond, mode="prevention", t_engage=100)
    with pytest.raises(ConditionError):
        ControlledShip(model, "sails")


def test_recovery_mode_locks_utank_before_engagement(model, cond):
    loops = Loops(model, "utank", compiled=False)
    r = loops.run("none", Scenario(condition=cond, mode="recovery", t_final=500, t_engage=400))
    tau = r.state("tau")
    assert np.all(tau[r.time <= 400] == 0) and np.abs(tau[r.time > 420]).max() > 0
    assert np.degrees(np.abs(r.state("phi")[r.time <= 400]).max()) > 5  # roll built up meanwhile


def test_state_feedback_is_labelled(model, cond, tank_loops):
    r = tank_loops.run("lqr", Scenario(condition=cond, t_final=40, feedback="state"))
    s = r.summary()
    assert s["feedback"] == "state" and s["estimator"] is None and "state" in s["noise"]
    assert isinstance(tank_loops.controller("lqr", Scenario(condition=cond, feedback="output"), tank_loops.plant(
        Scenario(condition=cond))).observer, EKFObserver)
    assert NoControl(tank_loops.ctl_model, None, Ts=2.0).name == "none"


@pytest.mark.parametrize("argv,needle", [
    (["mpc", "--exp", "42", "--actuator", "tank"], "unknown experiment"),
    (["mpc", "--exp", "1172", "--actuator", "speed", "--controller", "lqr"], "LQR baseline"),
    (["mpc", "--exp", "1172", "--actuator", "tank", "--controller", "rule"], "speed actuator"),
    (["mpc", "--exp", "1172", "--actuator", "tank", "--t-engage", "900", "--mode", "recovery"], "inside"),
    (["mpc", "--exp", "1172", "--actuator", "jets"], "invalid choice"),
    (["mpc", "--exp", "1172", "--actuator", "tank", "--mismatch", "huge"], "invalid choice"),
    (["mpc", "--exp", "1172", "--actuator", "tank", "--seed", "-1"], "non-negative"),
    (["mpc-robust", "--actuators", "heading"], "unknown actuator"),
    (["mpc-robust", "--draws", "0"], "positive integer"),
    (["mpc", "--exp", "1172", "--actuator", "tank", "--guidance", "basin"], "no speed/heading guidance"),
    (["mpc", "--exp", "1172", "--actuator", "heading", "--guidance", "basin"], "plans a speed change"),
    (["mpc", "--exp", "1172", "--actuator", "speed", "--controller", "rule", "--guidance", "floquet"], "have none"),
    (["mpc-compare", "--actuators", "tank,utank", "--guidance", "floquet"], "no speed/heading guidance"),
    (["mpc-robust", "--actuators", "tank", "--guidance", "basin"], "no speed/heading guidance"),
    (["supervise", "--Hs", "9", "--Tp", "13.54", "--U", "5.48", "--actuator", "speed", "--controller", "rule",
      "--guidance", "basin"], "have none"),
])
def test_mpc_cli_errors(tmp_path, capsys, argv, needle):
    try:
        rc = main(argv + ["--out", str(tmp_path / "o")])
    except SystemExit as e:
        rc = e.code
    err = capsys.readouterr().err
    assert rc == 2 and needle in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_mpc_cli_runs(tmp_path, capsys):
    rc = main(["mpc", "--exp", "1172", "--actuator", "tank", "--controller", "lqr", "--t-final", "200",
               "--mismatch", "tank-test", "--seed", "3", "--no-compile", "--quiet", "--out", str(tmp_path)])
    assert rc == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    for k in ("max_roll_deg", "rms_roll_deg", "speed_loss_m_s", "failures", "uncontrolled_max_roll_deg", "feedback",
              "noise", "mismatch", "estimator", "final_U_m_s", "final_tuning", "final_max_abs_multiplier"):
        assert k in s
    assert s["feedback"] == "output" and s["mismatch"]["profile"] == "tank-test" and s["mismatch"]["seed"] == 3
    assert set(s["estimator"]) == {"omega_e_error_pct_final", "A_w_error_pct_final", "phase_error_deg_rms_last_200s"}
    assert (tmp_path / "closed_loop.csv").exists() and (tmp_path / "closed_loop.png").exists()


def test_study_options_that_would_be_ignored_are_errors(model, tmp_path):
    """Each study's spec holds only what it uses: the robustness study runs its own feedback variants, so its
    spec has no feedback (asking for one is a TypeError), and the comparison has no plant draws; a scenario
    keeps t_engage only in recovery mode."""
    from prctl.mpc.studies import CompareSpec, RobustSpec, scenario

    with pytest.raises(TypeError, match="feedback"):
        RobustSpec(actuators=("tank",), exps=(1172,), feedback="state")
    with pytest.raises(TypeError, match="mismatch"):
        CompareSpec(actuators=("tank",), mismatch="tank-test")
    assert scenario(model, 1172, mode="prevention", t_engage=400.0).t_engage == 0.0
    sc = scenario(model, 1172, mode="recovery", t_final=800.0, t_engage=400.0, mismatch="tank-test", seed=3)
    assert sc.t_engage == 400.0 and sc.mismatch.profile == "tank-test" and sc.seed == 3


def test_engine_order_rate_penalty(model):
    """The speed kinds' w_order smooths the engine order: on 1172 (prevention, state feedback, 300 s) the order's
    total variation with the default w_order = 2 is below 0.6 of that without it (measured 4.75 against 10.5
    m/s, the same max roll 0.50°), and the summary's speed_order_variation_m_s is Σ|ΔU_c| of the applied
    inputs."""
    c = model.condition(1172)
    sc = Scenario(condition=c, t_final=300, feedback="state")
    tv = {}
    for w in (0.0, 2.0):
        loops = Loops(model, "speed", compiled=False, guidance="floquet")
        loops.cfg = NMPCConfig.for_kind("speed", compiled=False, w_order=w)
        r = loops.run("nmpc", sc)
        tv[w] = r.summary()["speed_order_variation_m_s"]
        assert tv[w] == pytest.approx(np.abs(np.diff(r.inputs[:, 0])).sum(), rel=1e-12)
    assert NMPCConfig.for_kind("speed").w_order == 2.0 and NMPCConfig.for_kind("tank").w_order == 0.0
    assert tv[2.0] < 0.6 * tv[0.0]
