"""Nonlinear MPC on the ship model (multiple shooting, RK4 prediction, IPOPT), built once, warm-started.

OCP over N intervals of Ts seconds (decision variables X_0..X_N, U_0..U_{N-1}):

    min  Σ_k  (φ_k/φ_s)² + (φ̇_k/φ̇_s)² + w_U ((U_k − U_ord)/1 m/s)² + w_χ ((χ_k − χ_ord)/10°)²
              + w_u (u_k/u_s)² + w_du ((u_k − u_{k−1})/(Ts·rate))²          (+ the same roll terms at N)
    s.t. X_0 = x̂,  X_{k+1} = F(X_k, U_k, p)   (the plant's own RK4 map),
         u_lo ≤ U_k ≤ u_hi,  |U_k − U_{k−1}| ≤ rate·Ts  (U_{−1} = the input applied last),
         |τ| ≤ τ_max (U-tank),  U_min ≤ U ≤ U_max,  |U_c − U|/T_U ≤ a_max  (speed),
         |χ − χ_ord| ≤ Δχ_max,  |χ_c − χ|/T_χ ≤ r_max  (heading).

The wave (amplitude, frequency and phase, a state) is known. A failed solve is reported and the
controller applies the shifted previous plan, or, when there is none, the safe input (no tank force /
hold speed and heading); the loop goes on.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from prctl.cache import compile_cache, jit_available
from prctl.model import Condition

from .plant import ControlledShip

__all__ = ["NMPCConfig", "NMPC", "ControlStep"]


@dataclass(frozen=True)
class NMPCConfig:
    """NMPC settings. Defaults depend on the actuator (:meth:`for_kind`)."""

    Ts: float = 2.0
    N: int = 30
    h: float = 1.0
    phi_scale: float = np.radians(1.0)
    w_phidot: float = 1.0
    w_u: float = 1e-3
    w_du: float = 1e-3
    w_U: float = 0.05
    w_chi: float = 0.05
    max_iter: int = 100
    tol: float = 1e-4
    print_level: int = 0
    compiled: bool = True
    hessian: str = "gauss-newton"  # or "exact"
    extra_opts: dict = field(default_factory=dict)

    @classmethod
    def for_kind(cls, kind: str, **kw) -> NMPCConfig:
        if kind in ("speed", "heading", "speed+heading"):
            base = dict(Ts=5.0, N=24)  # 120 s: the speed change needs ~ 1-2 min to act on the growth
        else:
            base = dict(Ts=2.0, N=30)  # 60 s: three roll periods
        base.update(kw)
        return cls(**base)


@dataclass(frozen=True)
class ControlStep:
    """What a controller did at one sample."""

    u: np.ndarray
    status: str  # "ok", "fallback_shifted", "fallback_safe", "idle"
    solve_time: float  # [s]
    message: str = ""
    iterations: int = 0


class NMPC:
    """Build once, then :meth:`step` each sample."""

    def __init__(self, plant: ControlledShip, cond: Condition, config: NMPCConfig | None = None):
        self.plant = plant
        self.cond = cond
        self.cfg = cfg = config or NMPCConfig.for_kind(plant.kind)
        nx, nu, npar, N = plant.nx, plant.nu, plant.np, cfg.N
        F = plant.step_function(cfg.Ts, cfg.h, compiled=False)  # SX, so derivatives are generated once
        X = ca.MX.sym("X", nx, N + 1)
        U = ca.MX.sym("U", nu, N)
        P = ca.MX.sym("P", nx + npar + nu + 2)  # x0, p, u_prev, U_ord, chi_ord
        x0, p = P[:nx], P[nx : nx + npar]
        u_prev = P[nx + npar : nx + npar + nu]
        U_ord, chi_ord = P[nx + npar + nu], P[nx + npar + nu + 1]
        bounds = plant.input_bounds(cond)
        us = plant.input_scale()
        w0 = plant.model.roll_natural_frequency()
        Fm = F.map(N, "serial")
        Xn = Fm(X[:, :N], U, ca.repmat(p, 1, N))
        g = [X[:, 0] - x0, ca.vec(X[:, 1:] - Xn)]
        lbg = [np.zeros(nx), np.zeros(nx * N)]
        ubg = [np.zeros(nx), np.zeros(nx * N)]
        J = 0
        lab = plant.state_labels
        iU = lab.index("U") if "U" in lab else None
        ichi = lab.index("chi") if "chi" in lab else None
        for k in range(N + 1):
            phi, phid = X[1, k], X[4, k]
            J += (phi / cfg.phi_scale) ** 2 + cfg.w_phidot * (phid / (cfg.phi_scale * w0)) ** 2
            if iU is not None:
                J += cfg.w_U * (X[iU, k] - U_ord) ** 2
            if ichi is not None:
                J += cfg.w_chi * ((X[ichi, k] - chi_ord) / np.radians(10.0)) ** 2
        rate = np.where(np.isfinite(bounds.rate), bounds.rate * cfg.Ts, np.inf)
        lags = []  # (state index, input index, time constant, rate bound) of the speed / heading lags
        if iU is not None:
            lags.append((iU, plant.input_labels.index("U_c"), plant.speed.T_U, plant.speed.a_max))
        if ichi is not None:
            lags.append((ichi, plant.input_labels.index("chi_c"), plant.heading.T_chi, plant.heading.r_max))
        fin = np.flatnonzero(np.isfinite(rate))  # inputs with a rate bound
        du_scale = np.where(np.isfinite(rate), rate, us)
        for k in range(N):
            du = U[:, k] - (u_prev if k == 0 else U[:, k - 1])
            J += cfg.w_u * ca.sumsqr(U[:, k] / us)
            J += cfg.w_du * ca.sumsqr(du / du_scale)
            if fin.size:
                g.append(du[fin.tolist()])
                lbg.append(-rate[fin])
                ubg.append(rate[fin])
            for i_state, j_in, T_lag, bound in lags:  # keep the first-order lag out of its saturation
                g.append((U[j_in, k] - X[i_state, k]) / T_lag)
                lbg.append([-bound])
                ubg.append([bound])
        w = ca.vertcat(ca.vec(X), ca.vec(U))
        lbx_X = -np.inf * np.ones((nx, N + 1))
        ubx_X = np.inf * np.ones((nx, N + 1))
        if plant.kind == "utank":
            lbx_X[7, 1:], ubx_X[7, 1:] = -plant.utank.tau_max, plant.utank.tau_max
        if iU is not None:
            lbx_X[iU, 1:], ubx_X[iU, 1:] = plant.speed.U_min, plant.speed.U_max
        if ichi is not None:
            lbx_X[ichi, 1:] = cond.chi - plant.heading.dchi_max
            ubx_X[ichi, 1:] = cond.chi + plant.heading.dchi_max
        self.lbx = np.concatenate([lbx_X.ravel(order="F"), np.tile(bounds.lower, N)])
        self.ubx = np.concatenate([ubx_X.ravel(order="F"), np.tile(bounds.upper, N)])
        self.lbg = np.concatenate([np.ravel(v) for v in lbg])
        self.ubg = np.concatenate([np.ravel(v) for v in ubg])
        opts = {"ipopt.print_level": cfg.print_level, "print_time": False, "ipopt.sb": "yes",
                "ipopt.max_iter": cfg.max_iter, "ipopt.tol": cfg.tol, "ipopt.acceptable_tol": 1e-2,
                "ipopt.acceptable_iter": 3, "ipopt.warm_start_init_point": "yes",
                "ipopt.mu_init": 1e-3, "ipopt.warm_start_bound_push": 1e-6, "ipopt.warm_start_mult_bound_push": 1e-6,
                "ipopt.nlp_scaling_method": "gradient-based", "error_on_fail": False}
        opts.update(cfg.extra_opts)
        nlp = {"x": w, "f": J, "g": ca.vertcat(*g), "p": P}
        if cfg.hessian == "gauss-newton":
            # The cost is a sum of squares of *linear* functions of w, so its Hessian is constant; the
            # Gauss-Newton Lagrangian Hessian keeps it and drops the curvature of the dynamics constraints
            # (as in acados' GN-SQP). Far cheaper than the exact Hessian through the RK4 chains.
            lam_f = ca.MX.sym("lam_f")
            lam_g = ca.MX.sym("lam_g", nlp["g"].numel())
            Hc = ca.hessian(J, w)[0]
            opts["hess_lag"] = ca.Function("hess_gn", [w, P, lam_f, lam_g], [ca.triu(lam_f * Hc)],
                                           ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
        self.compiled = bool(cfg.compiled and jit_available())
        if self.compiled:  # the NLP's functions and derivatives from the persistent compile cache
            self.solver = compile_cache().nlpsol("nmpc", "ipopt", nlp, opts, flags=("-O1",))
        else:
            self.solver = ca.nlpsol("nmpc", "ipopt", nlp, opts)
        self.nx, self.nu, self.N = nx, nu, N
        self.bounds = bounds
        self.reset()

    def reset(self):
        """Forget the warm start and the stored plan (before a new closed-loop run)."""
        self._w = self._lam_x = self._lam_g = None
        self._plan: np.ndarray | None = None  # (nu, N) last successful plan
        self._plan_age = 0

    def _unpack(self, w):
        nx, nu, N = self.nx, self.nu, self.N
        Xs = w[: nx * (N + 1)].reshape((nx, N + 1), order="F")
        Us = w[nx * (N + 1) :].reshape((nu, N), order="F")
        return Xs, Us

    def _initial_guess(self, x0, p, u_prev):
        """Shift the previous solution one interval; on the first call roll out u_prev through the model."""
        if self._w is not None:
            Xs, Us = self._unpack(self._w)
            Xs = np.concatenate([Xs[:, 1:], Xs[:, -1:]], axis=1)
            Us = np.concatenate([Us[:, 1:], Us[:, -1:]], axis=1)
            Xs[:, 0] = x0
            return np.concatenate([Xs.ravel(order="F"), Us.ravel(order="F")])
        F = self.plant.step_function(self.cfg.Ts, self.cfg.h, compiled=False)
        Xs = [x0]
        for _ in range(self.N):
            Xs.append(np.array(F(Xs[-1], u_prev, p)).ravel())
        return np.concatenate([np.array(Xs).T.ravel(order="F"), np.tile(u_prev, self.N)])

    def step(self, x: np.ndarray, p: np.ndarray, u_prev: np.ndarray, *, U_ord: float, chi_ord: float) -> ControlStep:
        """Solve the OCP from state ``x`` and return the first input (or a fallback)."""
        P = np.concatenate([x, p, u_prev, [U_ord, chi_ord]])
        w0 = self._initial_guess(x, p, u_prev)
        args = dict(x0=w0, p=P, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
        if self._lam_x is not None:
            args.update(lam_x0=self._lam_x, lam_g0=self._lam_g)
        t0 = time.perf_counter()
        try:
            sol = self.solver(**args)
            stats = self.solver.stats()
            ok = bool(stats.get("success", False))
            msg = str(stats.get("return_status", ""))
            iters = int(stats.get("iter_count", 0))
        except Exception as exc:  # noqa: BLE001 - any solver failure is reported and handled
            sol, ok, msg, iters = None, False, f"exception: {str(exc).splitlines()[0][:200]}", 0
        dt = time.perf_counter() - t0
        if ok:
            w = np.array(sol["x"]).ravel()
            self._w, self._lam_x, self._lam_g = w, np.array(sol["lam_x"]).ravel(), np.array(sol["lam_g"]).ravel()
            _, Us = self._unpack(w)
            self._plan, self._plan_age = Us, 0
            return ControlStep(Us[:, 0].copy(), "ok", dt, msg, iters)
        # failure: shifted previous plan if one is left, else the safe input
        self._w = self._lam_x = self._lam_g = None
        if self._plan is not None and self._plan_age + 1 < self.N:
            self._plan_age += 1
            u = np.clip(self._plan[:, self._plan_age], self.bounds.lower, self.bounds.upper)
            return ControlStep(u, "fallback_shifted", dt, msg, iters)
        self._plan = None
        return ControlStep(self.plant.idle_input(x, self.cond), "fallback_safe", dt, msg, iters)

