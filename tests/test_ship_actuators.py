"""Honest damping and actuators as ship data (issue 32, items 3 and 4).

* Ikeda's simplified roll damping outside its limits, with a negative component or below the plausibility floor is
  one ``prctl: error:`` line, exit 2, before any BEM and with no output folder, unless the ship.toml gives
  measured damping or accepts Ikeda's result with a reason (a negative component is never accepted); every
  summary says which damping a result used.
* The actuators come from the ship (``[actuators]``, defaults scaled from the ship and stated); the NMPC's speed
  orders lie within the ship's range (no astern order, none above its maximum speed): the NLP's bounds.

No BEM runs here: the barge is refused before it, the edited S175 copies keep the committed BEM table (its key
does not depend on the damping or actuator keys).
"""

import json
import re
import shutil
from dataclasses import replace

import numpy as np
import pytest

from prctl.errors import DataError
from prctl.hull.ikeda import ZETA_FLOOR, damping_problems, equivalent_zeta
from prctl.model.ships import load_ship
from prctl.plant.actuators import PAPER_B_M, actuator_spec

BARGE_TOML = """name = "barge"
kind = "hull"
[particulars]
L_pp_m = 100.0
B_m = 20.0
D_m = 10.0
[geometry]
file = "offsets.csv"
[loading]
draught_m = 5.0
mass_kg = 10250000.0
KG_m = 4.0
LCG_m = 0.0
r_x_m = 8.0
r_y_m = 25.0
[hydrodynamics]
source = "bem"
{extra}
[bem]
omega_max = 1.0
"""


def _barge(tmp_path, extra=""):
    """A 100 x 20 x 10 m box barge at 5 m draught from offsets (C_b = C_mid = 1: outside Ikeda's limits)."""
    d = tmp_path / "barge"
    d.mkdir()
    rows = ["x_m,z_m,y_m"] + [f"{x:.3f},{z:.3f},{y:.3f}" for x in np.linspace(-50.0, 50.0, 11)
                              for z, y in ((0.0, 0.0), (0.0, 10.0), (10.0, 10.0))]
    (d / "offsets.csv").write_text("\n".join(rows) + "\n")
    (d / "ship.toml").write_text(BARGE_TOML.format(extra=extra))
    return d


def _s175(tmp_path, edits=None, *, bem=True):
    """A copy of the committed S175 with ship.toml lines replaced (``{old: new}``), with its BEM table."""
    d = tmp_path / "s175-edited"
    shutil.copytree(load_ship("s175").folder, d,
                    ignore=None if bem else shutil.ignore_patterns("bem.nc", "bem_headings.nc"))
    text = (d / "ship.toml").read_text()
    for old, new in (edits or {}).items():
        assert old in text, old
        text = text.replace(old, new)
    (d / "ship.toml").write_text(text)
    return d


@pytest.fixture
def no_bem(monkeypatch):
    """Any BEM solve fails the test: the checks must come first."""
    import prctl.hull.bem as bem

    def refuse(*a, **k):
        raise AssertionError("a BEM was started")

    monkeypatch.setattr(bem, "solve_bem", refuse)


def _one_line(rc, err, out, pattern):
    assert rc == 2, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("prctl: error: "), err
    assert re.search(pattern, lines[0]), err
    assert "Traceback" not in err
    assert not out.exists()


IKEDA_C_MID = {'roll_damping = "ikeda"\n': 'roll_damping = "ikeda"\nC_mid = 0.995\n'}
ACCEPT = 'accept_ikeda_outside_limits = "C_mid a little above the fitted range (test)"\n'


# ---------------------------------------------------------------------------------------------- damping
@pytest.mark.parametrize("argv", [
    ["ship", "info"], ["simulate", "--omega", "0.5", "--U", "3", "--A-w", "1"], ["chart"],
    ["mpc", "--actuator", "tank", "--omega", "0.5", "--U", "3", "--A-w", "1"], ["modes", "--omega", "0.6", "--U", "3"],
])
def test_barge_outside_ikeda_is_refused_before_any_bem(tmp_path, run_cli, no_bem, argv):
    """The issue's barge: B44q = -4.2e7 (measured here) and C_b, C_mid beyond Ikeda's limits."""
    d = _barge(tmp_path)
    out = tmp_path / "out"
    rc, err = run_cli(argv + ["--ship", str(d), "--out", str(out)])
    _one_line(rc, err, out, r"ship.toml \[hydrodynamics\]: Ikeda's simplified roll damping of 'barge' has a negative "
                            r"component \(B44q = -4.21e\+07 < 0 at U = 0 m/s; C_b = 1 outside \[0.5, 0.85\]; "
                            r"C_mid = 1 outside \[0.9, 0.99\]\): give measured roll damping")


