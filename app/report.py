"""Scripted reports: a TOML study file -> one self-contained HTML report (+ Markdown with PNGs, + JSON).

Each section runs library functions with the parameters of the study file, states the command that
reproduces it, and renders tables and figures. A section that fails is reported in place with its error
and the others still build. The numbers depend only on the study file and the code (solver timings are
marked as machine-dependent); the report records package versions and the git revision.
"""

from __future__ import annotations

import base64
import html
import json
import subprocess
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from prctl._runtime.formats import save_figure
from prctl._runtime.schema import ANY, BOOLEAN, COUNT, NON_NEGATIVE_INT, NUMBER, POSITIVE, Key, check_table
from prctl.errors import PrctlError
from prctl.model.tables import read_toml

__all__ = ["build_report", "load_study", "SECTIONS"]

SECTIONS = ("model", "validation", "calibration", "chart", "seas", "detection", "nonlinear", "mpc", "hull",
            "large_roll")
#: the [large_roll] keys that describe a run (refused beside ``results``, which reads one instead)
LARGE_ROLL_RUN_KEYS = ("tunings", "A_w", "wavelength_m", "t_final", "settle_s", "h", "phi0_deg", "onset_A_w", "Hs",
                       "Tp", "U_sea", "realisations", "hours", "seed")
#: the keys of each section of a study file, and what they hold
SCHEMA: dict[str, dict[str, Key]] = {
    "model": {"omega": ANY, "U": ANY},
    "validation": {"t_final": POSITIVE, "h": POSITIVE, "adaptive": BOOLEAN, "figures": BOOLEAN},
    "calibration": {"factors": Key(kind="list"), "samples": COUNT, "starts": COUNT, "generations": NON_NEGATIVE_INT,
                    "bootstrap": NON_NEGATIVE_INT, "seed": NON_NEGATIVE_INT, "margin": POSITIVE,
                    "bounds": Key(kind="table")},
    "chart": {"sweep": Key(kind="string"), "fixed": NUMBER, "tuning_min": POSITIVE, "tuning_max": POSITIVE,
              "n_tuning": COUNT, "A_min": NUMBER, "A_max": POSITIVE, "n_amp": COUNT, "extrapolate": BOOLEAN,
              "amplitude": BOOLEAN, "t_final": POSITIVE, "n_steps": COUNT},
    "mpc": {"closed_loops": Key(kind="list"), "compare_actuators": Key(kind="list"), "compare_exps": ANY,
            "mode": Key(kind="string", choices=("prevention", "recovery")), "t_final": POSITIVE,
            "t_engage": Key(kind="number", minimum=0.0),
            "compiled": BOOLEAN},
    "seas": {"Hs": Key(kind="list"), "Tp": POSITIVE, "U": Key(kind="list"), "gamma": POSITIVE, "hours": POSITIVE,
             "realisations": COUNT, "components": COUNT, "bands": Key(kind="list")},
    "detection": {"train_seed": NON_NEGATIVE_INT, "test_seed": NON_NEGATIVE_INT},
    "nonlinear": {"sweep": Key(kind="string"), "A_w": Key(kind="list"), "fixed": NUMBER, "lam_min": NUMBER,
                  "lam_max": NUMBER, "extrapolate": BOOLEAN, "tank_chart": BOOLEAN, "basin": BOOLEAN},
    "hull": {"ship": Key(kind="string"), "chart_U": ANY, "tuning_min": POSITIVE, "tuning_max": POSITIVE,
             "n_tuning": COUNT, "A_max": POSITIVE, "n_amp": COUNT, "Hs": ANY, "Tp": ANY, "U": ANY, "hours": POSITIVE,
             "realisations": COUNT, "components": COUNT},
    "large_roll": {"ship": Key(kind="string"), "results": Key(kind="string"), "tunings": Key(kind="list"),
                   "A_w": Key(kind="list"), "wavelength_m": POSITIVE, "t_final": POSITIVE, "settle_s": POSITIVE,
                   "h": POSITIVE, "phi0_deg": NUMBER, "onset_A_w": Key(kind="list"), "Hs": Key(kind="list"),
                   "Tp": POSITIVE, "U_sea": Key(kind="number", minimum=0.0), "realisations": COUNT, "hours": POSITIVE,
                   "seed": NON_NEGATIVE_INT},
}


@dataclass
class Table:
    headers: list[str]
    rows: list[list]
    caption: str = ""


@dataclass(kw_only=True)
class Section:
    key: str
    title: str
    command: str = ""
    text: list[str] = field(default_factory=list)
    tables: list[Table] = field(default_factory=list)
    figures: list[tuple[Path, str]] = field(default_factory=list)
    numbers: dict = field(default_factory=dict)
    error: str | None = None
    #: one-line verdicts for the report's summary at the top
    summary: list[str] = field(default_factory=list)


def load_study(path: str | Path | None) -> dict:
    """Read and check a study file; ``None`` = the default study (a copy of reports/paper.toml shipped
    inside the package, so that ``prctl report --out DIR`` reproduces the paper from any install)."""
    data = read_toml(Path(__file__).with_name("paper.toml") if path is None else path, "study file")
    where = f"study file {path}"
    for k, v in data.items():
        if k in ("title", "description"):
            continue
        if k not in SCHEMA:
            raise PrctlError(f"{where}: unknown section [{k}]; known: {', '.join(SECTIONS)}")
        check_table(v, SCHEMA[k], f"{where}: [{k}]")
    if "large_roll" in data and "results" in data["large_roll"]:  # a folder relative to the study file
        base = Path(path).resolve().parent if path is not None else Path.cwd()
        data["large_roll"]["results"] = str((base / data["large_roll"]["results"]).resolve())
    try:
        _check_values(data)
    except (PrctlError, TypeError, ValueError) as exc:
        raise PrctlError(f"study file {path}: {exc}") from None
    return data


def _check_values(data: dict) -> None:
    """The values of a study, checked before any section runs (the same checks as the CLI's)."""
    from prctl.analysis.charts import ChartSpec
    from prctl.model.third_order import ShipModel

    model = ShipModel()
    if "chart" in data:
        c = data["chart"]
        keys = ("sweep", "fixed", "tuning_min", "tuning_max", "n_tuning", "A_min", "A_max", "n_amp", "extrapolate")
        ChartSpec(**{k: c[k] for k in keys if k in c}).resolved(model)
        if not int(c.get("n_steps", 96)) >= 4:
            raise PrctlError("[chart] n_steps must be >= 4")
        T = float(c.get("t_final", 1500.0))
        if not (T > 0 and T == round(T)):
            raise PrctlError(f"[chart] t_final must be a positive whole number of seconds, got {T}")
    if "seas" in data:
        from .exceedance import exceedance_points

        c = data["seas"]
        for b in c.get("bands", ["extrapolate"]):
            if b not in ("truncate", "extrapolate"):
                raise PrctlError(f"[seas] band must be truncate or extrapolate, got {b!r}")
            exceedance_points({"Hs": c.get("Hs", [8.0]), "Tp": [c.get("Tp", 13.5413)], "U": c.get("U", [5.4806])},
                              {k2: c[k] for k, k2 in (("gamma", "gamma"), ("hours", "hours"),
                                                     ("realisations", "realisations"),
                                                     ("components", "components")) if k in c} | {"band": b})
    if "nonlinear" in data:
        from prctl.analysis.bifurcation import BifurcationSpec

        c = data["nonlinear"]
        for A in c.get("A_w", [2.5]):
            BifurcationSpec(sweep=c.get("sweep", "U"), A_w=float(A), fixed=c.get("fixed"), lam_min=c.get("lam_min"),
                            lam_max=c.get("lam_max"), extrapolate=bool(c.get("extrapolate", False))).resolved(model)
    if "hull" in data:
        from prctl.model.ships import load_ship

        s = load_ship(data["hull"].get("ship", "s175"))
        if s.is_paper:
            raise PrctlError("[hull] ship must be a hull ship (e.g. s175), not the paper's tables")
    if "large_roll" in data:
        _check_large_roll(data["large_roll"])
    if "calibration" in data:
        _calibration_settings(data["calibration"])
    if "mpc" in data:
        from prctl.mpc.studies import actuator_names

        ACTUATORS = actuator_names()
        c = data["mpc"]
        for a in c.get("compare_actuators", []):
            if a not in ACTUATORS:
                raise PrctlError(f"[mpc] unknown actuator {a!r}")
        exps = c.get("compare_exps", "resonant")
        for e in ([] if exps == "resonant" else exps):
            model.condition(e)
        for item in c.get("closed_loops", []):
            model.condition(item.get("exp", 1172))
            if item.get("actuator", "tank") not in ACTUATORS:
                raise PrctlError(f"[mpc] unknown actuator {item.get('actuator')!r}")


