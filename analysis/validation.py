"""Validation of the model on the 22 ballistic tank experiments (paper Section 5, Tables 6-8, Figs. 2-24)."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from prctl._runtime.formats import write_csv
from prctl.model.third_order import Condition, ShipModel
from prctl.simulation.simulator import SimulationResult, simulate_batch

from .tank_transients import tank_transients, write_tank_transients

__all__ = ["ValidationRow", "ValidationResult", "run_validation", "write_validation", "is_resonant", "tank_scores"]

VALIDATION_COLUMNS = (
    "exp", "U", "omega", "A_w", "omega_e", "omega_e_table", "tuning", "tuning_table",
    "max_roll_deg", "max_roll_exp_deg", "error_pct", "max_heave_m", "max_pitch_deg",
    "resonance", "resonance_exp", "status",
)  # fmt: skip


#: column names in the CSV files: units in the name
CSV_HEADER = {"U": "U_m_s", "omega": "omega_rad_s", "A_w": "A_w_m", "omega_e": "omega_e_rad_s",
              "omega_e_table": "omega_e_table_rad_s"}


def is_resonant(res: SimulationResult, *, threshold_deg: float, window: float) -> bool:
    """Sustained parametric roll: max |φ| over the last ``window`` seconds ≥ ``threshold_deg``.

    A run that capsized counts as resonant.
    """
    if res.status == "capsized":
        return True
    t_end = res.time[-1]
    return bool(np.degrees(res.max_abs("phi", t_from=t_end - window)) >= threshold_deg)


def tank_scores(max_roll_deg, resonant, measured_deg, resonant_tank) -> dict:
    """Predictions judged against the tank tests: the mean |error| [%] of the predicted maxima over the tank's
    resonant tests (NaN if there is none), their number, and the confusion counts of (predicted, tank) resonance.

    The one scorer of the tank comparisons: :attr:`ValidationResult.confusion`, the calibration's scores
    (:mod:`prctl.analysis.calibration`) and the hull model's judge (:mod:`prctl.analysis.tank_judge`) each take the
    keys they report from it.

    Parameters
    ----------
    max_roll_deg, measured_deg : array of float
        Predicted and measured largest |roll| of each test [deg].
    resonant, resonant_tank : array of bool
        Whether the prediction, and the tank, called each test resonant.

    Returns
    -------
    dict
        ``mean_abs_error_pct``, ``resonant_tests``, ``true_positives``, ``false_positives``, ``true_negatives``,
        ``false_negatives`` (in this order).
    """
    p, r = np.asarray(max_roll_deg, float), np.asarray(resonant, bool)
    m, t = np.asarray(measured_deg, float), np.asarray(resonant_tank, bool)
    err = 100 * (p - m) / m
    return {"mean_abs_error_pct": float(np.mean(np.abs(err[t]))) if t.any() else float("nan"),
            "resonant_tests": int(t.sum()),
            "true_positives": int(np.sum(r & t)), "false_positives": int(np.sum(r & ~t)),
            "true_negatives": int(np.sum(~r & ~t)), "false_negatives": int(np.sum(~r & t))}


@dataclass(kw_only=True, frozen=True)
class ValidationRow:
    """One line of the validation table (angles in degrees at this edge, as in Table 8)."""

    exp: int
    U: float
    omega: float
    A_w: float
    omega_e: float
    omega_e_table: float
    tuning: float
    tuning_table: float
    max_roll_deg: float
    max_roll_exp_deg: float
    error_pct: float
    max_heave_m: float
    max_pitch_deg: float
    resonance: bool
    resonance_exp: bool
    status: str
    # RK4 (h) against the adaptive integrator, whole run
    max_roll_adaptive_deg: float = float("nan")
    rk4_err_roll_deg: float = float("nan")
    rk4_err_heave_m: float = float("nan")
    rk4_err_pitch_deg: float = float("nan")


@dataclass(kw_only=True, frozen=True)
class ValidationResult:
    rows: tuple[ValidationRow, ...]
    rk4: tuple[SimulationResult, ...]
    adaptive: tuple[SimulationResult, ...] | None
    settings: dict
    omega_0: float

    def row(self, exp: int) -> ValidationRow:
        return next(r for r in self.rows if r.exp == int(exp))

    @property
    def confusion(self) -> dict[str, int]:
        """Counts of (simulated, experimental) resonance outcomes (:func:`tank_scores`, its keys in the singular)."""
        s = tank_scores([r.max_roll_deg for r in self.rows], [r.resonance for r in self.rows],
                        [r.max_roll_exp_deg for r in self.rows], [r.resonance_exp for r in self.rows])
        return {k: s[f"{k}s"] for k in ("true_positive", "false_positive", "true_negative", "false_negative")}


def run_validation(
    model: ShipModel | None = None,
    *,
    t_final: float = 1000.0,
    h: float = 1.0,
    adaptive: bool = True,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    resonance_deg: float = 5.0,
    window: float = 200.0,
) -> ValidationResult:
    """Run all experiments ballistically from the initial conditions of Table 7.

    Parameters
    ----------
    t_final : float
        Full-scale duration [s] (paper: 1000 s).
    h : float
        RK4 step [s] (paper: 1 s).
    adaptive : bool
        Also run CVODES at ``rtol``/``atol`` and report the RK4 discretisation error.
    resonance_deg, window : float
        A run is resonant if max |φ| over its last ``window`` seconds is ≥ ``resonance_deg``; an
        experiment is resonant if its measured max |φ| is ≥ ``resonance_deg`` (5° separates the 13
        resonant tank runs, all ≥ 8.9°, from the 9 others, all ≤ 2.1°).
    """
    model = model or ShipModel()
    exps = model.require_experiments("validation")
    conds = [Condition.from_experiment(e) for e in exps]
    rk = simulate_batch(model, conds, t_final=t_final, h=h, method="rk4")
    ad = simulate_batch(model, conds, t_final=t_final, h=h, method="cvodes", rtol=rtol, atol=atol) if adaptive else None
    w0 = model.roll_natural_frequency()
    rows = []
    for i, (e, c, r) in enumerate(zip(exps, conds, rk, strict=True)):
        mr = np.degrees(r.max_abs("phi"))
        extra = {}
        if ad is not None:
            a = ad[i]
            n = min(a.states.shape[0], r.states.shape[0])
            d = np.abs(a.states[:n, :3] - r.states[:n, :3]).max(axis=0)
            extra = dict(
                max_roll_adaptive_deg=float(np.degrees(a.max_abs("phi"))),
                rk4_err_roll_deg=float(np.degrees(d[1])),
                rk4_err_heave_m=float(d[0]),
                rk4_err_pitch_deg=float(np.degrees(d[2])),
            )
        rows.append(
            ValidationRow(
                exp=e.exp, U=e.U, omega=e.omega, A_w=e.A_w, omega_e=c.omega_e, omega_e_table=e.omega_e_table,
                tuning=c.omega_e / w0, tuning_table=e.tuning_table, max_roll_deg=float(mr),
                max_roll_exp_deg=e.max_roll_exp_deg,
                error_pct=float(100 * (mr - e.max_roll_exp_deg) / e.max_roll_exp_deg),
                max_heave_m=r.max_abs("z"), max_pitch_deg=float(np.degrees(r.max_abs("theta"))),
                resonance=is_resonant(r, threshold_deg=resonance_deg, window=window),
                resonance_exp=bool(e.max_roll_exp_deg >= resonance_deg), status=r.status, **extra,
            )
        )  # fmt: skip
    rows.sort(key=lambda r: (r.A_w, r.omega, r.tuning))  # the order of Table 8
    settings = dict(ship=model.ship, ship_notes=list(model.source.notes), t_final=t_final, h=h, method="rk4",
                    adaptive="cvodes" if adaptive else None, rtol=rtol, atol=atol, resonance_deg=resonance_deg,
                    window=window)
    return ValidationResult(rows=tuple(rows), rk4=tuple(rk), adaptive=None if ad is None else tuple(ad),
                            settings=settings, omega_0=w0)



def validation_transients(result: ValidationResult):
    """The resonant tests' transient peak, settled roll and time to the tank's value in the validation's own RK4
    runs (:func:`prctl.analysis.tank_transients.tank_transients`: where the error against the tank is)."""
    by = {r.exp: r for r in result.rows}
    s = result.settings
    return tank_transients(result.rk4, [by[int(r.condition.label)] for r in result.rk4], omega_0=result.omega_0,
                           ship=s["ship"], window=s["window"], resonance_deg=s["resonance_deg"])


def write_validation(result: ValidationResult, out: str | Path, *, figures: bool = True,
                     formats: tuple = ("png",)) -> list[Path]:
    """Write validation.csv/.md, rk4_vs_adaptive.csv/.md, transients.csv/.json/.md, summary.json and the figures
    (under ``figures/``, each in every one of ``formats``: png, svg, pdf) into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    cols = list(VALIDATION_COLUMNS)
    p = out / "validation.csv"
    write_csv(p, [{CSV_HEADER.get(c, c): v for c, v in asdict(r).items()} for r in result.rows],
              [CSV_HEADER.get(c, c) for c in cols], float_fmt=".6g")
    written.append(p)
    p = out / "validation.md"
    p.write_text(validation_markdown(result))
    written.append(p)
    if result.adaptive is not None:
        p = out / "rk4_vs_adaptive.csv"
        acols = ["exp", "max_roll_deg", "max_roll_adaptive_deg", "rk4_err_roll_deg", "rk4_err_heave_m",
                 "rk4_err_pitch_deg"]
        write_csv(p, [asdict(r) for r in result.rows], acols, float_fmt=".6g")
        written.append(p)
        p = out / "rk4_vs_adaptive.md"
        p.write_text(adaptive_markdown(result))
        written.append(p)
    tr = validation_transients(result)
    written += write_tank_transients(tr, out)
    p = out / "summary.json"
    p.write_text(json.dumps({"settings": result.settings, "omega_0": result.omega_0,
                             "confusion": result.confusion, "transients": tr.counts()}, indent=2))
    written.append(p)
    if figures:
        from prctl.analysis.plots import plot_figure24, plot_time_series

        figdir = out / "figures"
        figdir.mkdir(exist_ok=True)
        ad = {int(r.condition.label): r for r in result.adaptive} if result.adaptive else {}
        for r in result.rk4:
            e = int(r.condition.label)
            plot_time_series(r, figdir / f"exp_{e}.png", other=ad.get(e), title=f"Exp. {e}", formats=formats)
            written += [figdir / f"exp_{e}.{fmt}" for fmt in formats]
        plot_figure24(result, figdir / "figure24_max_roll_vs_tuning.png", formats=formats)
        written += [figdir / f"figure24_max_roll_vs_tuning.{fmt}" for fmt in formats]
    return written


