"""Supervised roll prevention in an irregular sea: the onset monitor engages the controller (``prctl supervise``).

For one sea state (JONSWAP Hs, Tp, γ; head seas; ordered speed U) and N realisations of H hours each, every
realisation runs twice with common random numbers (the same sea and the same sensor noise):

* **uncontrolled** — the plant (:class:`~prctl.plant.sea_plant.SeaPlant`) with the actuator idle (no tank
  force, pump off, the ordered speed);
* **supervised** — the same plant; the onset monitor (:class:`prctl.analysis.detection.Monitor`, at the
  sensors' rate, its Weibull null calibrated for that rate) reads the same sensor samples as the controller
  and engages it (:class:`~prctl.mpc.supervisor.Supervisor`); quiet disengages it.

The controller sees measurements only (output feedback, its EKF estimating one dominant wave component)
unless ``feedback="state"`` (labelled). Realisations are points of the sweep engine (local processes, serial
or dask; resumable). Per sea state: P(max roll > level) with and without supervision and their
Clopper-Pearson intervals, engagements and false engagements per hour (engagements in realisations whose
uncontrolled roll stays below 5°), time engaged, speed loss, the speed-order integral (fuel proxy) and the
actuator's effort.

**A polar map as the third option** (``polar_map``: ``prctl polar``'s ``polar.nc`` of the same ship, its sea within
``polar_sea_tolerance`` of this one, checked before any work): on every engagement the supervisor logs the map's
nearest safe (speed, heading) from the ordered point (:class:`~prctl.mpc.supervisor.PolarAdvisor`; safe: p_high at
most ``polar_max_risk``). The plant holds its heading, so the heading part is advice to the operator; with
``controller="polar"`` (speed actuator) the supervisor orders the nearest safe speed at the ordered heading inside
the speed actuator's range (:class:`~prctl.mpc.controllers.PolarSpeedOrder`) — the actuated part. The map's roll
threshold joins the study's levels, so the summary's P(max roll > threshold) with and without supervision stand
beside the map's estimate at the ordered point.
"""

from __future__ import annotations

import functools
import json
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from prctl.analysis.detection import Monitor, MonitorConfig, calibrate, null_indicator_samples
from prctl.analysis.exceedance import clopper_pearson
from prctl.errors import ConditionError
from prctl.hull.ship import load_model
from prctl.model.third_order import damping_of
from prctl.mpc.closed_loop import FEEDBACKS, Scenario, run_closed_loop, write_closed_loop
from prctl.mpc.guidance import check_guidance
from prctl.mpc.studies import shared_loops
from prctl.mpc.supervisor import ForcedAlarm, PolarAdvisor, Supervisor
from prctl.plant.actuated_ship import ACTUATOR_KINDS, ControlledShip
from prctl.plant.polar_map import (
    DEFAULT_HEADING_SCALE_DEG,
    DEFAULT_MAX_RISK,
    DEFAULT_SEA_TOLERANCE,
    DEFAULT_SPEED_SCALE_M_S,
    read_polar_map,
)
from prctl.plant.sea_plant import sea_condition
from prctl.seas.spectra import Jonswap
from prctl.seas.waves import HEAD_SEAS
from prctl.study_runner import Workspace, run_tasks

__all__ = ["SuperviseSpec", "supervise_study", "supervise_realisation", "SUPERVISE_ACTUATORS", "LEVELS_DEG"]

SUPERVISE_ACTUATORS = ("tank", "utank", "speed")
LEVELS_DEG = (5.0, 10.0, 20.0)
FALSE_BELOW_DEG = 5.0

COLUMNS = ("realisation", "seed", "max_roll_uncontrolled_deg", "max_roll_supervised_deg", "status_uncontrolled",
           "status_supervised", "engagements", "false_engagements", "first_engagement_s", "time_engaged_s",
           "alarms", "speed_loss_m_s", "speed_order_ratio", "actuator_rms_fraction", "solve_median_ms",
           "failures", "extrapolated", "omega_e_error_pct", "A_w_error_pct")
