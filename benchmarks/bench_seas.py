"""Benchmark: ship-hours simulated per second in regular and irregular seas (h = 1 s, 2 cores).

Run:  .venv/bin/python benchmarks/bench_seas.py [--realisations 1000] [--hours 1]

In one process, each after a warm-up call (compile excluded, reported separately):

1. regular sea, batched statistics (:func:`prctl.simulation.sea_runs.sea_statistics`, 1 component), R realisations;
2. baseline for 1: the validation path (``simulate_batch``, all samples stored) on the same R conditions;
3. 30-component JONSWAP sea, batched statistics, R realisations;
4. baseline for 3: one time-series call per realisation (:func:`simulate_sea`) on a subset;
5. exceedance points through a dask LocalCluster with 1 and 2 single-threaded workers (scaling).

Goals of issue 9: ≥ 2000 ship-hours/s (regular) and ≥ 200 ship-hours/s (30 components).
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from prctl.model.third_order import Condition, ShipModel
from prctl.seas import spectra as seas
from prctl.simulation.sea_runs import SeaRun, sea_statistics, simulate_sea
from prctl.simulation.simulator import simulate_batch


def timed(fn):
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--realisations", type=int, default=1000)
    ap.add_argument("--hours", type=float, default=1.0)
    ap.add_argument("--baseline-subset", type=int, default=40)
    ap.add_argument("--no-dask", action="store_true")
    a = ap.parse_args(argv)
    m = ShipModel()
    R, T = a.realisations, a.hours * 3600
    table = m.coefficients.range
    rng = np.random.default_rng(0)
    A = rng.uniform(1.0, 3.0, R)
    W = rng.uniform(table.omega_min, table.omega_max, R)
    reg = [SeaRun(sea=seas.regular(A[i], W[i], table=table), U=5.4806) for i in range(R)]
    t_c, _ = timed(lambda: sea_statistics(m, reg, duration=T))
    t1, _ = timed(lambda: sea_statistics(m, reg, duration=T))
    conds = [Condition(omega=W[i], U=5.4806, A_w=A[i], phi0=np.radians(0.5)) for i in range(R)]
    simulate_batch(m, conds[:2], t_final=T)
    tb_c, _ = timed(lambda: simulate_batch(m, conds, t_final=T))
    tb, _ = timed(lambda: simulate_batch(m, conds, t_final=T))
    J = seas.Jonswap(8.0, 2 * np.pi / 0.464)
    irr = [SeaRun(sea=J.realise(30, seed=i, band="extrapolate", table=table), U=5.4806) for i in range(R)]
    t30_c, _ = timed(lambda: sea_statistics(m, irr, duration=T))
    t30, _ = timed(lambda: sea_statistics(m, irr, duration=T))
    nb = min(a.baseline_subset, R)
    simulate_sea(m, irr[0], t_final=T)
    t30b, _ = timed(lambda: [simulate_sea(m, r, t_final=T) for r in irr[:nb]])
    sh = R * a.hours
    print(f"{R} realisations x {a.hours:g} h at h = 1 s ({sh:g} ship-hours per batch), compile excluded")
    print(f"  regular, batched statistics     : {t1:7.3f} s  {sh / t1:8.0f} ship-h/s  (first call {t_c:.2f} s)")
    print(f"  regular, simulate_batch (stored): {tb:7.3f} s  {sh / tb:8.0f} ship-h/s  -> statistics {tb / t1:.2f}x")
    print(f"  30 components, batched stats    : {t30:7.3f} s  {sh / t30:8.0f} ship-h/s  (first call {t30_c:.2f} s)")
    r30b = nb * a.hours / t30b
    print(f"  30 components, one call each    : {t30b:7.3f} s for {nb}  {r30b:8.0f} ship-h/s  -> batched "
          f"{sh / t30 / r30b:.2f}x")
    if a.no_dask:
        return
    from dask.distributed import LocalCluster

    from prctl.app.exceedance import exceedance_points, run_exceedance

    pts = exceedance_points({"Hs": [7.0, 8.0, 9.0, 10.0], "Tp": [2 * np.pi / 0.464], "U": [5.4806]},
                            {"realisations": 250, "hours": 1.0, "band": "extrapolate", "components": 30})
    res = []
    for nw in (1, 2):
        with LocalCluster(n_workers=nw, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
                tempfile.TemporaryDirectory() as d:
            from pathlib import Path

            run_exceedance(pts[:1], Path(d) / "warm", scheduler=cl.scheduler_address)  # compile/load per worker
            dt, _ = timed(lambda: run_exceedance(pts, Path(d) / "run", scheduler=cl.scheduler_address))
        res.append((nw, dt))
    sh = len(pts) * 250
    for nw, dt in res:
        print(f"  dask LocalCluster {nw} worker(s), 1 thread each: {dt:6.2f} s  {sh / dt:6.0f} ship-h/s  "
              f"speed-up {res[0][1] / dt:4.2f}x")


if __name__ == "__main__":
    main()
