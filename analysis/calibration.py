"""Calibration of the model to the 22 tank tests, with cross-validation and bootstrap uncertainty.

The paper's model is kept and a few physical groups of its coefficients (:data:`prctl.factors.FACTOR_GROUPS`)
are multiplied by factors fitted to Table 8: the measured maximum roll of the 13 resonant tests and the
outcome (resonant or not) of all 22, each test simulated as in :func:`prctl.analysis.validation.run_validation`
(Tables 6-7 initial conditions, RK4 with h = 1 s, 1000 s; resonant if max |φ| over the last 200 s ≥ 5°).

Objective (declared before any held-out error was looked at, and fixed)::

    J(f) = Σ_{resonant tests} ln²(φ̂_max / φ_max)
         + Σ_{all tests} hinge²,   hinge = max(0, ln m − ln(φ̂_late / 5°))   for a resonant test,
                                           max(0, ln(φ̂_late / 5°) + ln m)   for a non-resonant one,

with φ̂ the simulated maxima (floored at 0.1°, a capsized run counts 60°), φ̂_late the maximum over the
resonance window and m = 1.3 the outcome margin. J is not smooth (a test flips between outcomes), so it
is searched for globally (not guaranteed; see the search diagnostic): a scrambled Sobol sample of the
factor box (log scale, seeded, evaluated in one compiled CasADi batch) and a seeded differential evolution,
then a bounded Nelder-Mead from the sample's best few points and from the evolution's best (each search
alone missed the best point of some folds). Held-out predictions: leave-one-out over the 22 tests (fold k
is fitted without test k, from scratch, no warm start from the full fit) and whole series held out (all
1.5 m, all 3.5 m tests).
Uncertainty: a nonparametric bootstrap over tests (the fit repeated on resampled test sets): the
objective's kinks rule out a Laplace approximation, and the bootstrap shows the multimodality directly.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np
from scipy.optimize import differential_evolution, minimize
from scipy.stats import qmc

from prctl.errors import ConditionError
from prctl.factors import DEFAULT_CALIBRATION_FACTORS, FACTOR_GROUPS, WAVELENGTH_GROUPS, wavelength_scale
from prctl.formats import write_csv
from prctl.integrators import jit_function, rk4_step
from prctl.interp import COEFFICIENT_NAMES
from prctl.model import N_STATES, PARAMETER_LABELS, Condition, ShipModel
from prctl.threads import batch_threads

__all__ = ["CalibrationSettings", "CalibrationResult", "FactorBatch", "Fit", "calibrate", "fit_factors",
           "write_calibration", "DEFAULT_BOUNDS", "DEFAULT_FACTORS", "SERIES", "interval_text", "number_or_dash"]

#: Bounds of each factor and where they come from (physics, not the data):
DEFAULT_BOUNDS: dict[str, tuple[float, float]] = {
    # linear roll damping: Himeno's formulae or decay tests (paper Section 2.1.1); the split of decay damping
    # into a linear and a quadratic part is ill-conditioned, so a factor 5 below to 2 above
    "B44": (0.2, 2.0),
    # quadratic roll damping (eddy/bilge-keel): same source, same reason
    "B44q": (0.2, 3.0),
    # amplitude of the GM variation in waves: Froude-Krylov with the Smith effect, no diffraction or
    # radiation, and the ship's own wave ignored; ± a factor ~2 is the scale of those neglected terms
    "K_zeta_phi": (0.4, 1.3),
    # GM of a tank model: an inclining test gives it to a few per cent
    "K_ph": (0.95, 1.05),
    # the cubic term is a fit of the GZ curve; at 20-25° it depends on the fitted range (prctl's hull
    # ships: cubic within 5 % of the exact GZ only up to ~12°)
    "K_phphph": (0.3, 2.0),
    # roll added inertia: strip theory, ±20 %
    "A44": (0.8, 1.2),
    # the heave/pitch dependence of roll stiffness (second order hydrostatics): ±50 %
    "K_coupling": (0.5, 1.5),
    # the change of the K_ζφ correction per 10 % of wavelength (prctl.factors): at most a factor 1.8, so
    # that across the tests' wavelengths (λ/L 0.91-1.12, two 10 % steps) it spans no more than the K_ζφ box
    # itself (1.8² ≈ 3.2 ≈ 1.3/0.4)
    "K_zeta_phi_wavelength": (1 / 1.8, 1.8),
}

#: The default set: one factor each on damping, excitation and stiffness (three numbers for 22 tests)
DEFAULT_FACTORS = DEFAULT_CALIBRATION_FACTORS

#: whole series held out for the extrapolation check: name -> predicate on the experiment
SERIES = {"A_w=1.5m": lambda e: e.A_w == 1.5, "A_w=3.5m": lambda e: e.A_w == 3.5}

_CAPSIZE_DEG = 60.0
_FLOOR_DEG = 0.1


@dataclass(frozen=True, kw_only=True)
class CalibrationSettings:
    """What a calibration run does (every field is in its summary).

    Attributes
    ----------
    factors : tuple of str
        Groups of :data:`~prctl.factors.FACTOR_GROUPS` to fit.
    bounds : mapping
        (lower, upper) of each factor; default :data:`DEFAULT_BOUNDS`.
    margin : float
        Outcome margin m > 1 of the objective (a ratio about the 5° threshold).
    samples, starts : int
        Size of the scrambled Sobol sample of the factor box (log scale) and the number of its best points
        a bounded Nelder-Mead starts from.
    generations : int
        Generations of the differential evolution whose best point is one more Nelder-Mead start (0: none).
    bootstrap : int
        Bootstrap replicates (0: none).
    seed : int
        Seed of the optimiser and of the bootstrap's resampling.
    t_final, h, resonance_deg, window : float
        The simulation of each test [s, s, deg, s], as in the validation.
    """

    factors: tuple = DEFAULT_FACTORS
    bounds: dict = field(default_factory=lambda: dict(DEFAULT_BOUNDS))
    margin: float = 1.3
    samples: int = 4096
    starts: int = 8
    generations: int = 60
    bootstrap: int = 30
    seed: int = 1
    t_final: float = 1000.0
    h: float = 1.0
    resonance_deg: float = 5.0
    window: float = 200.0

    def __post_init__(self):
        f = tuple(self.factors)
        object.__setattr__(self, "factors", f)
        if not f or len(set(f)) != len(f):
            raise ConditionError(f"factors must be distinct names, got {', '.join(f) or 'none'}")
        for n in f:
            if n not in FACTOR_GROUPS:
                raise ConditionError(f"unknown factor {n!r}; known: {', '.join(FACTOR_GROUPS)}")
            lo, hi = self.bounds.get(n, (None, None))
            if lo is None or not (0 < lo < 1 < hi and np.isfinite(hi)):
                raise ConditionError(f"bounds of {n} must satisfy 0 < lower < 1 < upper, got {lo}, {hi}")
        if not (self.margin > 1 and np.isfinite(self.margin)):
            raise ConditionError(f"margin must be > 1, got {self.margin}")
        for n in ("samples", "starts"):
            if int(getattr(self, n)) < 1:
                raise ConditionError(f"{n} must be a positive integer, got {getattr(self, n)}")
        if int(self.samples) & (int(self.samples) - 1):
            raise ConditionError(f"samples must be a power of 2 (a Sobol sample's balance), got {self.samples}")
        if int(self.generations) < 0:
            raise ConditionError(f"generations must be >= 0, got {self.generations}")
        if int(self.bootstrap) < 0:
            raise ConditionError(f"bootstrap must be >= 0, got {self.bootstrap}")
        n = self.t_final / self.h
        if not (self.h > 0 and self.t_final > self.window > 0 and abs(n - round(n)) < 1e-9):
            raise ConditionError("t_final must be a whole number of steps h and longer than the window")

    def summary(self) -> dict:
        d = asdict(self)
        d["factors"] = list(self.factors)
        d["bounds"] = {k: list(self.bounds[k]) for k in self.factors}
        return d


class FactorBatch:
    """Maxima of |φ| of many (test, factors) pairs in one compiled call.

    For each column: RK4 of eq. (2) with h and t_final of the settings, the model's coefficients at the
    test's condition times the factors; returns max |φ| over the run and over the last ``window`` seconds
    [rad]. The same arithmetic as :func:`prctl.simulate.simulate_batch` on
    :func:`prctl.factors.apply_factors` (checked in the tests).
    """

    def __init__(self, model: ShipModel, *, h: float, t_final: float, window: float, widths=(22, 176)):
        self.model = model
        self.widths = tuple(sorted(int(w) for w in widths))
        n = int(round(t_final / h))
        nf = len(FACTOR_GROUPS)
        nc = len(COEFFICIENT_NAMES)
        x = ca.SX.sym("x", N_STATES)
        p = ca.SX.sym("p", len(PARAMETER_LABELS))
        f = ca.SX.sym("f", nf)
        scale = [None] * nc
        tau_terms = []
        r = model.restoring
        for j, (names, restoring) in enumerate(FACTOR_GROUPS.values()):
            for name in names:
                if restoring:  # restoring terms enter as -c_res: add -(f - 1) × the term
                    term = {"K_ph": x[1], "K_phphph": x[1] ** 3 / 6, "K_zph": x[0] * x[1],
                            "K_phth": x[1] * x[2]}[name]
                    tau_terms.append(-(f[j] - 1) * r[name] * term)
                else:
                    k = COEFFICIENT_NAMES.index(name)
                    scale[k] = f[j] if scale[k] is None else scale[k] * f[j]
        c = ca.vertcat(*[p[k] if scale[k] is None else p[k] * scale[k] for k in range(nc)])
        tau = ca.vertcat(0, sum(tau_terms, 0), 0)
        u0 = ca.SX.sym("u0", 0)  # no input: the factors ride in the step's parameter vector [p; f]
        rhs = ca.Function("rhs", [x, u0, ca.vertcat(p, f)],
                          [model.rhs_expr(x, ca.DM.zeros(1), c, p[nc], p[nc + 1], tau)])
        rk4 = rk4_step(rhs, h)
        xa = ca.SX.sym("xa", N_STATES + 2)
        late = ca.SX.sym("late")  # 1 inside the resonance window
        xs = rk4(xa[:N_STATES], u0, ca.vertcat(p, f))
        mx = ca.fmax(xa[N_STATES], ca.fabs(xs[1]))
        ml = ca.if_else(late > 0, ca.fmax(xa[N_STATES + 1], ca.fabs(xs[1])), xa[N_STATES + 1])
        step = ca.Function("step", [xa, late, p, f], [ca.vertcat(xs, mx, ml)])
        acc = step.mapaccum("acc", n, [0], [0])
        t_step = np.arange(1, n + 1) * h
        # the validation's window is t >= t_end - window, which includes the state at that time
        late_flags = ca.DM((t_step >= t_final - window - 1e-9).astype(float)).T
        X0 = ca.MX.sym("X0", N_STATES + 2)
        P = ca.MX.sym("P", p.numel())
        F = ca.MX.sym("F", nf)
        out = acc(X0, late_flags, ca.repmat(P, 1, n), ca.repmat(F, 1, n))
        one = ca.Function("one", [X0, P, F], [out[N_STATES:, -1]])
        self._fns = {}
        nt = batch_threads()
        for w in self.widths:
            mapped = one.map(w, "thread", nt) if nt > 1 else one.map(w)
            Xa = ca.MX.sym("Xa", N_STATES + 2, w)
            Pa = ca.MX.sym("Pa", p.numel(), w)
            Fa = ca.MX.sym("Fa", nf, w)
            self._fns[w] = jit_function(f"calibration_batch_{w}_{n}", [Xa, Pa, Fa], [mapped(Xa, Pa, Fa)])

    def __call__(self, conditions: Sequence[Condition], factors: np.ndarray) -> np.ndarray:
        """(max |φ|, late max |φ|) [deg], shape (2, n_factor_sets, n_conditions); factor sets are rows of
        ``factors`` in the order of :data:`FACTOR_GROUPS`."""
        factors = np.asarray(factors, dtype=float)
        if factors.ndim == 3:  # (factor sets, conditions, groups): factors that vary with the condition
            per_test = factors
        else:
            factors = np.atleast_2d(factors)
            per_test = np.broadcast_to(factors[:, None, :], (factors.shape[0], len(conditions), factors.shape[1]))
        params = self.model.parameters_many(list(conditions))
        P = np.stack([q for q, _ in params], axis=1)
        X = np.zeros((N_STATES + 2, len(conditions)))
        for j, c in enumerate(conditions):
            X[:N_STATES, j] = c.initial_state()
            X[N_STATES, j] = abs(c.phi0)  # the maximum includes the initial state, as the validation's
        K, n = per_test.shape[0], len(conditions)
        total = K * n
        flat = per_test.reshape(total, -1)
        out = np.empty((2, total))
        idx_c = np.tile(np.arange(n), K)
        s = 0
        while s < total:
            w = next((w for w in self.widths if w >= total - s), self.widths[-1])
            e = min(w, total - s)
            sel = np.arange(s, s + w)
            sel = np.where(sel < total, sel, s)  # pad with the first column of the chunk
            with np.errstate(all="ignore"):
                r = np.array(self._fns[w](X[:, idx_c[sel]], P[:, idx_c[sel]], flat[sel].T))
            out[:, s:s + e] = r[:, :e]
            s += e
        deg = np.degrees(out)
        bad = ~np.isfinite(deg) | (deg > _CAPSIZE_DEG)
        deg = np.where(bad, _CAPSIZE_DEG, deg)
        return deg.reshape(2, K, n)


@dataclass(kw_only=True, frozen=True)
class Fit:
    """One fit: the factors (by name), the objective's value and the optimiser's account."""

    factors: dict
    objective: float
    evaluations: int
    message: str


class _Problem:
    """The 22 tests of a model and the objective on any subset of them."""

    def __init__(self, model: ShipModel, settings: CalibrationSettings, *, measured: np.ndarray | None = None):
        self.settings = settings
        self.model = model
        self.experiments = tuple(model.require_experiments("calibrate"))
        self.conditions = [Condition.from_experiment(e) for e in self.experiments]
        self.omega = np.array([c.omega for c in self.conditions])
        self.measured = (np.array([e.max_roll_exp_deg for e in self.experiments]) if measured is None
                         else np.asarray(measured, dtype=float))
        self.resonant = self.measured >= settings.resonance_deg
        self.batch = model.functions.get(
            ("calibration", settings.h, settings.t_final, settings.window),
            lambda: FactorBatch(model, h=settings.h, t_final=settings.t_final, window=settings.window))
        self.order = tuple(FACTOR_GROUPS)
        self.index = [self.order.index(n) for n in settings.factors]
        self.lower = np.array([settings.bounds[n][0] for n in settings.factors])
        self.upper = np.array([settings.bounds[n][1] for n in settings.factors])

    def full(self, x: np.ndarray, tests: np.ndarray) -> np.ndarray:
        """The factors of all :data:`FACTOR_GROUPS` (1 where not fitted) of each test, shape (rows of ``x``,
        tests, groups): a wavelength group multiplies its constant group by :func:`wavelength_scale` at the
        test's wave frequency."""
        x = np.atleast_2d(x)
        F = np.ones((x.shape[0], len(tests), len(self.order)))
        F[:, :, self.index] = x[:, None, :]
        for g, (base, _) in WAVELENGTH_GROUPS.items():
            j = self.order.index(g)
            if g in self.settings.factors:
                F[:, :, self.order.index(base)] *= wavelength_scale(self.model, F[:, :, j], self.omega[tests])
        return F

    def simulate(self, x: np.ndarray, tests: np.ndarray | None = None) -> np.ndarray:
        tests = np.arange(len(self.conditions)) if tests is None else np.asarray(tests)
        return self.batch([self.conditions[i] for i in tests], self.full(x, tests))

    def objective_from(self, sims: np.ndarray, tests: np.ndarray, measured: np.ndarray) -> np.ndarray:
        s = self.settings
        mx = np.maximum(sims[0], _FLOOR_DEG)
        late = np.log(np.maximum(sims[1], _FLOOR_DEG) / s.resonance_deg)
        res = measured[tests] >= s.resonance_deg
        lm = np.log(s.margin)
        err = np.where(res, np.log(mx / np.where(res, measured[tests], 1.0)) ** 2, 0.0)
        hinge = np.where(res, np.maximum(0.0, lm - late), np.maximum(0.0, late + lm))
        return (err + hinge**2).sum(axis=1)

    def objective(self, X: np.ndarray, tests: np.ndarray, measured: np.ndarray) -> np.ndarray:
        """J of each row of ``X`` on ``tests`` (indices; repeats allowed, as in a bootstrap sample)."""
        return self.objective_from(self.simulate(X, tests), tests, measured)


