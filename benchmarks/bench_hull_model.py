"""Benchmark: the hull model (large roll) against the 3rd-order model of the same ship, same process, same h.

Run:  .venv/bin/python benchmarks/bench_hull_model.py [--ship s175] [--cases 22] [--repeat 2] [--h 0.5]
          [--wetted exact|tables|both] [--cpu]

Prints the best-of-N wall time (``--cpu``: CPU time of the calling thread, less disturbed by other work on the
machine; run with PRCTL_THREADS=1) of 22 runs x 1000 s (head waves, lambda = L_pp, tunings across the tongue, RK4
at h) for both families, compiled (the first call of each is the compile and is timed separately), their ratio,
the time to build the hull model's data from the hull (sections, equilibrium, Cummins fit, Ikeda; with
``--wetted tables`` the sectional tables too, built without the cache), the operation count of one right-hand
side, and the peak memory of the process. ``--wetted both`` runs the exact and the tabled hull model in the same
process and prints the largest roll difference of their 22 trajectories.
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np

from prctl.hull.ship import HullShip, load_model
from prctl.hull.timedomain import hull_model_data
from prctl.model.hull_model import HullModel
from prctl.model.third_order import Condition
from prctl.model.wetted import _polygons
from prctl.simulation.simulator import simulate_batch


def best(fn, repeat, clock=time.perf_counter):
    ts = []
    for _ in range(repeat):
        t = clock()
        fn()
        ts.append(clock() - t)
    return min(ts)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ship", default="s175")
    ap.add_argument("--cases", type=int, default=22)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--h", type=float, default=0.5)
    ap.add_argument("--wetted", choices=("exact", "tables", "both"), default="exact")
    ap.add_argument("--cpu", action="store_true")
    a = ap.parse_args()
    clock = time.thread_time if a.cpu else time.perf_counter
    hull = HullShip(a.ship)
    t0 = time.perf_counter()
    data = hull_model_data(hull)
    t_build = time.perf_counter() - t0
    hm = HullModel(data)
    hulls = {"hull": hm} if a.wetted == "exact" else {}
    if a.wetted != "exact":
        import os
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:  # the tables' build timed, not read from the cache
            old, os.environ["PRCTL_HULL_CACHE_DIR"] = os.environ.get("PRCTL_HULL_CACHE_DIR"), tmp
            try:
                t0 = time.perf_counter()
                tdata = hull_model_data(hull, wetted="tables")
                t_tables = time.perf_counter() - t0
            finally:
                if old is None:
                    os.environ.pop("PRCTL_HULL_CACHE_DIR")
                else:
                    os.environ["PRCTL_HULL_CACHE_DIR"] = old
        if a.wetted == "both":
            hulls["hull"] = hm
        hulls["hull (tables)"] = HullModel(tdata)
        print(f"  hull model data with sectional tables: {t_tables:.2f} s (tables {tdata.tables.build_s:.2f} s, "
              f"{tdata.tables.coef.size} coefficients, {tdata.tables.nbytes / 1e6:.1f} MB)")
    third = load_model(a.ship)
    L = float(hull.ship.particulars["L_pp_m"])
    om = float(np.sqrt(2 * np.pi * hull.g / L))
    w0 = hm.roll_natural_frequency()
    tun = np.linspace(1.8, 2.4, a.cases)
    conds = [Condition(omega=om, U=float((t * w0 - om) * hull.g / om**2), A_w=1.0 + (i % 3), phi0=np.radians(2))
             for i, t in enumerate(tun)]
    out, runs = {}, {}
    for name, m in (("3rd-order", third), *hulls.items()):
        t0 = time.perf_counter()
        runs[name] = simulate_batch(m, conds, t_final=1000.0, h=a.h)
        first = time.perf_counter() - t0
        out[name] = (first, best(lambda m=m: simulate_batch(m, conds, t_final=1000.0, h=a.h), a.repeat, clock))
    print(f"{a.ship}: {a.cases} runs x 1000 s, RK4 h = {a.h} s")
    print(f"  hull model data from the hull (sections, equilibrium, Cummins fit, Ikeda): {t_build:.2f} s")
    n_used = sum(y.size for y, _ in _polygons(data.sections))
    print(f"  right-hand side: hull model {hm.f.n_instructions()} MX instructions (calls of the section bodies: "
          f"{data.sections.n_sections} sections x {data.sections.n_vertices} vertices, {n_used} vertices without the "
          f"collinear ones, padded), {hm.f.expand().n_instructions()} expanded SX instructions; 3rd-order "
          f"{third.f.n_instructions()} SX instructions")
    for name, (first, b) in out.items():
        print(f"  {name:14s} first call (compile + run) {first:7.2f} s, best of {a.repeat} {b:7.3f} s "
              f"({'CPU' if a.cpu else 'wall'})")
    for name in hulls:
        print(f"  ratio {name} / 3rd-order: {out[name][1] / out['3rd-order'][1]:.1f}x (issue target <= 10x)")
    if len(hulls) == 2:
        dphi = max(float(np.abs(x.states[:, 1] - y.states[:, 1]).max())
                   for x, y in zip(runs["hull"], runs["hull (tables)"], strict=True))
        print(f"  tables against exact: {out['hull'][1] / out['hull (tables)'][1]:.1f}x faster; largest roll "
              f"difference of the 22 trajectories {np.degrees(dphi):.3f} deg (largest roll "
              f"{max(np.degrees(r.max_abs('phi')) for r in runs['hull']):.1f} deg)")
    print(f"  peak memory of the process: {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")


if __name__ == "__main__":
    main()
