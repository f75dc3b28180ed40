"""Commands on closed loops: mpc (regular waves and seas), mpc-compare, mpc-robust, supervise."""

from __future__ import annotations

import sys

import numpy as np

from prctl.errors import PrctlError
from prctl.model.conditions import resolve_condition

from .common import (
    DEFAULT_PHI0_DEG,
    EXIT_FAILURE,
    EXIT_OK,
    EXIT_PARTIAL,
    breaking_check,
    condition_options,
    figure_formats,
    mpc_checks,
    out_dir,
    paper_only,
    progress_for,
    scheduler_check,
    ship_model,
    whole_steps,
)

__all__ = ["cmd_mpc_sea", "cmd_mpc", "cmd_mpc_compare", "cmd_mpc_robust", "cmd_supervise"]


def _hull_plant_checks(args, actuator: str) -> bool:
    """``--model hull``: the hull plant's own checks before any build (a ship with a hull and BEM radiation, an
    actuator the hull plant has, no mismatch draws, no tank experiments); whether the plant is the hull model."""
    if getattr(args, "model", "3rd-order") != "hull":
        return False
    from prctl.hull.ship import hull_model_ship
    from prctl.plant.hull_plant import HULL_PLANT_KINDS

    hull_model_ship(getattr(args, "ship", None), bem=True)  # a tables ship, no BEM: one line
    if actuator not in HULL_PLANT_KINDS:
        raise PrctlError(f"--model hull: the hull plant takes --actuator tank, utank or speed, not {actuator!r} (a "
                         "heading change turns the wave across the hull, not modelled in a closed loop)")
    if getattr(args, "mismatch", "none") != "none":
        raise PrctlError("--mismatch does not apply to --model hull: the plant is the ship's own hull model (no factor "
                         "draws)")
    if getattr(args, "exp", None) is not None:
        raise PrctlError("--model hull runs a given condition (--omega/--U/--A-w), not --exp (the tank experiments "
                         "are the paper ship's)")
    return True


def _hull_speed_check(args, U: float):
    """The hull model of ``--ship`` (built: seconds, no compile) with the ordered speed inside its viscous damping
    table."""
    hull = ship_model(args, family="hull")
    hull.damping_at(U)
    return hull


def _polar_kwargs(args) -> dict:
    """The supervisor's polar-map settings of ``args`` (SuperviseSpec's keywords)."""
    return {"polar_map": args.polar_map, "polar_max_risk": args.polar_max_risk,
            "polar_speed_scale_m_s": args.polar_speed_scale_m_s,
            "polar_heading_scale_deg": args.polar_heading_scale_deg, "polar_sea_tolerance": args.polar_sea_tolerance}


def _no_polar_options(args) -> None:
    """The polar-map options outside a supervised sea run: ignored, so an error."""
    given = [f"--{k.replace('_', '-')}" for k, v in _polar_kwargs(args).items() if v is not None]
    if given or args.controller == "polar":
        raise PrctlError(f"{', '.join(given) or '--controller polar'} belong(s) to the supervisor's polar map: "
                         "--sea jonswap --supervised only")


