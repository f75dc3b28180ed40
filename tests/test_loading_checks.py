"""A ship.toml's loading condition is checked before any work: every physical impossibility (G outside the hull,
a draught above the deck edge, a non-positive mass or inertia, implausible radii of gyration, LCG outside the
hull, a stated draught that its mass contradicts) is one ``prctl: error:`` line, exit 2, and no output folder."""

import argparse
import math
import re
import shutil

import pytest

from prctl.errors import DataError
from prctl.hull.ship import HullShip, draught_tolerance
from prctl.model.ships import load_ship, ship_names

S175 = {"draught": "draught_m = 9.5\n", "mass": "mass_kg = 24609620.0\n", "KG": "KG_m = 9.55\n",
        "LCG": "LCG_m = -2.5474801\n", "r_x": "r_x_m = 8.331000531412196\n", "r_y": "r_y_m = 42.00000015479816\n"}


def _ship(tmp_path, name="s175", **edits):
    """A copy of the committed ship ``name`` in tmp_path with its ship.toml lines replaced (``{old: new}``)."""
    d = tmp_path / f"{name}-edited"
    shutil.copytree(load_ship(name).folder, d, ignore=shutil.ignore_patterns("bem.nc"))
    text = (d / "ship.toml").read_text()
    for old, new in edits.items():
        assert old in text, old
        text = text.replace(old, new)
    (d / "ship.toml").write_text(text)
    return d


def _edit(key, value):
    return {S175[key]: S175[key].split("=")[0] + f"= {value}\n"}


BAD = [  # (edit of s175's ship.toml, what the one error line must say)
    (_edit("KG", "-6.0"), r"KG_m = -6 m puts G at or below the keel.*D_m = 15.4 m"),
    (_edit("KG", "0.0"), r"KG_m = 0 m puts G at or below the keel"),
    (_edit("KG", "15.4"), r"KG_m = 15.4 m puts G at or above the deck edge.*D_m = 15.4 m"),
    (_edit("KG", "20.0"), r"KG_m = 20 m puts G at or above the deck edge"),
    (_edit("KG", "nan"), r"KG_m must be a finite number, got nan"),
    (_edit("mass", "-1.0"), r"mass_kg must be positive, got -1"),
    (_edit("mass", "0.0"), r"mass_kg must be positive, got 0"),
    (_edit("mass", "nan"), r"mass_kg must be a finite number, got nan"),
    (_edit("mass", "inf"), r"mass_kg must be a finite number, got inf"),
    ({S175["mass"]: "displacement_m3 = -24009.0\n"}, r"displacement_m3 must be positive, got -24009"),
    (_edit("draught", "0.0"), r"draught_m must be positive, got 0"),
    (_edit("draught", "-9.5"), r"draught_m must be positive, got -9.5"),
    (_edit("draught", "15.4"), r"draught_m = 15.4 m is at or above the deck edge .*D_m = 15.4 m"),
    (_edit("draught", "16.0"), r"draught_m = 16 m is at or above the deck edge"),
    (_edit("r_x", "0.0"), r"r_x_m must be positive, got 0"),
    (_edit("r_x", "-8.3"), r"r_x_m must be positive, got -8.3"),
    (_edit("r_x", "30.0"), r"r_x_m = 30 m exceeds \[particulars\] B_m = 25.4 m"),
    (_edit("r_y", "200.0"), r"r_y_m = 200 m exceeds \[particulars\] L_pp_m = 175 m"),
    (_edit("r_y", "-1.0"), r"r_y_m must be positive, got -1"),
    ({S175["r_x"]: "I_x_kg_m2 = 1.0e13\n"}, r"I_x_kg_m2 = 1e\+13 kg m2 \(radius of gyration 637.5 m.*B_m = 25.4 m"),
    ({S175["r_y"]: "I_y_kg_m2 = 0.0\n"}, r"I_y_kg_m2 must be positive, got 0"),
    ({S175["r_y"]: "I_y_kg_m2 = 1.0e15\n"}, r"I_y_kg_m2 = 1e\+15 kg m2 .*L_pp_m = 175 m"),
    (_edit("LCG", "100.0"), r"LCG_m = 100 m lies outside the hull's length \(x from -\d+\.\d+ to \d+\.\d+ m"),
    (_edit("LCG", "-200.0"), r"LCG_m = -200 m lies outside the hull's length"),
    # 1.5 m below and above the 9.506 m the mass implies
    (_edit("draught", "8.0"), r"draught_m = 8 m contradicts the 9.506 m its mass implies \(tolerance 0.08 m\): "
                              r"correct the mass or the draught"),
    (_edit("draught", "11.0"), r"draught_m = 11 m contradicts the 9.506 m its mass implies \(tolerance 0.11 m\)"),
    (_edit("draught", "9.39"), r"draught_m = 9.39 m contradicts the 9.506 m"),  # just beyond 1 % (0.0939 m)
    ({S175["mass"]: "displacement_m3 = 20000.0\n"}, r"draught_m = 9.5 m contradicts the \d\.\d{3} m its "
                                                    r"displacement implies.*correct the displacement or the draught"),
]