def test_a_negative_component_is_never_accepted(tmp_path, run_cli, no_bem):
    d = _barge(tmp_path, extra=ACCEPT)
    out = tmp_path / "out"
    rc, err = run_cli(["ship", "info", "--ship", str(d), "--out", str(out)])
    _one_line(rc, err, out, r"has a negative component \(B44q = -4.21e\+07")


def test_the_gz_curve_needs_no_damping(tmp_path, run_cli, no_bem):
    """Hydrostatics only: the barge's GZ curve is drawn whatever its damping."""
    out = tmp_path / "gz"
    rc, err = run_cli(["ship", "gz", "--ship", str(_barge(tmp_path)), "--out", str(out)])
    assert rc == 0, err and (out / "gz.csv").is_file()


def test_outside_limits_refused_then_accepted_with_its_reason(tmp_path, run_cli, no_bem, capsys):
    """C_mid = 0.995 (> 0.99) on the S175: an error before any BEM; accepted with a reason it runs (the committed
    BEM table) and the summary and stdout say which damping and that it lies outside the limits."""
    out = tmp_path / "info"
    d = _s175(tmp_path / "a", IKEDA_C_MID, bem=False)
    rc, err = run_cli(["simulate", "--ship", str(d), "--omega", "0.5", "--U", "3", "--A-w", "1", "--out", str(out)])
    _one_line(rc, err, out, r"Ikeda's simplified roll damping of 's175' is outside its validity \(C_mid = 0.995 "
                            r"outside \[0.9, 0.99\]\): give measured roll damping instead .*roll-decay.*or use it "
                            r"anyway with accept_ikeda_outside_limits")
    d = _s175(tmp_path / "b", {'roll_damping = "ikeda"\n': 'roll_damping = "ikeda"\nC_mid = 0.995\n' + ACCEPT})
    from prctl.app.cli import main

    capsys.readouterr()
    assert main(["ship", "info", "--ship", str(d), "--out", str(out)]) == 0
    stdout = capsys.readouterr().out
    s = json.loads((out / "hydrostatics.json").read_text())
    assert s["damping"]["method"] == "ikeda"
    assert s["damping"]["outside_limits"] == ["C_mid = 0.995 outside [0.9, 0.99]"]
    assert s["damping"]["accepted"] == "C_mid a little above the fitted range (test)"
    assert s["damping"]["zeta_eq_min"] > ZETA_FLOOR
    assert "roll damping: Ikeda's simplified method" in stdout and "OUTSIDE its limits (C_mid = 0.995" in stdout
    assert "accepted in ship.toml: C_mid a little above the fitted range (test)" in stdout


def test_the_s175_is_inside_ikedas_limits():
    """Measured: inside every limit; its least damped point (U = 0, 10 deg) has zeta_eq 1.14 %, above the floor."""
    from prctl.hull.ship import HullShip

    d = HullShip("s175").damping_summary()
    assert d["method"] == "ikeda" and d["outside_limits"] == [] and d["accepted"] is None
    assert d["zeta_eq_min"] == pytest.approx(0.0114, abs=5e-4) and d["zeta_eq_min_U_m_s"] == 0.0


def test_the_paper_ships_say_their_damping_comes_from_the_tables():
    from prctl.hull.ship import load_model

    assert load_model("container-2007").source.damping["method"] == "tables"
    cal = load_model("container-2007-calibrated").source.damping
    assert cal["method"] == "tables" and "calibration factor 0.2295" in cal["source"]


@pytest.mark.parametrize("edit, pattern", [
    ({'roll_damping = "ikeda"\n': 'roll_damping = "values"\nB44_viscous = -1.0e5\nB44q = 1.0e8\n'
                                  'roll_damping_source = "decay test"\n'}, r"B44_viscous = -100000 is negative"),
    ({'roll_damping = "ikeda"\n': 'roll_damping = "values"\nB44_viscous = 1.0e5\nB44q = -1.0e8\n'
                                  'roll_damping_source = "decay test"\n'}, r"B44q = -1e\+08 is negative"),
    ({'roll_damping = "ikeda"\n': 'roll_damping = "ikeda"\naccept_ikeda_outside_limits = "  "\n'},
     r"accept_ikeda_outside_limits must be a non-empty string"),
])
def test_bad_damping_values_are_one_line(tmp_path, run_cli, no_bem, edit, pattern):
    out = tmp_path / "out"
    rc, err = run_cli(["ship", "info", "--ship", str(_s175(tmp_path, edit, bem=False)), "--out", str(out)])
    _one_line(rc, err, out, pattern)


