"""A polar map of parametric-roll risk as data, and the operator guidance it gives: the nearest safe (speed, heading).

A :class:`PolarMap` is the frozen content of ``prctl polar``'s ``polar.nc`` (:func:`read_polar_map`): for one ship,
one sea state (JONSWAP Hs, Tp, γ) and one roll threshold, the estimated probability that the roll exceeds the
threshold within the exposure time, with its Clopper-Pearson interval, on a grid of ship speeds × wave headings χ
(the direction the waves travel relative to the bow: 180° head seas, 0° following seas). It lives in the core
because both the polar study (:mod:`prctl.analysis.polar`, ``prctl polar --at``) and the supervisor
(:mod:`prctl.mpc.supervisor`) use it, and they may not import each other.

:meth:`PolarMap.nearest_safe` is the guidance. Its rules, all stated in its result:

* **safe** means the upper end ``p_high`` of the cell's binomial interval is at most ``max_risk`` — not the point
  estimate: a cell whose 8 realisations never exceeded the threshold has ``p_exceed`` 0 but ``p_high`` 0.37 (95 %),
  and is not shown safe at a level of 0.2 by so few runs. When no cell can be safe because the map's realisations
  are too few for ``max_risk`` even with no exceedance at all, the result says so and how many would be needed.
* **nearest** is the least change of course and speed, d = √((ΔU / speed_scale)² + (Δχ / heading_scale)²), ΔU the
  change of speed [m/s], Δχ the smallest change of heading [deg] (at most 180°); the two scales are keyword-only
  and given with every result (default 1 m/s ≙ 10°: a speed change of 1 m/s counts as much as a 10° change of
  course). Only computed cells are candidates (no interpolation between them); the present point's own estimate is
  its nearest cell's, named with its distance.
* **symmetric**: χ and 360° − χ are mirror images, so every cell at χ is also a candidate at 360° − χ; the advice at
  360° − χ is the mirror of the advice at χ. Ties (equal distance) go to the lower ``p_high``, then the smaller speed
  change, the lower speed, the heading nearer head seas, and last the heading in [0°, 180°]; the other equally near
  cells are listed as ``alternatives``.
* **range**: a present speed or (folded) heading outside the map's grid is reported with the excess.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from prctl.errors import ConditionError, DataError

__all__ = ["PolarMap", "PolarAdvice", "read_polar_map", "fold_heading", "heading_change_deg",
           "DEFAULT_SPEED_SCALE_M_S", "DEFAULT_HEADING_SCALE_DEG", "DEFAULT_MAX_RISK", "DEFAULT_SEA_TOLERANCE"]

#: the guidance's metric by default: 1 m/s of speed change counts as much as 10 deg of course change
DEFAULT_SPEED_SCALE_M_S = 1.0
DEFAULT_HEADING_SCALE_DEG = 10.0
#: the CLI's default risk level: p_high <= 0.2 (a cell with 0 exceedances in 20 realisations has p_high 0.168 at 95 %)
DEFAULT_MAX_RISK = 0.2
#: a map is used for a sea whose Hs, Tp and gamma each lie within this relative tolerance of the map's
DEFAULT_SEA_TOLERANCE = 0.05

_CELL_KEYS = ("speed_m_s", "heading_deg", "p_exceed", "p_low", "p_high")


def fold_heading(heading_deg: float) -> float:
    """χ folded into [0, 180] deg (χ and 360° − χ are mirror images; 360° is 0°)."""
    c = float(heading_deg) % 360.0
    return 360.0 - c if c > 180.0 else c


def heading_change_deg(from_deg: float, to_deg: float) -> float:
    """The signed smallest change of the heading χ from ``from_deg`` to ``to_deg``, in (−180, 180] deg."""
    d = (float(to_deg) - float(from_deg)) % 360.0
    return d - 360.0 if d > 180.0 else d


def _k0_upper(n: int, confidence: float) -> float:
    """The Clopper-Pearson upper bound with no exceedance in n runs: 1 − (α/2)^(1/n)."""
    return 1.0 - ((1.0 - confidence) / 2.0) ** (1.0 / n)


def _runs_needed(max_risk: float, confidence: float) -> int | None:
    """The fewest runs whose upper bound with no exceedance is at most ``max_risk`` (None for max_risk 0)."""
    if max_risk <= 0:
        return None
    return int(math.ceil(math.log((1.0 - confidence) / 2.0) / math.log(1.0 - max_risk) - 1e-12))


@dataclass(frozen=True, kw_only=True)
class PolarAdvice:
    """The guidance at one present point (:meth:`PolarMap.nearest_safe`); :meth:`as_dict` for JSON.

    Attributes
    ----------
    at : dict
        The present point: ``speed_m_s``, ``heading_deg``.
    at_cell : dict or None
        The map's nearest cell to it (its estimate for the present point), with ``distance``.
    outside : dict or None
        Where the present point lies outside the map's grid: ``speed_m_s`` and/or ``heading_deg`` excess (positive:
        above the largest, negative: below the smallest; the heading folded into [0, 180]).
    safe : dict or None
        The advised cell (``speed_m_s``, ``heading_deg``, ``p_exceed``, ``p_low``, ``p_high``); None: no cell is safe.
    change : dict or None
        ``speed_m_s`` (ΔU), ``turn_deg`` (signed change of χ), ``distance`` (the metric).
    alternatives : tuple of dict
        Other cells at the same distance (e.g. the mirror heading).
    reason : str or None
        Why no cell is safe.
    settings : dict
        The criterion, the metric's scales, the constraints, and the map's provenance.
    """

    at: dict
    at_cell: dict | None
    outside: dict | None
    safe: dict | None
    change: dict | None
    alternatives: tuple
    reason: str | None
    settings: dict

    def as_dict(self) -> dict:
        return {"at": self.at, "at_cell": self.at_cell, "outside": self.outside, "safe": self.safe,
                "change": self.change, "alternatives": list(self.alternatives), "reason": self.reason,
                **self.settings}


def _ro(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, kw_only=True)
class PolarMap:
    """P(roll > threshold) of one ship in one sea state over speed × heading (frozen; arrays read-only).

    Attributes
    ----------
    ship, model : str
        The ship's name and the model family that computed the map.
    Hs_m, Tp_s, gamma : float
        The JONSWAP sea [m, s, -].
    threshold_deg : float
        The roll level [deg].
    hours : float
        Exposure per realisation [h].
    realisations : int
        Realisations per cell.
    confidence : float
        Of the intervals.
    speeds_m_s : (n_U,) array
        Ship speeds [m/s] (distinct, non-negative).
    headings_deg : (n_χ,) array
        Wave headings [deg] in [0, 360] (distinct).
    p_exceed, p_low, p_high : (n_U, n_χ) arrays
        The estimate and its interval; NaN where the cell failed (never safe).
    source : str
        Where the map was read from ("" when built in memory).
    """

    ship: str
    model: str
    Hs_m: float
    Tp_s: float
    gamma: float
    threshold_deg: float
    hours: float
    realisations: int
    confidence: float
    speeds_m_s: np.ndarray
    headings_deg: np.ndarray
    p_exceed: np.ndarray
    p_low: np.ndarray
    p_high: np.ndarray
    source: str = ""
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        where = f" ({self.source})" if self.source else ""
        for k in ("speeds_m_s", "headings_deg", "p_exceed", "p_low", "p_high"):
            object.__setattr__(self, k, _ro(getattr(self, k)))
        U, c = self.speeds_m_s, self.headings_deg
        if U.ndim != 1 or c.ndim != 1 or U.size == 0 or c.size == 0:
            raise DataError(f"a polar map needs at least one speed and one heading{where}")
        if not (np.all(np.isfinite(U)) and np.all(U >= 0) and np.unique(U).size == U.size):
            raise DataError(f"the polar map's speeds must be distinct, finite and >= 0 m/s, got {list(U)}{where}")
        if not (np.all(np.isfinite(c)) and np.all((c >= 0) & (c <= 360)) and np.unique(c).size == c.size):
            raise DataError(f"the polar map's headings must be distinct and in [0, 360] deg, got {list(c)}{where}")
        for k in ("p_exceed", "p_low", "p_high"):
            a = getattr(self, k)
            if a.shape != (U.size, c.size):
                raise DataError(f"the polar map's {k} has shape {a.shape}, expected {(U.size, c.size)}{where}")
        P, lo, hi = self.p_exceed, self.p_low, self.p_high
        ok = np.isfinite(P)
        if not (np.array_equal(ok, np.isfinite(lo)) and np.array_equal(ok, np.isfinite(hi))):
            raise DataError(f"the polar map's p_exceed, p_low and p_high must be missing in the same cells{where}")
        if np.any((lo[ok] < -1e-12) | (lo[ok] > P[ok] + 1e-12) | (P[ok] > hi[ok] + 1e-12) | (hi[ok] > 1 + 1e-12)):
            raise DataError(f"the polar map's intervals must satisfy 0 <= p_low <= p_exceed <= p_high <= 1{where}")
        for k in ("Hs_m", "Tp_s", "gamma", "threshold_deg", "hours"):
            v = getattr(self, k)
            if not (np.isfinite(v) and v > 0):
                raise DataError(f"the polar map's {k} must be positive, got {v}{where}")
        if int(self.realisations) < 1 or not 0 < self.confidence < 1:
            raise DataError(f"the polar map's realisations must be >= 1 and its confidence in (0, 1){where}")
        # a heading and its mirror are one physical case: both given, both must agree
        f = np.array([fold_heading(v) for v in c])
        for j in range(c.size):
            for k in range(j + 1, c.size):
                if f[j] == f[k] and not all(np.allclose(a[:, j], a[:, k], rtol=0, atol=1e-12, equal_nan=True)
                                            for a in (P, lo, hi)):
                    raise DataError(f"the polar map gives headings {c[j]:g} and {c[k]:g} deg (mirror images) "
                                    f"different risks{where}")

    # ------------------------------------------------------------------ checks of use
    def provenance(self) -> dict:
        return {"ship": self.ship, "model": self.model, "Hs_m": float(self.Hs_m), "Tp_s": float(self.Tp_s),
                "gamma": float(self.gamma), "threshold_deg": float(self.threshold_deg), "hours": float(self.hours),
                "realisations": int(self.realisations), "confidence": float(self.confidence),
                "speeds_m_s": [float(v) for v in self.speeds_m_s],
                "headings_deg": [float(v) for v in self.headings_deg], "source": self.source}

    def check_ship(self, ship: str):
        """A map of another ship is an error."""
        if str(ship) != str(self.ship):
            raise ConditionError(f"the polar map{self._src()} is of ship {self.ship!r}, not {ship!r}")

    def check_sea(self, Hs_m: float, Tp_s: float, gamma: float, *, tolerance: float = DEFAULT_SEA_TOLERANCE):
        """The sea (Hs, Tp, γ) must be the map's within ``tolerance`` (relative, each)."""
        if not 0 <= tolerance < 1:
            raise ConditionError(f"the sea-state tolerance must lie in [0, 1), got {tolerance}")
        bad = [f"{name} {v:g} (map {m:g})" for name, v, m in (("Hs", Hs_m, self.Hs_m), ("Tp", Tp_s, self.Tp_s),
                                                             ("gamma", gamma, self.gamma))
               if abs(float(v) / float(m) - 1.0) > tolerance + 1e-12]
        if bad:
            raise ConditionError(f"the sea differs from the polar map's{self._src()} by more than "
                                 f"{100 * tolerance:g} %: {', '.join(bad)}")

    def _src(self) -> str:
        return f" {self.source}" if self.source else ""

    def folded_headings(self) -> np.ndarray:
        return np.array([fold_heading(v) for v in self.headings_deg])

    # ------------------------------------------------------------------ the guidance
    def _candidates(self):
        """(speed, heading, p_exceed, p_low, p_high) of every computed cell and of its mirror image."""
        seen = set()
        for i, U in enumerate(self.speeds_m_s):
            for j, c in enumerate(self.headings_deg):
                if not np.isfinite(self.p_high[i, j]):
                    continue
                f = fold_heading(c)
                for h in sorted({f, (360.0 - f) % 360.0}):
                    if (float(U), h) not in seen:
                        seen.add((float(U), h))
                        yield (float(U), h, float(self.p_exceed[i, j]), float(self.p_low[i, j]),
                               float(self.p_high[i, j]))

    def nearest_safe(self, speed_m_s: float, heading_deg: float, *, max_risk: float,
                     speed_scale_m_s: float = DEFAULT_SPEED_SCALE_M_S,
                     heading_scale_deg: float = DEFAULT_HEADING_SCALE_DEG, turn: bool = True,
                     speed_range_m_s: tuple[float, float] | None = None) -> PolarAdvice:
        """The cell nearest to the present (speed, heading) whose ``p_high`` is at most ``max_risk``.

        Parameters
        ----------
        speed_m_s, heading_deg : float
            The present speed [m/s] and wave heading χ [deg] (180 head seas).
        max_risk : float
            A cell is safe when the upper end of its interval is at most this, in [0, 1).
        speed_scale_m_s, heading_scale_deg : float
            The metric √((ΔU/speed_scale)² + (Δχ/heading_scale)²) [m/s, deg].
        turn : bool
            False: only cells at the present heading (or its mirror) are candidates (a speed change alone).
        speed_range_m_s : (float, float), optional
            Only speeds in this range are candidates (e.g. what a speed actuator reaches) [m/s].
        """
        U0, c0 = float(speed_m_s), float(heading_deg)
        if not (np.isfinite(U0) and U0 >= 0 and np.isfinite(c0) and 0 <= c0 <= 360):
            raise ConditionError(f"the present point must have a speed >= 0 m/s and a heading in [0, 360] deg, got "
                                 f"{speed_m_s}, {heading_deg}")
        if not (np.isfinite(max_risk) and 0 <= max_risk < 1):
            raise ConditionError(f"max_risk must lie in [0, 1), got {max_risk}")
        if not (speed_scale_m_s > 0 and heading_scale_deg > 0):
            raise ConditionError("the metric's speed and heading scales must be positive")
        if speed_range_m_s is not None and not 0 <= speed_range_m_s[0] <= speed_range_m_s[1]:
            raise ConditionError(f"speed_range_m_s must be (low, high) with 0 <= low <= high, got {speed_range_m_s}")
        c0 = c0 % 360.0

        def dist(U, h):
            return float(np.hypot((U - U0) / speed_scale_m_s, abs(heading_change_deg(c0, h)) / heading_scale_deg))

        def cell(U, h, p, lo, hi, **more):
            return {"speed_m_s": U, "heading_deg": h, "p_exceed": p, "p_low": lo, "p_high": hi, **more}

        cands = list(self._candidates())
        here = min(cands, key=lambda r: (dist(r[0], r[1]), r[0], r[1]), default=None)
        at_cell = None if here is None else cell(*here, distance=dist(here[0], here[1]))
        outside = {}
        Umin, Umax = float(self.speeds_m_s.min()), float(self.speeds_m_s.max())
        if U0 > Umax or U0 < Umin:
            outside["speed_m_s"] = U0 - Umax if U0 > Umax else U0 - Umin
        f0, fmin, fmax = fold_heading(c0), float(self.folded_headings().min()), float(self.folded_headings().max())
        if f0 > fmax or f0 < fmin:
            outside["heading_deg"] = f0 - fmax if f0 > fmax else f0 - fmin
        pool = cands
        if not turn:
            pool = [r for r in pool if abs(heading_change_deg(c0, r[1])) < 1e-9]
        if speed_range_m_s is not None:
            pool = [r for r in pool if speed_range_m_s[0] - 1e-9 <= r[0] <= speed_range_m_s[1] + 1e-9]
        safe = [r for r in pool if r[4] <= max_risk]
        best, alts, change, reason = None, (), None, None
        if safe:
            d = {r: dist(r[0], r[1]) for r in safe}
            dmin = min(d.values())
            tied = [r for r in safe if d[r] <= dmin * (1 + 1e-12) + 1e-12]
            tied.sort(key=lambda r: (r[4], abs(r[0] - U0), r[0], abs(heading_change_deg(r[1], 180.0)),
                                     0 if r[1] <= 180.0 else 1, r[1]))
            b = tied[0]
            best = cell(*b)
            alts = tuple(cell(*r) for r in tied[1:])
            change = {"speed_m_s": b[0] - U0, "turn_deg": heading_change_deg(c0, b[1]), "distance": d[b]}
        else:
            reason = self._no_safe_reason(pool, max_risk, turn=turn, speed_range_m_s=speed_range_m_s, f0=f0)
        settings = {
            "max_risk": float(max_risk),
            "criterion": f"safe: p_high (upper end of the {100 * self.confidence:g} % Clopper-Pearson interval) <= "
                         "max_risk",
            "metric": "sqrt((dU / speed_scale_m_s)^2 + (dchi / heading_scale_deg)^2), dchi the smallest change of "
                      "heading; only computed cells (and their mirror headings) are candidates",
            "speed_scale_m_s": float(speed_scale_m_s), "heading_scale_deg": float(heading_scale_deg),
            "turn": bool(turn), "speed_range_m_s": None if speed_range_m_s is None else
            [float(v) for v in speed_range_m_s],
            "failed_cells": int(np.sum(~np.isfinite(self.p_high))), "map": self.provenance()}
        return PolarAdvice(at={"speed_m_s": U0, "heading_deg": float(heading_deg)}, at_cell=at_cell,
                           outside=outside or None, safe=best, change=change, alternatives=alts, reason=reason,
                           settings=settings)

    def _no_safe_reason(self, pool, max_risk, *, turn, speed_range_m_s, f0) -> str:
        n, conf = int(self.realisations), float(self.confidence)
        floor = _k0_upper(n, conf)
        if floor > max_risk:
            need = _runs_needed(max_risk, conf)
            more = "no number of realisations" if need is None else f"at least {need}"
            return (f"no cell can be shown safe at max_risk {max_risk:g}: with {n} realisations per cell even no "
                    f"exceedance gives p_high {floor:.3f} ({100 * conf:g} %); that needs {more} realisations")
        if not pool:
            why = []
            if not turn:
                near = min(abs(fold_heading(h) - f0) for h in self.headings_deg)
                why.append(f"the map has no computed cell at the present heading {f0:g} deg (folded; nearest map "
                           f"heading {near:g} deg away)" if near > 1e-9 else "no computed cell at this heading")
            if speed_range_m_s is not None:
                why.append(f"speeds restricted to {speed_range_m_s[0]:g}-{speed_range_m_s[1]:g} m/s")
            return "no candidate cell: " + "; ".join(why)
        lowest = min(r[4] for r in pool)
        return f"no candidate cell has p_high <= {max_risk:g} (the lowest is {lowest:.3f})"


