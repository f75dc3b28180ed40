"""Polar charts of parametric-roll risk: P(roll > threshold) over ship speed × heading in a sea state.

For a ship (its hull model: forces from the instantaneous wetted hull in waves from any heading, see
:mod:`prctl.model.hull_model`), a long-crested JONSWAP sea (Hs, Tp, γ) and a roll threshold, every cell (speed U,
heading χ) runs R realisations of the sea for the exposure T from the upright ship (φ0 = 0.5°, the disturbance
that reveals instability in head and following seas) and counts those whose largest |φ| exceeds the threshold:
``p_exceed`` = k/R with the exact Clopper-Pearson interval.

* Heading χ: the direction the waves travel relative to the bow, prctl's convention (180° head seas, 0° following
  seas, 90° waves from starboard). χ and 360° − χ are mirror images (the sea mirrored across the centreline, the
  initial roll too): a heading beyond 180° is computed as its mirror and says so (``mirror_of_deg``).
* Realisation r of every cell has the seed ``seed + r`` (common random numbers: the cells differ by the ship's
  speed and heading, not by the draw), the same seeds as ``prctl exceedance``, so the head-sea column equals
  :func:`hull_exceedance` at those speeds exactly.
* The encounter period of the sea's peak, T_E = 2π/|ω_p − k_p U cos χ|, and its ratio to the natural roll period
  T_R = 2π/ω_0 are given with every cell: IMO MSC.1/Circ.1228 (guidance to the master) warns of parametric roll
  when T_E is about half the roll period and of synchronous roll when it is about equal (in waves longer than 0.8 L
  and higher than 0.04 L); the plot overlays those two loci for comparison (the circular's text as summarised in
  the project's background notes; no band width is taken from it).

Everything runs on :func:`prctl.study_runner.run_tasks` (serial, local processes or a dask scheduler; resumable, a
cell recorded once when it finishes).
"""

from __future__ import annotations

import functools
import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from prctl._runtime.formats import save_figure, write_csv
from prctl.errors import ConditionError
from prctl.seas.spectra import Jonswap
from prctl.simulation.sea_runs import SeaRun
from prctl.study_runner import Workspace, run_tasks

from .exceedance import check_monte_carlo

__all__ = ["PolarSpec", "PolarResult", "polar_map", "polar_cell", "hull_exceedance", "nearest_safe", "write_polar",
           "plot_polar", "POLAR_COLUMNS"]

#: the columns of polar.csv (units in the names)
POLAR_COLUMNS = ["speed_m_s", "heading_deg", "p_exceed", "p_low", "p_high", "exceeded", "realisations",
                 "median_max_roll_deg", "max_max_roll_deg", "capsize_fraction", "encounter_period_peak_s",
                 "encounter_to_roll_period", "mirror_of_deg", "bem_grid_energy_fraction", "status"]


@dataclass(kw_only=True, frozen=True)
class PolarSpec:
    """A polar map's settings.

    Attributes
    ----------
    ship : str
    Hs, Tp, gamma : float
        JONSWAP significant height [m], peak period [s], peak enhancement [-].
    speeds_m_s : tuple of float
        Ship speeds [m/s].
    headings_deg : tuple of float
        Headings χ [deg] in [0, 360] (180 head seas, 0 following seas).
    hours : float
        Exposure per realisation [h].
    realisations : int
    threshold_deg : float
        Roll level [deg].
    seed : int
        First seed (realisation r: ``seed + r``).
    n_components : int
        Components per realisation (equal-energy).
    h : float
        RK4 step [s].
    phi0_deg : float
        Initial roll [deg].
    confidence : float
        Of the Clopper-Pearson intervals.
    capsize_deg : float
        A run beyond this roll stops and counts as exceeding every level below it.
    """

    ship: str
    Hs: float
    Tp: float
    speeds_m_s: tuple
    headings_deg: tuple
    hours: float = 1.0
    realisations: int = 20
    threshold_deg: float = 20.0
    seed: int = 1
    gamma: float = 3.3
    n_components: int = 40
    h: float = 0.5
    phi0_deg: float = 0.5
    confidence: float = 0.95
    capsize_deg: float = 60.0

    def validate(self, model) -> Jonswap:
        """Every value checked before any work (the hull model's own data: speeds within its damping table,
        headings other than head seas only with its BEM headings table)."""
        if not self.speeds_m_s or not self.headings_deg:
            raise ConditionError("give at least one speed and one heading")
        for U in self.speeds_m_s:
            if not (np.isfinite(U) and U >= 0):
                raise ConditionError(f"speeds must be finite and non-negative, got {U} m/s")
            model.damping_at(float(U))
        for c in self.headings_deg:
            if not (np.isfinite(c) and 0 <= c <= 360):
                raise ConditionError(f"headings must lie in [0, 360] deg, got {c}")
            model.check_heading(np.radians(c))
        if len(set(self.speeds_m_s)) != len(self.speeds_m_s) or len(set(self.headings_deg)) != len(self.headings_deg):
            raise ConditionError("speeds and headings must not repeat")
        check_monte_carlo(hours=self.hours, h=self.h, confidence=self.confidence, realisations=self.realisations,
                          n_components=self.n_components)
        if not 0 < self.threshold_deg < self.capsize_deg:
            raise ConditionError(f"threshold_deg must lie in (0, {self.capsize_deg:g}) deg, got {self.threshold_deg}")
        return Jonswap(float(self.Hs), float(self.Tp), float(self.gamma))

    def settings(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}


