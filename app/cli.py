"""Command-line interface: ``prctl validate | simulate | modes``.

Each subcommand calls one library function and writes into ``--out``. Bad input ends with one readable
line on stderr and a non-zero exit code (2 for bad input, 1 for I/O failures).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from prctl.errors import PrctlError

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        self.exit(2, f"prctl: error: {message} (see 'prctl {self.prog.split()[-1]} --help')\n"
                  if " " in self.prog else f"prctl: error: {message} (see 'prctl --help')\n")


def _out_dir(path: str) -> Path:
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise PrctlError(f"--out {path} exists and is not a directory")
    p.mkdir(parents=True, exist_ok=True)
    return p


def _cmd_validate(args) -> int:
    from prctl.analysis.validation import run_validation, write_validation

    out = _out_dir(args.out)
    res = run_validation(t_final=args.t_final, h=args.h, adaptive=not args.no_adaptive,
                         resonance_deg=args.resonance_deg)
    write_validation(res, out, figures=not args.no_figures)
    c = res.confusion
    print(f"validated 22 experiments: {c['true_positive']} TP, {c['false_positive']} FP, "
          f"{c['true_negative']} TN, {c['false_negative']} FN -> {out / 'validation.csv'}")
    return 0


def _condition(args, model):
    from prctl.model import Condition

    if args.exp is not None:
        if any(v is not None for v in (args.omega, args.U, args.A_w)):
            raise PrctlError("give either --exp or --omega/--U/--A-w, not both")
        c = model.condition(args.exp)
        z0 = c.z0 if args.z0 is None else args.z0
        phi0 = c.phi0 if args.phi0_deg is None else np.radians(args.phi0_deg)
        return Condition(c.omega, c.U, c.A_w, np.radians(args.chi_deg), z0, phi0, label=c.label)
    missing = [n for n, v in (("--omega", args.omega), ("--U", args.U), ("--A-w", args.A_w)) if v is None]
    if missing:
        raise PrctlError(f"give --exp ID, or all of --omega, --U, --A-w (missing {', '.join(missing)})")
    return Condition(args.omega, args.U, args.A_w, np.radians(args.chi_deg), args.z0 or 0.0,
                     np.radians(args.phi0_deg or 0.0), label="custom")


def _cmd_simulate(args) -> int:
    from prctl.analysis.plots import plot_time_series
    from prctl.model import ShipModel
    from prctl.simulate import simulate

    model = ShipModel()
    cond = _condition(args, model)
    out = _out_dir(args.out)
    res = simulate(model, cond, t_final=args.t_final, h=args.h, method=args.method,
                   extrapolate=args.extrapolate, capsize_deg=args.capsize_deg)
    res.to_csv(out / "simulation.csv")
    plot_time_series(res, out / "simulation.png", title=f"{cond.label}")
    summary = {
        "condition": {"omega": cond.omega, "U": cond.U, "A_w": cond.A_w, "chi_deg": float(np.degrees(cond.chi)),
                      "omega_e": cond.omega_e, "z0": cond.z0, "phi0_deg": float(np.degrees(cond.phi0))},
        "tuning": cond.omega_e / model.roll_natural_frequency(cond.omega, cond.U),
        "method": res.method, "status": res.status, "message": res.message, "t_event": res.t_event,
        "extrapolated": res.extrapolated,
        "max_roll_deg": float(np.degrees(res.max_abs("phi"))), "max_heave_m": res.max_abs("z"),
        "max_pitch_deg": float(np.degrees(res.max_abs("theta"))),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    flag = " (coefficients EXTRAPOLATED, clamped to the table edge)" if res.extrapolated else ""
    print(f"{res.status}: max roll {summary['max_roll_deg']:.2f} deg, {res.message}{flag} -> {out}")
    return 0


def _cmd_modes(args) -> int:
    from prctl.linear import natural_modes
    from prctl.model import ShipModel

    modes = natural_modes(ShipModel(), args.omega, args.U, extrapolate=args.extrapolate)
    lines = ["dof,omega_n_rad_s,period_s,zeta,omega_uncoupled_rad_s"]
    print(f"calm-water natural modes (coefficients at omega={args.omega} rad/s, U={args.U} m/s):")
    for m in modes:
        print(f"  {m.dof:5s}  omega_n = {m.omega_n:.4f} rad/s  T = {m.period:6.2f} s  zeta = {m.zeta:.4f}"
              f"  (uncoupled {m.omega_uncoupled:.4f} rad/s)")
        lines.append(f"{m.dof},{m.omega_n:.6g},{m.period:.6g},{m.zeta:.6g},{m.omega_uncoupled:.6g}")
    if args.out:
        (_out_dir(args.out) / "modes.csv").write_text("\n".join(lines) + "\n")
    return 0


def _progress(stage: str, k: int, n: int) -> None:
    if k != n and k % max(1, n // 10):
        return
    print(f"\r[{stage}] {k}/{n} rows", end="\n" if k == n else "", file=sys.stderr, flush=True)


def _cmd_chart(args) -> int:
    from prctl.analysis.charts import ChartSpec
    from prctl.analysis.stability import write_chart

    spec = ChartSpec(sweep=args.sweep, fixed=args.fixed, tuning_min=args.tuning_min, tuning_max=args.tuning_max,
                     n_tuning=args.n_tuning, A_min=args.A_min, A_max=args.A_max, n_amp=args.n_amp,
                     extrapolate=args.extrapolate)
    out = _out_dir(args.out)
    try:
        s = write_chart(spec, out, amplitude=not args.no_amplitude, resume=not args.restart, t_final=args.t_final,
                        n_steps=args.n_steps, progress=None if args.quiet else _progress)
    except KeyboardInterrupt:
        print(f"prctl: interrupted; finished rows are kept in {out / 'partial'}; rerun the same command to resume",
              file=sys.stderr)
        return 130
    flag = " (coefficients EXTRAPOLATED)" if s["extrapolated"] else ""
    print(f"chart: {s['n_unstable']}/{s['n_points']} grid points unstable, lowest onset A_w = "
          f"{s['min_onset_A_w']}{flag} -> {out}")
    return 0


def _cmd_stability(args) -> int:
    from prctl.analysis.stability import floquet_cases, write_floquet_cases

    rows = floquet_cases(n_steps=args.n_steps)
    p = write_floquet_cases(rows, _out_dir(args.out))
    agree = sum(r["unstable"] == r["experimental_resonance"] for r in rows)
    print(f"Floquet verdict agrees with the tank in {agree}/22 experiments -> {p}")
    return 0


def _cmd_mpc(args) -> int:
    from prctl.mpc.scenarios import run_scenario

    out = _out_dir(args.out)
    s = run_scenario(args.exp, args.actuator, mode=args.mode, controller=args.controller, t_final=args.t_final,
                     t_engage=args.t_engage, out=out, compiled=not args.no_compile)
    st = s.get("solve_time_ms", {})
    flag = " (coefficients EXTRAPOLATED: speed outside the tables)" if s["extrapolated"] else ""
    print(f"{s['controller']} {s['actuator']} {s['mode']}: max roll {s['max_roll_deg']:.2f} deg "
          f"(uncontrolled {s['uncontrolled_max_roll_deg']:.2f}), "
          f"final amplitude {s['final_roll_amplitude_deg']:.2f} deg,"
          f" failures {s['failures']}" + (f", solve median {st['median']:.1f} ms" if st else "") + f"{flag} -> {out}")
    return 0


def _cmd_mpc_compare(args) -> int:
    from prctl.mpc.scenarios import compare_controllers

    out = _out_dir(args.out)
    exps = [int(e) for e in args.exps.split(",")] if args.exps else None
    rows = compare_controllers(out, actuators=args.actuators.split(","), exps=exps, mode=args.mode,
                               t_final=args.t_final, t_engage=args.t_engage, compiled=not args.no_compile)
    print(f"{len(rows)} closed loops -> {out / 'compare.md'}")
    return 0


def _cmd_report(args) -> int:
    from .report import build_report

    res = build_report(args.study, _out_dir(args.out))
    failed = [k for k, v in res["sections"].items() if v["error"]]
    print(f"report with {len(res['sections'])} sections" + (f" ({', '.join(failed)} FAILED, see the report)"
          if failed else "") + f" -> {Path(args.out) / 'report.html'}")
    return 1 if failed else 0


def _cmd_sweep(args) -> int:
    from .sweep import SweepSpec, run_sweep

    spec = SweepSpec.from_toml(args.study)
    out = _out_dir(args.out)
    try:
        rows = run_sweep(spec, out, workers=args.workers, scheduler=args.scheduler, resume=not args.restart,
                         progress=None if args.quiet else lambda k, n: _progress("sweep", k, n))
    except KeyboardInterrupt:
        print(f"prctl: interrupted; finished points are in {out / 'points.csv'}; rerun to resume", file=sys.stderr)
        return 130
    err = sum(r["status"] == "error" for r in rows)
    print(f"sweep: {len(rows)} points, {err} failed -> {out / 'points.csv'}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="prctl", description="Parametric roll of the Holden et al. (2007) container ship.")
    sub = p.add_subparsers(dest="cmd", required=True, parser_class=_Parser)

    v = sub.add_parser("validate", help="run the 22 ballistic experiments and write tables and figures")
    v.add_argument("--out", required=True, help="output directory")
    v.add_argument("--t-final", type=float, default=1000.0, help="duration [s] (default 1000)")
    v.add_argument("--h", type=float, default=1.0, help="RK4 step [s] (default 1, as the paper)")
    v.add_argument("--no-adaptive", action="store_true", help="skip the CVODES comparison")
    v.add_argument("--no-figures", action="store_true", help="write tables only")
    v.add_argument("--resonance-deg", type=float, default=5.0, help="resonance threshold [deg] (default 5)")
    v.set_defaults(func=_cmd_validate)

    s = sub.add_parser("simulate", help="simulate one condition (an experiment or U, omega, A_w)")
    s.add_argument("--out", required=True, help="output directory")
    s.add_argument("--exp", help="experiment id of Table 6 (e.g. 1172)")
    s.add_argument("--omega", type=float, help="wave frequency [rad/s]")
    s.add_argument("--U", type=float, help="ship speed [m/s]")
    s.add_argument("--A-w", dest="A_w", type=float, help="wave amplitude [m]")
    s.add_argument("--chi-deg", type=float, default=180.0, help="wave heading [deg] (180 = head seas)")
    s.add_argument("--z0", type=float, help="initial heave [m]")
    s.add_argument("--phi0-deg", type=float, help="initial roll [deg]")
    s.add_argument("--t-final", type=float, default=1000.0, help="duration [s]")
    s.add_argument("--h", type=float, default=1.0, help="RK4 step / output interval [s]")
    s.add_argument("--method", choices=["rk4", "cvodes"], default="rk4")
    s.add_argument("--capsize-deg", type=float, default=60.0, help="roll angle that ends the run [deg]")
    s.add_argument("--extrapolate", action="store_true",
                   help="allow conditions outside the tables (coefficients clamped to the edge, flagged)")
    s.set_defaults(func=_cmd_simulate)

    m = sub.add_parser("modes", help="print calm-water heave, roll, pitch natural frequencies and damping")
    m.add_argument("--omega", type=float, default=0.4640, help="wave frequency for the coefficients [rad/s]")
    m.add_argument("--U", type=float, default=5.4806, help="speed for the coefficients [m/s]")
    m.add_argument("--extrapolate", action="store_true")
    m.add_argument("--out", help="optional output directory for modes.csv")
    m.set_defaults(func=_cmd_modes)
    c = sub.add_parser("chart", help="Floquet stability chart over (omega_e/omega_0, A_w) and the nonlinear map")
    c.add_argument("--out", required=True, help="output directory (finished rows are kept for --resume)")
    c.add_argument("--sweep", choices=["U", "omega"], default="U",
                   help="vary the tuning by speed at fixed omega (U, default) or by wave frequency at fixed U")
    c.add_argument("--fixed", type=float, help="the fixed omega [rad/s] (sweep U) or U [m/s] (sweep omega)")
    c.add_argument("--tuning-min", type=float, help="lowest omega_e/omega_0 (default: table range)")
    c.add_argument("--tuning-max", type=float, help="highest omega_e/omega_0 (default: table range)")
    c.add_argument("--n-tuning", type=int, default=100)
    c.add_argument("--A-min", dest="A_min", type=float, default=0.0, help="lowest wave amplitude [m]")
    c.add_argument("--A-max", dest="A_max", type=float, default=4.0, help="highest wave amplitude [m]")
    c.add_argument("--n-amp", type=int, default=60)
    c.add_argument("--n-steps", type=int, default=96, help="RK4 steps per encounter period (Floquet)")
    c.add_argument("--t-final", type=float, default=1500.0, help="duration of the nonlinear runs [s]")
    c.add_argument("--no-amplitude", action="store_true", help="skip the nonlinear amplitude map")
    c.add_argument("--restart", action="store_true", help="discard finished rows instead of resuming")
    c.add_argument("--extrapolate", action="store_true", help="allow clamped coefficients outside the tables")
    c.add_argument("--quiet", action="store_true", help="no progress on stderr")
    c.set_defaults(func=_cmd_chart)

    mp = sub.add_parser("mpc", help="closed loop: NMPC (or a baseline) against the nonlinear plant")
    mp.add_argument("--out", required=True)
    mp.add_argument("--exp", required=True, help="experiment id (e.g. 1172)")
    mp.add_argument("--actuator", required=True, choices=["tank", "utank", "speed", "heading", "speed+heading"])
    mp.add_argument("--mode", choices=["prevention", "recovery"], default="prevention")
    mp.add_argument("--controller", choices=["nmpc", "lqr", "rule", "none"], default="nmpc")
    mp.add_argument("--t-final", type=float, default=800.0, help="duration [s]")
    mp.add_argument("--t-engage", type=float, default=400.0, help="recovery mode: controller switched on [s]")
    mp.add_argument("--no-compile", action="store_true", help="do not JIT-compile the NLP (slower solves)")
    mp.set_defaults(func=_cmd_mpc)

    mc = sub.add_parser("mpc-compare", help="NMPC against baselines over the resonant experiments")
    mc.add_argument("--out", required=True)
    mc.add_argument("--actuators", default="tank,speed", help="comma-separated actuators")
    mc.add_argument("--exps", help="comma-separated experiment ids (default: the 13 resonant in the tank)")
    mc.add_argument("--mode", choices=["prevention", "recovery"], default="prevention")
    mc.add_argument("--t-final", type=float, default=600.0)
    mc.add_argument("--t-engage", type=float, default=300.0)
    mc.add_argument("--no-compile", action="store_true")
    mc.set_defaults(func=_cmd_mpc_compare)

    sw = sub.add_parser("sweep", help="run a parameter sweep (TOML file) on local processes or a dask cluster")
    sw.add_argument("study", help="sweep file: evaluation = floquet|simulate|closed_loop, [grid] or points")
    sw.add_argument("--out", required=True)
    sw.add_argument("--workers", type=int, help="local worker processes (default: all cores)")
    sw.add_argument("--scheduler", help="dask.distributed scheduler address, or 'serial'")
    sw.add_argument("--restart", action="store_true", help="discard finished points instead of resuming")
    sw.add_argument("--quiet", action="store_true")
    sw.set_defaults(func=_cmd_sweep)

    rp = sub.add_parser("report", help="build an HTML + Markdown report from a TOML study file")
    rp.add_argument("study", nargs="?", help="study file (default: the paper study, reports/paper.toml)")
    rp.add_argument("--out", required=True)
    rp.set_defaults(func=_cmd_report)

    st = sub.add_parser("stability", help="Floquet verdicts for the 22 experiments (floquet_cases.csv)")
    st.add_argument("--out", required=True)
    st.add_argument("--n-steps", type=int, default=96, help="RK4 steps per encounter period")
    st.set_defaults(func=_cmd_stability)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except PrctlError as exc:
        print(f"prctl: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"prctl: error: {exc.strerror or exc} ({exc.filename or ''})", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("prctl: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