#: the extra columns of a study with a polar map: advice issued (one per engagement), the speed ordered by the map
POLAR_COLUMNS = ("advisories", "polar_speed_order_m_s")
_POLAR_KEYS = ("polar_max_risk", "polar_speed_scale_m_s", "polar_heading_scale_deg", "polar_sea_tolerance")


@functools.lru_cache(maxsize=8)
def _read_map(path: str, mtime_ns: int):
    return read_polar_map(path)


@dataclass(frozen=True, kw_only=True)
class SuperviseSpec:
    """One supervised study (every field is in its summary).

    Attributes
    ----------
    Hs, Tp, gamma : float
        JONSWAP significant height [m], peak period [s], peak enhancement.
    U : float
        Ordered speed [m/s].
    band : {"extrapolate", "truncate"}, optional
        What to do with components outside the coefficient tables (:mod:`prctl.seas.spectra`; default extrapolate;
        None with the hull plant).
    actuator : {"tank", "utank", "speed"}
    controller : {"nmpc", "lqr", "rule"}
    realisations, hours, seed, components : the Monte Carlo (realisation r has seed ``seed·1000 + r``).
    feedback, noise : output feedback with IMU noise by default.
    quiet_s, quiet_roll_deg : disengagement rule of the supervisor.
    detectors, engage_roll_deg : the monitor's detectors that engage, and a plain roll-level rule beside them
        [deg] (default 5: the detectors alarm 100-140 s into a fast build-up of an irregular sea, README; None:
        alarms only).
    alarm_min_roll_deg : an alarm engages only if max |roll| over the last minute reached this [deg] (default
        1.5, chosen on seed-2 seas for the false engagements at Hs 6 m; None: every alarm engages).
    phi0_deg : initial roll [deg].
    ship : str, optional
        Ship name or folder (default the paper's); controller's model and plant (no mismatch).
    alarm : {"monitor", "on", "off"}
        ``on``/``off`` force the supervisor (checks: equal to the unsupervised loop / to no control).
    guidance : {"floquet", "basin"}, optional
        The speed NMPC's guidance (None: the kind's default, resolved here so that the summary says which).
    model : {"3rd-order", "hull"}
        The plant's model family: the ship's 3rd-order model (:class:`~prctl.plant.sea_plant.SeaPlant`) or its hull
        model (:class:`~prctl.plant.hull_plant.HullPlant`: every component in the wetted-hull pressure, no band, so
        ``band`` must be None); the controller always predicts with the 3rd-order model.
    polar_map : str, optional
        A polar map (``polar.nc`` or its folder) of the same ship in this sea (each of Hs, Tp, γ within
        ``polar_sea_tolerance``, relative; default 0.05): its advice on every engagement; ``controller="polar"``
        orders its safe speed.
    polar_max_risk : float, optional
        Safe: a cell's p_high at most this (default 0.2).
    polar_speed_scale_m_s, polar_heading_scale_deg : float, optional
        The search's metric (default 1 m/s, 10 deg).
    """

    Hs: float
    Tp: float
    U: float
    gamma: float = 3.3
    band: str | None = None
    actuator: str = "tank"
    controller: str = "nmpc"
    realisations: int = 20
    hours: float = 1.0
    seed: int = 1
    components: int = 30
    feedback: str = "output"
    noise: str = "imu"
    quiet_s: float = 300.0
    quiet_roll_deg: float = 3.0
    engage_roll_deg: float | None = 5.0
    alarm_min_roll_deg: float | None = 1.5
    detectors: tuple = ("glrt", "spectral", "combined")
    phi0_deg: float = 0.5
    alarm: str = "monitor"
    compiled: bool = True
    ship: str | None = None
    levels_deg: tuple = field(default=LEVELS_DEG)
    guidance: str | None = None
    model: str = "3rd-order"
    polar_map: str | None = None
    polar_max_risk: float | None = None
    polar_speed_scale_m_s: float | None = None
    polar_heading_scale_deg: float | None = None
    polar_sea_tolerance: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "levels_deg", tuple(float(v) for v in self.levels_deg))
        object.__setattr__(self, "detectors", tuple(self.detectors))
        if self.actuator not in SUPERVISE_ACTUATORS:
            raise ConditionError(f"--actuator must be one of {', '.join(SUPERVISE_ACTUATORS)} in a sea (heading "
                                 f"changes leave the head-sea model), got {self.actuator!r}")
        if self.controller not in ("nmpc", "lqr", "rule", "polar"):
            raise ConditionError(f"unknown controller {self.controller!r}; choose nmpc, lqr, rule or polar")
        if self.controller == "polar" and not ACTUATOR_KINDS[self.actuator].speed:
            raise ConditionError("the polar controller orders the polar map's safe speed: it needs --actuator speed")
        if self.controller == "polar" and self.polar_map is None:
            raise ConditionError("the polar controller needs --polar-map")
        if self.controller == "lqr" and not ACTUATOR_KINDS[self.actuator].tank:
            raise ConditionError("the LQR baseline is for the tank actuators")
        if self.controller == "rule" and not ACTUATOR_KINDS[self.actuator].speed:
            raise ConditionError("the speed rule needs --actuator speed")
        if self.controller == "nmpc":
            object.__setattr__(self, "guidance", check_guidance(self.actuator, self.guidance))
        elif self.guidance is not None:
            raise ConditionError("--guidance is the NMPC's; the rule and the LQR have none")
        if self.model not in ("3rd-order", "hull"):
            raise ConditionError(f"--model must be 3rd-order or hull, got {self.model!r}")
        if self.model != "hull" and self.band is None:
            object.__setattr__(self, "band", "extrapolate")
        if self.model == "hull" and self.band is not None:
            raise ConditionError("--band does not apply to --model hull: the hull plant models every component (no "
                                 "band)")
        if self.model != "hull" and self.band not in ("extrapolate", "truncate"):
            raise ConditionError(f"--band must be extrapolate or truncate, got {self.band!r}")
        if self.feedback not in FEEDBACKS:
            raise ConditionError(f"--feedback must be one of {', '.join(FEEDBACKS)}")
        if self.alarm not in ("monitor", "on", "off"):
            raise ConditionError(f"alarm must be monitor, on or off, got {self.alarm!r}")
        if int(self.realisations) < 1 or int(self.components) < 1 or int(self.seed) < 0:
            raise ConditionError("realisations and components must be >= 1 and the seed >= 0")
        T = self.hours * 3600.0
        if not (self.hours > 0 and abs(T - round(T)) < 1e-9):
            raise ConditionError(f"--hours must give a positive whole number of seconds, got {self.hours}")
        if not (self.quiet_s > 0 and self.quiet_roll_deg > 0 and self.U >= 0):
            raise ConditionError("quiet_s and quiet_roll_deg must be positive and U non-negative")
        Jonswap(self.Hs, self.Tp, self.gamma)  # the spectrum's own checks (steepness, gamma)
        if any(not lv > 0 for lv in self.levels_deg):
            raise ConditionError("roll levels must be positive")
        self._polar_checks()

    def _polar_checks(self):
        """The polar map's checks before any work: the file, the same ship, the sea within the tolerance, the
        search's settings, and for the polar controller a computed cell in head seas; the defaults resolved (so
        the summary says which) and the map's threshold added to the levels."""
        given = [k for k in _POLAR_KEYS if getattr(self, k) is not None]
        if self.polar_map is None:
            if given:
                raise ConditionError(f"{', '.join('--' + k.replace('_', '-') for k in given)} apply with "
                                     "--polar-map only")
            return
        for k, v in zip(_POLAR_KEYS, (DEFAULT_MAX_RISK, DEFAULT_SPEED_SCALE_M_S, DEFAULT_HEADING_SCALE_DEG,
                                      DEFAULT_SEA_TOLERANCE), strict=True):
            if getattr(self, k) is None:
                object.__setattr__(self, k, float(v))
        pmap = self.polar()
        from prctl.model.ships import load_ship

        pmap.check_ship(load_ship(self.ship).name)
        pmap.check_sea(self.Hs, self.Tp, self.gamma, tolerance=self.polar_sea_tolerance)
        self.advisor()  # max_risk and the metric's checks
        if self.controller == "polar" and not any(abs(pmap.folded_headings() - 180.0) < 1e-9):
            raise ConditionError(f"the polar controller orders a speed in head seas: the polar map {pmap.source} "
                                 "has no head-sea (180 deg) column")
        lv = tuple(sorted({*self.levels_deg, float(pmap.threshold_deg)}))
        object.__setattr__(self, "levels_deg", lv)

    def polar(self):
        """The polar map (read once per file version), or None."""
        if self.polar_map is None:
            return None
        p = Path(self.polar_map)
        f = p / "polar.nc" if p.is_dir() else p
        return _read_map(str(p), f.stat().st_mtime_ns if f.exists() else -1)

    def advisor(self) -> PolarAdvisor | None:
        pmap = self.polar()
        if pmap is None:
            return None
        return PolarAdvisor(pmap, max_risk=self.polar_max_risk, speed_scale_m_s=self.polar_speed_scale_m_s,
                            heading_scale_deg=self.polar_heading_scale_deg)

    @property
    def t_final(self) -> float:
        return float(round(self.hours * 3600.0))

    def sea(self, r: int, table):
        """Realisation ``r`` against the coefficient tables' range ``table`` (its band policy applies there); the
        hull plant's without a band (the same components as the band policy ``extrapolate`` gives)."""
        if self.model == "hull":
            table = None
        return Jonswap(self.Hs, self.Tp, self.gamma).realise(int(self.components), seed=self.realisation_seed(r),
                                                           band=self.band, table=table)

    def realisation_seed(self, r: int) -> int:
        return int(self.seed) * 1000 + int(r)

    def summary(self) -> dict:
        d = asdict(self)
        d["levels_deg"] = list(self.levels_deg)
        d["U_m_s"] = d.pop("U")
        d["Hs_m"], d["Tp_s"] = d.pop("Hs"), d.pop("Tp")
        return d


