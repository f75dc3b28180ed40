"""The tank tests as the judge of the hull model (issue 29 item 2): the paper ship's 22 ballistic tank experiments
(Tables 6-7 conditions and initial states, 1000 s) run with the large-roll hull model of a hull ship with the paper's
particulars, beside the paper's 3rd-order model (and the calibrated one) on the same tests, against Table 8.

Nothing here is taken from the tank measurements: the hull model's data are the hull's (offsets, BEM, the ship.toml's
roll damping); Table 8 is read only to score. Resonance is :func:`prctl.analysis.validation.is_resonant` (max |φ| over
the last 200 s ≥ 5°) for a model, Table 8 ≥ 5° for the tank (the 13 resonant tests), as :func:`run_validation`.

For each test the model's roll is summarised three ways (issue 29 item 4): its peak over the whole run (what Table 8
reports for the tank: the maximum of a record), its settled amplitude (max |φ| over the last ``window`` seconds) and
the time its roll first reaches 90 % of its peak (a peak long before the end of a run that then settles lower is a
transient overshoot).
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from prctl._runtime.formats import write_csv
from prctl.analysis.validation import is_resonant, tank_scores
from prctl.errors import DataError
from prctl.model.tables import load_ship_data
from prctl.model.third_order import Condition
from prctl.simulation.simulator import SimulationResult, simulate_batch

__all__ = ["TankModelRow", "TankJudgeResult", "judge_hull_model", "write_tank_judge", "scores", "check_paper_ship",
           "check_tests", "summary", "tank_markdown", "TANK_CSV_COLUMNS", "PAPER_PARTICULARS"]

#: Table 1 of the paper (L_pp, B, T [m]): the tank tests are this ship's
PAPER_PARTICULARS = {"L_pp_m": 281.0, "B_m": 32.26, "T_m": 11.75}
#: how far a hull ship's particulars may lie from Table 1 for the tank tests to apply to it (relative)
PARTICULARS_TOLERANCE = 0.01

#: the models beside the hull model, by column prefix: (ship, fitted to the tank)
REFERENCE_MODELS = {"paper": ("container-2007", False), "calibrated": ("container-2007-calibrated", True)}


@dataclass(kw_only=True, frozen=True)
class TankModelRow:
    """One model on one test [SI inside; degrees only in the names]."""

    max_roll_deg: float
    settled_roll_deg: float
    t_peak_s: float
    resonant: bool
    status: str

    def error_pct(self, measured_deg: float) -> float:
        return float(100 * (self.max_roll_deg - measured_deg) / measured_deg)


def _summarise(res: SimulationResult, *, threshold_deg: float, window: float) -> TankModelRow:
    phi = np.abs(res.states[:, res.labels.index("phi")])
    peak = float(np.max(phi))
    t_end = float(res.time[-1])
    i90 = int(np.argmax(phi >= 0.9 * peak)) if peak > 0 else 0
    return TankModelRow(max_roll_deg=float(np.degrees(peak)),
                        settled_roll_deg=float(np.degrees(res.max_abs("phi", t_from=t_end - window))),
                        t_peak_s=float(res.time[i90]), resonant=is_resonant(res, threshold_deg=threshold_deg,
                                                                             window=window),
                        status=res.status)


#: the scores of predictions against the tank (one scorer for validation, calibration and this judge)
scores = tank_scores


@dataclass(kw_only=True, frozen=True)
class TankJudgeResult:
    """The tests (Table 8's order), each model's row per test, and the settings that produced them."""

    ship: str
    experiments: tuple  # of prctl.model.tables.Experiment
    models: dict  # name -> tuple[TankModelRow, ...] (same order as experiments)
    omega_0: dict  # name -> roll natural frequency [rad/s]
    settings: dict
    hull: dict  # the hull model's provenance: damping, BEM, notes
    timing_s: dict = field(default_factory=dict)

    @property
    def measured_deg(self) -> np.ndarray:
        return np.array([e.max_roll_exp_deg for e in self.experiments])

    @property
    def resonant_tank(self) -> np.ndarray:
        return self.measured_deg >= self.settings["resonance_deg"]

    def scores(self, name: str) -> dict:
        rows = self.models[name]
        return scores([r.max_roll_deg for r in rows], [r.resonant for r in rows], self.measured_deg,
                      self.resonant_tank)


def check_paper_ship(hull) -> None:
    """A :class:`DataError` unless the hull ship has the paper ship's Table 1 particulars (L_pp, B, and the draught
    its loading implies) to :data:`PARTICULARS_TOLERANCE`: the tank tests are that ship's."""
    pa = hull.ship.particulars
    have = {"L_pp_m": float(pa["L_pp_m"]), "B_m": float(pa["B_m"]), "T_m": float(hull.equilibrium.draught_mid_m)}
    off = [f"{k} {have[k]:g} (paper {v:g})" for k, v in PAPER_PARTICULARS.items()
           if abs(have[k] - v) > PARTICULARS_TOLERANCE * v]
    if off:
        raise DataError(f"the tank tests (Tables 6-8) are the paper's 281 m container ship's; ship {hull.ship.name!r} "
                        f"is another ship ({', '.join(off)})")


