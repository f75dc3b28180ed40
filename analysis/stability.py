"""Floquet verdicts for the 22 experiments and the chart writer used by the CLI."""

from __future__ import annotations

import json
import shutil
from dataclasses import asdict
from pathlib import Path

import numpy as np

from prctl._runtime.formats import write_csv
from prctl.model.third_order import Condition, ShipModel, damping_of
from prctl.simulation.simulator import simulate_batch
from prctl.stability.ship_floquet import ship_floquet_batch

from .charts import ChartSpec, amplitude_map, boundary, stability_chart
from .plots import KNOT_M_S
from .validation import is_resonant

__all__ = ["floquet_cases", "write_floquet_cases", "write_chart"]

CASE_COLUMNS = ("exp", "tuning", "A_w", "max_abs_multiplier", "floquet_exponent", "kind", "unstable",
                "simulated_resonance", "experimental_resonance", "residual", "liouville_error")


def floquet_cases(model: ShipModel | None = None, *, resonance_deg: float = 5.0, window: float = 200.0,
                  n_steps: int = 96) -> list[dict]:
    """Floquet verdict, 1000 s ballistic simulation outcome and tank outcome for each experiment."""
    model = model or ShipModel()
    exps = model.require_experiments("the Floquet table of the experiments")
    conds = [Condition.from_experiment(e) for e in exps]
    fl = ship_floquet_batch(model, conds, n_steps=n_steps)
    sims = simulate_batch(model, conds, t_final=1000.0, h=1.0)
    rows = []
    for e, f, s in zip(exps, fl, sims, strict=True):
        rows.append({
            "exp": e.exp, "tuning": f.tuning, "A_w": e.A_w, "omega": e.omega, "U": e.U,
            "max_abs_multiplier": f.verdict.max_abs,
            "floquet_exponent": f.verdict.exponent, "kind": f.verdict.kind, "unstable": f.verdict.unstable,
            "simulated_resonance": is_resonant(s, threshold_deg=resonance_deg, window=window),
            "experimental_resonance": e.max_roll_exp_deg >= resonance_deg,
            "residual": f.residual, "liouville_error": f.liouville_error,
        })  # fmt: skip
    return rows


#: column names in the CSV files: units in the name
_HEADER = {"A_w": "A_w_m", "floquet_exponent": "floquet_exponent_1_s", "exponent": "exponent_1_s"}


def write_floquet_cases(rows: list[dict], out: str | Path) -> Path:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    return write_csv(out / "floquet_cases.csv", [{_HEADER.get(c, c): r[c] for c in CASE_COLUMNS} for r in rows],
                     [_HEADER.get(c, c) for c in CASE_COLUMNS])


def write_grid(chart, path: Path, names):
    """``chart``'s fields ``names`` as one CSV row per grid point (tuning, ω, U, A_w first; units in the names)."""
    write_csv(path, [{"tuning": float(t), "omega_rad_s": float(chart.omega[j]), "U_m_s": float(chart.U[j]),
                      "A_w_m": float(A), **{_HEADER.get(n, n): chart.fields[n][i, j] for n in names}}
                     for i, A in enumerate(chart.A_w) for j, t in enumerate(chart.tuning)],
              ["tuning", "omega_rad_s", "U_m_s", "A_w_m", *[_HEADER.get(n, n) for n in names]])


#: initial roll of the second amplitude map [deg]: beyond the unstable orbit of the bistable bands (≤ 20° in
#: the tables' range, see ``prctl bifurcation``)
LARGE_PHI0_DEG = 25.0


def write_boundary(chart, path: Path) -> list[dict]:
    """The chart's |μ| = 1 boundary (:func:`~prctl.analysis.charts.boundary`) as ``boundary.csv``; returns it."""
    b = boundary(chart)
    write_csv(path, [{"tuning": r["tuning"], "A_w_m": r["A_w"], "edge": r["edge"]} for r in b],
              ["tuning", "A_w_m", "edge"])
    return b


def onset_in_ship_units(chart, edges) -> dict:
    """The lowest onset as a naval architect states it: wave height H = 2 A_w [m] and the speed [kn] or the wave
    period [s] where it occurs (the boundary's grid point)."""
    onset = [r for r in edges if r["edge"] == "onset"]
    if not onset:
        return {"min_onset_wave_height_m": None}
    r = min(onset, key=lambda r: r["A_w"])
    j = int(np.argmin(np.abs(np.asarray(chart.tuning, float) - r["tuning"])))
    out = {"min_onset_wave_height_m": 2 * float(r["A_w"])}
    if chart.spec.sweep == "U":
        out["min_onset_speed_kn"] = float(chart.U[j]) / KNOT_M_S
    else:
        out["min_onset_wave_period_s"] = 2 * np.pi / float(chart.omega[j])
    return out


