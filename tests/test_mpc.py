"""Actuators, the controlled plant, the NMPC's bounds and fallback path, and the closed loops."""

import json

import numpy as np
import pytest

from prctl.app.cli import main
from prctl.errors import ConditionError
from prctl.mpc.actuators import default_utank
from prctl.mpc.closed_loop import run_closed_loop
from prctl.mpc.controllers import LQRTank, NMPCController, NoControl, SpeedRule
from prctl.mpc.nmpc import NMPC, NMPCConfig
from prctl.mpc.plant import ControlledShip
from prctl.simulate import simulate
from prctl.waves import encounter_frequency


@pytest.fixture(scope="module")
def cond(model):
    return model.condition(1172)


def test_utank_sizing(model):
    """The default U-tank: fluid 1-2 % of displacement, tuned to ω_0, physical bounds, GM loss < 10 %."""
    t = default_utank(model.roll_natural_frequency())
    m = model.rigid["m"]
    assert 0.01 <= t.fluid_mass / m <= 0.02
    assert t.omega_t == pytest.approx(model.roll_natural_frequency(), rel=1e-12)
    assert t.W < model.data.particulars["B"]
    assert t.gm_loss(model.data.particulars["displacement"]) < 0.1 * model.data.particulars["GM_t"]
    # static equilibrium of the tank fluid: level in the earth frame, tau = -phi (c_tt tau = -c_t4 phi)
    assert t.c_tt == t.c_t4
    assert t.max_moment == pytest.approx(t.c_t4 * t.tau_max) and t.max_moment > 0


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


def test_speed_plant_kinematics(model, cond):
    """ψ' = ω_e(U) follows the speed state; U' = (U_c − U)/T_U saturates at ±a_max."""
    pl = ControlledShip(model, "speed")
    p = pl.parameters(cond)
    x = pl.initial_state(cond)
    x[7] = 6.3
    xd = np.array(pl.f(x, [100.0], p)).ravel()
    assert xd[6] == pytest.approx(encounter_frequency(cond.omega, 6.3), rel=1e-14)
    assert xd[7] == pytest.approx(pl.speed.a_max, rel=1e-14)
    xd = np.array(pl.f(x, [6.0], p)).ravel()
    assert xd[7] == pytest.approx((6.0 - 6.3) / pl.speed.T_U, rel=1e-12)
    ph = ControlledShip(model, "heading")
    xh = ph.initial_state(cond)
    xh[7] = np.pi - np.radians(20)
    xdh = np.array(ph.f(xh, [np.pi], ph.parameters(cond))).ravel()
    assert xdh[6] == pytest.approx(encounter_frequency(cond.omega, cond.U, np.pi - np.radians(20)), rel=1e-14)


def test_passive_utank_and_lqr_reduce_roll(model, cond):
    """Physics check of the U-tank coupling: the passive tank (pump off), tuned to ω_0, damps the roll."""
    pl = ControlledShip(model, "utank")
    none = run_closed_loop(ControlledShip(model, "tank"), NoControl(pl, cond), cond, t_final=600, Ts=2.0)
    passive = run_closed_loop(pl, NoControl(pl, cond), cond, t_final=600, Ts=2.0)
    assert passive.summary()["max_roll_deg"] < 0.5 < none.summary()["max_roll_deg"]


def _small_cfg(kind, **kw):
    return NMPCConfig.for_kind(kind, compiled=False, **kw)


def test_tank_nmpc_prevents_roll_within_bounds(model, cond):
    """Prevention, ideal tank, 300 s: roll stays below its initial 0.2° while the uncontrolled roll grows
    past 1°; every input is within the magnitude and rate bounds."""
    pl = ControlledShip(model, "tank")
    cfg = _small_cfg("tank", N=20)
    ctl = NMPCController(pl, cond, config=cfg)
    r = run_closed_loop(pl, ctl, cond, t_final=300, Ts=cfg.Ts)
    u0 = run_closed_loop(pl, NoControl(pl, cond), cond, t_final=300, Ts=cfg.Ts)
    s = r.summary()
    assert s["max_roll_deg"] <= np.degrees(cond.phi0) + 1e-9 and u0.summary()["max_roll_deg"] > 1.0
    assert s["failures"] == 0
    b = pl.input_bounds(cond)
    assert np.all(r.inputs <= b.upper * (1 + 1e-6)) and np.all(r.inputs >= b.lower * (1 + 1e-6))
    du = np.abs(np.diff(np.vstack([np.zeros((1, 1)), r.inputs]), axis=0))
    assert np.all(du <= b.rate * cfg.Ts * (1 + 1e-6))


