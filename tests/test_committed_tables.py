"""Committed fits beside a ship's BEM table ([bem] radiation_table): current, read without fitting, exact.

Independent truth: the JSON text form returns every array of a fit bit for bit (a fresh fit of the S175's table);
the committed fit, evaluated from its state-space matrices alone, reproduces its BEM table's A(ω) and B(ω) within
the 5 % of the fit's error definition (max over the used frequencies, relative to the entry's largest value) on
every entry the fit reports within tolerance.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from prctl.hull.ship import HullShip
from prctl.model.ships import load_ship, ship_names


def _same(a, b) -> bool:
    if dataclasses.is_dataclass(a):
        return type(a) is type(b) and all(_same(getattr(a, f.name), getattr(b, f.name))
                                          for f in dataclasses.fields(a))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
    if isinstance(a, tuple | list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return a == b or (a != a and b != b)


def test_text_form_is_exact():
    from prctl.model.radiation import fit_radiation, radiation_from_json, radiation_to_json

    b = HullShip("s175").bem()
    fit = fit_radiation(b["omega"], np.transpose(b["A"], (0, 2, 1)), np.transpose(b["B"], (0, 2, 1)))
    back, attrs = radiation_from_json(radiation_to_json(fit, key="k", ship="s175"))
    assert _same(fit, back) and attrs == {"key": "k", "ship": "s175"}


def test_committed_radiation_fits_are_current_and_reproduce_their_bem(monkeypatch):
    import prctl.hull.timedomain as td
    from prctl.errors import DataError
    from prctl.model.radiation import radiation_from_json

    names = [n for n in ship_names() if load_ship(n).kind == "hull" and load_ship(n).bem.get("radiation_table")]
    assert {"container-2007-hull", "container-2007-fitted"} <= set(names)
    monkeypatch.setattr(td, "fit_radiation", lambda *a, **k: pytest.fail("fitted, not read"))
    for name in names:
        hs = HullShip(name)
        b = hs.bem()
        A, B = np.transpose(b["A"], (0, 2, 1)), np.transpose(b["B"], (0, 2, 1))
        path = hs.ship.folder / hs.ship.bem["radiation_table"]
        fit, attrs = radiation_from_json(path.read_text())
        assert attrs["key"] == td.radiation_key(b["omega"], A, B), f"{name}: regenerate {path.name}"
        assert td.cached_radiation_fit(name, b["omega"], A, B, committed=path) is not None  # read, not fitted
        w = b["omega"]
        Af, Bf = fit.added_mass(w), fit.damping(w)
        for e in fit.entries:
            if not e.within_tol:
                continue
            used = ~np.isin(w, e.excluded_omega)
            for fitted, data in ((Af, A), (Bf, B)):
                err = np.max(np.abs(fitted[used, e.i, e.j] - data[used, e.i, e.j])) / np.max(
                    np.abs(data[used, e.i, e.j]))
                assert err <= 0.05 + 1e-9, (name, e.label, err)
    with pytest.raises(DataError):
        radiation_from_json('{"fit": {"__type__": "nothing"}}')
