"""Benchmark: the EKF's prediction (an RK4 step of the controller's model and its exact Jacobian) interpreted by
CasADi's virtual machine, as :class:`prctl.mpc.estimator.WaveEKF` evaluates it, against the same Function compiled
to C (-O2) in a fresh cache folder, same process.

Run:  .venv/bin/python benchmarks/bench_ekf.py [--ship container-2007] [--actuators tank,utank,speed] [--calls 500]

Prints, per actuator: the generated C's size, gcc's time for it, the time per call interpreted and compiled, and
how many calls the compile would take to pay for itself. WaveEKF interprets because that number is far beyond a
run's calls (one per sensor sample: 2000 for a 2000 s loop at 1 Hz).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import casadi as ca
import numpy as np


def per_call(f, args, n):
    f(*args)
    t = time.perf_counter()
    for _ in range(n):
        f(*args)
    return (time.perf_counter() - t) / n


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ship", default="container-2007")
    ap.add_argument("--actuators", default="tank,utank,speed")
    ap.add_argument("--calls", type=int, default=500)
    a = ap.parse_args()
    os.environ["PRCTL_CACHE_DIR"] = tempfile.mkdtemp(prefix="bench_ekf_")  # a cold compile, never the user's cache
    from prctl._runtime.cache import compile_cache
    from prctl.hull.ship import load_model
    from prctl.mpc.estimator import WaveEKF
    from prctl.plant.actuated_ship import ControlledShip
    from prctl.plant.sensors import SensorSuite

    model = load_model(a.ship)
    print(f"{a.ship}: EKF prediction, {a.calls} calls each")
    for kind in a.actuators.split(","):
        cm = ControlledShip(model, kind)
        ekf = WaveEKF(cm, SensorSuite(cm.state_labels))
        xa = np.zeros(ekf.n)
        xa[ekf.i_om], xa[ekf.i_A] = 0.6, 1.0
        args = (xa, np.zeros(cm.nu), np.array([3.0, np.pi]))
        cg = ca.CodeGenerator("ekf.c", {"with_header": False})
        cg.add(ekf._pred)
        n_bytes = len(cg.dump())
        t0 = time.perf_counter()
        fc = compile_cache().function(ekf._pred)
        t_cc = time.perf_counter() - t0
        ti, tc = per_call(ekf._pred, args, a.calls), per_call(fc, args, a.calls)
        same = np.array_equal(np.array(ekf._pred(*args)[1]), np.array(fc(*args)[1]))
        gain = ti - tc
        pays = f"{t_cc / gain:,.0f} calls" if gain > 0 else "never"
        print(f"  {kind:6s} C {n_bytes / 1e6:.2f} MB, gcc {t_cc:6.1f} s; per call interpreted {ti * 1e3:.3f} ms, "
              f"compiled {tc * 1e3:.3f} ms (Jacobian bit-identical: {same}); the compile pays after {pays}")


if __name__ == "__main__":
    main()
