"""Speed/heading guidance out of the instability tongue: the Floquet multiplier of the upright roll as data.

A :class:`StabilityMap` holds ln max|μ| (μ: Floquet multipliers of the upright orbit, so max|μ| < 1 is stable)
on a grid of the effective head-sea speed U_eff = −U cos χ [m/s], the wave frequency ω [rad/s] and the
amplitude A_w [m]. In this model the coefficients and ω_e depend on speed and heading only through U cos χ
(head-sea coefficients at U|cos χ|, ω_e = ω − ω² U cos χ / g), so one map serves the speed, the heading
and the combined actuator. It is computed from the core's Floquet grid of the controller's model
(:func:`prctl.stability.growth_grid.floquet_grid`, :func:`prctl.mpc.studies.stability_map`) and handed to the
controller as
plain data.

In the OCP, :meth:`StabilityMap.line` at the estimated (ω̂, Â_w) gives the values on the U_eff grid (a
parameter of the compiled NLP), and :func:`smooth_line` interpolates them smoothly (Gaussian kernel
regression, bandwidth one grid step), so that ln max|μ|(U_k) ≤ ln μ_target is a differentiable soft
constraint at every node.

**Basin-aware guidance** (``guidance="basin"``). The Floquet map knows only whether the upright ship is
*linearly* stable; beyond a subcritical edge of the tongue a large roll orbit coexists with it, and a ship that
already rolls more than the unstable orbit between them stays on the large one. With the map's ``capture``
(:func:`prctl.stability.bistability.capture_grid`: the smallest initial roll that ends on the large orbit, at every
point),
:func:`basin_line` marks as unsafe every linearly stable U_eff whose capture amplitude is at most ``margin`` times
the roll the ship has now, chooses the safe interval (stable to ``target`` and not unsafe) nearest to the present
U_eff — the one chosen before while it is still safe — and hands the NMPC a line that is the Floquet line inside
that interval and outside it rises with the distance from it, above the tongue's values, so that the soft
constraint leads the ship to the interval across whatever lies between (the tongue included) instead of to the
nearest linearly stable speed. Where no interval is safe the verdict is ``"no_safe_speed"`` and the line is the
Floquet line.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from prctl.errors import ConditionError
from prctl.model.third_order import Condition
from prctl.plant.actuated_ship import ACTUATOR_KINDS
from prctl.seas.waves import encounter_frequency
from prctl.stability.bistability import speed_line

__all__ = ["StabilityMap", "ModelStabilityMap", "GuidanceLine", "basin_line", "smooth_line", "MU_TARGET", "GUIDANCES",
           "default_guidance", "check_guidance"]

#: guidance of the speed/heading NMPC: the Floquet map alone, or the Floquet map and the large orbits' basins
GUIDANCES = ("floquet", "basin")


def default_guidance(kind: str) -> str | None:
    """The guidance a kind gets unless told otherwise: ``"basin"`` with a speed actuator (it plans the speed's
    exit from the tongue), ``"floquet"`` for the heading alone (whose reach in U_eff the basin guidance does not
    model), None for the tanks (no guidance)."""
    k = ACTUATOR_KINDS[kind]
    if not k.guided:
        return None
    return "basin" if k.speed else "floquet"


def check_guidance(kind: str, guidance: str | None) -> str | None:
    """The guidance of a ``kind`` run: ``guidance`` if it applies (None: :func:`default_guidance`); a guidance the
    kind cannot take is an error, not an echo."""
    if guidance is None:
        return default_guidance(kind)
    if guidance not in GUIDANCES:
        raise ConditionError(f"unknown guidance {guidance!r}; choose one of {', '.join(GUIDANCES)}")
    k = ACTUATOR_KINDS[kind]
    if not k.guided:
        raise ConditionError(f"the {kind!r} actuator has no speed/heading guidance (--guidance applies to speed, "
                             "heading, speed+heading)")
    if guidance == "basin" and not k.speed:
        raise ConditionError(f"the basin guidance plans a speed change; {kind!r} has no speed actuator")
    return guidance

#: the OCP keeps max|μ| at or below this (ln 0.97): a margin to the 0.99 the issue asks the result to meet,
#: for the smoothing of the map's edges and the estimate's error
MU_TARGET = 0.97


class _Lines:
    """What the guidance asks of a map: the Floquet line and the capture amplitudes on ``U_eff`` at a sea (ω, A_w)."""

    U_eff: np.ndarray

    def line(self, omega: float, A_w: float) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def capture_line(self, omega: float, A_w: float) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    @property
    def has_capture(self) -> bool:
        """Whether the map has the large orbits' capture amplitudes (the basin guidance needs them)."""
        raise NotImplementedError  # pragma: no cover - interface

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