@dataclass(kw_only=True, frozen=True)
class PolarResult:
    """A polar map: one row per (speed, heading) cell as :data:`POLAR_COLUMNS`, with the settings and the
    model's notes."""

    spec: PolarSpec
    rows: tuple
    model: str
    omega_0_rad_s: float
    notes: tuple
    #: the ship's gravity [m/s²] (the Circ.1228 loci's wave celerity)
    g_m_s2: float = 9.81

    @property
    def status(self) -> str:
        return "ok" if all(r["status"] == "ok" for r in self.rows) else "partial"

    def to_map(self, source: str = ""):
        """The map as the core's frozen :class:`~prctl.plant.polar_map.PolarMap` (what ``polar.nc`` holds)."""
        from prctl.plant.polar_map import PolarMap

        s = self.spec
        return PolarMap(ship=s.ship, model=self.model, Hs_m=float(s.Hs), Tp_s=float(s.Tp), gamma=float(s.gamma),
                        threshold_deg=float(s.threshold_deg), hours=float(s.hours), realisations=int(s.realisations),
                        confidence=float(s.confidence), speeds_m_s=np.array(s.speeds_m_s, float),
                        headings_deg=np.array(s.headings_deg, float), p_exceed=self.grid("p_exceed"),
                        p_low=self.grid("p_low"), p_high=self.grid("p_high"), source=source)

    def grid(self, key: str) -> np.ndarray:
        """Column ``key`` as (n_speeds, n_headings) in the spec's order (NaN where a cell failed)."""
        idx = {(r["speed_m_s"], r["heading_deg"]): r for r in self.rows}
        g = np.full((len(self.spec.speeds_m_s), len(self.spec.headings_deg)), np.nan)
        for i, U in enumerate(self.spec.speeds_m_s):
            for j, c in enumerate(self.spec.headings_deg):
                r = idx.get((float(U), float(c)))
                if r is not None and r["status"] == "ok":
                    g[i, j] = float(r[key])
        return g


def _fold(heading_deg: float) -> tuple[float, float | None]:
    """The heading computed (in [0, 180]) and, beyond 180°, the heading it mirrors."""
    c = float(heading_deg)
    return (360.0 - c, 360.0 - c) if c > 180.0 else (c, None)


def _runs(spec: PolarSpec, spectrum: Jonswap, U: float, chi: float, phi0: float) -> list[SeaRun]:
    return [SeaRun(sea=spectrum.realise(spec.n_components, seed=spec.seed + r), U=float(U), chi=float(chi),
                   phi0=float(phi0)) for r in range(int(spec.realisations))]


def hull_exceedance(model, spec: PolarSpec, U: float, heading_deg: float, *, compiled: bool = True) -> dict:
    """The largest roll of every realisation at one (speed, heading) and the exceedance of ``spec``'s threshold:
    a dict with ``max_roll_deg`` (R,), ``exceeded``, ``p_exceed``, ``p_low``, ``p_high``, ``capsize_fraction``
    and ``bem_grid_energy_fraction`` (the realisations' mean share of energy inside the BEM frequency grid)."""
    from prctl.simulation.hull_sea import hull_sea_max_roll

    from .exceedance import clopper_pearson

    spectrum = spec.validate(model)
    c, _ = _fold(heading_deg)
    runs = _runs(spec, spectrum, U, np.radians(c), np.radians(spec.phi0_deg))
    mx = np.degrees(hull_sea_max_roll(model, runs, duration=spec.hours * 3600, h=spec.h,
                                      capsize_deg=spec.capsize_deg, compiled=compiled))
    k, n = int(np.sum(mx > spec.threshold_deg)), int(mx.size)
    lo, hi = clopper_pearson(k, n, spec.confidence)
    w = model.data.omega_bem
    frac = float(np.mean([np.sum(r.sea.amplitude[(r.sea.omega >= w[0]) & (r.sea.omega <= w[-1])] ** 2)
                          / np.sum(r.sea.amplitude**2) for r in runs]))
    return {"max_roll_deg": mx, "exceeded": k, "realisations": n, "p_exceed": k / n, "p_low": float(lo),
            "p_high": float(hi), "bem_grid_energy_fraction": frac,
            "capsize_fraction": float(np.mean(mx >= spec.capsize_deg * (1 - 1e-9)))}  # capsized: the angle itself