def test_measured_damping_needs_no_ikeda(tmp_path, no_bem):
    """Measured values win: the barge with roll-decay values passes the damping check (no Ikeda, no BEM)."""
    from prctl.hull.ship import HullShip

    d = _barge(tmp_path, extra='roll_damping = "values"\nB44_viscous = 2.0e6\nB44q = 5.0e7\n'
                               'roll_damping_source = "roll decay of the barge (test)"\n')
    HullShip(d).check_damping()


def test_damping_problems():
    U = np.array([0.0, 5.0])
    assert damping_problems(U, [1.0, 1.0], [-2.0, 1.0])["negative"] == ["B44q = -2 < 0 at U = 0 m/s"]
    crit = 1.0e9
    # zeta_eq = (B1 + (8/3pi) w phi_a B2) / crit at 10 deg
    assert equivalent_zeta(1.0e6, 0.0, 0.4, crit) == pytest.approx(1e-3)
    assert equivalent_zeta(0.0, 1.0e8, 0.4, crit) == pytest.approx(8 / (3 * np.pi) * 0.4 * np.radians(10) * 0.1)
    low = damping_problems(U, [1.0e6, 1.0e6], [1.0e6, 1.0e6], omega=0.4, critical=crit)["low"]
    assert len(low) == 1 and "0.11 % at 10 deg and U = 0 m/s < 0.5 %" in low[0]  # 1e-3 x (1 + 0.059)
    assert damping_problems(U, [1.0e7, 1.0e7], [0.0, 0.0], omega=0.4, critical=crit) == {"negative": [], "low": []}


# ---------------------------------------------------------------------------------------------- actuators
def test_committed_ships_actuators():
    """The speed bounds in force: the paper ships keep 3-9 m/s and order 0-12 m/s (12 m/s: the service speed of
    their surge model), the S175 4-12 m/s with orders 0-12 m/s and the paper ship's tank, stated, not silent."""
    for name in ("container-2007", "container-2007-calibrated"):
        a = actuator_spec(load_ship(name))
        assert a["speed"] == {"U_max": 9.0, "U_min": 3.0, "U_order_min": 0.0, "U_order_max": 12.0, "a_acc": 0.02,
                              "a_dec": 0.01, "T_U": 420.0}
        assert a["tank"] == "paper"
    a = actuator_spec(load_ship("s175"))
    assert (a["speed"]["U_min"], a["speed"]["U_max"], a["speed"]["U_order_min"], a["speed"]["U_order_max"]) == \
        (4.0, 12.0, 0.0, 12.0)
    assert a["speed"]["T_U"] == pytest.approx(420.0 * np.sqrt(175.0 / 281.0))
    assert a["tank"] == "paper"
    tank = next(n for n in a["notes"] if n.startswith("U-tank"))
    assert "the paper ship's tank, not sized for this ship" in tank and "beyond the half-beam 12.7 m" in tank


def test_defaults_are_scaled_and_ship_toml_wins(tmp_path):
    d = _s175(tmp_path, {'tank = "container-2007"\n': "speed_max_m_s = 10.0\nacceleration_m_s2 = 0.03\n"}, bem=False)
    text = (d / "ship.toml").read_text()
    (d / "ship.toml").write_text("\n".join(ln for ln in text.splitlines() if not ln.startswith("tank_reason")))
    a = actuator_spec(load_ship(d))
    assert a["speed"]["U_max"] == a["speed"]["U_order_max"] == 10.0
    assert a["speed"]["U_min"] == pytest.approx(10.0 / 3.0)
    assert a["speed"]["a_acc"] == 0.03
    assert a["tank"] == "scaled" and a["utank"]["W"] == pytest.approx(25.0 * 25.4 / PAPER_B_M)
    assert a["utank"]["x_t"] == pytest.approx(20.0 * 175.0 / 281.0)
    speed = next(n for n in a["notes"] if n.startswith("speed actuator"))
    assert "speed_max_m_s, acceleration_m_s2 from ship.toml" in speed


