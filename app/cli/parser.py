"""The argument parser of every subcommand (types checked at parse time)."""

from __future__ import annotations

import argparse

from prctl import __version__
from prctl.model.factors import DEFAULT_CALIBRATION_FACTORS, FACTOR_GROUPS

from .common import (
    DEFAULT_PHI0_DEG,
    Parser,
    exp_list,
    finite,
    float_list,
    int_at_least,
    list_of,
    non_negative,
    number_type,
    off_or_positive,
    positive,
    positive_int,
)
from .control_cmds import cmd_mpc, cmd_mpc_compare, cmd_mpc_robust, cmd_supervise
from .model_cmds import (
    cmd_basin,
    cmd_bifurcation,
    cmd_calibrate,
    cmd_chart,
    cmd_large_roll,
    cmd_modes,
    cmd_simulate,
    cmd_stability,
    cmd_validate,
)
from .project_cmds import cmd_cache, cmd_export_fmu, cmd_report, cmd_ship, cmd_sweep
from .sea_cmds import cmd_detect, cmd_detect_eval, cmd_exceedance, cmd_polar, cmd_roll_decay

__all__ = ["build_parser"]


def _guidance_option(p) -> None:
    """``--guidance`` of the commands that run the speed/heading NMPC (the choices are
    :data:`prctl.mpc.guidance.GUIDANCES`, spelt out so that parsing imports no CasADi)."""
    p.add_argument("--guidance", choices=["floquet", "basin"],
                   help="speed/heading NMPC: floquet (the upright ship's Floquet map) or basin (also the large "
                        "orbits' basins; the default with a speed actuator)")


def _format_option(p) -> None:
    """``--format`` of every command that draws a figure (the same choices and default everywhere; checked by
    :func:`prctl.app.cli.common.figure_formats` before any work)."""
    p.add_argument("--format", help="figure formats, comma-separated: png, svg, pdf (default png)")


