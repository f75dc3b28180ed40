"""Shared parts of the CLI: the parser class, argument types, checks of options, the model of --ship,
output folders, progress lines and exit codes."""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
from pathlib import Path

import numpy as np

from prctl.errors import PrctlError
from prctl.model.conditions import check_breaking, check_heading, resolve_condition

from ..progress import Progress

__all__ = ["DEFAULT_PHI0_DEG", "EXIT_BAD_INPUT", "EXIT_FAILURE", "EXIT_OK", "EXIT_PARTIAL", "Parser", "SCHEDULER",
           "SEA_ONLY", "breaking_check", "condition_from_args", "condition_options", "exp_list", "figure_formats",
           "finish_builds", "finite", "float_list", "heading_check", "int_at_least", "list_of", "mpc_checks",
           "no_figures_check", "non_negative", "number_type", "out_dir", "paper_only", "positive", "positive_int",
           "progress_for", "scheduler_check", "sea_run_from_args", "ship_check", "ship_model", "whole_steps"]

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT, EXIT_PARTIAL = 0, 1, 2, 3


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        self.exit(2, f"prctl: error: {message} (see 'prctl {self.prog.split()[-1]} --help')\n"
                  if " " in self.prog else f"prctl: error: {message} (see 'prctl --help')\n")


# ---------------------------------------------------------------------- argument types (checked at parse time)
def number_type(kind, cond, what):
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


finite = number_type(float, lambda v: True, "finite")


positive = number_type(float, lambda v: v > 0, "positive")


non_negative = number_type(float, lambda v: v >= 0, "non-negative")


positive_int = number_type(int, lambda v: v >= 1, "a positive integer")


def off_or_positive(text):
    """A positive float [deg], or 0 for "off" (None)."""
    v = non_negative(text)
    return None if v == 0 else v


def float_list(text):
    items = [t.strip() for t in str(text).split(",")]
    try:
        vals = [float(t) for t in items]
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid float value in {text!r} (comma-separated numbers)") from None
    if not vals or not all(np.isfinite(v) for v in vals):
        raise argparse.ArgumentTypeError(f"must be finite numbers, got {text!r}")
    return vals


def int_at_least(n):
    return number_type(int, lambda v: v >= n, f"an integer >= {n}")


def list_of(choices, what):
    def parse(text):
        items = [t.strip() for t in text.split(",") if t.strip()]
        bad = [t for t in items if t not in choices]
        if not items or bad:
            raise argparse.ArgumentTypeError(f"unknown {what} {', '.join(bad) or repr(text)}; "
                                              f"choose from {', '.join(choices)}")
        return items

    return parse


