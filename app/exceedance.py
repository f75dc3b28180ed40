"""Exceedance studies over grids of (Hs, Tp, U) on the sweep engine (resumable, local or dask).

``prctl exceedance`` and the sweep evaluation ``exceedance`` both run :func:`exceedance_task` per point.
Outputs: ``exceedance.csv`` (one row per point, units in the names), ``exceedance.nc`` (dims Hs_m, Tp_s,
U_m_s, level_deg), ``exceedance.png``, and for one point ``convergence.csv``/``.png`` (the interval narrows
as 1/√N with the number of realisations N).

``model = "hull"`` (``prctl exceedance --model hull``): the same points and seeds on the hull model of a hull ship
(:func:`prctl.analysis.exceedance.hull_exceedance`; no band policy, every component modelled); its rows add
``model`` and ``bem_grid_energy_fraction``.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from prctl._runtime.formats import save_figure, write_csv
from prctl.analysis.exceedance import ExceedanceSpec, exceedance
from prctl.errors import PrctlError
from prctl.hull.ship import load_model
from prctl.simulation.sea_runs import DEFAULT_LEVELS_DEG
from prctl.study_runner import Workspace, run_tasks

__all__ = ["exceedance_points", "exceedance_task", "run_exceedance", "EXCEEDANCE_PARAMS", "result_columns"]

#: sweep-file / CLI parameter -> ExceedanceSpec field
EXCEEDANCE_PARAMS = {"Hs": "Hs", "Tp": "Tp", "U": "U", "gamma": "gamma", "hours": "hours",
                     "realisations": "realisations", "components": "n_components", "band": "band", "seed": "seed",
                     "h": "h"}
#: the model families an exceedance study runs
MODELS = ("3rd-order", "hull")


def result_columns(levels=DEFAULT_LEVELS_DEG, model: str = "3rd-order") -> list[str]:
    """The columns of exceedance.csv (the hull model's add ``model`` and ``bem_grid_energy_fraction``)."""
    cols = ["ship", "Hs_m", "Tp_s", "gamma", "U_m_s", "hours", "realisations", "n_components", "band_policy",
            "band_energy_fraction", "represented_energy_fraction", "max_roll_median_deg", "max_roll_p90_deg",
            "capsize_fraction"]
    for a in levels:
        tag = f"{a:g}deg"
        cols += [f"p_exceed_{tag}", f"p_low_{tag}", f"p_high_{tag}", f"upcrossings_per_hour_{tag}"]
    extra = ["model", "bem_grid_energy_fraction"] if model != "3rd-order" else []
    return [*cols, "extrapolated", *extra]


def spec_from_point(p: dict) -> ExceedanceSpec:
    bad = set(p) - set(EXCEEDANCE_PARAMS) - {"point", "ship", "model"}
    if bad:
        raise PrctlError(f"unknown exceedance parameters: {', '.join(sorted(bad))}")
    missing = [k for k in ("Hs", "Tp", "U") if k not in p]
    if missing:
        raise PrctlError(f"an exceedance point needs Hs, Tp and U (missing {', '.join(missing)})")
    model = p.get("model", "3rd-order")
    if model not in MODELS:
        raise PrctlError(f"model must be one of {', '.join(MODELS)}, got {model!r}")
    if model == "hull" and "band" in p:
        raise PrctlError("the hull model models every component: band does not apply")
    kw = {"band": None} if model == "hull" else {}
    for k, f in EXCEEDANCE_PARAMS.items():
        if k in p:
            v = p[k]
            if f in ("realisations", "n_components", "seed"):
                if isinstance(v, bool) or not isinstance(v, int | np.integer):
                    raise PrctlError(f"{k} must be an integer, got {v!r}")
                kw[f] = int(v)
            elif f == "band":
                kw[f] = str(v)
            else:
                try:
                    kw[f] = float(v)
                except (TypeError, ValueError):
                    raise PrctlError(f"{k} must be a number, got {v!r}") from None
    return ExceedanceSpec(**kw)


def _point_model(p: dict, ws: Workspace):
    """The model of a point in its workspace: the ship's 3rd-order model, or its hull model (``model = "hull"``)."""
    if p.get("model", "3rd-order") == "hull":
        ship = p.get("ship")
        return ws.get(("hull-model", ship), lambda: load_model(ship, family="hull"))
    return ws.model(p.get("ship"))


def exceedance_points(grid: dict, fixed: dict | None = None, *, extrapolate: bool = False,
                      points: list[dict] | None = None, model: str = "3rd-order") -> list[dict]:
    """All points of ``grid`` (parameter -> list) × ``fixed`` (or the given ``points``), each validated before
    any work; every point's ``model`` (default "3rd-order") must be the study's ``model``."""
    if points is None:
        keys = list(grid)
        points = [{"point": i, **(fixed or {}),
                   **{k: (v.item() if hasattr(v, "item") else v) for k, v in zip(keys, vals, strict=True)}}
                  for i, vals in enumerate(itertools.product(*[list(np.atleast_1d(grid[k])) for k in keys]))]
    pts = []
    ws = Workspace(load_model)
    for p in points:
        i = p["point"]
        try:
            if p.get("model", "3rd-order") != model:
                raise PrctlError(f"model {p.get('model', '3rd-order')!r}: this study runs the {model} model")
            spec_from_point(p).validate(_point_model(p, ws), extrapolate=extrapolate)
        except PrctlError as exc:
            desc = ", ".join(f"{k}={v}" for k, v in p.items() if k != "point")
            raise PrctlError(f"exceedance point {i} ({desc}): {exc}") from None
        pts.append(p)
    if not pts:
        raise PrctlError("the exceedance study has no points")
    return pts


def exceedance_task(p: dict, ws: Workspace, extrapolate: bool = False, threads: int | None = None) -> dict:
    """One point (runs in a worker, its model from ``ws``): the result row of
    :class:`~prctl.analysis.exceedance.ExceedanceResult`."""
    m = _point_model(p, ws)
    r = exceedance(m, spec_from_point(p), extrapolate=extrapolate, threads=threads)
    return {"ship": m.ship, **r.row()}


def run_exceedance(points: list[dict], out: Path, *, extrapolate: bool = False, workers: int | None = 1,
                   scheduler: str | None = None, resume: bool = True, progress=None,
                   model: str = "3rd-order", formats: tuple = ("png",)) -> list[dict]:
    """Run the points into ``out/exceedance.csv`` (resumable) and write the NetCDF and figures (each in every one
    of ``formats``: png, svg, pdf).

    One local process (the default) runs each point's realisations on 2 threads; several processes or a dask
    cluster run one thread per point."""
    import functools

    meta = {"evaluation": "exceedance", "points": points, "extrapolate": extrapolate}
    threads = None if scheduler is None and (workers or 1) == 1 or scheduler == "serial" else 1
    task = functools.partial(exceedance_task, extrapolate=extrapolate, threads=threads)
    rows = run_tasks(task, points, out, "exceedance.csv", result_columns(model=model), meta=meta, workers=workers,
                     scheduler=scheduler, resume=resume, loader=load_model, progress=progress)
    ok = [r for r in rows if r.get("status") == "ok"]
    if ok:
        ds = to_dataset(ok)
        ds.to_netcdf(out / "exceedance.nc", engine="h5netcdf")
        plot_exceedance(ok, out / "exceedance.png", formats=formats)
        if ds.sizes["Hs_m"] > 1 and ds.sizes["U_m_s"] > 1:
            plot_exceedance_map(ds, out / "exceedance_map.png", formats=formats)
    return rows


def _f(v):
    return float(v) if v not in ("", None) else float("nan")


def to_dataset(rows: list[dict], levels=DEFAULT_LEVELS_DEG):
    """Rows -> xarray Dataset on (Hs_m, Tp_s, U_m_s, level_deg) (missing points NaN)."""
    import xarray as xr

    Hs = sorted({_f(r["Hs_m"]) for r in rows})
    Tp = sorted({_f(r["Tp_s"]) for r in rows})
    U = sorted({_f(r["U_m_s"]) for r in rows})
    shape = (len(Hs), len(Tp), len(U), len(levels))
    arr = {k: np.full(shape, np.nan) for k in ("p_exceed", "p_low", "p_high", "upcrossings_per_hour")}
    band = np.full(shape[:3], np.nan)
    extrap = np.zeros(shape[:3], bool)
    for r in rows:
        i, j, k = Hs.index(_f(r["Hs_m"])), Tp.index(_f(r["Tp_s"])), U.index(_f(r["U_m_s"]))
        for li, a in enumerate(levels):
            for n in arr:
                arr[n][i, j, k, li] = _f(r[f"{n}_{a:g}deg"])
        band[i, j, k] = _f(r["band_energy_fraction"])
        extrap[i, j, k] = str(r["extrapolated"]).lower() == "true"
    dims = ("Hs_m", "Tp_s", "U_m_s", "level_deg")
    ds = xr.Dataset(
        {"p_exceed": (dims, arr["p_exceed"], {"long_name": "P(max |roll| > level within the exposure)"}),
         "p_low": (dims, arr["p_low"], {"long_name": "Clopper-Pearson lower bound"}),
         "p_high": (dims, arr["p_high"], {"long_name": "Clopper-Pearson upper bound"}),
         "upcrossings_per_hour": (dims, arr["upcrossings_per_hour"], {"units": "1/h"}),
         "band_energy_fraction": (dims[:3], band, {"long_name": "share of m0 inside omega in [0.4425, 0.4893]"}),
         "extrapolated": (dims[:3], extrap.astype("i1"), {"long_name": "coefficients clamped (1) or not (0)"})},
        coords={"Hs_m": ("Hs_m", Hs, {"units": "m"}), "Tp_s": ("Tp_s", Tp, {"units": "s"}),
                "U_m_s": ("U_m_s", U, {"units": "m/s"}), "level_deg": ("level_deg", list(levels), {"units": "deg"})},
        attrs={"title": "prctl roll exceedance (JONSWAP, long-crested head seas)",
               "band_policy": ",".join(sorted({str(r["band_policy"]) for r in rows})),
               "hours": ",".join(sorted({str(r["hours"]) for r in rows})),
               "realisations": ",".join(sorted({str(r["realisations"]) for r in rows}))})
    return ds


def plot_exceedance(rows: list[dict], path: Path, levels=DEFAULT_LEVELS_DEG, *, formats=None) -> None:
    """P(exceed) vs Hs with intervals, one panel per (Tp, U)."""
    from matplotlib.figure import Figure

    keys = sorted({(_f(r["Tp_s"]), _f(r["U_m_s"])) for r in rows})
    ncol = min(3, len(keys))
    nrow = int(np.ceil(len(keys) / ncol))
    fig = Figure(figsize=(4.2 * ncol, 3.2 * nrow))
    axes = fig.subplots(nrow, ncol, squeeze=False, sharey=True)
    for ax, (tp, u) in zip(axes.flat, keys, strict=False):
        sel = sorted((r for r in rows if (_f(r["Tp_s"]), _f(r["U_m_s"])) == (tp, u)), key=lambda r: _f(r["Hs_m"]))
        hs = [_f(r["Hs_m"]) for r in sel]
        for a in levels:
            p = np.array([_f(r[f"p_exceed_{a:g}deg"]) for r in sel])
            lo = np.array([_f(r[f"p_low_{a:g}deg"]) for r in sel])
            hi = np.array([_f(r[f"p_high_{a:g}deg"]) for r in sel])
            ax.errorbar(hs, p, yerr=[p - lo, hi - p], marker="o", ms=3, capsize=2, label=f"|roll| > {a:g} deg")
        bf = _f(sel[0]["band_energy_fraction"])
        ax.set_title(f"Tp={tp:.2f} s, U={u:.2f} m/s\nband energy {100 * bf:.0f} %, {sel[0]['band_policy']}",
                     fontsize=9)
        ax.set_xlabel("Hs [m]")
        ax.grid(alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("P(exceed within exposure)")
    for ax in list(axes.flat)[len(keys):]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, formats=formats, dpi=110)


def plot_exceedance_map(ds, path: Path, levels=(10.0, 20.0), *, formats=None) -> None:
    """Maps of P(max |roll| > level) over (U, Hs), one panel per level (first Tp of the study)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.2 * len(levels), 4))

    axes = fig.subplots(1, len(levels), squeeze=False)
    tp = float(ds.Tp_s.values[0])
    for ax, a in zip(axes[0], levels, strict=True):
        P = ds.p_exceed.sel(Tp_s=tp, level_deg=a).values  # (Hs, U)
        im = ax.pcolormesh(ds.U_m_s.values, ds.Hs_m.values, P, shading="nearest", vmin=0, vmax=1, cmap="magma_r")
        cs = ax.contour(ds.U_m_s.values, ds.Hs_m.values, P, levels=[0.1, 0.5, 0.9], colors="c", linewidths=1)
        ax.clabel(cs, fmt="%.1f", fontsize=7)
        ax.set_xlabel("U [m/s]")
        ax.set_ylabel("Hs [m]")
        ax.set_title(f"P(max |roll| > {a:g} deg within the exposure), Tp = {tp:.2f} s", fontsize=9)
        fig.colorbar(im, ax=ax)
    bf = float(np.nanmean(ds.band_energy_fraction.values))
    fig.suptitle(f"band energy fraction {100 * bf:.1f} %, band policy {ds.attrs.get('band_policy', '')}", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, formats=formats, dpi=110)


def write_convergence(spec: ExceedanceSpec, out: Path, *, model, extrapolate: bool = False,
                      formats: tuple = ("png",)) -> dict:
    """P(exceed) and its interval from the first n of the realisations: convergence.csv, .json and .png (in each
    of ``formats``: png, svg, pdf)."""
    from matplotlib.figure import Figure

    r = exceedance(model, spec, extrapolate=extrapolate)
    R = spec.realisations
    sizes = sorted({int(n) for n in np.unique(np.geomspace(10, R, 8).round())} | {R})
    c = r.convergence(sizes)
    write_csv(out / "convergence.csv",
              [{"realisations": int(n), "level_deg": a, "p_exceed": c["p"][i, k], "p_low": c["low"][i, k],
                "p_high": c["high"][i, k], "half_width": (c["high"][i, k] - c["low"][i, k]) / 2}
               for i, n in enumerate(c["n"]) for k, a in enumerate(spec.levels_deg)], float_fmt=".6g")
    fig = Figure(figsize=(9, 3.4))
    (a1, a2) = fig.subplots(1, 2)
    for k, a in enumerate(spec.levels_deg):
        a1.fill_between(c["n"], c["low"][:, k], c["high"][:, k], alpha=0.2)
        a1.plot(c["n"], c["p"][:, k], marker="o", ms=3, label=f"> {a:g} deg")
        a2.loglog(c["n"], (c["high"][:, k] - c["low"][:, k]) / 2, marker="o", ms=3, label=f"> {a:g} deg")
    n = c["n"].astype(float)
    a2.loglog(n, 1.0 / np.sqrt(n), "k--", lw=0.8, label="1/sqrt(N)")
    a1.set_xscale("log")
    a1.set_xlabel("realisations N")
    a1.set_ylabel("P(exceed)")
    a2.set_xlabel("realisations N")
    a2.set_ylabel("95 % interval half-width")
    a1.legend(fontsize=7)
    a2.legend(fontsize=7)
    fig.suptitle(f"convergence: Hs={spec.Hs:g} m, Tp={spec.Tp:.2f} s, U={spec.U:g} m/s, {spec.hours:g} h", fontsize=9)
    fig.tight_layout()
    save_figure(fig, out / "convergence.png", formats=formats, dpi=110)
    (out / "convergence.json").write_text(json.dumps({"spec": asdict(spec), "sizes": c["n"].tolist()}, indent=1))
    return c