def cmd_mpc_sea(args) -> int:
    """``prctl mpc --sea jonswap --supervised``: one realisation, uncontrolled and supervised."""
    from ..supervise import SuperviseSpec, supervise_realisation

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
        raise PrctlError("--supervised needs a controller to engage (nmpc, lqr, rule or polar)")
    hull = _hull_plant_checks(args, args.actuator)
    if hull and args.band is not None:
        raise PrctlError("--band does not apply to --model hull: the hull plant models every component (no band)")
    whole_steps("--t-final", args.t_final, 1.0)
    spec = SuperviseSpec(Hs=args.Hs, Tp=args.Tp, U=args.U, gamma=args.gamma,
                         band=None if hull else (args.band or "extrapolate"), model=args.model,
                         actuator=args.actuator, controller=args.controller, realisations=1,
                         hours=args.t_final / 3600.0, seed=args.seed, components=args.components,
                         feedback=args.feedback, noise=args.noise,
                         phi0_deg=DEFAULT_PHI0_DEG if args.phi0_deg is None else args.phi0_deg,
                         compiled=not args.no_compile, ship=args.ship, guidance=args.guidance,
                         **_polar_kwargs(args))  # the polar map's checks too, before any work
    ship_model(args).coefficients.check_speed(spec.U, extrapolate=False)
    if hull:
        _hull_speed_check(args, spec.U)
    out = out_dir(args.out)
    row = supervise_realisation(spec, 0, out=out, progress=progress_for(args, "mpc"),
                                formats=figure_formats(args.format))
    print(f"supervised {spec.controller} {spec.actuator} in JONSWAP Hs {spec.Hs:g} m, Tp {spec.Tp:g} s "
          f"[output feedback unless --feedback state: {spec.feedback}; plant {spec.model} model, controller 3rd-order "
          f"model]: max roll {row['max_roll_supervised_deg']:.2f} "
          f"deg (uncontrolled {row['max_roll_uncontrolled_deg']:.2f}), {row['engagements']} engagement(s), "
          f"{row['time_engaged_s']:.0f} s engaged -> {out}")
    from prctl.model.third_order import damping_line, damping_of

    print(damping_line(damping_of(ship_model(args))))
    return EXIT_OK


def cmd_mpc(args) -> int:
    from prctl.mpc.studies import run_scenario, scenario

    if args.sea == "jonswap":
        return cmd_mpc_sea(args)
    if args.supervised or any(v is not None for v in (args.Hs, args.Tp)):
        raise PrctlError("--supervised, --Hs and --Tp need --sea jonswap")
    _no_polar_options(args)
    # the options' own checks before the model is built (a first run computes its coefficients: a minute)
    condition_options(args)
    if args.exp is None:
        breaking_check(args.A_w, args.omega)
    from prctl.plant.actuated_ship import ACTUATOR_KINDS

    if args.controller == "lqr" and not ACTUATOR_KINDS[args.actuator].tank:
        raise PrctlError(f"the LQR baseline is for the tank actuators, not {args.actuator!r}")
    if args.controller == "rule" and not ACTUATOR_KINDS[args.actuator].speed:
        raise PrctlError(f"the speed-change rule needs a speed actuator, not {args.actuator!r}")
    on_hull = _hull_plant_checks(args, args.actuator)
    if ACTUATOR_KINDS[args.actuator].speed and args.U is not None:  # before any build: the NMPC keeps U inside the
        from prctl.model.ships import load_ship  # actuator's range, so a start outside it makes every solve fail
        from prctl.plant.actuators import actuator_spec

        ship = load_ship(getattr(args, "ship", None))
        sp = actuator_spec(ship).get("speed") or {}
        lo, hi = sp.get("U_min"), sp.get("U_max")
        if lo is not None and hi is not None and not lo - 1e-9 <= args.U <= hi + 1e-9:
            raise PrctlError(f"--U {args.U:g} m/s lies outside the speed actuator's range {lo:g}-{hi:g} m/s of "
                             f"{ship.name} (ship.toml [actuators] speed_min_m_s, speed_max_m_s): the speed NMPC "
                             "keeps the speed inside it, so no order from a start outside it is feasible")
    model = ship_model(args)
    cond = resolve_condition(model, exp=args.exp, omega=args.omega, U=args.U, A_w=args.A_w, z0=args.z0,
                             phi0=None if args.phi0_deg is None else np.radians(args.phi0_deg))
    t_engage = mpc_checks(args, [args.actuator], model)
    hull = _hull_speed_check(args, cond.U) if on_hull else None
    out = out_dir(args.out)
    sc = scenario(model, cond, mode=args.mode, t_final=args.t_final, t_engage=t_engage, feedback=args.feedback,
                  noise=args.noise, mismatch=args.mismatch, seed=args.seed)
    s = run_scenario(sc, args.actuator, controller=args.controller, model=model, compiled=not args.no_compile,
                     guidance=args.guidance, out=out, progress=progress_for(args, "mpc"), hull=hull,
                     formats=figure_formats(args.format))
    st = s.get("solve_time_ms", {})
    flag = " (coefficients EXTRAPOLATED: speed outside the tables)" if s["extrapolated"] else ""
    label = "STATE FEEDBACK (reads the plant's exact state and wave)" if s["feedback"] == "state" else (
        f"output feedback, noise {s['noise']}")
    guid = f"; {s['guidance']} guidance" if s.get("guidance") else ""
    models = f"; plant {s['plant_model']} model, controller {s['controller_model']} model" if hull else ""
    print(f"{s['controller']} {s['actuator']} {s['mode']} [{label}; mismatch {s['mismatch']['profile']}{guid}"
          f"{models}]: "
          f"max roll {s['max_roll_deg']:.2f} deg "
          f"(uncontrolled {s['uncontrolled_max_roll_deg']:.2f}), "
          f"final amplitude {s['final_roll_amplitude_deg']:.2f} deg,"
          f" failures {s['failures']}" + (f", solve median {st['median']:.1f} ms" if st else "") + f"{flag} -> {out}")
    from prctl.model.third_order import damping_line

    print(damping_line(s["damping"]))
    for n in s["actuator_hardware"].get("notes", []):
        print(f"note: {n}")
    if s.get("guidance_failed"):
        print(f"prctl: warning: the {s['guidance']} guidance failed: the NMPC ends worse than uncontrolled "
              f"({s['guidance_check']}); summary status partial", file=sys.stderr)
        return EXIT_PARTIAL
    return EXIT_OK


