"""Nonlinear branches of parametric roll: bifurcation diagrams, bistable bands, basins, edge experiments.

* **Upright branch**: the period-T heave-pitch orbit with φ ≡ 0 (:mod:`prctl.stability.ship_floquet`); stable
  where the largest Floquet multiplier |μ| < 1. Its **flip** points (|μ| = 1, the tongue's edges in the
  chart) are located by Brent's method on max|μ| − 1.
* **Roll branch**: the period-2T orbit of parametric roll, continued by pseudo-arclength
  (:mod:`prctl.analysis.orbits`) from a long-run start inside the tongue in both directions, through its
  **fold** points, until it merges into the upright orbit at a flip point (``end="trivial"``) or leaves the
  range. Amplitude = max |φ| over the orbit.
* **Bistable bands**: λ intervals where a stable roll orbit coexists with the stable upright ship (a
  subcritical flip followed by a fold): "linearly stable but large roll" in the chart's language.

The same RK4 discretisation (``n_steps`` per encounter period) serves the flip points and the orbits, so a
branch ends at the flip point of the same map.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np
from scipy import optimize

from prctl._runtime.formats import save_figure, write_csv
from prctl.errors import ConditionError
from prctl.model.third_order import Condition, ShipModel
from prctl.stability.ship_floquet import ship_floquet_batch

from .orbits import ArclengthSettings, Branch, ShootingMap, continue_orbit, newton_orbit

#: the continuation's step control for the ship's roll branches
_STEPS = ArclengthSettings(ds=0.02, ds_max=0.06, max_points=300)

__all__ = ["BifurcationSpec", "BifurcationResult", "ship_shooting_map", "bifurcation_diagram", "SWEEPS",
           "flip_points", "branch_rows", "special_rows", "edge_table", "basin", "write_rows", "write_bifurcation"]

SWEEPS = ("U", "omega", "A_w")
_X_SCALE = np.array([0.5, 0.2, 0.02, 0.3, 0.06, 0.01])  # z, φ, θ, ż, φ̇, θ̇: typical magnitudes (SI)


def ship_shooting_map(model: ShipModel, n_steps: int = 96) -> ShootingMap:
    """Φ_2T of the ship (states z, φ, θ, ż, φ̇, θ̇; ψ = ω_e t) with p the model's parameter vector."""
    def build():
        nc = model.f.size1_in(2) - 2

        def rhs(x, t, p):
            we = p[nc + 1]
            return model.rhs_expr(ca.vertcat(x, we * t), ca.DM.zeros(1), p[:nc], p[nc], we)[:6]

        return ShootingMap(rhs, 6, nc + 2, lambda p: 2 * np.pi / p[nc + 1], k=2, n_steps=n_steps)
    return model.functions.get(("shooting_2T", n_steps), build)


