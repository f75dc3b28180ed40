"""Benchmark: sweep throughput with 1 and 2 local worker processes and through a dask LocalCluster.

Run:  .venv/bin/python benchmarks/bench_sweep.py [--points 24]

The same Floquet sweep (a grid over ω, U, A_w, one point per task, each worker builds its model and
compiles once) is run three ways in the same process; the table gives points per second, with and
without the one-off worker start-up, which is reported separately.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from prctl.sweep import SweepSpec, run_sweep


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=48)
    a = ap.parse_args(argv)
    n = a.points
    om = np.linspace(0.4425, 0.4893, max(2, n // 8)).round(5).tolist()
    spec = SweepSpec("floquet", grid={"omega": om, "U": [5.0, 6.0], "A_w": [1.0, 2.0, 3.0, 3.5]})
    npts = len(spec.expand())
    res = []
    for label, kw in (("1 local worker", dict(workers=1)), ("2 local workers", dict(workers=2)),
                      ("dask LocalCluster, 2 workers", "dask")):
        with tempfile.TemporaryDirectory() as d:
            if kw == "dask":
                from dask.distributed import LocalCluster

                t = time.perf_counter()
                with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
                    t_up = time.perf_counter() - t
                    t = time.perf_counter()
                    run_sweep(spec, d, scheduler=cl.scheduler_address)
                    dt = time.perf_counter() - t
            else:
                t = time.perf_counter()
                run_sweep(spec, d, **kw)
                dt, t_up = time.perf_counter() - t, 0.0
        res.append((label, dt, t_up))
    print(f"Floquet sweep of {npts} points (one task per point)")
    base = res[0][1]
    for label, dt, t_up in res:
        extra = f" (+ {t_up:.1f} s cluster start)" if t_up else ""
        print(f"  {label:30s}: {dt:7.2f} s  {npts / dt:7.2f} points/s  speed-up {base / dt:4.2f}x{extra}")


if __name__ == "__main__":
    main()
