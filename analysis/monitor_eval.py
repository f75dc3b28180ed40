"""``prctl detect`` (a monitor over a measured record) and ``prctl detect-eval`` (the monitor's evaluation on
simulated, noisy records).

Input of ``detect``: a CSV with a header naming ``time_s`` and ``roll_deg``, ``pitch_deg``, ``heave_m`` (the
names ``phi_deg``, ``theta_deg``, ``z_m`` that ``prctl simulate`` writes are accepted too; other columns are
ignored), uniformly sampled at ≥ 1 Hz, times increasing, no missing values.

Evaluation records (all with the ``imu`` sensor noise of :mod:`prctl.plant.sensors`: 0.05° on roll and pitch,
0.05 m on heave, white; sampled at 2 Hz from RK4 runs with h = 0.5 s):

* ``experiment``: the 22 tank conditions of Table 6 (regular waves, the experiments' initial roll), 1000 s;
* ``wave-group``: bichromatic seas of two equal components inside the tabulated band (wave groups), and
  JONSWAP seas truncated to the band (``--band truncate``, stated), 1800 s;
* ``forced``: non-parametric roll: an external roll moment K0 cos(ω_e t) at the encounter frequency on
  conditions where the upright ship is stable (roll at ω_e), 1000 s after a 600 s warm-up (the free
  transient at ω_0 has decayed); and the synchronous case, a moment at
  the roll natural frequency ω_0 (reported apart: in 2:1-tuned waves it is indistinguishable from onset);
* ``decay``: free roll decay from 3° in the non-resonant experiments' waves.

Truth comes from the noise-free simulation: an experiment, wave-group or decay record is *resonant* if its
roll exceeds 5°, *marginal* if its roll grows to a peak between 2° and 5° (above 1.1 times its initial
roll: a parametric episode that stays small; listed, in neither rate), otherwise non-resonant; forced
records are non-resonant; synchronous records are reported apart. Calibration (Weibull κ, λ_0) uses the
null of the test (independent narrow-band roll and pitch,
:func:`~prctl.analysis.detection.null_indicator_samples`, seed ``train_seed``); the monitor's window, M and
P_F were chosen on the records of seed 1; the table uses seed 2 (independent noise, other phases and sea
realisations).
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, replace
from pathlib import Path

import casadi as ca
import numpy as np

from prctl._runtime.formats import save_figure, write_csv
from prctl.errors import PrctlError
from prctl.model.third_order import ShipModel
from prctl.plant.sensors import imu_sigma
from prctl.simulation.integrators import rk4_step
from prctl.simulation.simulator import simulate

from .detection import (
    DETECTORS,
    AlarmLatch,
    MonitorConfig,
    calibrate,
    detect_record,
    glrt_threshold,
    null_indicator_samples,
)

__all__ = ["read_series", "check_series", "run_detect", "evaluate_monitor", "Record", "FORCED_WARMUP_S",
           "measure_record", "forced_roll_function"]

#: forced-roll records start this long after the moment is switched on [s] (the free transient at ω_0 has
#: decayed by then: a steadily forced roll, as the issue's "roll at ω_e")
FORCED_WARMUP_S = 600.0

_ALIASES = {"roll_deg": ("roll_deg", "phi_deg"), "pitch_deg": ("pitch_deg", "theta_deg"), "heave_m": ("heave_m", "z_m")}


def read_series(path: str | Path) -> dict:
    """Read and check a motion record; returns time [s], roll, pitch [rad], heave [m] and ``fs_hz``."""
    path = Path(path)
    if not path.is_file():
        raise PrctlError(f"{path}: no such file")
    try:
        with path.open(newline="") as fh:
            rd = csv.reader(fh)
            header = [h.strip() for h in next(rd, [])]
            rows = list(rd)
    except (OSError, UnicodeDecodeError) as exc:
        raise PrctlError(f"{path}: cannot read ({exc})") from None
    cols = {}
    for want, names in {"time_s": ("time_s",), **_ALIASES}.items():
        hit = [n for n in names if n in header]
        if not hit:
            raise PrctlError(f"{path}: the header needs a column {' or '.join(names)} (found: {', '.join(header)})")
        cols[want] = header.index(hit[0])
    if len(rows) < 2:
        raise PrctlError(f"{path}: needs at least two samples")
    data = {}
    for name, j in cols.items():
        vals = []
        for i, r in enumerate(rows):
            try:
                v = float(r[j])
            except (IndexError, ValueError):
                raise PrctlError(f"{path}: line {i + 2}: {name} is missing or not a number") from None
            if not math.isfinite(v):
                raise PrctlError(f"{path}: line {i + 2}: {name} is {r[j]} (NaN or infinite values are not accepted)")
            vals.append(v)
        data[name] = np.array(vals)
    t = data["time_s"]
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.flatnonzero(dt <= 0)[0])
        raise PrctlError(f"{path}: times must increase (line {i + 3}: {t[i + 1]:g} s after {t[i]:g} s)")
    h = float(np.median(dt))
    if np.max(np.abs(dt - h)) > 1e-3 * h + 1e-9:
        i = int(np.argmax(np.abs(dt - h)))
        raise PrctlError(f"{path}: sampling is not uniform (step {dt[i]:g} s at t = {t[i]:g} s, median {h:g} s): "
                         f"gaps or jitter; resample the record first")
    fs = 1.0 / h
    if fs < 1.0 - 1e-9:
        raise PrctlError(f"{path}: sampled at {fs:g} Hz; the monitor needs at least 1 Hz")
    return {"time_s": t, "roll": np.radians(data["roll_deg"]), "pitch": np.radians(data["pitch_deg"]),
            "heave": data["heave_m"], "fs_hz": fs}


def _config_for(fs: float, base: MonitorConfig | None = None) -> MonitorConfig:
    return replace(base or MonitorConfig(), fs_hz=float(fs))


def check_series(path: str | Path, config: MonitorConfig | None = None) -> tuple[dict, MonitorConfig]:
    """:func:`read_series` plus the monitor's needs (enough samples for its windows); the config at the
    record's sample rate."""
    rec = read_series(path)
    cfg = _config_for(rec["fs_hz"], config)
    n_needed = cfg.n_window * cfg.glrt_samples
    if rec["time_s"].size < n_needed:
        raise PrctlError(f"{path}: {rec['time_s'].size} samples are fewer than the {n_needed} the tests need "
                         f"({cfg.glrt_samples} windows of {cfg.window_s:g} s)")
    return rec, cfg


