"""Commands on the ship's model: validate, calibrate, simulate, modes, chart, stability, bifurcation, basin."""

from __future__ import annotations

import json
import sys

import numpy as np

from prctl.errors import PrctlError
from prctl.model.conditions import resolve_condition
from prctl.model.linearisation import natural_modes
from prctl.model.third_order import damping_line, damping_of
from prctl.seas.waves import HEAD_SEA_RANGE, TESTED_A_W_MAX, heading_offset
from prctl.simulation.simulator import simulate

from ..progress import Progress
from .common import (
    DEFAULT_PHI0_DEG,
    EXIT_OK,
    SEA_ONLY,
    breaking_check,
    condition_from_args,
    condition_options,
    figure_formats,
    no_figures_check,
    out_dir,
    paper_only,
    progress_for,
    sea_run_from_args,
    ship_model,
    whole_steps,
)

__all__ = ["cmd_validate", "cmd_calibrate", "cmd_simulate", "cmd_large_roll", "bifurcation_specs", "cmd_bifurcation",
           "cmd_basin", "cmd_modes", "cmd_chart", "cmd_stability"]


def cmd_validate(args) -> int:
    from prctl.analysis.validation import run_validation, write_validation

    formats = figure_formats(args.format)
    whole_steps("--t-final", args.t_final, args.h)
    if args.model == "hull":
        if args.format is not None:
            raise PrctlError("--format applies to the 3rd-order validation's figures; --model hull writes tables "
                             "only")
        return _validate_hull(args)
    no_figures_check(args, formats)
    for opt, given in (("--exp", args.exp is not None), ("--no-calibrated", args.no_calibrated)):
        if given:
            raise PrctlError(f"{opt} applies to --model hull only (the 3rd-order validation runs all 22 tests)")
    paper_only(args, "validate")
    out = out_dir(args.out)
    model = ship_model(args)
    res = run_validation(model, t_final=args.t_final, h=args.h, adaptive=not args.no_adaptive,
                         resonance_deg=args.resonance_deg)
    write_validation(res, out, figures=not args.no_figures, formats=formats)
    c = res.confusion
    print(f"{model.ship}: validated 22 experiments: {c['true_positive']} TP, {c['false_positive']} FP, "
          f"{c['true_negative']} TN, {c['false_negative']} FN -> {out / 'validation.csv'}")
    return EXIT_OK


def _validate_hull(args) -> int:
    """``prctl validate --model hull --against tank``: the tank tests judge the hull model of a hull ship with the
    paper's particulars (:func:`prctl.analysis.tank_judge.judge_hull_model`); every check before any compile."""
    from prctl.analysis.tank_judge import check_paper_ship, check_tests, judge_hull_model, write_tank_judge
    from prctl.hull.ship import hull_model_ship

    hull = hull_model_ship(getattr(args, "ship", None))  # a tables ship: one-line error
    check_paper_ship(hull)  # another ship than the paper's: the tank tests are not its own
    if args.exp is not None:
        check_tests(args.exp)
    hull.require_bem()
    out = out_dir(args.out)

    def progress(text):
        print(f"validate: {text}", file=sys.stderr, flush=True)

    refs = ("paper",) if args.no_calibrated else ("paper", "calibrated")
    res = judge_hull_model(hull.ship.folder, exps=args.exp, t_final=args.t_final, h=args.h,
                           resonance_deg=args.resonance_deg, references=refs, progress=progress)
    write_tank_judge(res, out)
    for m in res.models:
        c = res.scores(m)
        print(f"{m}: mean |error| {c['mean_abs_error_pct']:.1f} % over {c['resonant_tests']} resonant tests, "
              f"{c['true_positives']} TP, {c['false_positives']} FP, {c['true_negatives']} TN, "
              f"{c['false_negatives']} FN")
    print(f"{res.ship} (hull model) against the tank: -> {out / 'tank_summary.json'}")
    return EXIT_OK


