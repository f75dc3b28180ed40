"""Floquet stability of the upright ship about its periodic heave-pitch response.

With φ = φ̇ = 0 the roll equation is satisfied identically (the model is odd in roll), so the heave-pitch
("primary") system alone is forced with period T = 2π/ω_e. Its periodic orbit is found by Newton
shooting on x(T) − x(0) with the CasADi monodromy as Jacobian; the monodromy of the full 6-state
variational equation about it gives the Floquet multipliers. At φ = 0 the Jacobian is block diagonal,
so the heave-pitch multipliers (damped, |μ| < 1) and the two roll multipliers (the Hill equation of
parametric roll) separate; the verdict is taken over all six.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from prctl._runtime.threads import batch_threads
from prctl.model.third_order import Condition, ShipModel
from prctl.simulation.integrators import jit_function
from prctl.stability.floquet import PeriodMap, Verdict, classify, floquet_multipliers

__all__ = ["FloquetResult", "ship_period_map", "ship_floquet", "ship_floquet_batch"]

_HP = [0, 2, 3, 5]  # heave-pitch states z, theta, z_dot, theta_dot
_N_NEWTON = 8


@dataclass(kw_only=True, frozen=True)
class FloquetResult:
    """Floquet analysis of one condition.

    Attributes
    ----------
    condition : Condition
    tuning : float
        ω_e / ω_0 [-].
    period : float
        T = 2π/ω_e [s].
    orbit_x0 : numpy.ndarray
        State [z, φ, θ, ż, φ̇, θ̇] of the periodic orbit at ψ = 0 (φ = φ̇ = 0).
    residual : float
        ‖x(T) − x(0)‖∞ of the heave-pitch states at the returned orbit (SI).
    monodromy : numpy.ndarray
        6 × 6 monodromy matrix.
    multipliers : numpy.ndarray
        Its eigenvalues, by decreasing modulus.
    verdict : Verdict
    liouville_error : float
        |det M − exp(∫ tr A dt)| / exp(∫ tr A dt).
    extrapolated : bool
    status : str
        ``"ok"`` or ``"not_converged"`` (residual above tolerance; the verdict is then unreliable).
    """

    condition: Condition
    tuning: float
    period: float
    orbit_x0: np.ndarray
    residual: float
    monodromy: np.ndarray
    multipliers: np.ndarray
    verdict: Verdict
    liouville_error: float
    extrapolated: bool
    status: str

    @property
    def max_abs_multiplier(self) -> float:
        return self.verdict.max_abs

    @property
    def unstable(self) -> bool:
        return self.verdict.unstable

    @property
    def roll_multipliers(self) -> np.ndarray:
        """The two multipliers of the roll block (φ, φ̇)."""
        return np.linalg.eigvals(self.monodromy[np.ix_([1, 4], [1, 4])])


def _phase_last(model: ShipModel) -> ca.Function:
    x = ca.SX.sym("x", 7)
    p = ca.SX.sym("p", model.f.size1_in(2))
    return ca.Function("ship", [x, p], [model.f(x, 0.0, p)])


def ship_period_map(model: ShipModel, *, method: str = "rk4", n_steps: int = 96) -> PeriodMap:
    """The (cached) one-period map of the ship with its 6 × 6 monodromy."""
    key = ("period_map", method, n_steps)
    return model.functions.get(key, lambda: PeriodMap(_phase_last(model), method=method, n_steps=n_steps))


def _newton_function(pm: PeriodMap) -> ca.Function:
    """MX Function p -> (x0 orbit, M, trace integral, residual), 8 Newton steps from rest, then monodromy."""
    P = ca.MX.sym("p", pm.npar)
    T = 2 * np.pi / P[pm.npar - 1]
    y = ca.MX.zeros(4)
    sel = ca.DM.zeros(7, 4)
    for j, i in enumerate(_HP):
        sel[i, j] = 1
    for _ in range(_N_NEWTON):
        xT, M, _ = pm.graph(ca.mtimes(sel, y), P, T)
        G = xT[_HP] - y
        J = M[_HP, _HP] - ca.DM.eye(4)
        y = y - ca.solve(J, G)
    xT, M, q = pm.graph(ca.mtimes(sel, y), P, T)
    res = ca.mmax(ca.fabs(xT[_HP] - y))
    return ca.Function("newton", [P], [ca.mtimes(sel, y)[:6], M, q, res])


def _results(model, conds, params, X, Ms, qs, res, tol):
    w0 = model.roll_natural_frequency()
    out = []
    for i, c in enumerate(conds):
        T = 2 * np.pi / c.omega_e
        M = Ms[i]
        mu = floquet_multipliers(M)
        ref = np.exp(qs[i])
        liou = abs(np.linalg.det(M) - ref) / ref
        out.append(FloquetResult(
            condition=c, tuning=c.omega_e / w0, period=T, orbit_x0=X[i], residual=float(res[i]), monodromy=M,
            multipliers=mu, verdict=classify(mu, T), liouville_error=float(liou), extrapolated=params[i][1],
            status="ok" if res[i] <= tol else "not_converged",
        ))  # fmt: skip
    return out


def ship_floquet_batch(
    model: ShipModel,
    conditions: Sequence[Condition],
    *,
    method: str = "rk4",
    n_steps: int = 96,
    tol: float = 1e-8,
    extrapolate: bool = False,
    threads: int | None = None,
) -> list[FloquetResult]:
    """Floquet analysis of many conditions in one compiled call (RK4) or a loop of CVODES solves.

    Parameters
    ----------
    method : {"rk4", "cvodes"}
        ``"rk4"``: ``n_steps`` RK4 steps per period, the monodromy is the exact Jacobian of that map
        (converges as (T/n_steps)⁴); ``"cvodes"``: forward sensitivities at rtol 1e-12.
    tol : float
        Largest accepted shooting residual ‖x(T) − x(0)‖∞ [SI]; above it the status is "not_converged".
    threads : int, optional
        Worker threads for the batch (default: all cores).
    """

    conds = list(conditions)
    if not conds:
        return []
    params = model.parameters_many(conds, extrapolate=extrapolate)
    P = np.stack([p for p, _ in params], axis=1)
    pm = ship_period_map(model, method=method, n_steps=n_steps)
    key = ("newton", method, n_steps)
    newton = model.functions.get(key, lambda: _newton_function(pm))
    n = len(conds)
    if method == "rk4":
        nt = threads or batch_threads()
        fkey = ("newton_map", method, n_steps, n, nt)

        def build():
            # one condition's Newton map compiled once (model.functions), mapped over any number of conditions:
            # a grid of a new size does not compile again (the same C per condition, so the same numbers)
            one = model.functions.get(("newton_map", method, n_steps), lambda: _compiled_newton(newton))
            return one.map(n, "thread", nt) if n > 1 else one

        X, M, q, r = model.functions.get(fkey, build)(P)
        X = np.array(X).T
        Ms = np.array(M).reshape(6, n, 6).transpose(1, 0, 2)
        qs = np.array(q).ravel()
        rs = np.array(r).ravel()
    else:
        outs = [newton(P[:, i]) for i in range(n)]
        X = np.array([np.array(o[0]).ravel() for o in outs])
        Ms = np.array([np.array(o[1]) for o in outs])
        qs = np.array([float(o[2]) for o in outs])
        rs = np.array([float(o[3]) for o in outs])
    return _results(model, conds, params, X, Ms, qs, rs, tol)


def _compiled_newton(newton: ca.Function) -> ca.Function:
    """The Newton map of one condition, compiled (where a C compiler works)."""
    Pm = ca.MX.sym("P", newton.size1_in(0))
    return jit_function("newton_map", [Pm], list(newton(Pm)))


def ship_floquet(model: ShipModel, condition: Condition, *, method: str = "rk4", n_steps: int = 96,
                 tol: float = 1e-8, extrapolate: bool = False) -> FloquetResult:
    """Floquet analysis of one condition; options as :func:`ship_floquet_batch`."""
    return ship_floquet_batch(model, [condition], method=method, n_steps=n_steps, tol=tol,
                              extrapolate=extrapolate)[0]
