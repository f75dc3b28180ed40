"""Benchmark: sweep throughput with 1 and 2 local worker processes and through a dask LocalCluster.

Run:  .venv/bin/python benchmarks/bench_sweep.py [--points 24]

The same sweep is run three ways in the same process: closed loops (LQR tank and U-tank controllers,
600 s each) over the experiments, one point per task, so that each task is real work (≈ 0.1-0.5 s) and
not dominated by the per-worker start-up (model build, JIT); points per second side by side, the dask
cluster's start-up reported separately.
"""

from __future__ import annotations

import argparse
import tempfile
import time

from prctl.app.sweep import SweepSpec, run_sweep


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-final", type=float, default=600.0)
    a = ap.parse_args(argv)
    exps = [1172, 1173, 1174, 1175, 1176, 1177, 1178, 1179, 1180, 1181, 1182, 1183, 1184, 1185, 1186, 1187]
    spec = SweepSpec(evaluation="closed_loop", grid={"exp": exps, "actuator": ["tank", "utank"]},
                     fixed={"controller": "lqr", "t_final": a.t_final})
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
    print(f"closed-loop sweep of {npts} points (LQR tank/U-tank, {a.t_final:g} s each, one task per point)")
    base = res[0][1]
    for label, dt, t_up in res:
        extra = f" (+ {t_up:.1f} s cluster start)" if t_up else ""
        print(f"  {label:30s}: {dt:7.2f} s  {npts / dt:7.2f} points/s  speed-up {base / dt:4.2f}x{extra}")


if __name__ == "__main__":
    main()
