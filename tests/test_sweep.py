"""The sweep engine: executors agree, failures are recorded, a killed sweep resumes, dask LocalCluster."""

import csv
import json
import signal
import subprocess
import sys

import numpy as np
import pytest

from prctl.app.sweep import SweepSpec, run_sweep
from prctl.errors import PrctlError

SPEC = SweepSpec(evaluation="floquet", grid={"omega": [0.45, 0.47], "U": [5.0, 6.5], "A_w": [1.5, 3.0]})
KEY = ("max_abs_multiplier", "exponent_1_s", "kind")


def _vals(rows):
    return [tuple(r[k] for k in KEY) for r in rows]


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    return run_sweep(SPEC, tmp_path_factory.mktemp("serial"), scheduler="serial")


def test_local_processes_equal_serial(serial, tmp_path):
    rows = run_sweep(SPEC, tmp_path, workers=2)
    assert _vals(rows) == _vals(serial) and len(rows) == 8
    with (tmp_path / "points.csv").open() as fh:
        assert len(list(csv.DictReader(fh))) == 8


def test_bad_points_are_refused_before_any_work(tmp_path):
    for pts, needle in ((({"exp": 1172}, {"omega": 0.30, "U": 5.0, "A_w": 1.0}), "outside the tabulated range"),
                        (({"exp": 1172}, {"exp": 9}), "unknown experiment"),
                        (({"exp": 1172, "t_final": 100.5},), "whole number")):
        with pytest.raises(PrctlError, match=needle):
            run_sweep(SweepSpec(evaluation="simulate", points=pts), tmp_path / "x", scheduler="serial")
        assert not (tmp_path / "x" / "points.csv").exists()


def test_failing_point_is_recorded(tmp_path, monkeypatch):
    """A point that fails at run time is recorded with its error; the others finish; the row keeps its condition."""
    import prctl.app.sweep as sw

    real = sw.simulate

    def flaky(model, cond, **kw):
        if cond.label == "1173":
            raise RuntimeError("injected failure")
        return real(model, cond, **kw)

    monkeypatch.setattr(sw, "simulate", flaky)
    spec = SweepSpec(evaluation="simulate", points=({"exp": 1172}, {"exp": 1173}), fixed={"t_final": 200})
    rows = run_sweep(spec, tmp_path, scheduler="serial")
    assert [r["status"] for r in rows] == ["ok", "error"]
    assert "injected failure" in rows[1]["error"] and rows[0]["max_roll_deg"] > 0
    with (tmp_path / "points.csv").open() as fh:
        got = list(csv.DictReader(fh))
    assert float(got[1]["omega_rad_s"]) == pytest.approx(0.4425) and got[0]["extrapolated"] == "false"
    assert got[0]["exp"] == "1172" and float(got[0]["U_m_s"]) > 0


_KILL_DRIVER = """
import sys, json, threading
import prctl.app.sweep as sw
real, n_ok = sw.evaluate_point, [0]
def evaluate_point(*a, **k):
    if n_ok[0] == {stop}:          # the third point never finishes: tell the test, then block until killed
        print("blocked", flush=True)
        threading.Event().wait()
    n_ok[0] += 1
    return real(*a, **k)
sw.evaluate_point = evaluate_point
sw.run_sweep(sw.SweepSpec(**json.loads(sys.argv[1])), sys.argv[2], scheduler="serial")
"""