def fit_factors(problem: _Problem, tests: np.ndarray, *, seed: int, measured: np.ndarray | None = None) -> Fit:
    """Minimise J over the factors on ``tests`` only (Sobol sample, differential evolution, Nelder-Mead; seeded,
    from scratch).

    Only ``measured[tests]`` is read: a fold that leaves test k out never sees its value.
    """
    s = problem.settings
    tests = np.asarray(tests, dtype=int)
    meas = problem.measured if measured is None else measured
    visible = np.full(meas.shape, np.nan)
    visible[tests] = meas[tests]  # the other tests' values are not even in memory of the objective

    def J(X):  # scipy's vectorised call: X has shape (n_factors, n_members)
        return problem.objective(np.asarray(X).T, tests, visible)

    bounds = list(zip(problem.lower, problem.upper, strict=True))
    lo, hi = problem.lower, problem.upper
    # J is rugged (a test flips outcome, a slow onset's maximum jumps): a scrambled Sobol sample of the box in
    # log-factors (one batched call), then a bounded Nelder-Mead from each of the best few points
    sob = qmc.Sobol(len(bounds), scramble=True, seed=seed).random_base2(int(s.samples).bit_length() - 1)
    X = np.exp(np.log(lo) + sob * (np.log(hi) - np.log(lo)))
    j0 = J(X.T)
    # and a differential evolution (seeded, its population in batched calls) as one more start: neither
    # search alone found the best point of every fold in the measurements of this module's development
    starts = [X[i] for i in np.argsort(j0)[: s.starts]]
    n_de = 0
    if s.generations:
        de = differential_evolution(J, bounds, vectorized=True, updating="deferred", seed=seed, popsize=8,
                                    maxiter=int(s.generations), tol=0.0, polish=False, init="latinhypercube")
        starts.append(de.x)
        n_de = int(de.nfev)
    best = []
    for x0 in starts:
        p = minimize(lambda x: float(J(np.asarray(x)[:, None])[0]), x0, method="Nelder-Mead", bounds=bounds,
                     options={"maxfev": 150 * len(bounds), "xatol": 1e-4, "fatol": 1e-6})
        best.append((float(p.fun), tuple(p.x), int(p.nfev)))
    fun, x, _ = min(best)
    nfev = s.samples + n_de + sum(b[2] for b in best)
    return Fit(factors={n: float(v) for n, v in zip(s.factors, x, strict=True)}, objective=fun, evaluations=nfev,
               message=f"Sobol sample of {s.samples} and differential evolution; Nelder-Mead from the best {s.starts} "
               "sampled points and from the evolution's best")