def run_detect(path: str | Path, out: Path, *, config: MonitorConfig | None = None, figure: bool = True,
               formats: tuple = ("png",)) -> dict:
    """Run the monitor over the record in ``path``; write alarms.csv, summary.json, detect.png (in each of
    ``formats``: png, svg, pdf) into ``out``."""
    rec, cfg = check_series(path, config)
    res = detect_record(rec["time_s"], rec["roll"], rec["pitch"], rec["heave"], cfg)
    write_csv(out / "alarms.csv", [{"time_s": float(a.time_s), "detector": a.detector, "statistic": float(a.statistic),
                                    "threshold": float(a.threshold)} for a in res.alarms],
              ["time_s", "detector", "statistic", "threshold"], float_fmt=".6g")
    summary = {
        "input": str(path), "samples": int(rec["time_s"].size), "sample_rate_hz": rec["fs_hz"],
        "duration_s": float(rec["time_s"][-1] - rec["time_s"][0]),
        "first_alarm_s": res.first_alarm["combined"],
        "first_alarm_by_detector_s": res.first_alarm,
        "alarms": len(res.alarms), "max_roll_deg": float(np.degrees(np.max(np.abs(rec["roll"])))),
        "glrt_threshold": res.threshold,
        "config": {k: (list(v) if isinstance(v, tuple) else v) for k, v in cfg.__dict__.items()},
        "note": "first_alarm_s is the combined detector's (GLRT and the 2:1 frequency condition); "
                "times in the record's own time base",
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    if figure:
        plot_detection(rec, res, out / "detect.png", formats=formats)
    return summary


def plot_detection(rec: dict, res, path: Path, title: str = "", *, formats=None) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 7))

    (a1, a2, a3) = fig.subplots(3, 1, sharex=True)
    a1.plot(rec["time_s"], np.degrees(rec["roll"]), lw=0.7, label="roll")
    a1.plot(rec["time_s"], np.degrees(rec["pitch"]), lw=0.7, label="pitch")
    colors = {"spectral": "tab:green", "glrt": "tab:orange", "combined": "tab:red"}
    for d in DETECTORS:
        t = res.first_alarm[d]
        if t is not None:
            for ax in (a1, a2, a3):
                ax.axvline(t, color=colors[d], ls="--", lw=1, label=f"first {d} alarm" if ax is a1 else None)
    a1.set_ylabel("angle [deg]")
    a1.legend(fontsize=7, ncol=2)
    a2.plot(res.trace_time_s, res.indicator, lw=0.8, color="k")
    a2.set_ylabel("phase-corr. indicator")
    a2.set_ylim(0, 1.05)
    a3.semilogy(res.trace_time_s, np.maximum(res.glrt, 1e-3), lw=0.8, label="GLRT g")
    a3.axhline(res.threshold, color="tab:orange", lw=0.8, label=f"threshold h = {res.threshold:.2f}")
    a3.plot(res.trace_time_s, np.where(res.ratio_ok, 1e-3 * 1.5, np.nan), "g|", ms=6, label="2:1 condition met")
    a3.set_ylabel("GLRT statistic")
    a3.set_xlabel("time [s]")
    a3.legend(fontsize=7)
    if title:
        a1.set_title(title, fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, formats=formats, dpi=100)


