"""Benchmark: a 100 × 60 Floquet stability chart against scipy solve_ivp with finite-difference monodromy.

Run:  .venv/bin/python benchmarks/bench_chart.py [--baseline-points 12]

prctl: Newton shooting + monodromy from the RK4 variational map (96 steps per period), compiled, all
cores. Baseline (same process, same model in NumPy, same coefficients): Newton shooting on the heave-pitch
states with a forward-difference Jacobian, then the 6 × 6 monodromy by forward differences, each column
one solve_ivp (RK45, rtol 1e-9) over one period; timed on a sample of grid points and scaled to 6000.
The two are checked to agree on max |μ| at the sampled points.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from prctl.analysis.charts import ChartSpec, stability_chart, tuning_to_condition  # noqa: E402
from prctl.model.third_order import ShipModel  # noqa: E402

from reference_model import ReferenceShip  # noqa: E402

HP = [0, 2, 3, 5]


def baseline_point(model, cond, rtol=1e-9, eps=1e-6):
    k = dict(model.rigid)
    k.update(model.restoring)
    k.update(model.coefficients.as_dict(cond.omega, cond.U))
    ref = ReferenceShip.from_coefficients(k, cond.omega_e, cond.A_w)
    T = 2 * np.pi / cond.omega_e

    def flow(x0):
        return solve_ivp(ref, (0, T), x0, method="RK45", rtol=rtol, atol=1e-12).y[:, -1]

    x = np.zeros(6)
    for _ in range(6):
        fx = flow(x)
        G = fx[HP] - x[HP]
        J = np.empty((4, 4))
        for j, i in enumerate(HP):
            d = np.zeros(6)
            d[i] = eps
            J[:, j] = (flow(x + d)[HP] - fx[HP]) / eps
        x[HP] -= np.linalg.solve(J - np.eye(4), G)
        if np.max(np.abs(G)) < 1e-9:
            break
    fx = flow(x)
    M = np.empty((6, 6))
    for i in range(6):
        d = np.zeros(6)
        d[i] = eps
        M[:, i] = (flow(x + d) - fx) / eps
    return np.abs(np.linalg.eigvals(M)).max()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline-points", type=int, default=12)
    a = ap.parse_args(argv)
    model = ShipModel()
    spec = ChartSpec(sweep="U", n_tuning=100, n_amp=60)
    t = time.perf_counter()
    stability_chart(model, ChartSpec(sweep="U", n_tuning=100, n_amp=1))  # build + JIT (one row)
    t_build = time.perf_counter() - t
    t = time.perf_counter()
    chart = stability_chart(model, spec)
    t_chart = time.perf_counter() - t

    rng = np.random.default_rng(1)
    pts = [(int(rng.integers(60)), int(rng.integers(100))) for _ in range(a.baseline_points)]
    rs = spec.resolved(model)
    t = time.perf_counter()
    errs = []
    for i, j in pts:
        c = tuning_to_condition(model, rs, chart.tuning[j], chart.A_w[i])
        mu = baseline_point(model, c)
        errs.append(abs(mu - chart.field("max_abs_multiplier")[i, j]))
    t_base = (time.perf_counter() - t) / len(pts) * chart.field("max_abs_multiplier").size
    print("100 x 60 Floquet chart (sweep U at omega = 0.464 rad/s)")
    print(f"  prctl (RK4 variational map, JIT, all cores) : {t_chart:8.2f} s   (+ {t_build:.2f} s one-off build)")
    print(f"  baseline solve_ivp + finite differences     : {t_base:8.1f} s   (from {len(pts)} sampled points)")
    print(f"  ratio                                       : {t_base / t_chart:8.0f}x")
    print(f"  max |mu| difference at the sampled points   : {max(errs):.2e}")


if __name__ == "__main__":
    main()
