"""Benchmark: the hull model's sectional tables (wetted = "tables") against the exact section clipping, in one
process: the forces at random poses and the cost of one force evaluation.

Run:  .venv/bin/python benchmarks/bench_sectional_tables.py [--ship s175] [--poses 80] [--deta 0.5] [--dphi 3]

* Accuracy: Q = [Q_z, Q_phi, Q_theta] and the sway force at random poses (heave +-3 m, roll +-70 deg, pitch +-3
  deg) in calm water, a regular head wave, seas of 3 and 40 components (head and oblique), with and without the Smith
  effect: the largest |tables - exact| relative to m g, m g 25 m, m g L_pp, m g.
* Cost: one compiled evaluation of the forces (a regular wave, Smith effect) in microseconds, both ways (CPU time of
  one thread, 2000 poses per call), and the tables' build time and size.
* ``--trajectories``: roll from 30-45 deg over 300 s (RK4 h = 0.25 s; calm water, and head waves lambda = L_pp of
  A_w 1-3 m at tunings 2.0-2.2), the hull model both ways: the largest roll difference.
"""

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("PRCTL_THREADS", "1")

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from reference_wetted import random_wave_poses  # noqa: E402

from prctl.hull.ship import HullShip  # noqa: E402
from prctl.hull.timedomain import hull_model_data  # noqa: E402
from prctl.model import wetted  # noqa: E402
from prctl.model.sectional_tables import build_section_tables  # noqa: E402
from prctl.simulation.integrators import FAST_FLAGS, jit_function  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--ship", default="s175")
ap.add_argument("--poses", type=int, default=80)
ap.add_argument("--deta", type=float, default=0.5)
ap.add_argument("--dphi", type=float, default=3.0)
ap.add_argument("--trajectories", action="store_true")
a = ap.parse_args()
hull = HullShip(a.ship)
d = hull_model_data(hull)
t0 = time.perf_counter()
tab = build_section_tables(d.sections, deta_m=a.deta, dphi_deg=a.dphi)
print(f"{a.ship}: tables built in {time.perf_counter() - t0:.2f} s: {tab.describe()}")
rng = np.random.default_rng(0)
W = d.mass * d.g
scale = np.array([W, W * 25.0, W * 175.0, W])
worst, worst_rel = {}, {}
s = ca.MX.sym("s", 3)
n_poses = a.poses
for pose, nc, oblique, wave in random_wave_poses(d, rng, n_poses):
    for smith in (True, False):
        kw = dict(xG=d.xG, KG=d.KG, mass=d.mass, rho=d.rho, g=d.g, **wave, smith=smith, lateral=True)
        out = []
        for t in (None, tab):
            Q = wetted.wetted_forces(d.sections, zG=s[0], phi=s[1], theta=s[2], tables=t, **kw)
            out.append(np.array(ca.Function("Q", [s], [Q])(pose)).ravel())
        dev = np.abs(out[1] - out[0]) / scale
        key = f"{nc} components{' oblique' if oblique else ''}{'' if smith else ', no Smith'}"
        worst[key] = np.maximum(worst.get(key, 0.0), dev)
for k, v in worst.items():
    print(f"{k:32s} |dQ| / scale (m g, m g 25 m, m g L, m g): " + " ".join(f"{x:.1e}" for x in v))

N = 2000
S = np.vstack([rng.uniform(-1, 1, N), rng.uniform(-0.6, 0.6, N), rng.uniform(-0.03, 0.03, N), rng.uniform(0, 6.28, N)])
for t in (None, tab):
    q = ca.MX.sym("q", 4)
    Q = wetted.wetted_forces(d.sections, xG=d.xG, KG=d.KG, mass=d.mass, rho=d.rho, g=d.g, zG=d.zG_eq - q[0],
                             phi=q[1], theta=d.theta_eq + q[2], amplitude=[2.0], k=[0.036], phase=[q[3]], tables=t)
    X = ca.MX.sym("X", 4, N)
    J = jit_function(f"bench_tables_{t is not None}_{N}", [X], [ca.Function("Q", [q], [Q]).map(N)(X)],
                     flags=FAST_FLAGS)
    J(S)
    ts = []
    for _ in range(5):
        t1 = time.thread_time()
        J(S)
        ts.append(time.thread_time() - t1)
    print(f"{'tables' if t is not None else 'exact':7s} one force evaluation (regular wave, Smith): "
          f"{min(ts) / N * 1e6:.2f} us")

if a.trajectories:
    from prctl.hull.timedomain import hull_model
    from prctl.model.third_order import Condition
    from prctl.simulation.simulator import simulate_batch

    ex, tb = hull_model(hull), hull_model(hull, wetted="tables", deta_m=a.deta, dphi_deg=a.dphi)
    L = float(hull.ship.particulars["L_pp_m"])
    om = float(np.sqrt(2 * np.pi * hull.g / L))
    w0 = ex.roll_natural_frequency()

    def speed(t):
        return float((t * w0 - om) * hull.g / om**2)

    conds = [Condition(omega=om, U=0.0, A_w=0.0, phi0=np.radians(30)),
             Condition(omega=om, U=0.0, A_w=0.0, phi0=np.radians(45)),
             Condition(omega=om, U=speed(2.0), A_w=2.0, phi0=np.radians(30)),
             Condition(omega=om, U=speed(2.2), A_w=3.0, phi0=np.radians(45)),
             Condition(omega=om, U=speed(2.1), A_w=1.0, phi0=np.radians(35))]
    ra, rb = (simulate_batch(m, conds, t_final=300.0, h=0.25) for m in (ex, tb))
    for c, x, y in zip(conds, ra, rb, strict=True):
        dphi = np.degrees(np.abs(x.states[:, 1] - y.states[:, 1])).max()
        print(f"roll from {np.degrees(c.phi0):.0f} deg, A_w {c.A_w:g} m, U {c.U:.2f} m/s: largest difference "
              f"{dphi:.4f} deg; largest roll over the last 100 s exact {np.degrees(x.max_abs('phi', 200)):.3f}, "
              f"tables {np.degrees(y.max_abs('phi', 200)):.3f} deg")