def exp_list(text):
    try:
        items = [int(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"experiment ids must be integers, got {text!r}") from None
    if not items:
        raise argparse.ArgumentTypeError("give at least one experiment id")
    return items


def out_dir(path: str) -> Path:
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


def whole_steps(name: str, T: float, h: float) -> None:
    n = round(T / h)
    if T <= 0 or abs(n * h - T) > 1e-9 * max(1.0, T):
        raise PrctlError(f"{name}={T:g} s is not a positive whole number of {h:g} s steps")


def ship_model(args, *, family: str = "3rd-order"):
    """The model of ``--ship`` (default: the paper's container ship) in model ``family``, built once per command."""
    memo = args.__dict__.setdefault("_models", {})
    if family not in memo:
        from prctl.hull.ship import load_model

        memo[family] = load_model(getattr(args, "ship", None), family=family)
    return memo[family]


#: ``prctl ship`` actions that use no roll damping (the others, and every other command, check it first)
_NO_DAMPING_ACTIONS = ("gz", "gm-waves", "bem", "coefficients", "compare-paper")
#: commands that refuse --ship themselves (their own message comes first)
_NO_SHIP_COMMANDS = ("report", "detect")


def ship_check(args) -> None:
    """The ``--ship`` of a command checked before the command does any work or creates ``--out``: the ship.toml
    (:func:`prctl.model.ships.load_ship`: keys, types, ranges and the static impossibilities of the loading) and, for a
    hull ship, its loading condition against the hull's hydrostatics (``HullShip.equilibrium``: LCG within the
    hull, the stated draught against the one the mass implies, GM_t > 0; a fraction of a second, no BEM) and, for
    every command that uses the roll damping, Ikeda's limits and signs (``HullShip.check_damping``). Run once for
    every command by :func:`prctl.app.cli.run_command`."""
    if getattr(args, "ship", None) is None or getattr(args, "cmd", None) in _NO_SHIP_COMMANDS:
        return
    from prctl.model.ships import load_ship
    from prctl.plant.actuators import actuator_spec

    s = load_ship(args.ship)
    actuator_spec(s)  # the actuators' physical checks (a tank that fits the beam, a speed range) up front
    if s.kind == "hull":
        from prctl.hull.ship import HullShip

        hs = HullShip(s)
        _ = hs.equilibrium
        if not (getattr(args, "cmd", None) == "ship" and getattr(args, "action", None) in _NO_DAMPING_ACTIONS):
            hs.check_damping()  # Ikeda's limits and signs known without the BEM


def paper_only(args, what: str) -> None:
    """Commands that need the tank experiments refuse another ship before any work."""
    from prctl.model.ships import load_ship

    s = load_ship(getattr(args, "ship", None))
    if not s.is_paper:
        raise PrctlError(f"{what} needs the paper ship's tank experiments (Tables 6-8); ship {s.name!r} has none")


#: initial roll of a custom condition when none is given [deg]: the upright state is an equilibrium, so a run
#: started at exactly φ0 = 0 stays upright even where it is unstable (Floquet).
DEFAULT_PHI0_DEG = 0.5


def heading_check(chi_deg: float, extrapolate: bool) -> None:
    check_heading(np.radians(chi_deg), extrapolate, name="--chi-deg")


def breaking_check(A_w: float, omega: float) -> None:
    check_breaking(A_w, omega, name="--A-w")


def condition_options(args) -> None:
    """--exp or all of --omega, --U, --A-w (messages name the options)."""
    given = [v is not None for v in (args.omega, args.U, args.A_w)]
    if args.exp is not None and any(given):
        raise PrctlError("give either --exp or --omega/--U/--A-w, not both")
    if args.exp is None and not all(given):
        missing = [n for n, g in zip(("--omega", "--U", "--A-w"), given, strict=True) if not g]
        raise PrctlError(f"give --exp ID, or all of --omega, --U, --A-w (missing {', '.join(missing)})")


def condition_from_args(args, model):
    """The run's Condition from --exp or --omega/--U/--A-w (:func:`prctl.model.conditions.resolve_condition`); the CLI's
    own checks first, so that their messages name the options."""
    condition_options(args)
    if args.exp is None and args.omega is not None and args.A_w is not None:
        if len(args.omega) != 1 or len(args.A_w) != 1:
            raise PrctlError("a regular wave has one --omega and one --A-w; several components need --sea components")
        breaking_check(args.A_w[0], args.omega[0])
    heading_check(args.chi_deg, args.extrapolate)
    return resolve_condition(model, exp=args.exp, omega=None if args.omega is None else args.omega[0], U=args.U,
                             A_w=None if args.A_w is None else args.A_w[0], chi=np.radians(args.chi_deg),
                             z0=args.z0, phi0=None if args.phi0_deg is None else np.radians(args.phi0_deg),
                             extrapolate=args.extrapolate)


SEA_ONLY = ("Hs", "Tp", "gamma", "components", "seed", "band", "phase_deg")


def sea_run_from_args(args, model):
    """The SeaRun of ``prctl simulate --sea jonswap|pm|components`` (checked before any work); ``model`` None for a
    model that needs no coefficient band (the hull model: every component modelled, no band policy)."""
    from prctl.seas import spectra as seas
    from prctl.simulation.sea_runs import SeaRun

    if args.exp is not None:
        raise PrctlError(f"--sea {args.sea} describes the sea itself; --exp is for the tank experiments' regular waves")
    if args.U is None:
        raise PrctlError(f"--sea {args.sea} needs --U (ship speed [m/s])")
    if model is not None:  # the hull model checks its headings against its own BEM tables
        heading_check(args.chi_deg, args.extrapolate)
    r = None if model is None else model.coefficients.range
    if model is not None:
        model.coefficients.check_speed(args.U, extrapolate=args.extrapolate)
    if args.U < 0:
        raise PrctlError(f"--U must be non-negative, got {args.U}")
    band = None if model is None else (args.band or ("extrapolate" if args.extrapolate else None))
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
            breaking_check(a, w)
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


def progress_for(args, stage):
    return None if getattr(args, "quiet", False) else Progress(stage)


def mpc_checks(args, actuators, model):
    """Everything an mpc run needs, checked before any build: durations against the controller's sample
    time, engagement time in recovery mode only, the experiments."""
    from prctl.mpc.nmpc import NMPCConfig

    if args.mode == "prevention" and args.t_engage is not None:
        raise PrctlError("--t-engage applies to --mode recovery only (prevention acts from t = 0)")
    t_engage = (args.t_final / 2 if args.t_engage is None else args.t_engage) if args.mode == "recovery" else 0.0
    guidance = getattr(args, "guidance", None)
    if guidance is not None:
        from prctl.mpc.studies import check_study_guidance

        if getattr(args, "controller", "nmpc") != "nmpc":
            raise PrctlError("--guidance is the NMPC's; the baselines have none")
        check_study_guidance(list(actuators), guidance)
    for a in actuators:
        Ts = NMPCConfig.for_kind(a).Ts
        whole_steps(f"--t-final (actuator {a}, sample time {Ts:g} s)", args.t_final, Ts)
        if args.mode == "recovery":
            if not 0 < t_engage < args.t_final:
                raise PrctlError(f"--t-engage {t_engage:g} s must lie inside (0, --t-final {args.t_final:g}) s")
            whole_steps(f"--t-engage (actuator {a}, sample time {Ts:g} s)", t_engage, Ts)
    return t_engage


def scheduler_check(args):
    if args.scheduler is not None and args.scheduler != "serial" and not SCHEDULER.match(args.scheduler):
        raise PrctlError(f"--scheduler {args.scheduler!r} is not 'serial' or a dask scheduler address "
                         "such as tcp://HOST:8786")
    if args.scheduler is not None and args.workers is not None:
        raise PrctlError("give --workers (local processes) or --scheduler, not both")


SCHEDULER = re.compile(r"^(tcp|tls|inproc|ucx|ws|wss)://[^\s:/]+(:\d+)?/?$|^[A-Za-z0-9.\-]+:\d+$")


def finish_builds(wait: bool, quiet: bool = False) -> None:
    """No process outlives the command: wait for a background compile this command started (it fills the cache
    for the next run), or stop it; while waiting, a line every few seconds unless ``quiet``."""
    from prctl._runtime.cache import compile_cache

    c = compile_cache()
    if wait and c.building:
        print("prctl: waiting for the background compile of the NLP to finish (it fills the cache for the next run;"
              " Ctrl-C stops it)", file=sys.stderr)

    def waited(seconds: float) -> None:
        print(f"prctl: still waiting for the background compile: {seconds:.0f} s", file=sys.stderr, flush=True)

    try:
        c.finish_builds(timeout=600.0 if wait else 0.0, progress=None if quiet or not wait else waited)
    except KeyboardInterrupt:
        c.finish_builds(timeout=0.0)


def figure_formats(text: str | None) -> tuple:
    """``--format png,svg,pdf`` as a tuple (each once, in the order given; None, the option not given: png);
    anything else is one error line."""
    from prctl._runtime.formats import FIGURE_FORMATS

    if text is None:
        return ("png",)
    formats = tuple(dict.fromkeys(f.strip() for f in text.split(",") if f.strip()))
    bad = [f for f in formats if f not in FIGURE_FORMATS]
    if bad or not formats:
        raise PrctlError(f"--format must be png, svg or pdf (comma-separated), got {text!r}")
    return formats


def no_figures_check(args, formats: tuple) -> None:
    """``--no-figures`` with ``--format``: an ignored option, so an error."""
    if args.no_figures and args.format is not None:
        raise PrctlError("--format chooses the figures' formats; with --no-figures no figure is written")