def _check_large_roll(c: dict) -> None:
    """The [large_roll] values, as ``prctl large-roll`` checks its options: a hull ship; ``results`` (a folder of
    that command) or the run's keys, not both; positive tunings, non-negative amplitudes, the sea keys together."""
    from prctl.model.ships import load_ship

    s = load_ship(c.get("ship", "s175"))
    if s.kind != "hull":
        raise PrctlError("[large_roll] ship must be a hull ship (e.g. s175), not the paper's tables")
    if "results" in c:
        given = [k for k in LARGE_ROLL_RUN_KEYS if k in c]
        if given:
            raise PrctlError(f"[large_roll] results reads a finished run: {', '.join(given)} would be ignored")
        for n in ("large_roll.csv", "gz.csv", "large_roll.json"):
            if not (Path(c["results"]) / n).is_file():
                raise PrctlError(f"[large_roll] results {c['results']} holds no {n} (write it with prctl large-roll)")
        return
    tun, amp = c.get("tunings", [2.0, 2.1]), c.get("A_w", [1.0, 2.0])
    if not tun or not amp or any(float(t) <= 0 for t in tun) or any(float(a) < 0 for a in amp):
        raise PrctlError("[large_roll] tunings must be positive and A_w non-negative, at least one of each")
    if any(float(a) <= 0 for a in c.get("onset_A_w", [1.0])) or ("onset_A_w" in c and not c["onset_A_w"]):
        raise PrctlError("[large_roll] onset_A_w values must be positive")
    T, settle, h = float(c.get("t_final", 600.0)), float(c.get("settle_s", 200.0)), float(c.get("h", 0.5))
    if not 0 < settle < T or abs(round(T / h) * h - T) > 1e-9 * T:
        raise PrctlError(f"[large_roll] need 0 < settle_s < t_final and t_final a whole number of h = {h:g} s steps")
    sea = ("Tp", "U_sea", "realisations", "hours")
    if "Hs" in c:
        missing = [k for k in sea if k not in c]
        if missing or not c["Hs"] or any(float(v) <= 0 for v in c["Hs"]):
            raise PrctlError(f"[large_roll] Hs needs positive values and {', '.join(sea)} (missing: "
                             f"{', '.join(missing) or 'none'})")
        H = float(c["hours"]) * 3600
        if abs(round(H / h) * h - H) > 1e-9 * H:
            raise PrctlError(f"[large_roll] hours must be a whole number of h = {h:g} s steps")
    elif any(k in c for k in (*sea, "seed")):
        raise PrctlError(f"[large_roll] {', '.join(k for k in (*sea, 'seed') if k in c)} describe the seas of Hs")


def _fmt(v):
    if isinstance(v, bool | np.bool_):
        return "yes" if v else "no"
    if isinstance(v, float | np.floating):
        return f"{v:.4g}" if abs(v) < 1e5 else f"{v:.4e}"
    return "" if v is None else str(v)


def _git_revision() -> str:
    try:
        r = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=10,
                           cwd=Path(__file__).resolve().parent)
        return r.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for n in ("prctl", "casadi", "numpy", "scipy", "control", "matplotlib"):
        try:
            out[n] = version(n)
        except PackageNotFoundError:
            out[n] = "not installed"
    return out


# ----------------------------------------------------------------------------------------------- sections
def _model_section(cfg, out: Path) -> Section:
    from prctl.model.linearisation import natural_modes
    from prctl.model.third_order import ShipModel

    m = ShipModel()
    om, U = cfg.get("omega", 0.464), cfg.get("U", 5.4806)
    s = Section(key="model", title="Model summary", command=f"prctl modes --omega {om} --U {U}")
    d = m.data
    from prctl.model.third_order import damping_line, damping_of

    s.text.append("The 3-DOF heave-roll-pitch model of Holden et al. (2007), eq. (2) with (3)-(6), (20)-(21), "
                  "(31)-(35); coefficients from Tables 9-16 (data/*.csv, reconciliation in data/README.md).")
    s.text.append(f"**{damping_line(damping_of(m))}.**")
    s.tables.append(Table(["quantity", "value"], [[k, _fmt(v)] for k, v in d.particulars.items()]
                          + [[k, _fmt(v)] for k, v in d.rigid.items()], "Table 1 and Table 9 (SI)"))
    modes = natural_modes(m, om, U)
    s.tables.append(Table(["dof", "ω_n [rad/s]", "T [s]", "ζ [-]", "uncoupled ω [rad/s]"],
                          [[x.dof, _fmt(x.omega_n), _fmt(x.period), _fmt(x.zeta), _fmt(x.omega_uncoupled)]
                           for x in modes], f"calm-water natural modes at ω = {om} rad/s, U = {U} m/s"))
    s.tables.append(Table(["symbol", "value"], [[k, _fmt(v)] for k, v in d.restoring.items()],
                          "Table 12: body-motion restoring coefficients (reconciled labels)"))
    from prctl.model.coefficients import COEFFICIENT_NAMES

    src = {}
    for tab in (d.added_mass, d.damping, d.heave_wave, d.roll_wave, d.pitch_wave):
        for c in tab.columns:
            src[c] = f"Table {tab.table} ({'ω_e via Table 6 (ω, U)' if tab.key == 'omega_e' else 'ω'})"
    for c in ("F3_re", "F3_im", "F5_re", "F5_im"):
        src[c] = "Table 16 (F e^{jα}, ω_e via Table 6 (ω, U))"
    vals = m.coefficients.as_dict(om, U)
    s.tables.append(Table(["coefficient", "value at (ω, U)", "source"],
                          [[n, _fmt(vals[n]), src[n]] for n in COEFFICIENT_NAMES],
                          f"condition-dependent coefficients, interpolated at ω = {om} rad/s, U = {U} m/s "
                          "(exact at table points; policy in data/README.md)"))
    s.numbers = {"omega_0": m.roll_natural_frequency(), "modes": {x.dof: [x.omega_n, x.zeta] for x in modes}}
    return s