def check_tests(exps, data=None) -> None:
    """A :class:`DataError` for a test id that is not one of Table 6's."""
    data = data or load_ship_data()
    known = sorted(e.exp for e in data.experiments)
    unknown = sorted(set(int(x) for x in exps) - set(known))
    if unknown:
        raise DataError(f"unknown tank test(s) {', '.join(map(str, unknown))}; Table 6 has {known[0]}-{known[-1]}")


def judge_hull_model(ship="container-2007-hull", *, exps=None, t_final: float = 1000.0, h: float = 1.0,
                     resonance_deg: float = 5.0, window: float = 200.0, references=tuple(REFERENCE_MODELS),
                     compiled: bool = True, model=None, progress=None) -> TankJudgeResult:
    """Run the tank tests (all 22, or the ids ``exps``) with the hull model of ``ship`` and with the reference models
    (``references``: keys of :data:`REFERENCE_MODELS`), RK4 at step ``h`` for ``t_final`` seconds from Table 7's
    initial states (other states zero); ``compiled=False`` runs CasADi's virtual machine instead of compiled C (no
    compile: for short runs); ``model``: the ship's hull model if already built
    (``load_model(ship, family="hull")``)."""
    from prctl.hull.ship import hull_model_ship, load_model

    hull = hull_model_ship(ship)
    check_paper_ship(hull)
    data = load_ship_data()
    order = sorted(data.experiments, key=lambda e: (e.A_w, e.omega, e.omega_e_table))  # Table 8's order
    if exps is not None:
        check_tests(exps, data)
        order = [e for e in order if e.exp in {int(x) for x in exps}]
    conds = [Condition.from_experiment(e) for e in order]
    say = progress or (lambda _text: None)
    timing = {}
    t0 = time.perf_counter()
    model = model if model is not None else load_model(hull.ship.folder, family="hull")
    timing["hull_model_build_s"] = time.perf_counter() - t0
    say(f"hull model of {hull.ship.name}: {model.n_radiation} radiation states, omega_0 "
        f"{model.roll_natural_frequency():.4f} rad/s; running {len(conds)} tests x {t_final:g} s (h = {h:g} s)")
    t0 = time.perf_counter()
    runs = simulate_batch(model, conds, t_final=t_final, h=h, method="rk4", compiled=compiled)
    timing["hull_runs_s"] = time.perf_counter() - t0
    kw = dict(threshold_deg=resonance_deg, window=window)
    models = {"hull": tuple(_summarise(r, **kw) for r in runs)}
    omega_0 = {"hull": model.roll_natural_frequency()}
    for name in references:
        ref_ship, _ = REFERENCE_MODELS[name]
        t0 = time.perf_counter()
        m = load_model(ref_ship)
        rr = simulate_batch(m, conds, t_final=t_final, h=1.0, method="rk4", compiled=compiled)
        timing[f"{name}_runs_s"] = time.perf_counter() - t0
        models[name] = tuple(_summarise(r, **kw) for r in rr)
        omega_0[name] = m.roll_natural_frequency()
        say(f"{name} model ({ref_ship}): {len(rr)} tests in {timing[f'{name}_runs_s']:.1f} s")
    b = hull.bem()
    rd = hull.roll_damping()
    hull_info = {
        "damping": {"source": rd["source"], "method": rd["method"],
                    "U_m_s": [float(u) for u in rd["U"]], "B44_viscous_N_m_s": [float(v) for v in rd["B44_viscous"]],
                    "B44q_N_m_s2": [float(v) for v in rd["B44q"]],
                    "B44_radiation_at_omega_0_N_m_s": rd.get("B44_radiation_at_omega_0")},
        "bem": {"omega_rad_s": [float(w) for w in b["omega"]], "mesh": b["mesh"], "settings": b.get("settings"),
                "capytaine_version": b.get("capytaine_version", ""),
                "table": _relative(b.get("path"), hull.ship.folder)},
        "radiation_fit": model.data.provenance.get("radiation_fit_error"),
        "radiation_order": model.data.provenance.get("radiation_order"),
        "n_radiation_states": model.n_radiation,
        "I_x_kg_m2": model.data.I_x, "C44_N_m_rad": float(model.stiffness()[1, 1]),
        "notes": list(model.notes),
    }
    settings = {"t_final_s": t_final, "h_s": h, "reference_h_s": 1.0, "method": "rk4", "resonance_deg": resonance_deg,
                "window_s": window, "tests": [e.exp for e in order], "references": list(references),
                "initial_state": "Table 7's z0 and phi0, all other states zero (paper Section 5)"}
    return TankJudgeResult(ship=hull.ship.name, experiments=tuple(order), models=models, omega_0=omega_0,
                           settings=settings, hull=hull_info, timing_s=timing)


