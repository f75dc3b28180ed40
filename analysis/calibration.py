"""Calibration of the model to the 22 tank tests, with cross-validation and bootstrap uncertainty.

The paper's model is kept and a few physical groups of its coefficients (:data:`prctl.model.factors.FACTOR_GROUPS`)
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

Honesty checks (issue 29): every fit may be the best of several seeded searches by its own objective
(``seeds``); the choice of the factor set is itself cross-validated (:func:`nested_cv`: in each outer fold an
inner CV on the outer training tests chooses among ``candidates``, the outer test fold never seen); the
factors' boxes are :data:`PHYSICAL_BOUNDS`, each with its source (physics and the project's own hull data); and
every claimed improvement over the paper's model is tested paired on the resonant tests (:func:`paired_test`:
Wilcoxon signed-rank and a t interval of the mean improvement).
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import casadi as ca
import numpy as np
from scipy.optimize import differential_evolution, minimize
from scipy.stats import qmc

from prctl._runtime.formats import write_csv
from prctl._runtime.threads import batch_threads
from prctl.errors import ConditionError
from prctl.model.coefficients import COEFFICIENT_NAMES
from prctl.model.factors import DEFAULT_CALIBRATION_FACTORS, FACTOR_GROUPS, WAVELENGTH_GROUPS, wavelength_scale
from prctl.model.third_order import N_STATES, PARAMETER_LABELS, Condition, ShipModel
from prctl.simulation.integrators import jit_function, rk4_step

from .validation import tank_scores

__all__ = ["CalibrationSettings", "CalibrationResult", "FactorBatch", "Fit", "calibrate", "fit_factors",
           "write_calibration", "DEFAULT_BOUNDS", "DEFAULT_FACTORS", "SERIES", "interval_text", "number_or_dash",
           "FactorBound", "PHYSICAL_BOUNDS", "DEFAULT_CANDIDATES", "bound_sources", "fit_best", "nested_cv",
           "inner_cv_select", "stratified_folds", "check_folds", "paired_test", "ikeda_damping_floor",
           "kzp_wavelength_trends"]

@dataclass(frozen=True)
class FactorBound:
    """The box of one factor and where it comes from (physics or the project's own hull data, never the tank)."""

    lower: float
    upper: float
    source: str


#: Ikeda's friction + eddy roll damping of the paper's ship, as a fraction of the paper's linear B44: the largest
#: over the 22 tests of (B_F + B_E) / B44(ω_e) with B_F, B_E from :func:`prctl.hull.ikeda.ikeda_components` (the
#: eddy part with Ikeda's speed reduction) on the hull fitted to the paper's particulars (``container-2007-hull``:
#: L 281 m, B 32.26 m, d 11.80 m, C_b 0.715, C_mid 0.879, OG -1.15 m, no bilge keels), at the paper's roll natural
#: frequency (0.2969 rad/s), each test's speed and measured amplitude (at least 5°). Recomputed by
#: :func:`ikeda_damping_floor` (a test checks this number against it).
IKEDA_FRICTION_EDDY_FLOOR = 0.02394
#: the same with Ikeda's hull lift damping added (not applied: see the B44 bound's source)
IKEDA_WITH_LIFT_FLOOR = 0.3214

#: |K_ζφ|(short wave) / |K_ζφ|(long wave) across the tests' wavelengths: the paper's Table 14 (ω 0.4893 vs 0.4425
#: rad/s, λ/L 0.916 vs 1.120) and prctl's S175 hull (Froude-Krylov with the Smith effect on its offsets, λ/L 0.91
#: vs 1.12; |K_ζφ|/K_φ 0.1409/m and 0.0953/m). Both fall with the wavelength. Recomputed by
#: :func:`kzp_wavelength_trends`.
PAPER_KZP_TREND = 1.2884
S175_KZP_TREND = 1.4781
#: the tests' wavelength span in steps of the wavelength factor (10 % longer wave): 2 ln(0.4893/0.4425) / ln 1.1
TEST_WAVELENGTH_STEPS = 2.0 * np.log(0.4893 / 0.4425) / np.log(1.1)


def _wavelength_bound() -> FactorBound:
    # the corrected trend is PAPER_KZP_TREND × s^(-steps); keep it between flat (1: |K_ζφ| does not grow with the
    # wavelength, the sign both hull computations show) and the S175's (no steeper than the hull data)
    lo = (PAPER_KZP_TREND / S175_KZP_TREND) ** (1.0 / TEST_WAVELENGTH_STEPS)
    hi = PAPER_KZP_TREND ** (1.0 / TEST_WAVELENGTH_STEPS)
    return FactorBound(lo, hi, (
        f"the project's hull data: |K_zeta_phi| falls with the wavelength across the tests' band (lambda/L 0.92-1.12) "
        f"by {PAPER_KZP_TREND:.3f}x in the paper's Table 14 and {S175_KZP_TREND:.3f}x on prctl's S175 hull; the "
        f"corrected trend {PAPER_KZP_TREND:.3f} s^-{TEST_WAVELENGTH_STEPS:.3f} is kept between flat (upper "
        f"{hi:.4f}: no reversal of the sign both show) and the S175's (lower {lo:.4f})"))


#: Bounds of each factor and their source (physics and the project's hull data, not the tank measurements)
PHYSICAL_BOUNDS: dict[str, FactorBound] = {
    "B44": FactorBound(max(0.2, IKEDA_FRICTION_EDDY_FLOOR), 2.0, (
        "linear roll damping, Himeno's formulae or decay tests (paper Section 2.1.1); lower: not below Ikeda's "
        f"friction + eddy estimate for the paper's ship ({IKEDA_FRICTION_EDDY_FLOOR:.3f} x the paper's B44, "
        "container-2007-hull, the tests' speeds and amplitudes), and 0.2 because the split of decay damping into a "
        "linear and a quadratic part is ill-conditioned (a factor 5; the binding one); upper 2 (same reason). With "
        f"Ikeda's hull lift at the tests' speeds the floor would be {IKEDA_WITH_LIFT_FLOOR:.3f} (not applied: the "
        "hull's C_mid 0.879 is outside the formula's 0.9-0.99 and that hull is diagnostic)")),
    "B44q": FactorBound(0.2, 3.0, "quadratic roll damping (eddy/bilge keel): Himeno or decay tests, the same "
                                  "ill-conditioned split as B44"),
    "K_zeta_phi": FactorBound(0.4, 1.3, "amplitude of the GM variation in waves: Froude-Krylov with the Smith "
                                        "effect, no diffraction or radiation, the ship's own wave ignored; about a "
                                        "factor 2 is the scale of those neglected terms"),
    "K_ph": FactorBound(0.95, 1.05, "GM of a tank model: an inclining test gives it to a few per cent"),
    "K_phphph": FactorBound(0.3, 2.0, "the cubic is a fit of the GZ curve; at 20-25 deg it depends on the fitted "
                                      "range (prctl's hull ships: within 5 % of the exact GZ only up to ~12 deg)"),
    "A44": FactorBound(0.8, 1.2, "roll added inertia: strip theory, +-20 %"),
    "K_coupling": FactorBound(0.5, 1.5, "the heave/pitch dependence of roll stiffness (second-order "
                                        "hydrostatics): +-50 %"),
    "K_zeta_phi_wavelength": _wavelength_bound(),
}

#: (lower, upper) of each factor: :data:`PHYSICAL_BOUNDS` without the sources
DEFAULT_BOUNDS: dict[str, tuple[float, float]] = {k: (b.lower, b.upper) for k, b in PHYSICAL_BOUNDS.items()}

#: the factor sets whose cross-validation was computed in the project's history (reports/calibration*): the
#: uniform set, the default, and the declared primary set with the cubic; the nested CV chooses among them
DEFAULT_CANDIDATES: tuple[tuple[str, ...], ...] = (
    ("B44", "K_zeta_phi", "K_ph"),
    DEFAULT_CALIBRATION_FACTORS,
    ("B44", "K_zeta_phi", "K_ph", "K_phphph", "K_zeta_phi_wavelength"),
)


def bound_sources(bounds: dict, names) -> dict:
    """For each of ``names``: its bounds, whether they are the physical ones, and their source."""
    out = {}
    for k in names:
        lo, hi = bounds[k]
        p = PHYSICAL_BOUNDS[k]
        same = abs(lo - p.lower) <= 1e-12 * p.lower and abs(hi - p.upper) <= 1e-12 * p.upper
        out[k] = {"lower": float(lo), "upper": float(hi), "physical": bool(same),
                  "source": p.source if same else
                  f"given (replaces the physical {p.lower:.4g}-{p.upper:.4g}: {p.source})"}
    return out


def ikeda_damping_floor(model: ShipModel | None = None, hull: str = "container-2007-hull", *,
                        lift: bool = False) -> float:
    """The largest over the tests of Ikeda's friction + eddy (+ lift) damping over the paper's B44(ω_e) (the
    derivation of :data:`IKEDA_FRICTION_EDDY_FLOOR`; loads the hull, a few seconds)."""
    from prctl.hull.ikeda import ikeda_components
    from prctl.hull.ship import HullShip

    model = model or ShipModel()
    h = HullShip(hull).ikeda_input()
    w0 = model.roll_natural_frequency()
    nd = h.rho * h.L * h.B * h.d * h.C_b * h.B**2 * np.sqrt(2 * h.g / h.B)
    out = []
    for e in model.require_experiments("the damping floor"):
        c = Condition.from_experiment(e)
        comp = ikeda_components(h, w0, max(e.max_roll_exp_deg, 5.0), c.U)
        b = comp["B_F"] + comp["B_E"] + (comp["B_L"] if lift else 0.0)
        out.append(b * nd / model.coefficients.as_dict(c.omega, c.U)["B44"])
    return float(max(out))


def kzp_wavelength_trends(model: ShipModel | None = None, hull: str = "s175") -> tuple[float, float]:
    """|K_ζφ| at the short over the long end of the tests' wavelengths: the paper's tables (ω 0.4893, 0.4425
    rad/s, its centre speed) and a hull ship's own Froude-Krylov + Smith K_ζφ (:mod:`prctl.hull.coefficients`,
    no BEM) at λ/L 0.91 and 1.12 (the derivation of :data:`PAPER_KZP_TREND`, :data:`S175_KZP_TREND`)."""
    from prctl.hull.coefficients import compute_coefficients
    from prctl.hull.ship import HullShip

    model = model or ShipModel()
    U = model.coefficients.centre[1]

    def mag(m, om):
        d = m.coefficients.as_dict(om, U)
        return float(np.hypot(d["K_wph_c"], d["K_wph_s"]))

    paper = mag(model, 0.4893) / mag(model, 0.4425)
    h = HullShip(hull)
    L = float(h.ship.particulars["L_pp_m"])
    om = np.array([np.sqrt(2 * np.pi * h.g / (r * L)) for r in (0.91, 1.12)])
    eq = h.equilibrium
    hc = compute_coefficients(h.hydrostatics, eq.zG, eq.theta, om, g=h.g)
    k = np.hypot(np.asarray(hc.wave["K_wph_c"]), np.asarray(hc.wave["K_wph_s"]))
    return paper, float(k[0] / k[1])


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
        Groups of :data:`~prctl.model.factors.FACTOR_GROUPS` to fit.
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
    seeds : int
        Searches per fit, seeded ``seed, seed + 1, ...``; the fit is the one with the lowest objective on the
        fit's own tests (never chosen by a held-out error).
    nested_folds, inner_folds : int
        Nested cross-validation of the factor-set choice (:func:`nested_cv`): outer folds over the tests (0: not
        run, the library's default; ``prctl calibrate`` runs 5; the number of tests: leave-one-out) and inner folds
        over each outer training set. Cost: nested_folds × (candidates × inner_folds + 1) fits.
    candidates : tuple of tuples of str
        The factor sets the nested CV chooses among (``factors`` is added if it is not one of them).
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
    seeds: int = 1
    nested_folds: int = 0
    inner_folds: int = 4
    candidates: tuple = DEFAULT_CANDIDATES
    t_final: float = 1000.0
    h: float = 1.0
    resonance_deg: float = 5.0
    window: float = 200.0

    def __post_init__(self):
        f = tuple(self.factors)
        object.__setattr__(self, "factors", f)
        if not f or len(set(f)) != len(f):
            raise ConditionError(f"factors must be distinct names, got {', '.join(f) or 'none'}")
        cands = tuple(tuple(c) for c in self.candidates)
        if f not in cands:
            cands = (*cands, f)
        object.__setattr__(self, "candidates", cands)
        for c in cands:
            if not c or len(set(c)) != len(c):
                raise ConditionError(f"a candidate factor set must be distinct names, got {', '.join(c) or 'none'}")
        for n in dict.fromkeys(q for c in cands for q in c):
            if n not in FACTOR_GROUPS:
                raise ConditionError(f"unknown factor {n!r}; known: {', '.join(FACTOR_GROUPS)}")
            lo, hi = self.bounds.get(n, (None, None))
            if lo is None or not (0 < lo < 1 < hi and np.isfinite(hi)):
                raise ConditionError(f"bounds of {n} must satisfy 0 < lower < 1 < upper, got {lo}, {hi}")
        if int(self.seeds) < 1:
            raise ConditionError(f"seeds must be a positive integer, got {self.seeds}")
        if self.nested_folds and int(self.nested_folds) < 2:
            raise ConditionError(f"nested_folds must be 0 (no nested CV) or >= 2, got {self.nested_folds}")
        if self.nested_folds and int(self.inner_folds) < 2:
            raise ConditionError(f"inner_folds must be >= 2, got {self.inner_folds}")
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
        d["candidates"] = [list(c) for c in self.candidates]
        d["bounds_source"] = bound_sources(self.bounds, dict.fromkeys(q for c in self.candidates for q in c))
        return d


class FactorBatch:
    """Maxima of |φ| of many (test, factors) pairs in one compiled call.

    For each column: RK4 of eq. (2) with h and t_final of the settings, the model's coefficients at the
    test's condition times the factors; returns max |φ| over the run and over the last ``window`` seconds
    [rad]. The same arithmetic as :func:`prctl.simulation.simulator.simulate_batch` on
    :func:`prctl.model.factors.apply_factors` (checked in the tests).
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


def fit_best(problem: _Problem, tests: np.ndarray, *, seed: int, measured: np.ndarray | None = None) -> Fit:
    """The best of ``settings.seeds`` searches (:func:`fit_factors` seeded ``seed, seed + 1, ...``) by the objective
    on ``tests`` itself (the fit's own training objective; ties keep the first seed)."""
    fits = [fit_factors(problem, tests, seed=seed + j, measured=measured) for j in range(int(problem.settings.seeds))]
    if len(fits) == 1:
        return fits[0]
    j = int(np.argmin([f.objective for f in fits]))
    b = fits[j]
    return Fit(factors=b.factors, objective=b.objective, evaluations=sum(f.evaluations for f in fits),
               message=f"best of {len(fits)} searches (seeds {seed}-{seed + len(fits) - 1}) by the fit's own objective "
                       f"(seed {seed + j}; objectives " + ", ".join(f"{f.objective:.6g}" for f in fits) + "): "
                       + b.message)


def stratified_folds(labels: np.ndarray, k: int, rng: np.random.Generator) -> list[np.ndarray]:
    """``k`` folds of the positions of ``labels`` (sorted index arrays), each class spread round-robin over the
    folds after a seeded shuffle, so that every fold's size and class mix differ by at most one."""
    labels = np.asarray(labels, dtype=bool)
    folds = [[] for _ in range(k)]
    j = 0
    for cls in (True, False):
        idx = np.flatnonzero(labels == cls)
        for i in rng.permutation(idx):
            folds[j % k].append(int(i))
            j += 1
    return [np.array(sorted(f), dtype=int) for f in folds]


def check_folds(settings: CalibrationSettings, n: int) -> None:
    """The nested CV's fold counts are possible with ``n`` tests (a :class:`ConditionError` otherwise)."""
    k, ki = int(settings.nested_folds), int(settings.inner_folds)
    if not k:
        return
    if k > n:
        raise ConditionError(f"nested_folds must be at most the {n} tests, got {k}")
    smallest_train = n - int(np.ceil(n / k))
    if ki > smallest_train:
        raise ConditionError(f"inner_folds must be at most {smallest_train} (the smallest outer training set of "
                             f"{n} tests in {k} folds), got {ki}")


def inner_cv_select(problems: dict, train: np.ndarray, visible: np.ndarray, *, folds: int, seed: int) -> tuple:
    """Choose a factor set by cross-validation on ``train`` only: for each candidate, fit on each inner training
    part and sum the objective's terms of the inner held-out tests (the declared objective J out of sample);
    the lowest sum wins (ties: the first candidate, the smaller set). ``visible`` holds the measured values of
    ``train`` only (NaN elsewhere). Returns (name, {name: held-out J})."""
    any_prob = next(iter(problems.values()))
    rng = np.random.default_rng(seed)
    parts = stratified_folds(visible[train] >= any_prob.settings.resonance_deg, folds, rng)
    scores = {}
    for name, prob in problems.items():
        total = 0.0
        for part in parts:
            held, fit_on = train[part], np.delete(train, part)
            f = fit_best(prob, fit_on, seed=seed, measured=visible)
            x = np.array([f.factors[q] for q in prob.settings.factors])
            total += float(prob.objective(x[None, :], held, visible)[0])
        scores[name] = total
    best = min(scores, key=lambda n: (scores[n], list(problems).index(n)))
    return best, scores


def nested_cv(model: ShipModel, settings: CalibrationSettings, *, measured: np.ndarray | None = None,
              select=None, progress=None) -> dict:
    """Nested cross-validation of the factor-set choice.

    The tests are split into ``settings.nested_folds`` outer folds (seeded, stratified by the measured outcome,
    resonant or not: a test's outcome class decides which fold it joins, never what is chosen for it). For each
    outer fold the factor set is chosen by ``select(problems, train, visible)`` — default :func:`inner_cv_select` with
    ``settings.inner_folds`` inner folds — where ``train`` are the outer training tests and ``visible`` the
    measured values of those tests only (the outer test fold's values are NaN: the selection cannot read
    them); the chosen set is then fitted on ``train`` (best of ``settings.seeds`` searches) and predicts the
    outer test fold. The pooled outer predictions are scored as the other predictions are (:func:`_scores`).
    """
    t0 = time.perf_counter()
    say = progress or (lambda _t: None)
    base = _Problem(model, settings, measured=measured)
    meas, res = base.measured, base.resonant
    names = [",".join(c) for c in settings.candidates]
    n = len(meas)
    check_folds(settings, n)
    rng = np.random.default_rng(settings.seed)
    outer = stratified_folds(res, int(settings.nested_folds), rng)
    if select is None:
        def select(probs, train, visible):
            return inner_cv_select(probs, train, visible, folds=int(settings.inner_folds), seed=settings.seed)
    pred_max = np.full(n, np.nan)
    pred_late = np.full(n, np.nan)
    folds = []
    for o, test in enumerate(outer):
        train = np.setdiff1d(np.arange(n), test)
        visible = np.full(n, np.nan)
        visible[train] = meas[train]
        # the selection's problems hold only the training tests' measured values
        problems = {nm: _Problem(model, replace(settings, factors=tuple(c)), measured=visible)
                    for nm, c in zip(names, settings.candidates, strict=True)}
        name, inner = select(problems, train, visible)
        prob = problems[name]
        f = fit_best(prob, train, seed=settings.seed, measured=visible)
        x = np.array([f.factors[q] for q in prob.settings.factors])
        r = prob.simulate(x, test)
        pred_max[test], pred_late[test] = r[0, 0], r[1, 0]
        folds.append({"fold": o, "tests": [int(base.experiments[i].exp) for i in test], "chosen": name,
                      "inner_objective": inner, "factors": f.factors, "objective": f.objective,
                      "predicted_max_roll_deg": [float(v) for v in r[0, 0]],
                      "predicted_resonance": [bool(v >= settings.resonance_deg) for v in r[1, 0]]})
        say(f"nested CV outer fold {o + 1}/{len(outer)}: chose {name} (inner J "
            + ", ".join(f"{v:.4g}" for v in inner.values()) + f"), J = {f.objective:.4g}")
    scores = _scores(pred_max, pred_late >= settings.resonance_deg, meas, res)
    return {**scores, "fitted_to_tank": True, "outer_folds": int(settings.nested_folds),
            "inner_folds": int(settings.inner_folds), "seeds": int(settings.seeds),
            "candidates": names, "chosen": [f["chosen"] for f in folds], "folds": folds,
            "predicted_max_roll_deg": [float(v) for v in pred_max],
            "predicted_resonance": [bool(v >= settings.resonance_deg) for v in pred_late],
            "tests": [int(e.exp) for e in base.experiments],
            "seconds": round(time.perf_counter() - t0, 1),
            "note": "per outer fold the factor set is chosen by an inner CV on the outer training tests only (the "
                    "outer test fold's measured values are not in memory of the selection), then fitted on them; "
                    "fitted_to_tank: the factors are fitted to tank tests, never to the ones they predict"}


def paired_test(paper_error_pct, model_error_pct, *, confidence: float = 0.95) -> dict:
    """Paired comparison of |error| [% points] of a model against the paper's model on the same tests.

    d_i = |e_paper,i| − |e_model,i| (positive: the model is closer to the tank). Wilcoxon signed-rank
    (two-sided, :func:`scipy.stats.wilcoxon` with its defaults: exact for small n without ties) and the mean of
    d with its Student-t interval at ``confidence``.
    """
    from scipy import stats

    a = np.abs(np.asarray(paper_error_pct, dtype=float))
    b = np.abs(np.asarray(model_error_pct, dtype=float))
    ok = np.isfinite(a) & np.isfinite(b)
    d = a[ok] - b[ok]
    n = int(d.size)
    if n < 2:
        raise ConditionError(f"a paired test needs at least 2 pairs, got {n}")
    if np.all(d == 0):
        stat, p, p1 = 0.0, 1.0, 1.0
    else:
        w = stats.wilcoxon(d)
        stat, p = float(w.statistic), float(w.pvalue)
        p1 = float(stats.wilcoxon(d, alternative="greater").pvalue)
    m = float(np.mean(d))
    se = float(np.std(d, ddof=1) / np.sqrt(n))
    half = float(stats.t.ppf(0.5 + confidence / 2, n - 1) * se)
    return {"statistic": stat, "p_value": p, "p_value_improvement": p1, "n": n, "mean_improvement_pct_points": m,
            "interval": [m - half, m + half], "interval_confidence": confidence,
            "method": "Wilcoxon signed-rank, two-sided (scipy.stats.wilcoxon) on d = |paper error| - |model error| "
                      "[% points] of the resonant tests (p_value_improvement: one-sided, the model better); "
                      "interval: Student t on the mean of d"}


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
    nested: dict | None = None  # nested_cv()'s account (None: not run)
    paired: dict = field(default_factory=dict)  # predictions -> paired_test() against the paper's model


NESTED_COLUMNS = ("nested_max_roll_deg", "nested_resonance", "nested_error_pct")

LOO_COLUMNS = ("exp", "A_w_m", "U_m_s", "omega_rad_s", "tuning", "max_roll_exp_deg", "resonance_exp",
               "paper_max_roll_deg", "paper_resonance", "fit_max_roll_deg", "fit_resonance",
               "loo_max_roll_deg", "loo_resonance", "loo_error_pct", "paper_error_pct",
               "interval_lo_deg", "interval_hi_deg", "series_max_roll_deg", "series_resonance")


def _scores(pred_max, pred_res, measured, resonant) -> dict:
    """:func:`prctl.analysis.validation.tank_scores` without its count of resonant tests (the keys of the
    calibration's outputs: the mean |error| and the four confusion counts)."""
    s = tank_scores(pred_max, pred_res, measured, resonant)
    del s["resonant_tests"]
    return s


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

    check_folds(s, n)
    fit = fit_best(prob, every, seed=s.seed)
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
        f = fit_best(prob, others, seed=s.seed)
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
        f = fit_best(prob, np.setdiff1d(every, held), seed=s.seed)
        r = prob.simulate(np.array([f.factors[q] for q in s.factors]), held)
        ser_max[held], ser_late[held] = r[0, 0], r[1, 0]
        holdout[name] = {"tests": [int(prob.experiments[i].exp) for i in held], "factors": f.factors,
                         **_scores(r[0, 0], r[1, 0] >= threshold_deg, meas[held], res[held])}
        say(f"series {name} held out: J = {f.objective:.4g}")

    rng = np.random.default_rng(s.seed)
    boot = []
    for b in range(int(s.bootstrap)):
        sample = rng.integers(0, n, n)
        f = fit_best(prob, sample, seed=s.seed + 1 + b)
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
    nested = None
    if s.nested_folds:
        nested = nested_cv(model, s, measured=measured, progress=say)
        for r, v, late in zip(rows, nested["predicted_max_roll_deg"], nested["predicted_resonance"], strict=True):
            r["nested_max_roll_deg"], r["nested_resonance"] = v, late
            r["nested_error_pct"] = float(100 * (v - r["max_roll_exp_deg"]) / r["max_roll_exp_deg"])
    # every claimed improvement over the paper's model, paired on the resonant tests
    paper_err = 100 * (paper_max - meas) / meas
    paired = {"in_sample": paired_test(paper_err[res], (100 * (fit_max - meas) / meas)[res])}
    if "loo" in scores:
        paired["loo"] = paired_test(paper_err[res], (100 * (loo_max - meas) / meas)[res])
    if nested is not None:
        nm = np.array(nested["predicted_max_roll_deg"])
        paired["nested_cv"] = paired_test(paper_err[res], (100 * (nm - meas) / meas)[res])
    return CalibrationResult(ship=model.ship, settings=s, fit=fit, rows=tuple(rows), scores=scores, holdout=holdout,
                             bootstrap=tuple(boot), spread=spread, correlation=corr,
                             loo_factors=loo_factors, search=search, nested=nested, paired=paired)


def write_calibration(result: CalibrationResult, out: str | Path, *, ship_name: str | None = None,
                      figures: bool = True, formats: tuple = ("png",)) -> list[Path]:
    """Write ``summary.json``, ``loo.csv``, ``loo.md``, ``bootstrap.csv``, a ready ship definition
    ``ship/ship.toml`` (with ``bootstrap.csv`` beside it) and the redrawn Figure 24 (in each of ``formats``: png,
    svg, pdf) into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    s = result.settings
    written = []
    cols = list(LOO_COLUMNS) + (list(NESTED_COLUMNS) if result.nested is not None else [])
    written.append(write_csv(out / "loo.csv", list(result.rows), cols, float_fmt=".6g"))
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
        "nested_cv": result.nested,
        "paired_test": _paired_summary(result.paired),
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

        plot_calibration_figure24(result, out / "figure24_calibrated.png", formats=formats)
        written += [out / f"figure24_calibrated.{fmt}" for fmt in formats]
    return written


def _paired_summary(paired: dict) -> dict | None:
    """The headline paired test (the most honest out-of-sample predictions there are: nested CV, else LOO) with
    every other one beside it."""
    for key in ("nested_cv", "loo", "in_sample"):
        if key in paired:
            return {"predictions": key, "against": "paper_model", **paired[key], "all": paired}
    return None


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
        f'bootstrap {s.bootstrap}, seed {s.seed}, seeds {s.seeds}, '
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
    if result.nested is not None:
        m = result.nested
        lines.append(f"| calibrated, nested CV ({m['outer_folds']} outer x {m['inner_folds']} inner folds, "
                     f"{m['seeds']} seed(s)) | {m['mean_abs_error_pct']:.1f} | {m['true_positives']} | "
                     f"{m['false_positives']} | {m['true_negatives']} | {m['false_negatives']} |")
    for name, h in result.holdout.items():
        lines.append(f"| calibrated, series {name} held out ({len(h['tests'])} tests) | "
                     f"{h['mean_abs_error_pct']:.1f} | {h['true_positives']} | {h['false_positives']} | "
                     f"{h['true_negatives']} | {h['false_negatives']} |")
    if result.paired:
        lines += ["", "| against the paper's model | n | mean improvement [% points] | 95 % interval | Wilcoxon p |",
                  "|---|---|---|---|---|"]
        for key, t in result.paired.items():
            lines.append(f"| {key} | {t['n']} | {t['mean_improvement_pct_points']:.1f} | "
                         f"{t['interval'][0]:.1f} to {t['interval'][1]:.1f} | {t['p_value']:.3g} |")
    if result.nested is not None:
        lines += ["", "Nested CV, chosen per outer fold: "
                  + "; ".join(f"fold {f['fold']} ({', '.join(map(str, f['tests']))}): {f['chosen']}"
                              for f in result.nested["folds"]) + "."]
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
