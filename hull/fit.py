"""A container hull fitted to main particulars: the comparison hull for the paper's own tables.

The paper gives no lines of its 281 m ship, only Table 1 (L_pp, B, T, ∇, r_x, GM_t) and, through Table 12's linear
terms, the waterplane area (Z_z = ρ g A_wp), the centre of flotation relative to G (Z_θ = −ρ g A_wp x_f) and the
waterplane's growth with immersion (|Z_zz| / (ρ g)). This module builds a hull with those numbers:

    y(x, z) = B/2 · W(x) · S(z/T; x)                     below the waterline (z ≤ T)
    y(x, z) = B/2 · min(1, W(x) + f (1 − W(x)) (z − T))  above it (flare, up to the depth D)

with the waterline W(ξ) = 1 − |ξ|^{p_f} forward, 1 − |ξ|^{p_a} aft (ξ = 2x/L) and the sections S(ζ) = 1 − (1 − ζ)^n
with n varying linearly from n_a (aft end) to n_f (forward end). (p_f, p_a, n_f, n_a) are solved so that ∇, A_wp
and x_f − LCB match and the LCB lies at ``lcb`` (the paper gives no LCB: an assumption, stated); the flare f is set
so that the waterplane grows with immersion at the rate |Z_zz|/(ρ g) of Table 12. The fit gives a wide, shallow
transom stern (large p_a, small n_a) and full bow sections, the container-ship way of putting x_f well aft of the
LCB. The sides are vertical at the waterline from below and flared above it: a knuckle at the waterline, which
makes the restoring far from a cubic over a few degrees of pitch (stated with the results). Not the paper's
hull: a hull with the paper's particulars.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from prctl.errors import DataError

from .geometry import Offsets, Section

__all__ = ["fit_container_hull"]


def _n_of(xi, nf, na):
    """Section exponent along the hull: linear from n_a (stern, ξ = −1) to n_f (bow, ξ = 1)."""
    return na + (nf - na) * (np.asarray(xi, dtype=float) + 1) / 2


def _forms(params, L, B, T, n_x=801, n_z=401):
    pf, pa, nf, na = params
    x = np.linspace(-L / 2, L / 2, n_x)
    xi = 2 * x / L
    W = np.where(xi >= 0, 1 - np.abs(xi) ** pf, 1 - np.abs(xi) ** pa)
    n = _n_of(xi, nf, na)
    zeta = np.linspace(0.0, 1.0, n_z)
    S = 1 - (1 - zeta[None, :]) ** n[:, None]
    y = B / 2 * W[:, None] * S
    area = 2 * np.trapezoid(y, zeta * T, axis=1)
    V = np.trapezoid(area, x)
    Awp = B * np.trapezoid(W, x)
    xf = B * np.trapezoid(W * x, x) / Awp
    lcb = np.trapezoid(area * x, x) / V
    return V, Awp, xf, lcb


def fit_container_hull(*, L: float, B: float, T: float, D: float, volume: float, A_wp: float, xf_minus_lcb: float,
                       dA_dz: float, lcb: float = 0.0, n_stations: int = 61, n_points: int = 41,
                       name: str = "") -> tuple[Offsets, dict]:
    """Offsets of the fitted hull and the fit's report (parameters, achieved values)."""
    Cb, Cwp = volume / (L * B * T), A_wp / (L * B)
    if not (0.3 < Cb < Cwp < 1.0):
        raise DataError(f"no hull of this family has C_b = {Cb:.3f} below C_wp = {Cwp:.3f} < 1")

    def res(q):
        V, Awp, xf, lcb_ = _forms(np.exp(q), L, B, T)
        return [V / volume - 1, Awp / A_wp - 1, (xf - lcb_ - xf_minus_lcb) / L, (lcb_ - lcb) / L]

    p0 = Cwp / (1 - Cwp)
    n0 = (Cb / Cwp) / (1 - Cb / Cwp)
    sol = least_squares(res, np.log([p0, p0, n0, n0]), xtol=1e-14, ftol=1e-14, gtol=1e-14)
    if np.max(np.abs(sol.fun)) > 1e-6:
        raise DataError("the container-hull fit did not converge to the particulars")
    pf, pa, nf, na = np.exp(sol.x)
    V, Awp, xf, lcb_fit = _forms(np.exp(sol.x), L, B, T)
    x = np.linspace(-L / 2, L / 2, 2001)
    xi = 2 * x / L
    W = np.where(xi >= 0, 1 - np.abs(xi) ** pf, 1 - np.abs(xi) ** pa)
    f = abs(dA_dz) / (B * np.trapezoid(1 - W, x))  # dA/dz = 2 ∫ B/2 f (1 − W) dx
    secs = []
    for xx in np.linspace(-L / 2, L / 2, n_stations):
        e = 2 * xx / L
        w = 1 - abs(e) ** (pf if e >= 0 else pa)
        n = float(_n_of(e, nf, na))
        zb = T * (1 - (1 - np.linspace(0, 1, n_points)) ** 2)  # clustered towards the waterline
        yb = B / 2 * w * (1 - (1 - zb / T) ** n)
        za = np.linspace(T, D, max(4, n_points // 3))[1:]
        ya = B / 2 * np.minimum(1.0, w + f * (1 - w) * (za - T))
        secs.append(Section(float(xx), np.concatenate([yb, ya]), np.concatenate([zb, za])))
    report = {"p_fwd": pf, "p_aft": pa, "n_fwd": nf, "n_aft": na, "flare_per_m": f, "volume_m3": V,
              "A_wp_m2": Awp, "x_f_m": xf, "LCB_m": lcb_fit, "C_b": Cb, "C_wp": Cwp}
    return Offsets(sections=tuple(secs), name=name), report