def read_polar_map(path: str | Path) -> PolarMap:
    """The map of ``prctl polar``'s ``polar.nc`` (a file, or a folder holding one); every problem a
    :class:`~prctl.errors.DataError` naming the file."""
    p = Path(path)
    if p.is_dir():
        p = p / "polar.nc"
    if not p.is_file():
        raise DataError(f"no polar map at {path} (give prctl polar's polar.nc or its folder)")
    import xarray as xr

    try:
        with xr.open_dataset(p, engine="h5netcdf") as ds:
            ds.load()
    except (OSError, ValueError) as e:
        raise DataError(f"{p} is not a readable NetCDF polar map: {e}") from None
    need = ("p_exceed", "p_low", "p_high")
    missing = [k for k in need if k not in ds] + [k for k in ("speed", "heading") if k not in ds.coords]
    attrs = ("ship", "model", "Hs_m", "Tp_s", "gamma", "threshold_deg", "hours", "realisations", "confidence")
    missing += [k for k in attrs if k not in ds.attrs]
    if missing:
        raise DataError(f"{p} is not a polar map of prctl polar: it lacks {', '.join(missing)}")
    for k in need:
        if ds[k].dims != ("speed", "heading"):
            raise DataError(f"{p}: {k} must have the dimensions (speed, heading), got {ds[k].dims}")
    a = ds.attrs
    try:
        extra = {k: (json.loads(v) if isinstance(v, str) and v[:1] in "[{" else v) for k, v in a.items()
                 if k not in attrs}
        extra = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in extra.items()}
        return PolarMap(ship=str(a["ship"]), model=str(a["model"]), Hs_m=float(a["Hs_m"]), Tp_s=float(a["Tp_s"]),
                        gamma=float(a["gamma"]), threshold_deg=float(a["threshold_deg"]), hours=float(a["hours"]),
                        realisations=int(a["realisations"]), confidence=float(a["confidence"]),
                        speeds_m_s=ds["speed"].values, headings_deg=ds["heading"].values,
                        p_exceed=ds["p_exceed"].values, p_low=ds["p_low"].values, p_high=ds["p_high"].values,
                        source=str(p), extra=extra)
    except (TypeError, ValueError) as e:
        if isinstance(e, DataError):
            raise
        raise DataError(f"{p}: malformed polar map: {e}") from None
