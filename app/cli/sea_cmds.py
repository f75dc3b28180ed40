"""Commands on seas and onset: exceedance, detect, detect-eval."""

from __future__ import annotations

import sys

from prctl.errors import PrctlError

from .common import (
    EXIT_FAILURE,
    EXIT_OK,
    EXIT_PARTIAL,
    figure_formats,
    out_dir,
    paper_only,
    progress_for,
    scheduler_check,
    ship_model,
)

__all__ = ["cmd_detect", "cmd_detect_eval", "cmd_exceedance", "cmd_polar", "cmd_roll_decay"]


def cmd_detect(args) -> int:
    from dataclasses import replace

    from prctl.analysis.detection import MonitorConfig
    from prctl.analysis.monitor_eval import check_series, run_detect

    if args.ship is not None:
        raise PrctlError("--ship does not apply to prctl detect: the monitor reads a measured record, not a model")

    formats = figure_formats(args.format)
    cfg = replace(MonitorConfig(), p_false_alarm=args.p_false_alarm, reference=args.reference)
    check_series(args.series, cfg)  # every check of the input before any output
    out = out_dir(args.out)
    s = run_detect(args.series, out, config=cfg, formats=formats)
    fa = s["first_alarm_s"]
    first = "no alarm" if fa is None else f"first alarm (combined) at t = {fa:g} s"
    print(f"detect: {s['samples']} samples at {s['sample_rate_hz']:g} Hz, {first}, {s['alarms']} alarms in all "
          f"-> {out / 'alarms.csv'}")
    return EXIT_OK


def cmd_detect_eval(args) -> int:
    from prctl.analysis.monitor_eval import evaluate_monitor

    paper_only(args, "detect-eval (its records are simulated at the experiments' conditions)")
    formats = figure_formats(args.format)
    out = out_dir(args.out)
    r = evaluate_monitor(out, progress=progress_for(args, "detect-eval"), formats=formats)
    row = r["summary"]["table"][-1]
    lead = row["median_lead_5deg_s"]
    print(f"detect-eval: {row['detected_before_5deg']}/{row['resonant']} resonant records alarmed before 5 deg "
          f"(median lead {'-' if lead is None else f'{lead:.0f} s'}), {row['non_resonant_silent']}/"
          f"{row['non_resonant']} non-resonant records silent -> {out / 'detect_eval_summary.csv'}")
    return EXIT_OK


def cmd_exceedance(args) -> int:
    from ..exceedance import exceedance_points

    scheduler_check(args)
    if args.model == "hull":
        return _exceedance_hull(args)
    if args.band is None:
        from prctl.seas import spectra as seas
        J = seas.Jonswap(args.Hs[0], args.Tp[0], args.gamma)
        r = ship_model(args).coefficients.range
        frac = J.energy_between(r.omega_min, r.omega_max) / J.m0
        raise PrctlError(f"{100 * (1 - frac):.0f} % of the spectrum's energy (Hs={args.Hs[0]:g} m, Tp={args.Tp[0]:g} s)"
                         f" lies outside the coefficients' band [{r.omega_min}, {r.omega_max}] rad/s: choose "
                         f"--band truncate (drop it) or --band extrapolate (clamped coefficients, flagged)")
    fixed = {"gamma": args.gamma, "hours": args.hours, "realisations": args.realisations,
             "components": args.components, "band": args.band, "seed": args.seed}
    if args.ship is not None:
        fixed["ship"] = args.ship
    if args.h is not None:
        fixed["h"] = args.h
    pts = exceedance_points({"Hs": args.Hs, "Tp": args.Tp, "U": args.U}, fixed, extrapolate=args.extrapolate)
    out = out_dir(args.out)

    def energy(ok):
        bf = sorted({round(float(r["band_energy_fraction"]), 3) for r in ok})
        return f"band energy fraction {', '.join(f'{v:.3f}' for v in bf)} ({args.band})"

    return _exceedance_run(args, pts, out, family="3rd-order", label="exceedance", energy=energy)


