"""Nonlinear MPC on the ship model (multiple shooting, RK4 prediction, IPOPT), built once, warm-started.

OCP over N intervals of Ts seconds (decision variables X_0..X_N, U_0..U_{N-1}, slacks S ≥ 0):

    min  Σ_k  (φ_k/φ_s)² + (φ̇_k/φ̇_s)² + w_U ((U_k − U_ord)/1 m/s)² + w_χ ((χ_k − χ_ord)/10°)²
              + w_u (u_k/u_s)² + w_du ((u_k − u_{k−1})/(Ts·rate))² + w_s S_k     (+ the roll terms at N)
              + w_order ((U_c,k − U_c,k−1)/1 m/s)²   (speed kinds: the engine order's rate)
    s.t. X_0 = x̂,  X_{k+1} = F(X_k, U_k, p)   (RK4 of the controller's model),
         u_lo ≤ U_k ≤ u_hi,  |U_k − U_{k−1}| ≤ rate·Ts  (U_{−1} = the input applied last),
         U-tank, at every RK4 substep: |τ| ≤ τ_max, |τ'| ≤ τ'_max (duct speed), |u_p τ'| ≤ P_max (soft),
         speed: U_min ≤ U ≤ U_max, −a_dec ≤ (U_c − U)/T_U ≤ a_acc;  heading: |χ − χ_ord| ≤ Δχ_max + S_h,k,
         speed/heading: ln max|μ|(U_eff,k) ≤ ln μ_target + S_k, S_k ≥ 0   (the Floquet map, see guidance.py).

x̂ and the wave (p: amplitude, frequency; the phase is a state) come from the estimator (output
feedback) or, labelled as such, from the plant (state feedback). The NLP is built once per actuator and
configuration; everything that belongs to a run (ordered speed and heading, the wave, the Floquet line) is
a parameter, so one compiled solver serves every experiment. A failed solve is reported; the caller
(:class:`~prctl.mpc.controllers.NMPCController`) decides the fallback.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Literal

import casadi as ca
import numpy as np

from prctl._runtime.cache import compile_cache, jit_available
from prctl.errors import ConditionError
from prctl.plant.actuated_ship import ControlledShip

from .guidance import MU_TARGET, smooth_line

__all__ = ["NMPCConfig", "NMPC", "ControlStep", "StepStatus"]


@dataclass(kw_only=True, frozen=True)
class NMPCConfig:
    """NMPC settings. Defaults depend on the actuator (:meth:`for_kind`).

    ``max_plan_age``: after a failed solve the previous plan is used for at most this many samples (its
    later moves), each counted as a fallback; then the safe input.

    ``expand``: expand the NLP's MX graph into SX before IPOPT (the speed/heading kinds, whose RK4 steps
    evaluate the coefficient splines in U). Measured on exp 1172 (``benchmarks/bench_output_feedback.py``, 2
    cores): the constraint Jacobian costs 1.9 ms expanded against 6.6 ms as MX (interpreted), and the speed
    step's median fell from 82 ms (compiled MX) to 30-34 ms. An expanded NLP runs on CasADi's SX virtual
    machine and is never compiled, whatever ``compiled`` says: its C code is 17 MB and took gcc 8-9 min at -O1
    for a 12 % gain (speed: 34 → 30 ms). ``compiled`` applies to the other kinds' NLP.
    """

    Ts: float = 2.0
    N: int = 30
    h: float = 1.0
    phi_scale: float = np.radians(1.0)
    w_phidot: float = 1.0
    w_u: float = 1e-3
    w_du: float = 1e-3
    w_order: float = 0.0
    w_U: float = 0.05
    w_chi: float = 0.05
    w_slack: float = 2e3
    w_tank_slack: float = 2e4
    terminal_slack_factor: float = 5.0
    mu_target: float = MU_TARGET
    max_plan_age: int = 5
    max_iter: int = 100
    tol: float = 1e-4
    print_level: int = 0
    compiled: bool = True
    hessian: str = "gauss-newton"  # or "exact"
    expand: bool = False
    extra_opts: dict = field(default_factory=dict)

    @classmethod
    def for_kind(cls, kind: str, **kw) -> NMPCConfig:
        from prctl.plant.actuated_ship import ACTUATOR_KINDS

        k = ACTUATOR_KINDS[kind]
        if k.guided:
            # 60 s: the Floquet constraint guides the speed out of the tongue, the horizon need not see the exit;
            # N = 12, at most 40 IPOPT iterations and the expanded (SX) NLP keep the speed step's median below 50
            # ms on 2 cores. With a heading (two more states, the Nomoto model): N = 10 (50 s, five encounter
            # periods) — on exp 1172 (800 s, output feedback) the median step falls from 49-51 ms to 40-41 ms
            # (heading) and 47 to 32 ms (speed+heading), with the same outcomes (final roll amplitude 9.99 against
            # 9.93 deg, final heading 150.0 against 150.2 deg; recovery identical to 0.1 deg)
            base = dict(Ts=5.0, N=10 if k.heading else 12, max_iter=40, expand=True)
            if k.speed:
                # the engine order's rate: without it the order swings (total variation of U_c over the 13 resonant
                # experiments, median 89 m/s in 600 s of prevention, 39 in 400 s of recovery); w_order = 2 gives
                # 21 and 6 with the same outcomes (13/13, 12/13), no fallback (6 and 3 before); 10 gives 17 and 6
                base["w_order"] = 2.0
        else:
            base = dict(Ts=2.0, N=30)  # 60 s: three roll periods
        base.update(kw)
        return cls(**base)


StepStatus = Literal["ok", "fallback_shifted", "fallback_safe", "idle"]


@dataclass(kw_only=True, frozen=True)
class ControlStep:
    """What a controller did at one sample."""

    u: np.ndarray
    status: StepStatus
    solve_time: float  # [s]
    message: str = ""
    iterations: int = 0


class NMPC:
    """Build once per (model, config); :meth:`solve` each sample with the run's own parameters.

    Parameters
    ----------
    model : ControlledShip
        The controller's model (the paper's ship with the actuator), never the plant.
    config : NMPCConfig
    stability_grid : array, optional
        The U_eff grid [m/s] of the Floquet line (speed/heading kinds); the line's values are a parameter.
    """

    def __init__(self, model: ControlledShip, config: NMPCConfig | None = None, *,
                 stability_grid: np.ndarray | None = None):
        self.model = model
        self.cfg = cfg = config or NMPCConfig.for_kind(model.kind)
        nx, nu, npar, N = model.nx, model.nu, model.np, cfg.N
        guided = model.has_U or model.has_chi
        if guided and stability_grid is None:
            raise ConditionError("a speed/heading NMPC needs the U_eff grid of its Floquet map (stability_grid)")
        self.grid = np.asarray(stability_grid, float) if guided else np.zeros(0)
        ng = self.grid.size
        F = model.step_function(cfg.Ts, cfg.h, compiled=False, substeps=True)  # SX: derivatives generated once
        n_sub = int(round(cfg.Ts / cfg.h))
        X = ca.MX.sym("X", nx, N + 1)
        U = ca.MX.sym("U", nu, N)
        # slacks S >= 0: [tongue (speed/heading) | heading bound (heading) | tank limits (U-tank)], N each
        i_tongue, i_head = 0, (N if guided else 0)
        i_tank = i_head + (N if model.has_chi else 0)
        n_slack = i_tank + (N if model.actuator.u_tank else 0)
        S = ca.MX.sym("S", n_slack) if n_slack else ca.MX.zeros(0)
        P = ca.MX.sym("P", nx + npar + nu + 2 + ng)  # x0, p, u_prev, U_ord, chi_ord, Floquet line
        x0, p = P[:nx], P[nx : nx + npar]
        u_prev = P[nx + npar : nx + npar + nu]
        U_ord, chi_ord = P[nx + npar + nu], P[nx + npar + nu + 1]
        line = P[nx + npar + nu + 2 :]
        bounds = model.input_bounds()
        us = model.input_scale()
        w0 = model.model.roll_natural_frequency()
        Fm = F.map(N, "serial")
        Xn, Xsub = Fm(X[:, :N], U, ca.repmat(p, 1, N))
        g = [X[:, 0] - x0, ca.vec(X[:, 1:] - Xn)]
        lbg = [np.zeros(nx), np.zeros(nx * N)]
        ubg = [np.zeros(nx), np.zeros(nx * N)]
        J = 0
        lab = model.state_labels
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
        fin = np.flatnonzero(np.isfinite(rate))  # inputs with a rate bound
        du_scale = np.where(np.isfinite(rate), rate, us)
        for k in range(N):
            du = U[:, k] - (u_prev if k == 0 else U[:, k - 1])
            J += cfg.w_u * ca.sumsqr(U[:, k] / us)
            J += cfg.w_du * ca.sumsqr(du / du_scale)
            if iU is not None and cfg.w_order:
                J += cfg.w_order * du[model.input_labels.index("U_c")] ** 2
            if fin.size:
                g.append(du[fin.tolist()])
                lbg.append(-rate[fin])
                ubg.append(rate[fin])
            if iU is not None:  # keep the surge lag out of its saturation (the model's own limits)
                j = model.input_labels.index("U_c")
                sp = model.speed
                g.append((U[j, k] - X[iU, k]) / sp.T_U)
                lbg.append([-sp.a_dec])
                ubg.append([sp.a_acc])
            if ichi is not None:  # |χ − χ_ord| ≤ Δχ_max, soft: the yaw lag may carry the heading a little past it
                Sh = S[i_head + k]
                g.append(ca.vertcat(X[ichi, k + 1] - chi_ord - Sh, X[ichi, k + 1] - chi_ord + Sh))
                lbg.append([-np.inf, -model.heading.dchi_max])
                ubg.append([model.heading.dchi_max, np.inf])
                J += 0.1 * cfg.w_slack * Sh / np.radians(1.0)  # per degree past the bound
        if model.actuator.u_tank:  # the tank angle, duct speed and pump power along every interval
            t = model.utank
            sub = Xsub  # nx x (N * n_sub), the states after each RK4 substep
            tau, taud = sub[7, :], sub[8, :]
            u_rep = ca.repmat(U[0, :], n_sub, 1)  # the input held over the substeps of its interval
            u_rep = ca.reshape(u_rep, 1, N * n_sub)
            # soft, in units of each limit: |τ|/τ_max, |τ'|/τ'_max, |u_p τ'|/P_max ≤ 1 + S_k over interval k; where
            # the roll drives the fluid beyond what the pump can hold (|φ| ≳ τ_max at A_w = 3.5 m) the OCP
            # stays feasible and the least excess is chosen, instead of a failed solve and a passive tank
            s_rep = ca.reshape(ca.repmat(S[i_tank : i_tank + N].T, n_sub, 1), 1, N * n_sub)
            for expr, b in ((tau, t.tau_max), (taud, t.tau_dot_max), (u_rep * taud, t.pump_power_max)):
                g.append(ca.vec(expr / b - s_rep))
                lbg.append(-np.inf * np.ones(N * n_sub))
                ubg.append(np.ones(N * n_sub))
                g.append(ca.vec(expr / b + s_rep))
                lbg.append(-np.ones(N * n_sub))
                ubg.append(np.inf * np.ones(N * n_sub))
            J += cfg.w_tank_slack * ca.sum1(S[i_tank : i_tank + N])
        if guided:
            self.log_mu_target = float(np.log(cfg.mu_target))
            for k in range(1, N + 1):
                Uk = X[iU, k] if iU is not None else U_ord
                chik = X[ichi, k] if ichi is not None else chi_ord
                Ueff = -Uk * ca.cos(chik)
                g.append(smooth_line(Ueff, self.grid, line) - S[i_tongue + k - 1])
                lbg.append([-np.inf])
                ubg.append([self.log_mu_target])
                J += cfg.w_slack * (1 + (cfg.terminal_slack_factor - 1) * (k == N)) * S[i_tongue + k - 1]
        w = ca.vertcat(ca.vec(X), ca.vec(U), S)
        lbx_X = -np.inf * np.ones((nx, N + 1))
        ubx_X = np.inf * np.ones((nx, N + 1))
        if iU is not None:
            lbx_X[iU, 1:], ubx_X[iU, 1:] = model.speed.U_min, model.speed.U_max
        self.lbx = np.concatenate([lbx_X.ravel(order="F"), np.tile(bounds.lower, N), np.zeros(n_slack)])
        self.ubx = np.concatenate([ubx_X.ravel(order="F"), np.tile(bounds.upper, N), np.full(n_slack, np.inf)])
        self.lbg = np.concatenate([np.ravel(v) for v in lbg])
        self.ubg = np.concatenate([np.ravel(v) for v in ubg])
        opts = {"ipopt.print_level": cfg.print_level, "print_time": False, "ipopt.sb": "yes",
                "ipopt.max_iter": cfg.max_iter, "ipopt.tol": cfg.tol, "ipopt.acceptable_tol": 1e-2,
                "ipopt.acceptable_iter": 3, "ipopt.warm_start_init_point": "yes",
                "ipopt.mu_init": 1e-3, "ipopt.warm_start_bound_push": 1e-6, "ipopt.warm_start_mult_bound_push": 1e-6,
                "ipopt.nlp_scaling_method": "gradient-based", "error_on_fail": False,
                "show_eval_warnings": False}  # IPOPT backtracks from trial points where the model overflows
        if cfg.expand:
            opts["expand"] = True
        opts.update(cfg.extra_opts)
        nlp = {"x": w, "f": J, "g": ca.vertcat(*g), "p": P}
        if cfg.hessian == "gauss-newton":
            # The cost is a sum of squares of *linear* functions of w (plus linear slack terms), so its Hessian
            # is constant; the Gauss-Newton Lagrangian Hessian keeps it and drops the curvature of the
            # constraints (as in acados' GN-SQP). Far cheaper than the exact Hessian through the RK4 chains.
            lam_f = ca.MX.sym("lam_f")
            lam_g = ca.MX.sym("lam_g", nlp["g"].numel())
            Hc = ca.hessian(J, w)[0]
            opts["hess_lag"] = ca.Function("hess_gn", [w, P, lam_f, lam_g], [ca.triu(lam_f * Hc)],
                                           ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
        self._so = None
        if cfg.compiled and not cfg.expand and jit_available():
            # the NLP's functions and derivatives from the persistent compile cache; on a cold cache the
            # interpreted solver runs while a background compiler fills the cache, and reset() switches to
            # the compiled one between runs (never within a run, so a run is solved by one solver throughout)
            self.solver, self.compiled, so = compile_cache().nlpsol_or_build("nmpc", "ipopt", nlp, opts,
                                                                             flags=("-O1",))
            self._so, self._opts = (None if self.compiled else so), opts
        else:
            self.solver, self.compiled = ca.nlpsol("nmpc", "ipopt", nlp, opts), False
        self.nx, self.nu, self.N, self.guided, self.n_slack = nx, nu, N, guided, n_slack
        self.bounds = bounds
        self._F = model.step_function(cfg.Ts, cfg.h, compiled=False)
        self.reset()

    def reset(self):
        """Forget the warm start (after a failed solve, or before a new run); never changes the solver."""
        self._w = self._lam_x = self._lam_g = None

    def start_run(self):
        """Before a new closed-loop run: forget the warm start and switch to the compiled solver if its build
        has finished since (between runs only, so that one run is solved by one solver throughout)."""
        self.reset()
        if getattr(self, "_so", None) is not None and self._so.exists():
            try:
                self.solver = compile_cache().load_nlpsol("nmpc", "ipopt", self._so, self._opts)
                self.compiled = True
            except RuntimeError:
                pass  # still being written or unloadable: stay interpreted
            self._so = None

    def _unpack(self, w):
        nx, nu, N = self.nx, self.nu, self.N
        Xs = w[: nx * (N + 1)].reshape((nx, N + 1), order="F")
        Us = w[nx * (N + 1) : nx * (N + 1) + nu * N].reshape((nu, N), order="F")
        return Xs, Us

    def _initial_guess(self, x0, p, u_prev):
        """Shift the previous solution one interval; on the first call roll out u_prev through the model."""
        ns = self.n_slack
        if self._w is not None:
            Xs, Us = self._unpack(self._w)
            Xs = np.concatenate([Xs[:, 1:], Xs[:, -1:]], axis=1)
            Us = np.concatenate([Us[:, 1:], Us[:, -1:]], axis=1)
            Xs[:, 0] = x0
            Ss = self._w[len(self._w) - ns :] if ns else np.zeros(0)
            return np.concatenate([Xs.ravel(order="F"), Us.ravel(order="F"), Ss])
        Xs = [x0]
        for _ in range(self.N):
            Xs.append(np.array(self._F(Xs[-1], u_prev, p)).ravel())
        return np.concatenate([np.array(Xs).T.ravel(order="F"), np.tile(u_prev, self.N), np.ones(ns)])

    def solve(self, x: np.ndarray, p: np.ndarray, u_prev: np.ndarray, *, U_ord: float, chi_ord: float,
              line: np.ndarray | None = None) -> tuple[bool, np.ndarray | None, float, str, int]:
        """Solve the OCP from state ``x``: (success, plan (nu × N) or None, solve time [s], message, iterations)."""
        line = np.zeros(0) if line is None else np.asarray(line, float)
        if line.size != self.grid.size:
            raise ConditionError(f"the Floquet line has {line.size} values, the NLP expects {self.grid.size}")
        P = np.concatenate([x, p, u_prev, [U_ord, chi_ord], line])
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
        if not ok:
            self.reset()
            return False, None, dt, msg, iters
        w = np.array(sol["x"]).ravel()
        self._w, self._lam_x, self._lam_g = w, np.array(sol["lam_x"]).ravel(), np.array(sol["lam_g"]).ravel()
        _, Us = self._unpack(w)
        return True, Us, dt, msg, iters
