"""Floquet chart of the ship with a passive U-tank (``prctl chart --tank passive``).

The ship with the tank of :mod:`prctl.plant.actuated_ship` (kind ``"utank"``, pump off, no end stop: the linear
analysis) has 8 states besides the wave phase: z, φ, θ, ż, φ̇, θ̇, τ, τ̇. With φ = τ = 0 the heave-pitch
orbit is that of the bare ship (the tank couples to roll only), so the upright orbit is the bare ship's
(:func:`~prctl.stability.ship_floquet.ship_floquet_batch`), and the 8 × 8 monodromy about it
(:class:`~prctl.stability.floquet.PeriodMap`, RK4, the same steps per period) gives the multipliers. A tank
tuned to ω_t = ω_0 splits the roll mode into two (ω_- < ω_0 < ω_+): the principal tongue splits into tongues
near ω_e = 2ω_- and 2ω_+, with a combination tongue near ω_e = ω_- + ω_+.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import casadi as ca
import numpy as np

from prctl._runtime.formats import save_figure, write_csv
from prctl.model.third_order import ShipModel
from prctl.plant.actuated_ship import ControlledShip
from prctl.stability.floquet import PeriodMap, floquet_multipliers
from prctl.stability.ship_floquet import ship_floquet_batch

from .charts import ChartSpec, tuning_to_condition

__all__ = ["tank_chart", "write_tank_chart", "tank_modes"]


def _period_map(model: ShipModel, n_steps: int) -> tuple[PeriodMap, ControlledShip]:
    def build():
        ship = ControlledShip(model, "utank", end_stop=False)
        x = ca.SX.sym("x", 9)  # z, φ, θ, ż, φ̇, θ̇, τ, τ̇, ψ (the phase last, as PeriodMap wants)
        p = ca.SX.sym("p", ship.np)
        xs = ca.vertcat(x[:6], x[8], x[6:8])
        xd = ship.f(xs, ca.DM.zeros(ship.nu), p)
        f = ca.Function("f_tank", [x, p], [ca.vertcat(xd[:6], xd[7:9], xd[6])])
        return PeriodMap(f, n_steps=n_steps), ship
    return model.functions.get(("tank_period_map", n_steps), build)


def tank_modes(model: ShipModel) -> dict:
    """Calm-water roll-tank natural frequencies ω_-, ω_+ [rad/s] of the passive tank (undamped eigenvalues)."""
    _, ship = _period_map(model, 96)
    t = ship.utank
    I44 = model.rigid["I_x"] + model.coefficients.as_dict(*model.coefficients.centre)["A44"]
    M = np.array([[I44, t.a_t4], [t.a_t4, t.a_tt]])
    K = np.array([[model.restoring["K_ph"], t.c_t4], [t.c_t4, t.c_tt]])
    w2 = np.sort(np.real(np.linalg.eigvals(np.linalg.solve(M, K))))
    return {"omega_minus": float(np.sqrt(w2[0])), "omega_plus": float(np.sqrt(w2[1])),
            "omega_0": model.roll_natural_frequency(), "omega_t": float(t.omega_t)}


def tank_chart(model: ShipModel, spec: ChartSpec, *, n_steps: int = 96, progress=None) -> dict:
    """max |μ| of the upright ship with the passive tank (and without, for comparison) over the chart grid."""
    spec = spec.resolved(model)
    pm, _ = _period_map(model, n_steps)
    tun, amps = spec.tunings, spec.amplitudes
    bare = np.full((amps.size, tun.size), np.nan)
    tank = np.full_like(bare, np.nan)
    extrap = np.zeros_like(bare, bool)
    for i, A in enumerate(amps):
        conds = [tuning_to_condition(model, spec, t, A) for t in tun]
        fl = ship_floquet_batch(model, conds, n_steps=n_steps, extrapolate=spec.extrapolate)
        for j, (c, f) in enumerate(zip(conds, fl, strict=True)):
            p, ex = model.parameters(c, extrapolate=spec.extrapolate)
            x0 = np.r_[f.orbit_x0, 0.0, 0.0, 0.0]
            _, M, _ = pm(x0, p, 2 * np.pi / c.omega_e)
            tank[i, j] = float(np.max(np.abs(floquet_multipliers(M))))
            bare[i, j] = f.max_abs_multiplier
            extrap[i, j] = ex
        if progress:
            progress(i + 1, amps.size)
    return {"spec": spec, "tuning": tun, "A_w": amps, "tank": tank, "bare": bare, "extrapolated": extrap}


def write_tank_chart(model: ShipModel, spec: ChartSpec, out: Path, *, n_steps: int = 96, progress=None,
                     formats: tuple = ("png",)) -> dict:
    """chart_tank.csv, chart_tank.nc, chart_tank.png (in each of ``formats``: png, svg, pdf) and chart_tank.json
    into ``out``."""
    import xarray as xr
    from matplotlib.figure import Figure

    r = tank_chart(model, spec, n_steps=n_steps, progress=progress)
    sp = r["spec"]
    write_csv(out / "chart_tank.csv",
              [{"tuning": float(t), "A_w_m": float(A), "max_abs_multiplier_tank": float(r["tank"][i, j]),
                "max_abs_multiplier_bare": float(r["bare"][i, j]), "extrapolated": bool(r["extrapolated"][i, j])}
               for i, A in enumerate(r["A_w"]) for j, t in enumerate(r["tuning"])],
              float_fmt={"tuning": ".6g", "A_w_m": ".6g", "max_abs_multiplier_tank": ".8g",
                         "max_abs_multiplier_bare": ".8g"})
    xr.Dataset({"max_abs_multiplier_tank": (("A_w_m", "tuning"), r["tank"]),
                "max_abs_multiplier_bare": (("A_w_m", "tuning"), r["bare"]),
                "extrapolated": (("A_w_m", "tuning"), r["extrapolated"].astype("i1"))},
               coords={"A_w_m": ("A_w_m", r["A_w"], {"units": "m"}),
                       "tuning": ("tuning", r["tuning"], {"long_name": "omega_e / omega_0"})},
               attrs={"title": "Floquet chart with a passive U-tank (pump off)", "sweep": sp.sweep,
                      "fixed": sp.fixed}).to_netcdf(out / "chart_tank.nc", engine="h5netcdf")
    modes = tank_modes(model)
    fig = Figure(figsize=(8, 5))
    ax = fig.subplots()
    F = r["tank"]
    levels = np.linspace(min(0.85, np.nanmin(F)), max(1.4, np.nanmax(F)), 23)
    cs = ax.contourf(r["tuning"], r["A_w"], F, levels=levels, cmap="RdBu_r", extend="both")
    fig.colorbar(cs, ax=ax, label="max |mu| with the passive U-tank")
    ax.contour(r["tuning"], r["A_w"], F, levels=[1.0], colors="k", linewidths=2)
    ax.contour(r["tuning"], r["A_w"], r["bare"], levels=[1.0], colors="y", linewidths=1.5, linestyles="--")
    w0 = modes["omega_0"]
    for name, w in (("2 omega_-", 2 * modes["omega_minus"]), ("2 omega_+", 2 * modes["omega_plus"]),
                    ("omega_- + omega_+", modes["omega_minus"] + modes["omega_plus"])):
        ax.axvline(w / w0, color="0.3", lw=0.8, ls=":")
        ax.text(w / w0, r["A_w"][-1], name, rotation=90, va="top", ha="right", fontsize=7)
    if r["extrapolated"].any():
        ax.contourf(r["tuning"], r["A_w"], r["extrapolated"].astype(float), levels=[0.5, 1.5], colors="none",
                    hatches=["//"])
    ax.set_xlabel("omega_e / omega_0")
    ax.set_ylabel("A_w [m]")
    ax.set_title("passive U-tank (black |mu| = 1) vs the bare ship (yellow dashed); hatched: coefficients "
                 "extrapolated", fontsize=8)
    fig.tight_layout()
    save_figure(fig, out / "chart_tank.png", formats=formats, dpi=100)
    s = {"spec": asdict(sp), "modes_rad_s": modes, "n_unstable_tank": int(np.sum(F > 1)),
         "n_unstable_bare": int(np.sum(r["bare"] > 1)), "n_points": int(F.size),
         "extrapolated_points": int(r["extrapolated"].sum())}
    (out / "chart_tank.json").write_text(json.dumps(s, indent=2))
    return s
