"""The ship in a sea of components: time series and batched Monte Carlo statistics.

Model. Each wave-linear term of eq. (2) is summed over the components (:mod:`prctl.seas.spectra`): the hull-wave
coefficients (Tables 13-15) and the excitation (Table 16) of component i are those of (ω_i, U), its
encounter frequency ω_e,i = ω_i + ω_i² U/g (head seas). Added mass and damping (Tables 10-11) are
frequency-domain quantities of a time-domain model: they are taken at the sea's peak (ω_p, U), the usual
choice for a narrow-banded sea. A retardation-function (Cummins) model would convolve the motion history
with the radiation impulse response instead, and make heave and pitch damping depend on the whole band;
the paper gives coefficients at single frequencies only, so it is not possible from its data.

Numerics. The RK4 step of the paper (h = 1 s by default) with the component phasors (cos ψ_i, sin ψ_i)
carried along and rotated exactly by ω_e,i h/2 per half step (no trigonometric call per step). The nine wave
signals are one matrix-vector product W q with W the (9 × 2N) per-realisation weights; components, phases
and coefficients are parameters, so one compiled function serves all realisations of a given N.

Statistics without samples (:func:`sea_statistics`): per realisation the running max |φ|, the count of
up-crossings of φ through each level (+a, positive slope), the time with |φ| above each level, the first
time |φ| exceeds each level, and the capsize time (the state is frozen after |φ| passes ``capsize_deg``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from prctl._runtime.threads import batch_threads
from prctl.errors import ConditionError, finite_number
from prctl.model.third_order import Condition, ShipModel
from prctl.seas.spectra import Sea
from prctl.seas.waves import HEAD_SEAS, encounter_frequency
from prctl.simulation.integrators import jit_function
from prctl.simulation.simulator import SimulationResult, step_count, truncate_at_failure

__all__ = ["SeaRun", "simulate_sea", "sea_statistics", "SeaStatistics", "DEFAULT_LEVELS_DEG"]

#: roll levels of the statistics [deg]
DEFAULT_LEVELS_DEG = (5.0, 10.0, 20.0, 30.0)


@dataclass(kw_only=True, frozen=True)
class SeaRun:
    """A sea and a ship speed/heading: one value through a run.

    Attributes
    ----------
    sea : Sea
    U : float
        Ship speed [m/s].
    chi : float
        Wave heading [rad] (π = head seas).
    phi0, z0 : float
        Initial roll [rad] and heave [m]; the upright state is an equilibrium in head seas (no direct roll
        excitation), so
        a roll disturbance is needed to reveal instability. Default 0.5°.
    """

    sea: Sea
    U: float
    chi: float = HEAD_SEAS
    phi0: float = float(np.radians(0.5))
    z0: float = 0.0

    def __post_init__(self):
        for n in ("U", "chi", "phi0", "z0"):
            object.__setattr__(self, n, finite_number(n, getattr(self, n)))
        if self.U < 0:
            raise ConditionError(f"ship speed U must be non-negative, got {self.U} m/s")


def _check_run(model: ShipModel, run: SeaRun, extrapolate: bool) -> None:
    """The run's speed and (unless its band policy extrapolates) its frequencies inside the tables."""
    sea, coef = run.sea, model.coefficients
    r = coef.range
    coef.check_speed(run.U, extrapolate=extrapolate)
    if not (extrapolate or sea.band_policy == "extrapolate"):
        omegas = np.concatenate([[sea.omega_peak], sea.omega])
        inside = (omegas >= r.omega_min - 1e-12) & (omegas <= r.omega_max + 1e-12)
        if not inside.all():
            coef.check(float(omegas[~inside][0]), float(np.clip(run.U, r.U_min, r.U_max)))