def _exceedance_hull(args) -> int:
    """``prctl exceedance --model hull``: the same study and seeds on the hull model of a hull ship; every option
    checked (and the points validated on the model) before any compile or output."""
    from prctl.hull.ship import hull_model_ship

    from ..exceedance import exceedance_points

    if args.band is not None:
        raise PrctlError("--band does not apply to --model hull: every component is modelled (no band)")
    hs = hull_model_ship(getattr(args, "ship", None), bem=True)  # a tables ship, no BEM: one line
    h = 0.5 if args.h is None else args.h
    fixed = {"gamma": args.gamma, "hours": args.hours, "realisations": args.realisations,
             "components": args.components, "seed": args.seed, "h": h, "model": "hull", "ship": hs.ship.name}
    pts = exceedance_points({"Hs": args.Hs, "Tp": args.Tp, "U": args.U}, fixed, extrapolate=args.extrapolate,
                            model="hull")
    out = out_dir(args.out)
    print(f"exceedance: {hs.ship.name}, {len(pts)} points x {args.realisations} realisations x {args.hours:g} h on the "
          f"hull model (RK4 h = {h:g} s)", file=sys.stderr)

    def energy(ok):
        bf = sorted({round(float(r["bem_grid_energy_fraction"]), 4) for r in ok})
        return (f"energy inside the BEM grid {', '.join(f'{v:.4f}' for v in bf)} (no band: every component "
                "modelled)")

    return _exceedance_run(args, pts, out, family="hull", label="exceedance (hull model)", energy=energy)


def _exceedance_run(args, pts: list[dict], out, *, family: str, label: str, energy) -> int:
    """The part both ``prctl exceedance`` paths share, once their points are checked and ``out`` exists: the run
    (resumable; Ctrl-C keeps the finished points, exit 130), the figures in ``--format``, the convergence study of the
    point with P(> 10 deg) nearest 0.5 (``--convergence``), the summary line (``energy(ok_rows)`` says how much of
    the sea the model covered) and the exit code (0 all points, 3 some failed, 1 all failed)."""
    from ..exceedance import run_exceedance, spec_from_point, write_convergence

    formats = figure_formats(args.format)
    try:
        rows = run_exceedance(pts, out, extrapolate=args.extrapolate, workers=args.workers or 1,
                              scheduler=args.scheduler, resume=not args.restart,
                              progress=progress_for(args, "exceedance"), model=family, formats=formats)
    except KeyboardInterrupt:
        print(f"prctl: interrupted; finished points are in {out / 'exceedance.csv'}; rerun to resume", file=sys.stderr)
        return 130
    ok = [r for r in rows if r.get("status") == "ok"]
    if args.convergence and ok:
        best = min(ok, key=lambda r: abs(float(r["p_exceed_10deg"]) - 0.5))
        p = {k: v for k, v in pts[int(best["point"])].items() if k != "point"}
        write_convergence(spec_from_point(p), out, model=ship_model(args, family=family),
                          extrapolate=args.extrapolate, formats=formats)
    err = len(rows) - len(ok)
    print(f"{label}: {len(rows)} points x {args.realisations} realisations x {args.hours:g} h, {err} failed; "
          f"{energy(ok)} -> {out / 'exceedance.csv'}")
    return EXIT_OK if err == 0 else (EXIT_FAILURE if err == len(rows) else EXIT_PARTIAL)