def _validation_section(cfg, out: Path) -> Section:
    from prctl.analysis.validation import run_validation, write_validation

    t_final, h = cfg.get("t_final", 1000.0), cfg.get("h", 1.0)
    adaptive = cfg.get("adaptive", True)
    s = Section(key="validation", title="Validation on the 22 tank experiments",
                command=f"prctl validate --t-final {t_final:g} --h {h:g}{'' if adaptive else ' --no-adaptive'} "
                        "--out DIR")
    r = run_validation(t_final=t_final, h=h, adaptive=adaptive)
    vdir = out / "validation"
    write_validation(r, vdir, figures=cfg.get("figures", True))
    cols = ["exp", "U", "omega", "A_w", "tuning", "tuning_table", "max_roll_deg", "max_roll_exp_deg", "error_pct",
            "max_heave_m", "max_pitch_deg", "resonance", "resonance_exp"]
    s.tables.append(Table(cols, [[_fmt(getattr(x, c)) for c in cols] for x in r.rows],
                          "simulated (RK4) against Table 8; angles in degrees"))
    if adaptive:
        ac = ["exp", "max_roll_deg", "max_roll_adaptive_deg", "rk4_err_roll_deg", "rk4_err_heave_m",
              "rk4_err_pitch_deg"]
        s.tables.append(Table(ac, [[_fmt(getattr(x, c)) for c in ac] for x in r.rows],
                              "RK4 against CVODES (rtol 1e-10): the discretisation error"))
    c = r.confusion
    s.text.append(f"Outcome: {c['true_positive']} true positives, {c['false_positive']} false positives, "
                  f"{c['true_negative']} true negatives, {c['false_negative']} false negatives.")
    err = [abs(x.error_pct) for x in r.rows if x.resonance_exp]
    s.summary.append(f"the model against the 22 tank tests: {c['true_positive']} TP, {c['false_positive']} FP, "
                     f"{c['true_negative']} TN, {c['false_negative']} FN; mean |error| of the maximum roll over the "
                     f"{len(err)} resonant tests {np.mean(err):.1f} %")
    fig = vdir / "figures"
    paper_fig = {1172: 2, 1173: 3, 1174: 4, 1175: 5, 1176: 6, 1177: 7, 1180: 8, 1178: 9, 1181: 10, 1179: 11,
                 1182: 12, 1183: 13, 1186: 14, 1184: 15, 1187: 16, 1185: 17, 1188: 18, 1189: 19, 1192: 20,
                 1190: 21, 1193: 22, 1191: 23}  # the paper's figure numbers
    if (fig / "figure24_max_roll_vs_tuning.png").exists():
        s.figures.append((fig / "figure24_max_roll_vs_tuning.png", "max roll against ω_e/ω_0 (Figure 24)"))
    for e, k in sorted(paper_fig.items(), key=lambda kv: kv[1]):
        if (fig / f"exp_{e}.png").exists():
            s.figures.append((fig / f"exp_{e}.png", f"exp {e}: heave, roll, pitch, RK4 and CVODES (Figure {k})"))
    s.numbers = {"rows": {str(x.exp): {"max_roll_deg": x.max_roll_deg, "resonance": x.resonance,
                                       "tuning": x.tuning} for x in r.rows}, "confusion": c}
    return s


def _calibration_settings(cfg):
    from prctl.analysis.calibration import CalibrationSettings

    keys = ("samples", "starts", "generations", "bootstrap", "seed", "margin")
    extra = {"factors": tuple(cfg["factors"])} if "factors" in cfg else {}
    if "bounds" in cfg:  # (lower, upper) per factor, the rest the defaults
        from prctl.analysis.calibration import DEFAULT_BOUNDS

        extra["bounds"] = {**DEFAULT_BOUNDS, **{k: tuple(float(x) for x in v) for k, v in cfg["bounds"].items()}}
    return CalibrationSettings(**{k: cfg[k] for k in keys if k in cfg}, **extra)


def _calibration_section(cfg, out: Path) -> Section:
    from prctl.analysis.calibration import calibrate, interval_text, number_or_dash, write_calibration

    st = _calibration_settings(cfg)
    s = Section(key="calibration", title="Calibration to the 22 tank tests, cross-validated",
                command=f"prctl calibrate --factors {','.join(st.factors)} --samples {st.samples} --starts "
                        f"{st.starts} --generations {st.generations} --bootstrap {st.bootstrap} --seed {st.seed} "
                        f"--margin {st.margin:g} --out DIR")
    r = calibrate(None, st)
    cdir = out / "calibration"
    write_calibration(r, cdir)
    s.text.append("Correction factors on the paper's coefficients fitted to Table 8 (the measured maxima of the 13 "
                  "resonant tests and the outcome of all 22), each test simulated as in the validation. The objective "
                  "was fixed before any held-out error was computed: " + _OBJ + " Leave-one-out: each test predicted "
                  "by a fit that never saw it; series: all tests of one wave amplitude held out together.")
    hdr = ["model", "mean |error|, 13 resonant [%]", "TP", "FP", "TN", "FN"]
    rows = []
    for key, label in (("paper_model", "paper's model"), ("in_sample", "calibrated, in sample"),
                       ("loo", "calibrated, leave-one-out")):
        if key in r.scores:
            m = r.scores[key]
            rows.append([label, f"{m['mean_abs_error_pct']:.1f}", m["true_positives"], m["false_positives"],
                         m["true_negatives"], m["false_negatives"]])
    for name, h in r.holdout.items():
        rows.append([f"series {name} held out ({len(h['tests'])} tests)", f"{h['mean_abs_error_pct']:.1f}",
                     h["true_positives"], h["false_positives"], h["true_negatives"], h["false_negatives"]])
    s.tables.append(Table(hdr, rows, "prediction of the tank tests: the paper's model against the calibrated one"))
    fh = ["factor", "bounds", "fit (all 22)", "bootstrap median", "5 %", "95 %"]
    s.tables.append(Table(fh, [[k, f"{st.bounds[k][0]:g}-{st.bounds[k][1]:g}", f"{r.fit.factors[k]:.3f}",
                                *(number_or_dash(r.spread.get(k, {}).get(q)) for q in ("median", "p05", "p95"))]
                               for k in st.factors], f"fitted factors; {len(r.bootstrap)} bootstrap replicates"))
    if r.correlation:
        s.tables.append(Table(["", *st.factors], [[a, *(f"{r.correlation[a][b]:.2f}" for b in st.factors)]
                                                  for a in st.factors],
                              "correlation of the log factors over the bootstrap (|r| near 1: not separately "
                              "identifiable from these tests)"))
    lh = ["exp", "A_w [m]", "ω_e/ω_0", "tank [°]", "paper [°]", "LOO [°]", "LOO error [%]", "90 % interval [°]",
          "tank / paper / LOO"]
    yn = {True: "R", False: "-", None: "?"}
    s.tables.append(Table(lh, [[x["exp"], f"{x['A_w_m']:.1f}", f"{x['tuning']:.3f}", f"{x['max_roll_exp_deg']:.1f}",
                                f"{x['paper_max_roll_deg']:.1f}", f"{x['loo_max_roll_deg']:.1f}",
                                f"{x['loo_error_pct']:.0f}", interval_text(x),
                                f"{yn[x['resonance_exp']]} / {yn[x['paper_resonance']]} / {yn[x['loo_resonance']]}"]
                               for x in sorted(r.rows, key=lambda x: (x["A_w_m"], x["tuning"]))],
                          "per test (R = resonant: max |φ| over the last 200 s ≥ 5°)"))
    if (cdir / "figure24_calibrated.png").exists():
        s.figures.append((cdir / "figure24_calibrated.png", "Figure 24 redrawn: tank, paper's model, calibrated "
                          "(leave-one-out) with 90 % intervals"))
    s.numbers = {"scores": r.scores, "factors": r.fit.factors, "spread": r.spread}
    for key, label in (("paper_model", "paper's model"), ("loo", "calibrated, out of sample (LOO)")):
        if key in r.scores:
            m = r.scores[key]
            s.summary.append(f"{label}: mean |error| {m['mean_abs_error_pct']:.1f} % on the 13 resonant tests, "
                             f"{m['false_positives']} FP, {m['false_negatives']} FN")
    return s


