"""Loading conditions (issue 32, item 1): named [loadings.NAME] of a hull ship, selected as SHIP@NAME everywhere,
with a free-surface correction and a downflooding angle, and the IS Code criteria of every condition.

Independent truth: a free-surface correction is a virtual rise of G by FSC, so at the same mass the fluid GM is
the solid GM less FSC (the metacentre does not move: exact) and the fluid GZ is the solid GZ less FSC sin(heel)
where the ship does not trim when heeled (the S175 trims a little as it heels: its free trim balances the pitch
moment FSC sin(trim) adds, a second-order change, measured below 2e-5 m to 40 deg, tolerance 1e-4 m); the IS Code
areas of a condition with a downflooding angle below 40 deg end there (the module's own area function, checked
elsewhere against closed forms, at that angle).
"""

from __future__ import annotations

import csv
import json
import shutil

import numpy as np
import pytest

from prctl.hull.ship import HullShip
from prctl.model.ships import load_ship

FSC = 0.2
EXTRA = f"""
[loadings.slack]
draught_m = 9.5
mass_kg = 24609620.0
KG_m = 9.55
free_surface_m = {FSC}
downflooding_angle_deg = 35.0
LCG_m = -2.5474801
r_x_m = 8.331000531412196
r_y_m = 42.00000015479816
"""


@pytest.fixture(scope="module")
def ship_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("ships") / "s175x"
    shutil.copytree(load_ship("s175").folder, d)
    (d / "ship.toml").write_text((d / "ship.toml").read_text() + EXTRA)
    return d


def test_a_named_loading_is_the_ship_with_g_raised_by_the_free_surface(ship_dir):
    base, slack = HullShip(load_ship(ship_dir)), HullShip(load_ship(f"{ship_dir}@slack"))
    assert slack.ship.name == "s175@slack" and slack.ship.loadings == ("slack",) and base.ship.loading_name == ""
    assert slack.loading.KG == pytest.approx(base.loading.KG + FSC, abs=1e-12)
    from prctl.hull.hydrostatics import Pose

    gm_b, gm_s = (h.hydrostatics.gm(Pose(h.equilibrium.zG, 0.0, h.equilibrium.theta)) for h in (base, slack))
    # Hydrostatics.gm is a central difference over +-0.25 deg (relative error < 2e-5, tests/test_hull.py)
    assert gm_s == pytest.approx(gm_b - FSC, abs=2e-5)
    heel = np.array([0.0, 10.0, 20.0, 30.0, 40.0])
    np.testing.assert_allclose(slack.gz(heel), base.gz(heel) - FSC * np.sin(np.radians(heel)), rtol=0, atol=1e-4)
    assert any("free-surface correction 0.2 m" in n for n in slack.notes)
    assert any("loading condition 'slack'" in n for n in slack.notes)


def test_ship_loadings_judges_every_condition(ship_dir, run_cli, tmp_path):
    from prctl.hull.is_code import area

    rc, err = run_cli(["ship", "loadings", "--ship", str(ship_dir), "--heel-step-deg", "2.5", "--out",
                       str(tmp_path / "l")])
    assert rc == 0, err
    rows = list(csv.DictReader((tmp_path / "l" / "loadings.csv").open()))
    assert {r["loading"] for r in rows} == {"default", "slack"}
    doc = json.loads((tmp_path / "l" / "loadings.json").read_text())["loadings"]
    assert doc["slack"]["theta_f_deg"] == 35.0 and doc["default"]["theta_f_deg"] is None
    # the slack condition's areas to 40 deg end at its downflooding angle
    heel = np.arange(0.0, 60.0 + 1e-9, 2.5)
    gz = HullShip(load_ship(f"{ship_dir}@slack")).gz(heel)
    a40 = doc["slack"]["criteria"][1]  # 2.2.1's second area: to 40 deg or theta_f if less
    assert a40["name"].startswith("area 0-") and a40["name"] != "area 0-30 deg"
    assert a40["value"] == pytest.approx(area(heel, gz, 0.0, 35.0), rel=1e-9)
    # the default condition's rows are prctl ship gz's is_code.json, criterion by criterion
    rc, err = run_cli(["ship", "gz", "--ship", str(ship_dir), "--heel-step-deg", "2.5", "--out", str(tmp_path / "g")])
    assert rc == 0, err
    gzdoc = json.loads((tmp_path / "g" / "is_code.json").read_text())
    assert [c["value"] for c in gzdoc["criteria"]] == [c["value"] for c in doc["default"]["criteria"]]


@pytest.mark.parametrize("ship, says", [
    ("{d}@ballast", "has no loading condition 'ballast'; its named ones: slack"),
    ("container-2007@slack", "loading conditions are a hull ship's"),
    ("{d}@", "name the loading condition after '@'"),
])
def test_bad_loading_names_are_one_line(ship_dir, run_cli, tmp_path, ship, says):
    rc, err = run_cli(["ship", "info", "--ship", ship.format(d=ship_dir), "--out", str(tmp_path / "o")])
    assert rc == 2 and err.startswith("prctl: error:") and err.count("\n") == 1 and says in err, err
    assert not (tmp_path / "o").exists()


def test_a_virtual_g_above_the_deck_is_refused(tmp_path, run_cli):
    d = tmp_path / "s"
    shutil.copytree(load_ship("s175").folder, d)
    (d / "ship.toml").write_text((d / "ship.toml").read_text() + EXTRA.replace(f"free_surface_m = {FSC}",
                                                                               "free_surface_m = 6.0"))
    rc, err = run_cli(["ship", "info", "--ship", f"{d}@slack", "--out", str(tmp_path / "o")])
    assert rc == 2 and "[loadings.slack] KG_m + free_surface_m = 15.55 m" in err and "deck edge" in err, err


def test_a_named_loading_has_its_own_coefficients(ship_dir):
    """The coefficients' key (and so the cache entry and a committed table) belongs to the loading condition: a
    named loading never reads the default loading's coefficients (its GM differs by the free surface's 0.2 m)."""
    base, slack = HullShip(load_ship(ship_dir)), HullShip(load_ship(f"{ship_dir}@slack"))
    omega = base.omega_grid()
    assert base._cache_key(omega, True) != slack._cache_key(omega, True)
    # the committed table (the default loading's, same ship.toml apart from EXTRA) is never read for another key
    assert base.ship.grid.get("coefficients_table") and slack.ship.grid.get("coefficients_table")