def _weights_many(model: ShipModel, runs: Sequence[SeaRun], h: float, *, extrapolate: bool):
    """For runs with equally many components N: radiation coefficients C (nc, R), signal weights W (9·2N, R,
    column-major 9 × 2N each), half-step rotations (2N, R), initial phasors (2N, R), extrapolated flags (R,).
    One interpolation and one mapped basis call for all runs."""
    for r in runs:
        _check_run(model, r, extrapolate)
    n = runs[0].sea.n_components
    R = len(runs)
    om = np.concatenate([np.r_[r.sea.omega_peak, r.sea.omega] for r in runs])
    U = np.repeat([r.U for r in runs], n + 1)
    C, flags = model.coefficients.evaluate_many(om, U, extrapolate=True)
    C = C.reshape(C.shape[0], R, n + 1)
    comp = C[:, :, 1:].reshape(C.shape[0], R * n)
    basis = model.signal_basis()
    B = np.array(basis.map(R * n)(comp) if R * n > 1 else basis(comp)).reshape(9, R * n, 2).reshape(9, R, n, 2)
    A = np.stack([r.sea.amplitude for r in runs])  # (R, n)
    W = np.concatenate([A[None, :, :] * B[..., 0], A[None, :, :] * B[..., 1]], axis=2)  # (9, R, 2n)
    W = W.transpose(2, 0, 1).reshape(9 * 2 * n, R)  # column-major 9 × 2n per run
    we = np.stack([r.sea.encounter_frequencies(r.U, r.chi) for r in runs], axis=1)  # (n, R)
    rot = np.concatenate([np.cos(we * h / 2), np.sin(we * h / 2)])
    ph = np.stack([r.sea.phase for r in runs], axis=1)
    q0 = np.concatenate([np.cos(ph), np.sin(ph)])
    # the peak's flag covers the radiation coefficients (taken there); a component's only its wave-linear ones,
    # which depend on (ω, U), not on its encounter frequency
    rg = model.coefficients.range
    comp_out = np.array([not rg.contains(o, u) for o, u in zip(om, U, strict=True)]).reshape(R, n + 1)[:, 1:]
    ex = flags.reshape(R, n + 1)[:, 0] | comp_out.any(axis=1) | np.array([r.sea.extrapolated for r in runs])
    return C[:, :, 0], W, rot, q0, ex


def _weights(model: ShipModel, run: SeaRun, h: float, *, extrapolate: bool):
    """(c_rad, W, R, q0, extrapolated) of one run: :func:`_weights_many` for a single run."""
    c, W, rot, q0, ex = _weights_many(model, [run], h, extrapolate=extrapolate)
    n = run.sea.n_components
    return c[:, 0], W[:, 0].reshape(9, 2 * n, order="F"), rot[:, 0], q0[:, 0], bool(ex[0])


class _SeaStep:
    """One RK4 step in a sea of N components; optional accumulators of the roll statistics."""

    def __init__(self, model: ShipModel, n: int, h: float, n_levels: int):
        nc = model.f.size1_in(2) - 2
        self.n, self.h, self.K = n, h, n_levels
        x = ca.SX.sym("x", 6)
        q = ca.SX.sym("q", 2 * n)
        c = ca.SX.sym("c", nc)
        W = ca.SX.sym("W", 9, 2 * n)
        R = ca.SX.sym("R", 2 * n)
        u0 = ca.DM.zeros(1)

        def rot(v):
            vc, vs, rc, rs = v[:n], v[n:], R[:n], R[n:]
            return ca.vertcat(vc * rc - vs * rs, vs * rc + vc * rs)

        def g(xx, w):
            return model.sea_rhs_expr(xx, u0, c, w)

        qh = rot(q)
        q1 = rot(qh)
        w0, wh, w1 = W @ q, W @ qh, W @ q1
        k1 = g(x, w0)
        k2 = g(x + h / 2 * k1, wh)
        k3 = g(x + h / 2 * k2, wh)
        k4 = g(x + h * k3, w1)
        x1 = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        self.n_p = nc + 9 * 2 * n + 2 * n
        P = ca.vertcat(c, ca.vec(W), R)
        #: plain step (time series): [x6, q] -> [x6, q]
        self.step = ca.Function("sea_step", [ca.vertcat(x, q), P], [ca.vertcat(x1, q1)])
        self.stat_step = None
        if n_levels == 0:
            return
        # statistics step: S = [x6, q, t, max|phi|, upcross(K), t_above(K), t_first(K), t_cap]
        lv = ca.SX.sym("lv", n_levels + 1)  # levels [rad] and the capsize angle [rad]
        t, mx = ca.SX.sym("t"), ca.SX.sym("mx")
        up, ab, fi = ca.SX.sym("up", n_levels), ca.SX.sym("ab", n_levels), ca.SX.sym("fi", n_levels)
        tc = ca.SX.sym("tc")
        frozen = tc >= 0
        xn = ca.if_else(frozen, x, x1)
        qn = ca.if_else(frozen, q, q1)
        p0, p1 = x[1], xn[1]
        a1 = ca.fabs(p1)
        live = 1 - frozen
        lvl = lv[:n_levels]
        up_n = up + live * ((p0 < lvl) * (p1 >= lvl))
        ab_n = ab + live * h * (a1 > lvl)
        fi_n = ca.if_else((fi < 0) * (a1 > lvl) * live, t + h, fi)
        tc_n = ca.if_else((tc < 0) * (a1 > lv[n_levels]), t + h, tc)
        S = ca.vertcat(x, q, t, mx, up, ab, fi, tc)
        Sn = ca.vertcat(xn, qn, t + live * h, ca.fmax(mx, live * a1 + frozen * mx), up_n, ab_n, fi_n, tc_n)
        self.n_s = S.numel()
        self.stat_step = ca.Function("sea_stat_step", [S, ca.vertcat(P, lv)], [Sn])