def cmd_calibrate(args) -> int:
    from prctl.analysis.calibration import (
        DEFAULT_BOUNDS,
        DEFAULT_CANDIDATES,
        CalibrationSettings,
        calibrate,
        check_folds,
        write_calibration,
    )

    paper_only(args, "calibrate")
    formats = figure_formats(args.format)
    no_figures_check(args, formats)
    bounds = dict(DEFAULT_BOUNDS)
    candidates = tuple(tuple(c) for c in (args.candidate or DEFAULT_CANDIDATES))
    fitted = dict.fromkeys([*args.factors, *(q for c in candidates if args.nested_folds for q in c)])
    for item in args.bound or ():
        name, _, rng = item.partition("=")
        lo, _, hi = rng.partition(":")
        try:
            bounds[name] = (float(lo), float(hi))
        except ValueError:
            raise PrctlError(f"--bound {item!r}: expected NAME=LOWER:UPPER, e.g. B44=0.2:2") from None
        if name not in fitted:
            raise PrctlError(f"--bound {name}: {name} is not one of the fitted --factors ({', '.join(args.factors)})"
                             " or of the nested CV's --candidate sets")
    settings = CalibrationSettings(factors=tuple(args.factors), bounds=bounds, margin=args.margin,
                                   samples=args.samples, starts=args.starts, generations=args.generations,
                                   bootstrap=args.bootstrap, seed=args.seed, seeds=args.seeds,
                                   nested_folds=args.nested_folds, inner_folds=args.inner_folds,
                                   candidates=candidates)
    model = ship_model(args)
    if not model.is_nominal:
        raise PrctlError(f"ship {model.ship!r} is already calibrated; calibrate the paper's tables (container-2007)")
    check_folds(settings, len(model.require_experiments("calibrate")))
    out = out_dir(args.out)
    progress = None if args.quiet else (lambda text: print(f"calibrate: {text}", file=sys.stderr, flush=True))
    res = calibrate(model, settings, progress=progress)
    write_calibration(res, out, ship_name=args.name, figures=not args.no_figures, formats=formats)
    sc = dict(res.scores, **({"nested_cv": res.nested} if res.nested is not None else {}))
    line = "; ".join(f"{k}: {v['mean_abs_error_pct']:.1f} % mean |error|, {v['false_positives']} FP, "
                     f"{v['false_negatives']} FN" for k, v in sc.items())
    if "nested_cv" in res.paired:
        line += f"; paired against the paper's model: Wilcoxon p = {res.paired['nested_cv']['p_value']:.3g}"
    print(f"calibrated {', '.join(f'{k} x {v:.3f}' for k, v in res.fit.factors.items())} ({line}) -> "
          f"{out / 'summary.json'}")
    return EXIT_OK


def cmd_simulate(args) -> int:
    from prctl.analysis.plots import plot_time_series
    from prctl.seas import spectra as seas

    formats = figure_formats(args.format)
    whole_steps("--t-final", args.t_final, args.h)
    if args.model == "hull":
        return _simulate_hull(args, formats)
    model = ship_model(args)
    if args.sea == "regular":
        given = [f"--{n.replace('_', '-')}" for n in SEA_ONLY if getattr(args, n) is not None]
        if given:
            raise PrctlError(f"{', '.join(given)} describe an irregular sea: add --sea jonswap|pm|components")
        cond = condition_from_args(args, model)
        run = None
    else:
        if args.method != "rk4":
            raise PrctlError(f"--sea {args.sea} runs with the fixed-step RK4 only (--method rk4)")
        run = sea_run_from_args(args, model)
    out = out_dir(args.out)
    if run is None:
        res = simulate(model, cond, t_final=args.t_final, h=args.h, method=args.method,
                       extrapolate=args.extrapolate, capsize_deg=args.capsize_deg)
        sea = seas.regular(cond.A_w, cond.omega, band="extrapolate" if res.extrapolated else None,
                           table=model.coefficients.range if not res.extrapolated else None)
        sea_d = {**sea.to_dict(), "band_energy_fraction": 0.0 if res.extrapolated else 1.0,
                 "extrapolated": bool(res.extrapolated)}
    else:
        from prctl.simulation.sea_runs import simulate_sea

        res = simulate_sea(model, run, t_final=args.t_final, h=args.h, extrapolate=args.extrapolate,
                           capsize_deg=args.capsize_deg)
        cond = res.condition
        sea_d = run.sea.to_dict()
    res.to_csv(out / "simulation.csv")
    plot_time_series(res, out / "simulation.png", title=f"{cond.label}", formats=formats)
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
        "ship_notes": list(model.source.notes), "damping": damping_of(model),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    flag = " (coefficients EXTRAPOLATED, clamped to the table edge)" if res.extrapolated else ""
    print(f"{model.ship}: {res.status}: max roll {summary['max_roll_deg']:.2f} deg, {res.message}{flag} -> {out}")
    print(damping_line(summary["damping"]))
    for n in notes:
        print(f"note: {n}")
    return EXIT_OK


#: ``prctl simulate --model hull`` compiles its RK4 batch from this many steps on (fewer: CasADi's virtual machine,
#: the same arithmetic): the S175's batch takes gcc 5-10 s and runs interpreted at 2.8 ms a step (regular wave,
#: measured 2026-12-18), so the compile pays off from about 3000 steps
HULL_COMPILE_MIN_STEPS = 3000