_OBJ = ("J = Σ over resonant tests of ln²(simulated max / measured max) + Σ over all tests of a squared hinge on "
        "ln(max over the last 200 s / 5°) with margin ln 1.3.")


def _chart_section(cfg, out: Path) -> Section:
    from prctl.analysis.charts import ChartSpec
    from prctl.analysis.stability import write_chart

    keys = ("sweep", "fixed", "tuning_min", "tuning_max", "n_tuning", "A_min", "A_max", "n_amp", "extrapolate")
    spec = ChartSpec(**{k: cfg[k] for k in keys if k in cfg})
    amp = cfg.get("amplitude", True)
    t_final, n_steps = cfg.get("t_final", 1500.0), cfg.get("n_steps", 96)
    opts = " ".join(f"--{k.replace('_', '-')} {cfg[k]}" for k in keys[:-1] if k in cfg)
    s = Section(key="chart", title="Floquet stability chart and nonlinear amplitude map",
                command=f"prctl chart {opts}{' --extrapolate' if cfg.get('extrapolate') else ''}"
                        f"{'' if amp else ' --no-amplitude'} --t-final {t_final:g} --n-steps {n_steps} --out DIR")
    summ = write_chart(spec, out / "chart", amplitude=amp, t_final=t_final, n_steps=n_steps, resume=False)
    s.text.append(f"{summ['n_unstable']} of {summ['n_points']} grid points unstable; lowest onset amplitude "
                  f"{_fmt(summ['min_onset_A_w'])} m; shooting not converged at {summ['not_converged']} points."
                  + (" Coefficients EXTRAPOLATED (clamped) outside the tables." if summ["extrapolated"] else ""))
    import csv

    rows = list(csv.DictReader((out / "chart" / "floquet_cases.csv").open()))
    cols = ["exp", "tuning", "A_w_m", "max_abs_multiplier", "floquet_exponent_1_s", "kind", "unstable",
            "simulated_resonance", "experimental_resonance"]
    s.tables.append(Table(cols, [[_fmt(float(r[c])) if c in ("tuning", "max_abs_multiplier", "floquet_exponent_1_s")
                                  else r[c] for c in cols] for r in rows], "Floquet verdicts of the 22 experiments"))
    s.figures.append((out / "chart" / "chart.png", "max |μ| with the |μ| = 1 boundary"))
    if amp:
        s.figures.append((out / "chart" / "amplitude.png", "steady roll amplitude of the nonlinear model"))
    s.numbers = {"summary": summ, "cases": {r["exp"]: float(r["max_abs_multiplier"]) for r in rows}}
    return s


def _seas_section(cfg, out: Path) -> Section:
    from .exceedance import exceedance_points, run_exceedance

    Hs, Tp, U = cfg.get("Hs", [6.0, 8.0, 10.0]), float(cfg.get("Tp", 13.5413)), cfg.get("U", [5.4806])
    fixed = {"gamma": cfg.get("gamma", 3.3), "hours": cfg.get("hours", 1.0),
             "realisations": cfg.get("realisations", 200), "components": cfg.get("components", 30)}
    bands = cfg.get("bands", ["extrapolate"])
    s = Section(key="seas", title="Irregular seas: roll exceedance in JONSWAP head seas",
                command=f"prctl exceedance --Hs {','.join(f'{v:g}' for v in Hs)} --Tp {Tp:g} "
                        f"--U {','.join(f'{v:g}' for v in U)} --hours {fixed['hours']:g} --realisations "
                        f"{fixed['realisations']} --components {fixed['components']} --band "
                        f"{'|'.join(bands)} --out DIR")
    numbers = {}
    for b in bands:
        pts = exceedance_points({"Hs": Hs, "Tp": [Tp], "U": U}, {**fixed, "band": b})
        d = out / "seas" / b
        rows = [r for r in run_exceedance(pts, d, resume=False) if r.get("status") == "ok"]
        bf = float(rows[0]["band_energy_fraction"])
        s.text.append(f"Band policy {b}: {100 * bf:.1f} % of each spectrum's energy lies inside the coefficients' "
                      f"band omega in [0.4425, 0.4893] rad/s" + (" (the rest is dropped)." if b == "truncate" else
                      " (the rest is kept with coefficients clamped to the band's edges: extrapolated)."))
        cols = ["Hs_m", "U_m_s", "p_exceed_5deg", "p_exceed_10deg", "p_exceed_20deg", "p_exceed_30deg",
                "upcrossings_per_hour_10deg", "max_roll_median_deg"]
        s.tables.append(Table(cols + ["P(>10 deg) 95 % interval"],
                              [[_fmt(float(r[c])) for c in cols] + [f"{float(r['p_low_10deg']):.3f}-"
                                                                    f"{float(r['p_high_10deg']):.3f}"]
                               for r in rows],
                              f"JONSWAP gamma {fixed['gamma']:g}, Tp {Tp:g} s, {fixed['realisations']} realisations "
                              f"x {fixed['hours']:g} h, {fixed['components']} components, band policy {b}"))
        s.figures.append((d / "exceedance.png", f"P(max |roll| > level within {fixed['hours']:g} h), band policy {b}"))
        numbers[b] = {f"{float(r['Hs_m']):g}/{float(r['U_m_s']):g}": float(r["p_exceed_10deg"]) for r in rows}
    s.numbers = numbers
    return s


def _detection_section(cfg, out: Path) -> Section:
    from prctl.analysis.monitor_eval import evaluate_monitor

    s = Section(key="detection", title="Early warning of parametric roll (monitor evaluation)",
                command="prctl detect-eval --out DIR")
    d = out / "detection"
    d.mkdir(parents=True, exist_ok=True)
    r = evaluate_monitor(d, train_seed=int(cfg.get("train_seed", 1)), test_seed=int(cfg.get("test_seed", 2)))
    t = r["summary"]["table"]
    cols = ["records", "resonant", "detected_before_5deg", "median_lead_5deg_s", "min_lead_5deg_s",
            "non_resonant", "non_resonant_silent", "false_alarms_per_hour", "marginal", "marginal_alarmed"]
    s.tables.append(Table(cols, [[_fmt(row[c]) if isinstance(row[c], float) else row[c] for c in cols] for row in t],
                          "combined detector (GLRT + 2:1 condition + sustained roll), noisy records (IMU noise)"))
    c = r["calibration"]
    s.text.append(f"Weibull null of the indicator: shape {c['weibull_shape']:.3f}, scale {c['weibull_scale']:.3f} "
                  f"(fit to {c['n_indicator_values']} null windows); GLRT threshold {c['glrt_threshold']:.3f} for "
                  f"P_F = {c['p_false_alarm']:g} per test with M = {c['glrt_samples']}.")
    s.figures += [(d / "lead_times.png", "alarm vs the time roll reaches 5 and 10 deg"),
                  (d / "roc.png", "ROC over the GLRT threshold"),
                  (d / "example_experiment.png", "the monitor on a resonant experiment record")]
    s.numbers = {"summary": t, "calibration": c}
    return s