def monitor_config(fs_hz: float) -> MonitorConfig:
    """The monitor at the sensors' rate, its Weibull null refitted for that rate (400 null windows, seed 1)."""
    c = MonitorConfig(fs_hz=float(fs_hz))
    k, lam = calibrate(null_indicator_samples(c, 400, seed=1))
    return replace(c, weibull_shape=float(k), weibull_scale=float(lam))


def _alarm(spec: SuperviseSpec, dt_sensor: float, ws: Workspace):
    if spec.alarm == "on":
        return ForcedAlarm(True)
    if spec.alarm == "off":
        return ForcedAlarm(False)
    fs = float(1.0 / dt_sensor)
    return Monitor(ws.get(("monitor_config", fs), lambda: monitor_config(fs)))


def supervise_realisation(spec: SuperviseSpec, r: int, *, keep_series: bool = False, out: str | Path | None = None,
                          workspace: Workspace | None = None, progress=None, formats: tuple = ("png",)) -> dict:
    """Realisation ``r``: the uncontrolled and the supervised run (common random numbers); a row of
    :data:`COLUMNS` (plus ``series`` with both roll records [deg] if ``keep_series``). With ``out``, the
    supervised run's time series, summary and figure are written there (``prctl mpc --sea jonswap
    --supervised``; the figure in each of ``formats``). ``workspace`` shares the built controllers between
    realisations (default: a fresh one)."""
    ws = workspace or Workspace(load_model)
    loops = shared_loops(ws, spec.actuator, spec.compiled, spec.ship, spec.guidance, plant_model=spec.model)
    sea = spec.sea(r, loops.model.coefficients.range)
    seed = spec.realisation_seed(r)
    cond = sea_condition(sea, spec.U, phi0=float(np.radians(spec.phi0_deg)), label=f"realisation {r}")
    sc = Scenario(condition=cond, sea=sea, t_final=spec.t_final, feedback=spec.feedback, noise=spec.noise,
                  seed=seed)
    plant = loops.sea_plant(sc)

    def sensors(ctl):
        return ctl.observer.ekf.sensors if spec.feedback == "output" else None

    c0 = loops.controller("none", sc, plant)
    r0 = run_closed_loop(plant, c0, sc, sensors=sensors(c0))
    advisor = spec.advisor()
    inner = loops.controller(spec.controller, sc, plant, advisor=advisor)
    sup = Supervisor(inner, _alarm(spec, sc.dt_sensor, ws), detectors=spec.detectors, quiet_s=spec.quiet_s,
                     quiet_roll_deg=spec.quiet_roll_deg, engage_roll_deg=spec.engage_roll_deg,
                     alarm_min_roll_deg=spec.alarm_min_roll_deg, advisor=advisor)
    r1 = run_closed_loop(plant, sup, sc, sensors=sensors(inner), progress=progress)
    sv = sup.summary(float(r1.time[-1]))
    if out is not None:
        write_closed_loop(r1, out, baseline=r0, extra={"ship": loops.model.ship, "supervision": sv,
                                                       "study": spec.summary(), "realisation": int(r),
                                                       "range": _range_note(spec, loops.model, loops.hull),
                                                       "sea_model": _sea_model(spec),
                                                       "damping": damping_of(loops.model),
                                                       "actuator_hardware": loops.ctl_model.hardware_summary()},
                          formats=formats)
    s0, s1 = r0.summary(), r1.summary()
    quiet = s0["max_roll_deg"] < FALSE_BELOW_DEG
    est = s1.get("estimator") or {}
    row = {
        "realisation": int(r), "seed": seed,
        "max_roll_uncontrolled_deg": s0["max_roll_deg"], "max_roll_supervised_deg": s1["max_roll_deg"],
        "status_uncontrolled": s0["plant_status"], "status_supervised": s1["plant_status"],
        "engagements": sv["n_engagements"], "false_engagements": sv["n_engagements"] if quiet else 0,
        "first_engagement_s": sv["engagements"][0][0] if sv["engagements"] else None,
        "time_engaged_s": sv["time_engaged_s"], "alarms": sv["alarms"],
        "speed_loss_m_s": s1.get("speed_loss_m_s", 0.0),
        "speed_order_ratio": _speed_order_ratio(r1, spec.U),
        "actuator_rms_fraction": s1.get("actuator_rms_fraction"),
        "solve_median_ms": (s1.get("solve_time_ms") or {}).get("median"), "failures": s1["failures"],
        "extrapolated": bool(s0["extrapolated"] or s1["extrapolated"]),
        "omega_e_error_pct": est.get("omega_e_error_pct_median_last_200s"),
        "A_w_error_pct": est.get("A_w_error_pct_median_last_200s"),
    }
    if advisor is not None:
        order = getattr(inner, "polar_order", None)
        row["advisories"] = len(sup.advice)
        row["polar_speed_order_m_s"] = None if order is None or order["cell"] is None else order["U_c_m_s"]
    if keep_series:
        row["series"] = {"time_s": r0.time.tolist(), "roll_uncontrolled_deg": np.degrees(r0.state("phi")).tolist(),
                         "roll_supervised_deg": np.degrees(r1.state("phi")).tolist()}
    return row