def _polar_map_options(p, *, where: str = "") -> None:
    """The supervisor's polar-map options (``prctl supervise``; ``prctl mpc --sea jonswap --supervised``)."""
    p.add_argument("--polar-map", help=f"{where}a polar map of the ship in this sea (prctl polar's polar.nc or its "
                   "folder): on every engagement the supervisor logs its nearest safe (speed, heading) from the "
                   "ordered point (advice; the heading part is never actuated, the speed part with --controller polar)")
    p.add_argument("--polar-max-risk", type=float,
                   help="with --polar-map: safe = a cell's p_high (upper end of the 95 %% interval) at most this "
                        "(default 0.2)")
    p.add_argument("--polar-speed-scale-m-s", type=positive,
                   help="with --polar-map: the search's speed scale [m/s] (default 1)")
    p.add_argument("--polar-heading-scale-deg", type=positive,
                   help="with --polar-map: the search's heading scale [deg] (default 10: 1 m/s counts as 10 deg)")
    p.add_argument("--polar-sea-tolerance", type=non_negative,
                   help="with --polar-map: Hs, Tp and gamma must each be the map's within this relative tolerance "
                        "(default 0.05)")


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="prctl", description="Parametric roll of the Holden et al. (2007) container ship.",
                epilog="exit codes: 0 ok, 1 runtime failure, 2 bad input, 3 partial (some points/sections failed)")
    p.add_argument("--version", action="version", version=f"prctl {__version__}")
    sub = p.add_subparsers(dest="cmd", required=True, parser_class=Parser)

    v = sub.add_parser("validate", help="run the 22 ballistic experiments and write tables and figures")
    v.add_argument("--out", required=True, help="output directory")
    v.add_argument("--t-final", type=positive, default=1000.0, help="duration [s] (default 1000)")
    v.add_argument("--h", type=positive, default=1.0, help="RK4 step [s] (default 1, as the paper)")
    v.add_argument("--no-adaptive", action="store_true", help="skip the CVODES comparison")
    v.add_argument("--no-figures", action="store_true", help="write tables only")
    v.add_argument("--resonance-deg", type=positive, default=5.0, help="resonance threshold [deg] (default 5)")
    v.add_argument("--model", choices=["3rd-order", "hull"], default="3rd-order",
                   help="3rd-order: the paper's model of --ship (default); hull: the large-roll hull model of a hull "
                        "ship with the paper ship's particulars (e.g. container-2007-fitted), beside the paper's and "
                        "the calibrated 3rd-order models (tank.csv, tank_summary.json)")
    v.add_argument("--against", choices=["tank"], default="tank",
                   help="what the predictions are judged against: the 22 tank tests of Tables 6-8 (the only choice)")
    v.add_argument("--exp", type=exp_list, help="--model hull: a subset of the tests, comma-separated ids (default "
                                                "all 22)")
    v.add_argument("--no-calibrated", action="store_true",
                   help="--model hull: leave the calibrated ship (container-2007-calibrated) out")
    _format_option(v)
    v.set_defaults(func=cmd_validate)

    cb = sub.add_parser("calibrate", help="fit correction factors of the model to the 22 tank tests, with "
                        "leave-one-out and held-out-series cross-validation, a nested cross-validation of the "
                        "factor-set choice, a paired test against the paper's model and a bootstrap")
    cb.add_argument("--out", required=True, help="output directory (summary.json, loo.csv, ship/ship.toml)")
    cb.add_argument("--factors", type=list_of(tuple(FACTOR_GROUPS), "factor groups"),
                    default=list(DEFAULT_CALIBRATION_FACTORS),
                    help=f"factor groups to fit, comma-separated (default {','.join(DEFAULT_CALIBRATION_FACTORS)}; "
                         f"known: {','.join(FACTOR_GROUPS)})")
    cb.add_argument("--bound", action="append", help="NAME=LOWER:UPPER, replaces a factor's physical bounds")
    cb.add_argument("--margin", type=positive, default=1.3, help="outcome margin of the objective (ratio, > 1)")
    cb.add_argument("--samples", type=number_type(int, lambda v: v >= 1, "a positive integer"), default=4096,
                    help="Sobol sample of the factor box per fit, a power of 2 (default 4096)")
    cb.add_argument("--starts", type=number_type(int, lambda v: v >= 1, "a positive integer"), default=8,
                    help="Nelder-Mead starts from the best sampled points (default 8)")
    cb.add_argument("--generations", type=number_type(int, lambda v: v >= 0, "a non-negative integer"), default=60,
                    help="differential evolution generations, one more start (default 60; 0 = none)")
    cb.add_argument("--bootstrap", type=number_type(int, lambda v: v >= 0, "a non-negative integer"), default=30,
                    help="bootstrap replicates over tests (default 30; 0 = none)")
    cb.add_argument("--seed", type=number_type(int, lambda v: v >= 0, "a non-negative integer"), default=1)
    cb.add_argument("--seeds", type=number_type(int, lambda v: v >= 1, "a positive integer"), default=1,
                    help="searches per fit (seeds SEED, SEED+1, ...), the best by the fit's own objective (default 1)")
    cb.add_argument("--nested-folds", type=number_type(int, lambda v: v == 0 or v >= 2, "0 or an integer >= 2"),
                    default=5, help="outer folds of the nested cross-validation of the factor-set choice (default "
                                    "5; 0 = none; each outer fold costs candidates x inner folds + 1 fits)")
    cb.add_argument("--inner-folds", type=number_type(int, lambda v: v >= 2, "an integer >= 2"), default=4,
                    help="inner folds choosing the factor set within each outer training set (default 4)")
    cb.add_argument("--candidate", action="append", type=list_of(tuple(FACTOR_GROUPS), "factor groups"),
                    help="a factor set the nested CV chooses among, comma-separated; repeat for each (default: the "
                         "three sets of the project's history, B44,K_zeta_phi,K_ph / the default / the default + "
                         "K_phphph; --factors is added if not among them)")
    cb.add_argument("--name", help="name of the written ship definition (default <ship>-calibrated)")
    cb.add_argument("--no-figures", action="store_true", help="write tables only")
    cb.add_argument("--quiet", action="store_true", help="no progress lines")
    _format_option(cb)
    cb.set_defaults(func=cmd_calibrate)

    s = sub.add_parser("simulate", help="simulate one condition (an experiment or U, omega, A_w)")
    s.add_argument("--out", required=True, help="output directory")
    s.add_argument("--exp", help="experiment id of Table 6 (e.g. 1172)")
    s.add_argument("--sea", choices=["regular", "jonswap", "pm", "components"], default="regular",
                   help="regular wave (--omega, --A-w; default), JONSWAP or Pierson-Moskowitz spectrum (--Hs, --Tp), "
                        "or components (--omega W1,W2 --A-w A1,A2 [--phase-deg P1,P2])")
    s.add_argument("--omega", type=float_list, help="wave frequency [rad/s] (comma-separated for components)")
    s.add_argument("--U", type=finite, help="ship speed [m/s]")
    s.add_argument("--A-w", dest="A_w", type=float_list, help="wave amplitude [m] (comma-separated for components)")
    s.add_argument("--phase-deg", type=float_list, help="component phases [deg] (--sea components; default 0)")
    s.add_argument("--Hs", type=positive, help="significant wave height [m] (--sea jonswap|pm)")
    s.add_argument("--Tp", type=positive, help="peak period [s] (--sea jonswap|pm)")
    s.add_argument("--gamma", type=finite, help="JONSWAP peak enhancement (default 3.3)")
    s.add_argument("--components", type=positive_int, help="spectral components (default 40)")
    s.add_argument("--seed", type=int_at_least(0), help="seed of frequencies and phases (default 0)")
    s.add_argument("--band", choices=["truncate", "extrapolate"],
                   help="energy outside the coefficients' band: drop it, or keep it with clamped coefficients")
    s.add_argument("--chi-deg", type=finite, default=180.0,
                   help="wave heading [deg]: the direction the waves travel relative to the bow (180 = head seas, 0 "
                        "following, 90 from starboard); the 3rd-order model covers 150-210 (wider with --extrapolate), "
                        "the hull model any heading where the ship has a BEM headings table")
    s.add_argument("--z0", type=finite, help="initial heave [m]")
    s.add_argument("--phi0-deg", type=finite,
                   help=f"initial roll [deg] (default: the experiment's, or {DEFAULT_PHI0_DEG} for a custom condition)")
    s.add_argument("--t-final", type=positive, default=1000.0, help="duration [s]")
    s.add_argument("--h", type=positive, default=1.0, help="RK4 step / output interval [s]")
    s.add_argument("--method", choices=["rk4", "cvodes"], default="rk4")
    s.add_argument("--capsize-deg", type=positive, default=60.0, help="roll angle that ends the run [deg]")
    s.add_argument("--extrapolate", action="store_true",
                   help="allow conditions outside the tables or off head seas (coefficients clamped, flagged)")
    s.add_argument("--model", choices=["3rd-order", "hull"], default="3rd-order",
                   help="model family: the paper's 3rd-order model (default) or, for a ship with a hull, the "
                        "large-roll hull model (forces from the instantaneous wetted hull, Cummins radiation, "
                        "Ikeda damping; head seas)")
    _format_option(s)
    s.set_defaults(func=cmd_simulate)

    lr = sub.add_parser("large-roll", help="a hull ship's steady roll across the tongue: the 3rd-order model beside "
                        "the hull model (large roll), and the exact GZ beside the cubic")
    lr.add_argument("--out", required=True, help="output directory")
    lr.add_argument("--tunings", type=float_list, default=[1.8, 1.9, 2.0, 2.1, 2.2, 2.3, 2.4],
                    help="omega_e/omega_0 of the hull model (comma-separated; default 1.8-2.4 by 0.1)")
    lr.add_argument("--A-w", dest="A_w", type=float_list, default=[0.5, 1.0, 2.0, 3.0],
                    help="wave amplitudes [m] (comma-separated; default 0.5,1,2,3)")
    lr.add_argument("--wavelength-m", type=positive, help="wave length [m] (default L_pp)")
    lr.add_argument("--t-final", type=positive, default=1500.0, help="run length [s] (default 1500)")
    lr.add_argument("--settle-s", type=positive, default=300.0,
                    help="the amplitude is the largest |roll| over this final window [s] (default 300)")
    lr.add_argument("--h", type=positive, default=0.5, help="RK4 step [s] (default 0.5)")
    lr.add_argument("--phi0-deg", type=finite, default=2.0, help="initial roll [deg] (default 2)")
    lr.add_argument("--Hs", type=float_list,
                    help="also P(max roll > 10, 20, 30 deg) in JONSWAP head seas of these Hs [m] for both models "
                         "(needs --Tp, --U-sea, --realisations, --hours)")
    lr.add_argument("--Tp", type=positive, help="JONSWAP peak period [s]")
    lr.add_argument("--U-sea", type=non_negative, help="ship speed in the seas [m/s]")
    lr.add_argument("--realisations", type=positive_int, help="realisations per sea state")
    lr.add_argument("--hours", type=positive, help="exposure per realisation [h]")
    lr.add_argument("--seed", type=int_at_least(0), default=1, help="seed of the first realisation (default 1)")
    lr.add_argument("--onset-A-w", dest="onset_A_w", type=float_list,
                    help="also the Floquet onset of both models on the tunings x these amplitudes [m] (onset.csv)")
    _format_option(lr)
    lr.set_defaults(func=cmd_large_roll)

    po = sub.add_parser("polar", help="a hull ship's polar chart of parametric-roll risk: P(roll > threshold) over "
                        "speed x heading in a JONSWAP sea (the hull model, Monte Carlo)")
    po.add_argument("--out", required=True, help="output directory (polar.csv, polar.json, summary.json, polar.nc, "
                    "polar.png, cells.csv)")
    po.add_argument("--Hs", type=positive, help="significant wave height [m] (required unless --map)")
    po.add_argument("--Tp", type=positive, help="peak period [s] (required unless --map)")
    po.add_argument("--gamma", type=positive, help="JONSWAP peak enhancement (default 3.3)")
    po.add_argument("--speeds", type=float_list, help="ship speeds [m/s] (comma-separated; required unless --map)")
    po.add_argument("--headings", type=float_list,
                    help="wave headings [deg] in 0-360, comma-separated: the direction the waves travel relative to "
                         "the bow (180 head seas, 0 following seas, 90 waves from starboard; 360 - chi is chi's "
                         "mirror; required unless --map)")
    po.add_argument("--map", help="a computed map (polar.nc or its folder): no simulation, only the guidance of --at "
                    "on it (guidance.json); --ship, --Hs, --Tp, --gamma, if given, must be the map's")
    po.add_argument("--hours", type=positive, help="exposure per realisation [h] (default 1)")
    po.add_argument("--realisations", type=positive_int, help="realisations per cell (default 20)")
    po.add_argument("--threshold-deg", type=positive,
                    help="roll level [deg] (default 20; with --map: must be the map's)")
    po.add_argument("--seed", type=int_at_least(0), help="seed of the first realisation (default 1)")
    po.add_argument("--components", type=positive_int, help="components per realisation (default 40)")
    po.add_argument("--h", type=positive, help="RK4 step [s] (default 0.5)")
    po.add_argument("--at", help="SPEED,HEADING: also the nearest (speed, heading) shown safe by the map "
                    "(guidance.json): the least change sqrt((dU/speed-scale)^2 + (dchi/heading-scale)^2) among the "
                    "cells whose interval's upper end p_high is at most --max-risk")
    po.add_argument("--max-risk", type=float,
                    help="with --at: the largest p_high (upper end of the 95 %% interval) called safe (default 0.2: "
                         "0 of 20 realisations gives 0.168)")
    po.add_argument("--speed-scale-m-s", type=positive,
                    help="with --at: the metric's speed scale [m/s] (default 1: 1 m/s counts as --heading-scale-deg)")
    po.add_argument("--heading-scale-deg", type=positive,
                    help="with --at: the metric's heading scale [deg] (default 10)")
    _format_option(po)
    po.add_argument("--workers", type=positive_int, help="local worker processes (default: serial in this process)")
    po.add_argument("--scheduler", help="dask.distributed scheduler address (tcp://HOST:PORT), or 'serial'")
    po.add_argument("--restart", action="store_true", help="discard the cells of an earlier run in --out")
    po.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    po.set_defaults(func=cmd_polar)

    rdc = sub.add_parser("roll-decay", help="roll damping from a measured free roll decay (CSV: time_s, roll_deg): "
                         "peaks, period, log-decrement, the linear + quadratic fit and the ship.toml lines")
    rdc.add_argument("record", help="CSV file with a header row: time_s, roll_deg (other columns ignored)")
    rdc.add_argument("--out", required=True, help="output directory (peaks.csv, roll_decay.json, roll_decay.png)")
    rdc.add_argument("--mass-kg", type=positive, help="mass m [kg] of the restoring C = m g GM (with --gm-m)")
    rdc.add_argument("--gm-m", type=positive, help="transverse metacentric height GM [m] (with --mass-kg)")
    rdc.add_argument("--inertia-kg-m2", type=positive,
                     help="total roll inertia I_x + A44 [kg m^2] about G (default: C / omega_n^2 from the record)")
    rdc.add_argument("--min-amplitude-deg", type=positive, default=1.0,
                     help="the analysed decay runs from the largest peak to the last above this [deg] (default 1)")
    _format_option(rdc)
    rdc.set_defaults(func=cmd_roll_decay)

    bf = sub.add_parser("bifurcation", help="continuation of the parametric-roll orbits: bifurcation diagram, "
                        "flips, folds, bistable bands")
    bf.add_argument("--out", required=True, help="output directory")
    bf.add_argument("--sweep", choices=["U", "omega", "A_w"], default="omega",
                    help="continuation parameter (default omega at fixed U, the experiments' omega series)")
    bf.add_argument("--fixed", type=finite, help="the fixed omega [rad/s] (sweep U, A_w) or U [m/s] (sweep omega)")
    bf.add_argument("--fixed-U", dest="fixed_U", type=finite, help="sweep A_w: the fixed U [m/s]")
    bf.add_argument("--A-w", dest="A_w", type=float_list, default=[1.5, 2.5, 3.5],
                    help="wave amplitudes [m], comma-separated (one diagram each; default 1.5,2.5,3.5)")
    bf.add_argument("--tuning-min", type=positive, help="lowest omega_e/omega_0 (converted to the sweep parameter)")
    bf.add_argument("--tuning-max", type=positive, help="highest omega_e/omega_0")
    bf.add_argument("--lam-min", type=finite, help="lowest value of the sweep parameter (SI)")
    bf.add_argument("--lam-max", type=finite, help="highest value of the sweep parameter (SI)")
    bf.add_argument("--extrapolate", action="store_true", help="allow ranges outside the tables (clamped, flagged)")
    bf.add_argument("--quiet", action="store_true", help="no progress on stderr")
    bf.add_argument("--model", choices=["3rd-order", "hull"], default="3rd-order",
                    help="3rd-order: pseudo-arclength continuation of the roll orbits (default); hull: the hull model "
                         "of a hull ship: brute-force up/down sweeps of settled amplitudes (labelled so; bistable "
                         "bands, capture amplitudes; head seas), then the full-state continuation of the roll orbit "
                         "from the largest one (central-difference shooting)")
    bf.add_argument("--n-lam", type=int_at_least(2), help="--model hull: grid values of the sweep parameter "
                    "(default 21)")
    bf.add_argument("--periods", type=int_at_least(4), help="--model hull: encounter periods per run, even "
                    "(default 160)")
    bf.add_argument("--n-steps", type=int_at_least(8), help="--model hull: RK4 steps per encounter period "
                    "(default 18)")
    bf.add_argument("--bisections", type=int_at_least(0), help="--model hull: halvings of the capture-amplitude "
                    "bisection (default 5; 0 = none)")
    bf.add_argument("--no-continuation", action="store_true",
                    help="--model hull: the sweeps only (no full-state continuation from their largest orbit)")
    bf.add_argument("--compare", action="store_true",
                    help="--model hull: also the ship's 3rd-order model through the same sweeps at the same "
                         "conditions")
    _format_option(bf)
    bf.set_defaults(func=cmd_bifurcation)

    bs = sub.add_parser("basin", help="basin of attraction of parametric roll in (phi0, phidot0)")
    bs.add_argument("--out", required=True, help="output directory")
    bs.add_argument("--exp", help="experiment id (its condition)")
    bs.add_argument("--omega", type=finite, help="wave frequency [rad/s]")
    bs.add_argument("--U", type=finite, help="ship speed [m/s]")
    bs.add_argument("--A-w", dest="A_w", type=finite, help="wave amplitude [m]")
    bs.add_argument("--phi0-max-deg", type=finite, default=30.0, help="largest initial roll [deg] (default 30)")
    bs.add_argument("--phidot0-max-deg-s", type=finite, default=6.0,
                    help="largest |initial roll rate| [deg/s] (default 6)")
    bs.add_argument("--n", type=int_at_least(3), default=41, help="grid points per axis (default 41)")
    bs.add_argument("--t-final", type=positive, default=1500.0, help="duration of each run [s] (default 1500)")
    bs.add_argument("--extrapolate", action="store_true")
    bs.add_argument("--h", type=positive, help="RK4 step [s] (default 1 for the 3rd-order model, as the paper; 0.5 "
                    "for the hull model)")
    bs.add_argument("--capsize-deg", type=positive,
                    help="--model hull: a run beyond this roll stops and counts with its largest roll (default 60)")
    bs.add_argument("--model", choices=["3rd-order", "hull"], default="3rd-order",
                    help="model family: the paper's 3rd-order model (default) or, for a ship with a hull, the hull "
                         "model (a given --omega/--U/--A-w; radiation states at rest at every start)")
    _format_option(bs)
    bs.set_defaults(func=cmd_basin)

    de = sub.add_parser("detect", help="early-warning monitor over a measured record (CSV: time_s, roll_deg, "
                        "pitch_deg, heave_m)")
    de.add_argument("series", help="CSV file with a header: time_s, roll_deg, pitch_deg, heave_m (or prctl "
                    "simulate's phi_deg, theta_deg, z_m)")
    de.add_argument("--out", required=True, help="output directory")
    de.add_argument("--p-false-alarm", type=number_type(float, lambda v: 0 < v < 1, "in (0, 1)"), default=1e-2,
                    help="false-alarm probability per GLRT test (default 0.01)")
    de.add_argument("--reference", choices=["pitch", "heave"], default="pitch",
                    help="motion that roll squared is correlated with (default pitch)")
    _format_option(de)
    de.set_defaults(func=cmd_detect)

    dv = sub.add_parser("detect-eval", help="evaluate the monitor on noisy simulated records (table, ROC, figures)")
    dv.add_argument("--out", required=True, help="output directory")
    dv.add_argument("--quiet", action="store_true", help="no progress on stderr")
    _format_option(dv)
    dv.set_defaults(func=cmd_detect_eval)

    ex = sub.add_parser("exceedance", help="roll exceedance probabilities in JONSWAP head seas (Monte Carlo)")
    ex.add_argument("--out", required=True, help="output directory (finished points are kept for resuming)")
    ex.add_argument("--Hs", type=float_list, required=True, help="significant wave heights [m], comma-separated")
    ex.add_argument("--Tp", type=float_list, required=True, help="peak periods [s], comma-separated")
    ex.add_argument("--U", type=float_list, required=True, help="ship speeds [m/s], comma-separated")
    ex.add_argument("--gamma", type=finite, default=3.3, help="JONSWAP peak enhancement (default 3.3)")
    ex.add_argument("--hours", type=positive, default=1.0, help="exposure of each realisation [h] (default 1)")
    ex.add_argument("--realisations", type=positive_int, default=200, help="realisations per point (default 200)")
    ex.add_argument("--components", type=positive_int, default=30, help="spectral components (default 30)")
    ex.add_argument("--band", choices=["truncate", "extrapolate"],
                    help="required: drop the energy outside the coefficients' band, or keep it (clamped, flagged)")
    ex.add_argument("--seed", type=int_at_least(0), default=0, help="first seed (default 0)")
    ex.add_argument("--convergence", action="store_true",
                    help="also write convergence.csv/png for the point with P(>10 deg) nearest 0.5")
    ex.add_argument("--workers", type=positive_int,
                    help="local processes (default 1: each point already uses 2 threads)")
    ex.add_argument("--scheduler", help="dask.distributed scheduler address (tcp://host:port)")
    ex.add_argument("--restart", action="store_true", help="discard finished points instead of resuming")
    ex.add_argument("--extrapolate", action="store_true", help="allow speeds outside the tables (clamped, flagged)")
    ex.add_argument("--quiet", action="store_true", help="no progress on stderr")
    ex.add_argument("--h", type=positive, help="RK4 step [s] (default 1 for the 3rd-order model, as the paper; 0.5 "
                    "for the hull model)")
    ex.add_argument("--model", choices=["3rd-order", "hull"], default="3rd-order",
                    help="model family: the paper's 3rd-order model (default) or, for a ship with a hull, the hull "
                         "model (the same seeds; every component modelled: no --band)")
    _format_option(ex)
    ex.set_defaults(func=cmd_exceedance)

    m = sub.add_parser("modes", help="print calm-water heave, roll, pitch natural frequencies and damping")
    m.add_argument("--omega", type=positive, help="wave frequency for the coefficients [rad/s] (default: the ship's "
                   "reference, experiment 1172 for the paper's ship)")
    m.add_argument("--U", type=non_negative, help="speed for the coefficients [m/s] (default: the ship's reference)")
    m.add_argument("--extrapolate", action="store_true")
    m.add_argument("--out", help="optional output directory for modes.csv")
    m.set_defaults(func=cmd_modes)

    c = sub.add_parser("chart", help="Floquet stability chart over (omega_e/omega_0, A_w) and the nonlinear map")
    c.add_argument("--out", required=True, help="output directory (finished rows are kept for --resume)")
    c.add_argument("--sweep", choices=["U", "omega"], default="U",
                   help="vary the tuning by speed at fixed omega (U, default) or by wave frequency at fixed U")
    c.add_argument("--fixed", type=finite, help="the fixed omega [rad/s] (sweep U) or U [m/s] (sweep omega)")
    c.add_argument("--tuning-min", type=positive, help="lowest omega_e/omega_0 (default: table range)")
    c.add_argument("--tuning-max", type=positive, help="highest omega_e/omega_0 (default: table range)")
    c.add_argument("--n-tuning", type=int_at_least(2), default=100)
    c.add_argument("--A-min", dest="A_min", type=finite, default=0.0, help="lowest wave amplitude [m]")
    c.add_argument("--A-max", dest="A_max", type=finite, default=4.0, help="highest wave amplitude [m]")
    c.add_argument("--n-amp", type=positive_int, default=60)
    c.add_argument("--n-steps", type=int_at_least(4), default=96, help="RK4 steps per encounter period (Floquet)")
    c.add_argument("--t-final", type=positive, default=1500.0, help="duration of the nonlinear runs [s]")
    c.add_argument("--no-amplitude", action="store_true", help="skip the nonlinear amplitude map")
    c.add_argument("--tank", choices=["none", "passive"], default="none",
                   help="passive: the Floquet chart of the ship with the passive U-tank (pump off; 8 states)")
    c.add_argument("--restart", action="store_true", help="discard finished rows instead of resuming")
    c.add_argument("--extrapolate", action="store_true", help="allow clamped coefficients outside the tables")
    c.add_argument("--quiet", action="store_true", help="no progress on stderr")
    _format_option(c)
    c.add_argument("--model", choices=["3rd-order", "hull"], default="3rd-order",
                   help="model family: the paper's 3rd-order model (default) or, for a ship with a hull and BEM, "
                        "the hull model (Floquet chart only: give --no-amplitude; the tuning range defaults to what "
                        "its BEM grid and damping table cover)")
    c.set_defaults(func=cmd_chart)

    mp = sub.add_parser("mpc", help="closed loop: NMPC (or a baseline) against the nonlinear plant")
    mp.add_argument("--out", required=True)
    mp.add_argument("--exp", help="experiment id (e.g. 1172; the paper's ship), or give --omega, --U, --A-w")
    mp.add_argument("--omega", type=positive, help="wave frequency [rad/s] (instead of --exp)")
    mp.add_argument("--U", type=non_negative, help="ordered ship speed [m/s] (instead of --exp)")
    mp.add_argument("--A-w", dest="A_w", type=non_negative, help="wave amplitude [m] (instead of --exp)")
    mp.add_argument("--phi0-deg", type=finite, help=f"initial roll [deg] (default {DEFAULT_PHI0_DEG})")
    mp.add_argument("--z0", type=finite, help="initial heave [m] (default 0)")
    mp.add_argument("--actuator", required=True, choices=["tank", "utank", "speed", "heading", "speed+heading"])
    mp.add_argument("--mode", choices=["prevention", "recovery"], default="prevention")
    mp.add_argument("--controller", choices=["nmpc", "lqr", "rule", "polar", "none"], default="nmpc",
                    help="nmpc (default), lqr (tanks), rule (speed), polar (--sea jonswap --supervised, speed: order "
                         "the --polar-map's nearest safe speed) or none")
    mp.add_argument("--t-final", type=positive, default=800.0, help="duration [s]")
    mp.add_argument("--t-engage", type=positive, help="recovery mode: controller switched on [s] (default t_final/2)")
    mp.add_argument("--feedback", choices=["output", "state"], default="output",
                    help="output: sensors + estimator (default); state: the plant's exact state and wave (labelled)")
    mp.add_argument("--noise", choices=["imu", "none"], default="imu", help="sensor noise model (default imu)")
    mp.add_argument("--mismatch", choices=["none", "tank-test", "calibrated"], default="none",
                    help="plant vs controller model: none, or factors drawn from the tank-test profile")
    mp.add_argument("--seed", type=number_type(int, lambda v: v >= 0, "a non-negative integer"), default=0,
                    help="seeds the noise, the mismatch draw and the prior's error signs")
    mp.add_argument("--sea", choices=["regular", "jonswap"], default="regular",
                    help="regular wave (default) or a JONSWAP sea (--Hs, --Tp, --U; with --supervised)")
    mp.add_argument("--Hs", type=positive, help="--sea jonswap: significant wave height [m]")
    mp.add_argument("--Tp", type=positive, help="--sea jonswap: peak period [s]")
    mp.add_argument("--gamma", type=positive, default=3.3, help="--sea jonswap: peak enhancement (default 3.3)")
    mp.add_argument("--components", type=positive_int, default=30, help="--sea jonswap: components (default 30)")
    mp.add_argument("--band", choices=["extrapolate", "truncate"], help="--sea jonswap: band policy")
    mp.add_argument("--supervised", action="store_true",
                    help="the onset monitor engages the controller (and quiet disengages it)")
    _polar_map_options(mp, where="--sea jonswap --supervised: ")
    _guidance_option(mp)
    mp.add_argument("--model", choices=["3rd-order", "hull"], default="3rd-order",
                    help="the plant's model family: the 3rd-order model (default) or, for a ship with a hull and BEM, "
                         "the hull model (large roll; actuators tank, utank, speed; no --mismatch); the controller "
                         "always predicts with the ship's 3rd-order model")
    mp.add_argument("--no-compile", action="store_true", help="do not compile the NLP (slower solves)")
    mp.add_argument("--quiet", action="store_true", help="no progress on stderr")
    _format_option(mp)
    mp.set_defaults(func=cmd_mpc)

    mc = sub.add_parser("mpc-compare", help="NMPC against baselines over the resonant experiments")
    mc.add_argument("--out", required=True)
    mc.add_argument("--actuators", type=list_of(("tank", "utank", "speed", "heading", "speed+heading"),
                                                 "actuator"), default=["tank", "speed"],
                    help="comma-separated actuators")
    mc.add_argument("--exps", type=exp_list, help="comma-separated experiment ids (default: the 13 resonant)")
    mc.add_argument("--mode", choices=["prevention", "recovery"], default="prevention")
    mc.add_argument("--t-final", type=positive, default=600.0)
    mc.add_argument("--t-engage", type=positive, help="recovery mode: controller switched on [s] (default t_final/2)")
    mc.add_argument("--feedback", choices=["output", "state"], default="output")
    mc.add_argument("--noise", choices=["imu", "none"], default="imu")
    _guidance_option(mc)
    mc.add_argument("--no-compile", action="store_true")
    mc.add_argument("--quiet", action="store_true", help="no progress on stderr")
    mc.set_defaults(func=cmd_mpc_compare)

    sv = sub.add_parser("supervise", help="supervised roll prevention in a JONSWAP sea: the onset monitor engages "
                        "the controller; P(max roll) with and without, engagements, false engagements, cost")
    sv.add_argument("--out", required=True)
    sv.add_argument("--Hs", type=positive, required=True, help="significant wave height [m]")
    sv.add_argument("--Tp", type=positive, required=True, help="peak period [s]")
    sv.add_argument("--U", type=non_negative, required=True, help="ordered ship speed [m/s]")
    sv.add_argument("--gamma", type=positive, default=3.3, help="JONSWAP peak enhancement (default 3.3)")
    sv.add_argument("--band", choices=["extrapolate", "truncate"],
                    help="components outside the coefficient tables: clamp their coefficients (extrapolate, flagged; "
                         "the default) or leave them out (truncate); not with --model hull (every component modelled)")
    sv.add_argument("--actuator", choices=["tank", "utank", "speed"], default="tank")
    sv.add_argument("--controller", choices=["nmpc", "lqr", "rule", "polar"], default="nmpc",
                    help="nmpc (default), lqr (tanks), rule (speed), or polar (speed: order the --polar-map's nearest "
                         "safe speed at the ordered heading)")
    sv.add_argument("--realisations", type=positive_int, default=20)
    sv.add_argument("--hours", type=positive, default=1.0, help="duration of each realisation [h]")
    sv.add_argument("--seed", type=number_type(int, lambda v: v >= 0, "a non-negative integer"), default=1)
    sv.add_argument("--components", type=positive_int, default=30, help="sea components (default 30)")
    sv.add_argument("--feedback", choices=["output", "state"], default="output",
                    help="output: sensors + estimator (default); state: the plant's exact state and wave (labelled)")
    sv.add_argument("--noise", choices=["imu", "none"], default="imu")
    sv.add_argument("--quiet-s", type=positive, default=300.0, help="disengage after this long quiet [s] (default 300)")
    sv.add_argument("--quiet-roll-deg", type=positive, default=3.0, help="quiet: |roll| below this [deg] (default 3)")
    sv.add_argument("--engage-roll-deg", type=off_or_positive, default=5.0,
                    help="also engage when |roll| exceeds this [deg] (default 5; 0: alarms only)")
    sv.add_argument("--alarm-min-roll-deg", type=off_or_positive, default=1.5,
                    help="an alarm engages only if max |roll| over the last minute reached this [deg] (default 1.5; "
                         "0: every alarm engages)")
    sv.add_argument("--phi0-deg", type=finite, default=0.5, help="initial roll [deg] (default 0.5)")
    sv.add_argument("--alarm", choices=["monitor", "on", "off"], default="monitor",
                    help="monitor: the onset monitor engages (default); on: engaged from t = 0 (the unsupervised "
                         "loop); off: never (no control)")
    _guidance_option(sv)
    sv.add_argument("--model", choices=["3rd-order", "hull"], default="3rd-order",
                    help="the plant's model family: the 3rd-order model (default) or, for a ship with a hull and BEM, "
                         "the hull model (large roll, every sea component modelled); the controller always predicts "
                         "with the ship's 3rd-order model")
    _polar_map_options(sv)
    sv.add_argument("--workers", type=positive_int, help="local worker processes (default: all cores)")
    sv.add_argument("--scheduler", help="dask.distributed scheduler address (tcp://HOST:PORT), or 'serial'")
    sv.add_argument("--restart", action="store_true", help="discard the rows of an earlier run in --out")
    sv.add_argument("--no-compile", action="store_true")
    sv.add_argument("--quiet", action="store_true")
    sv.set_defaults(func=cmd_supervise)

    mr = sub.add_parser("mpc-robust", help="robustness study: tank-test plant draws x controllers x feedback")
    mr.add_argument("--out", required=True)
    mr.add_argument("--actuators", type=list_of(("tank", "utank", "speed"), "actuator"),
                    default=["tank", "utank", "speed"])
    mr.add_argument("--exps", type=exp_list, help="comma-separated experiment ids (default: the 13 resonant)")
    mr.add_argument("--draws", type=positive_int, default=5, help="plant draws per experiment (default 5)")
    mr.add_argument("--seed", type=number_type(int, lambda v: v >= 0, "a non-negative integer"), default=1)
    mr.add_argument("--t-final", type=positive, default=600.0)
    mr.add_argument("--mode", choices=["prevention", "recovery"], default="prevention",
                    help="prevention: control from t = 0 (success: max roll after engagement < 5 deg); recovery: "
                         "from --t-engage (success: final roll amplitude < 5 deg)")
    mr.add_argument("--t-engage", type=positive, help="recovery mode: controller switched on [s] (default t_final/2)")
    _guidance_option(mr)
    mr.add_argument("--mismatch", choices=["tank-test", "calibrated"], default="tank-test",
                    help="plant draws: the tank-test ranges, or the calibration's bootstrap replicates")
    mr.add_argument("--workers", type=positive_int, help="local worker processes (default: all cores)")
    mr.add_argument("--scheduler", help="dask.distributed scheduler address (tcp://HOST:PORT), or 'serial'")
    mr.add_argument("--restart", action="store_true", help="discard the rows of an earlier run in --out")
    mr.add_argument("--no-compile", action="store_true")
    mr.add_argument("--quiet", action="store_true")
    mr.set_defaults(func=cmd_mpc_robust)

    sw = sub.add_parser("sweep", help="run a parameter sweep (TOML file) on local processes or a dask cluster")
    sw.add_argument("study", help="sweep file: evaluation = floquet|simulate|closed_loop, [grid] or points")
    sw.add_argument("--out", required=True)
    sw.add_argument("--workers", type=positive_int, help="local worker processes (default: all cores)")
    sw.add_argument("--scheduler", help="dask.distributed scheduler address (tcp://HOST:PORT), or 'serial'")
    sw.add_argument("--extrapolate", action="store_true", help="allow clamped coefficients outside the tables")
    sw.add_argument("--restart", action="store_true", help="discard finished points instead of resuming")
    sw.add_argument("--quiet", action="store_true")
    sw.set_defaults(func=cmd_sweep)

    rp = sub.add_parser("report", help="build an HTML + Markdown report from a TOML study file")
    rp.add_argument("study", nargs="?", help="study file (default: the paper study, reports/paper.toml)")
    rp.add_argument("--out", required=True)
    rp.add_argument("--quiet", action="store_true", help="no progress on stderr")
    rp.set_defaults(func=cmd_report)

    st = sub.add_parser("stability", help="Floquet verdicts for the 22 experiments (floquet_cases.csv) and the "
                        "growth-time table of the edge experiments (edge_experiments.csv)")
    st.add_argument("--test-duration", type=positive, default=1000.0,
                    help="test duration the growth time is compared with [s] (default 1000, the paper's runs)")
    st.add_argument("--out", required=True)
    st.add_argument("--n-steps", type=int_at_least(4), default=96, help="RK4 steps per encounter period")
    st.set_defaults(func=cmd_stability)

    ca_ = sub.add_parser("cache", help="the persistent compile cache: info or clear")
    ca_.add_argument("action", choices=["info", "clear"])
    ca_.set_defaults(func=cmd_cache)

    fm = sub.add_parser("export-fmu", help="the ship as an FMI 3.0 model-exchange FMU (fmpy, OpenModelica, Simulink)")
    fm.add_argument("--out", required=True, help="the .fmu file to write")
    fm.add_argument("--fmi", type=int, choices=[2, 3], default=3, help="FMI version (3; CasADi exports no FMI 2)")
    fm.add_argument("--kind", choices=["model-exchange", "co-simulation"], default="model-exchange",
                    help="FMU kind (model-exchange; CasADi exports no co-simulation FMU)")
    fm.add_argument("--actuator", choices=["none", "utank"], default="none",
                    help="none: the bare ship with a roll-moment input K_u; utank: with the active U-tank (its fluid "
                         "states tau, tau_dot and the pump moment input u_pump)")
    fm.set_defaults(func=cmd_export_fmu)

    sh = sub.add_parser("ship", help="a ship's hull: particulars and hydrostatics, coefficients (Tables 12-16), GZ, "
                        "GM in waves")
    sh.add_argument("action", choices=["info", "coefficients", "gz", "loadings", "gm-waves", "compare-paper", "bem"],
                    help="loadings: the IS Code criteria of every loading condition ([loading] and each "
                         "[loadings.NAME]); any action on one named condition: --ship NAME@LOADING")
    sh.add_argument("--out", required=True, help="output directory")
    sh.add_argument("--omega", type=float_list,
                    help="coefficients: wave frequencies [rad/s] (default: the ship's grid)")
    sh.add_argument("--U", type=float_list, help="coefficients: speeds [m/s] (default: the reference speed)")
    sh.add_argument("--heel-max-deg", type=positive, default=60.0, help="gz: largest heel [deg] (default 60)")
    sh.add_argument("--heel-step-deg", type=positive, default=1.0, help="gz: heel step [deg] (default 1)")
    sh.add_argument("--wavelength-m", type=positive, help="gm-waves: wave length [m] (default L_pp)")
    sh.add_argument("--height-m", type=positive, help="gm-waves: wave height [m] (default 0.0167 L_pp)")
    sh.add_argument("--crest-positions", type=int_at_least(11), default=21,
                    help="gm-waves: crest positions over one wavelength (default 21)")
    sh.add_argument("--extrapolate", action="store_true", help="coefficients: allow speeds outside the declared range")
    _format_option(sh)
    sh.set_defaults(func=cmd_ship)

    for sp_ in sub.choices.values():
        if sp_ is not ca_:
            sp_.add_argument("--ship", help="ship name (container-2007 default, s175, ...) or folder with a ship.toml, "
                             "with @LOADING for a named loading condition ([loadings.LOADING] of its ship.toml) "
                             "(a hull ship's roll damping: Ikeda's method within its limits, measured values "
                             "[hydrodynamics] roll_damping = \"values\" (see roll-decay), or Ikeda outside them "
                             "with [hydrodynamics] accept_ikeda_outside_limits = \"<reason>\"; actuators from "
                             "[actuators], scaled from the ship where not given)")
    return p