def cmd_roll_decay(args) -> int:
    from prctl.analysis.roll_decay import (
        G_M_S2,
        analyse_roll_decay,
        read_decay_record,
        ship_roll_properties,
        write_roll_decay,
    )

    given = [f"--{n.replace('_', '-')}" for n in ("mass_kg", "gm_m", "inertia_kg_m2") if getattr(args, n) is not None]
    if args.ship is not None and given:
        raise PrctlError(f"--ship gives the ship's I, C and radiation damping: do not also give {', '.join(given)}")
    if (args.mass_kg is None) != (args.gm_m is None):
        raise PrctlError("--mass-kg and --gm-m go together (the restoring C = m g GM)")
    if args.inertia_kg_m2 is not None and args.mass_kg is None:
        raise PrctlError("--inertia-kg-m2 needs the restoring too: give --mass-kg and --gm-m")
    formats = figure_formats(args.format)
    rec = read_decay_record(args.record)  # every check of the input before any output
    props = ship_roll_properties(args.ship) if args.ship is not None else None
    kw = {"min_amplitude_deg": args.min_amplitude_deg}
    if props is not None:
        kw.update(C44_N_m_rad=props["C44_N_m_rad"], inertia_kg_m2=props["inertia_kg_m2"],
                  B44_radiation_N_m_s=props["B44_radiation_N_m_s"], ship=props["ship"])
    elif args.mass_kg is not None:
        kw.update(C44_N_m_rad=args.mass_kg * G_M_S2 * args.gm_m, inertia_kg_m2=args.inertia_kg_m2)
    res = analyse_roll_decay(rec, **kw)
    out = out_dir(args.out)
    write_roll_decay(rec, res, out, ship_properties=props, formats=formats)
    lo, hi = res.amplitude_range_deg
    r2 = "-" if res.r_squared is None else f"{res.r_squared:.4f}"
    print(f"roll-decay: {res.peak_time_s.size} peaks, T = {res.period_s:.3f} s (omega_d = {res.omega_d_rad_s:.4f} "
          f"rad/s); zeta_eq = {res.zeta_linear:.4g} + {res.zeta_quadratic_per_rad:.4g} phi_a[rad] (R^2 {r2}), "
          f"valid for roll amplitudes {lo:.1f}-{hi:.1f} deg -> {out / 'roll_decay.json'}")
    if res.ship_toml is None:
        print("roll-decay: dimensional B44 needs the restoring C and the inertia I: give --mass-kg and --gm-m "
              "(and --inertia-kg-m2), or --ship")
    else:
        print(f"roll-decay: B44 = {res.B44_linear_N_m_s:.4g} N m s (total linear), B44q = "
              f"{res.B44_quadratic_N_m_s2:.4g} N m s^2; ship.toml lines:")
        print(res.ship_toml)
    for w in res.warnings:
        print(f"roll-decay: warning: {w}")
    return EXIT_OK


def _at(text: str) -> tuple[float, float]:
    try:
        U, c = (float(v) for v in text.split(","))
    except ValueError:
        raise PrctlError(f"--at must be SPEED,HEADING (e.g. 5,180), got {text!r}") from None
    if not (U >= 0 and 0 <= c <= 360):
        raise PrctlError(f"--at: speed must be >= 0 m/s and heading in [0, 360] deg, got {text!r}")
    return U, c


_POLAR_DEFAULTS = {"gamma": 3.3, "hours": 1.0, "realisations": 20, "threshold_deg": 20.0, "seed": 1, "components": 40,
                   "h": 0.5, "format": "png"}


def _guidance_options(args) -> dict | None:
    """``--at`` and its metric (None without --at; the metric's options without --at are an error)."""
    from prctl.plant.polar_map import DEFAULT_HEADING_SCALE_DEG, DEFAULT_MAX_RISK, DEFAULT_SPEED_SCALE_M_S

    given = [o for o, v in (("--max-risk", args.max_risk), ("--speed-scale-m-s", args.speed_scale_m_s),
                            ("--heading-scale-deg", args.heading_scale_deg)) if v is not None]
    if args.at is None:
        if given:
            raise PrctlError(f"{', '.join(given)} applies with --at only")
        return None
    U, c = _at(args.at)
    risk = DEFAULT_MAX_RISK if args.max_risk is None else args.max_risk
    if not 0 <= risk < 1:
        raise PrctlError(f"--max-risk must lie in [0, 1), got {risk}")
    return {"at": (U, c), "max_risk": risk,
            "speed_scale_m_s": DEFAULT_SPEED_SCALE_M_S if args.speed_scale_m_s is None else args.speed_scale_m_s,
            "heading_scale_deg": DEFAULT_HEADING_SCALE_DEG if args.heading_scale_deg is None else
            args.heading_scale_deg}