def _speed_order_ratio(res, U_ord: float) -> float | None:
    """∫ U_c dt / (U_ord T): the speed-order integral against sailing at the ordered speed (a fuel proxy)."""
    if "U_c" not in res.input_labels or U_ord <= 0:
        return None
    Uc = res.inputs[:, res.input_labels.index("U_c")]
    return float(np.mean(Uc) / U_ord)


def _point(p: dict, ws: Workspace) -> dict:
    spec = SuperviseSpec(**p["spec"])
    return supervise_realisation(spec, int(p["realisation"]), workspace=ws)


def _num(v):
    if v is None or v == "":
        return None
    try:
        return float(v)
    except (TypeError, ValueError):
        return v


def summarise(spec: SuperviseSpec, rows: list[dict]) -> dict:
    """Probabilities with Clopper-Pearson intervals (95 %) and the supervision's cost, from the per-realisation
    rows (stored statistics: the maxima of each run)."""
    ok = [r for r in rows if r.get("status", "ok") == "ok"]
    n = len(ok)
    hours = n * spec.hours
    m0 = np.array([_num(r["max_roll_uncontrolled_deg"]) for r in ok], float)
    m1 = np.array([_num(r["max_roll_supervised_deg"]) for r in ok], float)
    out = {"levels_deg": list(spec.levels_deg), "realisations": n, "hours_each": spec.hours,
           "errors": len(rows) - n}
    for key, m in (("uncontrolled", m0), ("supervised", m1)):
        k = [int(np.sum(m > lv)) for lv in spec.levels_deg]
        out[f"p_{key}"] = [ki / n if n else None for ki in k]
        out[f"p_{key}_ci"] = [[float(v) for v in clopper_pearson(ki, n)] if n else None for ki in k]
        out[f"exceedances_{key}"] = k

    def tot(name):
        return float(sum(_num(r[name]) or 0.0 for r in ok))

    def given(name):  # the column's values where the run had one
        return [v for v in (_num(r[name]) for r in ok) if v is not None]

    out["engagements_per_hour"] = tot("engagements") / hours if hours else None
    out["false_engagements_per_hour"] = tot("false_engagements") / hours if hours else None
    quiet_runs = int(np.sum(m0 < FALSE_BELOW_DEG))
    out["false_engagement_definition"] = (f"engagements in realisations whose uncontrolled max roll stays below "
                                          f"{FALSE_BELOW_DEG:g} deg ({quiet_runs} of {n}), per hour of all runs")
    out["time_engaged_fraction"] = tot("time_engaged_s") / (hours * 3600.0) if hours else None
    if ACTUATOR_KINDS[spec.actuator].speed:
        out["mean_speed_loss_m_s"] = tot("speed_loss_m_s") / n if n else None
        vals = given("speed_order_ratio")
        out["speed_order_ratio_mean"] = float(np.mean(vals)) if vals else None
    else:
        vals = given("actuator_rms_fraction")
        out["actuator_rms_fraction_mean"] = float(np.mean(vals)) if vals else None
    sol = given("solve_median_ms")
    out["solve_median_ms"] = float(np.median(sol)) if sol else None
    out["failures"] = int(tot("failures"))
    out["extrapolated"] = any(str(r["extrapolated"]).lower() in ("true", "1") for r in ok)
    for k in ("omega_e_error_pct", "A_w_error_pct"):
        vals = given(k)
        out[f"estimator_{k}_median"] = float(np.median(vals)) if vals else None
    return out