@dataclass(kw_only=True, frozen=True)
class CalibrationResult:
    """Everything :func:`calibrate` computed (labelled; :func:`write_calibration` writes it)."""

    ship: str
    settings: CalibrationSettings
    fit: Fit
    rows: tuple  # per test: dicts (see LOO_COLUMNS)
    scores: dict  # paper_model, in_sample, loo, series -> metrics
    holdout: dict  # series name -> {"fit": Fit, "tests": [...], metrics}
    bootstrap: tuple  # replicate factor dicts
    spread: dict
    correlation: dict
    loo_factors: dict = field(default_factory=dict)  # test -> the factors of the fold that left it out
    search: dict = field(default_factory=dict)  # test -> the fold's objective and the search diagnostic


LOO_COLUMNS = ("exp", "A_w_m", "U_m_s", "omega_rad_s", "tuning", "max_roll_exp_deg", "resonance_exp",
               "paper_max_roll_deg", "paper_resonance", "fit_max_roll_deg", "fit_resonance",
               "loo_max_roll_deg", "loo_resonance", "loo_error_pct", "paper_error_pct",
               "interval_lo_deg", "interval_hi_deg", "series_max_roll_deg", "series_resonance")


def _scores(pred_max, pred_res, measured, resonant) -> dict:
    err = 100 * (pred_max - measured) / measured
    return {
        "mean_abs_error_pct": float(np.mean(np.abs(err[resonant]))),
        "true_positives": int(np.sum(pred_res & resonant)),
        "false_positives": int(np.sum(pred_res & ~resonant)),
        "true_negatives": int(np.sum(~pred_res & ~resonant)),
        "false_negatives": int(np.sum(~pred_res & resonant)),
    }