# ------------------------------------------------------------------------------------ evaluation records
@dataclass(kw_only=True, frozen=True)
class Record:
    """One evaluation record: measured (noisy) channels and the noise-free truth."""

    name: str
    kind: str  # experiment | wave-group | forced | synchronous | decay
    time_s: np.ndarray
    roll: np.ndarray
    pitch: np.ndarray
    heave: np.ndarray
    true_max_roll_deg: float
    t5_s: float | None
    t10_s: float | None
    start_roll_deg: float = 0.0

    @property
    def truth(self) -> str:
        """``resonant``, ``marginal``, ``non-resonant`` or ``synchronous`` (see the module's notes)."""
        if self.kind == "synchronous":
            return "synchronous"
        if self.kind == "forced":
            return "non-resonant"
        if self.true_max_roll_deg > 5.0:
            return "resonant"
        grew = self.true_max_roll_deg > max(2.0, 1.1 * self.start_roll_deg)
        return "marginal" if grew and self.kind != "decay" else "non-resonant"

    @property
    def resonant(self) -> bool:
        return self.truth == "resonant"

    @property
    def hours(self) -> float:
        return float(self.time_s[-1] - self.time_s[0]) / 3600


def _first(t, phi, deg):
    idx = np.flatnonzero(np.abs(phi) > np.radians(deg))
    return float(t[idx[0]]) if idx.size else None


def measure_record(name, kind, t, X, seed) -> Record:
    """The noisy record (IMU noise of :mod:`prctl.plant.sensors`, generator seeded with ``seed``) of the noise-free
    states ``X`` [SI, radians] sampled at times ``t`` [s], with its truth (maximum roll, first passages)."""
    rng = np.random.default_rng(seed)
    n = len(t)
    roll = X[:, 1] + rng.normal(0, imu_sigma("phi"), n)
    pitch = X[:, 2] + rng.normal(0, imu_sigma("theta"), n)
    heave = X[:, 0] + rng.normal(0, imu_sigma("z"), n)
    return Record(name=name, kind=kind, time_s=t, roll=roll, pitch=pitch, heave=heave,
                  true_max_roll_deg=float(np.degrees(np.max(np.abs(X[:, 1])))),
                  t5_s=_first(t, X[:, 1], 5.0), t10_s=_first(t, X[:, 1],
                                                             10.0), start_roll_deg=float(np.degrees(abs(X[0, 1]))))


def forced_roll_function(model: ShipModel, h: float, n: int) -> ca.Function:
    """RK4 trajectory of the ship with an external roll moment K0 cos(ω_f t) [N m]: args (x0, (K0, ω_f), p)."""
    def build():
        x = ca.SX.sym("x", 8)  # the 7 states and time
        p = ca.SX.sym("p", model.f.size1_in(2))
        q = ca.SX.sym("q", 2)  # K0 [N m], ω_f [rad/s]
        nc = p.numel() - 2
        tau = ca.vertcat(0, q[0] * ca.cos(q[1] * x[7]), 0)
        xd = ca.vertcat(model.rhs_expr(x[:7], ca.DM.zeros(1), p[:nc], p[nc], p[nc + 1], tau=tau), 1)
        f = ca.Function("forced", [x, q, p], [xd])
        return rk4_step(f, h).mapaccum(n)
    return model.functions.get(("forced_roll", float(h), n), build)