def write_chart(spec: ChartSpec, out: str | Path, *, model: ShipModel | None = None, amplitude: bool = True,
                resume: bool = True, t_final: float = 1500.0, n_steps: int = 96, progress=None,
                formats: tuple = ("png",)) -> dict:
    """Compute and write the Floquet chart (and the nonlinear amplitude map) into ``out``.

    Files: ``chart.csv`` and ``chart.nc`` (grid; NetCDF with dims and units), ``chart.png``, ``boundary.csv``,
    ``floquet_cases.csv``, ``amplitude.csv``/``amplitude.nc``/``amplitude.png`` (unless ``amplitude=False``)
    and the same from a large initial roll (``amplitude_large_start.*``: both attractors where bistable),
    ``chart_ship_units.png`` (the same chart over ship speed or wave period × wave height, titled with the ship),
    ``chart.json`` (settings and a summary); every figure in each of ``formats`` (png, svg, pdf); intermediate per-row
    results under ``out/partial`` make an interrupted run resumable (removed once the chart is written).
    """
    from .plots import plot_amplitude_map, plot_chart_ship_units, plot_stability_chart

    model = model or ShipModel()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    part = out / "partial"
    fl = stability_chart(model, spec, out=part, resume=resume, n_steps=n_steps,
                         progress=(lambda k, n: progress("floquet", k, n)) if progress else None)
    write_grid(fl, out / "chart.csv", ["max_abs_multiplier", "exponent", "kind", "residual", "liouville_error",
                                        "status", "extrapolated"])
    fl.to_netcdf(out / "chart.nc")
    b = write_boundary(fl, out / "boundary.csv")
    cases = floquet_cases(model, n_steps=n_steps) if model.experiments else []
    if cases:
        write_floquet_cases(cases, out)
    plot_stability_chart(fl, out / "chart.png", cases=cases, formats=formats)
    summary = {"ship": model.ship, "ship_notes": list(model.source.notes), "damping": damping_of(model),
               "spec": asdict(fl.spec),
               "omega_0": model.roll_natural_frequency(),
               "extrapolated": fl.extrapolated,
               "n_unstable": int(np.sum(fl.field("max_abs_multiplier") > 1)),
               "n_points": int(fl.field("max_abs_multiplier").size),
               "not_converged": int(np.sum(fl.field("status") != "ok")),
               "min_onset_A_w": min((r["A_w"] for r in b if r["edge"] == "onset"), default=None)}
    if amplitude:
        am = amplitude_map(model, spec, out=part, resume=resume, t_final=t_final,
                           progress=(lambda k, n: progress("amplitude", k, n)) if progress else None)
        write_grid(am, out / "amplitude.csv", ["steady_roll_deg", "max_roll_deg", "status", "extrapolated"])
        am.to_netcdf(out / "amplitude.nc")
        plot_amplitude_map(am, out / "amplitude.png", floquet=fl, cases=cases, formats=formats)
        lin = fl.field("max_abs_multiplier") > 1
        nonlin = am.field("steady_roll_deg") >= 5.0
        summary["linear_unstable_nonlinear_small"] = int(np.sum(lin & ~nonlin))
        summary["linear_stable_nonlinear_large"] = int(np.sum(~lin & nonlin))
        # the second attractor: the same runs from a large initial roll (a start on the other side of the
        # unstable orbit where the ship is bistable)
        big = amplitude_map(model, spec, out=part, resume=resume, t_final=t_final, phi0=np.radians(LARGE_PHI0_DEG),
                            progress=(lambda k, n: progress("amplitude-large", k, n)) if progress else None)
        write_grid(big, out / "amplitude_large_start.csv", ["steady_roll_deg", "max_roll_deg", "status",
                                                             "extrapolated"])
        big.to_netcdf(out / "amplitude_large_start.nc")
        plot_amplitude_map(big, out / "amplitude_large_start.png", floquet=fl, cases=cases, formats=formats,
                           title=f"Nonlinear steady roll from phi0 = {LARGE_PHI0_DEG:g} deg (white dashed: "
                                 f"Floquet |mu| = 1)")
        large = big.field("steady_roll_deg") >= 5.0
        summary["large_start_phi0_deg"] = LARGE_PHI0_DEG
        summary["linear_stable_large_start_large"] = int(np.sum(~lin & large))
        summary["bistable_points"] = int(np.sum(~nonlin & large))
    plot_chart_ship_units(fl, out / "chart_ship_units.png", ship=model.ship, amplitude=am if amplitude else None,
                          formats=formats)
    summary.update(onset_in_ship_units(fl, b))
    (out / "chart.json").write_text(json.dumps(summary, indent=2))
    shutil.rmtree(part, ignore_errors=True)  # every row is in the chart's own files now: nothing left to resume
    return summary