@dataclass(kw_only=True, frozen=True)
class BifurcationSpec:
    """A one-parameter family of head-sea conditions.

    Attributes
    ----------
    sweep : {"U", "omega", "A_w"}
        The continuation parameter λ: speed [m/s] at fixed ω (tuning by speed), wave frequency [rad/s] at
        fixed U, or the wave amplitude [m] at fixed ω and U.
    A_w : float
        Wave amplitude [m] (sweeps U and omega).
    fixed : float, optional
        The fixed ω [rad/s] (sweep U) or U [m/s] (sweep omega, A_w); default the centre of the tables.
    fixed2 : float, optional
        For sweep A_w: the fixed U [m/s] (then ``fixed`` is ω).
    lam_min, lam_max : float, optional
        Range of λ (default: the tables' range; for A_w 0.2-4.5 m).
    extrapolate : bool
        Allow λ outside the tables (coefficients clamped, points flagged).
    """

    sweep: str
    A_w: float = 2.5
    fixed: float | None = None
    fixed2: float | None = None
    lam_min: float | None = None
    lam_max: float | None = None
    extrapolate: bool = False

    def defaults(self, r, centre) -> tuple:
        """(fixed, fixed2, λ_lo, λ_hi): the fixed values not given (the data's centre ``centre`` = (ω, U)) and the
        sweep parameter's range (``r``: the data's range, a TableRange; A_w: 0.2-4.5 m)."""
        om0, U0 = centre
        if self.sweep == "U":
            fixed, lo, hi = (om0 if self.fixed is None else self.fixed), r.U_min, r.U_max
        elif self.sweep == "omega":
            fixed, lo, hi = (U0 if self.fixed is None else self.fixed), r.omega_min, r.omega_max
        else:
            fixed, lo, hi = (om0 if self.fixed is None else self.fixed), 0.2, 4.5
        fixed2 = (U0 if self.fixed2 is None else self.fixed2) if self.sweep == "A_w" else None
        return fixed, fixed2, lo, hi

    def resolved(self, model: ShipModel) -> BifurcationSpec:
        if self.sweep not in SWEEPS:
            raise ConditionError(f"sweep must be one of {', '.join(SWEEPS)}, got {self.sweep!r}")
        out = self.bounded(*self.defaults(model.coefficients.range, model.coefficients.centre),
                           extrapolate=self.extrapolate)
        for lam in (out.lam_min, out.lam_max):
            c = out.condition(lam)
            model.coefficients.check(c.omega, c.U, extrapolate=self.extrapolate)
        return out

    def bounded(self, fixed, fixed2, lo, hi, *, extrapolate: bool) -> BifurcationSpec:
        """This family with its fixed values and range resolved (``lo``, ``hi`` where ``lam_min``, ``lam_max`` are
        None) and checked: an increasing finite range, a positive A_w, valid conditions at both ends (the models'
        own range checks are their callers')."""
        lam_min = lo if self.lam_min is None else float(self.lam_min)
        lam_max = hi if self.lam_max is None else float(self.lam_max)
        if not (np.isfinite(lam_min) and np.isfinite(lam_max)) or lam_max <= lam_min:
            raise ConditionError(f"need lam_min < lam_max, got {lam_min}, {lam_max}")
        if self.sweep != "A_w" and not (np.isfinite(self.A_w) and self.A_w > 0):
            raise ConditionError(f"A_w must be positive, got {self.A_w}")
        out = BifurcationSpec(sweep=self.sweep, A_w=float(self.A_w), fixed=float(fixed), fixed2=fixed2,
                              lam_min=lam_min, lam_max=lam_max, extrapolate=extrapolate)
        for lam in (lam_min, lam_max):
            c = out.condition(lam)
            if c.U < 0 or c.omega <= 0 or c.A_w < 0:
                raise ConditionError(f"lambda = {lam:g} gives an invalid condition ({c})")
        return out

    def condition(self, lam: float) -> Condition:
        if self.sweep == "U":
            return Condition(omega=self.fixed, U=lam, A_w=self.A_w)
        if self.sweep == "omega":
            return Condition(omega=lam, U=self.fixed, A_w=self.A_w)
        return Condition(omega=self.fixed, U=self.fixed2, A_w=lam)

    def label(self) -> str:
        return {"U": "U [m/s]", "omega": "omega [rad/s]", "A_w": "A_w [m]"}[self.sweep]


@dataclass(kw_only=True, frozen=True)
class BifurcationResult:
    """Branches of one family.

    ``upright``: (λ, max|μ|) on a grid; ``flips``: λ of |μ| = 1; ``branches``: continued roll branches;
    ``bistable``: (λ_lo, λ_hi) intervals with a stable roll orbit and a stable upright ship.
    """

    spec: BifurcationSpec
    upright_lam: np.ndarray
    upright_mu: np.ndarray
    flips: tuple
    branches: tuple
    bistable: tuple
    omega_0: float

    def tuning(self, lam) -> np.ndarray:
        """ω_e/ω_0 of λ (ω_0 at the tables' centre, as the charts)."""
        lam = np.atleast_1d(np.asarray(lam, float))
        c = [self.spec.condition(v) for v in lam]
        return np.array([k.omega_e for k in c]) / self.omega_0

    def axis(self, lam) -> np.ndarray:
        """The diagram's abscissa of λ: the tuning ω_e/ω_0 (sweeps U, omega) or A_w itself (sweep A_w, where the
        tuning is constant)."""
        return np.atleast_1d(np.asarray(lam, float)) if self.spec.sweep == "A_w" else self.tuning(lam)

    def extrapolated(self, model: ShipModel, lam: float) -> bool:
        c = self.spec.condition(lam)
        return not model.coefficients.range.contains(c.omega, c.U)


def _params(model: ShipModel, spec: BifurcationSpec):
    def p(lam):
        return model.parameters(spec.condition(float(lam)), extrapolate=True)[0]
    return p