def _one_error_line(rc, err, out, pattern):
    assert rc == 2, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("prctl: error: ship.toml [loading] ") or lines[0].startswith(
        "prctl: error: ship.toml: [loading]: "), err
    assert re.search(pattern, lines[0]), err
    assert "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize("edit, pattern", BAD)
def test_impossible_loading_is_one_line_exit_2_no_output(tmp_path, run_cli, edit, pattern):
    d = _ship(tmp_path, **edit)
    out = tmp_path / "out"
    rc, err = run_cli(["ship", "info", "--ship", str(d / "ship.toml"), "--out", str(out)])
    _one_error_line(rc, err, out, pattern)


@pytest.mark.parametrize("argv", [
    ["ship", "gz"], ["ship", "gm-waves"], ["ship", "coefficients"], ["ship", "bem"], ["ship", "compare-paper"],
    ["simulate", "--omega", "0.5", "--U", "3", "--A-w", "1"],
    ["simulate", "--model", "hull", "--omega", "0.5", "--U", "3", "--A-w", "1"],
    ["chart"], ["mpc", "--actuator", "tank", "--omega", "0.5", "--U", "3", "--A-w", "1"],
    ["modes", "--omega", "0.6", "--U", "3"], ["export-fmu"],
])
def test_every_command_with_ship_checks_the_draught_first(tmp_path, run_cli, argv):
    """The draught check needs the hull's hydrostatics: every command with --ship runs it before --out."""
    d = _ship(tmp_path, **_edit("draught", "8.0"))
    out = tmp_path / ("out.fmu" if argv[0] == "export-fmu" else "out")
    rc, err = run_cli(argv + ["--ship", str(d), "--out", str(out)])
    _one_error_line(rc, err, out, r"draught_m = 8 m contradicts the 9.506 m its mass implies")


def test_kg_from_gm_outside_the_hull(tmp_path, run_cli):
    """A GM_t_m that puts G below the keel (container-2007-hull: KM about 14.8 m)."""
    d = _ship(tmp_path, "container-2007-hull", **{"GM_t_m = 1.84\n": "GM_t_m = 20.0\n"})
    out = tmp_path / "out"
    rc, err = run_cli(["ship", "info", "--ship", str(d), "--out", str(out)])
    _one_error_line(rc, err, out, r"GM_t_m = 20 m puts G at KG = -\d+\.\d{3} m, at or below the keel")


def test_a_draught_within_tolerance_is_accepted(tmp_path):
    """9.43 m stated, 9.506 m implied: 0.076 m < 1 % of the draught (0.0943 m)."""
    hs = HullShip(_ship(tmp_path, **_edit("draught", "9.43")))
    assert hs.equilibrium.draught_mid_m == pytest.approx(9.506, abs=1e-3)


def test_draught_tolerance():
    assert draught_tolerance(1.0) == 0.05 and draught_tolerance(5.0) == 0.05
    assert draught_tolerance(9.5) == pytest.approx(0.095) and draught_tolerance(11.75) == pytest.approx(0.1175)


def test_library_raises_data_error(tmp_path):
    with pytest.raises(DataError, match="KG_m = -6 m"):
        load_ship(_ship(tmp_path, **_edit("KG", "-6.0")))
    with pytest.raises(DataError, match="contradicts the 9.506 m"):
        _ = HullShip(_ship(tmp_path / "b", **_edit("draught", "11.0"))).equilibrium


# the committed ships: stated vs implied draught [m] (measured), within the tolerance
COMMITTED = {"s175": (9.5, 9.5063), "container-2007-hull": (11.75, 11.7997)}


@pytest.mark.parametrize("name", ["container-2007", "s175", "container-2007-hull", "container-2007-calibrated"])
def test_committed_ships_pass(name):
    from prctl.app.cli.common import ship_check

    assert name in ship_names()
    s = load_ship(name)
    ship_check(argparse.Namespace(ship=name, cmd="ship"))  # the CLI's check: no error
    if s.kind != "hull":
        return
    stated, implied = COMMITTED[name]
    eq = HullShip(s).equilibrium
    assert float(s.loading["draught_m"]) == stated
    assert eq.draught_mid_m == pytest.approx(implied, abs=5e-4)
    assert abs(stated - eq.draught_mid_m) <= draught_tolerance(stated)
    assert math.isfinite(eq.draught_mid_m)