@dataclass(kw_only=True, frozen=True)
class StabilityMap(_Lines):
    """ln max|μ| on (U_eff, ω, A_w); ``extrapolated[i]`` marks U_eff outside the tabulated speeds.

    A grid, interpolated bilinearly in (ω, A_w) at fixed U_eff and clamped to it: adequate where the tongue moves
    little across one ω step (synthetic maps, a fine grid; the paper ship's closed loops, measured with it); the closed
    loops of a ship from its hull use :class:`ModelStabilityMap`, which computes the lines at the estimated sea itself
    (on the S175 the tongue moves 2.5 m/s in U_eff between two ω rows 0.025 rad/s apart, and the bilinear line put its
    lower edge 0.6 m/s too low: issue 28)."""

    U_eff: np.ndarray
    omega: np.ndarray
    A_w: np.ndarray
    log_mu: np.ndarray  # (nU, nω, nA)
    U_table: tuple[float, float]
    capture: np.ndarray | None = None  # (nU, nω, nA) [rad], see prctl.stability.bistability.capture_grid

    @property
    def has_capture(self) -> bool:
        return self.capture is not None

    def describe(self) -> dict:
        """What a run's summary says of its guidance map."""
        return {"kind": "grid", "U_eff_m_s": [float(self.U_eff[0]), float(self.U_eff[-1])],
                "omega_rad_s": [float(self.omega[0]), float(self.omega[-1])], "n_omega": int(len(self.omega)),
                "A_w_m": [float(self.A_w[0]), float(self.A_w[-1])], "capture": self.has_capture}

    def line(self, omega: float, A_w: float) -> np.ndarray:
        """ln max|μ| on the U_eff grid at (ω, A_w), bilinear in (ω, A_w), clamped to the grid."""
        return self._bilinear(self.log_mu, omega, A_w)

    def capture_line(self, omega: float, A_w: float) -> np.ndarray:
        """The capture amplitude [rad] on the U_eff grid at (ω, A_w) (``capture`` required; +inf, "nothing large
        within reach", is taken as 90° for the interpolation)."""
        if self.capture is None:
            raise ValueError("this stability map has no capture amplitudes (prctl.stability.bistability.capture_grid)")
        return self._bilinear(np.minimum(self.capture, np.pi / 2), omega, A_w)

    def _bilinear(self, L: np.ndarray, omega: float, A_w: float) -> np.ndarray:
        om = float(np.clip(omega, self.omega[0], self.omega[-1]))
        A = float(np.clip(A_w, self.A_w[0], self.A_w[-1]))
        i = int(np.clip(np.searchsorted(self.omega, om) - 1, 0, len(self.omega) - 2)) if len(self.omega) > 1 else 0
        j = int(np.clip(np.searchsorted(self.A_w, A) - 1, 0, len(self.A_w) - 2))
        wo = 0.0 if len(self.omega) == 1 else (om - self.omega[i]) / (self.omega[i + 1] - self.omega[i])
        wa = (A - self.A_w[j]) / (self.A_w[j + 1] - self.A_w[j])
        i1 = min(i + 1, len(self.omega) - 1)
        return ((1 - wo) * ((1 - wa) * L[:, i, j] + wa * L[:, i, j + 1])
                + wo * ((1 - wa) * L[:, i1, j] + wa * L[:, i1, j + 1]))


