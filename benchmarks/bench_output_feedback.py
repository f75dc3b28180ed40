"""Benchmark: the output-feedback control step (EKF + NMPC) per actuator, against the NMPC alone (state
feedback), same process, same experiment and seed.

Run:  .venv/bin/python benchmarks/bench_output_feedback.py [--t-final 400] [--actuators tank,utank,speed]

Exp 1172, prevention, IMU-grade sensors at 1 Hz, the paper's model as plant. For each control sample the
step time is the NMPC solve plus the EKF updates of that sample interval (Ts/1 s of them); the EKF time is
measured around every update. Goals (issue 8): tank < 20 ms, speed NMPC median < 50 ms on 2 cores.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from prctl.model.third_order import ShipModel
from prctl.mpc.closed_loop import Scenario
from prctl.mpc.studies import Loops


def timed_run(loops: Loops, sc: Scenario, plant=None):
    """(result, step times [ms], EKF times [ms]) of an NMPC run; ``plant`` defaults to the scenario's."""
    plant = loops.plant(sc) if plant is None else plant
    ctl = loops.controller("nmpc", sc, plant)
    ekf_t = []
    if sc.feedback == "output":
        real = ctl.observer.observe

        def observe(meas, u):
            t0 = time.perf_counter()
            real(meas, u)
            ekf_t.append(time.perf_counter() - t0)

        ctl.observer.observe = observe
    from prctl.mpc.closed_loop import run_closed_loop

    sens = ctl.observer.ekf.sensors if sc.feedback == "output" else None
    r = run_closed_loop(plant, ctl, sc, sensors=sens)
    per = int(round(loops.Ts / sc.dt_sensor))
    solve = r.solve_time
    if ekf_t:
        e = np.array(ekf_t[: (len(ekf_t) // per) * per]).reshape(-1, per).sum(axis=1)
        n = min(len(e), len(solve))
        step = solve[:n] + e[:n]
    else:
        e, step = np.zeros(0), solve
    return r, 1e3 * step, 1e3 * np.asarray(ekf_t)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-final", type=float, default=400.0)
    ap.add_argument("--actuators", default="tank,utank,speed")
    a = ap.parse_args(argv)
    model = ShipModel()
    c = model.condition(1172)
    print(f"control step on exp 1172, prevention, {a.t_final:g} s (compiled NLP and EKF; compile cache warmed first)")
    for act in a.actuators.split(","):
        loops = Loops(model, act)
        loops.run("nmpc", Scenario(condition=c, t_final=loops.Ts * 5, seed=0))  # warm-up: build / load from the cache
        _, st, _ = timed_run(loops, Scenario(condition=c, t_final=a.t_final, feedback="state"))
        r, of, ekf = timed_run(loops, Scenario(condition=c, t_final=a.t_final, seed=1))
        s = r.summary()
        print(f"  {act:6s} output feedback (EKF + NMPC): median {np.median(of):6.1f} ms  p95 {np.percentile(of, 95):6.1f}"
              f" ms | NMPC alone (state feedback): median {np.median(st):6.1f} ms  p95 {np.percentile(st, 95):6.1f} ms"
              f" | EKF update median {np.median(ekf):.3f} ms | ratio {np.median(of) / np.median(st):.2f}x"
              f" | max roll {s['max_roll_deg']:.2f} deg, fallbacks {s['failures']}")


if __name__ == "__main__":
    main()