def _simulate_hull(args, formats: tuple) -> int:
    """``prctl simulate --model hull``: every check before the model is built, then one run."""
    from prctl.analysis.plots import plot_time_series
    from prctl.hull.ship import hull_model_ship
    from prctl.model.third_order import Condition
    from prctl.seas import spectra as seas
    from prctl.simulation.hull_sea import simulate_hull_sea

    hull = hull_model_ship(getattr(args, "ship", None))
    ship = hull.ship
    if args.exp is not None:
        raise PrctlError("--model hull runs a given condition (--omega/--U/--A-w or a sea), not --exp")
    if not 0.0 <= args.chi_deg <= 360.0:
        raise PrctlError(f"--chi-deg must lie in [0, 360] deg, got {args.chi_deg:g}")
    if args.band is not None:
        raise PrctlError("--band does not apply to --model hull: every component is modelled (no band)")
    if args.method != "rk4":
        raise PrctlError("--model hull runs with the fixed-step RK4 (--method rk4)")
    if args.U is None or args.U < 0:
        raise PrctlError("--model hull needs --U >= 0 (ship speed [m/s])")
    phi0 = np.radians(DEFAULT_PHI0_DEG if args.phi0_deg is None else args.phi0_deg)
    if args.sea == "regular":
        given = [f"--{n.replace('_', '-')}" for n in SEA_ONLY if getattr(args, n) is not None]
        if given:
            raise PrctlError(f"{', '.join(given)} describe an irregular sea: add --sea jonswap|pm|components")
        if args.omega is None or args.A_w is None or len(args.omega) != 1 or len(args.A_w) != 1:
            raise PrctlError("a regular wave needs one --omega [rad/s] and one --A-w [m]")
        breaking_check(args.A_w[0], args.omega[0])
        cond = Condition(omega=args.omega[0], U=args.U, A_w=args.A_w[0], z0=args.z0 or 0.0, phi0=phi0,
                         chi=np.radians(args.chi_deg), label="custom")
        run = None
        if abs(np.sin(cond.chi)) > 1e-12:  # across the hull: a sea of one component (the same wave)
            from prctl.simulation.sea_runs import SeaRun

            run = SeaRun(sea=seas.regular(cond.A_w, cond.omega), U=cond.U, chi=cond.chi, phi0=phi0, z0=cond.z0)
    else:
        run = sea_run_from_args(args, None)  # the hull model needs no coefficient band
    model = ship_model(args, family="hull")  # seconds (sections, Cummins fit, Ikeda); its errors before --out exists
    model.check_heading(np.radians(args.chi_deg))
    out = out_dir(args.out)
    # a short run is interpreted: compiling the hull model's batch (gcc 5-10 s) pays off only beyond ~3000 steps
    # (interpreted 2.8 ms a step on the S175, measured; the same arithmetic either way)
    compiled = round(args.t_final / args.h) >= HULL_COMPILE_MIN_STEPS
    if run is None:
        res = simulate(model, cond, t_final=args.t_final, h=args.h, extrapolate=args.extrapolate,
                       capsize_deg=args.capsize_deg, compiled=compiled)
        sea_d = seas.regular(cond.A_w, cond.omega).to_dict()
        bem_fraction = 1.0 if model.data.omega_bem[0] <= cond.omega <= model.data.omega_bem[-1] else 0.0
    else:
        res = simulate_hull_sea(model, run, t_final=args.t_final, h=args.h, extrapolate=args.extrapolate,
                                capsize_deg=args.capsize_deg, compiled=compiled)
        sea_d = run.sea.to_dict()
        bem_fraction = res.condition.extras["bem_grid_energy_fraction"]
        if args.sea != "regular":  # a regular wave across the hull keeps its own condition (A_w, not Hs/2)
            cond = res.condition
    res.to_csv(out / "simulation.csv")
    plot_time_series(res, out / "simulation.png", title=f"{ship.name}, hull model, {cond.label}", formats=formats)
    notes = []
    if bem_fraction < 1.0:
        notes.append(f"{100 * (1 - bem_fraction):.2f} % of the wave energy lies outside the BEM grid "
                     f"{model.data.omega_bem[0]:g}-{model.data.omega_bem[-1]:g} rad/s: its diffraction follows the "
                     "stated asymptotics (restoring, Froude-Krylov and radiation need no grid)")
    if res.extrapolated:
        notes.append(f"U = {cond.U:g} m/s is outside the viscous damping table "
                     f"{model.data.damping_U[0]:g}-{model.data.damping_U[-1]:g} m/s (clamped)")
    if run is None and cond.A_w > TESTED_A_W_MAX:
        notes.append(f"A_w = {cond.A_w:g} m is above the tank tests' largest amplitude ({TESTED_A_W_MAX} m)")
    w0 = model.roll_natural_frequency()
    summary = {
        "ship": model.ship, "model": "hull",
        "condition": {"omega_rad_s": cond.omega, "U_m_s": cond.U, "A_w_m": cond.A_w,
                      "chi_deg": float(args.chi_deg),
                      "omega_e_rad_s": cond.omega_e, "z0_m": cond.z0, "phi0_deg": float(np.degrees(cond.phi0))},
        "sea": sea_d, "band_energy_fraction": float(sea_d["band_energy_fraction"]),
        "bem_grid_energy_fraction": bem_fraction, "n_components": sea_d["n_components"],
        "omega_0_rad_s": w0, "tuning": cond.omega_e / w0, "h_s": args.h,
        "method": res.method, "status": res.status, "message": res.message, "t_event_s": res.t_event,
        "extrapolated": bool(res.extrapolated),
        "max_roll_deg": float(np.degrees(res.max_abs("phi"))), "max_heave_m": res.max_abs("z"),
        "max_pitch_deg": float(np.degrees(res.max_abs("theta"))), "notes": notes,
        "ship_notes": list(model.notes), "damping": hull.damping_summary(),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(f"{model.ship} (hull model): {res.status}: max roll {summary['max_roll_deg']:.2f} deg, {res.message} "
          f"-> {out}")
    print(damping_line(summary["damping"]))
    for n in notes:
        print(f"note: {n}")
    return EXIT_OK


def cmd_large_roll(args) -> int:
    """``prctl large-roll``: both model families of a hull ship on a tuning x amplitude grid."""
    from prctl.analysis.large_roll import large_roll_comparison, write_large_roll
    from prctl.hull.ship import hull_model_ship

    ship = hull_model_ship(getattr(args, "ship", None)).ship
    formats = figure_formats(args.format)
    whole_steps("--t-final", args.t_final, args.h)
    if not args.settle_s < args.t_final:
        raise PrctlError("--settle-s must be shorter than --t-final")
    if any(t <= 0 for t in args.tunings) or any(a < 0 for a in args.A_w):
        raise PrctlError("--tunings must be positive and --A-w non-negative")
    if args.onset_A_w is not None and (not args.onset_A_w or any(a <= 0 for a in args.onset_A_w)):
        raise PrctlError("--onset-A-w values must be positive")
    L = args.wavelength_m or float(ship.particulars["L_pp_m"])
    for a in args.A_w:
        breaking_check(a, float(np.sqrt(2 * np.pi * ship.g / L)))
    sea_opts = {"--Tp": args.Tp, "--U-sea": args.U_sea, "--realisations": args.realisations, "--hours": args.hours}
    if args.Hs is not None:
        missing = [k for k, v in sea_opts.items() if v is None]
        if missing:
            raise PrctlError(f"--Hs needs {', '.join(missing)}")
        if any(v <= 0 for v in args.Hs):
            raise PrctlError("--Hs values must be positive")
        whole_steps("--hours", args.hours * 3600.0, args.h)
    elif any(v is not None for v in sea_opts.values()):
        raise PrctlError(f"{', '.join(k for k, v in sea_opts.items() if v is not None)} describe the seas of --Hs")
    hull = ship_model(args, family="hull")  # seconds; its errors before --out exists
    third = ship_model(args)
    out = out_dir(args.out)
    res = large_roll_comparison(third, hull, tunings=args.tunings,
                                amplitudes=args.A_w, wavelength_m=L, t_final=args.t_final, settle_s=args.settle_s,
                                h=args.h, phi0_deg=args.phi0_deg)
    write_large_roll(res, out, formats=formats)
    print(f"{ship.name}: steady roll [deg], lambda = {L:g} m, rows tuning (hull model), columns A_w "
          f"{', '.join(f'{a:g} m' for a in res.A_w_m)}")
    for i, t in enumerate(res.tuning):
        cells = "  ".join(f"{res.roll_deg['3rd-order'][i, j]:5.1f} / {res.roll_deg['hull'][i, j]:5.1f}"
                          for j in range(res.A_w_m.size))
        print(f"  {t:5.3f} (U {res.U_m_s[i]:5.2f} m/s): {cells}   (3rd-order / hull)")
    if args.onset_A_w is not None:
        from prctl._runtime.formats import write_csv
        from prctl.analysis.large_roll import onset_comparison

        print("Floquet onset of both models (the hull model's orbit from rest, then the roll monodromy)",
              file=sys.stderr)
        rows = onset_comparison(third, hull, tunings=args.tunings,
                                amplitudes=args.onset_A_w, wavelength_m=L)
        write_csv(out / "onset.csv", rows, ["model", "tuning_hull", "U_m_s", "A_w_m", "exponent_1_s", "unstable",
                                            "onset_A_w_m"])
        seen = {}
        for r in rows:
            seen.setdefault((r["model"], r["tuning_hull"]), r["onset_A_w_m"])
        for t in args.tunings:
            print(f"  onset A_w at tuning {t:.3f}: 3rd-order {seen['3rd-order', t]:.2f} m, hull model "
                  f"{seen['hull', t]:.2f} m (nan: stable on the whole grid)")
    if args.Hs is not None:
        from prctl.analysis.large_roll import exceedance_comparison, write_exceedance_comparison

        print(f"Monte Carlo: {args.realisations} realisations x {args.hours:g} h per sea state and model",
              file=sys.stderr)
        rows = exceedance_comparison(third, hull, Hs=args.Hs, Tp=args.Tp,
                                     U=args.U_sea, realisations=args.realisations, duration=args.hours * 3600.0,
                                     seed=args.seed, h=args.h)
        write_exceedance_comparison(rows, out, {"ship": ship.name, "Hs_m": args.Hs, "Tp_s": args.Tp,
                                                "U_m_s": args.U_sea, "realisations": args.realisations,
                                                "hours": args.hours, "seed": args.seed, "h_s": args.h,
                                                "gamma": 3.3, "components": 40, "interval": "Clopper-Pearson 95 %",
                                                "3rd-order": "every component, coefficients clamped at the table "
                                                             "edge outside them (band extrapolate)"})
        for r in rows:
            print(f"  Hs {r['Hs_m']:g} m, P(roll > {r['level_deg']:g} deg) {r['model']:9s}: {r['p_exceed']:.3f} "
                  f"({r['p_low']:.3f}-{r['p_high']:.3f}), median max roll {r['median_max_roll_deg']:.1f} deg")
    print(f"-> {out}")
    return EXIT_OK


def bifurcation_specs(args, model):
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


_HULL_SWEEP_OPTIONS = ("n_lam", "periods", "n_steps", "bisections")


def _bifurcation_hull(args, formats: tuple) -> int:
    """``prctl bifurcation --model hull``: brute-force up/down sweeps of the hull model (and with ``--compare`` the
    3rd-order model at the same conditions); every check before any compile."""
    from prctl.analysis.bifurcation import BifurcationSpec
    from prctl.analysis.charts import ChartSpec, tuning_to_condition
    from prctl.analysis.hysteresis import (
        SweepSettings,
        hull_sweep_defaults,
        resolve_sweep_spec,
        sweep_diagram,
        write_sweep_diagrams,
    )
    from prctl.hull.ship import hull_model_ship

    hs = hull_model_ship(getattr(args, "ship", None))
    if args.extrapolate:
        raise PrctlError("--extrapolate does not apply to --model hull (its BEM grid and damping table bound it)")
    hs.require_bem()
    d = SweepSettings()
    st = SweepSettings(**{k: (getattr(d, k) if getattr(args, k) is None else getattr(args, k))
                          for k in _HULL_SWEEP_OPTIONS})
    try:
        st.check()
    except PrctlError as exc:
        raise PrctlError(f"--model hull: {exc}") from None
    for A in args.A_w:
        if not (np.isfinite(A) and A > 0):
            raise PrctlError(f"--A-w must be positive, got {A:g}")
    model = ship_model(args, family="hull")
    specs = []
    for A in args.A_w:
        lo, hi = args.lam_min, args.lam_max
        if args.sweep != "A_w" and (args.tuning_min is not None or args.tuning_max is not None):
            if lo is not None or hi is not None:
                raise PrctlError("give --tuning-min/--tuning-max or --lam-min/--lam-max, not both")
            fixed = hull_sweep_defaults(model, BifurcationSpec(sweep=args.sweep, A_w=A, fixed=args.fixed))[0]
            cs = ChartSpec(sweep=args.sweep, fixed=fixed)
            conv = [None if t is None else tuning_to_condition(model, cs, t, A)
                    for t in (args.tuning_min, args.tuning_max)]
            lo, hi = ((None if c is None else (c.U if args.sweep == "U" else c.omega)) for c in conv)
        specs.append(resolve_sweep_spec(model, BifurcationSpec(sweep=args.sweep, A_w=A, fixed=args.fixed,
                                                               fixed2=args.fixed_U, lam_min=lo, lam_max=hi)))
        if args.sweep == "A_w":
            break
    third = None
    if args.compare:
        third = ship_model(args)
        for sp in specs:  # the same conditions inside the 3rd-order model's tables
            sp.resolved(third)
    out = out_dir(args.out)
    results = []
    for sp in specs:
        for m in (model, third):
            if m is None:
                continue
            results.append(sweep_diagram(m, sp, st, progress=progress_for(args, f"sweep {m.family} A_w {sp.A_w:g}")))
    s = write_sweep_diagrams(results, out, formats=formats)
    if not args.no_continuation:
        _continue_hull(args, results, out, s, st, {"hull": model, "3rd-order": third})
    print(f"bifurcation ({s['method'].split(':')[0]})")
    for f, r in zip(s["families"], results, strict=True):
        bands = ", ".join(f"{a:.3f}-{b:.3f}" for a, b in f["bistable_tuning"]) or "-"
        caps = [c for c in r.capture_deg[r.bistable_mask()] if np.isfinite(c)]
        cap = f"{min(caps):.1f}-{max(caps):.1f} deg" if caps else "-"
        a_txt = "swept" if r.spec.sweep == "A_w" else f"{r.spec.A_w:g} m"
        print(f"  {r.model:9s} A_w = {a_txt}: bistable tuning {bands}; capture amplitude {cap}; largest roll "
              f"{np.nanmax(np.r_[r.up_roll_deg, r.down_roll_deg]):.1f} deg")
    for f in s.get("continuation", []):
        print(f"  continuation ({f['model']}, A_w = {f['A_w_m']:g} m, full state, difference shooting): "
              f"{f.get('note') or ''}flips {', '.join(f'{v:.4f}' for v in f['flips_tuning']) or '-'}; folds "
              f"{', '.join(f'{v:.4f} ({a:.1f} deg)' for v, a in f['folds']) or '-'}; bistable "
              f"{', '.join(f'{a:.4f}-{b:.4f}' for a, b in f['bistable_tuning']) or '-'}")
    print(f"-> {out / 'branches.csv'}")
    return EXIT_OK


def _continue_hull(args, results, out, summary, st, models) -> None:
    """The full-state continuation of each family's roll orbit from its up sweep's largest settled orbit
    (:func:`prctl.analysis.hull_orbits.continue_full_state`): continuation.csv and the summary's
    ``continuation``."""
    from prctl._runtime.formats import write_csv
    from prctl.analysis.hull_orbits import CONTINUATION_COLUMNS, continuation_rows, continue_full_state

    rows, fams = [], []
    for k, r in enumerate(results):
        info = {"family": k + 1, "model": r.model, "A_w_m": r.spec.A_w if r.spec.sweep != "A_w" else None,
                "flips_tuning": [], "folds": [], "bistable_tuning": [], "note": None}
        i = int(np.nanargmax(r.up_roll_deg))
        if not r.up_roll_deg[i] >= st.level_deg:
            info["note"] = "no large orbit on the up sweep to start from; "
            fams.append(info)
            continue
        if progress_for(args, "continuation") is not None:
            print(f"[continuation] {r.model}, family {k + 1}: from the up sweep's {r.up_roll_deg[i]:.1f} deg orbit",
                  file=sys.stderr, flush=True)
        try:
            hb = continue_full_state(models[r.model], r.spec, r.up_x[i], float(r.lam[i]), n_steps=st.n_steps,
                                     n_grid=st.n_lam)
        except PrctlError as exc:  # the settled state is no periodic orbit (quasi-periodic, chaotic): said so
            info["note"] = f"no continuation ({exc}); "
            fams.append(info)
            continue
        rows += continuation_rows(hb, family=k + 1, model=r.model, omega_0=r.omega_0)
        def tu(lam, hb=hb, w=r.omega_0):
            return float(hb.spec.condition(float(lam)).omega_e / w)

        br = hb.branches[0]
        info.update(flips_tuning=[tu(v) for v in hb.flips],
                    folds=[[tu(br.points[j].lam), float(np.degrees(br.points[j].amplitude[1]))] for j in br.folds],
                    bistable_tuning=[[tu(a), tu(b)] for a, b in hb.bistable], branch_end=br.end,
                    largest_residual=float(max(q.residual for q in br.points)), settings=hb.settings)
        fams.append(info)
    write_csv(out / "continuation.csv", rows, CONTINUATION_COLUMNS)
    summary["continuation"] = fams
    summary["continuation_method"] = ("pseudo-arclength continuation of the period-2T orbit on the full state "
                                      "(radiation states included) with central-difference Jacobians of the RK4 map")
    (out / "summary.json").write_text(json.dumps(summary, indent=2))


def cmd_bifurcation(args) -> int:
    from prctl.analysis.bifurcation import write_bifurcation

    formats = figure_formats(args.format)
    if args.model == "hull":
        return _bifurcation_hull(args, formats)
    given = [f"--{k.replace('_', '-')}" for k in _HULL_SWEEP_OPTIONS if getattr(args, k) is not None]
    given += ["--compare"] if args.compare else []
    given += ["--no-continuation"] if args.no_continuation else []
    if given:
        raise PrctlError(f"{', '.join(given)} apply to --model hull (the 3rd-order model's diagram is a continuation)")
    model = ship_model(args)
    specs = bifurcation_specs(args, model)
    out = out_dir(args.out)
    s = write_bifurcation(model, specs, out, progress=progress_for(args, "bifurcation"), formats=formats)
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


def _basin_hull(args, formats: tuple) -> int:
    """``prctl basin --model hull``: a given head-sea condition of a hull ship; every check before the compile."""
    from prctl.analysis.bifurcation import basin, write_basin
    from prctl.analysis.hull_chart import check_inside
    from prctl.hull.ship import hull_model_ship
    from prctl.model.third_order import Condition

    hs = hull_model_ship(getattr(args, "ship", None))
    if args.exp is not None:
        raise PrctlError("--model hull runs a given condition (--omega/--U/--A-w), not --exp")
    condition_options(args)
    if args.U < 0 or args.omega <= 0 or args.A_w < 0:
        raise PrctlError("--model hull needs --omega > 0, --U >= 0 and --A-w >= 0")
    breaking_check(args.A_w, args.omega)
    hs.require_bem()
    h = 0.5 if args.h is None else args.h
    whole_steps("--t-final", args.t_final, h)
    if not args.phi0_max_deg > 0 or not args.phidot0_max_deg_s > 0:
        raise PrctlError("--phi0-max-deg and --phidot0-max-deg-s must be positive")
    model = ship_model(args, family="hull")
    cond = Condition(omega=args.omega, U=args.U, A_w=args.A_w, label="custom")
    if not args.extrapolate:
        check_inside(model, [cond])
    model.parameters_many([cond], extrapolate=args.extrapolate)  # the speed against the damping table
    out = out_dir(args.out)
    b = basin(model, cond, phi0_deg=np.linspace(0, args.phi0_max_deg, args.n), t_final=args.t_final,
              phidot0_deg_s=np.linspace(-args.phidot0_max_deg_s, args.phidot0_max_deg_s, args.n),
              extrapolate=args.extrapolate, h=h, capsize_deg=60.0 if args.capsize_deg is None else args.capsize_deg)
    write_basin(b, out, formats=formats)
    s = b.smallest_resonant_phi0_deg
    print(f"basin (hull model, tuning {b.tuning:.3f}): {100 * b.resonant_fraction:.1f} % of the starts end in "
          f"parametric roll; smallest resonant phi0 (phidot0 = 0): {'none' if s is None else f'{s:g} deg'} -> "
          f"{out / 'basin.csv'}")
    return EXIT_OK


def cmd_basin(args) -> int:
    from prctl.analysis.bifurcation import basin, write_basin

    formats = figure_formats(args.format)
    if args.model == "hull":
        return _basin_hull(args, formats)
    if args.capsize_deg is not None:
        raise PrctlError("--capsize-deg applies to --model hull (the 3rd-order basin runs without a capsize stop)")
    model = ship_model(args)
    condition_options(args)
    if args.exp is None:
        breaking_check(args.A_w, args.omega)
    cond = resolve_condition(model, exp=args.exp, omega=args.omega, U=args.U, A_w=args.A_w,
                             extrapolate=args.extrapolate)
    h = 1.0 if args.h is None else args.h
    whole_steps("--t-final", args.t_final, h)
    if not args.phi0_max_deg > 0 or not args.phidot0_max_deg_s > 0:
        raise PrctlError("--phi0-max-deg and --phidot0-max-deg-s must be positive")
    out = out_dir(args.out)
    b = basin(model, cond, phi0_deg=np.linspace(0, args.phi0_max_deg, args.n), t_final=args.t_final,
              phidot0_deg_s=np.linspace(-args.phidot0_max_deg_s, args.phidot0_max_deg_s, args.n),
              extrapolate=args.extrapolate, h=h)
    write_basin(b, out, formats=formats)
    s = b.smallest_resonant_phi0_deg
    print(f"basin: {100 * b.resonant_fraction:.1f} % of the starts end in parametric roll; smallest resonant "
          f"phi0 (phidot0 = 0): {'none' if s is None else f'{s:g} deg'} -> {out / 'basin.csv'}")
    return EXIT_OK


def cmd_modes(args) -> int:
    model = ship_model(args)
    if args.omega is None or args.U is None:
        om0, U0 = model.coefficients.centre
        args.omega, args.U = (om0 if args.omega is None else args.omega), (U0 if args.U is None else args.U)
    model.coefficients.check(args.omega, args.U, extrapolate=args.extrapolate)
    out = out_dir(args.out) if args.out is not None else None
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


def _onset_text(s: dict) -> str:
    """The lowest onset of a chart summary with its units: the amplitude, the wave height, the speed or period."""
    if s["min_onset_A_w"] is None:
        return "no onset on the grid"
    where = (f" at {s['min_onset_speed_kn']:.1f} kn" if "min_onset_speed_kn" in s
             else f" at T_w = {s['min_onset_wave_period_s']:.2f} s" if "min_onset_wave_period_s" in s else "")
    return f"lowest onset A_w = {s['min_onset_A_w']:.3f} m (wave height {s['min_onset_wave_height_m']:.2f} m{where})"


def _chart_hull(args, spec, formats) -> int:
    """``prctl chart --model hull``: the hull model's Floquet chart (every option checked before the model)."""
    from prctl.analysis.hull_chart import resolve_hull_chart, write_hull_chart
    from prctl.hull.ship import hull_model_ship

    if not args.no_amplitude:
        raise PrctlError("the hull model's chart is the Floquet chart only (its amplitude map would take hours): "
                         "add --no-amplitude, and simulate the points that matter with prctl simulate --model hull")
    if args.tank != "none":
        raise PrctlError("--tank passive charts the 3rd-order model with the U-tank; not with --model hull")
    if args.extrapolate:
        raise PrctlError("--extrapolate does not apply to the hull model's chart (its BEM grid and damping table "
                         "bound it)")
    if args.restart:
        raise PrctlError("the hull model's chart is not resumable yet: --restart does not apply")
    hull_model_ship(getattr(args, "ship", None))  # a hull ship, before its model is built
    model = ship_model(args, family="hull")
    resolve_hull_chart(model, spec)  # the line inside the model's data, before --out exists
    out = out_dir(args.out)
    s = write_hull_chart(model, spec, out, n_steps=args.n_steps, formats=formats,
                         progress=None if args.quiet else Progress("chart hull floquet"))
    print(f"chart (hull model): {s['n_unstable']}/{s['n_points']} grid points unstable, {_onset_text(s)} -> {out}")
    print(damping_line(s["damping"]))
    return EXIT_OK


def cmd_chart(args) -> int:
    from prctl.analysis.charts import ChartSpec
    from prctl.analysis.stability import write_chart

    spec = ChartSpec(sweep=args.sweep, fixed=args.fixed, tuning_min=args.tuning_min, tuning_max=args.tuning_max,
                     n_tuning=args.n_tuning, A_min=args.A_min, A_max=args.A_max, n_amp=args.n_amp,
                     extrapolate=args.extrapolate)
    formats = figure_formats(args.format)
    if args.model == "hull":
        return _chart_hull(args, spec, formats)
    spec.resolved(ship_model(args))  # all checks before any work
    whole_steps("--t-final", args.t_final, 1.0)
    if args.tank == "passive":
        from prctl.analysis.tank_chart import write_tank_chart

        out = out_dir(args.out)
        s = write_tank_chart(ship_model(args), spec, out, n_steps=args.n_steps, formats=formats,
                             progress=None if args.quiet else Progress("chart tank"))
        m = s["modes_rad_s"]
        print(f"chart with a passive U-tank: {s['n_unstable_tank']}/{s['n_points']} points unstable (bare ship "
              f"{s['n_unstable_bare']}); roll-tank modes {m['omega_minus']:.4f}, {m['omega_plus']:.4f} rad/s; "
              f"{s['extrapolated_points']} points extrapolated -> {out / 'chart_tank.csv'}")
        return EXIT_OK
    out = out_dir(args.out)
    stages: dict = {}

    def prog(stage, k, n):
        stages.setdefault(stage, Progress(f"chart {stage}"))(k, n)

    try:
        s = write_chart(spec, out, model=ship_model(args), amplitude=not args.no_amplitude, resume=not args.restart,
                        t_final=args.t_final, formats=formats,
                        n_steps=args.n_steps, progress=None if args.quiet else prog)
    except KeyboardInterrupt:
        print(f"prctl: interrupted; finished rows are kept in {out / 'partial'}; rerun the same command to resume",
              file=sys.stderr)
        return 130
    flag = " (coefficients EXTRAPOLATED)" if s["extrapolated"] else ""
    print(f"chart: {s['n_unstable']}/{s['n_points']} grid points unstable, {_onset_text(s)}{flag} -> {out}")
    print(damping_line(damping_of(ship_model(args))))
    return EXIT_OK


def cmd_stability(args) -> int:
    from prctl.analysis.bifurcation import edge_table, write_rows
    from prctl.analysis.stability import floquet_cases, write_floquet_cases

    paper_only(args, "stability (its table is of the tank experiments; use 'prctl chart --ship' for a chart)")
    out = out_dir(args.out)
    rows = floquet_cases(ship_model(args), n_steps=args.n_steps)
    p = write_floquet_cases(rows, out)
    agree = sum(r["unstable"] == r["experimental_resonance"] for r in rows)
    edge = edge_table(ship_model(args), t_test=args.test_duration, n_steps=args.n_steps)
    write_rows(out / "edge_experiments.csv", edge)
    dis = [r for r in edge if not r["model_agrees_with_tank"]]
    slow = [r for r in dis if not r["grows_to_5deg_within_test"]]
    print(f"Floquet verdict agrees with the tank in {agree}/22 experiments -> {p}")
    print(f"model and tank disagree in {len(dis)} experiments; in {len(slow)} of them the roll would need longer than "
          f"{args.test_duration:g} s to grow to 5 deg -> {out / 'edge_experiments.csv'}")
    return EXIT_OK
