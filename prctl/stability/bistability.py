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

from dataclasses import dataclass

import numpy as np

from prctl.model.third_order import Condition, ShipModel
from prctl.simulation.simulator import simulate_batch
from prctl.stability.growth_grid import FloquetGrid

__all__ = ["bistable_grid", "capture_grid", "speed_line", "SpeedLine"]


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


@dataclass(kw_only=True, frozen=True)
class SpeedLine:
    """The upright ship's Floquet line and its large orbits along the speed at one sea (ω, A_w), head seas.

    Attributes
    ----------
    U_eff : array
        The head-sea speeds [m/s].
    omega, A_w : float
        Wave frequency [rad/s] and amplitude [m] of the line.
    log_mu : array
        ln max|μ| of the upright orbit (max|μ| < 1: linearly stable).
    orbit : array
        Amplitude [rad] of the large roll orbit found at each speed (max |φ| over the late window), 0 where none
        is found: by the continuation (up and down in speed from every tongue, each run starting from the state
        the previous speed's run ended in) or from a start at ``phi0_max`` at rest.
    capture : array
        Smallest initial roll [rad] (at rest) that ends on the large orbit: 0 where the upright ship is unstable,
        +inf where no large orbit is found, elsewhere the bisection's upper end, at most the orbit's amplitude (a
        ship already rolling as much as the orbit is on it, even where no start at rest up to ``phi0_max`` is
        caught).
    settings : dict
        What produced it (times, level, bisections, φ0_max).
    """

    U_eff: np.ndarray
    omega: float
    A_w: float
    log_mu: np.ndarray
    orbit: np.ndarray
    capture: np.ndarray
    settings: dict

    def large_orbit_band(self) -> list[tuple[float, float]]:
        """The speed intervals [m/s] where a large orbit coexists with the linearly stable upright ship."""
        ok = (self.orbit > 0) & (self.log_mu <= 0)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(int), [0]])))
        return [(float(self.U_eff[a]), float(self.U_eff[b - 1])) for a, b in zip(edges[::2], edges[1::2],
                                                                                   strict=True)]


def speed_line(model: ShipModel, omega: float, A_w: float, U_eff, *, n_steps: int = 48, phi0_max_deg: float = 30.0,
               bisections: int = 5, t_grow: float = 1000.0, t_step: float = 400.0, t_final: float = 1000.0,
               window: float = 200.0, level_deg: float = 5.0) -> SpeedLine:
    """The Floquet line, the large orbits and their capture amplitudes along ``U_eff`` [m/s] at (ω [rad/s],
    A_w [m]) of ``model`` (head seas; the coefficients clamped outside the tables).

    The large orbit is followed by simulation, as a brute-force continuation: inside every run of linearly unstable
    speeds (a tongue) a run from 2° of roll grows for ``t_grow`` seconds at its most unstable speed; from its final
    state (all seven states, the wave's phase included) the next speed up runs ``t_step`` seconds, and so on while the
    roll over its last ``window`` seconds stays at or above ``level_deg`` (the orbit exists there; a capsize counts
    as caught and the next speed starts again from the last state that did not capsize); then down in the same way.
    This follows the stable orbit past a subcritical flip to its fold, where a start at one speed from rest, which
    the capture grid uses, may decay although the orbit exists (the basin of a large orbit need not contain a start
    at rest). A run from ``phi0_max_deg`` at rest at every linearly stable speed adds orbits not connected to a
    tongue. Capture amplitudes: bisection on φ0 at rest as :func:`capture_grid` (``bisections`` halvings, ``t_final``,
    ``window``), where the start from ``phi0_max_deg`` is caught; at most the orbit's amplitude.
    """
    from prctl.stability.ship_floquet import ship_floquet_batch

    U = np.asarray(U_eff, float)
    omega, A_w = float(omega), float(A_w)
    conds = [Condition(omega=omega, U=float(u), A_w=A_w) for u in U]
    L = np.log(np.array([f.verdict.max_abs for f in ship_floquet_batch(model, conds, n_steps=n_steps,
                                                                        extrapolate=True)]))
    level = np.radians(level_deg)
    orbit = np.zeros(len(U))

    def late(r, t_end):
        return np.inf if r.status == "capsized" else r.max_abs("phi", t_from=t_end - window)

    unstable = L > 0
    edges = np.flatnonzero(np.diff(np.concatenate([[0], unstable.astype(int), [0]])))
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        k0 = a + int(np.argmax(L[a:b]))
        r0 = simulate_batch(model, [Condition(omega=omega, U=float(U[k0]), A_w=A_w, phi0=np.radians(2.0))],
                            t_final=t_grow, h=1.0, extrapolate=True)[0]
        amp0 = late(r0, t_grow)
        if not amp0 >= level:
            continue
        orbit[k0] = max(orbit[k0], amp0)
        for step in (1, -1):
            x = r0.states[-1] if r0.status != "capsized" else None
            k = k0 + step
            while 0 <= k < len(U) and x is not None:
                r = simulate_batch(model, [Condition(omega=omega, U=float(U[k]), A_w=A_w)], t_final=t_step, h=1.0,
                                   x0=[x], extrapolate=True)[0]
                amp = late(r, t_step)
                if not amp >= level:
                    break
                orbit[k] = max(orbit[k], amp)
                if r.status != "capsized":
                    x = r.states[-1]
                k += step
    stable = np.flatnonzero(~unstable)
    cap = np.where(unstable, 0.0, np.inf)
    if stable.size:
        top = np.radians(phi0_max_deg)
        sims = simulate_batch(model, [Condition(omega=omega, U=float(U[i]), A_w=A_w, phi0=top) for i in stable],
                              t_final=t_final, h=1.0, extrapolate=True)
        big = np.array([late(r, t_final) for r in sims])
        from_top = big >= level
        orbit[stable[from_top]] = np.maximum(orbit[stable[from_top]], big[from_top])
        idx, bg = stable[from_top], big[from_top]
        lo, hi = np.zeros(len(idx)), np.full(len(idx), top)
        for _ in range(bisections if len(idx) else 0):
            mid = 0.5 * (lo + hi)
            sims = simulate_batch(model, [Condition(omega=omega, U=float(U[i]), A_w=A_w, phi0=float(p))
                                          for i, p in zip(idx, mid, strict=True)],
                                  t_final=t_final, h=1.0, extrapolate=True)
            lr = np.array([late(r, t_final) for r in sims])
            yes = (lr >= level) & (lr >= 0.75 * np.where(np.isfinite(bg), bg, mid))
            hi = np.where(yes, mid, hi)
            lo = np.where(yes, lo, mid)
        cap[idx] = hi
        exists = stable[orbit[stable] > 0]
        cap[exists] = np.minimum(cap[exists], np.where(np.isfinite(orbit[exists]), orbit[exists], top))
    settings = {"n_steps": n_steps, "phi0_max_deg": phi0_max_deg, "bisections": bisections, "t_grow_s": t_grow,
                "t_step_s": t_step, "t_final_s": t_final, "window_s": window, "level_deg": level_deg}
    return SpeedLine(U_eff=U, omega=omega, A_w=A_w, log_mu=L, orbit=orbit, capture=cap, settings=settings)
