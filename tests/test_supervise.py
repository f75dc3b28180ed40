"""Closed loops in a sea of components and their supervision (issue 19): the sea plant against the independent
sea simulator, the supervisor forced on / off against the unsupervised loop / no control, the controller's
inputs, stored statistics against time series, and the CLI's checks."""

from __future__ import annotations

import json

import numpy as np
import pytest

from prctl.app.supervise import SuperviseSpec, summarise, supervise_realisation
from prctl.errors import ConditionError
from prctl.model.third_order import ShipModel
from prctl.mpc.closed_loop import Scenario, run_closed_loop
from prctl.mpc.studies import Loops
from prctl.mpc.supervisor import ForcedAlarm, Supervisor
from prctl.plant.sea_plant import SeaPlant, sea_condition
from prctl.plant.sensors import Measurement
from prctl.seas.spectra import Jonswap
from prctl.simulation.sea_runs import SeaRun, simulate_sea
from prctl.study_runner import Workspace

U = 5.4806
SHORT = dict(Hs=9.0, Tp=13.54, U=U, hours=0.1, components=12)  # 360 s, 12 components: cheap, still resonant


@pytest.fixture(scope="module")
def tank_loops():
    """The tank's loops (compiled NMPC), shared by this module's tests."""
    return Loops(ShipModel(), "tank", compiled=True)


@pytest.fixture(scope="module")
def sea():
    return Jonswap(9.0, 13.54).realise(12, seed=3, band="extrapolate", table=ShipModel().coefficients.range)


def test_sea_plant_equals_the_sea_simulator(sea, tank_loops):
    """The closed loop's sea plant with the actuator idle against prctl.simulation.sea_runs.simulate_sea (its own RK4
    with
    rotated phasors, a separate implementation): the same physics, so equal to rounding (1e-8 deg)."""
    loops = tank_loops
    cond = sea_condition(sea, U, phi0=np.radians(0.5))
    sc = Scenario(condition=cond, sea=sea, t_final=400.0, noise="none")
    plant = SeaPlant(loops.plant(sc), sea)
    ctl = loops.controller("none", sc, plant)
    r = run_closed_loop(plant, ctl, sc, sensors=ctl.observer.ekf.sensors)
    ref = simulate_sea(loops.model, SeaRun(sea=sea, U=U, phi0=np.radians(0.5)), t_final=400.0, h=0.25)
    np.testing.assert_allclose(np.degrees(r.state("phi")), np.degrees(np.interp(r.time, ref.time, ref.phi)),
                               rtol=0, atol=1e-8)
    np.testing.assert_allclose(r.state("z"), np.interp(r.time, ref.time, ref.z), rtol=0, atol=1e-9)
    assert np.abs(ref.z).max() > 1.0  # the sea does move the ship


def test_sea_plant_refuses_what_it_cannot_model(sea, tank_loops):
    loops = tank_loops
    plant = SeaPlant(loops.plant(Scenario(condition=sea_condition(sea, U), sea=sea)), sea)
    from prctl.model.third_order import Condition

    with pytest.raises(ConditionError, match="not this sea's nominal"):
        plant.parameters(Condition(omega=0.46, U=U, A_w=2.5))
    from prctl.plant.actuated_ship import ControlledShip

    with pytest.raises(ConditionError, match="head seas"):
        SeaPlant(ControlledShip(loops.model, "heading"), sea)
    with pytest.raises(ConditionError, match="recovery"):
        Scenario(condition=sea_condition(sea, U), sea=sea, mode="recovery", t_engage=100.0)
    with pytest.raises(ConditionError, match="SeaPlant"):  # a regular-wave plant for a run in a sea
        run_closed_loop(loops.plant(Scenario(condition=sea_condition(sea, U))), loops.controller(
            "none", Scenario(condition=sea_condition(sea, U)), loops.plant(Scenario(condition=sea_condition(sea, U)))),
            Scenario(condition=sea_condition(sea, U), sea=sea, t_final=10.0))


def test_forced_on_is_the_unsupervised_loop_and_forced_off_no_control(sea, tank_loops):
    """Supervisor(alarm always on) = the bare controller, sample for sample; always off = the idle actuator."""
    loops = tank_loops
    cond = sea_condition(sea, U, phi0=np.radians(0.5))
    sc = Scenario(condition=cond, sea=sea, t_final=200.0, seed=4)
    plant = SeaPlant(loops.plant(sc), sea)

    def run(wrap):
        ctl = loops.controller("lqr", sc, plant)
        sens = ctl.observer.ekf.sensors
        return run_closed_loop(plant, wrap(ctl) if wrap else ctl, sc, sensors=sens)

    bare = run(None)
    on = run(lambda c: Supervisor(c, ForcedAlarm(True)))
    off = run(lambda c: Supervisor(c, ForcedAlarm(False)))
    none = run_closed_loop(plant, (c := loops.controller("none", sc, plant)), sc, sensors=c.observer.ekf.sensors)
    assert np.array_equal(on.states, bare.states) and np.array_equal(on.inputs, bare.inputs)
    assert np.array_equal(off.states, none.states)
    assert np.abs(bare.inputs).max() > 0 and np.all(off.inputs == 0)


class _Spy:
    """A controller that records what it is given."""

    Ts, name = 1.0, "spy"

    def __init__(self):
        self.seen = []
        self.observer = type("NoEstimates", (), {"history": []})()

    def start(self, meas, info):
        self.seen.append(meas)

    def observe(self, meas, u):
        self.seen.append(meas)

    def control(self, t, u_prev):
        from prctl.mpc.nmpc import ControlStep

        return ControlStep(u=np.zeros(1), status="ok", solve_time=0.0)

    def idle(self):
        return np.zeros(1)