def calibrate(model: ShipModel | None = None, settings: CalibrationSettings | None = None, *,
              measured: np.ndarray | None = None, folds: Sequence[int] | None = None,
              progress=None) -> CalibrationResult:
    """Fit the factors on all tests, cross-validate (LOO and held-out series) and bootstrap them.

    Parameters
    ----------
    model : ShipModel, optional
        The model the factors correct (default: the paper's); it must have the tank experiments.
    settings : CalibrationSettings
    measured : array, optional
        Measured maxima [deg] in the order of the model's experiments (default: Table 8; the tests'
        check that fold k ignores test k replaces one value).
    folds : sequence of int, optional
        Which leave-one-out folds to run (indices into the experiments; default all).
    progress : callable, optional
        ``progress(text)`` after each fit.
    """
    model = model or ShipModel()
    s = settings or CalibrationSettings()
    prob = _Problem(model, s, measured=measured)
    meas, res = prob.measured, prob.resonant
    n = len(prob.conditions)
    every = np.arange(n)
    say = progress or (lambda _t: None)
    threshold_deg = s.resonance_deg

    fit = fit_factors(prob, every, seed=s.seed)
    say(f"fit on all {n} tests: J = {fit.objective:.4g}")
    x_fit = np.array([fit.factors[k] for k in s.factors])
    ones = np.ones(len(s.factors))
    sim = prob.simulate(np.vstack([ones, x_fit]))
    paper_max, fit_max = sim[0, 0], sim[0, 1]
    paper_res, fit_res = sim[1, 0] >= threshold_deg, sim[1, 1] >= threshold_deg

    folds = list(range(n)) if folds is None else [int(k) for k in folds]
    loo_max = np.full(n, np.nan)
    loo_late = np.full(n, np.nan)
    loo_factors = {}
    search = {}
    for k in folds:
        others = np.delete(every, k)
        f = fit_factors(prob, others, seed=s.seed)
        xk = np.array([f.factors[q] for q in s.factors])
        r = prob.simulate(xk, np.array([k]))
        loo_max[k], loo_late[k] = r[0, 0, 0], r[1, 0, 0]
        loo_factors[int(prob.experiments[k].exp)] = f.factors
        # a diagnostic of the search only (never used for a prediction): fold k's objective at the full fit's
        # factors; if it is lower than at the fold's own optimum, the fold's search missed a better point
        j_full = float(prob.objective(x_fit[None, :], others, meas)[0])
        search[int(prob.experiments[k].exp)] = {"objective": f.objective, "objective_at_full_fit": j_full,
                                                "missed": bool(j_full < f.objective - 1e-9)}
        say(f"LOO fold {k + 1}/{n} (test {prob.experiments[k].exp}): J = {f.objective:.4g}")

    holdout = {}
    ser_max = np.full(n, np.nan)
    ser_late = np.full(n, np.nan)
    for name, pred in SERIES.items():
        held = np.array([i for i, e in enumerate(prob.experiments) if pred(e)])
        f = fit_factors(prob, np.setdiff1d(every, held), seed=s.seed)
        r = prob.simulate(np.array([f.factors[q] for q in s.factors]), held)
        ser_max[held], ser_late[held] = r[0, 0], r[1, 0]
        holdout[name] = {"tests": [int(prob.experiments[i].exp) for i in held], "factors": f.factors,
                         **_scores(r[0, 0], r[1, 0] >= threshold_deg, meas[held], res[held])}
        say(f"series {name} held out: J = {f.objective:.4g}")

    rng = np.random.default_rng(s.seed)
    boot = []
    for b in range(int(s.bootstrap)):
        sample = rng.integers(0, n, n)
        f = fit_factors(prob, sample, seed=s.seed + 1 + b)
        boot.append(f.factors)
        say(f"bootstrap {b + 1}/{s.bootstrap}: J = {f.objective:.4g}")
    lo = hi = np.full(n, np.nan)
    spread, corr = {}, {}
    if boot:
        XB = np.array([[d[q] for q in s.factors] for d in boot])
        pb = prob.simulate(XB)[0]  # (B, n) maxima of every test under each replicate
        # predictive interval: the replicate's prediction times a held-out log error of a resonant test
        done = np.isfinite(loo_max) & res
        resid = np.log(np.maximum(loo_max[done], _FLOOR_DEG) / meas[done]) if done.any() else np.zeros(1)
        samples = pb[:, :, None] * np.exp(resid)[None, None, :]
        lo = np.percentile(samples, 5, axis=(0, 2))
        hi = np.percentile(samples, 95, axis=(0, 2))
        L = np.log(XB)
        for j, q in enumerate(s.factors):
            spread[q] = {"median": float(np.median(XB[:, j])), "p05": float(np.percentile(XB[:, j], 5)),
                         "p95": float(np.percentile(XB[:, j], 95)), "log_std": float(np.std(L[:, j], ddof=1))
                         if len(boot) > 1 else 0.0}
        C = np.corrcoef(L.T) if len(boot) > 2 and len(s.factors) > 1 else np.eye(len(s.factors))
        corr = {a: {b: float(C[i, j]) for j, b in enumerate(s.factors)} for i, a in enumerate(s.factors)}

    tuning = np.array([c.omega_e for c in prob.conditions]) / model.roll_natural_frequency()
    rows = []
    for i, e in enumerate(prob.experiments):
        rows.append({
            "exp": int(e.exp), "A_w_m": e.A_w, "U_m_s": e.U, "omega_rad_s": e.omega, "tuning": float(tuning[i]),
            "max_roll_exp_deg": float(meas[i]), "resonance_exp": bool(res[i]),
            "paper_max_roll_deg": float(paper_max[i]), "paper_resonance": bool(paper_res[i]),
            "fit_max_roll_deg": float(fit_max[i]), "fit_resonance": bool(fit_res[i]),
            "loo_max_roll_deg": float(loo_max[i]), "loo_resonance": bool(loo_late[i] >= threshold_deg)
            if np.isfinite(loo_late[i]) else None,
            "loo_error_pct": float(100 * (loo_max[i] - meas[i]) / meas[i]),
            "paper_error_pct": float(100 * (paper_max[i] - meas[i]) / meas[i]),
            "interval_lo_deg": float(lo[i]), "interval_hi_deg": float(hi[i]),
            "series_max_roll_deg": float(ser_max[i]),
            "series_resonance": bool(ser_late[i] >= threshold_deg) if np.isfinite(ser_late[i]) else None,
        })
    scores = {"paper_model": _scores(paper_max, paper_res, meas, res),
              "in_sample": _scores(fit_max, fit_res, meas, res)}
    if len(folds) == n:
        scores["loo"] = _scores(loo_max, loo_late >= threshold_deg, meas, res)
    return CalibrationResult(ship=model.ship, settings=s, fit=fit, rows=tuple(rows), scores=scores, holdout=holdout,
                             bootstrap=tuple(boot), spread=spread, correlation=corr,
                             loo_factors=loo_factors, search=search)