def _nonlinear_section(cfg, out: Path) -> Section:
    from prctl.analysis.bifurcation import BifurcationSpec, edge_table, write_bifurcation
    from prctl.model.third_order import ShipModel

    model = ShipModel()
    A = [float(a) for a in cfg.get("A_w", [1.5, 2.5, 3.5])]
    sweep = cfg.get("sweep", "U")
    specs = [BifurcationSpec(sweep=sweep, A_w=a, fixed=cfg.get("fixed"), lam_min=cfg.get("lam_min"),
                             lam_max=cfg.get("lam_max"), extrapolate=bool(cfg.get("extrapolate", False)))
             for a in A]
    opts = "".join(f" --{k.replace('_', '-')} {cfg[k]}" for k in ("fixed", "lam_min", "lam_max") if k in cfg)
    s = Section(key="nonlinear", title="Nonlinear dynamics: roll branches, bistability, edge experiments",
                command=f"prctl bifurcation --sweep {sweep} --A-w {','.join(f'{a:g}' for a in A)}{opts}"
                        f"{' --extrapolate' if cfg.get('extrapolate') else ''} --out DIR; prctl stability --out DIR")
    d = out / "nonlinear"
    d.mkdir(parents=True, exist_ok=True)
    summ = write_bifurcation(model, specs, d)
    rows = []
    for f in summ["families"]:
        rows.append([_fmt(f["A_w_m"]), ", ".join(f"{v:.4f}" for v in f["flips_tuning"]) or "-",
                     ", ".join(f"{v:.4f}" for v in f["folds_tuning"]) or "-",
                     ", ".join(f"{a:.4f}-{b:.4f}" for a, b in f["bistable_tuning"]) or "-",
                     "yes" if f["extrapolated"] else "no"])
    s.tables.append(Table(["A_w [m]", "flips (tuning)", "folds (tuning)", "bistable bands (tuning)", "extrapolated"],
                          rows, "flip = |mu| = 1 of the upright ship; bistable = a stable roll orbit beside the stable "
                                "upright ship"))
    s.figures.append((d / "bifurcation.png", "roll amplitude of the period-2T orbits (solid stable, dashed "
                                            "unstable), the Floquet tongue shaded, the experiments"))
    edge = edge_table(model)
    cols = ["exp", "tuning", "A_w_m", "phi0_deg", "growth_rate_1_s", "t_to_5deg_s", "model_max_roll_deg",
            "tank_max_roll_deg", "model_agrees_with_tank"]
    s.tables.append(Table(cols, [[_fmt(r[c]) if isinstance(r[c], float) else r[c] for c in cols] for r in edge
                                 if not r["model_agrees_with_tank"] or r["t_to_5deg_s"] is None or
                                 r["t_to_5deg_s"] > 600],
                          "edge experiments: Floquet growth time from Table 7's roll to 5 deg vs the 1000 s runs"))
    if cfg.get("tank_chart", True):
        from prctl.analysis.charts import ChartSpec
        from prctl.analysis.tank_chart import write_tank_chart

        ts = write_tank_chart(model, ChartSpec(sweep="omega", tuning_min=1.5, tuning_max=2.6, n_tuning=45, A_max=4.5,
                                               n_amp=16, extrapolate=True), d)
        m = ts["modes_rad_s"]
        s.text.append(f"Passive U-tank (pump off): roll-tank modes {m['omega_minus']:.4f} and {m['omega_plus']:.4f} "
                      f"rad/s about omega_0 = {m['omega_0']:.4f} rad/s; {ts['n_unstable_tank']} of {ts['n_points']} "
                      f"chart points unstable with the tank, {ts['n_unstable_bare']} without "
                      f"({ts['extrapolated_points']} points outside the tables, clamped). Command: prctl chart --tank "
                      f"passive --sweep omega --tuning-min 1.5 --tuning-max 2.6 --A-max 4.5 --extrapolate --out DIR")
        s.figures.append((d / "chart_tank.png", "Floquet chart with the passive U-tank"))
    s.numbers = {"bifurcation": summ, "edge": edge}
    return s


def _mpc_section(cfg, out: Path) -> Section:
    from prctl.model.third_order import ShipModel
    from prctl.mpc.studies import CompareSpec, compare_controllers, run_scenario, scenario

    model = ShipModel()

    mode, t_final, t_engage = cfg.get("mode", "prevention"), cfg.get("t_final", 600.0), cfg.get("t_engage", 300.0)
    compiled = cfg.get("compiled", True)
    acts = cfg.get("compare_actuators", ["tank", "speed"])
    exps = cfg.get("compare_exps", "resonant")
    exp_opt = "" if exps == "resonant" else f" --exps {','.join(map(str, exps))}"
    s = Section(key="mpc", title="NMPC closed loops against the baselines",
                command=f"prctl mpc-compare --actuators {','.join(acts)} --mode {mode} --t-final {t_final:g} "
                        f"--t-engage {t_engage:g}{exp_opt}" + ("" if compiled else " --no-compile") + " --out DIR")
    spec = CompareSpec(actuators=tuple(acts), exps=None if exps == "resonant" else tuple(exps), mode=mode,
                       t_final=t_final, t_engage=t_engage)
    rows = compare_controllers(spec, out / "mpc" / "compare", compiled=compiled, model=model)
    cols = ["exp", "actuator", "controller", "max_roll_deg", "rms_roll_deg", "final_roll_amplitude_deg",
            "speed_loss_m_s", "failures", "extrapolated"]
    s.tables.append(Table(cols, [[_fmt(r.get(c)) for c in cols] for r in rows],
                          f"{mode} mode; output feedback (IMU-grade sensors + EKF), the paper's model as plant"))
    t = [r for r in rows if r.get("solve_median_ms") is not None]
    if t:
        s.tables.append(Table(["exp", "actuator", "median [ms]", "p95 [ms]"],
                              [[r["exp"], r["actuator"], _fmt(r["solve_median_ms"]), _fmt(r["solve_p95_ms"])]
                               for r in t], "NMPC solve times (machine-dependent)"))
    for item in cfg.get("closed_loops", []):
        e, a, md = item.get("exp", 1172), item.get("actuator", "tank"), item.get("mode", "prevention")
        d = out / "mpc" / f"{e}_{a}_{md}"
        sc = scenario(model, e, mode=md, t_final=item.get("t_final", 800.0), t_engage=item.get("t_engage", 400.0))
        sm = run_scenario(sc, a, model=model, out=d, compiled=compiled)
        s.figures.append((d / "closed_loop.png", f"exp {e}, {a}, {md}: max roll {sm['max_roll_deg']:.2f}° "
                                                 f"(uncontrolled {sm['uncontrolled_max_roll_deg']:.2f}°)"))
    s.numbers = {"compare": [{k: r.get(k) for k in cols} for r in rows]}
    return s