def flip_points(model: ShipModel, spec: BifurcationSpec, lam: np.ndarray, mu: np.ndarray, *,
                n_steps: int = 96) -> list[float]:
    """λ where max|μ| of the upright orbit crosses 1 (Brent's method between grid neighbours, xtol 1e-10)."""
    out = []
    s = np.sign(mu - 1)
    for i in np.flatnonzero(s[:-1] * s[1:] < 0):
        def f(v):
            return ship_floquet_batch(model, [spec.condition(v)], n_steps=n_steps, extrapolate=True)[0]\
                .max_abs_multiplier - 1
        out.append(float(optimize.brentq(f, lam[i], lam[i + 1], xtol=1e-10)))
    return out


def _start_orbit(model, spec, lam, n_steps, *, phi0=0.05236, periods=400):  # phi0 = 3 deg
    """A stable roll orbit at λ by iterating the 2T map from a small roll (a long run), then Newton."""
    sm = ship_shooting_map(model, n_steps)
    p = _params(model, spec)(lam)
    c = spec.condition(lam)
    x = np.array([c.z0, phi0, 0, 0, 0, 0.0])
    for _ in range(periods // 2):
        x = sm(x, p)[0]
        if not np.all(np.isfinite(x)) or abs(x[1]) > 1.2:
            return None
    x, res = newton_orbit(sm, x, p)
    if res > 1e-8:
        return None
    amp = np.max(np.abs(sm(x, p)[3][1]))
    return x if amp > np.radians(0.5) else None


def _start_at_flip(model, spec, sm, lam_f, n_steps, rel=0.01):
    """A small roll orbit next to a flip point on the upright-stable side: Newton from the upright orbit plus
    the roll eigenvector (multiplier +1 of the 2T map) at a few amplitudes. None if only the upright is found."""
    width = spec.lam_max - spec.lam_min
    for side in (1, -1):
        lam = lam_f + side * rel * width
        if not spec.lam_min <= lam <= spec.lam_max:
            continue
        f = ship_floquet_batch(model, [spec.condition(lam)], n_steps=n_steps, extrapolate=True)[0]
        if f.max_abs_multiplier >= 1:
            continue  # the unstable orbit of a subcritical flip lies where the upright ship is stable
        p = _params(model, spec)(lam)
        xu = np.asarray(f.orbit_x0, float)
        J = sm(xu, p)[1]
        w, V = np.linalg.eig(J)
        v = np.real(V[:, np.argmin(np.abs(w - 1))])
        v = v / abs(v[1]) if abs(v[1]) > 0 else v
        for a in np.radians([1.0, 2.0, 4.0, 8.0]):
            x, res = newton_orbit(sm, xu + a * v, p, max_iter=40)
            if res < 1e-9 and np.max(np.abs(sm(x, p)[3][1])) > np.radians(0.3):
                return x, lam
    return None


def bifurcation_diagram(model: ShipModel, spec: BifurcationSpec, *, n_grid: int = 41, n_steps: int = 96,
                        starts: int = 3) -> BifurcationResult:
    """Upright branch, flip points, roll branches (continued from up to ``starts`` long-run starts inside and
    beside the tongue) and the bistable bands of one family."""
    spec = spec.resolved(model)
    lam = np.linspace(spec.lam_min, spec.lam_max, n_grid)
    fl = ship_floquet_batch(model, [spec.condition(v) for v in lam], n_steps=n_steps, extrapolate=True)
    mu = np.array([f.max_abs_multiplier for f in fl])
    flips = flip_points(model, spec, lam, mu, n_steps=n_steps)
    sm = ship_shooting_map(model, n_steps)
    params = _params(model, spec)
    lam_scale = (spec.lam_max - spec.lam_min) / 2
    branches: list[Branch] = []
    unstable = lam[mu > 1]
    cand = list(unstable[np.argsort(-mu[mu > 1])][:1]) if unstable.size else []
    cand += list(lam[np.argsort(-mu)][: starts])
    covered: list[tuple[float, float]] = []
    for lam0 in cand:
        if any(a - 1e-9 <= lam0 <= b + 1e-9 for a, b in covered):
            continue
        x0 = _start_orbit(model, spec, lam0, n_steps)
        if x0 is None:
            continue
        pts = []
        for d in (-1, 1):
            br = continue_orbit(sm, params, x0, lam0, lam_range=(spec.lam_min, spec.lam_max), direction=d,
                                x_scale=_X_SCALE, lam_scale=lam_scale, trivial_state=1, settings=_STEPS)
            pts.append(br)
        pts[0] = Branch(tuple(reversed(pts[0].points)), tuple(len(pts[0].points) - 1 - i for i in pts[0].folds),
                        pts[0].end)
        merged = Branch(pts[0].points + pts[1].points[1:], pts[0].folds +
                        tuple(i + len(pts[0].points) - 1 for i in pts[1].folds), f"{pts[0].end}/{pts[1].end}")
        merged = Branch(merged.points, tuple(i for i in merged.folds if merged.points[i].amplitude[1] >= _SMALL),
                        merged.end)
        branches.append(merged)
        ls = [q.lam for q in merged.points]
        covered.append((min(ls), max(ls)))
    # subcritical flips: the unstable orbit leaves the flip on the side where the upright ship is stable and
    # need not connect to the branch found from inside the tongue within the range: start it at the flip
    for lf in flips:
        ends = [q.lam for b in branches for q in (b.points[0], b.points[-1])]
        if any(abs(v - lf) < 1e-3 * (spec.lam_max - spec.lam_min) for v in ends):
            continue
        start = _start_at_flip(model, spec, sm, lf, n_steps)
        if start is None:
            continue
        x0, lam0 = start
        parts = [continue_orbit(sm, params, x0, lam0, lam_range=(spec.lam_min, spec.lam_max), direction=d,
                                x_scale=_X_SCALE, lam_scale=lam_scale, trivial_state=1, settings=_STEPS)
                 for d in (-1, 1)]
        pts = tuple(reversed(parts[0].points)) + parts[1].points[1:]
        n0 = len(parts[0].points)
        folds = tuple(n0 - 1 - i for i in parts[0].folds) + tuple(i + n0 - 1 for i in parts[1].folds)
        branches.append(Branch(pts, tuple(i for i in folds if pts[i].amplitude[1] >= _SMALL),
                               f"{parts[0].end}/{parts[1].end}"))
    bist = _bistable(branches, lambda v: ship_floquet_batch(model, [spec.condition(x) for x in v], n_steps=n_steps,
                                                           extrapolate=True))
    return BifurcationResult(spec=spec, upright_lam=lam, upright_mu=mu, flips=tuple(flips), branches=tuple(branches),
                             bistable=tuple(bist), omega_0=model.roll_natural_frequency())


#: roll orbits smaller than this [rad] are not counted as folds or bistable (at a flip the branch meets the
#: upright orbit: its last steps turn toward it and its stability there is that of the flip, not a new state)
_SMALL = np.radians(1.0)


def _bistable(branches, floquet) -> list[tuple[float, float]]:
    """λ intervals (between continuation points) with a stable roll orbit where the upright ship is stable
    (its Floquet multipliers computed at each interval's midpoint)."""
    cand = []
    for br in branches:
        pts = br.points
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            if not (a.stable and b.stable) or min(a.amplitude[1], b.amplitude[1]) < _SMALL:
                continue
            cand.append(tuple(sorted((a.lam, b.lam))))
    out = []
    if cand:
        fl = floquet([0.5 * (lo + hi) for lo, hi in cand])
        out = sorted(c for c, f in zip(cand, fl, strict=True) if f.max_abs_multiplier < 1)
    merged: list[list[float]] = []
    for lo, hi in out:
        if merged and lo <= merged[-1][1] + 1e-12:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    return [(a, b) for a, b in merged]


# ---------------------------------------------------------------------------------------------- outputs
def _condition_columns(model: ShipModel, res: BifurcationResult, lam: float) -> dict:
    """The condition of λ as output columns (units in the names) and whether it lies outside the tables."""
    c = res.spec.condition(lam)
    return {"tuning": float(c.omega_e / res.omega_0), "U_m_s": c.U, "omega_rad_s": c.omega, "A_w_m": c.A_w,
            "extrapolated": not model.coefficients.range.contains(c.omega, c.U)}


def branch_rows(model: ShipModel, res: BifurcationResult) -> list[dict]:
    """branches.csv rows: the upright branch on its grid, then each roll branch in continuation order."""
    rows = []

    def row(branch, lam, amp, stable, mu):
        c = _condition_columns(model, res, lam)
        ex = c.pop("extrapolated")
        return {"branch": branch, **c, "roll_amplitude_deg": amp, "stable": bool(stable), "max_abs_multiplier": mu,
                "extrapolated": ex}

    for lam, m in zip(res.upright_lam, res.upright_mu, strict=True):
        rows.append(row("upright", lam, 0.0, m < 1, float(m)))
    for k, br in enumerate(res.branches):
        for q in br.points:
            rows.append(row(f"roll-{k + 1}", q.lam, float(np.degrees(q.amplitude[1])), q.stable,
                            q.max_abs_multiplier))
    return rows


def special_rows(model: ShipModel, res: BifurcationResult) -> list[dict]:
    """points.csv rows: flips (|μ| = 1 of the upright orbit) and folds of the roll branches."""
    rows = []
    for lam in res.flips:
        rows.append({"kind": "flip", **_condition_columns(model, res, lam), "roll_amplitude_deg": 0.0,
                     "branch": "upright"})
    for k, br in enumerate(res.branches):
        for i in br.folds:
            q = br.points[i]
            rows.append({"kind": "fold", **_condition_columns(model, res, q.lam),
                         "roll_amplitude_deg": float(np.degrees(q.amplitude[1])), "branch": f"roll-{k + 1}"})
    return rows


def edge_table(model: ShipModel, *, t_test: float = 1000.0, resonance_deg: float = 5.0, n_steps: int = 96
               ) -> list[dict]:
    """For the 22 experiments: the roll's Floquet growth rate σ = ln max|μ| / T and the time to grow from the
    initial roll φ0 (Table 7) to ``resonance_deg``, t = ln(5°/φ0)/σ, against the test duration ``t_test``
    (the paper's simulations: 1000 s full scale; the tank records' lengths are not given, and "most of the
    experiments were stopped before the final steady-state roll angle could be achieved")."""
    from prctl.simulation.simulator import simulate_batch

    exps = model.require_experiments("the edge-experiment table")
    conds = [model.condition(e.exp) for e in exps]
    fl = ship_floquet_batch(model, conds, n_steps=n_steps)
    sims = simulate_batch(model, conds, t_final=t_test)
    rows = []
    for e, c, f, r in zip(exps, conds, fl, sims, strict=True):
        T = 2 * np.pi / c.omega_e
        sigma = float(np.log(f.max_abs_multiplier) / T)
        phi0 = max(abs(c.phi0), 1e-12)
        t5 = float(np.log(np.radians(resonance_deg) / phi0) / sigma) if sigma > 0 else None
        sim_max = float(np.degrees(r.max_abs("phi")))
        tank_max = float(e.max_roll_exp_deg)
        tank_res = tank_max > resonance_deg
        growth_res = t5 is not None and t5 <= t_test
        rows.append({"exp": int(e.exp), "tuning": float(c.omega_e / model.roll_natural_frequency()),
                     "A_w_m": c.A_w, "phi0_deg": float(np.degrees(c.phi0)), "growth_rate_1_s": sigma,
                     "t_to_5deg_s": t5, "test_duration_s": t_test, "grows_to_5deg_within_test": growth_res,
                     "model_max_roll_deg": sim_max, "model_resonant": sim_max > resonance_deg,
                     "tank_max_roll_deg": tank_max, "tank_resonant": tank_res,
                     "model_agrees_with_tank": (sim_max > resonance_deg) == tank_res})
    return rows


@dataclass(kw_only=True, frozen=True)
class BasinResult:
    """A basin of attraction in (φ0, φ̇0) with the settings that produced it (:func:`basin`).

    ``steady_roll_deg[j, i]`` and ``status[j, i]`` at (``phidot0_deg_s[j]``, ``phi0_deg[i]``); the steady roll is
    max |φ| over the last ``window_s`` of a ``t_final_s`` RK4 run of step ``h_s``; resonant above ``resonant_deg``.
    """

    ship: str
    condition: Condition
    tuning: float
    phi0_deg: np.ndarray
    phidot0_deg_s: np.ndarray
    steady_roll_deg: np.ndarray
    status: np.ndarray
    smallest_resonant_phi0_deg: float | None
    largest_upright_phi0_deg: float | None
    resonant_fraction: float
    extrapolated: bool
    t_final_s: float
    window_s: float
    resonant_deg: float
    h_s: float = 1.0
    #: the model family ("3rd-order", or "hull": radiation states at rest at every start)
    model: str = "3rd-order"
    #: the model's notes (the hull model's assumptions)
    notes: tuple = ()

    @property
    def criterion(self) -> str:
        return (f"steady roll (max |phi| over the last {self.window_s:g} s of an RK4 h = {self.h_s:g} s run of "
                f"{self.t_final_s:g} s) above {self.resonant_deg:g} deg")


def basin(model: ShipModel, condition: Condition, *, phi0_deg=None, phidot0_deg_s=None, t_final: float = 1500.0,
          window: float = 300.0, resonant_deg: float = 1.0, extrapolate: bool = False, h: float = 1.0,
          capsize_deg: float = 1e3, compiled: bool = True) -> BasinResult:
    """Basin of attraction in (φ0, φ̇0) (other states as the condition's start): steady roll max |φ| over the
    last ``window`` s of an RK4 run (step ``h``, default 1 s, all starts in one batched call); resonant if above
    ``resonant_deg``. Returns the grid, the steady roll [deg], and the smallest |φ0| (φ̇0 = 0) that resonates, with
    the settings (:class:`BasinResult`).

    Any model family (:class:`prctl.model.family.ModelFamily`): for the hull model every start has its radiation
    states at rest (no memory of earlier motion; heave and pitch at the condition's z0 and 0), the same criterion
    object; a run that capsizes (|φ| > ``capsize_deg``, default off) counts with its largest roll."""
    from prctl.simulation.simulator import simulate_batch

    p0 = np.linspace(0.0, 30.0, 61) if phi0_deg is None else np.asarray(phi0_deg, float)
    d0 = np.linspace(-6.0, 6.0, 49) if phidot0_deg_s is None else np.asarray(phidot0_deg_s, float)
    x0s = [[condition.z0, np.radians(a), 0.0, 0.0, np.radians(b), 0.0] for b in d0 for a in p0]
    res = simulate_batch(model, [condition] * len(x0s), t_final=t_final, x0=x0s, extrapolate=extrapolate,
                         capsize_deg=capsize_deg, h=h, compiled=compiled)
    steady = np.array([np.degrees(r.max_abs("phi", r.time[-1] - window)) for r in res]).reshape(d0.size, p0.size)
    status = np.array([r.status for r in res]).reshape(d0.size, p0.size)
    j0 = int(np.argmin(np.abs(d0)))
    line = steady[j0]
    hit = np.flatnonzero((line > resonant_deg) & (p0 > 0))
    smallest = float(p0[hit[0]]) if hit.size else None
    below = p0[(p0 > 0) & (p0 < (smallest if smallest is not None else np.inf)) & (line <= resonant_deg)]
    return BasinResult(ship=model.ship, condition=condition,
                       tuning=float(condition.omega_e / model.roll_natural_frequency()), phi0_deg=p0,
                       phidot0_deg_s=d0, steady_roll_deg=steady, status=status, smallest_resonant_phi0_deg=smallest,
                       largest_upright_phi0_deg=float(below.max()) if below.size else None,
                       resonant_fraction=float(np.mean(steady > resonant_deg)),
                       extrapolated=bool(res[0].extrapolated), t_final_s=float(t_final), window_s=float(window),
                       resonant_deg=float(resonant_deg), h_s=float(h), model=getattr(model, "family", "3rd-order"),
                       notes=tuple(getattr(model, "notes", None) or getattr(getattr(model, "source", None), "notes",
                                                                              ())))


# ---------------------------------------------------------------------------------------------- files
def write_rows(path, rows, columns=None):
    """CSV with a header only (``columns`` for a possibly empty table): :func:`prctl._runtime.formats.write_csv`."""
    return write_csv(path, rows, columns)


def write_bifurcation(model: ShipModel, specs: list[BifurcationSpec], out, *, progress=None,
                      formats: tuple = ("png",)) -> dict:
    """Diagrams of several families (e.g. A_w = 1.5, 2.5, 3.5 m) into ``out``: branches.csv, points.csv,
    bistable.csv, bifurcation.png (in each of ``formats``: png, svg, pdf), summary.json."""
    import json
    from pathlib import Path

    out = Path(out)
    results, rows, prow, brow = [], [], [], []
    for i, sp in enumerate(specs):
        r = bifurcation_diagram(model, sp)
        results.append(r)
        rows += branch_rows(model, r)
        prow += special_rows(model, r)
        for lo, hi in r.bistable:
            t = r.tuning([lo, hi])
            brow.append({"A_w_m": r.spec.condition(lo).A_w, "sweep": r.spec.sweep, "lam_lo": lo, "lam_hi": hi,
                         "tuning_lo": float(t[0]), "tuning_hi": float(t[1]),
                         "extrapolated": r.extrapolated(model, lo) or r.extrapolated(model, hi)})
        if progress:
            progress(i + 1, len(specs))
    write_rows(out / "branches.csv", rows)
    write_rows(out / "points.csv", prow, ["kind", "tuning", "U_m_s", "omega_rad_s", "A_w_m", "extrapolated",
                                           "roll_amplitude_deg", "branch"])
    write_rows(out / "bistable.csv", brow, ["A_w_m", "sweep", "lam_lo", "lam_hi", "tuning_lo", "tuning_hi",
                                             "extrapolated"])
    plot_bifurcation(model, results, out / "bifurcation.png", formats=formats)
    summary = {"families": [{"sweep": r.spec.sweep, "A_w_m": None if r.spec.sweep == "A_w" else r.spec.A_w,
                             "fixed": r.spec.fixed, "fixed_U": r.spec.fixed2, "flips_lam": list(r.flips),
                             "lam_range": [r.spec.lam_min, r.spec.lam_max],
                             "flips_tuning": r.tuning(list(r.flips)).tolist() if r.flips else [],
                             "folds_tuning": [float(r.tuning([b.points[i].lam])[0]) for b in r.branches
                                              for i in b.folds],
                             "bistable_tuning": [r.tuning([a, b]).tolist() for a, b in r.bistable],
                             "branch_ends": [b.end for b in r.branches],
                             "extrapolated": bool(any(r.extrapolated(model, v) for v in r.upright_lam))}
                            for r in results],
               "omega_0_rad_s": model.roll_natural_frequency(), "ship": model.ship,
               "ship_notes": list(model.source.notes)}
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    return summary


def plot_bifurcation(model: ShipModel, results: list[BifurcationResult], path, *, formats=None) -> None:
    from matplotlib.figure import Figure

    n = len(results)
    fig = Figure(figsize=(8, 3.1 * n))
    axes = fig.subplots(n, 1, squeeze=False, sharex=True)
    exps = model.experiments  # the paper's tank tests on the diagram; none for another ship
    w0 = model.roll_natural_frequency()
    for ax, r in zip(axes[:, 0], results, strict=True):
        tu = r.axis(r.upright_lam)
        unst = r.upright_mu > 1
        edges = [r.upright_lam[0], *r.flips, r.upright_lam[-1]]
        first = True
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            if np.interp(0.5 * (a + b), r.upright_lam, r.upright_mu) > 1:
                ta, tb = r.axis([a, b])
                ax.axvspan(ta, tb, color="0.88", label="upright unstable (Floquet tongue)" if first else None)
                first = False
        ax.plot(tu, np.where(unst, np.nan, 0.0), "k-", lw=2)
        ax.plot(tu, np.where(unst, 0.0, np.nan), "k--", lw=1)
        for k, br in enumerate(r.branches):
            t = r.axis([q.lam for q in br.points])
            a = np.degrees([q.amplitude[1] for q in br.points])
            st = np.array([q.stable for q in br.points])
            ax.plot(t, np.where(st, a, np.nan), "C0-", lw=2, label="roll orbit, stable" if k == 0 else None)
            ax.plot(t, np.where(~st, a, np.nan), "C0--", lw=1.2, label="roll orbit, unstable" if k == 0 else None)
            for i in br.folds:
                ax.plot(t[i], a[i], "C3o", ms=6, label="fold" if k == 0 and i == br.folds[0] else None)
        for j, lam in enumerate(r.flips):
            ax.plot(r.axis([lam]), [0], "C2D", ms=6, label="flip (|mu| = 1)" if j == 0 else None)
        # experiments on this family's line
        sel = []
        for e in exps:
            c = model.condition(e.exp)
            on = abs(c.A_w - r.spec.condition(r.spec.lam_min).A_w) < 1e-9 if r.spec.sweep != "A_w" else True
            if r.spec.sweep == "U":
                on = on and abs(c.omega - r.spec.fixed) < 1e-9
            elif r.spec.sweep == "omega":
                on = on and abs(c.U - r.spec.fixed) < 1e-9
            if r.spec.sweep == "A_w":
                on = abs(c.omega - r.spec.fixed) < 1e-9 and abs(c.U - r.spec.fixed2) < 1e-9
            if on:
                sel.append((c.A_w if r.spec.sweep == "A_w" else c.omega_e / w0, e.max_roll_exp_deg, e.exp))
        if sel:
            from prctl.simulation.simulator import simulate_batch

            ax.plot([s[0] for s in sel], [s[1] for s in sel], "r^", ms=6, label="tank max (Table 8)")
            sims = simulate_batch(model, [model.condition(s[2]) for s in sel], t_final=1000.0)
            ax.plot([s[0] for s in sel], [np.degrees(x.max_abs("phi")) for x in sims], "kv", mfc="none", ms=6,
                    label="model, 1000 s ballistic run")
        ax.set_ylabel("roll amplitude [deg]")
        A = r.spec.condition(r.spec.lam_min).A_w
        fixed = (f"omega = {r.spec.fixed:g} rad/s" if r.spec.sweep == "U" else f"U = {r.spec.fixed:g} m/s"
                 if r.spec.sweep == "omega" else f"omega = {r.spec.fixed:g} rad/s, U = {r.spec.fixed2:g} m/s, "
                 f"tuning {float(r.tuning([r.spec.lam_min])[0]):.4f}")
        if r.spec.sweep == "A_w":
            A = "swept"
        ext = " (coefficients clamped outside the tables' range: extrapolated)" if any(
            r.extrapolated(model, v) for v in r.upright_lam) else ""
        a_txt = A if isinstance(A, str) else f"{A:g} m"
        ax.set_title(f"A_w = {a_txt}, sweep {r.spec.sweep}, {fixed}{ext}", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    axes[-1, 0].set_xlabel("A_w [m]" if results[-1].spec.sweep == "A_w" else "tuning omega_e / omega_0")
    fig.tight_layout()
    save_figure(fig, path, formats=formats, dpi=110)


def write_basin(b: BasinResult, out: Path, *, formats: tuple = ("png",)) -> None:
    """basin.csv, basin.png (in each of ``formats``: png, svg, pdf) and summary.json of a :func:`basin` result into
    ``out`` (its own settings)."""
    import json

    from matplotlib.figure import Figure

    write_csv(out / "basin.csv",
              [{"phi0_deg": float(a), "phidot0_deg_s": float(d), "steady_roll_deg": float(b.steady_roll_deg[j, i]),
                "resonant": bool(b.steady_roll_deg[j, i] > b.resonant_deg), "status": b.status[j, i]}
               for j, d in enumerate(b.phidot0_deg_s) for i, a in enumerate(b.phi0_deg)],
              ["phi0_deg", "phidot0_deg_s", "steady_roll_deg", "resonant", "status"], float_fmt=".6g")
    cond = b.condition
    fig = Figure(figsize=(6, 4.5))
    ax = fig.subplots()
    im = ax.pcolormesh(b.phi0_deg, b.phidot0_deg_s, b.steady_roll_deg, shading="nearest", cmap="viridis")
    fig.colorbar(im, ax=ax, label="steady roll amplitude [deg]")
    ax.contour(b.phi0_deg, b.phidot0_deg_s, b.steady_roll_deg, levels=[b.resonant_deg], colors="w", linewidths=1)
    ax.set_xlabel("initial roll phi0 [deg]")
    ax.set_ylabel("initial roll rate [deg/s]")
    fam = " (hull model)" if b.model == "hull" else ""
    ax.set_title(f"{b.ship}{fam}: basin of parametric roll, omega={cond.omega:g} rad/s, U={cond.U:g} m/s, "
                 f"A_w={cond.A_w:g} m (tuning {b.tuning:.3f})", fontsize=8)
    fig.tight_layout()
    save_figure(fig, out / "basin.png", formats=formats, dpi=110)
    (out / "summary.json").write_text(json.dumps({
        "ship": b.ship, "model": b.model, "ship_notes": list(b.notes), "h_s": b.h_s,
        "condition": {"omega_rad_s": cond.omega, "U_m_s": cond.U, "A_w_m": cond.A_w, "z0_m": cond.z0,
                      "experiment": int(cond.label) if cond.label.isdigit() else None},
        "tuning": b.tuning, "smallest_resonant_phi0_deg": b.smallest_resonant_phi0_deg,
        "largest_upright_phi0_deg": b.largest_upright_phi0_deg,
        "note": "on the grid (phidot0 = 0): the threshold lies between largest_upright_phi0_deg and "
                "smallest_resonant_phi0_deg (null when none on the grid)",
        "resonant_fraction": b.resonant_fraction, "extrapolated": b.extrapolated,
        "criterion": b.criterion}, indent=2))
