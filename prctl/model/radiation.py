"""Radiation forces by Cummins' equation: identification of the retardation kernels from BEM tables.

The radiation force of the heave-roll-pitch modes ``s = [z, φ, θ]`` in the time domain is (Cummins 1962;
Ogilvie 1964)::

    τ_rad = −A∞ s̈ − μ,      μ(t) = ∫₀ᵗ K(t − τ) ṡ(τ) dτ,      K(t) = (2/π) ∫₀^∞ B(ω) cos(ωt) dω,

and in the frequency domain ``K(jω) = B(ω) + jω (A(ω) − A∞)``. This module identifies, from the added mass
``A(ω)`` and damping ``B(ω)`` of a BEM table, ``A∞`` and a strictly proper rational approximation
``K_ij(s) ≈ P_ij(s)/Q_ij(s)`` of every non-zero entry (relative degree 1, a zero at ``s = 0``), following
Perez & Fossen (2009), *A Matlab toolbox for parametric identification of radiation-force models of ships and
offshore structures*, Modeling, Identification and Control 30(1), 1-15. The convolution is then the linear
state-space model::

    ξ̇ = Ar ξ + Br ṡ,      μ = Cr ξ,

block-diagonal in the fitted entries, which another module puts into the CasADi ODE of the hull
(:meth:`RadiationModel.matrices`).

Fit error (used for the order selection and reported per entry), over the frequencies used in the fit::

    error_B = max_ω |B_fit − B| / max_ω |B|,        error_A = max_ω |A_fit − A| / max_ω |A|,

with ``A_fit = A∞ + Im K_fit(jω)/ω``, ``B_fit = Re K_fit(jω)``. The normalisation is the entry's peak
magnitude over the grid, not the pointwise value, so it stays meaningful for entries that cross zero (the
heave-pitch couplings). ``error_A_memory = max |A_fit − A| / max |A − A∞|`` (the error relative to the
frequency-dependent part only) is reported as well, for information.

BEM tables have spurious points (irregular frequencies, panels too coarse for the shortest waves; in the S175
table at 1.52-1.8 rad/s). A point that deviates by more than ``outlier_tol`` (5 %) of the entry's peak from
the quadratic through its four nearest neighbours (:func:`find_outliers`) is excluded from the fit, from
``A∞`` and from the error, and *listed* in the result (:attr:`EntryFit.excluded_omega`); nothing is dropped
silently.

All quantities are SI: ω in rad/s, t in s; added mass kg, kg m, kg m²; damping kg/s, kg m/s, kg m²/s;
``K(t)`` in kg/s², kg m/s², kg m²/s². Index 0, 1, 2 is heave, roll, pitch (seakeeping labels 3, 4, 5); the
matrices are ``[influenced, radiating]`` as in the BEM table, so ``μ_i = Σ_j K_ij * ṡ_j``.

The fit is of the table's zero-speed coefficients; the forward-speed terms (Salvesen, Tuck & Faltinsen 1970) are
added in the time domain from the fitted heave kernel by the hull model
(:meth:`prctl.model.hull_model.HullModel.speed_forces`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import integrate, linalg, optimize
from scipy.interpolate import PchipInterpolator

from prctl.errors import DataError

__all__ = [
    "DOFS",
    "DEFAULT_ENTRIES",
    "EntryFit",
    "PassivityReport",
    "RadiationModel",
    "estimate_A_inf",
    "find_outliers",
    "fit_entry",
    "fit_radiation",
    "retardation_function",
    "to_casadi",
]

#: Names of the modes, in the order of the matrices' indices.
DOFS: tuple[str, ...] = ("heave", "roll", "pitch")
#: Entries (influenced, radiating) fitted by default: 33, 35, 53, 55, 44. Roll is decoupled from heave and
#: pitch by port-starboard symmetry.
DEFAULT_ENTRIES: tuple[tuple[int, int], ...] = ((0, 0), (0, 2), (2, 0), (2, 2), (1, 1))
_LABEL = {0: "3", 1: "4", 2: "5"}


def _label(i: int, j: int) -> str:
    return _LABEL[i] + _LABEL[j]


# ---------------------------------------------------------------------------------------------------------
# direct transforms with a high-frequency tail


def _as_grid(omega, *arrays):
    w = np.asarray(omega, dtype=float)
    if w.ndim != 1 or w.size < 4:
        raise DataError(f"omega must be a 1-D grid of at least 4 frequencies, got shape {w.shape}")
    if not np.all(np.isfinite(w)) or np.any(w <= 0) or np.any(np.diff(w) <= 0):
        raise DataError("omega must be finite, positive and strictly increasing (rad/s)")
    out = []
    for a in arrays:
        a = np.asarray(a, dtype=float)
        if a.shape[0] != w.size:
            raise DataError(f"coefficient table has {a.shape[0]} frequencies, omega has {w.size}")
        if not np.all(np.isfinite(a)):
            raise DataError("coefficient table contains NaN or inf")
        out.append(a)
    return (w, *out)


def _tail_coefficient(omega: np.ndarray, B: np.ndarray, power: float, points: int) -> float:
    """``c`` of the tail ``B(ω) ≈ c ω^-power`` beyond the grid, least squares over the last ``points``."""
    w, b = omega[-points:], B[-points:]
    g = w ** (-power)
    return float(g @ b / (g @ g))


def _b_interpolant(omega: np.ndarray, B: np.ndarray):
    """Shape-preserving cubic (PCHIP) through ``(0, 0)`` and the table: ``B(0) = 0``."""
    return PchipInterpolator(np.concatenate([[0.0], omega]), np.concatenate([[0.0], B]), extrapolate=False)


def retardation_function(omega, B, t, *, tail: float | None = 3.0, tail_points: int = 3, d_omega=None):
    """Retardation function ``K(t) = (2/π) ∫₀^∞ B(ω) cos(ωt) dω`` by direct transform.

    Parameters
    ----------
    omega : (n,) array_like
        Frequency grid of the table, rad/s, increasing and positive.
    B : (n,) or (n, ...) array_like
        Radiation damping on the grid (kg/s, kg m/s or kg m²/s), one entry or a stack of entries.
    t : array_like
        Times, s (``t ≥ 0``).
    tail : float or None, keyword-only
        Exponent ``p`` of the high-frequency tail ``B(ω) = c ω^-p`` for ``ω > omega[-1]`` (``c`` fitted to the
        last ``tail_points`` points); ``None``: ``B = 0`` beyond the grid. Default 3, between the ``ω^-2``
        decay of a rational model of relative degree one and the faster decay of the 3-D BEM data.
    tail_points : int, keyword-only
        Number of table points the tail coefficient is fitted to.
    d_omega : float, optional, keyword-only
        Step of the refined grid, rad/s; default such that ``d_omega · max(t) ≤ 0.05``.

    Returns
    -------
    numpy.ndarray
        ``K(t)`` with shape ``t.shape + B.shape[1:]``, in the units of B per second.

    Notes
    -----
    Between 0 and ``omega[-1]``: trapezoid rule on a refined grid of a PCHIP interpolant through
    ``B(0) = 0`` and the table; beyond: the tail integrated exactly by QUADPACK's Fourier integral (QAWF).
    """
    w, Bt = _as_grid(omega, B)
    t = np.asarray(t, dtype=float)
    if np.any(t < 0):
        raise DataError("retardation_function: t must be ≥ 0 s")
    flat = Bt.reshape(w.size, -1)
    tmax = float(np.max(t)) if t.size else 0.0
    dw = d_omega if d_omega is not None else min(0.002, 0.05 / max(tmax, 1e-9))
    n = int(np.ceil(w[-1] / dw)) + 1
    wf = np.linspace(0.0, w[-1], n)
    tt = t.reshape(-1)
    out = np.empty((tt.size, flat.shape[1]))
    cos = np.cos(np.outer(tt, wf))  # (nt, n)
    for k in range(flat.shape[1]):
        bf = _b_interpolant(w, flat[:, k])(wf)
        out[:, k] = integrate.trapezoid(cos * bf, wf, axis=1)
        if tail is not None:
            c = _tail_coefficient(w, flat[:, k], tail, tail_points)
            for m, tm in enumerate(tt):
                if tm == 0.0:
                    out[m, k] += c * w[-1] ** (1 - tail) / (tail - 1)
                else:
                    # unit coefficient inside QUADPACK (its absolute tolerance), c outside
                    out[m, k] += c * integrate.quad(lambda x: x ** (-tail), w[-1], np.inf, weight="cos",
                                                    wvar=tm, limlst=200)[0]
    return (2.0 / np.pi * out).reshape(t.shape + Bt.shape[1:])


def _kramers_kronig(omega: np.ndarray, B: np.ndarray, tail: float | None, tail_points: int) -> np.ndarray:
    """``A(ω_k) − A∞ = (2/π) ∫₀^∞ (B(x) − B(ω_k)) / (x² − ω_k²) dx`` at the grid points.

    This is Ogilvie's relation ``A(ω) = A∞ − (1/ω) ∫₀^∞ K(t) sin(ωt) dt`` with ``K`` the transform of ``B``,
    evaluated in the frequency domain (no truncation of ``K(t)``); ``PV ∫₀^∞ dx/(x² − ω²) = 0`` removes the
    singularity.
    """
    interp = _b_interpolant(omega, B)
    n = 40000
    edges = np.linspace(0.0, omega[-1], n + 1)
    x = 0.5 * (edges[1:] + edges[:-1])  # midpoint rule: never exactly on a grid point
    dx = edges[1] - edges[0]
    bx = interp(x)
    wmax = omega[-1]
    c = _tail_coefficient(omega, B, tail, tail_points) if tail is not None else 0.0
    out = np.empty(omega.size)
    for k, wk in enumerate(omega):
        bk = float(interp(wk))
        inner = float(np.sum((bx - bk) / (x * x - wk * wk)) * dx)
        if tail is not None:
            if wk < wmax * (1 - 1e-9):
                f = lambda y, bk=bk, wk=wk: (c * y ** (-tail) - bk) / (y * y - wk * wk)  # noqa: E731
                outer = integrate.quad(f, wmax, np.inf, limit=200)[0]
            else:  # removable singularity at the lower limit: shift by a hair
                f = lambda y, bk=bk, wk=wk: (c * y ** (-tail) - bk) / (y * y - wk * wk)  # noqa: E731
                outer = integrate.quad(f, wmax * (1 + 1e-6), np.inf, limit=200)[0]
        else:  # B = 0 beyond the grid: ∫_Ω^∞ −bk/(x² − ω²) dx in closed form
            outer = -bk * (np.log((wmax + wk) / (wmax - wk)) / (2 * wk) if wk < wmax else 0.0)
        out[k] = 2.0 / np.pi * (inner + outer)
    return out


def estimate_A_inf(omega, A, B, *, tail: float | None = 3.0, tail_points: int = 3, mask=None):
    """Infinite-frequency added mass ``A∞`` per entry, from the Kramers-Kronig (Ogilvie) relation.

    ``A(ω) = A∞ − (1/ω) ∫₀^∞ K(t) sin(ωt) dt`` with ``K`` the direct transform of ``B`` is, in the frequency
    domain, ``A(ω) − A∞ = (2/π) PV ∫₀^∞ B(x)/(x² − ω²) dx``. This integral is evaluated at every grid point
    (PCHIP interpolant of B through ``B(0) = 0``, tail ``c ω^-tail`` beyond the grid) and ``A∞`` is the
    least-squares constant ``mean(A(ω_k) − KK(ω_k))``.

    Why this method: it uses the *physics* (causality) to extrapolate A to infinite frequency instead of the
    rational model, whose ``A∞`` is poorly determined when the grid ends (here at 1.8 rad/s) well before
    ``A(ω)`` is flat. The joint identification (``fit_entry(..., A_inf_ij=None)``, Perez & Fossen 2009)
    is available too and is exact for data from a rational kernel (used by the tests).

    Parameters
    ----------
    omega : (n,) array_like
        Frequencies, rad/s.
    A, B : (n,) or (n, ...) array_like
        Added mass and damping on the grid (SI), one entry or a stack (e.g. ``(n, 3, 3)``).
    tail : float or None, keyword-only
        Exponent of the damping tail beyond the grid (see :func:`retardation_function`).
    tail_points : int, keyword-only
        Points the tail coefficient is fitted to.
    mask : (n,) bool array_like, optional, keyword-only
        Frequencies to use (outliers excluded); a mask of the same shape as ``A`` is allowed.

    Returns
    -------
    float or numpy.ndarray
        ``A∞`` with shape ``A.shape[1:]`` (a float for one entry), in the units of A.
    """
    w, At, Bt = _as_grid(omega, A, B)
    shape = At.shape[1:]
    fa, fb = At.reshape(w.size, -1), Bt.reshape(w.size, -1)
    m = np.ones(fa.shape, bool) if mask is None else np.broadcast_to(
        np.asarray(mask, bool).reshape(w.size, -1), fa.shape)
    out = np.empty(fa.shape[1])
    for k in range(fa.shape[1]):
        mk = m[:, k]
        if not np.any(fb[mk, k]):
            out[k] = float(np.mean(fa[mk, k]))
            continue
        kk = _kramers_kronig(w[mk], fb[mk, k], tail, tail_points)
        out[k] = float(np.mean(fa[mk, k] - kk))
    return float(out[0]) if shape == () else out.reshape(shape)


# ---------------------------------------------------------------------------------------------------------
# rational fit of one entry


@dataclass(frozen=True, eq=False)
class EntryFit:
    """Rational approximation ``K_ij(s) = C (sI − A)^-1 B`` of one entry of the retardation kernel.

    Attributes
    ----------
    i, j : int
        Influenced and radiating mode (0 heave, 1 roll, 2 pitch).
    order : int
        Number of states ``n``.
    A, B, C : numpy.ndarray
        Real state-space matrices ``(n, n)``, ``(n, 1)``, ``(1, n)`` (balanced realisation, state scaled so
        that ``‖B‖ = 1``; C carries the units of the entry's damping times 1/s).
    A_inf : float
        ``A∞`` used (or identified) for the entry, in the units of its added mass.
    error_A, error_B : float
        Fit errors (module docstring) over the frequencies used.
    error_A_memory : float
        ``max |A_fit − A| / max |A − A∞|``, for information.
    within_tol : bool
        Whether ``max(error_A, error_B) ≤ tol`` was reached in the orders tried.
    excluded_omega : numpy.ndarray
        Frequencies (rad/s) excluded from the fit as outliers.
    poles : numpy.ndarray
        Eigenvalues of A, 1/s.
    A_inf_method : str
        How ``A∞`` was obtained: ``"given"`` (passed in, e.g. the Kramers-Kronig estimate) or ``"joint"``.
    """

    i: int
    j: int
    order: int
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    A_inf: float
    error_A: float
    error_B: float
    error_A_memory: float
    within_tol: bool
    excluded_omega: np.ndarray
    poles: np.ndarray
    A_inf_method: str = "given"

    @property
    def label(self) -> str:
        """Seakeeping label, e.g. ``"35"`` (heave force due to pitch)."""
        return _label(self.i, self.j)

    def transfer(self, omega) -> np.ndarray:
        """``K_ij(jω)`` at the frequencies ``omega`` (rad/s), complex."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        n = self.order
        eye = np.eye(n)
        out = np.array([(self.C @ np.linalg.solve(1j * wk * eye - self.A, self.B))[0, 0] for wk in w])
        return out.reshape(np.shape(omega))


#: Smallest pole magnitude, in units of the highest table frequency (the fit runs in s' = s/ω_max): 0.01 is
#: 0.018 rad/s for the S175 table, a time constant of about a minute; slower poles would be pole-zero
#: cancellations with the zero at s = 0, numerically useless.
_W_LO = 0.01


def _poly_from_params(theta: np.ndarray, n: int, zeta_min: float) -> np.ndarray:
    """Monic polynomial (descending coefficients) from the stable parametrisation.

    Quadratic factors ``s² + 2ζω_n s + ω_n²`` with ``ω_n = w_lo + e^{θ_1}``, ``ζ = ζ_min + e^{θ_2}`` and,
    for odd n, one linear factor ``s + w_lo + e^{θ_c}``: every parameter vector gives a Hurwitz polynomial whose complex
    poles have a damping ratio of at least ``ζ_min`` (radiation kernels are smooth; a lightly damped pole
    pair would only fit the noise of single table points).
    """
    q = np.array([1.0])
    for k in range(n // 2):
        wn, z = _W_LO + np.exp(theta[2 * k]), zeta_min + np.exp(theta[2 * k + 1])
        q = np.convolve(q, [1.0, 2 * z * wn, wn * wn])
    if n % 2:
        q = np.convolve(q, [1.0, _W_LO + np.exp(theta[-1])])
    return q


def _params_from_roots(roots: np.ndarray, n: int, zeta_min: float) -> np.ndarray:
    """Inverse of :func:`_poly_from_params` (unstable roots reflected, damping ratios clipped first)."""
    r = np.asarray(roots, dtype=complex)
    scale = max(float(np.max(np.abs(r))), 1e-3)
    r = -np.abs(r.real) + 1j * r.imag  # reflect into the left half plane
    cpx = r[r.imag > 1e-9 * scale]
    real = np.sort(np.minimum(r[np.abs(r.imag) <= 1e-9 * scale].real, -1e-6 * scale))

    def quad(wn, z):
        return [np.log(max(wn - _W_LO, 1e-3 * _W_LO)), np.log(max(z - zeta_min, 1e-3))]

    theta = []
    for p in cpx:
        theta += quad(abs(p), -p.real / abs(p))
    k = 0
    while k + 1 < real.size:
        a, b = real[k], real[k + 1]
        wn = np.sqrt(a * b)
        theta += quad(wn, -(a + b) / (2 * wn))
        k += 2
    if k < real.size:
        theta.append(np.log(max(-real[k] - _W_LO, 1e-3 * _W_LO)))
    theta = np.array(theta, dtype=float)
    if theta.size != n:  # numerical corner (a conjugate pair split): fall back to spread real poles
        theta = _params_from_roots(-scale * np.linspace(0.2, 1.0, n), n, zeta_min)
    return theta


class _Problem:
    """Weighted linear-in-numerator fitting problem of one entry, in normalised frequency ``s' = s/ω0``."""

    def __init__(self, w, A, B, A_inf, weights, passive: bool, w_dense, zeta_min: float):
        self.zeta_min = zeta_min
        self.w, self.A, self.B = w, A, B
        self.w0 = float(w[-1])
        self.x = w / self.w0
        self.A_inf = A_inf  # None: identified jointly (linear unknown)
        m = weights > 0
        self.sA = float(np.max(np.abs(A[m]))) or 1.0
        self.sB = float(np.max(np.abs(B[m]))) or 1.0
        self.wt = weights
        self.passive = passive
        self.xd = w_dense / self.w0

    def basis(self, q: np.ndarray, x: np.ndarray, n: int) -> np.ndarray:
        s = 1j * x
        Q = np.polyval(q, s)
        return np.stack([s**k for k in range(1, n)], axis=1) / Q[:, None]  # (m, n-1)

    def solve_numerator(self, q: np.ndarray, n: int):
        """Least-squares numerator (and A∞ when joint) for the denominator ``q``; passivity by active rows."""
        G = self.basis(q, self.x, n)
        cols_re = G.real / self.sB
        cols_im = G.imag / (self.w[:, None] * self.sA)
        joint = self.A_inf is None
        if joint:
            cols_re = np.hstack([cols_re, np.zeros((self.w.size, 1))])
            cols_im = np.hstack([cols_im, np.ones((self.w.size, 1)) / self.sA])
            rhs_im = self.A / self.sA
        else:
            rhs_im = (self.A - self.A_inf) / self.sA
        M = np.vstack([cols_re, cols_im]) * np.concatenate([self.wt, self.wt])[:, None]
        y = np.concatenate([self.B / self.sB, rhs_im]) * np.concatenate([self.wt, self.wt])
        if not np.all(np.isfinite(M)):  # a diverged denominator (overflow): refused before LAPACK prints its own
            raise np.linalg.LinAlgError("non-finite basis of the rational fit")
        p = np.linalg.lstsq(M, y, rcond=None)[0]
        if self.passive:
            Gd = self.basis(q, self.xd, n).real / self.sB
            if joint:
                Gd = np.hstack([Gd, np.zeros((self.xd.size, 1))])
            rows = np.zeros(self.xd.size, bool)
            for _ in range(8):
                viol = Gd @ p < 0
                if not np.any(viol & ~rows):
                    break
                rows |= viol
                # Re K = 0 at the violating frequencies as heavily weighted rows (unit-norm rows, weight 1e4:
                # the constraint is met to ~1e-4 of the data residual whatever the size of Re K there)
                Gn = Gd[rows] / np.linalg.norm(Gd[rows], axis=1, keepdims=True)
                M2 = np.vstack([M, 1e4 * Gn])
                y2 = np.concatenate([y, np.zeros(int(rows.sum()))])
                p = np.linalg.lstsq(M2, y2, rcond=None)[0]
        if joint:
            return p[:-1], float(p[-1])
        return p, self.A_inf

    def residual(self, theta: np.ndarray, n: int) -> np.ndarray:
        q = _poly_from_params(theta, n, self.zeta_min)
        p, a_inf = self.solve_numerator(q, n)
        K = self.basis(q, self.x, n) @ p
        r = np.concatenate([(K.real - self.B) / self.sB, (a_inf + K.imag / self.w - self.A) / self.sA]) * \
            np.concatenate([self.wt, self.wt])
        if self.passive:
            kd = (self.basis(q, self.xd, n) @ p).real / self.sB
            r = np.concatenate([r, 10.0 * np.minimum(kd, 0.0)])
        return r

    def sanathanan_koerner(self, n: int, a_inf: float, iters: int = 12) -> np.ndarray:
        """Initial denominator by Sanathanan-Koerner iterations (linearised LS of ``P − K Q``)."""
        s = 1j * self.x
        Kd = self.B + 1j * self.w * (self.A - a_inf)
        Qprev = np.ones_like(s)
        q = None
        for _ in range(iters):
            cols = [s**k for k in range(1, n)] + [-Kd * s**k for k in range(n)]
            M = np.stack(cols, axis=1) / Qprev[:, None]
            rhs = Kd * s**n / Qprev
            Mr = np.vstack([M.real / self.sB, M.imag / (self.w[:, None] * self.sA)])
            yr = np.concatenate([rhs.real / self.sB, rhs.imag / (self.w * self.sA)])
            wt = np.concatenate([self.wt, self.wt])
            sol = np.linalg.lstsq(Mr * wt[:, None], yr * wt, rcond=None)[0]
            q = np.concatenate([[1.0], sol[n - 1:][::-1]])
            Qn = np.polyval(q, s)
            if not np.all(np.isfinite(Qn)) or np.any(Qn == 0):
                break
            Qprev = Qn
        return np.roots(q)


def _realise(p: np.ndarray, q: np.ndarray, n: int, w0: float):
    """Real balanced realisation of ``K(s) = Σ_k p_k (s/w0)^k / Q(s/w0)``, state scaled to ‖B‖ = 1."""
    # controllable canonical form in s' = s / w0
    Ac = np.zeros((n, n))
    Ac[:-1, 1:] = np.eye(n - 1)
    Ac[-1, :] = -q[1:][::-1]  # q descending monic: q = [1, q_{n-1}, ..., q_0]
    Bc = np.zeros((n, 1))
    Bc[-1, 0] = 1.0
    Cc = np.zeros((1, n))
    Cc[0, 1:n] = p  # p_1 .. p_{n-1}
    A, B, C = w0 * Ac, w0 * Bc, Cc
    try:  # square-root balanced truncation-free balancing
        Wc = linalg.solve_continuous_lyapunov(A, -B @ B.T)
        Wo = linalg.solve_continuous_lyapunov(A.T, -C.T @ C)
        Lc = linalg.cholesky((Wc + Wc.T) / 2, lower=True)
        Lo = linalg.cholesky((Wo + Wo.T) / 2, lower=True)
        U, sv, Vt = linalg.svd(Lo.T @ Lc)
        if np.min(sv) <= 1e-13 * np.max(sv):
            raise linalg.LinAlgError("near-uncontrollable/unobservable")
        S = np.diag(sv**-0.5)
        T = Lc @ Vt.T @ S
        Ti = S @ U.T @ Lo.T
        A, B, C = Ti @ A @ T, Ti @ B, C @ T
    except (linalg.LinAlgError, ValueError):
        d = np.maximum(np.abs(np.diag(A)), 1.0)  # keep the canonical form, modest diagonal scaling
        A = A / d[None, :] * d[:, None]
        B = B * d[:, None]
        C = C / d[None, :]
    nb = float(np.linalg.norm(B))
    return A, B / nb, C * nb


def _evaluate(prob: _Problem, p, q, n, a_inf):
    K = prob.basis(q, prob.x, n) @ p
    A_fit = a_inf + K.imag / prob.w
    m = prob.wt > 0
    eA = float(np.max(np.abs(A_fit - prob.A)[m]) / np.max(np.abs(prob.A[m])))
    eB = float(np.max(np.abs(K.real - prob.B)[m]) / np.max(np.abs(prob.B[m])))
    mem = np.max(np.abs(prob.A[m] - a_inf))
    eM = float(np.max(np.abs(A_fit - prob.A)[m]) / mem) if mem > 0 else np.inf
    return eA, eB, eM, np.abs(np.concatenate([(K.real - prob.B) / prob.sB, (A_fit - prob.A) / prob.sA]))


def _fit_order(prob: _Problem, n: int, a_inf0: float, max_nfev: int):
    """SK initial poles, then the refinement: unconstrained first, with the passivity rows if needed."""
    roots = prob.sanathanan_koerner(n, a_inf0)
    theta = _params_from_roots(roots, n, prob.zeta_min)
    passive = prob.passive
    prob.passive = False
    try:
        theta = optimize.least_squares(prob.residual, theta, args=(n,), method="lm", xtol=1e-10, ftol=1e-10,
                                       max_nfev=max_nfev).x
    finally:
        prob.passive = passive
    q = _poly_from_params(theta, n, prob.zeta_min)
    if passive and np.any((prob.basis(q, prob.xd, n) @ prob.solve_numerator(q, n)[0]).real < 0):
        theta = optimize.least_squares(prob.residual, theta, args=(n,), method="trf", xtol=1e-10, ftol=1e-10,
                                       max_nfev=max_nfev).x
        q = _poly_from_params(theta, n, prob.zeta_min)
    p, a_inf = prob.solve_numerator(q, n)
    return p, q, a_inf


def find_outliers(omega, A_ij, B_ij, *, tol: float = 0.05, max_outliers: int | None = None) -> np.ndarray:
    """Spurious points of a BEM table entry (irregular frequencies, too coarse panels), as a bool mask.

    Leave-one-out test, worst point first: every point is compared with the quadratic through its four
    nearest retained neighbours; the worst point whose deviation exceeds ``tol`` of the entry's peak
    magnitude (``max|A|`` resp. ``max|B|``) is dropped and the test repeated, at most ``max_outliers`` times
    (default ``len(omega) // 6``).

    Returns
    -------
    numpy.ndarray
        ``True`` where the point is an outlier.
    """
    w, a, b = _as_grid(omega, A_ij, B_ij)
    keep = np.ones(w.size, bool)
    limit = w.size // 6 if max_outliers is None else int(max_outliers)
    scales = [float(np.max(np.abs(y))) for y in (a, b)]
    for _ in range(limit):
        r = np.zeros(w.size)
        for y, sc in zip((a, b), scales, strict=True):
            if sc == 0:
                continue
            for k in np.flatnonzero(keep):
                idx = [q for q in np.argsort(np.abs(w - w[k]), kind="stable") if q != k and keep[q]][:4]
                c = np.polyfit(w[idx] - w[k], y[idx], 2)
                r[k] = max(r[k], abs(y[k] - c[-1]) / sc)
        k = int(np.argmax(r))
        if r[k] <= tol:
            break
        keep[k] = False
    return ~keep


def fit_entry(omega, A_ij, B_ij, A_inf_ij=None, *, orders: Iterable[int] = range(2, 11), tol: float = 0.05,
              passive: bool | None = None, mask=None, outlier_tol: float | None = 0.05, max_outliers=None,
              i: int = 0, j: int = 0, dense_omega=None, min_damping_ratio: float = 0.05,
              max_nfev: int = 2000) -> EntryFit:
    """Fit one entry ``K_ij(jω) = B_ij(ω) + jω (A_ij(ω) − A∞_ij)`` by a strictly proper rational function.

    Method: Sanathanan-Koerner iterations (linearised least squares of ``P − K Q`` weighted by the previous
    ``1/|Q|``) give the initial poles; unstable ones are reflected into the left half plane; then a
    nonlinear least-squares refinement (``scipy.optimize.least_squares``) of the residuals of the error
    definition (module docstring) over the denominator in a parametrisation that is stable by construction
    (factors ``s² + a s + b``, ``a, b > 0``), the numerator (and ``A∞`` when identified jointly) being solved
    linearly for every denominator (variable projection). ``P(s) = Σ_{k=1}^{n−1} p_k s^k``: relative degree
    1 and ``K(0) = 0``.

    Parameters
    ----------
    omega : (m,) array_like
        Frequencies, rad/s.
    A_ij, B_ij : (m,) array_like
        Added mass and damping of the entry (SI).
    A_inf_ij : float or None
        ``A∞`` of the entry; ``None``: identified jointly with the rational fit (Perez & Fossen 2009).
    orders : iterable of int, keyword-only
        Orders tried, increasing; the smallest with ``max(error_A, error_B) ≤ tol`` is returned (else the
        best one, with ``within_tol=False``).
    tol : float, keyword-only
        Error tolerance (relative, see module docstring).
    passive : bool, optional, keyword-only
        Enforce ``Re K(jω) ≥ 0`` on ``dense_omega`` (default: for diagonal entries ``i == j``).
    mask : (m,) bool array_like, optional, keyword-only
        Frequencies to use; by default all, minus the outliers detected with ``outlier_tol``.
    outlier_tol : float or None, keyword-only
        Threshold of :func:`find_outliers` when ``mask`` is not given; ``None``: every point is used.
    max_outliers : int, optional, keyword-only
        At most this many outliers (default ``m // 6``).
    i, j : int, keyword-only
        Indices of the entry (labels only).
    dense_omega : array_like, optional, keyword-only
        Frequencies of the passivity enforcement, default 200 points log-spaced 0.01..20 rad/s.
    min_damping_ratio : float, keyword-only
        Smallest damping ratio ζ of a complex pole pair (default 0.05: a resonance narrower than about three
        grid points of the S175 table cannot be fitted, so single spurious points are not chased).

    Returns
    -------
    EntryFit
    """
    w, Aij, Bij = _as_grid(omega, A_ij, B_ij)
    if Aij.ndim != 1 or Bij.ndim != 1:
        raise DataError("fit_entry: A_ij and B_ij must be 1-D over omega")
    orders = sorted(int(n) for n in orders)
    if not orders or orders[0] < 2:
        raise DataError("fit_entry: orders must be ≥ 2 (relative degree 1 with a zero at s = 0)")
    passive = (i == j) if passive is None else bool(passive)
    wd = np.geomspace(0.01, 20.0, 200) if dense_omega is None else np.asarray(dense_omega, float)
    m = np.ones(w.size, bool) if mask is None else np.asarray(mask, bool).copy()
    a0 = float(Aij[-1]) if A_inf_ij is None else float(A_inf_ij)

    def problem(msk):
        return _Problem(w, Aij, Bij, None if A_inf_ij is None else float(A_inf_ij), msk.astype(float), passive,
                        wd, min_damping_ratio)

    if mask is None and outlier_tol is not None:
        m &= ~find_outliers(w, Aij, Bij, tol=outlier_tol, max_outliers=max_outliers)
    prob = problem(m)
    best = None
    failed = []
    for n in orders:
        try:  # an order whose refinement diverges (overflowing poles, then a failed SVD) is skipped
            with np.errstate(over="ignore", invalid="ignore"):
                p, q, a_inf = _fit_order(prob, n, a0, max_nfev)
                eA, eB, eM, _ = _evaluate(prob, p, q, n, a_inf)
        except np.linalg.LinAlgError:
            failed.append(n)
            continue
        if not np.all(np.isfinite([eA, eB, eM, a_inf])) or not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
            failed.append(n)
            continue
        if best is None or max(eA, eB) < max(best[3], best[4]) * (1 - 1e-9):
            best = (n, p, q, eA, eB, eM, a_inf)
        if max(eA, eB) <= tol:
            best = (n, p, q, eA, eB, eM, a_inf)
            break
    if best is None:
        raise DataError(f"fit_entry {_label(i, j)}: the rational fit diverged at every order {orders}")
    n, p, q, eA, eB, eM, a_inf = best
    Ar, Br, Cr = _realise(p, q, n, prob.w0)
    poles = np.linalg.eigvals(Ar)
    for a in (Ar, Br, Cr, poles, w[~m]):
        a.setflags(write=False)
    return EntryFit(i=i, j=j, order=n, A=Ar, B=Br, C=Cr, A_inf=float(a_inf), error_A=eA, error_B=eB,
                    error_A_memory=eM, within_tol=max(eA, eB) <= tol, excluded_omega=w[~m], poles=poles,
                    A_inf_method="joint" if A_inf_ij is None else "given")


# ---------------------------------------------------------------------------------------------------------
# the assembled model


@dataclass(frozen=True, eq=False)
class PassivityReport:
    """Passivity of the identified kernel on a dense frequency grid.

    Attributes
    ----------
    omega : numpy.ndarray
        Frequencies checked, rad/s.
    min_re_diagonal : dict[str, float]
        ``min_ω Re K_ii(jω)`` per diagonal entry (SI, kg/s or kg m²/s).
    min_re_diagonal_relative : dict[str, float]
        The same divided by ``max_ω Re K_ii(jω)`` (dimensionless).
    min_eig_heave_pitch : float
        Minimum over ω of the smallest eigenvalue of the Hermitian part ``(K + K^H)/2`` of the 2×2
        heave-pitch block, after the scaling ``D^-1/2 (·) D^-1/2``, ``D = diag(max Re K33, max Re K55)``
        (dimensionless, so heave and pitch weigh alike).
    min_eig_full : float
        The same for the full 3×3 kernel (what the energy balance ``∫ μ·ṡ dt ≥ 0`` needs).
    is_passive : bool
        All of the above ``≥ −tolerance`` (relative, default 1e-6).
    """

    omega: np.ndarray
    min_re_diagonal: dict
    min_re_diagonal_relative: dict
    min_eig_heave_pitch: float
    min_eig_full: float
    is_passive: bool


@dataclass(frozen=True, eq=False)
class RadiationModel:
    """Cummins' radiation model of heave, roll and pitch: ``A∞`` and the state-space convolution.

    ``τ_rad = −A_inf s̈ − μ``, ``ξ̇ = Ar ξ + Br ṡ``, ``μ = Cr ξ`` with ``s = [z, φ, θ]`` (SI, the sign
    convention of the BEM table).

    Attributes
    ----------
    A_inf : (3, 3) numpy.ndarray
        Infinite-frequency added mass (kg, kg m, kg m²); zero for entries not fitted.
    Ar : (N, N) numpy.ndarray
        Block-diagonal state matrix, 1/s; ``N = Σ order``.
    Br : (N, 3) numpy.ndarray
        Input matrix (the velocities ``ṡ``).
    Cr : (3, N) numpy.ndarray
        Output matrix (the memory forces ``μ``, N and N m).
    entries : tuple[EntryFit, ...]
        The fitted entries, in the order of the blocks.
    omega : numpy.ndarray
        The data's frequency grid, rad/s.
    A_data, B_data : numpy.ndarray
        The tables fitted, ``(n_omega, 3, 3)``.
    passivity : PassivityReport
        Checked at fit time on 0.01..20 rad/s.
    """

    A_inf: np.ndarray
    Ar: np.ndarray
    Br: np.ndarray
    Cr: np.ndarray
    entries: tuple
    omega: np.ndarray
    A_data: np.ndarray = field(repr=False)
    B_data: np.ndarray = field(repr=False)
    passivity: PassivityReport | None = field(default=None, repr=False)

    # --- summaries --------------------------------------------------------------------------------------
    @property
    def order(self) -> dict[str, int]:
        """Order per entry, e.g. ``{"33": 4, ...}``."""
        return {e.label: e.order for e in self.entries}

    @property
    def fit_error(self) -> dict[str, dict[str, float]]:
        """``{"33": {"A": error_A, "B": error_B, "A_memory": ...}, ...}`` (module docstring)."""
        return {e.label: {"A": e.error_A, "B": e.error_B, "A_memory": e.error_A_memory} for e in self.entries}

    @property
    def excluded_omega(self) -> dict[str, np.ndarray]:
        """Frequencies excluded as outliers, per entry (rad/s)."""
        return {e.label: e.excluded_omega for e in self.entries}

    @property
    def omega_range(self) -> tuple[float, float]:
        """``(min, max)`` of the data's grid, rad/s."""
        return float(self.omega[0]), float(self.omega[-1])

    @property
    def n_states(self) -> int:
        return int(self.Ar.shape[0])

    @property
    def is_stable(self) -> bool:
        """All eigenvalues of Ar in the open left half plane."""
        return bool(self.n_states == 0 or np.max(np.linalg.eigvals(self.Ar).real) < 0)

    # --- frequency and time responses -------------------------------------------------------------------
    def transfer(self, omega) -> np.ndarray:
        """``K(jω)`` as ``(len(omega), 3, 3)`` complex matrices."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        out = np.zeros((w.size, 3, 3), complex)
        for e in self.entries:
            out[:, e.i, e.j] = e.transfer(w)
        return out

    def added_mass(self, omega) -> np.ndarray:
        """Reconstructed ``A(ω) = A∞ + Im K(jω)/ω``, ``(len(omega), 3, 3)``."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        return self.A_inf[None] + self.transfer(w).imag / w[:, None, None]

    def damping(self, omega) -> np.ndarray:
        """Reconstructed ``B(ω) = Re K(jω)``, ``(len(omega), 3, 3)``."""
        return self.transfer(omega).real

    def kernel(self, t) -> np.ndarray:
        """Impulse response ``K(t) = Cr e^{Ar t} Br``, ``(len(t), 3, 3)`` (SI per second), t ≥ 0 in s."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.zeros((t.size, 3, 3))
        for e in self.entries:
            E = linalg.expm(t[:, None, None] * e.A[None])  # batched
            out[:, e.i, e.j] = (e.C[None] @ E @ e.B[None])[:, 0, 0]
        return out

    def matrices(self):
        """``(Ar, Br, Cr, A_inf)`` as fresh NumPy arrays for a CasADi (or any) ODE.

        ``ξ̇ = Ar ξ + Br ṡ``, ``μ = Cr ξ``, radiation force ``−A_inf s̈ − μ``; ``ξ(0) = 0`` for a start at rest.
        """
        return self.Ar.copy(), self.Br.copy(), self.Cr.copy(), self.A_inf.copy()

    def check_passivity(self, omega=None, *, tolerance: float = 1e-6) -> PassivityReport:
        """Passivity on ``omega`` (default 400 points log-spaced 0.01..20 rad/s); see :class:`PassivityReport`."""
        w = np.geomspace(0.01, 20.0, 400) if omega is None else np.asarray(omega, float)
        K = self.transfer(w)
        ReK = K.real
        diag = {}
        rel = {}
        for e in self.entries:
            if e.i == e.j:
                d = ReK[:, e.i, e.i]
                diag[e.label] = float(d.min())
                rel[e.label] = float(d.min() / max(d.max(), np.finfo(float).tiny))
        H = 0.5 * (K + np.conj(np.swapaxes(K, 1, 2)))
        scale = np.array([max(ReK[:, k, k].max(), np.finfo(float).tiny) for k in range(3)])
        S = 1.0 / np.sqrt(scale)
        Hs = H * S[None, :, None] * S[None, None, :]
        hp = np.ix_(range(w.size), [0, 2], [0, 2])
        eig_hp = float(np.linalg.eigvalsh(Hs[hp]).min())
        eig_full = float(np.linalg.eigvalsh(Hs).min())
        ok = min([eig_hp, eig_full, *rel.values()]) >= -tolerance
        w.setflags(write=False)
        return PassivityReport(omega=w, min_re_diagonal=diag, min_re_diagonal_relative=rel,
                               min_eig_heave_pitch=eig_hp, min_eig_full=eig_full, is_passive=bool(ok))


def fit_radiation(omega, A, B, *, tol: float = 0.05, orders: Iterable[int] = range(2, 11),
                  entries: Sequence[tuple[int, int]] = DEFAULT_ENTRIES, A_inf_method: str = "kramers-kronig",
                  tail: float | None = 3.0, outlier_tol: float | None = 0.05,
                  decoupled_tol: float = 1e-6) -> RadiationModel:
    """Identify Cummins' radiation model from BEM tables of heave, roll and pitch.

    Parameters
    ----------
    omega : (m,) array_like
        Frequencies, rad/s.
    A, B : (m, 3, 3) array_like
        Added mass and damping ``[omega, influenced, radiating]`` (SI).
    tol : float, keyword-only
        Fit tolerance per entry (module docstring).
    orders : iterable of int, keyword-only
        Orders tried per entry.
    entries : sequence of (i, j), keyword-only
        Entries fitted (default 33, 35, 53, 55, 44); the others must be negligible.
    A_inf_method : {"kramers-kronig", "joint"}, keyword-only
        ``A∞`` from :func:`estimate_A_inf` (default; an entry whose fit then misses ``tol`` is fitted again with
        ``A∞`` identified jointly, and the better of the two kept) or identified jointly with each rational fit.
    tail : float or None, keyword-only
        Damping tail exponent of the Kramers-Kronig estimate.
    outlier_tol : float or None, keyword-only
        Outlier threshold of :func:`fit_entry` (``None``: use every point).
    decoupled_tol : float, keyword-only
        The entries not fitted must satisfy ``max|A_ij| ≤ decoupled_tol · max|A|`` (same for B), else
        :class:`~prctl.errors.DataError`.

    Returns
    -------
    RadiationModel
    """
    w, At, Bt = _as_grid(omega, A, B)
    if At.shape[1:] != (3, 3) or Bt.shape[1:] != (3, 3):
        raise DataError(f"fit_radiation: A and B must be (n_omega, 3, 3), got {At.shape} and {Bt.shape}")
    if A_inf_method not in ("kramers-kronig", "joint"):
        raise DataError(f"A_inf_method must be 'kramers-kronig' or 'joint', got {A_inf_method!r}")
    entries = tuple((int(i), int(j)) for i, j in entries)
    for i in range(3):
        for j in range(3):
            if (i, j) in entries:
                continue
            for X, name in ((At, "added mass"), (Bt, "damping")):
                ref = np.max(np.abs(X[:, [i, j], [i, j]]))
                if np.max(np.abs(X[:, i, j])) > decoupled_tol * max(ref, np.finfo(float).tiny):
                    raise DataError(f"{name} entry {_label(i, j)} is not negligible but not fitted; "
                                    f"add ({i}, {j}) to entries")
    orders = tuple(orders)
    fits = []
    A_inf = np.zeros((3, 3))
    for i, j in entries:
        a_ij, b_ij = At[:, i, j], Bt[:, i, j]
        if A_inf_method == "joint":
            e = fit_entry(w, a_ij, b_ij, None, orders=orders, tol=tol, outlier_tol=outlier_tol, i=i, j=j)
        else:
            # outliers first, then A∞ from the clean points
            mask = np.ones(w.size, bool) if outlier_tol is None else ~find_outliers(w, a_ij, b_ij, tol=outlier_tol)
            a_inf = estimate_A_inf(w, a_ij, b_ij, tail=tail, mask=mask)
            e = fit_entry(w, a_ij, b_ij, a_inf, orders=orders, tol=tol, mask=mask, i=i, j=j)
            if not e.within_tol:  # the estimate's tail assumption misfits a grid cut short: A∞ fitted jointly
                try:
                    ej = fit_entry(w, a_ij, b_ij, None, orders=orders, tol=tol, outlier_tol=outlier_tol, i=i, j=j)
                except DataError:
                    ej = None
                if ej is not None and max(ej.error_A, ej.error_B) < max(e.error_A, e.error_B):
                    e = ej
        fits.append(e)
        A_inf[i, j] = e.A_inf
    N = sum(e.order for e in fits)
    Ar, Br, Cr = np.zeros((N, N)), np.zeros((N, 3)), np.zeros((3, N))
    k = 0
    for e in fits:
        sl = slice(k, k + e.order)
        Ar[sl, sl] = e.A
        Br[sl, e.j] = e.B[:, 0]
        Cr[e.i, sl] = e.C[0]
        k += e.order
    for a in (A_inf, Ar, Br, Cr, w, At, Bt):
        a.setflags(write=False)
    model = RadiationModel(A_inf=A_inf, Ar=Ar, Br=Br, Cr=Cr, entries=tuple(fits), omega=w, A_data=At, B_data=Bt)
    object.__setattr__(model, "passivity", model.check_passivity())
    return model


def to_casadi(model: RadiationModel):
    """``(Ar, Br, Cr, A_inf)`` as ``casadi.DM`` for ``ξ̇ = Ar ξ + Br ṡ``, ``μ = Cr ξ`` in a CasADi ODE."""
    import casadi as ca

    return tuple(ca.DM(m) for m in model.matrices())


# ---------------------------------------------------------------------------------------------------------
# text form (a committed fit beside its BEM table)

def _encode(v):
    import dataclasses

    if dataclasses.is_dataclass(v):
        return {"__type__": type(v).__name__, **{f.name: _encode(getattr(v, f.name)) for f in dataclasses.fields(v)}}
    if isinstance(v, np.ndarray):
        if np.iscomplexobj(v):
            return {"__complex__": True, "shape": list(v.shape), "re": v.real.ravel().tolist(),
                    "im": v.imag.ravel().tolist()}
        return {"__array__": True, "shape": list(v.shape), "data": v.ravel().tolist()}
    if isinstance(v, tuple):
        return {"__tuple__": [_encode(x) for x in v]}
    if isinstance(v, dict):
        return {"__dict__": {str(k): _encode(x) for k, x in v.items()}}
    if isinstance(v, np.generic):
        return v.item()
    return v


_TYPES = {"EntryFit": EntryFit, "PassivityReport": PassivityReport, "RadiationModel": RadiationModel}


def _decode(v):
    if isinstance(v, dict):
        if "__type__" in v:
            cls = _TYPES[v["__type__"]]
            return cls(**{k: _decode(x) for k, x in v.items() if k != "__type__"})
        if v.get("__complex__"):
            a = (np.array(v["re"], float) + 1j * np.array(v["im"], float)).reshape(v["shape"])
        elif v.get("__array__"):
            a = np.array(v["data"], float).reshape(v["shape"])
        elif "__tuple__" in v:
            return tuple(_decode(x) for x in v["__tuple__"])
        elif "__dict__" in v:
            return {k: _decode(x) for k, x in v["__dict__"].items()}
        else:
            raise DataError("not a radiation fit's text form")
        a.setflags(write=False)
        return a
    return v


def radiation_to_json(fit: RadiationModel, **attrs) -> str:
    """The fit as JSON text (every array exactly: floats by their shortest repr), with ``attrs`` (e.g. its key and
    provenance) beside it."""
    import json

    return json.dumps({"attrs": attrs, "fit": _encode(fit)}, indent=None, separators=(",", ":"))


def radiation_from_json(text: str) -> tuple[RadiationModel, dict]:
    """``(fit, attrs)`` of :func:`radiation_to_json`'s text; anything else is a :class:`DataError`."""
    import json

    try:
        d = json.loads(text)
        fit = _decode(d["fit"])
    except (ValueError, KeyError, TypeError) as exc:
        raise DataError(f"not a radiation fit's text form: {exc}") from None
    if not isinstance(fit, RadiationModel):
        raise DataError("not a radiation fit's text form")
    return fit, dict(d.get("attrs", {}))