def _study_checks(args, command: str):
    """The paper's ship, its experiments and the closed-loop options of a study command: (model, t_engage)."""
    paper_only(args, f"{command} (its scenarios are the tank experiments)")
    model = ship_model(args)
    for e in args.exps or ():
        model.condition(e)
    return model, mpc_checks(args, args.actuators, model)


def cmd_mpc_compare(args) -> int:
    from prctl.mpc.studies import CompareSpec, compare_controllers

    model, t_engage = _study_checks(args, "mpc-compare")
    out = out_dir(args.out)
    spec = CompareSpec(actuators=tuple(args.actuators), exps=None if args.exps is None else tuple(args.exps),
                       mode=args.mode, t_final=args.t_final, t_engage=t_engage, feedback=args.feedback,
                       noise=args.noise, guidance=args.guidance)
    rows = compare_controllers(spec, out, compiled=not args.no_compile, model=model,
                               progress=progress_for(args, "mpc-compare"))
    bad = [r for r in rows if r.get("plant_status") not in ("ok",)]
    print(f"{len(rows)} closed loops ({len(bad)} capsized) -> {out / 'compare.md'}")
    return EXIT_OK


def cmd_mpc_robust(args) -> int:
    from prctl.mpc.studies import RobustSpec, robust_study

    model, t_engage = _study_checks(args, "mpc-robust")
    scheduler_check(args)
    if args.mismatch == "calibrated":
        from prctl.mpc.mismatch import calibrated_replicates

        calibrated_replicates()  # the replicates exist and are valid before any run
    out = out_dir(args.out)
    spec = RobustSpec(actuators=tuple(args.actuators), exps=None if args.exps is None else tuple(args.exps),
                      draws=args.draws, seed=args.seed, mismatch=args.mismatch, mode=args.mode, t_final=args.t_final,
                      t_engage=t_engage, guidance=args.guidance)
    res = robust_study(spec, out, workers=args.workers, scheduler=args.scheduler, compiled=not args.no_compile,
                       model=model, resume=not args.restart, progress=progress_for(args, "mpc-robust"))
    print(open(out / "robust.md").read().rstrip())
    n, err = len(res["rows"]), res["errors"]
    print(f"mpc-robust: {n} runs, {err} failed -> {out / 'robust.md'}")
    return EXIT_OK if err == 0 else (EXIT_FAILURE if err == n else EXIT_PARTIAL)


