"""Benchmark: NMPC step time of prctl against do-mpc on the same OCP, same process.

Run:  .venv/bin/pip install do-mpc && .venv/bin/python benchmarks/bench_nmpc.py [--steps 100] [--no-compile]

OCP (both): ideal roll-moment tank on experiment 1172, horizon N = 30 × Ts = 2 s, the plant's RK4 map
(2 steps of 1 s) as a *discrete-time* model, stage cost (φ/1°)² + (φ̇/(ω_0·1°))² + 1e-3 (K_u/K_max)²,
Δu cost 1e-3 (ΔK_u/K_max)², |K_u| ≤ K_max, terminal cost = stage roll cost, IPOPT from a warm start.
do-mpc has no input-rate constraint, so the tank's rate bound is lifted for both (rise_time = 0).
Differences that remain: do-mpc uses IPOPT's exact Hessian, prctl its Gauss-Newton Hessian (the
point of the comparison); both are compiled with the system C compiler unless --no-compile.
Each closed loop runs the same plant from the same state (state feedback: this compares solvers, not
estimators); step times are the solver calls only. prctl's solves must all succeed (asserted); do-mpc's
failed solves (IPOPT's iteration limit, 1000 for both) are counted and printed, with IPOPT's exact Hessian
(do-mpc's default) and with its limited-memory (L-BFGS) approximation.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
import warnings

import numpy as np

from prctl.model.third_order import ShipModel
from prctl.mpc.nmpc import NMPC, NMPCConfig
from prctl.plant.actuated_ship import ControlledShip
from prctl.plant.actuators import IdealTank


def run_prctl(plant, cond, cfg, steps):
    ctl = NMPC(plant, cfg)
    F = plant.step_function(cfg.Ts)
    p = plant.parameters(cond)
    x = plant.initial_state(cond)
    u = np.zeros(1)
    ts, phis = [], []
    for _ in range(steps):
        ok, plan, dt, msg, _ = ctl.solve(x, p, u, U_ord=cond.U, chi_ord=cond.chi)
        assert ok, msg  # an honest comparison: both solvers succeed at every step
        u = plan[:, 0]
        ts.append(dt)
        x = np.array(F(x, u, p)).ravel()
        phis.append(x[1])
    return np.array(ts), np.array(phis)


def run_dompc(plant, cond, cfg, steps, compile_nlp, hessian="exact"):
    warnings.filterwarnings("ignore")
    import casadi as ca
    import do_mpc

    F = plant.step_function(cfg.Ts, compiled=False)
    p = plant.parameters(cond)
    model = do_mpc.model.Model("discrete")
    xs = model.set_variable("_x", "x", (plant.nx, 1))
    us = model.set_variable("_u", "K", (1, 1))
    model.set_rhs("x", F(xs, us, p))
    w0 = plant.model.roll_natural_frequency()
    s = cfg.phi_scale
    umax = plant.tank.max_moment
    roll = (xs[1] / s) ** 2 + cfg.w_phidot * (xs[4] / (s * w0)) ** 2
    model.set_expression("lterm", roll + cfg.w_u * (us / umax) ** 2)
    model.set_expression("mterm", roll)
    model.setup()
    mpc = do_mpc.controller.MPC(model)
    mpc.settings.n_horizon = cfg.N
    mpc.settings.t_step = cfg.Ts
    mpc.settings.store_full_solution = False
    mpc.settings.nlpsol_opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                                "ipopt.tol": cfg.tol, "ipopt.max_iter": cfg.max_iter,
                                "ipopt.hessian_approximation": hessian}
    mpc.set_objective(lterm=model.aux["lterm"], mterm=model.aux["mterm"])
    mpc.set_rterm(K=cfg.w_du / umax**2)
    mpc.bounds["lower", "_u", "K"] = -umax
    mpc.bounds["upper", "_u", "K"] = umax
    mpc.setup()
    if compile_nlp:
        import do_mpc.optimizer

        if not hasattr(do_mpc.optimizer, "nlpsol"):  # do-mpc 5.1.2's compile_nlp misses this import
            do_mpc.optimizer.nlpsol = ca.nlpsol
        cwd = os.getcwd()
        with tempfile.TemporaryDirectory() as d:
            os.chdir(d)
            try:
                mpc.compile_nlp(overwrite=True)
            finally:
                os.chdir(cwd)
    x = plant.initial_state(cond)
    mpc.x0 = x
    mpc.set_initial_guess()
    ts, phis, fails = [], [], []
    for _ in range(steps):
        t = time.perf_counter()
        u = np.array(mpc.make_step(x.reshape(-1, 1))).ravel()
        ts.append(time.perf_counter() - t)
        fails.append(not mpc.solver_stats["success"])
        x = np.array(F(x, u, p)).ravel()
        phis.append(x[1])
    del ca
    return np.array(ts), np.array(phis), int(np.sum(fails))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--no-compile", action="store_true")
    a = ap.parse_args(argv)
    model = ShipModel()
    cond = model.condition(1172)
    plant = ControlledShip(model, "tank", tank=IdealTank(ControlledShip(model, "tank").tank.max_moment, rise_time=0))
    # both solvers get 1000 IPOPT iterations: with the exact Hessian do-mpc needs more than the 100 prctl uses
    # in its closed loops on some samples, and the comparison counts only solves that succeed
    cfg = NMPCConfig.for_kind("tank", compiled=not a.no_compile, max_iter=1000)
    tp, php = run_prctl(plant, cond, cfg, a.steps)
    med = lambda v: 1e3 * np.median(v)  # noqa: E731
    p95 = lambda v: 1e3 * np.percentile(v, 95)  # noqa: E731
    print(f"NMPC step time, tank actuator, exp 1172, {a.steps} closed-loop steps "
          f"({'compiled' if not a.no_compile else 'interpreted'}; state feedback: a solver comparison)")
    print(f"  prctl (Gauss-Newton)   : median {med(tp):7.2f} ms   p95 {p95(tp):7.2f} ms   failed solves 0   "
          f"max roll {np.degrees(np.abs(php).max()):.3f} deg")
    for hess in ("exact", "limited-memory"):
        try:
            td, phd, nf = run_dompc(plant, cond, cfg, a.steps, compile_nlp=not a.no_compile, hessian=hess)
        except ImportError:
            print("do-mpc is not installed: pip install do-mpc (an optional benchmark dependency)")
            break
        print(f"  do-mpc ({hess:14s}): median {med(td):7.2f} ms   p95 {p95(td):7.2f} ms   failed solves {nf:3d} "
              f"max roll {np.degrees(np.abs(phd).max()):.3f} deg   ratio median {np.median(td) / np.median(tp):.1f}x,"
              f" p95 {np.percentile(td, 95) / np.percentile(tp, 95):.1f}x")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