def _sea_step(model: ShipModel, n: int, h: float, n_levels: int) -> _SeaStep:
    return model.functions.get(("sea_step", n, float(h), n_levels), lambda: _SeaStep(model, n, h, n_levels))


def _series_function(model, n, h, n_steps, compiled):
    def build():
        st = _sea_step(model, n, h, 0)
        acc = st.step.mapaccum("acc", n_steps, [0], [0])
        X0 = ca.MX.sym("X0", 6 + 2 * n)
        P = ca.MX.sym("P", st.n_p)
        return jit_function(f"sea_series_{n}_{n_steps}", [X0, P], [acc(X0, ca.repmat(P, 1, n_steps))],
                            compiled=compiled)
    return model.functions.get(("sea_series", n, float(h), n_steps, compiled), build)


def simulate_sea(model: ShipModel, run: SeaRun, *, t_final: float = 1000.0, h: float = 1.0,
                 extrapolate: bool = False, capsize_deg: float = 60.0, compiled: bool = True) -> SimulationResult:
    """Time series of the ship in the sea of ``run`` (fixed-step RK4, output every ``h`` seconds).

    The returned :class:`~prctl.simulation.simulator.SimulationResult` has the usual states; the last column ψ is the
    encounter phase of the peak frequency, ω_e,p t. ``result.condition`` is a summary :class:`Condition`
    (ω = ω_p, A_w = Hs/2 of the represented sea) with ``extras["sea"]`` the sea's description.
    """
    n_steps = step_count(t_final, h)
    if not capsize_deg > 0:
        raise ConditionError(f"capsize_deg must be positive, got {capsize_deg}")
    c, W, R, q0, flagged = _weights(model, run, h, extrapolate=extrapolate)
    x0 = np.concatenate([[run.z0, run.phi0, 0, 0, 0, 0], q0])
    P = np.concatenate([c, W.ravel(order="F"), R])
    F = _series_function(model, run.sea.n_components, h, n_steps, compiled)
    with np.errstate(all="ignore"):
        traj = np.array(F(x0, P))[:6]
    time = np.arange(n_steps + 1) * h
    wep = float(encounter_frequency(run.sea.omega_peak, run.U, run.chi))
    X = np.concatenate([np.concatenate([x0[:6, None], traj], axis=1), (wep * time)[None, :]], axis=0).T
    t, X, st, msg, te = truncate_at_failure(time, X, np.radians(capsize_deg))
    cond = Condition(omega=run.sea.omega_peak, U=run.U, A_w=run.sea.significant_height / 2, chi=run.chi, z0=run.z0,
                     phi0=run.phi0,
                     label=run.sea.kind, extras={"sea": run.sea.to_dict()})
    return SimulationResult(time=t, states=X, status=st, message=msg, t_event=te, method="rk4", condition=cond,
                            extrapolated=bool(flagged or run.sea.extrapolated))


@dataclass(kw_only=True, frozen=True)
class SeaStatistics:
    """Roll statistics of many realisations over one exposure (no time series kept).

    Attributes
    ----------
    levels_deg : tuple of float
        Roll levels a [deg].
    duration_s : float
        Exposure of each realisation [s].
    max_roll_deg : numpy.ndarray
        Largest |φ| of each realisation [deg], shape (R,).
    upcrossings : numpy.ndarray
        Up-crossings of φ through +a, shape (R, K).
    time_above_s : numpy.ndarray
        Time with |φ| > a [s], shape (R, K).
    first_exceedance_s : numpy.ndarray
        First time |φ| > a [s], NaN if never, shape (R, K).
    capsize_s : numpy.ndarray
        Time |φ| first passed the capsize angle [s], NaN if never (the state is frozen after), shape (R,).
    extrapolated : bool
    """

    levels_deg: tuple
    duration_s: float
    max_roll_deg: np.ndarray
    upcrossings: np.ndarray
    time_above_s: np.ndarray
    first_exceedance_s: np.ndarray
    capsize_s: np.ndarray
    extrapolated: bool

    @property
    def n_realisations(self) -> int:
        return int(self.max_roll_deg.size)

    def exceeded(self) -> np.ndarray:
        """(R, K) booleans: realisation r exceeded level k within the exposure."""
        return ~np.isnan(self.first_exceedance_s)