#: per-model columns of tank.csv (prefix ``<model>_``)
_MODEL_COLUMNS = ("tuning", "max_roll_deg", "settled_roll_deg", "t_peak_s", "error_pct", "settled_error_pct",
                  "resonant", "status")
_TEST_COLUMNS = ("exp", "A_w_m", "omega_rad_s", "U_m_s", "omega_e_rad_s", "z0_m", "phi0_deg", "max_roll_tank_deg",
                 "resonant_tank")


def TANK_CSV_COLUMNS(models) -> list[str]:  # noqa: N802 - a column list that depends on the models
    return list(_TEST_COLUMNS) + [f"{m}_{c}" for m in models for c in _MODEL_COLUMNS]


def _rows(res: TankJudgeResult) -> list[dict]:
    out = []
    thr = res.settings["resonance_deg"]
    for i, e in enumerate(res.experiments):
        c = Condition.from_experiment(e)
        row = {"exp": e.exp, "A_w_m": e.A_w, "omega_rad_s": e.omega, "U_m_s": e.U, "omega_e_rad_s": c.omega_e,
               "z0_m": e.z0, "phi0_deg": float(np.degrees(e.phi0)), "max_roll_tank_deg": e.max_roll_exp_deg,
               "resonant_tank": bool(e.max_roll_exp_deg >= thr)}
        for m, rows in res.models.items():
            r = rows[i]
            row |= {f"{m}_tuning": c.omega_e / res.omega_0[m], f"{m}_max_roll_deg": r.max_roll_deg,
                    f"{m}_settled_roll_deg": r.settled_roll_deg, f"{m}_t_peak_s": r.t_peak_s,
                    f"{m}_error_pct": r.error_pct(e.max_roll_exp_deg),
                    f"{m}_settled_error_pct": float(100 * (r.settled_roll_deg - e.max_roll_exp_deg)
                                                    / e.max_roll_exp_deg),
                    f"{m}_resonant": r.resonant, f"{m}_status": r.status}
        out.append(row)
    return out


def summary(res: TankJudgeResult) -> dict:
    """``tank_summary.json``: the hull model's scores at the top level (the issue's interface), every model's under
    ``models``, the settings, the hull model's provenance and the run times."""
    h = res.scores("hull")
    models = {}
    for m in res.models:
        fitted = False if m == "hull" else REFERENCE_MODELS[m][1]
        ship = res.ship if m == "hull" else REFERENCE_MODELS[m][0]
        models[m] = res.scores(m) | {"ship": ship, "model": "hull" if m == "hull" else "3rd-order",
                                     "fitted_to_tank": fitted, "omega_0_rad_s": res.omega_0[m]}
    rows = _rows(res)
    res_rows = [r for r in rows if r["resonant_tank"]]
    for m in res.models:
        models[m]["mean_abs_error_settled_pct"] = float(np.mean([abs(r[f"{m}_settled_error_pct"]) for r in res_rows])) \
            if res_rows else float("nan")
    return {"ship": res.ship, "model": "hull", "against": "tank", "fitted_to_tank": False,
            **{k: h[k] for k in ("mean_abs_error_pct", "true_positives", "false_positives", "true_negatives",
                                 "false_negatives", "resonant_tests")},
            "mean_abs_error_settled_pct": models["hull"]["mean_abs_error_settled_pct"],
            "models": models, "settings": res.settings, "hull_model": res.hull, "timing_s": res.timing_s,
            "definitions": {
                "mean_abs_error_pct": "mean over the tank's resonant tests (Table 8 >= resonance_deg) of |model max "
                                      "|phi| over the whole run - Table 8| / Table 8",
                "mean_abs_error_settled_pct": "the same with the model's settled amplitude (max |phi| over the last "
                                              "window_s) in place of its whole-run maximum",
                "resonant (model)": "max |phi| over the last window_s >= resonance_deg, or capsized "
                                    "(prctl.analysis.validation.is_resonant)",
                "fitted_to_tank": "whether any parameter of the model was taken from Table 8 (the calibrated "
                                  "ship's factors were)"}}


