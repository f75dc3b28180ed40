"""Command-line interface of prctl.

Each subcommand parses, checks every argument (and the output folder) before any compile or computation,
calls one library function and writes into ``--out``. Errors are one line ``prctl: error: ...`` on stderr,
never a traceback. Exit codes: 0 ok, 1 runtime failure, 2 bad input, 3 partial (a sweep or report with
failed points or sections; the count is in the last line).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import tempfile
from pathlib import Path

import numpy as np

from prctl import __version__
from prctl.conditions import check_breaking, check_heading, resolve_condition
from prctl.errors import PrctlError
from prctl.factors import DEFAULT_CALIBRATION_FACTORS, FACTOR_GROUPS
from prctl.linear import natural_modes
from prctl.model import ShipModel
from prctl.simulate import simulate
from prctl.waves import HEAD_SEA_RANGE, TESTED_A_W_MAX, heading_offset

from .progress import Progress

__all__ = ["main", "build_parser", "EXIT_OK", "EXIT_FAILURE", "EXIT_BAD_INPUT", "EXIT_PARTIAL"]


EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT, EXIT_PARTIAL = 0, 1, 2, 3


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        self.exit(2, f"prctl: error: {message} (see 'prctl {self.prog.split()[-1]} --help')\n"
                  if " " in self.prog else f"prctl: error: {message} (see 'prctl --help')\n")


# ---------------------------------------------------------------------- argument types (checked at parse time)
def _number(kind, cond, what):
    def parse(text):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"invalid {kind.__name__} value: {text!r}") from None
        if kind is float and not np.isfinite(v):
            raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
        if not cond(v):
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
        return v

    parse.__name__ = kind.__name__
    return parse


_finite = _number(float, lambda v: True, "finite")
_pos = _number(float, lambda v: v > 0, "positive")
_nonneg = _number(float, lambda v: v >= 0, "non-negative")
_pos_int = _number(int, lambda v: v >= 1, "a positive integer")


def _float_list(text):
    items = [t.strip() for t in str(text).split(",")]
    try:
        vals = [float(t) for t in items]
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid float value in {text!r} (comma-separated numbers)") from None
    if not vals or not all(np.isfinite(v) for v in vals):
        raise argparse.ArgumentTypeError(f"must be finite numbers, got {text!r}")
    return vals


def _int_at_least(n):
    return _number(int, lambda v: v >= n, f"an integer >= {n}")


def _list_of(choices, what):
    def parse(text):
        items = [t.strip() for t in text.split(",") if t.strip()]
        bad = [t for t in items if t not in choices]
        if not items or bad:
            raise argparse.ArgumentTypeError(f"unknown {what} {', '.join(bad) or repr(text)}; "
                                              f"choose from {', '.join(choices)}")
        return items

    return parse


def _exp_list(text):
    try:
        items = [int(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"experiment ids must be integers, got {text!r}") from None
    if not items:
        raise argparse.ArgumentTypeError("give at least one experiment id")
    return items


def _out_dir(path: str) -> Path:
    """Create ``--out`` and check that it is writable, before any work."""
    if path is None or not str(path).strip():
        raise PrctlError("--out must name a directory (got an empty string)")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise PrctlError(f"--out {path} exists and is not a directory")
    try:
        p.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=p, prefix=".prctl-write-test-"):
            pass
    except OSError as exc:
        raise PrctlError(f"--out {path} is not writable: {exc.strerror or exc}") from None
    return p


def _whole_steps(name: str, T: float, h: float) -> None:
    n = round(T / h)
    if T <= 0 or abs(n * h - T) > 1e-9 * max(1.0, T):
        raise PrctlError(f"{name}={T:g} s is not a positive whole number of {h:g} s steps")


def _model(args) -> ShipModel:
    """The model of ``--ship`` (default: the paper's container ship), built once per command."""
    if getattr(args, "_model", None) is None:
        from prctl.hull.ship import load_model

        args._model = load_model(getattr(args, "ship", None))
    return args._model


def _paper_only(args, what: str) -> None:
    """Commands that need the tank experiments refuse another ship before any work."""
    from prctl.ships import load_ship

    s = load_ship(getattr(args, "ship", None))
    if not s.is_paper:
        raise PrctlError(f"{what} needs the paper ship's tank experiments (Tables 6-8); ship {s.name!r} has none")


def _cmd_validate(args) -> int:
    from prctl.analysis.validation import run_validation, write_validation

    _paper_only(args, "validate")
    _whole_steps("--t-final", args.t_final, args.h)
    out = _out_dir(args.out)
    model = _model(args)
    res = run_validation(model, t_final=args.t_final, h=args.h, adaptive=not args.no_adaptive,
                         resonance_deg=args.resonance_deg)
    write_validation(res, out, figures=not args.no_figures)
    c = res.confusion
    print(f"{model.ship}: validated 22 experiments: {c['true_positive']} TP, {c['false_positive']} FP, "
          f"{c['true_negative']} TN, {c['false_negative']} FN -> {out / 'validation.csv'}")
    return EXIT_OK


def _cmd_calibrate(args) -> int:
    from prctl.analysis.calibration import DEFAULT_BOUNDS, CalibrationSettings, calibrate, write_calibration

    _paper_only(args, "calibrate")
    bounds = dict(DEFAULT_BOUNDS)
    for item in args.bound or ():
        name, _, rng = item.partition("=")
        lo, _, hi = rng.partition(":")
        try:
            bounds[name] = (float(lo), float(hi))
        except ValueError:
            raise PrctlError(f"--bound {item!r}: expected NAME=LOWER:UPPER, e.g. B44=0.2:2") from None
        if name not in args.factors:
            raise PrctlError(f"--bound {name}: {name} is not one of the fitted --factors ({', '.join(args.factors)})")
    settings = CalibrationSettings(factors=tuple(args.factors), bounds=bounds, margin=args.margin,
                                   samples=args.samples, starts=args.starts, generations=args.generations,
                                   bootstrap=args.bootstrap, seed=args.seed)
    model = _model(args)
    if not model.is_nominal:
        raise PrctlError(f"ship {model.ship!r} is already calibrated; calibrate the paper's tables (container-2007)")
    out = _out_dir(args.out)
    progress = None if args.quiet else (lambda text: print(f"calibrate: {text}", file=sys.stderr, flush=True))
    res = calibrate(model, settings, progress=progress)
    write_calibration(res, out, ship_name=args.name, figures=not args.no_figures)
    sc = res.scores
    line = "; ".join(f"{k}: {v['mean_abs_error_pct']:.1f} % mean |error|, {v['false_positives']} FP, "
                     f"{v['false_negatives']} FN" for k, v in sc.items())
    print(f"calibrated {', '.join(f'{k} x {v:.3f}' for k, v in res.fit.factors.items())} ({line}) -> "
          f"{out / 'summary.json'}")
    return EXIT_OK


#: initial roll of a custom condition when none is given [deg]: the upright state is an equilibrium, so a run
#: started at exactly φ0 = 0 stays upright even where it is unstable (Floquet).
DEFAULT_PHI0_DEG = 0.5


def _check_heading(chi_deg: float, extrapolate: bool) -> None:
    check_heading(np.radians(chi_deg), extrapolate, name="--chi-deg")


def _check_breaking(A_w: float, omega: float) -> None:
    check_breaking(A_w, omega, name="--A-w")


def _condition_options(args) -> None:
    """--exp or all of --omega, --U, --A-w (messages name the options)."""
    given = [v is not None for v in (args.omega, args.U, args.A_w)]
    if args.exp is not None and any(given):
        raise PrctlError("give either --exp or --omega/--U/--A-w, not both")
    if args.exp is None and not all(given):
        missing = [n for n, g in zip(("--omega", "--U", "--A-w"), given, strict=True) if not g]
        raise PrctlError(f"give --exp ID, or all of --omega, --U, --A-w (missing {', '.join(missing)})")


def _condition(args, model):
    """The run's Condition from --exp or --omega/--U/--A-w (:func:`prctl.conditions.resolve_condition`); the CLI's
    own checks first, so that their messages name the options."""
    _condition_options(args)
    if args.exp is None and args.omega is not None and args.A_w is not None:
        if len(args.omega) != 1 or len(args.A_w) != 1:
            raise PrctlError("a regular wave has one --omega and one --A-w; several components need --sea components")
        _check_breaking(args.A_w[0], args.omega[0])
    _check_heading(args.chi_deg, args.extrapolate)
    return resolve_condition(model, exp=args.exp, omega=None if args.omega is None else args.omega[0], U=args.U,
                             A_w=None if args.A_w is None else args.A_w[0], chi=np.radians(args.chi_deg),
                             z0=args.z0, phi0=None if args.phi0_deg is None else np.radians(args.phi0_deg),
                             extrapolate=args.extrapolate)


_SEA_ONLY = ("Hs", "Tp", "gamma", "components", "seed", "band", "phase_deg")


def _sea_run(args, model):
    """The SeaRun of ``prctl simulate --sea jonswap|pm|components`` (checked before any work)."""
    from prctl import seas
    from prctl.irregular import SeaRun

    if args.exp is not None:
        raise PrctlError(f"--sea {args.sea} describes the sea itself; --exp is for the tank experiments' regular waves")
    if args.U is None:
        raise PrctlError(f"--sea {args.sea} needs --U (ship speed [m/s])")
    _check_heading(args.chi_deg, args.extrapolate)
    r = model.coefficients.range
    model.coefficients.check_speed(args.U, extrapolate=args.extrapolate)
    if args.U < 0:
        raise PrctlError(f"--U must be non-negative, got {args.U}")
    band = args.band or ("extrapolate" if args.extrapolate else None)
    if args.sea == "components":
        if args.omega is None or args.A_w is None:
            raise PrctlError("--sea components needs --omega W1,W2,... and --A-w A1,A2,...")
        ph = args.phase_deg or [0.0] * len(args.omega)
        if not (len(args.omega) == len(args.A_w) == len(ph)):
            raise PrctlError(f"--omega, --A-w and --phase-deg need equally many values (got {len(args.omega)}, "
                             f"{len(args.A_w)}, {len(ph)})")
        if any(a < 0 for a in args.A_w) or any(w <= 0 for w in args.omega):
            raise PrctlError("component amplitudes must be >= 0 m and frequencies > 0 rad/s")
        for a, w in zip(args.A_w, args.omega, strict=True):
            _check_breaking(a, w)
        sea = seas.components(args.A_w, args.omega, np.radians(ph), band=band, table=r)
    else:
        if args.omega is not None or args.A_w is not None:
            raise PrctlError(f"--sea {args.sea} is given by --Hs and --Tp, not --omega/--A-w")
        if args.Hs is None or args.Tp is None:
            raise PrctlError(f"--sea {args.sea} needs --Hs [m] and --Tp [s]")
        if args.sea == "pm":
            if args.gamma is not None and args.gamma != 1.0:
                raise PrctlError("--sea pm has gamma = 1 (use --sea jonswap --gamma G)")
            spec = seas.PiersonMoskowitz(args.Hs, args.Tp)
        else:
            spec = seas.Jonswap(args.Hs, args.Tp, 3.3 if args.gamma is None else args.gamma)
        sea = spec.realise(40 if args.components is None else args.components,
                           seed=0 if args.seed is None else args.seed, band=band, table=r)
    phi0 = np.radians(DEFAULT_PHI0_DEG if args.phi0_deg is None else args.phi0_deg)
    return SeaRun(sea=sea, U=args.U, chi=np.radians(args.chi_deg), phi0=phi0, z0=args.z0 or 0.0)


def _cmd_simulate(args) -> int:
    from prctl import seas
    from prctl.analysis.plots import plot_time_series

    _whole_steps("--t-final", args.t_final, args.h)
    model = _model(args)
    if args.sea == "regular":
        given = [f"--{n.replace('_', '-')}" for n in _SEA_ONLY if getattr(args, n) is not None]
        if given:
            raise PrctlError(f"{', '.join(given)} describe an irregular sea: add --sea jonswap|pm|components")
        cond = _condition(args, model)
        run = None
    else:
        if args.method != "rk4":
            raise PrctlError(f"--sea {args.sea} runs with the fixed-step RK4 only (--method rk4)")
        run = _sea_run(args, model)
    out = _out_dir(args.out)
    if run is None:
        res = simulate(model, cond, t_final=args.t_final, h=args.h, method=args.method,
                       extrapolate=args.extrapolate, capsize_deg=args.capsize_deg)
        sea = seas.regular(cond.A_w, cond.omega, band="extrapolate" if res.extrapolated else None,
                           table=model.coefficients.range if not res.extrapolated else None)
        sea_d = {**sea.to_dict(), "band_energy_fraction": 0.0 if res.extrapolated else 1.0,
                 "extrapolated": bool(res.extrapolated)}
    else:
        from prctl.irregular import simulate_sea

        res = simulate_sea(model, run, t_final=args.t_final, h=args.h, extrapolate=args.extrapolate,
                           capsize_deg=args.capsize_deg)
        cond = res.condition
        sea_d = run.sea.to_dict()
    res.to_csv(out / "simulation.csv")
    plot_time_series(res, out / "simulation.png", title=f"{cond.label}")
    notes = []
    if cond.phi0 == 0.0:
        notes.append("phi0 = 0: the upright state is an equilibrium of the model; roll stays 0 whether or not it "
                     "is stable (give --phi0-deg to test stability)")
    if args.exp is None and args.phi0_deg is None:
        notes.append(f"phi0 not given: started at the default {DEFAULT_PHI0_DEG} deg")
    if run is None and cond.A_w > TESTED_A_W_MAX:
        notes.append(f"A_w = {cond.A_w:g} m is above the tank tests' largest amplitude ({TESTED_A_W_MAX} m)")
    if run is not None:
        notes.append(f"{100 * sea_d['band_energy_fraction']:.1f} % of the sea's energy lies inside the coefficients' "
                     f"band omega in [{model.coefficients.range.omega_min}, {model.coefficients.range.omega_max}] "
                     f"rad/s (band policy {sea_d['band_policy']}); radiation coefficients at the peak "
                     f"{sea_d['omega_peak_rad_s']:.4f} rad/s")
    off = heading_offset(cond.chi)
    summary = {
        "ship": model.ship,
        "experiment": int(cond.label) if cond.label.isdigit() else None,
        "condition": {"omega_rad_s": cond.omega, "U_m_s": cond.U, "A_w_m": cond.A_w,
                      "chi_deg": float(np.degrees(cond.chi)), "omega_e_rad_s": cond.omega_e, "z0_m": cond.z0,
                      "phi0_deg": float(np.degrees(cond.phi0))},
        "sea": sea_d, "band_energy_fraction": sea_d["band_energy_fraction"], "n_components": sea_d["n_components"],
        "tuning": cond.omega_e / model.roll_natural_frequency(
            *((cond.omega, cond.U) if model.coefficients.range.contains(cond.omega, cond.U) else (None, None))),
        "method": res.method, "status": res.status, "message": res.message, "t_event_s": res.t_event,
        "extrapolated": bool(res.extrapolated),
        "heading_offset_deg": float(np.degrees(off)), "heading_extrapolated": bool(off > HEAD_SEA_RANGE + 1e-12),
        "amplitude_beyond_tests": bool(run is None and cond.A_w > TESTED_A_W_MAX),
        "max_roll_deg": float(np.degrees(res.max_abs("phi"))), "max_heave_m": res.max_abs("z"),
        "max_pitch_deg": float(np.degrees(res.max_abs("theta"))), "notes": notes,
        "ship_notes": list(model.source.notes),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    flag = " (coefficients EXTRAPOLATED, clamped to the table edge)" if res.extrapolated else ""
    print(f"{model.ship}: {res.status}: max roll {summary['max_roll_deg']:.2f} deg, {res.message}{flag} -> {out}")
    for n in notes:
        print(f"note: {n}")
    return EXIT_OK


def _cmd_detect(args) -> int:
    from dataclasses import replace

    from prctl.analysis.detection import MonitorConfig
    from prctl.analysis.monitor_eval import check_series, run_detect

    if args.ship is not None:
        raise PrctlError("--ship does not apply to prctl detect: the monitor reads a measured record, not a model")

    cfg = replace(MonitorConfig(), p_false_alarm=args.p_false_alarm, reference=args.reference)
    check_series(args.series, cfg)  # every check of the input before any output
    out = _out_dir(args.out)
    s = run_detect(args.series, out, config=cfg)
    fa = s["first_alarm_s"]
    first = "no alarm" if fa is None else f"first alarm (combined) at t = {fa:g} s"
    print(f"detect: {s['samples']} samples at {s['sample_rate_hz']:g} Hz, {first}, {s['alarms']} alarms in all "
          f"-> {out / 'alarms.csv'}")
    return EXIT_OK


def _cmd_detect_eval(args) -> int:
    from prctl.analysis.monitor_eval import evaluate_monitor

    _paper_only(args, "detect-eval (its records are simulated at the experiments' conditions)")
    out = _out_dir(args.out)
    r = evaluate_monitor(out, progress=_progress(args, "detect-eval"))
    row = r["summary"]["table"][-1]
    lead = row["median_lead_5deg_s"]
    print(f"detect-eval: {row['detected_before_5deg']}/{row['resonant']} resonant records alarmed before 5 deg "
          f"(median lead {'-' if lead is None else f'{lead:.0f} s'}), {row['non_resonant_silent']}/"
          f"{row['non_resonant']} non-resonant records silent -> {out / 'detect_eval_summary.csv'}")
    return EXIT_OK


def _bifurcation_specs(args, model):
    from prctl.analysis.bifurcation import BifurcationSpec
    from prctl.analysis.charts import ChartSpec, tuning_to_condition

    specs = []
    for A in args.A_w:
        if not (np.isfinite(A) and A > 0):
            raise PrctlError(f"--A-w must be positive, got {A:g}")
        lo, hi = args.lam_min, args.lam_max
        if args.sweep != "A_w" and (args.tuning_min is not None or args.tuning_max is not None):
            if lo is not None or hi is not None:
                raise PrctlError("give --tuning-min/--tuning-max or --lam-min/--lam-max, not both")
            om0, U0 = model.coefficients.centre
            cs = ChartSpec(sweep=args.sweep, fixed=args.fixed if args.fixed is not None else
                           (om0 if args.sweep == "U" else U0))
            conv = [tuning_to_condition(model, cs, t, A) if t is not None else None
                    for t in (args.tuning_min, args.tuning_max)]
            lo, hi = ((None if c is None else (c.U if args.sweep == "U" else c.omega)) for c in conv)
        sp = BifurcationSpec(sweep=args.sweep, A_w=A, fixed=args.fixed, fixed2=args.fixed_U, lam_min=lo, lam_max=hi,
                             extrapolate=args.extrapolate)
        specs.append(sp.resolved(model))
        if args.sweep == "A_w":
            break
    return specs


def _cmd_bifurcation(args) -> int:
    from prctl.analysis.bifurcation import write_bifurcation

    model = _model(args)
    specs = _bifurcation_specs(args, model)
    out = _out_dir(args.out)
    s = write_bifurcation(model, specs, out, progress=_progress(args, "bifurcation"))
    for f in s["families"]:
        if f["sweep"] == "A_w":
            print(f"sweep A_w at omega = {f['fixed']:g} rad/s, U = {f['fixed_U']:g} m/s: flips at A_w = "
                  f"{', '.join(f'{v:.4f}' for v in f['flips_lam']) or '-'} m"
                  f"{' (extrapolated)' if f['extrapolated'] else ''}")
            continue
        print(f"A_w = {f['A_w_m']:g} m: flips at tuning {', '.join(f'{v:.4f}' for v in f['flips_tuning']) or '-'}; "
              f"folds {', '.join(f'{v:.4f}' for v in f['folds_tuning']) or '-'}; bistable "
              f"{', '.join(f'{a:.4f}-{b:.4f}' for a, b in f['bistable_tuning']) or '-'}"
              f"{' (extrapolated)' if f['extrapolated'] else ''}")
    print(f"-> {out / 'branches.csv'}")
    return EXIT_OK


def _cmd_basin(args) -> int:
    from prctl.analysis.bifurcation import basin, write_basin

    model = _model(args)
    _condition_options(args)
    if args.exp is None:
        _check_breaking(args.A_w, args.omega)
    cond = resolve_condition(model, exp=args.exp, omega=args.omega, U=args.U, A_w=args.A_w,
                             extrapolate=args.extrapolate)
    _whole_steps("--t-final", args.t_final, 1.0)
    if not args.phi0_max_deg > 0 or not args.phidot0_max_deg_s > 0:
        raise PrctlError("--phi0-max-deg and --phidot0-max-deg-s must be positive")
    out = _out_dir(args.out)
    b = basin(model, cond, phi0_deg=np.linspace(0, args.phi0_max_deg, args.n), t_final=args.t_final,
              phidot0_deg_s=np.linspace(-args.phidot0_max_deg_s, args.phidot0_max_deg_s, args.n),
              extrapolate=args.extrapolate)
    write_basin(b, cond, model, out)
    s = b["smallest_resonant_phi0_deg"]
    print(f"basin: {100 * b['resonant_fraction']:.1f} % of the starts end in parametric roll; smallest resonant "
          f"phi0 (phidot0 = 0): {'none' if s is None else f'{s:g} deg'} -> {out / 'basin.csv'}")
    return EXIT_OK


def _cmd_exceedance(args) -> int:
    from .exceedance import exceedance_points, run_exceedance, write_convergence

    _check_scheduler(args)
    if args.band is None:
        from prctl import seas

        J = seas.Jonswap(args.Hs[0], args.Tp[0], args.gamma)
        r = _model(args).coefficients.range
        frac = J.energy_between(r.omega_min, r.omega_max) / J.m0
        raise PrctlError(f"{100 * (1 - frac):.0f} % of the spectrum's energy (Hs={args.Hs[0]:g} m, Tp={args.Tp[0]:g} s)"
                         f" lies outside the coefficients' band [{r.omega_min}, {r.omega_max}] rad/s: choose "
                         f"--band truncate (drop it) or --band extrapolate (clamped coefficients, flagged)")
    fixed = {"gamma": args.gamma, "hours": args.hours, "realisations": args.realisations,
             "components": args.components, "band": args.band, "seed": args.seed}
    if args.ship is not None:
        fixed["ship"] = args.ship
    pts = exceedance_points({"Hs": args.Hs, "Tp": args.Tp, "U": args.U}, fixed, extrapolate=args.extrapolate)
    out = _out_dir(args.out)
    try:
        rows = run_exceedance(pts, out, extrapolate=args.extrapolate, workers=args.workers or 1,
                              scheduler=args.scheduler, resume=not args.restart, progress=_progress(args, "exceedance"))
    except KeyboardInterrupt:
        print(f"prctl: interrupted; finished points are in {out / 'exceedance.csv'}; rerun to resume", file=sys.stderr)
        return 130
    ok = [r for r in rows if r.get("status") == "ok"]
    if args.convergence and ok:
        from .exceedance import spec_from_point

        best = min(ok, key=lambda r: abs(float(r["p_exceed_10deg"]) - 0.5))
        p = {k: v for k, v in pts[int(best["point"])].items() if k != "point"}
        write_convergence(spec_from_point(p), out, model=_model(args), extrapolate=args.extrapolate)
    err = len(rows) - len(ok)
    bf = sorted({round(float(r["band_energy_fraction"]), 3) for r in ok})
    print(f"exceedance: {len(rows)} points x {args.realisations} realisations x {args.hours:g} h, {err} failed; "
          f"band energy fraction {', '.join(f'{v:.3f}' for v in bf)} ({args.band}) -> {out / 'exceedance.csv'}")
    return EXIT_OK if err == 0 else (EXIT_FAILURE if err == len(rows) else EXIT_PARTIAL)


def _cmd_modes(args) -> int:
    model = _model(args)
    if args.omega is None or args.U is None:
        om0, U0 = model.coefficients.centre
        args.omega, args.U = (om0 if args.omega is None else args.omega), (U0 if args.U is None else args.U)
    model.coefficients.check(args.omega, args.U, extrapolate=args.extrapolate)
    out = _out_dir(args.out) if args.out is not None else None
    modes = natural_modes(model, args.omega, args.U, extrapolate=args.extrapolate)
    lines = ["dof,omega_n_rad_s,period_s,zeta,omega_uncoupled_rad_s"]
    print(f"calm-water natural modes (coefficients at omega={args.omega} rad/s, U={args.U} m/s):")
    for m in modes:
        print(f"  {m.dof:5s}  omega_n = {m.omega_n:.4f} rad/s  T = {m.period:6.2f} s  zeta = {m.zeta:.4f}"
              f"  (uncoupled {m.omega_uncoupled:.4f} rad/s)")
        lines.append(f"{m.dof},{m.omega_n:.6g},{m.period:.6g},{m.zeta:.6g},{m.omega_uncoupled:.6g}")
    if out is not None:
        (out / "modes.csv").write_text("\n".join(lines) + "\n")
    return EXIT_OK


def _progress(args, stage):
    return None if getattr(args, "quiet", False) else Progress(stage)


def _cmd_chart(args) -> int:
    from prctl.analysis.charts import ChartSpec
    from prctl.analysis.stability import write_chart

    spec = ChartSpec(sweep=args.sweep, fixed=args.fixed, tuning_min=args.tuning_min, tuning_max=args.tuning_max,
                     n_tuning=args.n_tuning, A_min=args.A_min, A_max=args.A_max, n_amp=args.n_amp,
                     extrapolate=args.extrapolate)
    spec.resolved(_model(args))  # all checks before any work
    _whole_steps("--t-final", args.t_final, 1.0)
    if args.tank == "passive":
        from prctl.analysis.tank_chart import write_tank_chart

        out = _out_dir(args.out)
        s = write_tank_chart(_model(args), spec, out, n_steps=args.n_steps,
                             progress=None if args.quiet else Progress("chart tank"))
        m = s["modes_rad_s"]
        print(f"chart with a passive U-tank: {s['n_unstable_tank']}/{s['n_points']} points unstable (bare ship "
              f"{s['n_unstable_bare']}); roll-tank modes {m['omega_minus']:.4f}, {m['omega_plus']:.4f} rad/s; "
              f"{s['extrapolated_points']} points extrapolated -> {out / 'chart_tank.csv'}")
        return EXIT_OK
    out = _out_dir(args.out)
    stages: dict = {}

    def prog(stage, k, n):
        stages.setdefault(stage, Progress(f"chart {stage}"))(k, n)

    try:
        s = write_chart(spec, out, model=_model(args), amplitude=not args.no_amplitude, resume=not args.restart,
                        t_final=args.t_final,
                        n_steps=args.n_steps, progress=None if args.quiet else prog)
    except KeyboardInterrupt:
        print(f"prctl: interrupted; finished rows are kept in {out / 'partial'}; rerun the same command to resume",
              file=sys.stderr)
        return 130
    flag = " (coefficients EXTRAPOLATED)" if s["extrapolated"] else ""
    print(f"chart: {s['n_unstable']}/{s['n_points']} grid points unstable, lowest onset A_w = "
          f"{s['min_onset_A_w']}{flag} -> {out}")
    return EXIT_OK


def _cmd_stability(args) -> int:
    from prctl.analysis.bifurcation import edge_table, write_rows
    from prctl.analysis.stability import floquet_cases, write_floquet_cases

    _paper_only(args, "stability (its table is of the tank experiments; use 'prctl chart --ship' for a chart)")
    out = _out_dir(args.out)
    rows = floquet_cases(_model(args), n_steps=args.n_steps)
    p = write_floquet_cases(rows, out)
    agree = sum(r["unstable"] == r["experimental_resonance"] for r in rows)
    edge = edge_table(_model(args), t_test=args.test_duration, n_steps=args.n_steps)
    write_rows(out / "edge_experiments.csv", edge)
    dis = [r for r in edge if not r["model_agrees_with_tank"]]
    slow = [r for r in dis if not r["grows_to_5deg_within_test"]]
    print(f"Floquet verdict agrees with the tank in {agree}/22 experiments -> {p}")
    print(f"model and tank disagree in {len(dis)} experiments; in {len(slow)} of them the roll would need longer than "
          f"{args.test_duration:g} s to grow to 5 deg -> {out / 'edge_experiments.csv'}")
    return EXIT_OK


def _mpc_checks(args, actuators, model):
    """Everything an mpc run needs, checked before any build: durations against the controller's sample
    time, engagement time in recovery mode only, the experiments."""
    from prctl.mpc.nmpc import NMPCConfig

    if args.mode == "prevention" and args.t_engage is not None:
        raise PrctlError("--t-engage applies to --mode recovery only (prevention acts from t = 0)")
    t_engage = (args.t_final / 2 if args.t_engage is None else args.t_engage) if args.mode == "recovery" else 0.0
    for a in actuators:
        Ts = NMPCConfig.for_kind(a).Ts
        _whole_steps(f"--t-final (actuator {a}, sample time {Ts:g} s)", args.t_final, Ts)
        if args.mode == "recovery":
            if not 0 < t_engage < args.t_final:
                raise PrctlError(f"--t-engage {t_engage:g} s must lie inside (0, --t-final {args.t_final:g}) s")
            _whole_steps(f"--t-engage (actuator {a}, sample time {Ts:g} s)", t_engage, Ts)
    return t_engage


def _cmd_mpc_sea(args) -> int:
    """``prctl mpc --sea jonswap --supervised``: one realisation, uncontrolled and supervised."""
    from .supervise import SuperviseSpec, supervise_realisation

    bad = [o for o, v in (("--exp", args.exp), ("--omega", args.omega), ("--A-w", args.A_w), ("--z0", args.z0),
                          ("--t-engage", args.t_engage)) if v is not None]
    if bad or args.mode != "prevention" or args.mismatch != "none":
        raise PrctlError(f"--sea jonswap takes --Hs, --Tp, --U (not {', '.join(bad) or '--mode/--mismatch'}); the "
                         "supervisor engages the controller, so no --mode recovery")
    if not args.supervised:
        raise PrctlError("--sea jonswap runs supervised (--supervised); an unsupervised closed loop in a sea is "
                         "'prctl supervise' with the alarm forced on")
    if args.Hs is None or args.Tp is None or args.U is None:
        raise PrctlError("--sea jonswap needs --Hs, --Tp and --U")
    if args.controller == "none":
        raise PrctlError("--supervised needs a controller to engage (nmpc, lqr or rule)")
    _whole_steps("--t-final", args.t_final, 1.0)
    spec = SuperviseSpec(Hs=args.Hs, Tp=args.Tp, U=args.U, gamma=args.gamma, band=args.band or "extrapolate",
                         actuator=args.actuator, controller=args.controller, realisations=1,
                         hours=args.t_final / 3600.0, seed=args.seed, components=args.components,
                         feedback=args.feedback, noise=args.noise,
                         phi0_deg=DEFAULT_PHI0_DEG if args.phi0_deg is None else args.phi0_deg,
                         compiled=not args.no_compile, ship=args.ship)
    _model(args).coefficients.check_speed(spec.U, extrapolate=False)
    out = _out_dir(args.out)
    row = supervise_realisation(spec, 0, out=out, progress=_progress(args, "mpc"))
    print(f"supervised {spec.controller} {spec.actuator} in JONSWAP Hs {spec.Hs:g} m, Tp {spec.Tp:g} s "
          f"[output feedback unless --feedback state: {spec.feedback}]: max roll {row['max_roll_supervised_deg']:.2f} "
          f"deg (uncontrolled {row['max_roll_uncontrolled_deg']:.2f}), {row['engagements']} engagement(s), "
          f"{row['time_engaged_s']:.0f} s engaged -> {out}")
    return EXIT_OK


def _cmd_mpc(args) -> int:
    from prctl.mpc.studies import run_scenario, scenario

    if args.sea == "jonswap":
        return _cmd_mpc_sea(args)
    if args.supervised or any(v is not None for v in (args.Hs, args.Tp)):
        raise PrctlError("--supervised, --Hs and --Tp need --sea jonswap")
    model = _model(args)
    _condition_options(args)
    if args.exp is None:
        _check_breaking(args.A_w, args.omega)
    cond = resolve_condition(model, exp=args.exp, omega=args.omega, U=args.U, A_w=args.A_w, z0=args.z0,
                             phi0=None if args.phi0_deg is None else np.radians(args.phi0_deg))
    from prctl.actuated import ACTUATOR_KINDS

    if args.controller == "lqr" and not ACTUATOR_KINDS[args.actuator].tank:
        raise PrctlError(f"the LQR baseline is for the tank actuators, not {args.actuator!r}")
    if args.controller == "rule" and not ACTUATOR_KINDS[args.actuator].speed:
        raise PrctlError(f"the speed-change rule needs a speed actuator, not {args.actuator!r}")
    t_engage = _mpc_checks(args, [args.actuator], model)
    out = _out_dir(args.out)
    sc = scenario(model, cond, mode=args.mode, t_final=args.t_final, t_engage=t_engage, feedback=args.feedback,
                  noise=args.noise, mismatch=args.mismatch, seed=args.seed)
    s = run_scenario(sc, args.actuator, controller=args.controller, model=model, compiled=not args.no_compile,
                     out=out, progress=_progress(args, "mpc"))
    st = s.get("solve_time_ms", {})
    flag = " (coefficients EXTRAPOLATED: speed outside the tables)" if s["extrapolated"] else ""
    label = "STATE FEEDBACK (reads the plant's exact state and wave)" if s["feedback"] == "state" else (
        f"output feedback, noise {s['noise']}")
    print(f"{s['controller']} {s['actuator']} {s['mode']} [{label}; mismatch {s['mismatch']['profile']}]: "
          f"max roll {s['max_roll_deg']:.2f} deg "
          f"(uncontrolled {s['uncontrolled_max_roll_deg']:.2f}), "
          f"final amplitude {s['final_roll_amplitude_deg']:.2f} deg,"
          f" failures {s['failures']}" + (f", solve median {st['median']:.1f} ms" if st else "") + f"{flag} -> {out}")
    return EXIT_OK


def _cmd_mpc_compare(args) -> int:
    from prctl.mpc.studies import StudySpec, compare_controllers

    _paper_only(args, "mpc-compare (its scenarios are the tank experiments)")
    model = _model(args)
    for e in args.exps or ():
        model.condition(e)
    t_engage = _mpc_checks(args, args.actuators, model)
    out = _out_dir(args.out)
    spec = StudySpec(actuators=tuple(args.actuators), exps=None if args.exps is None else tuple(args.exps),
                     mode=args.mode, t_final=args.t_final, t_engage=t_engage, feedback=args.feedback, noise=args.noise)
    rows = compare_controllers(spec, out, compiled=not args.no_compile, model=model,
                               progress=_progress(args, "mpc-compare"))
    bad = [r for r in rows if r.get("plant_status") not in ("ok",)]
    print(f"{len(rows)} closed loops ({len(bad)} capsized) -> {out / 'compare.md'}")
    return EXIT_OK


def _cmd_mpc_robust(args) -> int:
    from prctl.mpc.studies import StudySpec, robust_study

    _paper_only(args, "mpc-robust (its scenarios are the tank experiments)")
    model = _model(args)
    for e in args.exps or ():
        model.condition(e)
    t_engage = _mpc_checks(args, args.actuators, model)
    _check_scheduler(args)
    if args.mismatch == "calibrated":
        from prctl.mpc.mismatch import calibrated_replicates

        calibrated_replicates()  # the replicates exist and are valid before any run
    out = _out_dir(args.out)
    spec = StudySpec(actuators=tuple(args.actuators), exps=None if args.exps is None else tuple(args.exps),
                     draws=args.draws, seed=args.seed, t_final=args.t_final, mode=args.mode, t_engage=t_engage,
                     mismatch=args.mismatch)
    res = robust_study(spec, out, workers=args.workers, scheduler=args.scheduler, compiled=not args.no_compile,
                       model=model, progress=_progress(args, "mpc-robust"))
    print(open(out / "robust.md").read().rstrip())
    n, err = len(res["rows"]), res["errors"]
    print(f"mpc-robust: {n} runs, {err} failed -> {out / 'robust.md'}")
    return EXIT_OK if err == 0 else (EXIT_FAILURE if err == n else EXIT_PARTIAL)


def _cmd_supervise(args) -> int:
    from .supervise import SuperviseSpec, supervise_study

    _check_scheduler(args)
    spec = SuperviseSpec(Hs=args.Hs, Tp=args.Tp, U=args.U, gamma=args.gamma, band=args.band, actuator=args.actuator,
                         controller=args.controller, realisations=args.realisations, hours=args.hours, seed=args.seed,
                         components=args.components, feedback=args.feedback, noise=args.noise, quiet_s=args.quiet_s,
                         quiet_roll_deg=args.quiet_roll_deg, engage_roll_deg=args.engage_roll_deg,
                         alarm_min_roll_deg=args.alarm_min_roll_deg,
                         phi0_deg=args.phi0_deg, compiled=not args.no_compile, ship=args.ship, alarm=args.alarm)
    _model(args).coefficients.check_speed(spec.U, extrapolate=False)
    out = _out_dir(args.out)
    s = supervise_study(spec, out, workers=args.workers, scheduler=args.scheduler, resume=not args.restart,
                        progress=_progress(args, "supervise"))
    lv = ", ".join(f">{a:g} deg {u:.3f} -> {v:.3f}" for a, u, v in zip(s["levels_deg"], s["p_uncontrolled"],
                                                                           s["p_supervised"], strict=True))
    print(f"supervise {spec.actuator}/{spec.controller}, Hs {spec.Hs:g} m, Tp {spec.Tp:g} s, U {spec.U:g} m/s, "
          f"{s['realisations']} x {spec.hours:g} h: P(max roll) uncontrolled -> supervised: {lv}; "
          f"{s['engagements_per_hour']:.2f} engagements/h, {s['false_engagements_per_hour']:.2f} false/h "
          f"-> {out / 'summary.json'}")
    if s["errors"]:
        return EXIT_FAILURE if s["errors"] == spec.realisations else EXIT_PARTIAL
    return EXIT_OK


def _check_scheduler(args):
    if args.scheduler is not None and args.scheduler != "serial" and not _SCHEDULER.match(args.scheduler):
        raise PrctlError(f"--scheduler {args.scheduler!r} is not 'serial' or a dask scheduler address "
                         "such as tcp://HOST:8786")
    if args.scheduler is not None and args.workers is not None:
        raise PrctlError("give --workers (local processes) or --scheduler, not both")


def _cmd_report(args) -> int:
    from .report import build_report, load_study

    if args.ship is not None:
        raise PrctlError("--ship does not apply to prctl report: name the ship in the study file ([hull] ship = ...)")
    load_study(args.study)  # a bad study file is an error before any work
    out = _out_dir(args.out)
    res = build_report(args.study, out, progress=_progress(args, "report"))
    failed = [k for k, v in res["sections"].items() if v["error"]]
    n = len(res["sections"])
    print(f"report with {n} sections" + (f" ({', '.join(failed)} FAILED, see the report)"
          if failed else "") + f" -> {Path(args.out) / 'report.html'}")
    print(f"sections: {n - len(failed)} ok, {len(failed)} failed")
    return EXIT_OK if not failed else (EXIT_FAILURE if len(failed) == n else EXIT_PARTIAL)


_SCHEDULER = re.compile(r"^(tcp|tls|inproc|ucx|ws|wss)://[^\s:/]+(:\d+)?/?$|^[A-Za-z0-9.\-]+:\d+$")


def _cmd_sweep(args) -> int:
    from .sweep import SweepSpec, run_sweep

    _check_scheduler(args)
    spec = SweepSpec.from_toml(args.study)
    from dataclasses import replace

    if args.extrapolate:
        spec = replace(spec, extrapolate=True)
    if args.ship is not None:  # every point runs this ship (a point or [fixed] naming another is an error)
        named = {p.get("ship") for p in (spec.points or ())} | {(spec.fixed or {}).get("ship")} | set(
            (spec.grid or {}).get("ship", []))
        if named - {None, args.ship}:
            raise PrctlError(f"--ship {args.ship} contradicts the sweep file's ship {sorted(named - {None})}")
        spec = replace(spec, fixed={**(spec.fixed or {}), "ship": args.ship})
    spec.validate()
    out = _out_dir(args.out)
    try:
        rows = run_sweep(spec, out, workers=args.workers, scheduler=args.scheduler, resume=not args.restart,
                         progress=_progress(args, "sweep"))
    except KeyboardInterrupt:
        print(f"prctl: interrupted; finished points are in {out / 'points.csv'}; rerun to resume", file=sys.stderr)
        return 130
    err = sum(r["status"] == "error" for r in rows)
    print(f"sweep: {len(rows)} points, {err} failed -> {out / 'points.csv'}")
    return EXIT_OK if err == 0 else (EXIT_FAILURE if err == len(rows) else EXIT_PARTIAL)


def _cmd_ship(args) -> int:
    from prctl.hull.ship import HullShip
    from prctl.ships import load_ship

    from .ship import check_ship_options, write_ship

    s = load_ship(args.ship)
    if s.is_paper:
        raise PrctlError(f"ship {s.name!r} is the paper's tables; 'prctl ship' computes a hull (try --ship s175)")
    hs = HullShip(s)
    check_ship_options(hs, args.action, omega=args.omega, U=args.U, heel_max_deg=args.heel_max_deg,
                       heel_step_deg=args.heel_step_deg, wavelength_m=args.wavelength_m, height_m=args.height_m,
                       extrapolate=args.extrapolate)
    _ = hs.equilibrium  # the hull, the loading condition and GM_t > 0 are checked before any output
    out = _out_dir(args.out)
    msg = write_ship(hs, args.action, out, omega=args.omega, U=args.U, heel_max_deg=args.heel_max_deg,
                     heel_step_deg=args.heel_step_deg, wavelength_m=args.wavelength_m, height_m=args.height_m,
                     n_crest=args.crest_positions, extrapolate=args.extrapolate)
    print(msg)
    return EXIT_OK


def _cmd_export_fmu(args) -> int:
    from prctl.fmu import export_fmu, fmi3_headers

    if not str(args.out).endswith(".fmu"):
        raise PrctlError(f"--out must name the .fmu file to write, got {args.out!r}")
    fmi3_headers()  # fmpy's FMI 3 headers present: checked before any work
    _out_dir(str(Path(args.out).parent))  # the folder of the .fmu exists and is writable
    model = _model(args)
    plant = None
    if args.actuator != "none":
        from prctl.actuated import ControlledShip

        plant = ControlledShip(model, args.actuator)
    p = export_fmu(model, args.out, fmi=args.fmi, kind=args.kind, plant=plant)
    r = model.coefficients.range
    print(f"{model.ship}: FMI 3.0 model-exchange FMU (omega in [{r.omega_min:g}, {r.omega_max:g}] rad/s, U in "
          f"[{r.U_min:g}, {r.U_max:g}] m/s) -> {p}")
    return EXIT_OK


def _cmd_cache(args) -> int:
    from prctl.cache import compile_cache

    c = compile_cache()
    if args.action == "clear":
        n = c.clear()
        print(f"removed {n} compiled objects from {c.info().directory}")
        return EXIT_OK
    i = c.info()
    print(f"compile cache: {i.directory}\n  {i.entries} compiled objects, {i.size_bytes / 1e6:.1f} MB\n"
          f"  compiler: {i.compiler or 'none (interpreted CasADi VM; PRCTL_NO_JIT or no C compiler)'}")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="prctl", description="Parametric roll of the Holden et al. (2007) container ship.",
                epilog="exit codes: 0 ok, 1 runtime failure, 2 bad input, 3 partial (some points/sections failed)")
    p.add_argument("--version", action="version", version=f"prctl {__version__}")
    sub = p.add_subparsers(dest="cmd", required=True, parser_class=_Parser)

    v = sub.add_parser("validate", help="run the 22 ballistic experiments and write tables and figures")
    v.add_argument("--out", required=True, help="output directory")
    v.add_argument("--t-final", type=_pos, default=1000.0, help="duration [s] (default 1000)")
    v.add_argument("--h", type=_pos, default=1.0, help="RK4 step [s] (default 1, as the paper)")
    v.add_argument("--no-adaptive", action="store_true", help="skip the CVODES comparison")
    v.add_argument("--no-figures", action="store_true", help="write tables only")
    v.add_argument("--resonance-deg", type=_pos, default=5.0, help="resonance threshold [deg] (default 5)")
    v.set_defaults(func=_cmd_validate)

    cb = sub.add_parser("calibrate", help="fit correction factors of the model to the 22 tank tests, with "
                        "leave-one-out and held-out-series cross-validation and a bootstrap")
    cb.add_argument("--out", required=True, help="output directory (summary.json, loo.csv, ship/ship.toml)")
    cb.add_argument("--factors", type=_list_of(tuple(FACTOR_GROUPS), "factor groups"),
                    default=list(DEFAULT_CALIBRATION_FACTORS),
                    help=f"factor groups to fit, comma-separated (default {','.join(DEFAULT_CALIBRATION_FACTORS)}; "
                         f"known: {','.join(FACTOR_GROUPS)})")
    cb.add_argument("--bound", action="append", help="NAME=LOWER:UPPER, replaces a factor's physical bounds")
    cb.add_argument("--margin", type=_pos, default=1.3, help="outcome margin of the objective (ratio, > 1)")
    cb.add_argument("--samples", type=_number(int, lambda v: v >= 1, "a positive integer"), default=4096,
                    help="Sobol sample of the factor box per fit, a power of 2 (default 4096)")
    cb.add_argument("--starts", type=_number(int, lambda v: v >= 1, "a positive integer"), default=8,
                    help="Nelder-Mead starts from the best sampled points (default 8)")
    cb.add_argument("--generations", type=_number(int, lambda v: v >= 0, "a non-negative integer"), default=60,
                    help="differential evolution generations, one more start (default 60; 0 = none)")
    cb.add_argument("--bootstrap", type=_number(int, lambda v: v >= 0, "a non-negative integer"), default=30,
                    help="bootstrap replicates over tests (default 30; 0 = none)")
    cb.add_argument("--seed", type=_number(int, lambda v: v >= 0, "a non-negative integer"), default=1)
    cb.add_argument("--name", help="name of the written ship definition (default <ship>-calibrated)")
    cb.add_argument("--no-figures", action="store_true", help="write tables only")
    cb.add_argument("--quiet", action="store_true", help="no progress lines")
    cb.set_defaults(func=_cmd_calibrate)

    s = sub.add_parser("simulate", help="simulate one condition (an experiment or U, omega, A_w)")
    s.add_argument("--out", required=True, help="output directory")
    s.add_argument("--exp", help="experiment id of Table 6 (e.g. 1172)")
    s.add_argument("--sea", choices=["regular", "jonswap", "pm", "components"], default="regular",
                   help="regular wave (--omega, --A-w; default), JONSWAP or Pierson-Moskowitz spectrum (--Hs, --Tp), "
                        "or components (--omega W1,W2 --A-w A1,A2 [--phase-deg P1,P2])")
    s.add_argument("--omega", type=_float_list, help="wave frequency [rad/s] (comma-separated for components)")
    s.add_argument("--U", type=_finite, help="ship speed [m/s]")
    s.add_argument("--A-w", dest="A_w", type=_float_list, help="wave amplitude [m] (comma-separated for components)")
    s.add_argument("--phase-deg", type=_float_list, help="component phases [deg] (--sea components; default 0)")
    s.add_argument("--Hs", type=_pos, help="significant wave height [m] (--sea jonswap|pm)")
    s.add_argument("--Tp", type=_pos, help="peak period [s] (--sea jonswap|pm)")
    s.add_argument("--gamma", type=_finite, help="JONSWAP peak enhancement (default 3.3)")
    s.add_argument("--components", type=_pos_int, help="spectral components (default 40)")
    s.add_argument("--seed", type=_int_at_least(0), help="seed of frequencies and phases (default 0)")
    s.add_argument("--band", choices=["truncate", "extrapolate"],
                   help="energy outside the coefficients' band: drop it, or keep it with clamped coefficients")
    s.add_argument("--chi-deg", type=_finite, default=180.0,
                   help="wave heading [deg] (180 = head seas; the model covers 150-210, wider with --extrapolate)")
    s.add_argument("--z0", type=_finite, help="initial heave [m]")
    s.add_argument("--phi0-deg", type=_finite,
                   help=f"initial roll [deg] (default: the experiment's, or {DEFAULT_PHI0_DEG} for a custom condition)")
    s.add_argument("--t-final", type=_pos, default=1000.0, help="duration [s]")
    s.add_argument("--h", type=_pos, default=1.0, help="RK4 step / output interval [s]")
    s.add_argument("--method", choices=["rk4", "cvodes"], default="rk4")
    s.add_argument("--capsize-deg", type=_pos, default=60.0, help="roll angle that ends the run [deg]")
    s.add_argument("--extrapolate", action="store_true",
                   help="allow conditions outside the tables or off head seas (coefficients clamped, flagged)")
    s.set_defaults(func=_cmd_simulate)

    bf = sub.add_parser("bifurcation", help="continuation of the parametric-roll orbits: bifurcation diagram, "
                        "flips, folds, bistable bands")
    bf.add_argument("--out", required=True, help="output directory")
    bf.add_argument("--sweep", choices=["U", "omega", "A_w"], default="omega",
                    help="continuation parameter (default omega at fixed U, the experiments' omega series)")
    bf.add_argument("--fixed", type=_finite, help="the fixed omega [rad/s] (sweep U, A_w) or U [m/s] (sweep omega)")
    bf.add_argument("--fixed-U", dest="fixed_U", type=_finite, help="sweep A_w: the fixed U [m/s]")
    bf.add_argument("--A-w", dest="A_w", type=_float_list, default=[1.5, 2.5, 3.5],
                    help="wave amplitudes [m], comma-separated (one diagram each; default 1.5,2.5,3.5)")
    bf.add_argument("--tuning-min", type=_pos, help="lowest omega_e/omega_0 (converted to the sweep parameter)")
    bf.add_argument("--tuning-max", type=_pos, help="highest omega_e/omega_0")
    bf.add_argument("--lam-min", type=_finite, help="lowest value of the sweep parameter (SI)")
    bf.add_argument("--lam-max", type=_finite, help="highest value of the sweep parameter (SI)")
    bf.add_argument("--extrapolate", action="store_true", help="allow ranges outside the tables (clamped, flagged)")
    bf.add_argument("--quiet", action="store_true", help="no progress on stderr")
    bf.set_defaults(func=_cmd_bifurcation)

    bs = sub.add_parser("basin", help="basin of attraction of parametric roll in (phi0, phidot0)")
    bs.add_argument("--out", required=True, help="output directory")
    bs.add_argument("--exp", help="experiment id (its condition)")
    bs.add_argument("--omega", type=_finite, help="wave frequency [rad/s]")
    bs.add_argument("--U", type=_finite, help="ship speed [m/s]")
    bs.add_argument("--A-w", dest="A_w", type=_finite, help="wave amplitude [m]")
    bs.add_argument("--phi0-max-deg", type=_finite, default=30.0, help="largest initial roll [deg] (default 30)")
    bs.add_argument("--phidot0-max-deg-s", type=_finite, default=6.0,
                    help="largest |initial roll rate| [deg/s] (default 6)")
    bs.add_argument("--n", type=_int_at_least(3), default=41, help="grid points per axis (default 41)")
    bs.add_argument("--t-final", type=_pos, default=1500.0, help="duration of each run [s] (default 1500)")
    bs.add_argument("--extrapolate", action="store_true")
    bs.set_defaults(func=_cmd_basin)

    de = sub.add_parser("detect", help="early-warning monitor over a measured record (CSV: time_s, roll_deg, "
                        "pitch_deg, heave_m)")
    de.add_argument("series", help="CSV file with a header: time_s, roll_deg, pitch_deg, heave_m (or prctl "
                    "simulate's phi_deg, theta_deg, z_m)")
    de.add_argument("--out", required=True, help="output directory")
    de.add_argument("--p-false-alarm", type=_number(float, lambda v: 0 < v < 1, "in (0, 1)"), default=1e-2,
                    help="false-alarm probability per GLRT test (default 0.01)")
    de.add_argument("--reference", choices=["pitch", "heave"], default="pitch",
                    help="motion that roll squared is correlated with (default pitch)")
    de.set_defaults(func=_cmd_detect)

    dv = sub.add_parser("detect-eval", help="evaluate the monitor on noisy simulated records (table, ROC, figures)")
    dv.add_argument("--out", required=True, help="output directory")
    dv.add_argument("--quiet", action="store_true", help="no progress on stderr")
    dv.set_defaults(func=_cmd_detect_eval)

    ex = sub.add_parser("exceedance", help="roll exceedance probabilities in JONSWAP head seas (Monte Carlo)")
    ex.add_argument("--out", required=True, help="output directory (finished points are kept for resuming)")
    ex.add_argument("--Hs", type=_float_list, required=True, help="significant wave heights [m], comma-separated")
    ex.add_argument("--Tp", type=_float_list, required=True, help="peak periods [s], comma-separated")
    ex.add_argument("--U", type=_float_list, required=True, help="ship speeds [m/s], comma-separated")
    ex.add_argument("--gamma", type=_finite, default=3.3, help="JONSWAP peak enhancement (default 3.3)")
    ex.add_argument("--hours", type=_pos, default=1.0, help="exposure of each realisation [h] (default 1)")
    ex.add_argument("--realisations", type=_pos_int, default=200, help="realisations per point (default 200)")
    ex.add_argument("--components", type=_pos_int, default=30, help="spectral components (default 30)")
    ex.add_argument("--band", choices=["truncate", "extrapolate"],
                    help="required: drop the energy outside the coefficients' band, or keep it (clamped, flagged)")
    ex.add_argument("--seed", type=_int_at_least(0), default=0, help="first seed (default 0)")
    ex.add_argument("--convergence", action="store_true",
                    help="also write convergence.csv/png for the point with P(>10 deg) nearest 0.5")
    ex.add_argument("--workers", type=_pos_int,
                    help="local processes (default 1: each point already uses 2 threads)")
    ex.add_argument("--scheduler", help="dask.distributed scheduler address (tcp://host:port)")
    ex.add_argument("--restart", action="store_true", help="discard finished points instead of resuming")
    ex.add_argument("--extrapolate", action="store_true", help="allow speeds outside the tables (clamped, flagged)")
    ex.add_argument("--quiet", action="store_true", help="no progress on stderr")
    ex.set_defaults(func=_cmd_exceedance)

    m = sub.add_parser("modes", help="print calm-water heave, roll, pitch natural frequencies and damping")
    m.add_argument("--omega", type=_pos, help="wave frequency for the coefficients [rad/s] (default: the ship's "
                   "reference, experiment 1172 for the paper's ship)")
    m.add_argument("--U", type=_nonneg, help="speed for the coefficients [m/s] (default: the ship's reference)")
    m.add_argument("--extrapolate", action="store_true")
    m.add_argument("--out", help="optional output directory for modes.csv")
    m.set_defaults(func=_cmd_modes)

    c = sub.add_parser("chart", help="Floquet stability chart over (omega_e/omega_0, A_w) and the nonlinear map")
    c.add_argument("--out", required=True, help="output directory (finished rows are kept for --resume)")
    c.add_argument("--sweep", choices=["U", "omega"], default="U",
                   help="vary the tuning by speed at fixed omega (U, default) or by wave frequency at fixed U")
    c.add_argument("--fixed", type=_finite, help="the fixed omega [rad/s] (sweep U) or U [m/s] (sweep omega)")
    c.add_argument("--tuning-min", type=_pos, help="lowest omega_e/omega_0 (default: table range)")
    c.add_argument("--tuning-max", type=_pos, help="highest omega_e/omega_0 (default: table range)")
    c.add_argument("--n-tuning", type=_int_at_least(2), default=100)
    c.add_argument("--A-min", dest="A_min", type=_finite, default=0.0, help="lowest wave amplitude [m]")
    c.add_argument("--A-max", dest="A_max", type=_finite, default=4.0, help="highest wave amplitude [m]")
    c.add_argument("--n-amp", type=_pos_int, default=60)
    c.add_argument("--n-steps", type=_int_at_least(4), default=96, help="RK4 steps per encounter period (Floquet)")
    c.add_argument("--t-final", type=_pos, default=1500.0, help="duration of the nonlinear runs [s]")
    c.add_argument("--no-amplitude", action="store_true", help="skip the nonlinear amplitude map")
    c.add_argument("--tank", choices=["none", "passive"], default="none",
                   help="passive: the Floquet chart of the ship with the passive U-tank (pump off; 8 states)")
    c.add_argument("--restart", action="store_true", help="discard finished rows instead of resuming")
    c.add_argument("--extrapolate", action="store_true", help="allow clamped coefficients outside the tables")
    c.add_argument("--quiet", action="store_true", help="no progress on stderr")
    c.set_defaults(func=_cmd_chart)

    mp = sub.add_parser("mpc", help="closed loop: NMPC (or a baseline) against the nonlinear plant")
    mp.add_argument("--out", required=True)
    mp.add_argument("--exp", help="experiment id (e.g. 1172; the paper's ship), or give --omega, --U, --A-w")
    mp.add_argument("--omega", type=_pos, help="wave frequency [rad/s] (instead of --exp)")
    mp.add_argument("--U", type=_nonneg, help="ordered ship speed [m/s] (instead of --exp)")
    mp.add_argument("--A-w", dest="A_w", type=_nonneg, help="wave amplitude [m] (instead of --exp)")
    mp.add_argument("--phi0-deg", type=_finite, help=f"initial roll [deg] (default {DEFAULT_PHI0_DEG})")
    mp.add_argument("--z0", type=_finite, help="initial heave [m] (default 0)")
    mp.add_argument("--actuator", required=True, choices=["tank", "utank", "speed", "heading", "speed+heading"])
    mp.add_argument("--mode", choices=["prevention", "recovery"], default="prevention")
    mp.add_argument("--controller", choices=["nmpc", "lqr", "rule", "none"], default="nmpc")
    mp.add_argument("--t-final", type=_pos, default=800.0, help="duration [s]")
    mp.add_argument("--t-engage", type=_pos, help="recovery mode: controller switched on [s] (default t_final/2)")
    mp.add_argument("--feedback", choices=["output", "state"], default="output",
                    help="output: sensors + estimator (default); state: the plant's exact state and wave (labelled)")
    mp.add_argument("--noise", choices=["imu", "none"], default="imu", help="sensor noise model (default imu)")
    mp.add_argument("--mismatch", choices=["none", "tank-test", "calibrated"], default="none",
                    help="plant vs controller model: none, or factors drawn from the tank-test profile")
    mp.add_argument("--seed", type=_number(int, lambda v: v >= 0, "a non-negative integer"), default=0,
                    help="seeds the noise, the mismatch draw and the prior's error signs")
    mp.add_argument("--sea", choices=["regular", "jonswap"], default="regular",
                    help="regular wave (default) or a JONSWAP sea (--Hs, --Tp, --U; with --supervised)")
    mp.add_argument("--Hs", type=_pos, help="--sea jonswap: significant wave height [m]")
    mp.add_argument("--Tp", type=_pos, help="--sea jonswap: peak period [s]")
    mp.add_argument("--gamma", type=_pos, default=3.3, help="--sea jonswap: peak enhancement (default 3.3)")
    mp.add_argument("--components", type=_pos_int, default=30, help="--sea jonswap: components (default 30)")
    mp.add_argument("--band", choices=["extrapolate", "truncate"], help="--sea jonswap: band policy")
    mp.add_argument("--supervised", action="store_true",
                    help="the onset monitor engages the controller (and quiet disengages it)")
    mp.add_argument("--no-compile", action="store_true", help="do not compile the NLP (slower solves)")
    mp.add_argument("--quiet", action="store_true", help="no progress on stderr")
    mp.set_defaults(func=_cmd_mpc)

    mc = sub.add_parser("mpc-compare", help="NMPC against baselines over the resonant experiments")
    mc.add_argument("--out", required=True)
    mc.add_argument("--actuators", type=_list_of(("tank", "utank", "speed", "heading", "speed+heading"),
                                                 "actuator"), default=["tank", "speed"],
                    help="comma-separated actuators")
    mc.add_argument("--exps", type=_exp_list, help="comma-separated experiment ids (default: the 13 resonant)")
    mc.add_argument("--mode", choices=["prevention", "recovery"], default="prevention")
    mc.add_argument("--t-final", type=_pos, default=600.0)
    mc.add_argument("--t-engage", type=_pos, help="recovery mode: controller switched on [s] (default t_final/2)")
    mc.add_argument("--feedback", choices=["output", "state"], default="output")
    mc.add_argument("--noise", choices=["imu", "none"], default="imu")
    mc.add_argument("--no-compile", action="store_true")
    mc.add_argument("--quiet", action="store_true", help="no progress on stderr")
    mc.set_defaults(func=_cmd_mpc_compare)

    sv = sub.add_parser("supervise", help="supervised roll prevention in a JONSWAP sea: the onset monitor engages "
                        "the controller; P(max roll) with and without, engagements, false engagements, cost")
    sv.add_argument("--out", required=True)
    sv.add_argument("--Hs", type=_pos, required=True, help="significant wave height [m]")
    sv.add_argument("--Tp", type=_pos, required=True, help="peak period [s]")
    sv.add_argument("--U", type=_nonneg, required=True, help="ordered ship speed [m/s]")
    sv.add_argument("--gamma", type=_pos, default=3.3, help="JONSWAP peak enhancement (default 3.3)")
    sv.add_argument("--band", choices=["extrapolate", "truncate"], default="extrapolate",
                    help="components outside the coefficient tables: clamp their coefficients (extrapolate, flagged) "
                         "or leave them out (truncate)")
    sv.add_argument("--actuator", choices=["tank", "utank", "speed"], default="tank")
    sv.add_argument("--controller", choices=["nmpc", "lqr", "rule"], default="nmpc")
    sv.add_argument("--realisations", type=_pos_int, default=20)
    sv.add_argument("--hours", type=_pos, default=1.0, help="duration of each realisation [h]")
    sv.add_argument("--seed", type=_number(int, lambda v: v >= 0, "a non-negative integer"), default=1)
    sv.add_argument("--components", type=_pos_int, default=30, help="sea components (default 30)")
    sv.add_argument("--feedback", choices=["output", "state"], default="output",
                    help="output: sensors + estimator (default); state: the plant's exact state and wave (labelled)")
    sv.add_argument("--noise", choices=["imu", "none"], default="imu")
    sv.add_argument("--quiet-s", type=_pos, default=300.0, help="disengage after this long quiet [s] (default 300)")
    sv.add_argument("--quiet-roll-deg", type=_pos, default=3.0, help="quiet: |roll| below this [deg] (default 3)")
    sv.add_argument("--engage-roll-deg", type=_pos, help="also engage when |roll| exceeds this [deg] (default: "
                    "alarms only)")
    sv.add_argument("--alarm-min-roll-deg", type=_pos, help="an alarm engages only if max |roll| over the last "
                    "minute reached this [deg] (default: every alarm engages)")
    sv.add_argument("--phi0-deg", type=_finite, default=0.5, help="initial roll [deg] (default 0.5)")
    sv.add_argument("--alarm", choices=["monitor", "on", "off"], default="monitor",
                    help="monitor: the onset monitor engages (default); on: engaged from t = 0 (the unsupervised "
                         "loop); off: never (no control)")
    sv.add_argument("--workers", type=_pos_int, help="local worker processes (default: all cores)")
    sv.add_argument("--scheduler", help="dask.distributed scheduler address (tcp://HOST:PORT), or 'serial'")
    sv.add_argument("--restart", action="store_true", help="discard the rows of an earlier run in --out")
    sv.add_argument("--no-compile", action="store_true")
    sv.add_argument("--quiet", action="store_true")
    sv.set_defaults(func=_cmd_supervise)

    mr = sub.add_parser("mpc-robust", help="robustness study: tank-test plant draws x controllers x feedback")
    mr.add_argument("--out", required=True)
    mr.add_argument("--actuators", type=_list_of(("tank", "utank", "speed"), "actuator"),
                    default=["tank", "utank", "speed"])
    mr.add_argument("--exps", type=_exp_list, help="comma-separated experiment ids (default: the 13 resonant)")
    mr.add_argument("--draws", type=_pos_int, default=5, help="plant draws per experiment (default 5)")
    mr.add_argument("--seed", type=_number(int, lambda v: v >= 0, "a non-negative integer"), default=1)
    mr.add_argument("--t-final", type=_pos, default=600.0)
    mr.add_argument("--mode", choices=["prevention", "recovery"], default="prevention",
                    help="prevention: control from t = 0 (success: max roll after engagement < 5 deg); recovery: "
                         "from --t-engage (success: final roll amplitude < 5 deg)")
    mr.add_argument("--t-engage", type=_pos, help="recovery mode: controller switched on [s] (default t_final/2)")
    mr.add_argument("--mismatch", choices=["tank-test", "calibrated"], default="tank-test",
                    help="plant draws: the tank-test ranges, or the calibration's bootstrap replicates")
    mr.add_argument("--workers", type=_pos_int, help="local worker processes (default: all cores)")
    mr.add_argument("--scheduler", help="dask.distributed scheduler address (tcp://HOST:PORT), or 'serial'")
    mr.add_argument("--no-compile", action="store_true")
    mr.add_argument("--quiet", action="store_true")
    mr.set_defaults(func=_cmd_mpc_robust)

    sw = sub.add_parser("sweep", help="run a parameter sweep (TOML file) on local processes or a dask cluster")
    sw.add_argument("study", help="sweep file: evaluation = floquet|simulate|closed_loop, [grid] or points")
    sw.add_argument("--out", required=True)
    sw.add_argument("--workers", type=_pos_int, help="local worker processes (default: all cores)")
    sw.add_argument("--scheduler", help="dask.distributed scheduler address (tcp://HOST:PORT), or 'serial'")
    sw.add_argument("--extrapolate", action="store_true", help="allow clamped coefficients outside the tables")
    sw.add_argument("--restart", action="store_true", help="discard finished points instead of resuming")
    sw.add_argument("--quiet", action="store_true")
    sw.set_defaults(func=_cmd_sweep)

    rp = sub.add_parser("report", help="build an HTML + Markdown report from a TOML study file")
    rp.add_argument("study", nargs="?", help="study file (default: the paper study, reports/paper.toml)")
    rp.add_argument("--out", required=True)
    rp.add_argument("--quiet", action="store_true", help="no progress on stderr")
    rp.set_defaults(func=_cmd_report)

    st = sub.add_parser("stability", help="Floquet verdicts for the 22 experiments (floquet_cases.csv) and the "
                        "growth-time table of the edge experiments (edge_experiments.csv)")
    st.add_argument("--test-duration", type=_pos, default=1000.0,
                    help="test duration the growth time is compared with [s] (default 1000, the paper's runs)")
    st.add_argument("--out", required=True)
    st.add_argument("--n-steps", type=_int_at_least(4), default=96, help="RK4 steps per encounter period")
    st.set_defaults(func=_cmd_stability)

    ca_ = sub.add_parser("cache", help="the persistent compile cache: info or clear")
    ca_.add_argument("action", choices=["info", "clear"])
    ca_.set_defaults(func=_cmd_cache)

    fm = sub.add_parser("export-fmu", help="the ship as an FMI 3.0 model-exchange FMU (fmpy, OpenModelica, Simulink)")
    fm.add_argument("--out", required=True, help="the .fmu file to write")
    fm.add_argument("--fmi", type=int, choices=[2, 3], default=3, help="FMI version (3; CasADi exports no FMI 2)")
    fm.add_argument("--kind", choices=["model-exchange", "co-simulation"], default="model-exchange",
                    help="FMU kind (model-exchange; CasADi exports no co-simulation FMU)")
    fm.add_argument("--actuator", choices=["none", "utank"], default="none",
                    help="none: the bare ship with a roll-moment input K_u; utank: with the active U-tank (its fluid "
                         "states tau, tau_dot and the pump moment input u_pump)")
    fm.set_defaults(func=_cmd_export_fmu)

    sh = sub.add_parser("ship", help="a ship's hull: particulars and hydrostatics, coefficients (Tables 12-16), GZ, "
                        "GM in waves")
    sh.add_argument("action", choices=["info", "coefficients", "gz", "gm-waves", "compare-paper", "bem"])
    sh.add_argument("--out", required=True, help="output directory")
    sh.add_argument("--omega", type=_float_list,
                    help="coefficients: wave frequencies [rad/s] (default: the ship's grid)")
    sh.add_argument("--U", type=_float_list, help="coefficients: speeds [m/s] (default: the reference speed)")
    sh.add_argument("--heel-max-deg", type=_pos, default=60.0, help="gz: largest heel [deg] (default 60)")
    sh.add_argument("--heel-step-deg", type=_pos, default=1.0, help="gz: heel step [deg] (default 1)")
    sh.add_argument("--wavelength-m", type=_pos, help="gm-waves: wave length [m] (default L_pp)")
    sh.add_argument("--height-m", type=_pos, help="gm-waves: wave height [m] (default 0.0167 L_pp)")
    sh.add_argument("--crest-positions", type=_int_at_least(11), default=21,
                    help="gm-waves: crest positions over one wavelength (default 21)")
    sh.add_argument("--extrapolate", action="store_true", help="coefficients: allow speeds outside the declared range")
    sh.set_defaults(func=_cmd_ship)

    for sp_ in sub.choices.values():
        if sp_ is not ca_:
            sp_.add_argument("--ship", help="ship name (container-2007 default, s175, ...) or folder with a ship.toml")
    return p


def _finish_builds(wait: bool) -> None:
    """No process outlives the command: wait for a background compile this command started (it fills the cache
    for the next run), or stop it."""
    from prctl.cache import compile_cache

    c = compile_cache()
    if wait and c.building:
        print("prctl: waiting for the background compile of the NLP to finish (it fills the cache for the next run;"
              " Ctrl-C stops it)", file=sys.stderr)
    try:
        c.finish_builds(timeout=600.0 if wait else 0.0)
    except KeyboardInterrupt:
        c.finish_builds(timeout=0.0)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return _run(args)
    finally:
        _finish_builds(wait=not getattr(args, "_interrupted", False))


def _run(args) -> int:
    try:
        return args.func(args)
    except PrctlError as exc:
        print(f"prctl: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        print(f"prctl: error: {exc.strerror or exc} ({exc.filename or ''})", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        args._interrupted = True
        print("prctl: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - a runtime failure is one line, never a traceback
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        print(f"prctl: error: runtime failure: {type(exc).__name__}: {msg[:300]}", file=sys.stderr)
        return EXIT_FAILURE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
