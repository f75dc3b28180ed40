"""Tests of the small modules that had none: the CSV conventions, the progress lines, the Floquet grid of the
guidance (against single Floquet calls)."""

import csv
import io

import numpy as np
import pytest

from prctl.app.progress import Progress
from prctl.formats import csv_cell, write_csv


def test_csv_conventions(tmp_path):
    assert csv_cell(None) == "" and csv_cell(True) == "true" and csv_cell(np.bool_(False)) == "false"
    assert csv_cell(0.1234567891, ".4g") == "0.1235" and csv_cell(3) == 3 and csv_cell("a") == "a"
    p = write_csv(tmp_path / "t.csv", [{"a_m": 1.0 / 3, "ok": True, "x": None}], ["a_m", "ok", "x", "missing"])
    rows = list(csv.DictReader(p.open()))
    assert rows == [{"a_m": "0.33333333", "ok": "true", "x": "", "missing": ""}]
    p = write_csv(tmp_path / "e.csv", [], ["only_header"])
    assert p.read_text().strip() == "only_header"


def test_progress_lines_in_a_log():
    s = io.StringIO()
    pr = Progress("stage", stream=s, unit="points")
    for k in range(0, 101):
        pr(k, 100)
    lines = s.getvalue().splitlines()
    assert 10 <= len(lines) <= 12 and all(ln.startswith("[stage] ") for ln in lines)
    assert lines[-1].startswith("[stage] 100/100 points")


def test_floquet_grid_equals_single_calls(model):
    """The guidance's batched grid against ship_floquet at the same conditions (the same numbers), and its
    extrapolation flags against the table's speed range."""
    from prctl.growth import floquet_grid
    from prctl.model import Condition
    from prctl.ship_floquet import ship_floquet

    U = np.array([4.0, 5.4806, 7.0])
    g = floquet_grid(model, U_eff=U, omega=np.array([0.464]), A_w=np.array([0.0, 2.5]), n_steps=48)
    assert g.log_mu.shape == (3, 1, 2)
    assert list(g.extrapolated) == [True, False, False]
    for i, u in enumerate(U):
        f = ship_floquet(model, Condition(omega=0.464, U=float(u), A_w=2.5), n_steps=48, extrapolate=True)
        assert g.log_mu[i, 0, 1] == pytest.approx(np.log(f.verdict.max_abs), abs=1e-9)
    assert np.all(g.log_mu[:, 0, 0] < 0)  # calm water: damped


def test_subpackages_export_their_public_api():
    """prctl.analysis and prctl.mpc list every module's public names in __all__ and resolve each (lazily)."""
    import prctl.analysis as analysis
    import prctl.mpc as mpc

    for pkg in (analysis, mpc):
        assert len(pkg.__all__) > 20 and pkg.__doc__
        for name in pkg.__all__:
            assert getattr(pkg, name) is not None
            assert name in pkg.__doc__
    with pytest.raises(AttributeError):
        analysis.no_such_name  # noqa: B018


def test_one_thread_policy(monkeypatch):
    """PRCTL_THREADS sets the threads of every batched map; unset, min(2, cores); bad values are a clear error;
    a pool worker runs with one thread (no oversubscription)."""
    import os

    from prctl.errors import PrctlError
    from prctl.threads import ENV, batch_threads, worker_initializer

    monkeypatch.delenv(ENV, raising=False)
    assert batch_threads() == max(1, min(2, os.cpu_count() or 1))
    monkeypatch.setenv(ENV, "3")
    assert batch_threads() == 3
    for bad in ("0", "two"):
        monkeypatch.setenv(ENV, bad)
        with pytest.raises(PrctlError, match=ENV):
            batch_threads()
    monkeypatch.setenv(ENV, "2")
    worker_initializer()
    assert batch_threads() == 1