def supervise_study(spec: SuperviseSpec, out: str | Path, *, workers: int | None = None,
                    scheduler: str | None = None, resume: bool = True, progress=None) -> dict:
    """Run the study on the sweep engine; writes ``realisations.csv`` (resumable) and ``summary.json``."""
    out = Path(out)
    pts = [{"point": r, "realisation": r, "spec": asdict(spec)} for r in range(int(spec.realisations))]
    cols = list(COLUMNS) + (list(POLAR_COLUMNS) if spec.polar_map is not None else [])
    rows = run_tasks(_point, pts, out, "realisations.csv", cols,
                     meta={"kind": "supervise", "spec": spec.summary()}, workers=workers, scheduler=scheduler,
                     resume=resume, loader=load_model, progress=progress)
    hull = load_model(spec.ship, family="hull") if spec.model == "hull" else None
    s = {"study": "supervise", "spec": spec.summary(), "feedback": spec.feedback, "plant_model": spec.model,
         "controller_model": "3rd-order", **summarise(spec, rows), "sea_model": _sea_model(spec),
         "range": _range_note(spec, load_model(spec.ship), hull), "damping": damping_of(load_model(spec.ship)),
         "actuator_hardware": ControlledShip(load_model(spec.ship), spec.actuator).hardware_summary()}
    if hull is not None:
        s["plant_damping"] = dict(hull.damping)
        s["plant_notes"] = list(hull.notes)
    if spec.polar_map is not None:
        s["polar_guidance"] = polar_guidance_summary(spec, rows, s)
    (out / "summary.json").write_text(json.dumps(s, indent=2))
    return s