class ModelStabilityMap(_Lines):
    """The guidance's lines computed from the controller's own model at the estimated sea, on demand.

    At a sea (ω [rad/s], A_w [m]), rounded to ``omega_resolution`` and ``A_w_resolution`` (the cache key; the lines
    are computed at the rounded values, so a run is deterministic), :func:`prctl.stability.bistability.speed_line`
    of ``model`` gives the Floquet line on ``U_eff`` (one batched Floquet call, ~0.03 s) and, when asked for, the
    large orbits and their capture amplitudes along it (a continuation by simulation from every tongue and a
    bisection from rest: 0.5-3 s on the S175). Nothing of the plant is used: the model is the controller's.

    Why not the grid (:class:`StabilityMap`): its rows are 0.025 rad/s apart in ω and the tongue, a band of
    encounter frequency, moves across U_eff by (1 + 2ωU/g)/(ω²/g) ≈ 50 m/s per rad/s of ω at 5 m/s, so interpolating
    two rows at fixed U_eff blends two tongues 1.2 m/s apart; the +inf of "no large orbit" blended as 90° made
    speeds in a bistable band look safe; and a single start from 30° at rest, which may lie outside a large orbit's
    basin, marked speeds inside the band as free. On the S175 (ω 0.5555 rad/s, A_w 1.5 m, issue 28) the map put the
    tongue's lower edge at 3.9 m/s (the continuation: 4.48) and chose 9.1-9.4 m/s, inside the band where the large
    orbit exists (7.67 m/s to beyond the actuator's 12 m/s): the ship arrived at 22° and stayed there.
    """

    def __init__(self, model, U_eff, *, U_table: tuple[float, float], capture: bool = True,
                 omega_resolution: float = 5e-4, A_w_resolution: float = 0.05, settings: dict | None = None):
        self.model = model
        self.U_eff = np.asarray(U_eff, float)
        self.U_table = tuple(U_table)
        self._capture = bool(capture)
        self.omega_resolution = float(omega_resolution)
        self.A_w_resolution = float(A_w_resolution)
        self.settings = dict(settings or {})
        self._lines: dict = {}
        self._speed_lines: dict = {}

    @property
    def has_capture(self) -> bool:
        return self._capture

    def describe(self) -> dict:
        """What a run's summary says of its guidance map: its kind, grid, resolutions and the seas computed so far."""
        return {"kind": "controller model at the estimated sea", "U_eff_m_s": [float(self.U_eff[0]),
                                                                                float(self.U_eff[-1])],
                "omega_resolution_rad_s": self.omega_resolution, "A_w_resolution_m": self.A_w_resolution,
                "capture": self.has_capture, "seas_floquet": len(set(self._lines) | set(self._speed_lines)),
                "seas_large_orbits": len(self._speed_lines)}

    def key(self, omega: float, A_w: float) -> tuple[float, float]:
        """The sea the lines are computed at: (ω, A_w) rounded to the resolutions (A_w ≥ 0, ω > 0)."""
        om = max(round(float(omega) / self.omega_resolution), 1) * self.omega_resolution
        A = max(round(float(A_w) / self.A_w_resolution), 0) * self.A_w_resolution
        return round(om, 9), round(A, 9)

    def line(self, omega: float, A_w: float) -> np.ndarray:
        """ln max|μ| on the U_eff grid at the rounded (ω, A_w)."""
        k = self.key(omega, A_w)
        if k in self._speed_lines:
            return self._speed_lines[k].log_mu
        if k not in self._lines:
            from prctl.stability.ship_floquet import ship_floquet_batch

            conds = [Condition(omega=k[0], U=float(u), A_w=k[1]) for u in self.U_eff]
            res = ship_floquet_batch(self.model, conds, n_steps=self.settings.get("n_steps", 48), extrapolate=True)
            self._lines[k] = np.log(np.array([f.verdict.max_abs for f in res]))
        return self._lines[k]

    def speed_line(self, omega: float, A_w: float):
        """The :class:`~prctl.stability.bistability.SpeedLine` (Floquet line, large orbits, capture) at the rounded
        (ω, A_w)."""
        if not self._capture:
            raise ValueError("this stability map was built without capture amplitudes")
        k = self.key(omega, A_w)
        if k not in self._speed_lines:
            self._speed_lines[k] = speed_line(self.model, k[0], k[1], self.U_eff, **self.settings)
        return self._speed_lines[k]

    def capture_line(self, omega: float, A_w: float) -> np.ndarray:
        """The capture amplitude [rad] on the U_eff grid (+inf: no large orbit found there)."""
        return self.speed_line(omega, A_w).capture


@dataclass(kw_only=True, frozen=True)
class GuidanceLine:
    """What the basin-aware guidance hands the NMPC at one sample.

    ``values``: the line on the map's U_eff grid (ln max|μ| inside ``interval``, rising outside it);
    ``verdict``: ``"floquet"`` (no large orbit within reach of the present roll: the Floquet line), ``"escape"``
    (steering to ``interval``) or ``"no_safe_speed"`` (every U_eff is unstable or caught: the Floquet line);
    ``interval``: the chosen safe U_eff interval [m/s] or None.
    """

    values: np.ndarray
    verdict: str
    interval: tuple[float, float] | None = None


