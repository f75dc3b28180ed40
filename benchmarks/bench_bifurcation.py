"""Benchmark: a 3-branch bifurcation diagram by continuation against the brute-force simulation sweep.

Run:  .venv/bin/python benchmarks/bench_bifurcation.py

In one process: (1) ``bifurcation_diagram`` for A_w = 1.5, 2.5, 3.5 m, tuning by speed at ω = 0.464 rad/s,
U = 2.5-12 m/s (extrapolated outside the tables): upright branch + flips (Floquet), roll branches by
pseudo-arclength continuation with folds and unstable orbits; (2) the brute-force sweep that maps only the
stable states: for each A_w, 200 speeds × 2 starts (φ0 = 0.5° and 25°), RK4 h = 1 s runs of 3000 s batched
in one compiled call, steady amplitude = max |φ| over the last 300 s. Goal of issue 11: (1) < 30 s on 2 cores.
The two are compared on the stable large-roll amplitude where both have it.
"""

from __future__ import annotations

import time

import numpy as np

from prctl.analysis.bifurcation import BifurcationSpec, bifurcation_diagram
from prctl.model.third_order import Condition, ShipModel
from prctl.simulation.simulator import simulate_batch


def main():
    m = ShipModel()
    specs = [BifurcationSpec(sweep="U", A_w=A, lam_min=2.5, lam_max=12.0, extrapolate=True) for A in (1.5, 2.5, 3.5)]
    bifurcation_diagram(m, BifurcationSpec(sweep="U", A_w=2.5))  # build the shooting map once (not timed)
    t = time.perf_counter()
    res = [bifurcation_diagram(m, s) for s in specs]
    t_cont = time.perf_counter() - t
    n_orbits = sum(len(b.points) for r in res for b in r.branches)
    n_unst = sum(not q.stable for r in res for b in r.branches for q in b.points)
    U = np.linspace(2.5, 12.0, 200)
    simulate_batch(m, [Condition(omega=0.464, U=5.0, A_w=2.5, phi0=0.01)] * 400, t_final=3000, extrapolate=True)  # compile
    t = time.perf_counter()
    brute = {}
    for s in specs:
        conds = [Condition(omega=0.464, U=u, A_w=s.A_w, phi0=np.radians(p0), z0=0.05) for p0 in (0.5, 25.0) for u in U]
        rs = simulate_batch(m, conds, t_final=3000, extrapolate=True, capsize_deg=1e3)
        amp = np.array([np.degrees(r.max_abs("phi", 2700)) for r in rs]).reshape(2, -1)
        brute[s.A_w] = amp
    t_brute = time.perf_counter() - t
    # agreement on the stable large orbit (simulation sampled at 1 s: max underestimates by < ~1 %)
    errs = []
    for r, s in zip(res, specs, strict=True):
        for b in r.branches:
            for q in b.points:
                if q.stable and q.amplitude[1] > np.radians(5):
                    a = np.interp(q.lam, U, brute[s.A_w][1])
                    errs.append(abs(a / np.degrees(q.amplitude[1]) - 1))
    print(f"continuation, 3 families: {t_cont:6.2f} s ({n_orbits} orbits, {n_unst} unstable, "
          f"{sum(len(r.flips) for r in res)} flips, {sum(len(b.folds) for r in res for b in r.branches)} folds)")
    print(f"brute force, 3 x 200 speeds x 2 starts x 3000 s (stable states only): {t_brute:6.2f} s "
          f"-> continuation {t_brute / t_cont:.2f}x the speed")
    errs = np.array(errs)
    print(f"stable roll amplitude > 5 deg, continuation vs the 25 deg start of the brute force: median |diff| "
          f"{100 * np.median(errs):.2f} %, within 1 % at {np.mean(errs < 0.01) * 100:.0f} % of {errs.size} orbits "
          f"(the rest: where the 25 deg start falls into the other attractor)")


if __name__ == "__main__":
    main()