def test_fallback_path(model, cond, monkeypatch):
    """A failing solver is reported; the shifted previous plan is applied, then the safe input; the loop
    runs to the end."""
    pl = ControlledShip(model, "tank")
    cfg = _small_cfg("tank", N=5)
    nm = NMPC(pl, cond, cfg)
    ctl = NMPCController(pl, cond, nmpc=nm)
    real = nm.solver
    calls = {"n": 0}

    def flaky(**kw):
        calls["n"] += 1
        if calls["n"] > 3:
            raise RuntimeError("injected solver failure")
        return real(**kw)

    monkeypatch.setattr(nm, "solver", flaky)
    monkeypatch.setattr(nm.solver, "stats", real.stats, raising=False)
    r = run_closed_loop(pl, ctl, cond, t_final=40, Ts=cfg.Ts)
    st = list(r.status)
    assert len(st) == 20 and st[:3] == ["ok"] * 3
    assert st[3:7] == ["fallback_shifted"] * 4  # the remaining N-1 = 4 moves of the last plan
    assert set(st[7:]) == {"fallback_safe"}
    assert np.all(r.inputs[7:] == 0)  # safe input: no tank moment
    assert r.summary()["failures"] == 17


def test_max_iter_failure_is_reported(model, cond):
    """IPOPT stopped after one iteration does not 'succeed': the step says so and falls back."""
    pl = ControlledShip(model, "tank")
    nm = NMPC(pl, cond, _small_cfg("tank", N=5, max_iter=1))
    st = nm.step(pl.initial_state(cond), pl.parameters(cond), np.zeros(1), U_ord=cond.U, chi_ord=cond.chi)
    assert st.status == "fallback_safe" and "Maximum" in st.message


def test_speed_nmpc_respects_acceleration(model, cond):
    """Ten speed-NMPC samples: the speed leaves the ordered value at no more than a_max."""
    pl = ControlledShip(model, "speed")
    cfg = _small_cfg("speed", N=12)
    r = run_closed_loop(pl, NMPCController(pl, cond, config=cfg), cond, t_final=50, Ts=cfg.Ts)
    U = r.state("U")
    assert abs(U[-1] - cond.U) > 0.1
    assert np.all(np.abs(np.diff(U)) <= pl.speed.a_max * cfg.Ts * (1 + 1e-9))
    assert r.extrapolated is False or U.min() < model.coefficients.range.U_min


def test_baselines_and_capsize(model, cond):
    pl = ControlledShip(model, "speed")
    rule = run_closed_loop(pl, SpeedRule(pl, cond), cond, t_final=600, Ts=5.0)
    assert rule.state("U").min() < cond.U - 1.0  # the rule fired and slowed the ship
    pt = ControlledShip(model, "tank")
    lqr = run_closed_loop(pt, LQRTank(pt, cond), cond, t_final=600, Ts=2.0)
    assert lqr.summary()["max_roll_deg"] < 1.0
    cap = run_closed_loop(pt, NoControl(pt, cond), cond, t_final=800, Ts=2.0, capsize_deg=5.0)
    assert cap.plant_status == "capsized" and cap.t_event is not None
    assert cap.time[-1] == cap.t_event and abs(np.degrees(cap.state("phi")[-1])) > 5.0
    assert len(cap.inputs) == len(cap.sample_time) == int(np.ceil(cap.t_event / 2.0))
    with pytest.raises(ConditionError):
        run_closed_loop(pt, NoControl(pt, cond), cond, mode="sometimes")
    with pytest.raises(ConditionError):
        ControlledShip(model, "sails")


def test_recovery_mode_locks_utank_before_engagement(model, cond):
    pl = ControlledShip(model, "utank")
    r = run_closed_loop(pl, NoControl(pl, cond), cond, t_final=500, Ts=2.0, mode="recovery", t_engage=400)
    tau = r.state("tau")
    assert np.all(tau[r.time <= 400] == 0) and np.abs(tau[r.time > 420]).max() > 0
    assert np.degrees(np.abs(r.state("phi")[r.time <= 400]).max()) > 5  # roll built up meanwhile


@pytest.mark.parametrize("argv,needle", [
    (["mpc", "--exp", "42", "--actuator", "tank"], "unknown experiment"),
    (["mpc", "--exp", "1172", "--actuator", "speed", "--controller", "lqr"], "LQR baseline"),
    (["mpc", "--exp", "1172", "--actuator", "tank", "--controller", "rule"], "speed actuator"),
    (["mpc", "--exp", "1172", "--actuator", "tank", "--t-engage", "900", "--mode", "recovery"], "t_engage"),
    (["mpc", "--exp", "1172", "--actuator", "jets"], "invalid choice"),
])
def test_mpc_cli_errors(tmp_path, capsys, argv, needle):
    try:
        rc = main(argv + ["--out", str(tmp_path)])
    except SystemExit as e:
        rc = e.code
    err = capsys.readouterr().err
    assert rc == 2 and needle in err and len(err.strip().splitlines()) == 1


def test_mpc_cli_runs(tmp_path, capsys):
    rc = main(["mpc", "--exp", "1172", "--actuator", "tank", "--controller", "lqr", "--t-final", "200",
               "--out", str(tmp_path)])
    assert rc == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    for k in ("max_roll_deg", "rms_roll_deg", "speed_loss_m_s", "failures", "uncontrolled_max_roll_deg"):
        assert k in s
    assert (tmp_path / "closed_loop.csv").exists() and (tmp_path / "closed_loop.png").exists()