def polar_cell(model, spec: PolarSpec, U: float, heading_deg: float, *, compiled: bool = True) -> dict:
    """One row of the map (:data:`POLAR_COLUMNS`)."""
    ex = hull_exceedance(model, spec, U, heading_deg, compiled=compiled)
    c, mirror = _fold(heading_deg)
    spectrum = Jonswap(float(spec.Hs), float(spec.Tp), float(spec.gamma))
    wp = spectrum.omega_peak
    we = wp - wp**2 / model.data.g * U * np.cos(np.radians(c))
    TE = float(2 * np.pi / abs(we)) if we != 0 else float("inf")
    TR = 2 * np.pi / model.roll_natural_frequency()
    return {"speed_m_s": float(U), "heading_deg": float(heading_deg), "p_exceed": ex["p_exceed"],
            "p_low": ex["p_low"], "p_high": ex["p_high"], "exceeded": ex["exceeded"],
            "realisations": ex["realisations"],
            "median_max_roll_deg": float(np.median(ex["max_roll_deg"])),
            "max_max_roll_deg": float(np.max(ex["max_roll_deg"])), "capsize_fraction": ex["capsize_fraction"],
            "encounter_period_peak_s": TE, "encounter_to_roll_period": TE / TR,
            "mirror_of_deg": "" if mirror is None else mirror,
            "bem_grid_energy_fraction": ex["bem_grid_energy_fraction"], "status": "ok"}


def _hull_loader(ship):
    from prctl.hull.ship import load_model

    return load_model(ship or "container-2007", family="hull")


def _polar_task(spec: PolarSpec, compiled: bool, p: dict, ws: Workspace) -> dict:
    model = ws.get(("hull-model", spec.ship), lambda: _hull_loader(spec.ship))
    return polar_cell(model, spec, p["U"], p["heading_deg"], compiled=compiled)


def polar_map(model, spec: PolarSpec, out: str | Path, *, workers: int | None = 1, scheduler: str | None = "serial",
              compiled: bool = True, resume: bool = True, progress=None) -> PolarResult:
    """Run every cell of ``spec`` (speeds × headings) into ``out/cells.csv`` (resumable) and return the map.

    ``model`` is the ship's hull model in this process (validation and the serial run); local processes or a dask
    scheduler build their own. Mirrored headings (beyond 180°) take the row of their mirror when it is in the map
    too (computed once), else are computed as their mirror.
    """
    spec.validate(model)
    cells = [(float(U), float(c)) for U in spec.speeds_m_s for c in spec.headings_deg]
    need = []
    for U, c in cells:
        f, _ = _fold(c)
        if (U, f) not in need:
            need.append((U, f))
    points = [{"point": i, "U": U, "heading_deg": c} for i, (U, c) in enumerate(need)]
    ws = Workspace()
    ws.get(("hull-model", spec.ship), lambda: model)
    meta = {"study": "polar", "model": "hull", **spec.settings(), "compiled": bool(compiled)}
    rows = run_tasks(functools.partial(_polar_task, spec, compiled), points, Path(out), "cells.csv",
                     [c for c in POLAR_COLUMNS if c != "status"], meta=meta, workers=workers, scheduler=scheduler,
                     resume=resume, workspace=ws, loader=_hull_loader, progress=progress)
    by = {int(r["point"]): r for r in rows}  # fresh, resumed (text) and error rows alike
    out_rows = []
    for U, c in cells:
        f, mirror = _fold(c)
        r = dict(by[need.index((U, f))])
        if r.get("status") != "ok":
            out_rows.append({**dict.fromkeys(POLAR_COLUMNS, ""), "speed_m_s": U, "heading_deg": c,
                             "status": f"error: {r.get('error', '')}"})
            continue
        r = {k: r[k] for k in POLAR_COLUMNS}
        for k in POLAR_COLUMNS:
            if k not in ("mirror_of_deg", "status"):
                r[k] = float(r[k])
        r["exceeded"], r["realisations"] = int(r["exceeded"]), int(r["realisations"])
        r["heading_deg"], r["mirror_of_deg"] = c, ("" if mirror is None else mirror)
        out_rows.append(r)
    return PolarResult(spec=spec, rows=tuple(out_rows), model="hull", omega_0_rad_s=model.roll_natural_frequency(),
                       notes=tuple(model.notes), g_m_s2=float(model.data.g))


