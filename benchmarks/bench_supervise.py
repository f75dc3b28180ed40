"""Benchmark: the control step (EKF + NMPC) in a 30-component JONSWAP sea against the same step in the regular
wave of experiment 1172, same process, same actuator, output feedback, alarm forced on (the controller acts
throughout); plus the whole supervised realisation-hour.

Run:  .venv/bin/python benchmarks/bench_supervise.py [--t-final 600] [--actuators tank,speed]

The step time is the NMPC solve plus the EKF updates of that sample interval. Goals (issue 19): tank < 20 ms,
speed < 50 ms median on 2 cores. The sea plant's own step (30 components, RK4 h = 0.25 s) is timed too.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from bench_output_feedback import timed_run  # noqa: E402 - the sibling benchmark (scripts' folder on sys.path)

from prctl.model.third_order import ShipModel
from prctl.mpc.closed_loop import Scenario
from prctl.mpc.studies import Loops
from prctl.plant.sea_plant import SeaPlant, sea_condition
from prctl.seas.spectra import Jonswap


def step_times(loops: Loops, sc: Scenario, plant) -> np.ndarray:
    return timed_run(loops, sc, plant)[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-final", type=float, default=600.0)
    ap.add_argument("--actuators", default="tank,speed")
    a = ap.parse_args(argv)
    model = ShipModel()
    sea = Jonswap(9.0, 13.54).realise(30, seed=1000, band="extrapolate", table=model.coefficients.range)
    print(f"control step, output feedback, {a.t_final:g} s; JONSWAP Hs 9 m Tp 13.54 s, 30 components, vs exp 1172")
    for act in a.actuators.split(","):
        loops = Loops(model, act)
        reg = Scenario(condition=model.condition(1172), t_final=a.t_final, seed=1)
        sea_sc = Scenario(condition=sea_condition(sea, 5.4806, phi0=np.radians(0.5)), sea=sea, t_final=a.t_final,
                          seed=1)
        sea_plant = SeaPlant(loops.plant(sea_sc), sea)
        step_times(loops, Scenario(condition=model.condition(1172), t_final=60.0, seed=1), loops.plant(reg))  # warm
        F = sea_plant.step_function(1.0, 0.25)
        p = sea_plant.parameters(sea_sc.condition)
        x = sea_plant.initial_state(sea_sc.condition)
        u = sea_plant.idle_input(sea_sc.condition)
        t0 = time.perf_counter()
        for _ in range(200):
            x = np.array(F(x, u, p)).ravel()
        plant_ms = 1e3 * (time.perf_counter() - t0) / 200
        s_reg = step_times(loops, reg, loops.plant(reg))
        s_sea = step_times(loops, sea_sc, sea_plant)
        print(f"{act:6s} regular: median {np.median(s_reg):6.1f} ms p95 {np.percentile(s_reg, 95):6.1f} | sea: median "
              f"{np.median(s_sea):6.1f} ms p95 {np.percentile(s_sea, 95):6.1f} | ratio {np.median(s_sea) / np.median(s_reg):.2f}"
              f" | sea plant step (1 s, 4 RK4 substeps) {plant_ms:.2f} ms")


if __name__ == "__main__":
    main()