def _records(model: ShipModel, seed: int, *, h: float = 0.5) -> list[Record]:
    from prctl.seas import spectra as seas
    from prctl.simulation.sea_runs import SeaRun, simulate_sea

    recs = []
    exps = [int(e.exp) for e in model.require_experiments("detect-eval (its records are the experiments')")]
    for k, e in enumerate(exps):
        c = model.condition(e)
        r = simulate(model, c, t_final=1000.0, h=h)
        recs.append(measure_record(f"exp {e}", "experiment", r.time, r.states, seed * 1000 + k))
    table = model.coefficients.range
    rng = np.random.default_rng(seed)
    groups = [((0.4530, 0.4764), 1.25), ((0.4425, 0.4640), 1.25), ((0.4640, 0.4893), 1.0), ((0.4530, 0.4640), 1.5),
              ((0.4425, 0.4530), 0.75), ((0.4764, 0.4893), 1.0)]
    for k, ((w1, w2), a) in enumerate(groups):
        s = seas.components([a, a], [w1, w2], rng.uniform(0, 2 * np.pi, 2), table=table)
        r = simulate_sea(model, SeaRun(sea=s, U=5.4806), t_final=1800.0, h=h, capsize_deg=1e3)
        recs.append(measure_record(f"bichromatic {w1}+{w2} rad/s, 2x{a} m", "wave-group", r.time, r.states,
                             seed * 1000 + 100 + k))
    J = [seas.Jonswap(Hs, 2 * np.pi / 0.464) for Hs in (5.0, 7.0, 9.0, 11.0)]
    for k, sp in enumerate(J):
        for j in range(2):
            s = sp.realise(30, seed=seed * 100 + 10 * k + j, band="truncate", table=table)
            r = simulate_sea(model, SeaRun(sea=s, U=5.4806), t_final=1800.0, h=h, capsize_deg=1e3)
            recs.append(measure_record(f"JONSWAP Hs={sp.Hs:g} m (truncated to the band), seed {s.parameters['seed']}",
                                 "wave-group", r.time, r.states, seed * 1000 + 200 + 2 * k + j))
    n, n_warm = int(round(1000.0 / h)), int(round(FORCED_WARMUP_S / h))
    F = forced_roll_function(model, h, n + n_warm)
    t = np.arange(1, n + 1) * h
    stable = [1173, 1175, 1179, 1181]  # the upright ship is stable in these waves (the model; validation.csv)
    for k, e in enumerate(stable):
        c = model.condition(e)
        p, _ = model.parameters(c)
        x0 = np.r_[c.initial_state(), 0.0]
        x0[1] = 0.0
        for K0 in (1e8, 3e8):
            X = np.array(F(x0, [K0, c.omega_e], p)).T[n_warm:]
            recs.append(measure_record(f"forced at omega_e, exp {e} waves, K0={K0:.0e} N m", "forced", t, X,
                                 seed * 1000 + 300 + 2 * k + int(K0 > 2e8)))
        w0 = model.roll_natural_frequency(c.omega, c.U)
        X = np.array(F(x0, [3e7, w0], p)).T[n_warm:]
        recs.append(measure_record(f"forced at omega_0 (synchronous), exp {e} waves", "synchronous", t, X,
                             seed * 1000 + 400 + k))
        r = simulate(model, c, t_final=1000.0, h=h, x0=[c.z0, np.radians(3.0), 0, 0, 0, 0])
        recs.append(measure_record(f"decay from 3 deg, exp {e} waves", "decay", r.time, r.states,
                                   seed * 1000 + 500 + k))
    return recs


def _alarm_onsets(res, h: float) -> np.ndarray:
    """Combined-alarm times for threshold h, recomputed from the trace with the monitor's re-arm rule (ROC)."""
    on = (res.glrt >= h) & res.ratio_ok & res.sustained
    latch = AlarmLatch(res.config.rearm_s)
    return np.array([t for t, o in zip(res.trace_time_s, on, strict=True) if latch(t, bool(o))])


