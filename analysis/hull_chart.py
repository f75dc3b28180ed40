"""The Floquet stability chart of the hull model: where parametric roll starts, with roll radiating at the
frequency it moves at.

The chart of :mod:`prctl.analysis.charts` on the large-roll family (:class:`prctl.model.hull_model.HullModel`):
over the same (ω_e/ω_0, A_w) grid along a speed or wave-frequency sweep in head seas, the largest Floquet
multiplier of the upright ship's roll subsystem with its radiation memory about the periodic heave-pitch orbit
(:func:`prctl.stability.hull_floquet.hull_floquet`). ω_0 is the hull model's own calm-water roll frequency. The
grid's default tuning range is the principal tongue's, 1.6-2.4; a point whose wave, encounter or roll frequency
lies outside the BEM grid, or whose speed lies outside the damping table, is an error
(the hull model does not extrapolate its damping). The nonlinear amplitude map is not offered for this family: its
right-hand side costs ~500 times the 3rd-order model's (``docs/studies/hull-model.md``), so a map of a few hundred
1500 s runs takes hours; simulate the points that matter with ``prctl simulate --model hull``.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from prctl.errors import ConditionError
from prctl.model.coefficients import TableRange
from prctl.model.third_order import damping_of
from prctl.seas.waves import G

from .charts import ChartResult, ChartSpec, tuning_to_condition

__all__ = ["hull_stability_chart", "write_hull_chart", "hull_data_range", "resolve_hull_chart", "check_inside"]


#: the default tuning range ω_e/ω_0 of a hull-model chart: the principal tongue and its flanks
DEFAULT_TUNINGS = (1.6, 2.4)


def hull_data_range(model) -> TableRange:
    """The frequencies of the hull model's BEM grid [rad/s] and the speeds of its damping table [m/s]."""
    d = model.data
    return TableRange(omega_min=float(d.omega_bem[0]), omega_max=float(d.omega_bem[-1]),
                      U_min=float(d.damping_U[0]), U_max=float(d.damping_U[-1]))


class _Line:
    """What :meth:`ChartSpec.resolved` and :func:`tuning_to_condition` read of a model, for the hull model: its ω_0
    and its data range (centre: the middle of both)."""

    def __init__(self, model):
        r = hull_data_range(model)
        self._w0 = model.roll_natural_frequency()
        self.coefficients = SimpleNamespace(range=r, centre=((r.omega_min + r.omega_max) / 2,
                                                             (r.U_min + r.U_max) / 2))

    def roll_natural_frequency(self) -> float:
        return self._w0


def check_inside(model, conds) -> None:
    """A :class:`ConditionError` for a condition whose speed lies outside the hull model's damping table or whose
    wave, encounter or roll (ω_e/2) frequency lies outside its BEM grid."""
    r = hull_data_range(model)
    for c in conds:
        we = c.omega + c.omega**2 * c.U / G
        if not (r.U_min - 1e-9 <= c.U <= r.U_max + 1e-9):
            raise ConditionError(f"the chart's line reaches U = {c.U:.3g} m/s, outside the hull model's damping "
                                 f"table [{r.U_min:g}, {r.U_max:g}] m/s: narrow the tuning range")
        for w in (c.omega, we, we / 2):
            if not (r.omega_min - 1e-9 <= w <= r.omega_max + 1e-9):
                raise ConditionError(f"the chart's line needs {w:.3g} rad/s (wave, encounter or roll frequency), "
                                     f"outside the BEM grid [{r.omega_min:g}, {r.omega_max:g}] rad/s: narrow the "
                                     "tuning range")


def resolve_hull_chart(model, spec: ChartSpec) -> ChartSpec:
    """``spec`` resolved on the hull model's line (its ω_0, its data range as the default tuning range) and checked:
    every point of the line inside the BEM grid (wave, encounter and roll frequency) and the damping table."""
    if spec.extrapolate:
        raise ConditionError("the hull model's chart does not extrapolate (its damping table and BEM grid bound it)")
    from dataclasses import replace

    line = _Line(model)
    spec = replace(spec, tuning_min=DEFAULT_TUNINGS[0] if spec.tuning_min is None else spec.tuning_min,
                   tuning_max=DEFAULT_TUNINGS[1] if spec.tuning_max is None else spec.tuning_max)
    out = spec.resolved(line)
    check_inside(model, [tuning_to_condition(line, out, t, 0.0) for t in out.tunings])
    return out