def basin_line(smap: StabilityMap, omega: float, A_w: float, *, U_eff: float, roll_amplitude: float,
               margin: float = 1.5, keep_margin: float = 1.0, target: float = MU_TARGET,
               keep: tuple[float, float] | None = None, speed=None, slope_min: float = 0.2) -> GuidanceLine:
    """The basin-aware line at the estimated sea (ω [rad/s], A_w [m]), the present U_eff [m/s] and roll
    amplitude [rad] (see the module's notes).

    A linearly stable grid point U_j is safe when the roll the ship will have on arriving there, times
    ``margin``, stays below its capture amplitude. The arrival roll is the present one grown by the Floquet
    map along the way, ln a_j = ln a + Σ max(ln max|μ|(u), 0) · Δt(u)/T_e(u) over the grid points between (T_e =
    2π/ω_e, the multiplier's period; growth only — the upright ship's decay is no help to a ship on the large
    orbit), with Δt(u) the time the speed actuator ``speed`` (a
    :class:`~prctl.plant.actuators.SpeedActuator`: its lag T_U, limits and accelerations) needs per grid step at full
    order (the grid's U_eff taken as the speed: exact in head seas; with a heading change U_eff ≤ U and the
    reach is approximate); without ``speed`` the present roll is used. Of the safe points the one reached
    soonest decides the interval (the run of safe points around it); ``keep``, the interval chosen at the
    previous sample, is kept while any of its points is safe with ``keep_margin`` (hysteresis: no switching of
    sides while the estimate moves). ``slope_min``: the least rise of the line outside the interval [ln-units per m/s].
    """
    L = smap.line(omega, A_w)
    U = smap.U_eff
    cap = smap.capture_line(omega, A_w)
    stable = L <= 0.0
    if not (stable & (cap <= margin * roll_amplitude)).any():
        return GuidanceLine(values=L, verdict="floquet")
    lt = float(np.log(target))
    t_arr, growth = _arrival(L, U, omega, U_eff, speed)
    arrive = roll_amplitude * np.exp(growth)

    free = cap >= np.pi / 2 - 1e-9  # no large orbit reached from any start: the upright ship is the only state

    def safe_with(mg):  # and within the actuator's reach
        return (L <= lt) & (free | (mg * arrive < cap)) & np.isfinite(t_arr)

    def runs_of(ok):
        edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(int), [0]])))
        return [(a, b) for a, b in zip(edges[::2], edges[1::2], strict=True)]  # index ranges [a, b)

    chosen = None
    if keep is not None:
        ok = safe_with(keep_margin)
        for a, b in runs_of(ok):
            if U[a] <= keep[1] + 1e-9 and U[b - 1] >= keep[0] - 1e-9:
                chosen = (U[a], U[b - 1])
                break
    if chosen is None:
        ok = safe_with(margin)
        if not ok.any():
            return GuidanceLine(values=L, verdict="no_safe_speed")
        j = int(np.argmin(np.where(ok, t_arr, np.inf)))
        a, b = next(r for r in runs_of(ok) if r[0] <= j < r[1])
        chosen = (U[a], U[b - 1])
    d = np.array([_distance(u, chosen) for u in U])
    out = d > 0
    # rise outside the interval: above the Floquet line everywhere there, at least slope_min per m/s
    slope = float(np.max((L[out] - lt) / d[out], initial=0.0)) + slope_min
    values = np.where(out, np.maximum(L, lt + slope * d), L)
    return GuidanceLine(values=values, verdict="escape", interval=(float(chosen[0]), float(chosen[1])))


def _arrival(L, U, omega, U_now, speed):
    """(time [s] to reach each grid point at full order, Σ ln max|μ| · Δt/T_e on the way) from U_now."""
    if speed is None:  # no actuator model: distance as time, no growth
        return np.abs(U - U_now), np.zeros(len(U))
    t = np.zeros(len(U))
    G = np.zeros(len(U))
    for direction in (1, -1):
        idx = np.flatnonzero(U > U_now) if direction > 0 else np.flatnonzero(U < U_now)[::-1]
        u_prev, tt, gg = U_now, 0.0, 0.0
        for i in idx:
            du = abs(U[i] - u_prev)
            um = 0.5 * (U[i] + u_prev)
            if direction > 0:
                rate = min(speed.a_acc, max(speed.U_max - um, 0.0) / speed.T_U)
            else:
                rate = min(speed.a_dec, max(um - speed.U_min, 0.0) / speed.T_U)
            dt = du / rate if rate > 0 else np.inf
            we = encounter_frequency(omega, um)  # head seas: U_eff is the head-sea speed
            tt += dt
            lm = max(float(np.interp(um, U, L)), 0.0)  # growth only: decay needs the upright basin, not given
            gg += lm * dt * we / (2 * np.pi) if np.isfinite(dt) else (np.inf if lm > 0 else 0.0)
            t[i], G[i] = tt, gg
            u_prev = U[i]
    return t, G


def _distance(u: float, interval: tuple[float, float]) -> float:
    return float(max(interval[0] - u, 0.0, u - interval[1]))


def smooth_line(U, grid: np.ndarray, values) -> ca.SX | ca.MX:
    """Gaussian-kernel (Nadaraya-Watson) interpolation of ``values`` (symbolic, on ``grid``) at symbolic U.

    Bandwidth: one grid step; smooth (C∞) in U and linear in the values, so the NLP is built once and
    the values are a parameter.
    """
    bw = float(np.mean(np.diff(grid)))
    w = ca.exp(-0.5 * ((U - ca.DM(grid).T) / bw) ** 2)  # 1 x n
    return ca.mtimes(w, values) / ca.sum2(w)