def test_resume_after_kill(serial, tmp_path):
    """A sweep process killed with SIGKILL mid-run keeps its finished points; the rerun computes only the rest.

    Deterministic: the subprocess's third evaluation blocks and says so on stdout; the test waits for that
    line (no clock), then kills the process while it is inside that point.
    """
    spec = SweepSpec(evaluation="floquet", grid=SPEC.grid)
    arg = json.dumps({"evaluation": spec.evaluation, "grid": spec.grid})
    proc = subprocess.Popen([sys.executable, "-c", _KILL_DRIVER.format(stop=2), arg, str(tmp_path)],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        assert proc.stdout.readline().strip() == "blocked"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    path = tmp_path / "points.csv"
    with path.open() as fh:
        kept = len(list(csv.DictReader(fh)))
    assert kept == 2
    seen = []
    rows = run_sweep(spec, tmp_path, scheduler="serial", progress=lambda k, t: seen.append(k))
    assert seen == list(range(kept + 1, 9))  # only the missing points were computed
    assert len(rows) == 8
    # finished points come back from the CSV (as text); compare numerically
    for a, b in zip(rows, serial, strict=True):
        assert float(a["max_abs_multiplier"]) == pytest.approx(b["max_abs_multiplier"], rel=1e-12)


def test_other_sweep_in_folder_is_refused(tmp_path):
    run_sweep(SweepSpec(evaluation="floquet", points=({"exp": 1172},)), tmp_path, scheduler="serial")
    with pytest.raises(PrctlError, match="another study"):
        run_sweep(SweepSpec(evaluation="floquet", points=({"exp": 1173},)), tmp_path, scheduler="serial")
    with pytest.raises(PrctlError, match="unknown sweep parameters"):
        SweepSpec(evaluation="floquet", points=({"speed": 3},)).expand()


def test_dask_local_cluster(serial, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        rows = run_sweep(SPEC, tmp_path, scheduler=cl.scheduler_address)
    assert _vals(rows) == _vals(serial)


def test_sweep_file_errors(tmp_path, capsys):
    from prctl.app.cli import main

    good = tmp_path / "ok.toml"
    good.write_text('evaluation = "floquet"\npoints = [{exp = 1172}]\n')
    assert SweepSpec.from_toml(good) == SweepSpec(evaluation="floquet", points=({"exp": 1172},))
    for text, needle in (("evaluation = 'floquet'\ncolour = 1\n", "unknown key colour"), ("[grid\n", "malformed")):
        bad = tmp_path / "bad.toml"
        bad.write_text(text)
        rc = main(["sweep", str(bad), "--out", str(tmp_path / "o")])
        err = capsys.readouterr().err
        assert rc == 2 and needle in err and len(err.strip().splitlines()) == 1


def test_closed_loop_rows_are_the_conditions_that_ran(tmp_path):
    """Each closed-loop row is its own condition: an (omega, U, A_w) point runs that wave (experiment 1173's
    Floquet-stable one, so its roll stays small) and an experiment point with phi0_deg runs from that roll; before,
    all three ran experiment 1172 and printed the same maximum."""
    pts = ({"exp": 1172}, {"omega": 0.4425, "U": 5.4806, "A_w": 2.5, "phi0_deg": 0.2}, {"exp": 1172, "phi0_deg": 3.0})
    spec = SweepSpec(evaluation="closed_loop", points=pts, fixed={"actuator": "tank", "controller": "none",
                                                                  "t_final": 400.0})
    rows = sorted(run_sweep(spec, tmp_path, scheduler="serial"), key=lambda r: int(r["point"]))
    assert [r["status"] for r in rows] == ["ok"] * 3
    assert float(rows[1]["omega_rad_s"]) == pytest.approx(0.4425) and rows[1]["exp"] == ""
    assert float(rows[2]["phi0_deg"]) == pytest.approx(3.0)
    assert float(rows[0]["phi0_deg"]) == pytest.approx(0.2, abs=1e-4)
    m = [float(r["max_roll_deg"]) for r in rows]
    assert m[1] < 1.0 < m[0]  # the stable wave decays from 0.2 deg, 1172 grows
    assert m[2] > m[0]  # a 3-degree start is ahead of a 0.2-degree one after 400 s
    assert all(r["ship"] == "container-2007" for r in rows)


def test_one_condition_resolver():
    from prctl.errors import ConditionError
    from prctl.model.conditions import DEFAULT_PHI0, resolve_condition
    from prctl.model.third_order import ShipModel

    m = ShipModel()
    c = resolve_condition(m, exp=1172, phi0=np.radians(3.0), z0=0.1)
    assert (c.omega, c.U, c.A_w, c.z0) == (0.464, 5.4806, 2.5, 0.1) and c.phi0 == pytest.approx(np.radians(3.0))
    c = resolve_condition(m, omega=0.45, U=5.5, A_w=2.0)
    assert c.z0 == 0.0 and c.phi0 == DEFAULT_PHI0
    with pytest.raises(ConditionError, match="not both"):
        resolve_condition(m, exp=1172, omega=0.45)
    with pytest.raises(ConditionError, match="missing A_w"):
        resolve_condition(m, omega=0.45, U=5.5)
    with pytest.raises(ConditionError, match="off head seas"):
        resolve_condition(m, omega=0.45, U=5.5, A_w=2.0, chi=np.radians(120.0))
    with pytest.raises(ConditionError, match="breaks"):
        resolve_condition(m, omega=1.5, U=5.5, A_w=3.0, extrapolate=True)
    with pytest.raises(ConditionError, match="outside the tabulated range"):
        resolve_condition(m, omega=0.6, U=5.5, A_w=2.0)