def evaluate_monitor(out: Path, *, config: MonitorConfig | None = None, train_seed: int = 1, test_seed: int = 2,
                     progress=None, formats: tuple = ("png",)) -> dict:
    """Calibrate on the null (seed ``train_seed``), evaluate on the records of ``test_seed``; write
    detect_eval.csv (per record), detect_eval_summary.csv, roc.csv, calibration.json and figures (roc, lead_times,
    example_KIND, each in every one of ``formats``: png, svg, pdf)."""
    model = ShipModel()
    base = replace(config or MonitorConfig(), fs_hz=2.0)
    vals = null_indicator_samples(base, 400, seed=train_seed)
    kappa, lam = calibrate(vals)
    if progress:
        progress(1, 3)
    cfg = replace(base, weibull_shape=kappa, weibull_scale=lam)
    test = _records(model, test_seed)
    if progress:
        progress(2, 3)
    rows, results = [], []
    for r in test:
        d = detect_record(r.time_s, r.roll, r.pitch, r.heave, cfg)
        results.append((r, d))
        fa = d.first_alarm
        rows.append({"record": r.name, "kind": r.kind, "truth": r.truth, "hours": r.hours,
                     "true_max_roll_deg": r.true_max_roll_deg, "t_5deg_s": r.t5_s, "t_10deg_s": r.t10_s,
                     **{f"first_{k}_s": fa[k] for k in DETECTORS},
                     "alarms_combined": sum(a.detector == "combined" for a in d.alarms),
                     "lead_5deg_s": (r.t5_s - fa["combined"]) if (r.t5_s is not None and fa["combined"] is not None)
                     else None,
                     "lead_10deg_s": (r.t10_s - fa["combined"]) if (r.t10_s is not None and fa["combined"] is not None)
                     else None})
    _write_csv(out / "detect_eval.csv", rows)
    summary = _summarise(results, cfg)
    _write_csv(out / "detect_eval_summary.csv", summary["table"])
    roc = _roc(results, cfg)
    _write_csv(out / "roc.csv", roc)
    calib = {"weibull_shape": kappa, "weibull_scale": lam, "n_indicator_values": len(vals),
             "train_seed": train_seed, "test_seed": test_seed, "glrt_threshold": cfg.threshold,
             "p_false_alarm": cfg.p_false_alarm, "glrt_samples": cfg.glrt_samples,
             "null": "independent narrow-band Gaussian roll (omega_e/2 +- 15 %) and pitch (omega_e +- 15 %)",
             "records_test": len(test)}
    (out / "calibration.json").write_text(json.dumps(calib, indent=2))
    _plot_eval(results, roc, cfg, out, formats)
    if progress:
        progress(3, 3)
    return {"calibration": calib, "summary": summary, "rows": rows}


def _write_csv(path: Path, rows: list[dict]):
    write_csv(path, rows, float_fmt=".6g")


def _summarise(results, cfg) -> dict:
    table = []
    for kind in ("experiment", "wave-group", "decay", "forced", "synchronous", "all (without synchronous)"):
        sel = [(r, d) for r, d in results if (kind.startswith("all") and r.kind != "synchronous") or r.kind == kind]
        if not sel:
            continue
        res = [(r, d) for r, d in sel if r.truth == "resonant"]
        non = [(r, d) for r, d in sel if r.truth in ("non-resonant", "synchronous")]
        marg = [(r, d) for r, d in sel if r.truth == "marginal"]
        before5 = [d.first_alarm["combined"] is not None and r.t5_s is not None and d.first_alarm["combined"] <= r.t5_s
                   for r, d in res]
        detected = [d.first_alarm["combined"] is not None for r, d in res]
        leads5 = [r.t5_s - d.first_alarm["combined"] for r, d in res
                  if d.first_alarm["combined"] is not None and r.t5_s is not None]
        leads10 = [r.t10_s - d.first_alarm["combined"] for r, d in res
                   if d.first_alarm["combined"] is not None and r.t10_s is not None]
        n_fa = sum(sum(a.detector == "combined" for a in d.alarms) for r, d in non)
        hours = sum(r.hours for r, d in non)
        silent = sum(d.first_alarm["combined"] is None for r, d in non)
        table.append({"records": kind, "resonant": len(res), "detected": sum(detected),
                      "detected_before_5deg": sum(before5),
                      "median_lead_5deg_s": float(np.median(leads5)) if leads5 else None,
                      "min_lead_5deg_s": float(np.min(leads5)) if leads5 else None,
                      "median_lead_10deg_s": float(np.median(leads10)) if leads10 else None,
                      "non_resonant": len(non), "non_resonant_silent": silent, "non_resonant_hours": hours,
                      "false_alarms_per_hour": n_fa / hours if hours else None,
                      "marginal": len(marg), "marginal_alarmed": sum(d.first_alarm["combined"] is not None
                                                                     for _, d in marg)})
    return {"table": table}