def cmd_supervise(args) -> int:
    from ..supervise import SuperviseSpec, supervise_study

    scheduler_check(args)
    hull = _hull_plant_checks(args, args.actuator)
    if hull and args.band is not None:
        raise PrctlError("--band does not apply to --model hull: the hull plant models every component (no band)")
    spec = SuperviseSpec(Hs=args.Hs, Tp=args.Tp, U=args.U, gamma=args.gamma,
                         band=None if hull else (args.band or "extrapolate"), model=args.model, actuator=args.actuator,
                         controller=args.controller, realisations=args.realisations, hours=args.hours, seed=args.seed,
                         components=args.components, feedback=args.feedback, noise=args.noise, quiet_s=args.quiet_s,
                         quiet_roll_deg=args.quiet_roll_deg, engage_roll_deg=args.engage_roll_deg,
                         alarm_min_roll_deg=args.alarm_min_roll_deg,
                         phi0_deg=args.phi0_deg, compiled=not args.no_compile, ship=args.ship, alarm=args.alarm,
                         guidance=args.guidance, **_polar_kwargs(args))  # the polar map's checks too
    ship_model(args).coefficients.check_speed(spec.U, extrapolate=False)
    if hull:
        _hull_speed_check(args, spec.U)
    out = out_dir(args.out)
    s = supervise_study(spec, out, workers=args.workers, scheduler=args.scheduler, resume=not args.restart,
                        progress=progress_for(args, "supervise"))
    lv = ", ".join(f">{a:g} deg {_f3(u)} -> {_f3(v)}" for a, u, v in zip(s["levels_deg"], s["p_uncontrolled"],
                                                                           s["p_supervised"], strict=True))
    print(f"supervise {spec.actuator}/{spec.controller} (plant {spec.model} model, controller 3rd-order model), "
          f"Hs {spec.Hs:g} m, Tp {spec.Tp:g} s, U {spec.U:g} m/s, "
          f"{s['realisations']} x {spec.hours:g} h: P(max roll) uncontrolled -> supervised: {lv}; "
          f"{_f2(s['engagements_per_hour'])} engagements/h, {_f2(s['false_engagements_per_hour'])} false/h "
          f"-> {out / 'summary.json'}")
    if "polar_guidance" in s:
        _print_polar_guidance(s["polar_guidance"])
    if s["errors"]:
        return EXIT_FAILURE if s["errors"] == spec.realisations else EXIT_PARTIAL
    return EXIT_OK


def _f2(v) -> str:
    return "-" if v is None else f"{v:.2f}"


def _f3(v) -> str:
    return "-" if v is None else f"{v:.3f}"


def _print_polar_guidance(g: dict) -> None:
    """The polar map's advice at the ordered point, what was actuated, and the map beside the study."""
    a = g["advice_at_ordered_point"]
    here, safe, ch = a["at_cell"], a["safe"], a["change"]
    risk = "no computed cell" if here is None else (
        f"the map's risk is {here['p_exceed']:.2f} [{here['p_low']:.2f}, {here['p_high']:.2f}] (its cell "
        f"{here['speed_m_s']:g} m/s, {here['heading_deg']:g} deg)")
    line = (f"supervise: polar map ({g['map']['source']}): at the ordered {a['at']['speed_m_s']:g} m/s, heading "
            f"{a['at']['heading_deg']:g} deg {risk}; ")
    if safe is None:
        line += f"no safe cell (p_high <= {g['max_risk']:g}): {a['reason']}"
    else:
        line += (f"advised {safe['speed_m_s']:g} m/s, heading {safe['heading_deg']:g} deg (change "
                 f"{ch['speed_m_s']:+g} m/s, heading {ch['turn_deg']:+g} deg; risk {safe['p_exceed']:.2f} "
                 f"[{safe['p_low']:.2f}, {safe['p_high']:.2f}])")
    print(line + f"; issued {g['advisories']} time(s) (once per engagement)")
    act = g.get("speed_orders_m_s")
    print("supervise: heading: advice only (the plant holds its heading); speed: " + (
        f"actuated, ordered {', '.join(f'{v:g}' for v in act) or 'nothing (no safe speed in range)'} m/s"
        if act is not None else "advice only"))