def write_calibration(result: CalibrationResult, out: str | Path, *, ship_name: str | None = None,
                      figures: bool = True) -> list[Path]:
    """Write ``summary.json``, ``loo.csv``, ``loo.md``, ``bootstrap.csv``, a ready ship definition
    ``ship/ship.toml`` (with ``bootstrap.csv`` beside it) and the redrawn Figure 24 into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    s = result.settings
    written = []
    written.append(write_csv(out / "loo.csv", list(result.rows), list(LOO_COLUMNS), float_fmt=".6g"))
    factors = {"fit": result.fit.factors, "objective": result.fit.objective, "spread": result.spread,
               "correlation_log": result.correlation, "bootstrap_replicates": len(result.bootstrap)}
    summary = {
        "ship": result.ship, "settings": s.summary(), "objective": _OBJECTIVE_TEXT,
        "factors": factors,
        "paper_model": {**result.scores["paper_model"], "factors": {k: 1.0 for k in s.factors}},
        "in_sample": {**result.scores["in_sample"], "factors": factors},
        "loo": ({**result.scores["loo"], "factors": factors} if "loo" in result.scores else None),
        "holdout_series": result.holdout,
        "loo_factors": result.loo_factors,
        "search_diagnostic": {
            "folds_missed": [k for k, v in result.search.items() if v["missed"]],
            "note": "per fold, its objective at its own optimum and at the full fit's factors (evaluated on the "
                    "fold's 21 tests after the fold's prediction was made; not used for any prediction): a lower "
                    "value at the full fit means the fold's global search missed a better point",
            "folds": result.search},
        "range": "the 22 tests span omega 0.4425-0.4893 rad/s, U 4.66-7.67 m/s, A_w 1.5-3.5 m (Tables 6-8); "
                 "the factors are fitted there and are not known to hold outside",
    }
    p = out / "summary.json"
    p.write_text(json.dumps(summary, indent=2, allow_nan=False))
    written.append(p)
    p = out / "loo.md"
    p.write_text(calibration_markdown(result))
    written.append(p)
    p = out / "bootstrap.csv"
    _write_bootstrap(p, result)
    written.append(p)
    shipdir = out / "ship"
    shipdir.mkdir(exist_ok=True)
    written += write_ship_definition(result, shipdir, name=ship_name or f"{result.ship}-calibrated")
    if figures:
        from prctl.analysis.plots import plot_calibration_figure24

        written.append(plot_calibration_figure24(result, out / "figure24_calibrated.png"))
    return written


_OBJECTIVE_TEXT = ("J = sum over resonant tests of ln^2(sim max / measured max) + sum over all tests of a squared "
                   "hinge on ln(sim max over the last window / threshold) with margin ln(m); fixed before any "
                   "held-out error was computed")


def _write_bootstrap(path: Path, result: CalibrationResult) -> None:
    write_csv(path, [{"replicate": i, **d} for i, d in enumerate(result.bootstrap)],
              ["replicate", *result.settings.factors], float_fmt=".9g")


def write_ship_definition(result: CalibrationResult, folder: Path, *, name: str) -> list[Path]:
    """A ``ship.toml`` of kind ``tables`` whose ``[calibration]`` holds the fitted factors, and its
    ``bootstrap.csv`` (the replicates a ``--mismatch calibrated`` plant is drawn from)."""
    folder = Path(folder)
    s = result.settings
    fac = ", ".join(f"{k} = {v:.9g}" for k, v in result.fit.factors.items())
    sc = result.scores
    loo = sc.get("loo")
    lines = [
        "# The paper's container ship with correction factors fitted to the 22 tank tests (prctl calibrate).",
        f'name = "{name}"',
        'kind = "tables"',
        f'description = "{result.ship} with factors on {", ".join(s.factors)} fitted to Table 8 (prctl calibrate)"',
        'tables = "../.."',
        "",
        "[particulars]",
        "L_pp_m = 281.0",
        "B_m = 32.26",
        "T_m = 11.75",
        "",
        "[calibration]",
        f"factors = {{ {fac} }}",
        'bootstrap = "bootstrap.csv"',
        f"objective = {result.fit.objective:.9g}",
        f"in_sample_mean_abs_error_pct = {sc['in_sample']['mean_abs_error_pct']:.4g}",
    ]
    if loo:
        lines += [f"loo_mean_abs_error_pct = {loo['mean_abs_error_pct']:.4g}",
                  f"loo_false_positives = {loo['false_positives']}", f"loo_false_negatives = {loo['false_negatives']}"]
    lines += [
        f'settings = "samples {s.samples}, starts {s.starts}, generations {s.generations}, '
        f'bootstrap {s.bootstrap}, seed {s.seed}, '
        f'margin {s.margin:g}, RK4 h = {s.h:g} s, {s.t_final:g} s"',
        "",
        "[provenance]",
        'coefficients = "Holden et al. (2007) Tables 9-16, times the factors of [calibration]"',
        'calibration = "prctl calibrate: fitted to the measured maxima and outcomes of Table 8 (MARINTEK tank '
        'tests); valid within omega 0.4425-0.4893 rad/s, U 4.66-7.67 m/s, A_w 1.5-3.5 m"',
        'experiments = "the 22 MARINTEK tank tests of Tables 6-8"',
        "",
    ]
    p = folder / "ship.toml"
    p.write_text("\n".join(lines))
    b = folder / "bootstrap.csv"
    _write_bootstrap(b, result)
    return [p, b]


def number_or_dash(v, fmt: str = ".3f") -> str:
    """``v`` formatted, or a dash where there is no number (no bootstrap: no spread, no interval)."""
    return "–" if v is None or not np.isfinite(v) else format(v, fmt)


def interval_text(row: dict, fmt: str = ".1f") -> str:
    """A test's 90 % prediction interval [deg] as "lo-hi", or a dash without a bootstrap."""
    lo, hi = row["interval_lo_deg"], row["interval_hi_deg"]
    return "–" if not (np.isfinite(lo) and np.isfinite(hi)) else f"{lo:{fmt}}-{hi:{fmt}}"