@pytest.mark.parametrize("lines, pattern", [
    ("speed_max_m_s = 13.0\n", r"speed_max_m_s = 13 m/s is above the speeds the ship's hydrodynamics cover "
                               r"\(\[grid\] U_max_m_s = 12 m/s\)"),
    ("speed_min_m_s = 2.0\norder_min_m_s = 3.0\n", r"0 <= order_min_m_s <= speed_min_m_s < speed_max_m_s <= "
                                                 r"order_max_m_s, got 3, 2, 12, 12 m/s"),
    ("order_max_m_s = 10.0\n", r"got 0, 4, 12, 10 m/s"),
    ("order_min_m_s = -1.0\n", r"order_min_m_s must be >= 0"),
    # 24 m apart, each 2 x 25.4 / 32.26 = 1.57 m wide (scaled): the outer walls 12.8 m from the centre line
    ('tank = "scaled"\ntank_reservoir_spacing_m = 24.0\n', r"reservoirs reach 12.8 m from the centre line, beyond "
                                                           r"the half-beam 12.7 m"),
    ('tank = "scaled"\ntank_angle_max_deg = 60.0\n', r"tank_angle_max_deg = 60 deg is at or beyond the reservoirs' "
                                                     r"end stop"),
    ("rudder_speed = 3.0\n", r"unknown key rudder_speed"),
])
def test_impossible_actuators_are_one_line(tmp_path, run_cli, no_bem, lines, pattern):
    d = _s175(tmp_path, {'tank = "container-2007"\n': lines}, bem=False)
    text = (d / "ship.toml").read_text()
    (d / "ship.toml").write_text("\n".join(ln for ln in text.splitlines() if not ln.startswith("tank_reason")))
    out = tmp_path / "out"
    rc, err = run_cli(["simulate", "--ship", str(d), "--omega", "0.5", "--U", "3", "--A-w", "1", "--out", str(out)])
    _one_line(rc, err, out, r"ship.toml: \[actuators\].*" + pattern)
    with pytest.raises(DataError):
        actuator_spec(load_ship(d))  # the library's check (load_model and every actuated plant call it)


def test_nmpc_speed_orders_within_the_ships_range(tmp_path):
    """The NLP's bounds: every engine order U_c in [order_min, U_max] (no astern, none above the maximum
    speed), the speed state in [U_min, U_max]; the ship's [actuators] values reach them. The paper's model
    carries the actuators of an edited ship (a cheap model; the bounds do not depend on the coefficients)."""
    from prctl.model.third_order import ModelSource, ShipModel
    from prctl.mpc.nmpc import NMPC, NMPCConfig
    from prctl.plant.actuated_ship import ControlledShip

    d = _s175(tmp_path, {'tank = "container-2007"\n': "speed_max_m_s = 11.0\nspeed_min_m_s = 5.0\n"
                                                      "order_min_m_s = 1.0\n"}, bem=False)
    for spec, (o_lo, o_hi, lo, hi) in ((None, (0.0, 12.0, 3.0, 9.0)),
                                       (actuator_spec(load_ship("container-2007")), (0.0, 12.0, 3.0, 9.0)),
                                       (actuator_spec(load_ship(d)), (1.0, 11.0, 5.0, 11.0))):
        src = ModelSource.paper() if spec is None else replace(ModelSource.paper(), actuators=spec)
        plant = ControlledShip(ShipModel(source=src), "speed")
        cfg = replace(NMPCConfig.for_kind("speed", compiled=False), N=2, expand=False)
        n = NMPC(plant, cfg, stability_grid=np.linspace(0.0, 12.0, 13))
        nx, nu, N = plant.nx, plant.nu, cfg.N
        iU, iUc = plant.index("U"), plant.input_labels.index("U_c")
        X_lo, X_hi = (b[: nx * (N + 1)].reshape(N + 1, nx)[1:, iU] for b in (n.lbx, n.ubx))
        U_lo, U_hi = (b[nx * (N + 1): nx * (N + 1) + N * nu].reshape(N, nu)[:, iUc] for b in (n.lbx, n.ubx))
        np.testing.assert_array_equal(U_lo, o_lo)
        np.testing.assert_array_equal(U_hi, o_hi)
        np.testing.assert_array_equal(X_lo, lo)
        np.testing.assert_array_equal(X_hi, hi)
        hw = plant.hardware_summary()
        assert hw["speed"]["order_min_m_s"] == o_lo and hw["speed"]["order_max_m_s"] == o_hi
        assert len(hw["notes"]) == 1
        assert hw["notes"][0].startswith("actuators: the paper ship's" if spec is None else "speed actuator: ")
