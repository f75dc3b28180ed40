"""A ship.toml chooses how its hull model evaluates the wetted-hull forces ([hull_model] wetted = "tables"): every
command that builds the ship's hull model (workers included: they load the ship by name) then uses the sectional
tables, and says so in the model's notes; a value that is not a method, or a table grid without the tables, is one
error before any work.

Independent truth: the tables' model built from the ship.toml equals the one built by the keyword
(``hull_model_data(hull, wetted="tables")``) to the last bit of its right-hand side at a pose, and both differ from
the exact clipping by the tables' interpolation only (GZ at 30° within 0.07 %, measured in
tests/test_sectional_tables.py)."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from prctl.errors import DataError
from prctl.hull.ship import HullShip, load_model
from prctl.hull.timedomain import hull_model
from prctl.model.ships import load_ship
from prctl.model.third_order import Condition


def _ship(tmp_path, extra: str):
    d = tmp_path / "s175t"
    shutil.copytree(load_ship("s175").folder, d)
    (d / "ship.toml").write_text((d / "ship.toml").read_text() + extra)
    return d


def test_the_ship_toml_chooses_the_tables(tmp_path):
    d = _ship(tmp_path, '\n[hull_model]\nwetted = "tables"\n')
    m = load_model(d, family="hull")
    ref = hull_model(HullShip(load_ship(d)), wetted="tables")
    exact = hull_model(HullShip(load_ship(d)), wetted="exact")
    assert m.wetted == "tables" and ref.wetted == "tables" and exact.wetted == "exact"
    assert any("table" in n for n in m.notes)
    x = np.zeros(m.n_states)
    x[1] = np.radians(30.0)
    p = m.parameters_many([Condition(omega=0.6, U=3.0, A_w=1.0)])[0][0]  # a head wave, 30° of heel
    f_m, f_ref, f_ex = (np.array(k.f(x, 0.0, p)).ravel() for k in (m, ref, exact))
    assert np.array_equal(f_m, f_ref)
    assert not np.array_equal(f_m, f_ex) and f_m[4] == pytest.approx(f_ex[4], rel=2e-3)  # roll acceleration


@pytest.mark.parametrize("extra, words", [('\n[hull_model]\nwetted = "fast"\n', "wetted"),
                                          ("\n[hull_model]\ntables_deta_m = 0.25\n", "need wetted")])
def test_bad_settings_are_one_error(tmp_path, extra, words):
    d = _ship(tmp_path, extra)
    with pytest.raises(DataError, match=words):
        load_model(d, family="hull")