def validation_markdown(result: ValidationResult) -> str:
    s = result.settings
    lines = [
        f"Validation on the 22 experiments: RK4, h = {s['h']:g} s, {s['t_final']:g} s full scale, "
        f"ω_0 = {result.omega_0:.5f} rad/s (model), resonance if max |φ| over the last {s['window']:g} s "
        f"≥ {s['resonance_deg']:g}°.",
        "",
        "| exp | U [m/s] | ω [rad/s] | A_w [m] | ω_e [rad/s] | ω_e/ω_0 | Table 8 ω_e/ω_0 | max φ sim [°] | "
        "max φ exp [°] | error [%] | max z [m] | max θ [°] | resonance sim | resonance exp |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in result.rows:
        lines.append(
            f"| {r.exp} | {r.U:.4f} | {r.omega:.4f} | {r.A_w:.1f} | {r.omega_e:.4f} | {r.tuning:.4f} | "
            f"{r.tuning_table:.4f} | {r.max_roll_deg:.2f} | {r.max_roll_exp_deg:.2f} | {r.error_pct:.1f} | "
            f"{r.max_heave_m:.3f} | {r.max_pitch_deg:.2f} | {'yes' if r.resonance else 'no'} | "
            f"{'yes' if r.resonance_exp else 'no'} |"
        )
    c = result.confusion
    lines += ["", f"Outcome: {c['true_positive']} true positives, {c['false_positive']} false positives, "
              f"{c['true_negative']} true negatives, {c['false_negative']} false negatives."]
    return "\n".join(lines) + "\n"


def adaptive_markdown(result: ValidationResult) -> str:
    s = result.settings
    lines = [
        f"RK4 (h = {s['h']:g} s) against CVODES (rtol = {s['rtol']:g}, atol = {s['atol']:g}), "
        "largest difference over the run:",
        "",
        "| exp | max φ RK4 [°] | max φ CVODES [°] | max |Δφ| [°] | max |Δz| [m] | max |Δθ| [°] |",
        "|---|---|---|---|---|---|",
    ]
    for r in result.rows:
        lines.append(f"| {r.exp} | {r.max_roll_deg:.3f} | {r.max_roll_adaptive_deg:.3f} | {r.rk4_err_roll_deg:.3g} |"
                     f" {r.rk4_err_heave_m:.3g} | {r.rk4_err_pitch_deg:.3g} |")
    return "\n".join(lines) + "\n"
