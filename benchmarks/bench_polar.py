"""Benchmark: a polar map cell of the hull model, head seas against oblique seas, and the map's cost.

Run:  .venv/bin/python benchmarks/bench_polar.py [--ship s175] [--realisations 4] [--hours 0.05] [--components 40]
                                                 [--wetted exact|tables|both] [--dask]

In one process, compiled (the first call of each function is its compile and is timed separately):

* the same R realisations x T of a JONSWAP sea (Hs 7 m, Tp 10.6 s) at 6 m/s in head seas (the along-the-hull
  function) and at 120 deg (the oblique function: tilted cuts, lateral gradients, roll excitation), and the
  3rd-order model on the same seas in head seas (its sea statistics) as the baseline: wall times and ratios;
* with ``--wetted tables`` (or ``both``) the hull model's sectional tables instead of (or beside) the exact clipping;
* the time of the issue's map (7 speeds x 13 headings x 20 realisations x 1 h) extrapolated from the measured
  cost per simulated second of each function (13 headings: 2 along the hull, 11 oblique), on one core and on two
  (ideal split, stated as such);
* with --dask: a 2-cell map serially and on a 2-worker dask LocalCluster (interpreted, so no compile in the
  workers), which must give identical rows.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from prctl.hull.ship import load_model
from prctl.seas import spectra as seas
from prctl.simulation.hull_sea import hull_sea_max_roll
from prctl.simulation.sea_runs import SeaRun, sea_statistics


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ship", default="s175")
    ap.add_argument("--realisations", type=int, default=4)
    ap.add_argument("--hours", type=float, default=0.05)
    ap.add_argument("--components", type=int, default=40)
    ap.add_argument("--h", type=float, default=0.5)
    ap.add_argument("--dask", action="store_true")
    ap.add_argument("--wetted", choices=["exact", "tables", "both"], default="exact")
    a = ap.parse_args()
    from prctl.hull.ship import HullShip
    from prctl.hull.timedomain import hull_model

    kinds = ("exact", "tables") if a.wetted == "both" else (a.wetted,)
    models = {k: hull_model(HullShip(a.ship), wetted=k) for k in kinds}
    hm = models[kinds[0]]
    third = load_model(a.ship)
    J = seas.Jonswap(7.0, 10.6)
    T = a.hours * 3600
    R = a.realisations
    sim_s = R * T
    out = {}
    for kind, model in models.items():
        for name, chi in (("head", np.pi), ("oblique 120 deg", np.radians(120.0))):
            runs = [SeaRun(sea=J.realise(a.components, seed=1 + r), U=6.0, chi=chi) for r in range(R)]
            t0 = time.perf_counter()
            hull_sea_max_roll(model, runs, duration=T, h=a.h)
            first = time.perf_counter() - t0
            t0 = time.perf_counter()
            hull_sea_max_roll(model, runs, duration=T, h=a.h)
            out[f"{name} ({kind})"] = (first, time.perf_counter() - t0)
    runs = [SeaRun(sea=J.realise(a.components, seed=1 + r), U=6.0) for r in range(R)]
    t0 = time.perf_counter()
    sea_statistics(third, runs, duration=T, h=a.h, extrapolate=True)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    sea_statistics(third, runs, duration=T, h=a.h, extrapolate=True)
    out["3rd-order head"] = (first, time.perf_counter() - t0)
    base = out["3rd-order head"][1]
    print(f"{a.ship}: {R} realisations x {T:g} s, {a.components} components, RK4 h = {a.h} s")
    for k, (f, t) in out.items():
        print(f"  {k:16s}: first call {f:7.1f} s (with compile), then {t:7.2f} s = {sim_s / t:8.0f} simulated s per "
              f"s; {t / base:6.1f}x the 3rd-order model")
    for kind in models:
        per_head, per_obl = out[f"head ({kind})"][1] / sim_s, out[f"oblique 120 deg ({kind})"][1] / sim_s
        issue = 7 * 20 * 3600 * (2 * per_head + 11 * per_obl)
        print(f"  the issue's map (7 x 13 x 20 x 1 h), {kind}: {issue / 60:.0f} min on one core, {issue / 120:.0f} min "
              "on two (ideal split); target 10 min")
    if a.dask:
        import os

        from distributed import LocalCluster

        from prctl.analysis.polar import PolarSpec, polar_map

        os.environ["PRCTL_NO_JIT"] = "1"
        spec = PolarSpec(ship=a.ship, Hs=7.0, Tp=10.6, speeds_m_s=(3.0, 6.0), headings_deg=(180.0,), hours=0.01,
                         realisations=2, n_components=4)
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            serial = polar_map(hm, spec, f"{d}/s", compiled=False)
            ts = time.perf_counter() - t0
            with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
                t0 = time.perf_counter()
                par = polar_map(hm, spec, f"{d}/p", scheduler=cl.scheduler_address, compiled=False)
                tp = time.perf_counter() - t0
        same = [r["p_exceed"] for r in serial.rows] == [r["p_exceed"] for r in par.rows] and \
            [r["max_max_roll_deg"] for r in serial.rows] == [r["max_max_roll_deg"] for r in par.rows]
        print(f"  dask: serial {ts:.1f} s, 2-worker LocalCluster {tp:.1f} s (with the workers' model builds); "
              f"identical rows: {same}")


if __name__ == "__main__":
    main()
