"""Floquet analysis of periodic orbits of phase-last autonomous systems.

A *phase-last* system is ẋ = f(x, p) whose last state is a phase advancing at a constant rate (the ship's
encounter phase ψ, ψ̇ = ω_e; the Mathieu equation's τ, τ̇ = 1), so that one period T is known from p.

* :class:`PeriodMap`: the state after one period and its Jacobian (the monodromy matrix) in one call.
  ``method="rk4"`` integrates the variational equation Φ̇ = (∂f/∂x) Φ together with the state by the
  same RK4 scheme, which gives *exactly* the Jacobian of the discrete RK4 map (no finite differences);
  ``method="cvodes"`` uses SUNDIALS forward sensitivities at the given tolerance. Both also integrate
  ∫ tr(∂f/∂x) dt for Liouville's check det M = exp(∫ tr A dt).
* :func:`floquet_multipliers`, :func:`classify`: multipliers, exponents and a verdict.
* :func:`hill_monodromy`: the same machinery on x'' + c x' + (δ + ε cos τ) x = 0, the test oracle.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from prctl.simulation.integrators import jit_function

__all__ = ["PeriodMap", "floquet_multipliers", "classify", "hill_system", "hill_monodromy", "HillMap", "Verdict"]


class PeriodMap:
    """x(T) and the monodromy of the first ``n`` states over one period of a phase-last system.

    Parameters
    ----------
    f : casadi.Function
        ``f(x, p) -> ẋ`` with x of size n + 1 (phase last).
    method : {"rk4", "cvodes"}
    n_steps : int
        RK4 steps per period.
    rtol, atol : float
        CVODES tolerances.

    Notes
    -----
    Calling ``pm(x0, p, T)`` returns ``(xT, M, trace_integral)`` as NumPy arrays, with x0 of size n + 1.
    :attr:`graph` is the symbolic CasADi Function for use in larger graphs; :attr:`fun` its compiled twin.
    """

    def __init__(self, f: ca.Function, *, method: str = "rk4", n_steps: int = 96, rtol: float = 1e-12,
                 atol: float = 1e-14, compiled: bool = True):
        nx = f.size1_in(0)
        n = nx - 1
        npar = f.size1_in(1)
        x = ca.SX.sym("x", nx)
        p = ca.SX.sym("p", npar)
        Phi = ca.SX.sym("Phi", n, n)
        xdot = f(x, p)
        A = ca.jacobian(xdot[:n], x[:n])
        aug = ca.vertcat(xdot, ca.vec(A @ Phi), ca.trace(A))  # state, sensitivity, Liouville quadrature
        za = ca.vertcat(x, ca.vec(Phi), ca.SX.sym("q"))
        g = ca.Function("g", [za, p], [ca.substitute(aug, Phi, ca.reshape(za[nx : nx + n * n], n, n))])
        self.n, self.nx, self.npar, self.method = n, nx, npar, method
        X0 = ca.MX.sym("x0", nx)
        P = ca.MX.sym("p", npar)
        T = ca.MX.sym("T")
        z0 = ca.vertcat(X0, ca.vec(ca.DM.eye(n)), 0)
        if method == "rk4":
            zs = ca.SX.sym("z", za.numel())
            ps = ca.SX.sym("p", npar)
            hs = ca.SX.sym("h")
            k1 = g(zs, ps)
            k2 = g(zs + hs / 2 * k1, ps)
            k3 = g(zs + hs / 2 * k2, ps)
            k4 = g(zs + hs * k3, ps)
            step = ca.Function("step", [zs, ps, hs], [zs + hs / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
            acc = step.fold(n_steps)
            zT = acc(z0, P, T / n_steps)
        elif method == "cvodes":
            # time scaled to [0, 1]: dz/ds = T g(z)
            zs = ca.SX.sym("z", za.numel())
            ps = ca.SX.sym("pT", npar + 1)
            I = ca.integrator("I", "cvodes", {"x": zs, "p": ps, "ode": ps[npar] * g(zs, ps[:npar])}, 0.0, 1.0,
                              {"abstol": atol, "reltol": rtol, "max_num_steps": 200000})
            zT = I(x0=z0, p=ca.vertcat(P, T))["xf"]
        else:
            raise ValueError(f"unknown method {method!r}; choose 'rk4' or 'cvodes'")
        xT = zT[:nx]
        M = ca.reshape(zT[nx : nx + n * n], n, n)
        q = zT[nx + n * n]
        #: the symbolic period map, for use inside larger graphs (e.g. Newton shooting)
        self.graph = ca.Function("period_map", [X0, P, T], [xT, M, q])
        self.fun = jit_function("period_map", [X0, P, T], [xT, M, q], compiled=compiled and method == "rk4")

    def __call__(self, x0, p, T):
        xT, M, q = self.fun(x0, p, T)
        return np.array(xT).ravel(), np.array(M), float(q)


def floquet_multipliers(M: np.ndarray) -> np.ndarray:
    """Eigenvalues of the monodromy matrix, sorted by decreasing modulus."""
    mu = np.linalg.eigvals(M)
    return mu[np.argsort(-np.abs(mu), kind="stable")]


@dataclass(kw_only=True, frozen=True)
class Verdict:
    """Stability of a periodic orbit from its Floquet multipliers.

    Attributes
    ----------
    unstable : bool
        max |μ| > 1.
    kind : str
        ``"stable"``, ``"flip"`` (dominant μ real and negative, crossing −1: period-2T response, the
        principal parametric resonance), ``"fold"`` (real positive, crossing +1: period-T) or
        ``"torus"`` (complex pair crossing the unit circle).
    max_abs : float
        Largest |μ|.
    exponent : float
        ln(max |μ|) / T [1/s], the growth (> 0) or decay rate of the least stable mode.
    """

    unstable: bool
    kind: str
    max_abs: float
    exponent: float


def classify(mu: np.ndarray, T: float, *, imag_tol: float = 1e-7) -> Verdict:
    mu = np.asarray(mu)
    k = int(np.argmax(np.abs(mu)))
    m = mu[k]
    a = float(abs(m))
    if a <= 1.0:
        kind = "stable"
    elif abs(m.imag) > imag_tol * max(1.0, a):
        kind = "torus"
    else:
        kind = "flip" if m.real < 0 else "fold"
    return Verdict(unstable=a > 1.0, kind=kind, max_abs=a, exponent=float(np.log(a) / T))


def hill_system() -> ca.Function:
    """x'' + c x' + (δ + ε cos τ) x = 0 as a phase-last system: x = [x, x', τ], p = [δ, ε, c], T = 2π."""
    x = ca.SX.sym("x", 3)
    p = ca.SX.sym("p", 3)
    d, e, c = p[0], p[1], p[2]
    return ca.Function("hill", [x, p], [ca.vertcat(x[1], -c * x[1] - (d + e * ca.cos(x[2])) * x[0], 1)])


class HillMap:
    """The monodromy over τ ∈ [0, 2π] of x'' + c x' + (δ + ε cos τ) x = 0, built once and called per (δ, ε, c)."""

    def __init__(self, *, method: str = "rk4", n_steps: int = 1000, rtol: float = 1e-12):
        self.period_map = PeriodMap(hill_system(), method=method, n_steps=n_steps, rtol=rtol, atol=rtol * 1e-3)

    def __call__(self, delta: float, eps: float, c: float = 0.0) -> tuple[np.ndarray, float]:
        """(monodromy matrix, ∫ tr A dτ (= −2πc))."""
        _, M, q = self.period_map(np.zeros(3), [delta, eps, c], 2 * np.pi)
        return M, q


def hill_monodromy(delta: float, eps: float, c: float = 0.0, *, method: str = "rk4", n_steps: int = 1000,
                   rtol: float = 1e-12) -> tuple[np.ndarray, float]:
    """Monodromy matrix over τ ∈ [0, 2π] of x'' + c x' + (δ + ε cos τ) x = 0 and ∫ tr A dτ (= −2πc).
    Builds the map on each call; a :class:`HillMap` reuses it."""
    return HillMap(method=method, n_steps=n_steps, rtol=rtol)(delta, eps, c)
