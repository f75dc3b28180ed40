"""The Floquet multiplier of the upright roll on a grid of effective speed, wave frequency and amplitude.

For the speed/heading guidance of the NMPC (``prctl.mpc.guidance.StabilityMap`` holds the result as data):
ln max|μ| on U_eff × ω × A_w, where U_eff = −U cos χ is the head-sea speed component (the model's
coefficients and ω_e depend on speed and heading only through it). Outside the tabulated speeds the
coefficients are clamped to the table edge (extrapolated; the grid says which points are).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from prctl.model.third_order import Condition, ShipModel
from prctl.stability.ship_floquet import ship_floquet_batch

__all__ = ["FloquetGrid", "floquet_grid"]


@dataclass(kw_only=True, frozen=True)
class FloquetGrid:
    """ln max|μ| [-] on (U_eff [m/s], ω [rad/s], A_w [m]); ``extrapolated`` per U_eff."""

    U_eff: np.ndarray
    omega: np.ndarray
    A_w: np.ndarray
    log_mu: np.ndarray
    extrapolated: np.ndarray
    U_table: tuple[float, float]


def floquet_grid(model: ShipModel, *, U_eff=None, omega=None, A_w=None, n_steps: int = 48) -> FloquetGrid:
    """Floquet analysis of the upright roll over the grid (one batched compiled call).

    Defaults: U_eff 2.5-9.5 m/s every 0.125 m/s, five ω evenly spanning the table range within ±0.05 rad/s of the
    coefficient source's reference, A_w 0-4.5 m every 0.5 m;
    ``n_steps`` RK4 steps per period (48: max|μ| within 1e-4 of 96 steps on the tongue, and the map is
    interpolated anyway).
    """
    r = model.coefficients.range
    U_eff = np.round(np.arange(2.5, 9.5 + 1e-9, 0.125), 6) if U_eff is None else np.asarray(U_eff, float)
    if omega is None:  # ±0.05 rad/s about the source's reference, inside its range (the paper: its whole range)
        oc = model.coefficients.centre[0]
        omega = np.linspace(max(r.omega_min, oc - 0.05), min(r.omega_max, oc + 0.05), 5)
    omega = np.asarray(omega, float)
    A_w = np.arange(0.0, 4.5 + 1e-9, 0.5) if A_w is None else np.asarray(A_w, float)
    conds = [Condition(omega=float(om), U=float(u), A_w=float(a)) for u in U_eff for om in omega for a in A_w]
    res = ship_floquet_batch(model, conds, n_steps=n_steps, extrapolate=True)
    mu = np.array([f.verdict.max_abs for f in res]).reshape(len(U_eff), len(omega), len(A_w))
    ext = (U_eff < r.U_min - 1e-9) | (U_eff > r.U_max + 1e-9)
    return FloquetGrid(U_eff=U_eff, omega=omega, A_w=A_w, log_mu=np.log(mu), extrapolated=ext,
                       U_table=(r.U_min, r.U_max))