def nearest_safe(result: PolarResult, speed_m_s: float, heading_deg: float, *, max_risk: float,
                 **metric) -> dict:
    """The nearest safe (speed, heading) of a computed map: :meth:`prctl.plant.polar_map.PolarMap.nearest_safe`
    on :meth:`PolarResult.to_map` (safe: ``p_high`` <= ``max_risk``; ``metric``: ``speed_scale_m_s``,
    ``heading_scale_deg``, ``turn``, ``speed_range_m_s``), as a JSON-able dict."""
    return result.to_map().nearest_safe(speed_m_s, heading_deg, max_risk=max_risk, **metric).as_dict()


def write_polar(result: PolarResult, out: str | Path, *, formats=("png",), extra: dict | None = None) -> list[Path]:
    """``polar.csv`` (header row first), ``polar.json`` (its provenance), ``summary.json`` (with ``extra``'s
    entries, e.g. the measured sway/yaw neglect), ``polar.nc`` and the figure in ``out`` in each of ``formats``
    (none for ``()``)."""
    import xarray as xr

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    s = result.spec
    write_csv(out / "polar.csv", [dict(r) for r in result.rows], list(POLAR_COLUMNS))
    summary = {"ship": s.ship, "model": result.model, "Hs_m": s.Hs, "Tp_s": s.Tp, "gamma": s.gamma,
               "threshold_deg": s.threshold_deg, "hours": s.hours, "realisations": s.realisations, "seed": s.seed,
               "n_components": s.n_components, "h_s": s.h, "phi0_deg": s.phi0_deg, "confidence": s.confidence,
               "speeds_m_s": list(s.speeds_m_s), "headings_deg": list(s.headings_deg),
               "heading_convention": "direction the waves travel relative to the bow: 180 head seas, 0 following, "
                                     "90 waves from starboard",
               "omega_0_rad_s": result.omega_0_rad_s, "roll_period_s": 2 * np.pi / result.omega_0_rad_s,
               "status": result.status, "notes": list(result.notes), **(extra or {})}
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    (out / "polar.json").write_text(json.dumps({"columns": {
        "speed_m_s": "ship speed [m/s]", "heading_deg": "wave heading chi [deg] (180 head seas)",
        "p_exceed": "share of realisations whose largest |roll| exceeded threshold_deg",
        "p_low": "Clopper-Pearson lower bound", "p_high": "Clopper-Pearson upper bound",
        "encounter_period_peak_s": "2 pi / |omega_p - k_p U cos chi| [s]",
        "encounter_to_roll_period": "T_E / T_R (Circ.1228: about 0.5 parametric, about 1 synchronous)",
        "mirror_of_deg": "heading computed as the mirror image of this one",
        "bem_grid_energy_fraction": "mean share of the realisations' energy inside the BEM frequency grid"},
        "settings": summary}, indent=2))
    paths = [out / "polar.csv", out / "summary.json", out / "polar.json"]
    ok = [r for r in result.rows if r["status"] == "ok"]
    if ok:
        ds = xr.Dataset(
            {"p_exceed": (("speed", "heading"), result.grid("p_exceed")),
             "p_low": (("speed", "heading"), result.grid("p_low")),
             "p_high": (("speed", "heading"), result.grid("p_high")),
             "exceeded": (("speed", "heading"), result.grid("exceeded"),
                          {"long_name": "realisations whose largest roll exceeded threshold_deg (NaN: cell failed)"}),
             "encounter_period_peak": (("speed", "heading"), result.grid("encounter_period_peak_s"),
                                       {"units": "s"})},
            coords={"speed": ("speed", np.array(s.speeds_m_s, float), {"units": "m/s"}),
                    "heading": ("heading", np.array(s.headings_deg, float), {"units": "deg"})},
            attrs={k: (json.dumps(v) if isinstance(v, (list, dict)) else v) for k, v in summary.items()})
        ds.to_netcdf(out / "polar.nc", engine="h5netcdf")
        paths.append(out / "polar.nc")
        if formats:  # () writes the tables only
            plot_polar(result, out / "polar.png", formats=formats)
            paths += [out / f"polar.{fmt}" for fmt in formats]
    return paths