def _print_guidance(pmap, g: dict, out) -> None:
    """guidance.json and the guidance line(s) of ``prctl polar --at``."""
    import json

    adv = pmap.nearest_safe(*g["at"], max_risk=g["max_risk"], speed_scale_m_s=g["speed_scale_m_s"],
                            heading_scale_deg=g["heading_scale_deg"])
    d = adv.as_dict()
    (out / "guidance.json").write_text(json.dumps(d, indent=2))
    U, c = g["at"]
    pct = f"{100 * pmap.confidence:g} %"
    here = adv.at_cell
    if here is not None:
        own = "" if here["distance"] == 0 else \
            f" (its nearest cell {here['speed_m_s']:g} m/s, {here['heading_deg']:g} deg)"
        print(f"polar: at {U:g} m/s, heading {c:g} deg{own}: risk {here['p_exceed']:.2f}, {pct} interval "
              f"[{here['p_low']:.2f}, {here['p_high']:.2f}]")
    if adv.outside:
        parts = [f"speed {v:+g} m/s" if k == "speed_m_s" else f"heading {v:+g} deg (folded to 0-180)"
                 for k, v in adv.outside.items()]
        print(f"polar: warning: the present point lies outside the map's grid by {', '.join(parts)}")
    if adv.safe is None:
        print(f"polar: no safe cell (p_high <= {g['max_risk']:g}): {adv.reason}")
        return
    s_, ch = adv.safe, adv.change
    alt = "" if not adv.alternatives else "; equally near: " + ", ".join(
        f"{a['speed_m_s']:g} m/s {a['heading_deg']:g} deg" for a in adv.alternatives)
    print(f"polar: nearest safe (p_high <= {g['max_risk']:g}; 1 m/s ~ "
          f"{g['heading_scale_deg'] / g['speed_scale_m_s']:g} deg): {s_['speed_m_s']:g} m/s, heading "
          f"{s_['heading_deg']:g} deg (change {ch['speed_m_s']:+g} m/s, heading {ch['turn_deg']:+g} deg; risk "
          f"{s_['p_exceed']:.2f}, {pct} interval [{s_['p_low']:.2f}, {s_['p_high']:.2f}]){alt} -> "
          f"{out / 'guidance.json'}")


def _polar_from_map(args, g: dict | None) -> int:
    """``prctl polar --map PATH --at U,CHI``: the guidance of a computed map, no simulation."""
    from prctl.plant.polar_map import read_polar_map

    if g is None:
        raise PrctlError("--map needs --at SPEED,HEADING (the map itself is already computed)")
    run_opts = [f"--{k.replace('_', '-')}" for k in ("speeds", "headings", "hours", "realisations", "seed",
                                                     "components", "h", "format", "workers", "scheduler")
                if getattr(args, k) is not None] + (["--restart"] if args.restart else [])
    if run_opts:
        raise PrctlError(f"{', '.join(run_opts)} {'does' if len(run_opts) == 1 else 'do'} not apply to --map: the "
                         "map is already computed")
    pmap = read_polar_map(args.map)
    if getattr(args, "ship", None) is not None:
        from prctl.model.ships import load_ship

        pmap.check_ship(load_ship(args.ship).name)
    for opt, v, m in (("--Hs", args.Hs, pmap.Hs_m), ("--Tp", args.Tp, pmap.Tp_s), ("--gamma", args.gamma, pmap.gamma),
                      ("--threshold-deg", args.threshold_deg, pmap.threshold_deg)):
        if v is not None and abs(v - m) > 1e-9 * max(1.0, abs(m)):
            raise PrctlError(f"{opt} {v:g} is not the map's ({m:g}, {pmap.source})")
    out = out_dir(args.out)
    print(f"polar: map {pmap.source}: {pmap.ship} ({pmap.model} model), JONSWAP Hs {pmap.Hs_m:g} m, Tp "
          f"{pmap.Tp_s:g} s, gamma {pmap.gamma:g}; P(roll > {pmap.threshold_deg:g} deg) in {pmap.hours:g} h, "
          f"{pmap.realisations} realisations per cell")
    _print_guidance(pmap, g, out)
    return EXIT_OK