def polar_guidance_summary(spec: SuperviseSpec, rows: list[dict], summary: dict) -> dict:
    """The polar map's part of a study's summary: its settings and provenance, the advice at the ordered point
    (the same in every realisation: one ordered point, one map), what is advised and what actuated, the advice
    issued, and the map's estimate at the ordered point beside this study's measured exceedance of its threshold."""
    adv = spec.advisor()
    pmap = adv.map
    a = adv.advise(spec.U, HEAD_SEAS)
    ok = [r for r in rows if r.get("status", "ok") == "ok"]
    j = list(summary["levels_deg"]).index(float(pmap.threshold_deg))
    out = {**adv.settings(), "sea_tolerance": spec.polar_sea_tolerance,
           "advice_at_ordered_point": a.as_dict(),
           "heading": "advised to the operator only: the supervised plant holds its heading (a heading change in "
                      "a sea is not modelled)",
           "speed": ("actuated: the polar controller orders the nearest safe speed at the ordered heading inside "
                     "the speed actuator's range" if spec.controller == "polar" else
                     f"advised to the operator; the engaged {spec.controller} controller acts by its own rule"),
           "advisories": int(sum(int(_num(r.get("advisories")) or 0) for r in ok)),
           "map_vs_study": {
               "threshold_deg": float(pmap.threshold_deg),
               "map_at_ordered_point": a.at_cell, "map_hours": float(pmap.hours), "map_model": pmap.model,
               "study_hours": spec.hours, "study_plant_model": spec.model,
               "p_uncontrolled": summary["p_uncontrolled"][j], "p_uncontrolled_ci": summary["p_uncontrolled_ci"][j],
               "p_supervised": summary["p_supervised"][j], "p_supervised_ci": summary["p_supervised_ci"][j],
               "note": "comparable only where the exposure, the plant model and the seeds agree (the map's are "
                       "its own)"}}
    if spec.controller == "polar":
        orders = sorted({_num(r.get("polar_speed_order_m_s")) for r in ok} - {None})
        out["speed_orders_m_s"] = orders
    return out