def plot_polar(result: PolarResult, path: Path, *, formats=None) -> Path:
    """The polar chart as masters read it: waves from the top, the ship's course relative to them as the angle
    (head seas up, following seas down; waves from starboard with the bow pointing left), speed as radius,
    colour = P(roll > threshold); headings given in 0-180° also fill their mirror images; the Circ.1228 loci
    T_E = T_R/2 and T_E = T_R of the sea's peak overlaid."""
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

    s = result.spec
    U = np.array(s.speeds_m_s, float)
    chi = np.array(s.headings_deg, float)
    P = result.grid("p_exceed")
    fig = Figure(figsize=(6.4, 6.0))
    ax = fig.add_subplot(projection="polar")
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)  # clockwise
    # the chart's angle is the ship's course relative to the direction the waves come from, clockwise from the top:
    # θ = χ − 180° (head seas up, following seas down, waves from starboard (χ = 90°) with the bow to the left);
    # a cell is a sector around its point; a heading in 0-180° also fills its mirror 360° − χ (symmetry)
    mirrored = [c for c in chi if 0 < c < 180 and not np.any(np.isclose(chi, 360 - c))]
    allc = np.concatenate([chi, 360.0 - np.array(mirrored)]) if mirrored else chi
    Pall = np.concatenate([P, P[:, [int(np.flatnonzero(np.isclose(chi, c))[0]) for c in mirrored]]], axis=1) \
        if mirrored else P
    th = np.radians(allc - 180.0)
    dU = np.diff(U).min() if U.size > 1 else max(U[0], 1.0)
    srt = np.sort(np.mod(th, 2 * np.pi))
    gaps = np.diff(np.concatenate([srt, srt[:1] + 2 * np.pi]))
    dth = gaps[gaps > 1e-9].min() if srt.size > 1 else np.radians(30.0)
    cmap = colormaps["RdYlGn_r"]
    for i, u in enumerate(U):
        for j in range(th.size):
            if np.isfinite(Pall[i, j]):
                ax.bar(th[j], dU, width=dth, bottom=max(u - dU / 2, 0.0), color=cmap(Pall[i, j]), edgecolor="k",
                       linewidth=0.3, alpha=0.9)
    # the Circ.1228 loci for the peak wave: T_E/T_R = 0.5 and 1
    g = result.g_m_s2
    wp = 2 * np.pi / s.Tp
    TR = 2 * np.pi / result.omega_0_rad_s
    cc = np.linspace(0, 360, 721)
    for ratio, style, label in ((0.5, "b--", "T_E = T_R/2 (Circ.1228: parametric)"),
                                (1.0, "m:", "T_E = T_R (synchronous)")):
        we_target = 2 * np.pi / (ratio * TR)
        for sign in (1, -1):  # ω_p − k_p U cos χ = ± ω_e
            with np.errstate(divide="ignore", invalid="ignore"):
                Uc = (wp - sign * we_target) / (wp**2 / g * np.cos(np.radians(cc)))
            ok = (Uc >= 0) & (Uc <= U.max() + dU / 2)
            if ok.any():
                Uc = np.where(ok, Uc, np.nan)
                ax.plot(np.radians(cc - 180.0), Uc, style, lw=1.2, label=label if sign == 1 else None)
    ax.set_rmax(U.max() + dU / 2)
    ax.set_xticks(np.radians([0, 45, 90, 135, 180, 225, 270, 315]))
    ax.set_xticklabels(["head seas\nχ 180°", "χ 225°", "waves from port\nχ 270°", "χ 315°", "following\nχ 0°",
                        "χ 45°", "waves from\nstarboard\nχ 90°", "χ 135°"], fontsize=7)
    ax.set_rlabel_position(200)
    sm = ScalarMappable(cmap=cmap, norm=Normalize(0, 1))
    fig.colorbar(sm, ax=ax, shrink=0.7, pad=0.1, label=f"P(roll > {s.threshold_deg:g}°) in {s.hours:g} h")
    ax.legend(loc="lower left", bbox_to_anchor=(-0.15, -0.12), fontsize=7)
    ax.set_title(f"{s.ship} (hull model): JONSWAP Hs {s.Hs:g} m, Tp {s.Tp:g} s, γ {s.gamma:g}\n"
                 f"{s.realisations} realisations × {s.hours:g} h per cell; waves from the top;\n"
                 "ship's course as the angle, speed [m/s] as the radius", fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path, formats=formats, dpi=90)
