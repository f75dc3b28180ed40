"""Commands on studies, ships and the installation: report, sweep, ship, export-fmu, cache."""

from __future__ import annotations

import sys
from pathlib import Path

from prctl.errors import PrctlError

from .common import (
    EXIT_FAILURE,
    EXIT_OK,
    EXIT_PARTIAL,
    figure_formats,
    out_dir,
    progress_for,
    scheduler_check,
    ship_model,
)

__all__ = ["cmd_report", "cmd_sweep", "cmd_ship", "cmd_export_fmu", "cmd_cache"]


def cmd_report(args) -> int:
    from ..report import build_report, load_study

    if args.ship is not None:
        raise PrctlError("--ship does not apply to prctl report: name the ship in the study file ([hull] ship = ...)")
    load_study(args.study)  # a bad study file is an error before any work
    out = out_dir(args.out)
    res = build_report(args.study, out, progress=progress_for(args, "report"))
    failed = [k for k, v in res["sections"].items() if v["error"]]
    n = len(res["sections"])
    print(f"report with {n} sections" + (f" ({', '.join(failed)} FAILED, see the report)"
          if failed else "") + f" -> {Path(args.out) / 'report.html'}")
    print(f"sections: {n - len(failed)} ok, {len(failed)} failed")
    return EXIT_OK if not failed else (EXIT_FAILURE if len(failed) == n else EXIT_PARTIAL)


def cmd_sweep(args) -> int:
    from ..sweep import SweepSpec, run_sweep

    scheduler_check(args)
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
    out = out_dir(args.out)
    try:
        rows = run_sweep(spec, out, workers=args.workers, scheduler=args.scheduler, resume=not args.restart,
                         progress=progress_for(args, "sweep"))
    except KeyboardInterrupt:
        print(f"prctl: interrupted; finished points are in {out / 'points.csv'}; rerun to resume", file=sys.stderr)
        return 130
    err = sum(r["status"] == "error" for r in rows)
    print(f"sweep: {len(rows)} points, {err} failed -> {out / 'points.csv'}")
    return EXIT_OK if err == 0 else (EXIT_FAILURE if err == len(rows) else EXIT_PARTIAL)


def cmd_ship(args) -> int:
    from prctl.hull.ship import HullShip
    from prctl.model.ships import load_ship

    from ..ship import check_ship_options, write_ship

    s = load_ship(args.ship)
    if s.is_paper:
        raise PrctlError(f"ship {s.name!r} is the paper's tables; 'prctl ship' computes a hull (try --ship s175)")
    hs = HullShip(s)
    formats = figure_formats(args.format)
    check_ship_options(hs, args.action, omega=args.omega, U=args.U, heel_max_deg=args.heel_max_deg,
                       heel_step_deg=args.heel_step_deg, wavelength_m=args.wavelength_m, height_m=args.height_m,
                       extrapolate=args.extrapolate, formats=formats)
    _ = hs.equilibrium  # the hull, the loading condition and GM_t > 0 are checked before any output
    out = out_dir(args.out)
    msg = write_ship(hs, args.action, out, omega=args.omega, U=args.U, heel_max_deg=args.heel_max_deg,
                     heel_step_deg=args.heel_step_deg, wavelength_m=args.wavelength_m, height_m=args.height_m,
                     n_crest=args.crest_positions, extrapolate=args.extrapolate, formats=formats)
    print(msg)
    return EXIT_OK


def cmd_export_fmu(args) -> int:
    from prctl.plant.fmu import export_fmu, fmi3_headers

    if not str(args.out).endswith(".fmu"):
        raise PrctlError(f"--out must name the .fmu file to write, got {args.out!r}")
    fmi3_headers()  # fmpy's FMI 3 headers present: checked before any work
    out_dir(str(Path(args.out).parent))  # the folder of the .fmu exists and is writable
    model = ship_model(args)
    plant = None
    if args.actuator != "none":
        from prctl.plant.actuated_ship import ControlledShip

        plant = ControlledShip(model, args.actuator)
    p = export_fmu(model, args.out, fmi=args.fmi, kind=args.kind, plant=plant)
    r = model.coefficients.range
    print(f"{model.ship}: FMI 3.0 model-exchange FMU (omega in [{r.omega_min:g}, {r.omega_max:g}] rad/s, U in "
          f"[{r.U_min:g}, {r.U_max:g}] m/s) -> {p}")
    return EXIT_OK


def cmd_cache(args) -> int:
    from prctl._runtime.cache import compile_cache

    c = compile_cache()
    if args.action == "clear":
        n = c.clear()
        print(f"removed {n} compiled objects from {c.info().directory}")
        return EXIT_OK
    i = c.info()
    print(f"compile cache: {i.directory}\n  {i.entries} compiled objects, {i.size_bytes / 1e6:.1f} MB\n"
          f"  compiler: {i.compiler or 'none (interpreted CasADi VM; PRCTL_NO_JIT or no C compiler)'}")
    return EXIT_OK