def _hull_section(cfg, out: Path) -> Section:
    """A hull ship: particulars and hydrostatics, GZ, GM in waves, coefficient curves against frequency, the Floquet
    chart and exceedance in a JONSWAP sea."""
    from matplotlib.figure import Figure

    from prctl.analysis.charts import ChartSpec
    from prctl.analysis.exceedance import ExceedanceSpec, exceedance
    from prctl.analysis.stability import write_chart
    from prctl.hull.ship import HullShip, load_model

    from .ship import write_ship

    name = cfg.get("ship", "s175")
    hs = HullShip(name)
    d = out / "hull" / name
    d.mkdir(parents=True, exist_ok=True)
    s = Section(key="hull", title=f"A ship from its hull: {name}",
                command=f"prctl ship info|gz|gm-waves|coefficients --ship {name} --out DIR; prctl chart --ship {name} "
                        f"...; prctl exceedance --ship {name} ...")
    info = hs.info()
    for a in ("gz", "gm-waves"):
        write_ship(hs, a, d)
    keys = ("L_pp_m", "B_m", "D_m", "mass_kg", "KG_m", "draught_m", "trim_deg", "volume_m3", "waterplane_area_m2",
            "x_f_m", "KB_m", "GM_t_m", "GM_L_m", "C33_N_m", "C44_N_m_rad", "C55_N_m_rad", "C35_N")
    s.tables.append(Table(["quantity", "value"], [[k, _fmt(float(info[k]))] for k in keys]
                          + [[f"natural period {k} [s]", _fmt(v)] for k, v in info["natural_periods_s"].items()],
                          "particulars and hydrostatics at the calm-water equilibrium "
                          f"({info['natural_periods_source']})"))
    gmw = json.loads((d / "summary.json").read_text())
    s.text.append(f"GM in the IMO level-1 wave: {gmw['GM_mean_m']:.3f} ± {gmw['dGM_m']:.3f} m, ΔGM/GM = "
                  f"{gmw['dGM_over_GM']:.3f} (balanced in sinkage and trim; a physical quantity, not a verdict).")
    s.text += [f"Note: {n}" for n in info["notes"]]
    s.figures += [(d / "gz.png", "GZ at constant displacement, free sinkage and trim"),
                  (d / "gm_waves.png", "GM_t as the crest moves along the hull")]
    model = load_model(name)
    from prctl.model.third_order import damping_line, damping_of

    damping = damping_of(model)
    s.text.insert(0, f"**Every result of this section: {damping_line(damping)}.**")
    om = np.linspace(model.coefficients.range.omega_min, model.coefficients.range.omega_max, 120)
    C, _ = model.coefficients.evaluate_many(om, np.zeros_like(om), extrapolate=True)
    from prctl.model.coefficients import COEFFICIENT_NAMES as CN

    def col(n):
        return C[CN.index(n)]

    fig = Figure(figsize=(10, 7))

    axs = fig.subplots(2, 2)
    axs[0, 0].plot(om, np.hypot(col("K_wph_c"), col("K_wph_s")) / model.restoring["K_ph"])
    axs[0, 0].set_ylabel("|K_ζφ| / K_φ [1/m]")
    def norm(ax, vals, labels, ylabel):
        for v, lab in zip(vals, labels, strict=True):
            ax.plot(om, v / np.abs(v).max(), label=f"{lab} (max {np.abs(v).max():.3g})")
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=8)

    norm(axs[0, 1], [np.hypot(col("F3_re"), col("F3_im")), np.hypot(col("F5_re"), col("F5_im"))],
         ["|F3| [N/m]", "|F5| [N m/m]"], "excitation / its maximum")
    norm(axs[1, 0], [col("A33"), col("A44"), col("A55")], ["A33 [kg]", "A44 [kg m²]", "A55 [kg m²]"],
         "added mass / its maximum")
    norm(axs[1, 1], [col("B33"), col("B44"), col("B55")], ["B33 [kg/s]", "B44 [kg m²/s]", "B55 [kg m²/s]"],
         "damping (B44: radiation + Ikeda linear) / its maximum")
    for a in axs.flat:
        a.set_xlabel("frequency ω (U = 0: ω_e = ω) [rad/s]")
        a.grid(True, alpha=0.3)
    fig.suptitle(f"{name}: hull-wave, excitation, added mass and damping against frequency")
    save_figure(fig, d / "coefficients.png", dpi=100, bbox_inches="tight")  # png: embedded in the page
    s.figures.append((d / "coefficients.png", "coefficients against frequency at zero speed"))
    spec = ChartSpec(sweep="omega", fixed=float(cfg.get("chart_U", 3.0)), tuning_min=float(cfg.get("tuning_min", 1.6)),
                     tuning_max=float(cfg.get("tuning_max", 2.4)), n_tuning=int(cfg.get("n_tuning", 17)), A_min=0.0,
                     A_max=float(cfg.get("A_max", 3.0)), n_amp=int(cfg.get("n_amp", 7)))
    summ = write_chart(spec, d / "chart", model=model, amplitude=False, resume=False)
    s.text.append(f"Floquet chart at U = {spec.fixed:g} m/s: {summ['n_unstable']} of {summ['n_points']} points "
                  f"unstable, lowest onset A_w = {_fmt(summ['min_onset_A_w'])} m"
                  + (" (EXTRAPOLATED)" if summ["extrapolated"] else " (no clamping)") + ".")
    s.figures.append((d / "chart" / "chart.png", "max |μ| over tuning and wave amplitude"))
    ex = ExceedanceSpec(Hs=float(cfg.get("Hs", 6.0)), Tp=float(cfg.get("Tp", 10.6)), U=float(cfg.get("U", 3.0)),
                        hours=float(cfg.get("hours", 0.5)), realisations=int(cfg.get("realisations", 20)),
                        n_components=int(cfg.get("components", 30)), band="truncate")
    r = exceedance(model, ex).row()
    s.text.append(f"JONSWAP Hs {ex.Hs:g} m, Tp {ex.Tp:g} s, U {ex.U:g} m/s, {ex.realisations} x {ex.hours:g} h: "
                  f"{100 * float(r['band_energy_fraction']):.1f} % of the energy inside the coefficients' grid; "
                  f"P(>10°) = {float(r['p_exceed_10deg']):.3f} [{float(r['p_low_10deg']):.3f}, "
                  f"{float(r['p_high_10deg']):.3f}], median max roll {float(r['max_roll_median_deg']):.2f}°.")
    s.numbers = {"info": {k: info[k] for k in keys}, "gm_waves": gmw, "chart": summ, "exceedance": r,
                 "damping": damping}
    return s