def _stats_function(model, n, h, n_steps, n_levels, n_real, compiled, threads):
    def build():
        st = _sea_step(model, n, h, n_levels)
        fold = st.stat_step.fold(n_steps)
        S0 = ca.MX.sym("S0", st.n_s)
        P = ca.MX.sym("P", st.n_p + n_levels + 1)
        one = ca.Function("chunk", [S0, P], [fold(S0, ca.repmat(P, 1, n_steps))])
        mapped = one.map(n_real, "thread", threads) if n_real > 1 and threads > 1 else (
            one.map(n_real) if n_real > 1 else one)
        Sa = ca.MX.sym("Sa", st.n_s, n_real)
        Pa = ca.MX.sym("Pa", P.numel(), n_real)
        return jit_function(f"sea_stats_{n}_{n_steps}_{n_levels}_{n_real}_{threads}", [Sa, Pa], [mapped(Sa, Pa)],
                            compiled=compiled)
    return model.functions.get(("sea_stats", n, float(h), n_steps, n_levels, n_real, compiled, threads), build)


def sea_statistics(model: ShipModel, runs: Sequence[SeaRun], *, duration: float, h: float = 1.0,
                   levels_deg: Sequence[float] = DEFAULT_LEVELS_DEG, capsize_deg: float = 60.0,
                   chunk_s: float = 600.0, extrapolate: bool = False, compiled: bool = True,
                   threads: int | None = None) -> SeaStatistics:
    """Roll statistics of many realisations (all with the same number of components) in batched compiled calls.

    Parameters
    ----------
    runs : sequence of SeaRun
        One per realisation (different seeds, seas or speeds; equal ``n_components``).
    duration : float
        Exposure per realisation [s], a whole number of ``h``.
    chunk_s : float
        The run is integrated in chunks of this length (a fold of the step: only the statistics state is
        kept); the chunk function is compiled once per (N, chunk, batch size).
    threads : int, optional
        Threads over the realisations of a batch (default :func:`prctl._runtime.threads.batch_threads`: 2 on this
        machine, 1 in a worker of the study engine's process pool).
    """
    runs = list(runs)
    if not runs:
        raise ConditionError("no realisations to run")
    n = runs[0].sea.n_components
    if any(r.sea.n_components != n for r in runs):
        raise ConditionError("all realisations of a batch need the same number of components")
    levels = tuple(float(v) for v in levels_deg)
    if not levels or any(not (0 < v) for v in levels):
        raise ConditionError("roll levels must be positive degrees")
    n_total = step_count(duration, h)
    n_chunk = min(n_total, max(1, int(round(chunk_s / h))))
    K = len(levels)
    lv = np.radians([*levels, capsize_deg])
    c, W, rot, q0, ex = _weights_many(model, runs, h, extrapolate=extrapolate)
    R = len(runs)
    P = np.vstack([c, W, rot, np.repeat(lv[:, None], R, axis=1)])
    x0 = np.zeros((6, R))
    x0[0], x0[1] = [r.z0 for r in runs], [r.phi0 for r in runs]
    S = np.vstack([x0, q0, np.zeros((1, R)), np.abs(x0[1:2]), np.zeros((2 * K, R)), -np.ones((K + 1, R))])
    flagged = bool(ex.any())
    done = 0
    with np.errstate(all="ignore"):
        while done < n_total:
            m = min(n_chunk, n_total - done)
            nt = batch_threads() if threads is None else int(threads)
            S = np.array(_stats_function(model, n, h, m, K, len(runs), compiled, nt)(S, P))
            done += m
    o = 6 + 2 * n
    mx = np.degrees(S[o + 1])
    up = S[o + 2: o + 2 + K].T
    ab = S[o + 2 + K: o + 2 + 2 * K].T
    fi = S[o + 2 + 2 * K: o + 2 + 3 * K].T
    tc = S[o + 2 + 3 * K]
    return SeaStatistics(levels_deg=levels, duration_s=float(n_total * h), max_roll_deg=mx, upcrossings=up,
                         time_above_s=ab, first_exceedance_s=np.where(fi < 0, np.nan, fi),
                         capsize_s=np.where(tc < 0, np.nan, tc), extrapolated=bool(flagged))


