"""Speed/heading guidance out of the instability tongue: the Floquet multiplier of the upright roll as data.

A :class:`StabilityMap` holds ln max|μ| (μ: Floquet multipliers of the upright orbit, so max|μ| < 1 is stable)
on a grid of the effective head-sea speed U_eff = −U cos χ [m/s], the wave frequency ω [rad/s] and the
amplitude A_w [m]. In this model the coefficients and ω_e depend on speed and heading only through U cos χ
(head-sea coefficients at U|cos χ|, ω_e = ω − ω² U cos χ / g), so one map serves the speed, the heading
and the combined actuator. It is computed from the core's Floquet grid of the controller's model
(:func:`prctl.growth.floquet_grid`, :func:`prctl.mpc.studies.stability_map`) and handed to the controller as
plain data.

In the OCP, :meth:`StabilityMap.line` at the estimated (ω̂, Â_w) gives the values on the U_eff grid (a
parameter of the compiled NLP), and :func:`smooth_line` interpolates them smoothly (Gaussian kernel
regression, bandwidth one grid step), so that ln max|μ|(U_k) ≤ ln μ_target is a differentiable soft
constraint at every node.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = ["StabilityMap", "smooth_line", "MU_TARGET"]

#: the OCP keeps max|μ| at or below this (ln 0.97): a margin to the 0.99 the issue asks the result to meet,
#: for the smoothing of the map's edges and the estimate's error
MU_TARGET = 0.97


@dataclass(kw_only=True, frozen=True)
class StabilityMap:
    """ln max|μ| on (U_eff, ω, A_w); ``extrapolated[i]`` marks U_eff outside the tabulated speeds."""

    U_eff: np.ndarray
    omega: np.ndarray
    A_w: np.ndarray
    log_mu: np.ndarray  # (nU, nω, nA)
    U_table: tuple[float, float]

    def line(self, omega: float, A_w: float) -> np.ndarray:
        """ln max|μ| on the U_eff grid at (ω, A_w), bilinear in (ω, A_w), clamped to the grid."""
        om = float(np.clip(omega, self.omega[0], self.omega[-1]))
        A = float(np.clip(A_w, self.A_w[0], self.A_w[-1]))
        i = int(np.clip(np.searchsorted(self.omega, om) - 1, 0, len(self.omega) - 2)) if len(self.omega) > 1 else 0
        j = int(np.clip(np.searchsorted(self.A_w, A) - 1, 0, len(self.A_w) - 2))
        wo = 0.0 if len(self.omega) == 1 else (om - self.omega[i]) / (self.omega[i + 1] - self.omega[i])
        wa = (A - self.A_w[j]) / (self.A_w[j + 1] - self.A_w[j])
        L = self.log_mu
        i1 = min(i + 1, len(self.omega) - 1)
        return ((1 - wo) * ((1 - wa) * L[:, i, j] + wa * L[:, i, j + 1])
                + wo * ((1 - wa) * L[:, i1, j] + wa * L[:, i1, j + 1]))

    def max_abs_multiplier(self, U_eff: float, omega: float, A_w: float) -> float:
        """max|μ| at one point (linear interpolation along the line)."""
        return float(np.exp(np.interp(U_eff, self.U_eff, self.line(omega, A_w))))

    def nearest_stable(self, U_eff: float, omega: float, A_w: float, target: float = MU_TARGET) -> float | None:
        """The stable U_eff (max|μ| ≤ target) nearest to ``U_eff`` on the grid, or None."""
        ok = self.line(omega, A_w) <= np.log(target)
        if not ok.any():
            return None
        cand = self.U_eff[ok]
        return float(cand[np.argmin(np.abs(cand - U_eff))])

    def side(self, U_eff: float, omega: float, A_w: float, target: float = 1.0) -> int:
        """-1 below the unstable band (slower), +1 above it, 0 inside it (max|μ| > target); the band is
        the span of unstable grid points at (ω, A_w). No band: 0 everywhere stable -> returns -1/+1 by
        nothing; use :meth:`max_abs_multiplier` to test stability."""
        bad = self.U_eff[self.line(omega, A_w) > np.log(target)]
        if bad.size == 0:
            return -1
        if U_eff < bad.min():
            return -1
        if U_eff > bad.max():
            return 1
        return 0


def smooth_line(U, grid: np.ndarray, values) -> ca.SX | ca.MX:
    """Gaussian-kernel (Nadaraya-Watson) interpolation of ``values`` (symbolic, on ``grid``) at symbolic U.

    Bandwidth: one grid step; smooth (C∞) in U and linear in the values, so the NLP is built once and
    the values are a parameter.
    """
    bw = float(np.mean(np.diff(grid)))
    w = ca.exp(-0.5 * ((U - ca.DM(grid).T) / bw) ** 2)  # 1 x n
    return ca.mtimes(w, values) / ca.sum2(w)