def test_the_supervised_controller_reads_measurements_only(sea, tank_loops):
    """Inside the supervisor the controller gets Measurement samples of the sensor channels, never the plant's
    state, wave or sea."""
    loops = tank_loops
    sc = Scenario(condition=sea_condition(sea, U, phi0=np.radians(0.5)), sea=sea, t_final=20.0)
    plant = SeaPlant(loops.plant(sc), sea)
    spy = _Spy()
    run_closed_loop(plant, Supervisor(spy, ForcedAlarm(True)), sc)
    assert spy.seen and all(isinstance(m, Measurement) for m in spy.seen)
    assert set(spy.seen[0].labels) == {"z", "phi", "theta", "phi_dot", "theta_dot"}


def test_stored_statistics_equal_the_time_series():
    """P from the stored per-realisation maxima equals P recomputed from the kept roll records."""
    spec = SuperviseSpec(**SHORT, realisations=3, actuator="tank", controller="lqr", quiet_s=60.0)
    ws = Workspace()  # the paper's ship; one monitor and one set of loops for the three realisations
    rows = [supervise_realisation(spec, r, keep_series=True, workspace=ws) for r in range(3)]
    s = summarise(spec, rows)
    for key in ("uncontrolled", "supervised"):
        maxima = [np.abs(np.array(r["series"][f"roll_{key}_deg"])).max() for r in rows]
        want = [float(np.mean(np.array(maxima) > lv)) for lv in spec.levels_deg]
        assert s[f"p_{key}"] == want
        for (lo, hi), p in zip(s[f"p_{key}_ci"], want, strict=True):
            assert lo <= p <= hi
    json.dumps(s)


@pytest.mark.parametrize("argv, msg", [
    (["--actuator", "heading"], "invalid choice"),
    (["--controller", "rule"], "speed rule needs --actuator speed"),
    (["--Hs", "30"], "steep"),
    (["--U", "12"], "outside the tabulated speeds"),
    (["--hours", "0.0001"], "whole number of seconds"),
    (["--scheduler", "nonsense"], "scheduler"),
])
def test_cli_supervise_bad_input(tmp_path, capsys, argv, msg):
    from prctl.app.cli import main

    base = {"--Hs": "9", "--Tp": "13.54", "--U": "5.4806"}
    for k, v in zip(argv[::2], argv[1::2], strict=True):
        base[k] = v
    args = ["supervise", "--out", str(tmp_path / "o"), *[x for kv in base.items() for x in kv]]
    if msg == "invalid choice":
        with pytest.raises(SystemExit):
            main(args)
    else:
        assert main(args) == 2
    err = capsys.readouterr().err
    assert msg in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_cli_supervise_writes_the_interface(tmp_path):
    from prctl.app.cli import main

    out = tmp_path / "sv"
    rc = main(["supervise", "--Hs", "9", "--Tp", "13.54", "--U", "5.4806", "--actuator", "tank", "--controller",
               "lqr", "--realisations", "2", "--hours", "0.1", "--components", "12", "--seed", "2", "--workers", "1",
               "--out", str(out), "--quiet"])
    assert rc == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["levels_deg"][:3] == [5.0, 10.0, 20.0] and s["feedback"] == "output"
    for k in ("p_uncontrolled", "p_supervised", "p_uncontrolled_ci", "p_supervised_ci", "engagements_per_hour",
              "false_engagements_per_hour"):
        assert k in s
    assert len(s["p_supervised"]) == len(s["levels_deg"])


class _Silent:
    """An alarm that never raises (only the level rule can engage)."""

    def update(self, t, roll, pitch, heave=0.0):
        return []


class _Idle:
    """The smallest controller a supervisor can wrap."""

    Ts = 1.0
    name = "idle"
    observer = None
    model = None

    def start(self, meas, info):
        pass

    def observe(self, meas, u_applied):
        pass

    def idle(self):
        return np.zeros(1)


def test_level_rule_engages_at_its_roll_and_not_below():
    """The plain roll-level rule (the default 5° of ``prctl supervise``) engages at the first sample whose
    measured |φ| exceeds it, never below it, and quiet (300 s below 3°) disengages again."""
    sup = Supervisor(_Idle(), _Silent(), engage_roll_deg=5.0, quiet_s=300.0, quiet_roll_deg=3.0)
    roll_deg = np.concatenate([np.linspace(0, 4.99, 100), [5.01], np.zeros(400)])
    for k, r in enumerate(roll_deg):
        sup.observe(Measurement(t=float(k), y=np.array([np.radians(r), 0.0]), labels=("phi", "theta")), None)
    # engaged at 5.01°; off at the first sample more than 300 s after the last loud one (t = 100 s)
    assert sup.engagements == [[100.0, 401.0]]
    assert SuperviseSpec(**SHORT).engage_roll_deg == 5.0 and SuperviseSpec(**SHORT).alarm_min_roll_deg == 1.5


def test_cli_supervise_zero_switches_the_rules_off():
    from prctl.app.cli.parser import build_parser

    base = ["supervise", "--out", "o", "--Hs", "9", "--Tp", "13.54", "--U", "5.4806"]
    a = build_parser().parse_args(base)
    assert (a.engage_roll_deg, a.alarm_min_roll_deg) == (5.0, 1.5)
    a = build_parser().parse_args([*base, "--engage-roll-deg", "0", "--alarm-min-roll-deg", "0"])
    assert (a.engage_roll_deg, a.alarm_min_roll_deg) == (None, None)