def _large_roll_section(cfg, out: Path) -> Section:
    """A hull ship at large roll: the steady roll of the 3rd-order model beside the hull model's across the tongue,
    the exact GZ beside the cubic, and (when configured) the Floquet onset and the JONSWAP exceedance of both;
    run here (:func:`prctl.analysis.large_roll.large_roll_comparison`) or read from a ``prctl large-roll`` folder
    (``results``)."""
    from prctl.analysis import large_roll as lr

    name = cfg.get("ship", "s175")
    d = out / "large_roll" / name
    d.mkdir(parents=True, exist_ok=True)
    onset = exc = None
    if "results" in cfg:
        src = Path(cfg["results"])
        res = lr.read_large_roll(src)
        onset = lr.read_rows(src / "onset.csv") if (src / "onset.csv").is_file() else None
        exc = lr.read_rows(src / "exceedance.csv") if (src / "exceedance.csv").is_file() else None
        exc_settings = json.loads((src / "exceedance.json").read_text()) if (src / "exceedance.json").is_file() else {}
        fig = src / "large_roll.png"
    else:
        from prctl.hull.ship import load_model

        hull, third = load_model(name, family="hull"), load_model(name)
        from prctl.model.ships import load_ship

        L = float(cfg.get("wavelength_m", load_ship(name).particulars["L_pp_m"]))
        tun = [float(t) for t in cfg.get("tunings", [2.0, 2.1])]
        amp = [float(a) for a in cfg.get("A_w", [1.0, 2.0])]
        T, settle, h = float(cfg.get("t_final", 600.0)), float(cfg.get("settle_s", 200.0)), float(cfg.get("h", 0.5))
        phi0 = float(cfg.get("phi0_deg", 2.0))
        res = lr.large_roll_comparison(third, hull, tunings=tun, amplitudes=amp, wavelength_m=L, t_final=T,
                                       settle_s=settle, h=h, phi0_deg=phi0)
        lr.write_large_roll(res, d)
        fig = d / "large_roll.png"
        if "onset_A_w" in cfg:
            oa = [float(a) for a in cfg["onset_A_w"]]
            onset = lr.onset_comparison(third, hull, tunings=tun, amplitudes=oa, wavelength_m=L)
        if "Hs" in cfg:
            Hs = [float(v) for v in cfg["Hs"]]
            kw = {"Tp": float(cfg["Tp"]), "U": float(cfg["U_sea"]), "realisations": int(cfg["realisations"]),
                  "duration": float(cfg["hours"]) * 3600.0, "seed": int(cfg.get("seed", 1)), "h": h}
            exc = lr.exceedance_comparison(third, hull, Hs=Hs, **kw)
            exc_settings = {"realisations": kw["realisations"], "hours": float(cfg["hours"]), "seed": kw["seed"],
                            "components": 40, "gamma": 3.3}
    st = res.settings
    command = (f"prctl large-roll --ship {name} --tunings {','.join(f'{t:g}' for t in res.tuning)} --A-w "
               f"{','.join(f'{a:g}' for a in res.A_w_m)} --wavelength-m {res.wavelength_m:g} --t-final "
               f"{st['t_final_s']:g} --settle-s {st['settle_s']:g} --h {st['h_s']:g} --phi0-deg {st['phi0_deg']:g}")
    if onset is not None:
        command += f" --onset-A-w {','.join(f'{a:g}' for a in sorted({float(r['A_w_m']) for r in onset}))}"
    if exc is not None:
        r0 = exc[0]
        command += (f" --Hs {','.join(f'{v:g}' for v in sorted({float(r['Hs_m']) for r in exc}))} --Tp "
                    f"{float(r0['Tp_s']):g} --U-sea {float(r0['U_m_s']):g} --realisations {int(r0['realisations'])} "
                    f"--hours {exc_settings.get('hours', '?')} --seed {exc_settings.get('seed', '?')}")
    command += f" --out {cfg['results']}" if "results" in cfg else " --out DIR"
    s = Section(key="large_roll", title=f"The ship at large roll: the 3rd-order model beside the hull model ({name})",
                command=command)
    if "results" in cfg:
        s.text.append(f"Read from {cfg['results']} (written by the command above; nothing re-run).")
    s.text.append(f"Head waves λ = {res.wavelength_m:.1f} m (ω = {res.omega_rad_s:.4f} rad/s) at the speeds that put "
                  f"ω_e/ω_0 of the hull model on the tuning grid (ω_0 = {res.omega_0['hull']:.4f} rad/s; the 3rd-order "
                  f"model's {res.omega_0['3rd-order']:.4f} rad/s); both models from φ0 = {st['phi0_deg']:g}°, "
                  f"RK4 h = {st['h_s']:g} s, {st['t_final_s']:g} s; the steady roll is the largest |φ| "
                  f"over the last {st['settle_s']:g} s (not every run near the tongue's edges has settled).")
    hdr = ["ω_e/ω_0 (hull)", "U [m/s]"] + [f"A_w {a:g} m: 3rd-order / hull [deg]" for a in res.A_w_m]
    rows = [[f"{t:.3f}", f"{res.U_m_s[i]:.2f}"] + [f"{res.roll_deg['3rd-order'][i, j]:.1f} / "
                                                   f"{res.roll_deg['hull'][i, j]:.1f}" for j in range(res.A_w_m.size)]
            for i, t in enumerate(res.tuning)]
    s.tables.append(Table(hdr, rows, "steady roll amplitude across the tongue, the 3rd-order model / the hull model"))
    keep = [i for i, hd in enumerate(res.heel_deg) if hd > 0 and abs(hd / 10 - round(hd / 10)) < 1e-9]
    s.tables.append(Table(["heel [deg]", "exact GZ (hull model) [m]", "3rd-order cubic [m]", "cubic / exact"],
                          [[f"{res.heel_deg[i]:g}", f"{res.gz_exact_m[i]:.3f}", f"{res.gz_cubic_m[i]:.3f}",
                            f"{res.gz_cubic_m[i] / res.gz_exact_m[i]:.2f}" if res.gz_exact_m[i] > 0 else "-"]
                           for i in keep],
                          "the hull's calm-water GZ (free sinkage and trim) beside the 3rd-order model's (K_φ φ + "
                          "K_φφφ φ³/6)/(m g)"))
    i30 = [i for i in keep if abs(res.heel_deg[i] - 30) < 1e-9]
    top = int(np.argmax(res.A_w_m))
    both = {f: float(np.nanmax(res.roll_deg[f][:, top])) for f in ("3rd-order", "hull")}
    line = (f"{name}: largest steady roll at A_w {res.A_w_m[top]:g} m on the tuning grid: 3rd-order "
            f"{both['3rd-order']:.1f}°, hull model {both['hull']:.1f}°")
    if i30:
        line += f"; the cubic restoring is {res.gz_cubic_m[i30[0]] / res.gz_exact_m[i30[0]]:.2f} × the exact GZ at 30°"
    s.summary.append(line)
    if onset is not None:
        first = {}
        for r in onset:
            first.setdefault((r["model"], float(r["tuning_hull"])), r["onset_A_w_m"])
        tt = sorted({float(r["tuning_hull"]) for r in onset})
        top_a = max(float(r["A_w_m"]) for r in onset)

        def cell(v):
            return f"stable to {top_a:g} m" if not np.isfinite(float(v)) else f"{float(v):.2f} m"

        s.tables.append(Table(["ω_e/ω_0 (hull)", "onset A_w, 3rd-order", "onset A_w, hull model"],
                              [[f"{t:.3f}", cell(first["3rd-order", t]), cell(first["hull", t])] for t in tt],
                              "Floquet onset of the upright ship (the 3rd-order model's radiation at ω_e, the hull "
                              "model's roll radiating at the frequency it moves at, Cummins), interpolated where the "
                              "largest exponent crosses zero on the amplitude grid"))
    if exc is not None:
        by = {}
        for r in exc:
            by.setdefault((float(r["Hs_m"]), float(r["level_deg"])), {})[r["model"]] = r

        def p(r):
            return f"{float(r['p_exceed']):.2f} ({float(r['p_low']):.2f}-{float(r['p_high']):.2f})"

        rows = [[f"{hs:g}", f"> {lv:g}°", p(v["3rd-order"]), p(v["hull"]),
                 f"{float(v['3rd-order']['median_max_roll_deg']):.1f} / {float(v['hull']['median_max_roll_deg']):.1f}"]
                for (hs, lv), v in sorted(by.items())]
        r0 = exc[0]
        s.tables.append(Table(["Hs [m]", "level", "3rd-order P (95 %)", "hull model P (95 %)",
                               "median max roll 3rd-order / hull [deg]"], rows,
                              f"JONSWAP head seas Tp {float(r0['Tp_s']):g} s, U {float(r0['U_m_s']):g} m/s, the same "
                              f"{int(r0['realisations'])} realisations for both models (seeds from "
                              f"{exc_settings.get('seed', '?')}, {exc_settings.get('hours', '?')} h each), "
                              "Clopper-Pearson 95 % intervals"))
    s.text += [f"Note (hull model): {n}" for n in res.notes.get("hull", [])]
    s.text += [f"Note (3rd-order model): {n}" for n in res.notes.get("3rd-order", [])]
    if Path(fig).exists():
        s.figures.append((fig, "steady roll across the tongue (left) and the exact GZ beside the cubic (right)"))
    s.numbers = {"ship": res.ship, "omega_rad_s": res.omega_rad_s, "wavelength_m": res.wavelength_m,
                 "omega_0": res.omega_0, "tuning": res.tuning.tolist(), "A_w_m": res.A_w_m.tolist(),
                 "U_m_s": res.U_m_s.tolist(), "roll_deg": {k: v.tolist() for k, v in res.roll_deg.items()},
                 "heel_deg": res.heel_deg.tolist(), "gz_exact_m": res.gz_exact_m.tolist(),
                 "gz_cubic_m": res.gz_cubic_m.tolist(), "settings": res.settings, "onset": onset, "exceedance": exc}
    return s