def hull_stability_chart(model, spec: ChartSpec, *, n_steps: int = 64, settle_s: float = 300.0,
                         compiled: bool = True, progress=None) -> ChartResult:
    """The Floquet chart of the hull model over ``spec``'s grid (head seas): fields ``max_abs_multiplier``,
    ``exponent`` [1/s], ``regime`` and ``periodicity_residual``; checked against the hull model's data range before
    any work."""
    from prctl.stability.hull_floquet import hull_floquet

    spec = resolve_hull_chart(model, spec)
    line = _Line(model)
    conds0 = [tuning_to_condition(line, spec, t, 0.0) for t in spec.tunings]
    n_a, n_t = spec.n_amp, spec.n_tuning
    fields = {"max_abs_multiplier": np.empty((n_a, n_t)), "exponent": np.empty((n_a, n_t)),
              "regime": np.empty((n_a, n_t), dtype=object), "periodicity_residual": np.empty((n_a, n_t))}
    for i, A in enumerate(spec.amplitudes):
        conds = [tuning_to_condition(line, spec, t, float(A)) for t in spec.tunings]
        for j, r in enumerate(hull_floquet(model, conds, n_steps=n_steps, settle_s=settle_s, compiled=compiled)):
            fields["max_abs_multiplier"][i, j] = float(np.max(np.abs(r.multipliers))) if len(r.multipliers) else (
                float(np.exp(r.exponent * r.period_s)) if np.isfinite(r.period_s) else float("nan"))
            fields["exponent"][i, j] = r.exponent
            fields["regime"][i, j] = r.regime
            fields["periodicity_residual"][i, j] = r.periodicity_residual
        if progress:
            progress(i + 1, n_a)
    r = hull_data_range(model)
    return ChartResult(spec=spec, tuning=spec.tunings, A_w=spec.amplitudes, omega=np.array([c.omega for c in conds0]),
                       U=np.array([c.U for c in conds0]), fields=fields, extrapolated=False, quantity="floquet",
                       table_range=((r.omega_min, r.omega_max), (r.U_min, r.U_max)))


def write_hull_chart(model, spec: ChartSpec, out: str | Path, *, n_steps: int = 64, settle_s: float = 300.0,
                     compiled: bool = True, progress=None, formats: tuple = ("png",)) -> dict:
    """chart.csv, chart.nc, chart.png, chart_ship_units.png (each figure in every one of ``formats``),
    boundary.csv and chart.json of the hull model's Floquet chart into ``out``; returns the summary."""
    from .plots import plot_chart_ship_units, plot_stability_chart
    from .stability import onset_in_ship_units, write_boundary, write_grid

    out = Path(out)
    fl = hull_stability_chart(model, spec, n_steps=n_steps, settle_s=settle_s, compiled=compiled, progress=progress)
    out.mkdir(parents=True, exist_ok=True)
    write_grid(fl, out / "chart.csv", ["max_abs_multiplier", "exponent", "regime", "periodicity_residual"])
    fl.to_netcdf(out / "chart.nc")
    b = write_boundary(fl, out / "boundary.csv")
    plot_stability_chart(fl, out / "chart.png", formats=formats)
    plot_chart_ship_units(fl, out / "chart_ship_units.png", ship=f"{model.ship} (hull model)", formats=formats)
    summary = {"ship": model.ship, "model": "hull", "ship_notes": list(model.notes), "damping": damping_of(model),
               "spec": asdict(fl.spec), "omega_0": model.roll_natural_frequency(),
               "settings": {"n_steps": n_steps, "settle_s": settle_s},
               "data_range": {"omega_rad_s": list(fl.table_range[0]), "U_m_s": list(fl.table_range[1])},
               "extrapolated": False,
               "n_unstable": int(np.sum(fl.field("max_abs_multiplier") > 1)),
               "n_points": int(fl.field("max_abs_multiplier").size),
               "quasi_static_points": int(np.sum(fl.field("regime") == "quasi-static")),
               "min_onset_A_w": min((r["A_w"] for r in b if r["edge"] == "onset"), default=None),
               "amplitude_map": "not computed for the hull model (hours of runs); see prctl simulate --model hull"}
    summary.update(onset_in_ship_units(fl, b))
    (out / "chart.json").write_text(json.dumps(summary, indent=2))
    return summary
