"""The tank tests as the judge of the hull model (issue 29 item 2, prctl.analysis.tank_judge).

Independent truths: the confusion counts and mean |error| of hand-made rows; the container hull's roll damping
against the paper's Table 11 as read from data/ (the ship.toml's transcription, and that Table 11 depends on the
speed alone); the hull model's small-amplitude roll frequency against the hull's GM (mesh hydrostatics, not the
model's sections), inertia and the committed BEM's A44, and against the period of a free decay the model itself
integrates; the interface's files and keys from a short run; one-line refusals (exit 2) before any work.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from prctl.analysis.tank_judge import scores

SHIP = "container-2007-hull"


def test_scores_count_by_hand():
    """Six made-up tests: tank resonant in 1, 2, 3 (measured 20, 10, 8 deg), not in 4, 5, 6; the model says yes in
    1, 3, 4 and no in 2, 5, 6. Hand: TP 2 (1, 3), FN 1 (2), FP 1 (4), TN 2 (5, 6); errors on the resonant ones
    (25 - 20)/20 = 25 %, (5 - 10)/10 = -50 %, (8 - 8)/8 = 0: mean |error| 25 %."""
    s = scores([25.0, 5.0, 8.0, 12.0, 1.0, 0.5], [True, False, True, True, False, False],
               [20.0, 10.0, 8.0, 1.0, 2.0, 0.7], [True, True, True, False, False, False])
    assert s == {"mean_abs_error_pct": pytest.approx(25.0), "resonant_tests": 3, "true_positives": 2,
                 "false_positives": 1, "true_negatives": 2, "false_negatives": 1}


def test_table11_damping_transcribed_and_by_speed_only():
    """The ship.toml's roll damping by speed is Table 11 (data/table11_damping.csv) at every test's omega_e: the
    value at each test's speed equals Table 11's row of its encounter frequency, i.e. Table 11 is a function of the
    speed alone (seven rows at 5.4806 m/s with different omega_e and A_w carry the same values)."""
    from prctl.model.ships import load_ship
    from prctl.model.tables import load_ship_data

    hy = load_ship(SHIP).hydrodynamics
    U = np.asarray(hy["roll_damping_U_m_s"])
    data = load_ship_data()
    t11 = data.damping
    for e in data.experiments:
        j = int(np.argmin(np.abs(t11.grid - e.omega_e_table)))
        assert abs(t11.grid[j] - e.omega_e_table) < 1e-9
        assert np.interp(e.U, U, hy["B44_viscous"]) == pytest.approx(t11.column("B44")[j], rel=1e-9), e.exp
        assert np.interp(e.U, U, hy["B44q"]) == pytest.approx(t11.column("B44q")[j], rel=1e-9), e.exp
    assert hy["B44_includes_radiation"] is True


@pytest.fixture(scope="module")
def hull_model():
    from prctl.hull.ship import load_model

    return load_model(SHIP, family="hull")  # the committed bem.nc: no BEM solve


def test_committed_bem_covers_the_tests(hull_model):
    """The committed BEM is the hull's (its key matches: no solve) and covers the roll (omega_e/2) and the tests'
    wave and encounter frequencies."""
    from prctl.hull.ship import HullShip
    from prctl.model.tables import load_ship_data

    b = HullShip(SHIP).bem()
    assert b["path"].endswith("container-2007-hull/bem.nc")
    w = hull_model.data.omega_bem
    for e in load_ship_data().experiments:
        we = e.omega + e.omega**2 / 9.81 * e.U
        assert w[0] < we / 2 and we < w[-1] and w[0] < e.omega < w[-1]


def test_roll_natural_frequency_from_gm_and_inertia(hull_model):
    """omega_0 = sqrt(rho g V GM / (I_x + A44(omega_0))) from the mesh's hydrostatics (not the model's sections), the
    ship.toml's I_x and the BEM's A44, against the hull model's omega_0 (its sections' stiffness) and against the
    period of the model's own free roll decay from 1 deg in calm water (zero crossings; the damping shifts it by
    sqrt(1 - zeta^2), under 0.1 % at these zeta)."""
    from prctl.hull.hydrostatics import Pose
    from prctl.hull.ship import HullShip
    from prctl.model.third_order import Condition
    from prctl.simulation.simulator import simulate_batch

    hs = HullShip(SHIP)
    eq, lo = hs.equilibrium, hs.loading
    C44 = lo.mass * hs.g * hs.hydrostatics.gm(Pose(eq.zG, 0.0, eq.theta))
    b = hs.bem()
    w = 0.3
    for _ in range(60):
        w = float(np.sqrt(C44 / (lo.I_x + np.interp(w, b["omega"], b["A"][:, 1, 1]))))
    assert hull_model.roll_natural_frequency() == pytest.approx(w, rel=0.01)
    cond = Condition(omega=0.5, U=5.4806, A_w=0.0, z0=0.0, phi0=np.radians(1.0), label="decay")
    r = simulate_batch(hull_model, [cond], t_final=300.0, h=1.0, method="rk4", compiled=False)[0]
    phi = r.states[:, r.labels.index("phi")]
    up = np.flatnonzero((phi[:-1] < 0) & (phi[1:] >= 0))
    tc = r.time[up] - phi[up] * (r.time[up + 1] - r.time[up]) / (phi[up + 1] - phi[up])
    w_decay = 2 * np.pi / np.mean(np.diff(tc))
    assert w_decay == pytest.approx(w, rel=0.02)


def test_short_run_writes_the_interface(tmp_path, hull_model):
    """Two tests (1172 resonant in the tank, 1173 not) for 60 s, uncompiled: tank.csv opens with its header, one row
    per test; tank_summary.json has the interface's keys, fitted_to_tank false, and its counts are those of the
    rows."""
    from prctl.analysis.tank_judge import judge_hull_model, write_tank_judge

    res = judge_hull_model(SHIP, exps=[1172, 1173], t_final=60.0, h=1.0, references=("paper",), compiled=False,
                           model=hull_model)
    write_tank_judge(res, tmp_path)
    with open(tmp_path / "tank.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["exp"]) for r in rows] == [1173, 1172]  # Table 8's order
    assert {"max_roll_tank_deg", "hull_max_roll_deg", "paper_max_roll_deg", "hull_settled_roll_deg"} <= set(rows[0])
    s = json.loads((tmp_path / "tank_summary.json").read_text())
    for k in ("mean_abs_error_pct", "true_positives", "false_positives", "true_negatives", "false_negatives"):
        assert k in s and k in s["models"]["paper"]
    assert s["fitted_to_tank"] is False and s["models"]["hull"]["fitted_to_tank"] is False
    tank = [r["resonant_tank"] == "true" for r in rows]
    hull = [r["hull_resonant"] == "true" for r in rows]
    assert s["true_positives"] == sum(a and b for a, b in zip(hull, tank, strict=True))
    assert s["true_negatives"] == sum(not a and not b for a, b in zip(hull, tank, strict=True))
    assert s["resonant_tests"] == 1
    json.loads((tmp_path / "tank.json").read_text())


@pytest.mark.parametrize("argv, says", [
    (["--ship", "container-2007", "--model", "hull"], "defined by its hull"),
    (["--ship", "s175", "--model", "hull"], "is another ship"),
    (["--ship", SHIP], "tank experiments"),
    (["--ship", "container-2007", "--exp", "1172"], "--model hull only"),
    (["--ship", SHIP, "--model", "hull", "--exp", "999"], "unknown tank test"),
    (["--ship", SHIP, "--model", "hull", "--against", "decay"], "invalid choice"),
])
def test_refused_in_one_line(run_cli, tmp_path, argv, says):
    out = tmp_path / "out"
    rc, err = run_cli(["validate", *argv, "--out", str(out)])
    assert rc == 2 and err.startswith("prctl: error:") and says in err and err.count("\n") == 1, err
    assert not out.exists()


@pytest.mark.parametrize("old, new, says", [
    ("B44q = [3.7433e8, ", "B44q = [", "B44q is a list: it needs roll_damping_U_m_s of the same length"),
    ("roll_damping_U_m_s = [4.6555, 4.9305,", "roll_damping_U_m_s = [4.9305, 4.6555,", "strictly increasing"),
    ("B44_viscous = [3.0467e8,", "B44_viscous = [-3.0467e8,", "is negative"),
])
def test_damping_by_speed_checked(tmp_path, old, new, says):
    """Values by speed: lists of the speeds' length, speeds increasing, none negative (the ship.toml's keys)."""
    import shutil

    from prctl.errors import DataError
    from prctl.model.ships import load_ship

    src = load_ship(SHIP).folder
    d = tmp_path / "ship"
    shutil.copytree(src, d)
    text = (d / "ship.toml").read_text()
    assert old in text
    (d / "ship.toml").write_text(text.replace(old, new))
    with pytest.raises(DataError, match=says):
        load_ship(d)