def _roc(results, cfg) -> list[dict]:
    """Detection before 5° vs false alarms per hour as the GLRT threshold varies (combined detector);
    the synchronous records are left out of both."""
    rows = []
    res = [(r, d) for r, d in results if r.resonant and r.t5_s is not None]
    non = [(r, d) for r, d in results if r.truth == "non-resonant"]
    hours = sum(r.hours for r, _ in non)
    for pf in np.geomspace(1e-12, 0.5, 40):
        h = glrt_threshold(cfg.glrt_samples, float(pf))
        det = 0
        for r, d in res:
            on = _alarm_onsets(d, h)
            det += bool(on.size and on[0] <= r.t5_s)
        fa = sum(_alarm_onsets(d, h).size for _, d in non)
        rows.append({"p_false_alarm": float(pf), "threshold": h, "detection_before_5deg": det / max(1, len(res)),
                     "false_alarms_per_hour": fa / hours})
    return rows


def _plot_eval(results, roc, cfg, out: Path, formats: tuple = ("png",)):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5, 4))

    ax = fig.subplots()
    fa = np.array([r["false_alarms_per_hour"] for r in roc])
    pd = np.array([r["detection_before_5deg"] for r in roc])
    ax.plot(fa, pd, "o-", ms=3)
    cur = min(roc, key=lambda r: abs(np.log(r["p_false_alarm"]) - np.log(cfg.p_false_alarm)))
    ax.plot([cur["false_alarms_per_hour"]], [cur["detection_before_5deg"]], "r*", ms=12,
            label=f"default P_F = {cfg.p_false_alarm:g}")
    ax.set_xscale("symlog", linthresh=0.1)
    ax.set_xlabel("false alarms per hour (non-resonant records)")
    ax.set_ylabel("share of resonant records alarmed before 5 deg")
    ax.set_title("ROC of the combined detector (GLRT threshold varied)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, out / "roc.png", formats=formats, dpi=110)
    fig = Figure(figsize=(8, 4.5))
    ax = fig.subplots()
    res = [(r, d) for r, d in results if r.resonant]
    for i, (r, d) in enumerate(res):
        if r.t5_s is not None:
            ax.plot([r.t5_s], [i], "ks", ms=4, label="roll reaches 5 deg" if i == 0 else None)
        if r.t10_s is not None:
            ax.plot([r.t10_s], [i], "k^", ms=4, label="roll reaches 10 deg" if i == 0 else None)
        fa = d.first_alarm["combined"]
        if fa is not None:
            ax.plot([fa], [i], "r*", ms=7, label="first combined alarm" if i == 0 else None)
    ax.set_yticks(range(len(res)), [r.name[:38] for r, _ in res], fontsize=6)
    ax.set_xlabel("time [s]")
    ax.set_title("resonant test records: alarm vs roll reaching 5 and 10 deg", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, out / "lead_times.png", formats=formats, dpi=110)
    # one example record of each kind
    for kind in ("experiment", "wave-group", "forced", "decay"):
        ex = [(r, d) for r, d in results if r.kind == kind]
        if not ex:
            continue
        r, d = max(ex, key=lambda rd: rd[0].true_max_roll_deg) if kind != "decay" else ex[0]
        rec = {"time_s": r.time_s, "roll": r.roll, "pitch": r.pitch}
        plot_detection(rec, d, out / f"example_{kind}.png", title=r.name, formats=formats)