def cmd_polar(args) -> int:
    """``prctl polar``: the polar map of P(roll > threshold) of a hull ship (:mod:`prctl.analysis.polar`); with
    ``--map`` the guidance of a computed map only."""
    g = _guidance_options(args)
    if args.map is not None:
        return _polar_from_map(args, g)
    missing = [o for o, v in (("--Hs", args.Hs), ("--Tp", args.Tp), ("--speeds", args.speeds),
                              ("--headings", args.headings)) if v is None]
    if missing:
        raise PrctlError(f"prctl polar needs {', '.join(missing)} (or --map PATH with --at for a computed map)")
    for k, v in _POLAR_DEFAULTS.items():
        if getattr(args, k) is None:
            setattr(args, k, v)
    from prctl.analysis.polar import PolarSpec, polar_map, write_polar
    from prctl.hull.ship import hull_model_ship

    scheduler_check(args)
    hs = hull_model_ship(getattr(args, "ship", None))
    formats = figure_formats(args.format)
    spec = PolarSpec(ship=hs.ship.name, Hs=args.Hs, Tp=args.Tp, gamma=args.gamma,
                     speeds_m_s=tuple(float(v) for v in args.speeds),
                     headings_deg=tuple(float(v) for v in args.headings),
                     hours=args.hours, realisations=args.realisations, threshold_deg=args.threshold_deg,
                     seed=args.seed, n_components=args.components, h=args.h)
    model = ship_model(args, family="hull")  # its errors before --out exists
    spec.validate(model)
    cells = len(spec.speeds_m_s) * len(spec.headings_deg)
    out = out_dir(args.out)
    sched = args.scheduler if args.scheduler is not None else ("serial" if args.workers is None else None)
    # a compile in this process says so itself (prctl._runtime.cache.notice); worker processes have no notices
    workers = "" if sched == "serial" else " (on a first run each worker compiles the simulators once: a few " \
        "minutes; cached afterwards)"
    print(f"polar: {hs.ship.name}, {cells} cells x {spec.realisations} realisations x {spec.hours:g} h on the hull "
          f"model{workers}", file=sys.stderr)
    try:
        res = polar_map(model, spec, out, workers=args.workers, scheduler=sched, resume=not args.restart,
                        progress=progress_for(args, "polar"))
    except KeyboardInterrupt:
        print(f"prctl: interrupted; finished cells are in {out / 'cells.csv'}; rerun to resume", file=sys.stderr)
        return 130
    extra = {}
    if model.any_heading:
        from prctl.hull.timedomain import sway_yaw_neglect

        neg = sway_yaw_neglect(hs, model)
        extra["sway_yaw_neglect"] = {
            "what": "linear zero-speed roll response at omega_0 of the 3-DOF model over the 5-DOF one (sway and "
                    "yaw included), per BEM heading",
            "headings_deg": [float(v) for v in neg["headings_deg"]],
            "ratio_at_omega_0": [None if v != v else float(v) for v in neg["at_omega_0"]],
            "assumptions": neg["assumptions"]}
    write_polar(res, out, formats=formats, extra=extra)
    ok = [r for r in res.rows if r["status"] == "ok"]
    worst = max(ok, key=lambda r: r["p_exceed"]) if ok else None
    line = (f"; highest risk {worst['p_exceed']:.2f} [{worst['p_low']:.2f}, {worst['p_high']:.2f}] at "
            f"{worst['speed_m_s']:g} m/s, heading {worst['heading_deg']:g} deg") if worst else ""
    print(f"polar: {len(ok)} of {len(res.rows)} cells, P(roll > {spec.threshold_deg:g} deg) in {spec.hours:g} h"
          f"{line} -> {out / 'polar.csv'}")
    if g is not None:
        _print_guidance(res.to_map(source=str(out / "polar.nc")), g, out)
    n_err = len(res.rows) - len(ok)
    return EXIT_OK if n_err == 0 else (EXIT_FAILURE if not ok else EXIT_PARTIAL)
