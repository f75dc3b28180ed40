"""Where a large roll orbit coexists with the stable upright ship: a brute-force map for speed/heading guidance.

The Floquet map (:mod:`prctl.stability.growth_grid`) says where the upright ship is *linearly* stable; beyond the
tongue's edge a large stable roll orbit can coexist with it (the bistable band that
:func:`prctl.analysis.bifurcation.bifurcation_diagram` finds by continuation). A guidance that leaves the tongue
into that band keeps a ship that already rolls rolling. :func:`bistable_grid` marks, on the Floquet grid, every
linearly stable point from which a run started at a large roll (``phi0_deg``, all else at rest) still rolls
above ``level_deg`` over the last ``window`` of ``t_final`` (or capsizes): one batched compiled simulation of
the stable points, a cheaper equivalent of the continuation (compared with it in the tests).

Whether a ship that rolls *is caught* by that orbit depends on how much it rolls: inside a bistable band the
unstable roll orbit (the saddle born at the subcritical flip) separates the upright state's basin from the large
orbit's. :func:`capture_grid` measures, at every linearly stable grid point, the smallest initial roll from which
a run ends on the large orbit (bisection on φ0 with the rest at zero): the guidance's basin boundary, zero at the
subcritical flip and growing towards the fold, +inf where nothing large is reached from ``phi0_max_deg``.
"""

from __future__ import annotations

import numpy as np

from prctl.model.third_order import Condition, ShipModel
from prctl.simulation.simulator import simulate_batch
from prctl.stability.growth_grid import FloquetGrid

__all__ = ["bistable_grid", "capture_grid"]


def bistable_grid(model: ShipModel, grid: FloquetGrid, *, phi0_deg: float = 20.0, t_final: float = 1000.0,
                  window: float = 200.0, level_deg: float = 5.0) -> np.ndarray:
    """Boolean array of ``grid.log_mu``'s shape: upright stable (max|μ| ≤ 1) and a large orbit (or capsize)
    reached from φ0 = ``phi0_deg``."""
    stable = grid.log_mu <= 0.0
    idx = np.argwhere(stable)
    conds = [Condition(omega=float(grid.omega[j]), U=float(grid.U_eff[i]), A_w=float(grid.A_w[k]),
                       phi0=float(np.radians(phi0_deg)))
             for i, j, k in idx]
    out = np.zeros(grid.log_mu.shape, bool)
    if not conds:
        return out
    sims = simulate_batch(model, conds, t_final=t_final, h=1.0, extrapolate=True)
    for (i, j, k), r in zip(idx, sims, strict=True):
        late = r.status == "capsized" or np.degrees(r.max_abs("phi", t_from=r.time[-1] - window)) >= level_deg
        out[i, j, k] = bool(late)
    return out


def _late_roll(model, idx, grid, phi0, *, t_final, window):
    """max |φ| over the last ``window`` of runs from φ0[n] [rad] at the grid points idx[n] (inf: capsized)."""
    conds = [Condition(omega=float(grid.omega[j]), U=float(grid.U_eff[i]), A_w=float(grid.A_w[k]),
                       phi0=float(p)) for (i, j, k), p in zip(idx, phi0, strict=True)]
    sims = simulate_batch(model, conds, t_final=t_final, h=1.0, extrapolate=True)
    return np.array([np.inf if r.status == "capsized" else r.max_abs("phi", t_from=r.time[-1] - window)
                     for r in sims])


def capture_grid(model: ShipModel, grid: FloquetGrid, *, phi0_max_deg: float = 30.0, bisections: int = 5,
                 t_final: float = 1000.0, window: float = 200.0, level_deg: float = 5.0) -> np.ndarray:
    """Smallest initial roll [rad] that ends on a large orbit (or capsizes), on ``grid.log_mu``'s shape.

    0 where the upright ship is linearly unstable (max|μ| > 1: any roll grows); +inf where a run from
    ``phi0_max_deg`` (all else at rest) still decays below ``level_deg`` over the last ``window`` of ``t_final``;
    elsewhere the bisection's upper end after ``bisections`` halvings of [0, φ0_max] (resolution φ0_max/2^n:
    0.94° by default; conservative, the true boundary lies at most that far below). A run counts as caught
    when its late roll reaches ``level_deg`` and 75 % of the late roll of the run from φ0_max (the large
    orbit's amplitude): a start below the saddle decays, one above it grows to or settles on that orbit.
    One batched compiled simulation of the linearly stable points, then one per halving of the caught ones.
    """
    stable = grid.log_mu <= 0.0
    cap = np.where(stable, np.inf, 0.0)
    idx = np.argwhere(stable)
    if not len(idx):
        return cap
    top = np.radians(phi0_max_deg)
    level = np.radians(level_deg)
    big = _late_roll(model, idx, grid, np.full(len(idx), top), t_final=t_final, window=window)
    caught = big >= level
    idx, big = idx[caught], big[caught]
    lo, hi = np.zeros(len(idx)), np.full(len(idx), top)
    for _ in range(bisections if len(idx) else 0):
        mid = 0.5 * (lo + hi)
        late = _late_roll(model, idx, grid, mid, t_final=t_final, window=window)
        yes = (late >= level) & (late >= 0.75 * np.where(np.isfinite(big), big, mid))
        hi = np.where(yes, mid, hi)
        lo = np.where(yes, lo, mid)
    for (i, j, k), h in zip(idx, hi, strict=True):
        cap[i, j, k] = h
    return cap
