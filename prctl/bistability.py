"""Where a large roll orbit coexists with the stable upright ship: a brute-force map for speed/heading guidance.

The Floquet map (:mod:`prctl.growth`) says where the upright ship is *linearly* stable; beyond the
tongue's edge a large stable roll orbit can coexist with it (the bistable band that
:func:`prctl.analysis.bifurcation.bifurcation_diagram` finds by continuation). A guidance that leaves the tongue
into that band keeps a ship that already rolls rolling. :func:`bistable_grid` marks, on the Floquet grid, every
linearly stable point from which a run started at a large roll (``phi0_deg``, all else at rest) still rolls
above ``level_deg`` over the last ``window`` of ``t_final`` (or capsizes): one batched compiled simulation of
the stable points, a cheaper equivalent of the continuation (compared with it in the tests).
"""

from __future__ import annotations

import numpy as np

from .growth import FloquetGrid
from .model import Condition, ShipModel
from .simulate import simulate_batch

__all__ = ["bistable_grid"]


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
