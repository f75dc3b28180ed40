"""Tests of the small modules that had none: the CSV conventions, the progress lines, the Floquet grid of the
guidance (against single Floquet calls)."""

import csv
import io

import numpy as np
import pytest

from prctl._runtime.formats import csv_cell, write_csv
from prctl.app.progress import Progress
from prctl.errors import PrctlError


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
    from prctl.model.third_order import Condition
    from prctl.stability.growth_grid import floquet_grid
    from prctl.stability.ship_floquet import ship_floquet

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

    from prctl._runtime.threads import ENV, batch_threads, worker_initializer
    from prctl.errors import PrctlError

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


def test_csv_table_appends_with_per_column_formats(tmp_path):
    """CsvTable (the engine's writer) keeps the header of an existing file and formats columns as told."""
    from prctl._runtime.formats import CsvTable

    p = tmp_path / "a.csv"
    with CsvTable(p, ["t_s", "x_m"], float_fmt={"t_s": ".3g"}) as t:
        t.write({"t_s": 1.23456, "x_m": 0.5})
    with CsvTable(p, ["t_s", "x_m"], float_fmt=".2f", append=True, sync=True) as t:
        t.write({"t_s": 2.0, "x_m": 1 / 3, "ignored": 1})
    assert p.read_text().splitlines() == ["t_s,x_m", "1.23,0.5", "2.00,0.33"]


def test_schema_refuses_unknown_keys_and_wrong_types():
    from prctl._runtime.schema import Key, check_table, exactly_one
    from prctl.errors import PrctlError

    schema = {"n": Key(kind="integer", minimum=4), "x_m": Key(kind="number", positive=True, required=True),
              "mode": Key(kind="string", choices=("a", "b"))}
    assert check_table({"x_m": 1.5, "n": 4, "mode": "a"}, schema, "f.toml: [t]")["n"] == 4
    for doc, msg in (({"x_m": 1.0, "colour": 1}, "unknown key colour"), ({}, "x_m is missing"),
                     ({"x_m": True}, "finite number"), ({"x_m": float("nan")}, "finite number"),
                     ({"x_m": -1.0}, "positive"), ({"x_m": 1.0, "n": 3}, ">= 4"), ({"x_m": 1.0, "n": 4.0}, "integer"),
                     ({"x_m": 1.0, "mode": "c"}, "one of 'a', 'b'")):
        with pytest.raises(PrctlError, match=msg):
            check_table(doc, schema, "f.toml: [t]")
    assert check_table({"x_m": 1.0, "note": "kept"}, schema, "w", open_table=True)["note"] == "kept"
    with pytest.raises(PrctlError, match="exactly one of a or b"):
        exactly_one({"a": 1, "b": 2}, ("a", "b"), "w")


def test_engine_workspace_is_per_run_and_rows_resume(tmp_path):
    """A serial run builds in a fresh workspace (nothing kept in the calling process between runs); a point
    may return several rows; a re-run skips the finished points; a failing point is a row with its error."""
    from prctl.study_runner import Workspace, run_tasks

    built = []

    def fn(p, ws):
        obj = ws.get("thing", lambda: built.append(1) or object())
        if p["point"] == 2:
            raise ValueError("bad point")
        return [{"v": p["point"], "id": id(obj)}, {"v": -p["point"], "id": id(obj)}]

    pts = [{"point": i} for i in range(3)]
    rows = run_tasks(fn, pts, tmp_path, "r.csv", ["v", "id"], meta={"k": 1}, scheduler="serial")
    assert [r["v"] for r in rows if r["status"] == "ok"] == [0, 0, 1, -1] and len(built) == 1
    assert [r["error"] for r in rows if r["status"] == "error"] == ["ValueError: bad point"]
    again = run_tasks(fn, pts, tmp_path, "r.csv", ["v", "id"], meta={"k": 1}, scheduler="serial")
    assert len(built) == 1 and len(again) == len(rows)  # nothing recomputed, from the file
    run_tasks(fn, pts[:1], tmp_path / "b", "r.csv", ["v", "id"], meta={"k": 1}, scheduler="serial")
    assert len(built) == 2  # a new run, a new workspace
    with pytest.raises(ValueError, match="bad point"):  # a chart's rows: a failure stops it, nothing recorded
        run_tasks(fn, pts, tmp_path / "c", "r.csv", ["v", "id"], meta={"k": 1}, scheduler="serial",
                  record_errors=False)
    assert [r["v"] for r in csv.DictReader((tmp_path / "c" / "r.csv").open())] == ["0", "0", "1", "-1"]
    ws = Workspace()
    assert ws.model() is ws.model(None) is ws.model("container-2007")
    with pytest.raises(PrctlError, match="no ship loader"):
        ws.model("s175")
