"""The sweep engine: executors agree, failures are recorded, a killed sweep resumes, dask LocalCluster."""

import csv
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from prctl.errors import PrctlError
from prctl.sweep import SweepSpec, run_sweep

SPEC = SweepSpec("floquet", grid={"omega": [0.45, 0.47], "U": [5.0, 6.5], "A_w": [1.5, 3.0]})
KEY = ("max_abs_multiplier", "exponent", "kind")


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


def test_failing_point_is_recorded(tmp_path):
    spec = SweepSpec("simulate", points=({"exp": 1172}, {"omega": 0.30, "U": 5.0, "A_w": 1.0}, {"exp": 9}),
                     fixed={"t_final": 200})
    rows = run_sweep(spec, tmp_path, scheduler="serial")
    assert [r["status"] for r in rows] == ["ok", "error", "error"]
    assert "outside the tabulated range" in rows[1]["error"] and "unknown experiment" in rows[2]["error"]
    assert rows[0]["max_roll_deg"] > 0


def test_resume_after_kill(serial, tmp_path):
    """A sweep process killed with SIGKILL mid-run keeps its finished points; the rerun computes only the rest."""
    spec = SweepSpec("floquet", grid=SPEC.grid)
    arg = json.dumps({"evaluation": spec.evaluation, "grid": spec.grid})
    env = {**os.environ, "PRCTL_NO_JIT": "1"}  # interpreted: slow enough to be killed mid-run
    proc = subprocess.Popen([sys.executable, "-m", "prctl.sweep", arg, str(tmp_path), "serial"], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    path = tmp_path / "points.csv"
    t0 = time.time()
    n = 0
    while time.time() - t0 < 120:
        if path.exists():
            with path.open() as fh:
                n = max(0, len(fh.read().strip().splitlines()) - 1)
            if n >= 2:
                break
        if proc.poll() is not None:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert 2 <= n < 8, n
    with path.open() as fh:
        kept = len(list(csv.DictReader(fh)))
    seen = []
    rows = run_sweep(spec, tmp_path, scheduler="serial", progress=lambda k, t: seen.append(k))
    assert seen == list(range(kept + 1, 9))  # only the missing points were computed
    assert len(rows) == 8
    # finished points come back from the CSV (as text); compare numerically
    for a, b in zip(rows, serial, strict=True):
        assert float(a["max_abs_multiplier"]) == pytest.approx(b["max_abs_multiplier"], rel=1e-12)


def test_other_sweep_in_folder_is_refused(tmp_path):
    run_sweep(SweepSpec("floquet", points=({"exp": 1172},)), tmp_path, scheduler="serial")
    with pytest.raises(PrctlError, match="another sweep"):
        run_sweep(SweepSpec("floquet", points=({"exp": 1173},)), tmp_path, scheduler="serial")
    with pytest.raises(PrctlError, match="unknown sweep parameters"):
        SweepSpec("floquet", points=({"speed": 3},)).expand()


def test_dask_local_cluster(serial, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        rows = run_sweep(SPEC, tmp_path, scheduler=cl.scheduler_address)
    assert _vals(rows) == _vals(serial)


def test_sweep_file_errors(tmp_path, capsys):
    from prctl.cli import main

    good = tmp_path / "ok.toml"
    good.write_text('evaluation = "floquet"\npoints = [{exp = 1172}]\n')
    assert SweepSpec.from_toml(good) == SweepSpec("floquet", points=({"exp": 1172},))
    for text, needle in (("evaluation = 'floquet'\ncolour = 1\n", "unknown keys: colour"), ("[grid\n", "malformed")):
        bad = tmp_path / "bad.toml"
        bad.write_text(text)
        rc = main(["sweep", str(bad), "--out", str(tmp_path / "o")])
        err = capsys.readouterr().err
        assert rc == 2 and needle in err and len(err.strip().splitlines()) == 1
