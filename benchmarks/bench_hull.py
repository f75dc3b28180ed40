"""Benchmark: a hull's coefficient set, cold and cached, and a hull ship's simulations beside the paper ship's.

Run:  .venv/bin/python benchmarks/bench_hull.py [--ship s175] [--bem]

In one process, with an empty temporary cache (PRCTL_HULL_CACHE_DIR):

1. the restoring and hull-wave coefficients (Tables 12-15) on the ship's 40-frequency grid, cold; the 40 x 20 (ω, U)
   table of all coefficients evaluated from it; the same coefficient set again from the NetCDF cache (a new
   HullShip, as a second command would);
2. with --bem: the BEM on the ship's [bem] grid, cold (otherwise the committed table is read);
3. 200 regular-wave runs of 1000 s (RK4, h = 1 s, one batched call) for the hull ship and for the paper's ship: the
   ratio of their wall times (the same model structure; the hull ship's coefficients are evaluated once per run).

Goals (issues 16 and 17): 1 < 60 s, cached < 1 s; 2 < 3 min; 3 the same speed (ratio near 1).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np


def timed(fn):
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ship", default="s175")
    ap.add_argument("--bem", action="store_true", help="also time a cold BEM solve")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["PRCTL_HULL_CACHE_DIR"] = tmp
        from prctl.hull.ship import HullShip, load_model
        from prctl.model.third_order import Condition, ShipModel
        from prctl.simulation.simulator import simulate_batch

        hs = HullShip(args.ship)
        t_eq, _ = timed(lambda: hs.equilibrium)
        t_cold, hc = timed(hs.coefficients)
        print(f"{args.ship}: equilibrium {t_eq:.2f} s; Tables 12-15 on {len(hc.omega)} frequencies, cold: {t_cold:.1f} s")
        t_warm, _ = timed(lambda: HullShip(args.ship).coefficients())
        print(f"  the same from the cache (a new HullShip): {t_warm:.3f} s")
        if args.bem:
            t_bem, b = timed(lambda: hs.bem(cache=False))
            print(f"  BEM cold: {t_bem:.1f} s on {len(b['omega'])} frequencies, {b['mesh']['panels']} panels")
        t_model, m = timed(lambda: load_model(args.ship))
        om = np.linspace(m.coefficients.range.omega_min, m.coefficients.range.omega_max, 40)
        U = np.linspace(m.coefficients.range.U_min, m.coefficients.range.U_max, 20)
        OM, UU = np.meshgrid(om, U, indexing="ij")
        t_tab, _ = timed(lambda: m.coefficients.evaluate_many(OM.ravel(), UU.ravel(), extrapolate=True))
        print(f"  model from the cache: {t_model:.2f} s; 40 x 20 (omega, U) table of all coefficients: {t_tab:.3f} s")

        paper = ShipModel()
        rng = np.random.default_rng(0)

        def conds(model, n=200):
            om0, U0 = model.coefficients.centre
            r = model.coefficients.range
            return [Condition(omega=float(np.clip(om0 * (1 + 0.02 * rng.uniform(-1, 1)), r.omega_min, r.omega_max)),
                              U=float(np.clip(U0, r.U_min, r.U_max)), A_w=2.0, phi0=0.01) for _ in range(n)]

        out = {}
        for name, model in (("paper", paper), (args.ship, m)):
            cs = conds(model)
            simulate_batch(model, cs[:2], t_final=1000.0, h=1.0, extrapolate=True)  # warm-up (compile)
            t, _ = timed(lambda model=model, cs=cs: simulate_batch(model, cs, t_final=1000.0, h=1.0, extrapolate=True))
            out[name] = t
            print(f"  {name}: 200 runs x 1000 s in {t:.2f} s")
        print(f"  ratio {args.ship} / paper: {out[args.ship] / out['paper']:.2f}")


if __name__ == "__main__":
    main()