def _sea_model(spec: SuperviseSpec) -> str:
    if spec.model == "hull":
        return ("JONSWAP, long-crested head seas; the plant is the hull model: every component in the wetted-hull "
                "pressure, radiation by Cummins' equation, diffraction per component (prctl.plant.hull_plant); the "
                "controller's 3rd-order model and its EKF estimate one dominant component")
    return ("JONSWAP, long-crested head seas; hull-wave coefficients of each component at (omega_i, U); added mass "
            "and damping at the peak (prctl.simulation.sea_runs)")


def _range_note(spec: SuperviseSpec, model, hull=None) -> str:
    if hull is not None:
        sea = spec.sea(0, None)
        w = hull.data.omega_bem
        E = sea.amplitude**2
        inside = float(E[(sea.omega >= w[0]) & (sea.omega <= w[-1])].sum() / E.sum())
        return (f"hull plant: {100 * inside:.1f} % of realisation 0's energy lies inside the BEM grid [{w[0]:g}, "
                f"{w[-1]:g}] rad/s (outside it the diffraction follows the stated asymptotics; restoring, Froude-"
                "Krylov and radiation need no grid); no band policy")
    r = model.coefficients.range
    sea = spec.sea(0, r)
    return (f"{100 * sea.band_energy_fraction:.1f} % of the spectrum's energy lies inside the coefficient tables' "
            f"frequency band [{r.omega_min:g}, {r.omega_max:g}] rad/s; band policy {spec.band!r} (extrapolate: the "
            f"coefficients of the components outside are clamped to the band's edges, flagged)")