def calibration_markdown(result: CalibrationResult) -> str:
    s = result.settings
    sc = result.scores
    lines = [f"Calibration of {result.ship}: factors on {', '.join(s.factors)} (bounds "
             + "; ".join(f"{k} {s.bounds[k][0]:g}-{s.bounds[k][1]:g}" for k in s.factors)
             + f"), objective J = {result.fit.objective:.4g} on all 22 tests.", "",
             "| factor | fit (all 22) | bootstrap median | 5 % | 95 % |", "|---|---|---|---|---|"]
    for k in s.factors:
        sp = result.spread.get(k, {})
        lines.append(f"| {k} | {result.fit.factors[k]:.3f} | {number_or_dash(sp.get('median'))} | "
                     f"{number_or_dash(sp.get('p05'))} | {number_or_dash(sp.get('p95'))} |")
    lines += ["", "| model | mean abs error, 13 resonant tests [%] | TP | FP | TN | FN |", "|---|---|---|---|---|---|"]
    for key, label in (("paper_model", "paper's model"), ("in_sample", "calibrated, in sample"),
                       ("loo", "calibrated, leave-one-out")):
        if key in sc:
            m = sc[key]
            lines.append(f"| {label} | {m['mean_abs_error_pct']:.1f} | {m['true_positives']} | "
                         f"{m['false_positives']} | {m['true_negatives']} | {m['false_negatives']} |")
    for name, h in result.holdout.items():
        lines.append(f"| calibrated, series {name} held out ({len(h['tests'])} tests) | "
                     f"{h['mean_abs_error_pct']:.1f} | {h['true_positives']} | {h['false_positives']} | "
                     f"{h['true_negatives']} | {h['false_negatives']} |")
    lines += ["", "| exp | A_w [m] | ω_e/ω_0 | measured [°] | paper [°] | fit [°] | LOO [°] | LOO error [%] | "
              "90 % interval [°] | outcome tank / paper / LOO |", "|---|---|---|---|---|---|---|---|---|---|"]
    yn = {True: "R", False: "-", None: "?"}
    for r in sorted(result.rows, key=lambda r: (r["A_w_m"], r["tuning"])):
        lines.append(f"| {r['exp']} | {r['A_w_m']:.1f} | {r['tuning']:.3f} | {r['max_roll_exp_deg']:.2f} | "
                     f"{r['paper_max_roll_deg']:.2f} | {r['fit_max_roll_deg']:.2f} | {r['loo_max_roll_deg']:.2f} | "
                     f"{r['loo_error_pct']:.1f} | {interval_text(r)} | "
                     f"{yn[r['resonance_exp']]} / {yn[r['paper_resonance']]} / {yn[r['loo_resonance']]} |")
    lines += ["", "R = resonant (max |φ| over the last 200 s ≥ 5°). The interval combines the bootstrap replicates' "
              "predictions with the leave-one-out log errors of the resonant tests."]
    return "\n".join(lines) + "\n"