def write_tank_judge(res: TankJudgeResult, out: str | Path) -> list[Path]:
    """``tank.csv`` (one row per test, header first, units in the names), its sidecar ``tank.json``,
    ``tank_summary.json`` and ``tank.md`` (the same as a table) into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cols = TANK_CSV_COLUMNS(list(res.models))
    p = write_csv(out / "tank.csv", _rows(res), cols, float_fmt=".6g")
    meta = {"what": f"the 22 tank tests (Tables 6-8 of Holden et al. 2007) predicted by the hull model of {res.ship} "
                    "beside the 3rd-order models", "ship": res.ship, "settings": res.settings,
            "models": {m: ("hull model (prctl.model.hull_model) of " + res.ship) if m == "hull" else
                       f"3rd-order model of {REFERENCE_MODELS[m][0]}" for m in res.models},
            "columns": {
                "exp": "test id (Table 6)", "A_w_m": "wave amplitude [m]", "omega_rad_s": "wave frequency [rad/s]",
                "U_m_s": "ship speed [m/s]", "omega_e_rad_s": "encounter frequency [rad/s] (computed)",
                "z0_m": "initial heave (Table 7) [m]", "phi0_deg": "initial roll (Table 7) [deg]",
                "max_roll_tank_deg": "Table 8: measured max |phi| [deg]",
                "resonant_tank": "Table 8 >= resonance_deg",
                "<m>_tuning": "omega_e / the model's roll natural frequency",
                "<m>_max_roll_deg": "the model's max |phi| over the whole run [deg]",
                "<m>_settled_roll_deg": "the model's max |phi| over the last window_s [deg] (its settled amplitude)",
                "<m>_t_peak_s": "first time the model's |phi| reaches 90 % of its whole-run max [s]",
                "<m>_error_pct": "(max_roll - Table 8) / Table 8 [%]",
                "<m>_settled_error_pct": "(settled_roll - Table 8) / Table 8 [%]",
                "<m>_resonant": "max |phi| over the last window_s >= resonance_deg, or capsized",
                "<m>_status": "ok / capsized / diverged"},
            "sources": {"conditions": "Tables 6-7", "measured": "Table 8 (read only to score)",
                        "hull_model": res.hull}}
    (out / "tank.json").write_text(json.dumps(meta, indent=2, default=_json))
    s = out / "tank_summary.json"
    s.write_text(json.dumps(summary(res), indent=2, default=_json))
    md = out / "tank.md"
    md.write_text(tank_markdown(res))
    return [p, out / "tank.json", s, md]


def tank_markdown(res: TankJudgeResult) -> str:
    """The scores per model and the per-test table (Table 8's order) as Markdown."""
    names = list(res.models)
    lines = [f"Tank tests (Tables 6-8) predicted by the hull model of {res.ship} and by the 3rd-order models: RK4, "
             f"h = {res.settings['h_s']:g} s (3rd-order {res.settings['reference_h_s']:g} s), "
             f"{res.settings['t_final_s']:g} s from Table 7's initial states; resonant if max |phi| over the last "
             f"{res.settings['window_s']:g} s >= {res.settings['resonance_deg']:g} deg (tank: Table 8 >= "
             f"{res.settings['resonance_deg']:g} deg).", "",
             "| model | fitted to the tank | omega_0 [rad/s] | mean abs error of the peak [%] | of the settled "
             "amplitude [%] | TP | FP | TN | FN |", "|---|---|---|---|---|---|---|---|---|"]
    sm = summary(res)["models"]
    for m in names:
        c = sm[m]
        lines.append(f"| {m} ({c['ship']}) | {'yes' if c['fitted_to_tank'] else 'no'} | {c['omega_0_rad_s']:.4f} | "
                     f"{c['mean_abs_error_pct']:.1f} | {c['mean_abs_error_settled_pct']:.1f} | "
                     f"{c['true_positives']} | {c['false_positives']} | {c['true_negatives']} | "
                     f"{c['false_negatives']} |")
    lines += ["", "Per test: max |phi| over the run / over the last window [deg], R = resonant.", "",
              "| exp | A_w [m] | U [m/s] | omega [rad/s] | tank [deg] | "
              + " | ".join(f"{m}: tuning, peak / settled" for m in names) + " |",
              "|---|---|---|---|---|" + "---|" * len(names)]
    for r in _rows(res):
        cells = [f"{r[f'{m}_tuning']:.3f}, {r[f'{m}_max_roll_deg']:.2f} / {r[f'{m}_settled_roll_deg']:.2f}"
                 + (" R" if r[f"{m}_resonant"] else "") for m in names]
        lines.append(f"| {r['exp']} | {r['A_w_m']:g} | {r['U_m_s']:g} | {r['omega_rad_s']:g} | "
                     f"{r['max_roll_tank_deg']:.2f}{' R' if r['resonant_tank'] else ''} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _relative(path, folder) -> str | None:
    """A file's path relative to the ship's folder (no machine path in a committed result)."""
    import os

    return None if path is None else os.path.relpath(Path(path).resolve(), Path(folder).resolve())


def _json(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    if hasattr(v, "__dataclass_fields__"):
        return asdict(v)
    return str(v)
