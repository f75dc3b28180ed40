"""Periodic orbits of periodically forced systems by shooting, and their pseudo-arclength continuation.

A system ẋ = f(x, t, p) forced with period T(p) (here T = 2π/ω_e) has k-periodic orbits x(t + kT) = x(t);
parametric roll is the k = 2 (subharmonic) orbit that branches from the upright k = 1 orbit at a flip
(period-doubling) point, where a Floquet multiplier of the upright orbit passes −1.

Shooting: G(x0, λ) = Φ_kT(x0; p(λ)) − x0 = 0, with Φ the RK4 map of ``n_steps`` steps per period (the same
discretisation as :mod:`prctl.stability.ship_floquet`, so flip points of the two agree to round-off) and its
exact Jacobians from CasADi: ∂Φ/∂x0 (the monodromy, whose eigenvalues are the orbit's Floquet multipliers)
and ∂Φ/∂p; dp/dλ by central differences of the (cheap) parameter map.

Continuation (Keller's pseudo-arclength): in scaled variables y = (x0/s_x, λ/s_λ), the tangent t spans the
null space of [G_x, G_λ]; predictor y + Δs t, corrector Newton on [G(y); t·(y − y_pred)] = 0. Step
length adapts to the Newton iterations; a fold (limit point) is where t_λ changes sign. The corrector is
written here on CasADi's Jacobians rather than taken from pacopy: pacopy (Euler-Newton with a
``jacobian_solver`` callback) would need the same Jacobian, scaling and stopping callbacks, and its
natural-parameter/arclength loop is ~60 lines here, with fold detection and the monodromy that pacopy
does not provide.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from prctl.errors import PrctlError

__all__ = ["ArclengthSettings", "ShootingMap", "OrbitPoint", "Branch", "newton_orbit", "continue_orbit"]


class ShootingMap:
    """Φ_kT and its Jacobians for ẋ = f(x, t, p) with forcing period ``period(p)`` (CasADi expression).

    Parameters
    ----------
    rhs : callable
        ``rhs(x, t, p) -> ẋ`` on CasADi SX symbols.
    n_x, n_p : int
        Sizes of the state and the parameter vector.
    period : callable
        ``period(p) -> T`` on a CasADi SX symbol.
    k : int
        Orbit period in forcing periods (2 for parametric roll).
    n_steps : int
        RK4 steps per forcing period.
    """

    def __init__(self, rhs: Callable, n_x: int, n_p: int, period: Callable, *, k: int = 2, n_steps: int = 96):
        x = ca.SX.sym("x", n_x)
        t = ca.SX.sym("t")
        p = ca.SX.sym("p", n_p)
        h = period(p) / n_steps

        def f(xx, tt):
            return rhs(xx, tt, p)

        k1 = f(x, t)
        k2 = f(x + h / 2 * k1, t + h / 2)
        k3 = f(x + h / 2 * k2, t + h / 2)
        k4 = f(x + h * k3, t + h)
        xt = ca.vertcat(x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), t + h)
        step = ca.Function("step", [ca.vertcat(x, t), p], [xt])
        n = k * n_steps
        acc = step.mapaccum("acc", n, [0], [0])
        X0 = ca.MX.sym("X0", n_x)
        P = ca.MX.sym("P", n_p)
        traj = acc(ca.vertcat(X0, 0), ca.repmat(P, 1, n))
        xf = traj[:n_x, -1]
        self.n_x, self.n_p, self.k, self.n_steps = n_x, n_p, k, n_steps
        #: (x0, p) -> (x(kT), ∂x(kT)/∂x0, ∂x(kT)/∂p, trajectory (n_x, k n_steps))
        self.fun = ca.Function("shoot", [X0, P], [xf, ca.jacobian(xf, X0), ca.jacobian(xf, P), traj[:n_x, :]])

    def __call__(self, x0, p):
        xf, J, Jp, tr = self.fun(x0, p)
        return np.array(xf).ravel(), np.array(J), np.array(Jp), np.array(tr)


@dataclass(kw_only=True, frozen=True)
class OrbitPoint:
    """One orbit on a branch.

    Attributes
    ----------
    lam : float
        Continuation parameter (U [m/s], ω [rad/s] or A_w [m]).
    x0 : numpy.ndarray
        State at t = 0 (ψ = 0).
    amplitude : numpy.ndarray
        max |x_i| over the orbit (each state, SI).
    multipliers : numpy.ndarray
        Floquet multipliers of the k-periodic orbit, by decreasing modulus.
    stable : bool
        max |μ| < 1.
    residual : float
        ‖G‖∞ at the accepted point.
    """

    lam: float
    x0: np.ndarray
    amplitude: np.ndarray
    multipliers: np.ndarray
    stable: bool
    residual: float

    @property
    def max_abs_multiplier(self) -> float:
        return float(np.max(np.abs(self.multipliers)))


@dataclass(frozen=True)
class Branch:
    """A continued branch: points in continuation order, folds (indices where dλ/ds changes sign) and how the
    continuation ended (``"range"``, ``"trivial"`` (merged into the orbit x = 0 of the roll), ``"max_points"``,
    ``"not_converged"``)."""

    points: tuple
    folds: tuple
    end: str


def _point(sm: ShootingMap, x0, p, tol):
    xf, J, _, tr = sm(x0, p)
    mu = np.linalg.eigvals(J)
    mu = mu[np.argsort(-np.abs(mu))]
    return xf, J, tr, mu


def newton_orbit(sm: ShootingMap, x0, p, *, tol: float = 1e-10, max_iter: int = 30) -> tuple[np.ndarray, float]:
    """Newton on Φ(x0) − x0 = 0 at fixed parameters; returns (x0, residual)."""
    x = np.asarray(x0, float).copy()
    res = np.inf
    for _ in range(max_iter):
        xf, J, _, _ = sm(x, p)
        g = xf - x
        res = float(np.max(np.abs(g)))
        if res < tol:
            break
        x = x - np.linalg.solve(J - np.eye(sm.n_x), g)
    return x, res


@dataclass(frozen=True, kw_only=True)
class ArclengthSettings:
    """Step control of :func:`continue_orbit`: first step ``ds``, its bounds ``ds_min``/``ds_max`` (in scaled
    arclength), at most ``max_points`` points, corrector tolerance ``tol`` (scaled residual), the trivial-orbit
    threshold ``trivial_fraction`` and the central-difference step ``dlam`` of ∂p/∂λ."""

    ds: float = 0.02
    ds_min: float = 1e-5
    ds_max: float = 0.08
    max_points: int = 400
    tol: float = 1e-9
    trivial_fraction: float = 0.03
    dlam: float = 1e-6


def continue_orbit(sm: ShootingMap, params: Callable[[float], np.ndarray], x0, lam0: float, *,
                   lam_range: tuple[float, float], direction: int = 1, x_scale=None, lam_scale: float = 1.0,
                   trivial_state: int | None = None, settings: ArclengthSettings = ArclengthSettings()) -> Branch:
    """Pseudo-arclength continuation of the k-periodic orbit through (x0, lam0) in ``direction`` of λ.

    Parameters
    ----------
    params : callable
        λ -> parameter vector p.
    lam_range : (float, float)
        The continuation stops when λ leaves it.
    x_scale, lam_scale :
        Scales of the state and of λ (the arclength is measured in scaled variables).
    trivial_state : int, optional
        The continuation stops (``end="trivial"``) when the amplitude of this state falls below
        ``trivial_fraction`` of its largest value on the branch, or passes through a minimum below 20 % of it:
        the orbit has merged into the trivial one (x_i ≡ 0, e.g. the upright ship) at a flip point, where it
        could otherwise turn onto that branch or onto its mirror image.
    """
    st = settings
    ds, ds_min, ds_max, max_points, tol, trivial_fraction, dlam = (st.ds, st.ds_min, st.ds_max, st.max_points,
                                                                   st.tol, st.trivial_fraction, st.dlam)
    sx = np.ones(sm.n_x) if x_scale is None else np.asarray(x_scale, float)
    n = sm.n_x

    def G(y):
        x, lam = y[:n] * sx, y[n] * lam_scale
        p = params(lam)
        xf, J, Jp, tr = sm(x, p)
        dp = (params(lam + dlam) - params(lam - dlam)) / (2 * dlam)
        g = (xf - x) / sx
        Gx = (J - np.eye(n)) * sx[None, :] / sx[:, None]
        Gl = (Jp @ dp) * lam_scale / sx
        return g, np.column_stack([Gx, Gl]), J, tr

    p0 = params(lam0)
    x, res = newton_orbit(sm, x0, p0, tol=tol)
    if res > tol:
        raise PrctlError(f"no periodic orbit found at the start (residual {res:.2e})")
    y = np.r_[x / sx, lam0 / lam_scale]
    g, DG, J, tr = G(y)
    tan = np.linalg.svd(DG)[2][-1]
    if np.sign(tan[-1]) != np.sign(direction):
        tan = -tan
    pts, folds = [], []

    def record(y, J, tr, res):
        mu = np.linalg.eigvals(J)
        mu = mu[np.argsort(-np.abs(mu))]
        amp = np.max(np.abs(tr), axis=1)
        pts.append(OrbitPoint(lam=float(y[n] * lam_scale), x0=y[:n] * sx, amplitude=amp, multipliers=mu,
                              stable=bool(np.max(np.abs(mu)) < 1), residual=res))

    record(y, J, tr, float(np.max(np.abs(g * sx))))
    end = "max_points"
    while len(pts) < max_points:
        ok = False
        while ds >= ds_min:
            yp = y + ds * tan
            yc = yp.copy()
            for n_it in range(8):
                iters = n_it
                g, DG, J, tr = G(yc)
                F = np.r_[g, tan @ (yc - yp)]
                if np.max(np.abs(g * sx)) < tol and abs(F[-1]) < 1e-12:
                    ok = True
                    break
                A = np.vstack([DG, tan])
                try:
                    yc = yc - np.linalg.solve(A, F)
                except np.linalg.LinAlgError:
                    break
                if not np.all(np.isfinite(yc)):
                    break
            if ok:
                break
            ds /= 2
        if not ok:
            end = "not_converged"
            break
        new_tan = np.linalg.svd(DG)[2][-1]
        if new_tan @ tan < 0:
            new_tan = -new_tan
        if np.sign(new_tan[-1]) != np.sign(tan[-1]) and abs(tan[-1]) > 1e-12:
            folds.append(len(pts))  # the fold lies between the previous and this point
        y, tan = yc, new_tan
        record(y, J, tr, float(np.max(np.abs(g * sx))))
        ds = min(ds_max, ds * (1.5 if iters <= 2 else (1.0 if iters <= 4 else 0.6)))
        lam = y[n] * lam_scale
        if not lam_range[0] <= lam <= lam_range[1]:
            end = "range"
            break
        if trivial_state is not None:
            a = [q.amplitude[trivial_state] for q in pts]
            top = max(a)
            if a[-1] < trivial_fraction * top:
                end = "trivial"
                break
            if len(a) >= 3 and a[-2] < 0.2 * top and a[-2] < a[-3] and a[-1] > a[-2]:
                # through the flip onto the mirrored orbit (φ -> −φ half a period later): stop at the minimum
                pts.pop()
                end = "trivial"
                break
    return Branch(tuple(pts), tuple(folds), end)