_BUILDERS = {"calibration": _calibration_section, "hull": _hull_section, "large_roll": _large_roll_section,
             "seas": _seas_section,
             "detection": _detection_section, "nonlinear": _nonlinear_section, "model": _model_section,
             "validation": _validation_section, "chart": _chart_section, "mpc": _mpc_section}


# ----------------------------------------------------------------------------------------------- rendering
def _md_table(t: Table) -> str:
    lines = [f"*{t.caption}*", ""] if t.caption else []
    lines.append("| " + " | ".join(t.headers) + " |")
    lines.append("|" + "---|" * len(t.headers))
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in t.rows]
    return "\n".join(lines)


def _html_table(t: Table) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in t.headers)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in t.rows)
    cap = f"<caption>{html.escape(t.caption)}</caption>" if t.caption else ""
    return f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


_CSS = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}"
        "table{border-collapse:collapse;margin:1em 0;font-size:0.85em}td,th{border:1px solid #bbb;padding:2px 6px}"
        "caption{font-style:italic;text-align:left}code{background:#f3f3f3;padding:1px 4px}.err{color:#b00}"
        "img{max-width:100%}th{background:#eef2f6}tr:nth-child(even) td{background:#fafafa}"
        "td{text-align:right}td:first-child{text-align:left}"
        ".summary{background:#f6f8fa;border:1px solid #d0d7de;padding:0.5em 1.2em;margin:1em 0}"
        "nav ol{columns:2}h2{border-bottom:1px solid #ddd;padding-bottom:0.2em}")


def compress_png(data: bytes, colors: int = 64) -> bytes:
    """A line-plot PNG quantised to a ``colors``-entry palette (median cut) and re-encoded optimised: ~4x
    smaller for matplotlib figures (few distinct colours), visually the same; keeps the default report's
    self-contained HTML below 4 MB."""
    import io

    from PIL import Image

    with Image.open(io.BytesIO(data)) as im:
        q = im.convert("RGB").quantize(colors=colors, method=Image.Quantize.MEDIANCUT)
        buf = io.BytesIO()
        q.save(buf, format="PNG", optimize=True)
    out = buf.getvalue()
    return out if len(out) < len(data) else data


def _md_anchor(title: str) -> str:
    """GitHub's anchor of a Markdown heading."""
    keep = "".join(ch for ch in title.lower() if ch.isalnum() or ch in " -_")
    return keep.strip().replace(" ", "-")


def build_report(study: str | Path | None, out: str | Path, *, progress=None) -> dict:
    """Build ``out/report.html`` (self-contained), ``out/report.md`` (+ ``out/figures/``), ``out/report.json``."""
    cfg = load_study(study)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    figdir = out / "figures"
    figdir.mkdir(exist_ok=True)
    for old in figdir.glob("*.png"):  # figures of an earlier build of this report
        old.unlink()
    sections = []
    todo = [k for k in SECTIONS if k in cfg]
    for i, key in enumerate(todo):
        if progress:
            progress(i, len(todo))
        try:
            sec = _BUILDERS[key](cfg[key], out / "work")
        except Exception as exc:  # noqa: BLE001 - a failed section is reported in place
            sec = Section(key=key, title=key, error=f"{type(exc).__name__}: {exc}\n" + traceback.format_exc(limit=3))
        sections.append(sec)
    if progress:
        progress(len(todo), len(todo))
    meta = {"title": cfg.get("title", "prctl report"), "study": str(study) if study else "(default: paper.toml)",
            "git_revision": _git_revision(), "versions": _versions()}
    md = [f"# {meta['title']}", "", f"Study file `{meta['study']}`, git revision `{meta['git_revision']}`, "
          + ", ".join(f"{k} {v}" for k, v in meta["versions"].items()) + ".", ""]
    hb = [f"<h1>{html.escape(meta['title'])}</h1><p>Study file <code>{html.escape(meta['study'])}</code>, "
          f"git revision <code>{meta['git_revision']}</code>, "
          + html.escape(", ".join(f"{k} {v}" for k, v in meta["versions"].items())) + "</p>"]
    # the summary (the verdicts and the key figure) and a table of contents come first
    md += ["## Summary", ""]
    hb.append("<section class='summary'><h2 id='summary'>Summary</h2><ul>")
    for sec in sections:
        lines = [f"{sec.title}: this section FAILED ({sec.error.strip().splitlines()[0][:160]})"] if sec.error else (
            sec.summary)
        for line in lines:
            md.append(f"- {line}")
            hb.append(f"<li><a href='#sec-{sec.key}'>{html.escape(sec.title)}</a>: {html.escape(line)}</li>"
                      if not sec.error else f"<li class='err'>{html.escape(line)}</li>")
    hb.append("</ul>")
    key_fig = next(((sec, p, cap) for sec in sections if not sec.error for p, cap in sec.figures[:1]
                    if Path(p).exists()), None)
    if key_fig is not None:
        _, p, cap = key_fig
        b64 = base64.b64encode(compress_png(Path(p).read_bytes())).decode()
        hb.append(f"<figure><img src='data:image/png;base64,{b64}' alt='{html.escape(cap)}'>"
                  f"<figcaption>{html.escape(cap)}</figcaption></figure>")
    hb.append("</section><nav><h2>Contents</h2><ol>"
              + "".join(f"<li><a href='#sec-{sec.key}'>{html.escape(sec.title)}</a></li>" for sec in sections)
              + "</ol></nav>")
    md += ["", "Contents: " + " · ".join(f"[{sec.title}](#{_md_anchor(sec.title)})" for sec in sections), ""]
    for sec in sections:
        md += [f"## {sec.title}", ""]
        hb.append(f"<h2 id='sec-{sec.key}'>{html.escape(sec.title)}</h2>")
        if sec.error:
            md += ["**This section failed:**", "", "```", sec.error.strip(), "```", ""]
            hb.append(f"<pre class='err'>{html.escape(sec.error)}</pre>")
            continue
        md += [f"Reproduce: `{sec.command}`", ""]
        hb.append(f"<p>Reproduce: <code>{html.escape(sec.command)}</code></p>")
        for t in sec.text:
            md += [t, ""]
            bold = t.startswith("**") and t.endswith("**") and len(t) > 4  # a line the reader must not miss
            hb.append(f"<p><strong>{html.escape(t[2:-2])}</strong></p>" if bold else f"<p>{html.escape(t)}</p>")
        for t in sec.tables:
            md += [_md_table(t), ""]
            hb.append(_html_table(t))
        for i, (p, cap) in enumerate(sec.figures):
            if not Path(p).exists():
                continue
            name = f"{sec.key}_{i}_{Path(p).name}"
            data = compress_png(Path(p).read_bytes())
            (figdir / name).write_bytes(data)
            md += [f"![{cap}](figures/{name})", "", f"*{cap}*", ""]
            b64 = base64.b64encode(data).decode()
            hb.append(f"<figure><img src='data:image/png;base64,{b64}' alt='{html.escape(cap)}'>"
                      f"<figcaption>{html.escape(cap)}</figcaption></figure>")
    (out / "report.md").write_text("\n".join(md) + "\n")
    (out / "report.html").write_text(f"<!doctype html><html><head><meta charset='utf-8'><title>"
                                     f"{html.escape(meta['title'])}</title><style>{_CSS}</style></head><body>"
                                     + "\n".join(hb) + "</body></html>\n")
    result = {"meta": meta, "sections": {s.key: {"error": s.error, "numbers": s.numbers} for s in sections}}
    (out / "report.json").write_text(json.dumps(result, indent=1, default=float))
    return result
