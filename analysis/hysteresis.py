"""Bistable bands by brute force: settled roll amplitudes swept up and down a one-parameter family of head waves.

For a model whose full state makes the exact (CasADi) continuation of :mod:`prctl.analysis.bifurcation`
impractical — the hull model (:class:`prctl.model.hull_model.HullModel`): 7 + n_r states, a right-hand side ~370
times the 3rd-order model's, whose exact monodromy of the full state would need 7 + n_r directional derivatives per
step — this module finds the attractors a diagram shows by simulation, and says so in every result
(:data:`METHOD`); it also gives the start of the full-state continuation on a difference shooting map
(:mod:`prctl.analysis.hull_orbits`), which finds the unstable orbits and folds a sweep cannot:

* **Up and down sweeps**: along λ (speed, wave frequency or amplitude, :class:`~prctl.analysis.bifurcation.
  BifurcationSpec`) a run of ``periods`` encounter periods at each grid value, started from the final state of the
  previous value (heave, pitch, roll, the radiation memory and the wave phase carried over), once with λ increasing
  and once decreasing. Where the carried roll is below ``kick_deg`` it is set to ``kick_deg`` (the upright ship is
  an equilibrium: a small disturbance reveals an instability, as the simulations' φ0 = 0.5°). The settled amplitude
  is max |φ| over the last ``window_periods`` periods; its periodicity residual the largest change of any state
  (ψ excepted) over the last two periods (the period-2T orbit of principal resonance: 0 on a periodic orbit of the
  discrete map).
* The runs step in the encounter phase (ψ, ``n_steps`` RK4 steps per encounter period: dx/dψ = f(x)/ω_e, the same
  trajectory as in time with the step 2π/(n_steps ω_e)), so every λ has a whole number of steps per period and one
  compiled function serves the whole sweep.
* **Upright stability**: the Floquet exponent of the upright ship at each λ, ln max|μ| / 2T: the hull model's from
  the multipliers of its full state's upright 2T orbit on the central-difference shooting map
  (:func:`prctl.analysis.hull_orbits.upright_multipliers`; checked against the roll subsystem's exact variational
  monodromy, :func:`prctl.stability.hull_floquet.hull_floquet`), the 3rd-order model's
  :func:`prctl.stability.ship_floquet.ship_floquet_batch`.
* **Bistable**: λ where the upright ship is linearly stable (exponent ≤ 0) and a sweep settles at a roll of at least
  ``level_deg``: a large orbit coexists with the upright ship ("linearly stable but large roll"). Bands are runs of
  such grid values (their edges known to one grid step).
* **Capture amplitude** at each bistable λ: the smallest initial roll from rest (all other states, radiation
  included, zero; ψ = 0) whose run ends on the large orbit (late roll ≥ ``level_deg`` and ≥ 75 % of the run from
  the top), by ``bisections`` halvings of [0, top], top = the large orbit's settled amplitude (at most
  ``phi0_max_deg``: a start at rest far above the orbit can overshoot its basin), the upper end (conservative by at
  most top/2^n), as :func:`prctl.stability.bistability.capture_grid`; 0 where the upright ship is unstable, +inf
  where nothing large is reached from the top.

Any model family runs through it (the 3rd-order model too, for a like-for-like comparison at the same conditions).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from prctl._runtime.formats import save_figure, write_csv
from prctl.errors import ConditionError
from prctl.model.third_order import Condition

from .bifurcation import SWEEPS, BifurcationSpec
from .hull_orbits import DifferenceShootingMap, phase_map, upright_multipliers

__all__ = ["METHOD", "SweepSettings", "SweepDiagram", "resolve_sweep_spec", "hull_sweep_defaults", "sweep_diagram",
           "write_sweep_diagrams"]

#: what every result of this module states
METHOD = ("brute-force up/down sweep of settled amplitudes (not a continuation): at each parameter value a run of "
          "whole encounter periods from the previous value's final state, once with the parameter increasing and once "
          "decreasing; bistable where the upright ship is linearly stable (Floquet) and a sweep settles at large roll; "
          "band edges to one grid step; unstable orbits are not found")


@dataclass(kw_only=True, frozen=True)
class SweepSettings:
    """The sweep's settings.

    Attributes
    ----------
    n_lam : int
        Grid values of λ (uniform over the spec's range).
    periods : int
        Encounter periods per run (even: the amplitude window and the residual span whole 2T orbits).
    window_periods : int
        The amplitude is max |φ| over the last this many periods (even).
    n_steps : int
        RK4 steps per encounter period (18 at ω_e = 0.73 rad/s: 0.48 s, the hull model's h = 0.5 s).
    kick_deg : float
        The least roll a run starts from [deg] (the carried roll is raised to it).
    level_deg : float
        A settled roll of at least this is "large" [deg].
    phi0_max_deg : float
        The capture bisection's upper end [deg].
    bisections : int
        Halvings of the capture bisection (0: no capture amplitudes).
    """

    n_lam: int = 21
    periods: int = 160
    window_periods: int = 20
    n_steps: int = 18
    kick_deg: float = 0.5
    level_deg: float = 2.0
    phi0_max_deg: float = 30.0
    bisections: int = 5

    def check(self) -> None:
        for n in ("n_lam", "periods", "window_periods", "n_steps"):
            v = getattr(self, n)
            if isinstance(v, bool) or int(v) != v or v < 1:
                raise ConditionError(f"{n} must be a positive integer, got {v!r}")
        if self.n_lam < 2:
            raise ConditionError(f"n_lam must be at least 2, got {self.n_lam}")
        if self.periods % 2 or self.window_periods % 2 or not 2 <= self.window_periods < self.periods:
            raise ConditionError(f"periods ({self.periods}) and window_periods ({self.window_periods}) must be even, "
                                 "with 2 <= window_periods < periods")
        if self.n_steps < 8:
            raise ConditionError(f"n_steps must be at least 8, got {self.n_steps}")
        for n in ("kick_deg", "level_deg", "phi0_max_deg"):
            v = getattr(self, n)
            if not (np.isfinite(v) and v > 0):
                raise ConditionError(f"{n} must be positive, got {v}")
        if isinstance(self.bisections, bool) or int(self.bisections) != self.bisections or self.bisections < 0:
            raise ConditionError(f"bisections must be a non-negative integer, got {self.bisections!r}")


@dataclass(kw_only=True, frozen=True)
class SweepDiagram:
    """The up and down sweeps of one family (see the module's notes).

    Attributes
    ----------
    ship, model : str
        The ship and the model family.
    spec : BifurcationSpec
        The family (resolved).
    settings : SweepSettings
    lam : numpy.ndarray
        The grid of λ (SI).
    omega_0 : float
        The model's ω_0 [rad/s] (the tuning ω_e/ω_0).
    upright_exponent : numpy.ndarray
        Largest Floquet exponent of the upright ship [1/s] (> 0: unstable).
    up_roll_deg, down_roll_deg : numpy.ndarray
        Settled roll amplitude of the increasing and decreasing sweeps [deg] (NaN where a run failed).
    up_residual, down_residual : numpy.ndarray
        Largest change of any state (ψ excepted; SI, radiation states in their own units) over the last two periods.
    up_residual_roll_deg, down_residual_roll_deg : numpy.ndarray
        The roll's part of it [deg].
    up_x, down_x : numpy.ndarray
        (n_lam, n_x): each sweep's final state at each value (an orbit's state at ψ ≡ 0 mod 2π where it settled).
    capture_deg : numpy.ndarray
        Capture amplitude [deg] at the bistable values (0 where the upright ship is unstable, +inf where nothing
        large is reached, NaN where not computed).
    bistable : tuple
        (λ_lo, λ_hi) grid values bounding each bistable band.
    method : str
    notes : tuple
    """

    ship: str
    model: str
    spec: BifurcationSpec
    settings: SweepSettings
    lam: np.ndarray
    omega_0: float
    upright_exponent: np.ndarray
    up_roll_deg: np.ndarray
    down_roll_deg: np.ndarray
    up_residual: np.ndarray
    down_residual: np.ndarray
    up_residual_roll_deg: np.ndarray
    down_residual_roll_deg: np.ndarray
    up_x: np.ndarray
    down_x: np.ndarray
    capture_deg: np.ndarray
    bistable: tuple
    method: str = METHOD
    notes: tuple = field(default_factory=tuple)

    def conditions(self) -> list[Condition]:
        return [self.spec.condition(float(v)) for v in self.lam]

    @property
    def tuning(self) -> np.ndarray:
        """ω_e/ω_0 of the grid (the model's own ω_0)."""
        return np.array([c.omega_e for c in self.conditions()]) / self.omega_0

    def bistable_mask(self) -> np.ndarray:
        big = np.fmax(self.up_roll_deg, self.down_roll_deg) >= self.settings.level_deg
        return (self.upright_exponent <= 0) & big

    def rows(self) -> list[dict]:
        """One row per grid value (units in the names)."""
        out = []
        for i, c in enumerate(self.conditions()):
            out.append({"model": self.model, "lam": float(self.lam[i]), "tuning": float(self.tuning[i]),
                        "U_m_s": c.U, "omega_rad_s": c.omega, "A_w_m": c.A_w,
                        "upright_exponent_1_s": float(self.upright_exponent[i]),
                        "upright_stable": bool(self.upright_exponent[i] <= 0),
                        "up_roll_deg": float(self.up_roll_deg[i]), "down_roll_deg": float(self.down_roll_deg[i]),
                        "up_residual": float(self.up_residual[i]), "down_residual": float(self.down_residual[i]),
                        "up_residual_roll_deg": float(self.up_residual_roll_deg[i]),
                        "down_residual_roll_deg": float(self.down_residual_roll_deg[i]),
                        "bistable": bool(self.bistable_mask()[i]), "capture_deg": float(self.capture_deg[i])})
        return out


ROW_COLUMNS = ["model", "lam", "tuning", "U_m_s", "omega_rad_s", "A_w_m", "upright_exponent_1_s", "upright_stable",
               "up_roll_deg", "down_roll_deg", "up_residual", "down_residual", "up_residual_roll_deg",
               "down_residual_roll_deg", "bistable", "capture_deg"]


def _is_hull(model) -> bool:
    return getattr(model, "family", None) == "hull"


def hull_sweep_defaults(model, spec: BifurcationSpec) -> tuple:
    """(fixed, fixed2, λ_min, λ_max) of ``spec`` on the hull model where not given: the fixed ω [rad/s] or U [m/s]
    at the middle of its BEM grid or damping table, λ over their range (A_w: 0.2-4.5 m); unchecked."""
    from .hull_chart import hull_data_range

    r = hull_data_range(model)
    fixed, fixed2, lo, hi = spec.defaults(r, (0.5 * (r.omega_min + r.omega_max), 0.5 * (r.U_min + r.U_max)))
    return float(fixed), fixed2, lo, hi


def resolve_sweep_spec(model, spec: BifurcationSpec) -> BifurcationSpec:
    """``spec`` resolved on ``model``'s data: the 3rd-order model's tables (:meth:`BifurcationSpec.resolved`), or
    the hull model's BEM grid and damping table (defaults: their range; every grid end checked inside them: wave,
    encounter and roll frequency, speed; no extrapolation)."""
    if not _is_hull(model):
        return spec.resolved(model)
    from .hull_chart import check_inside

    if spec.sweep not in SWEEPS:
        raise ConditionError(f"sweep must be one of {', '.join(SWEEPS)}, got {spec.sweep!r}")
    if spec.extrapolate:
        raise ConditionError("the hull model's sweep does not extrapolate (its BEM grid and damping table bound it)")
    out = spec.bounded(*hull_sweep_defaults(model, spec), extrapolate=False)
    check_inside(model, [out.condition(v) for v in (out.lam_min, out.lam_max)])
    return out


def _parameters(model, conds, extrapolate: bool) -> np.ndarray:
    ps = model.parameters_many(conds, extrapolate=extrapolate)
    return np.stack([np.r_[p, c.omega_e] for (p, _), c in zip(ps, conds, strict=True)], axis=1)


def _upright_exponents(model, spec, lam, conds, compiled: bool, n_steps: int, x_settled=None) -> np.ndarray:
    if _is_hull(model):  # the full state's upright orbit and its multipliers on the difference map
        sm = DifferenceShootingMap(model, spec, n_steps=n_steps, compiled=compiled)
        y0 = None
        if x_settled is not None and np.all(np.isfinite(x_settled)):  # Newton from the sweep's heave and pitch
            from prctl.stability.hull_floquet import roll_state_indices

            x = np.asarray(x_settled, float).copy()
            x[roll_state_indices(model)] = 0.0
            y0 = sm.shooting_state(x)
        mu, _ = upright_multipliers(sm, lam, y0=y0)
        return np.log(mu) / np.array([4 * np.pi / c.omega_e for c in conds])
    from prctl.stability.ship_floquet import ship_floquet_batch

    return np.array([r.verdict.exponent for r in ship_floquet_batch(model, conds, extrapolate=True)])


def _late(traj, R, n_total, n_steps, window_periods):
    """Per run: the late roll amplitude [rad], the state residual over the last 2 periods, its roll part [rad], the
    final state, finite or not."""
    nx = traj.shape[0]
    T = traj.reshape(nx, R, n_total)
    w = int(window_periods) * int(n_steps)
    amp = np.max(np.abs(T[1, :, -w:]), axis=1)
    keep = [i for i in range(nx) if i != 6]
    d = np.abs(T[keep, :, -1] - T[keep, :, -1 - 2 * n_steps])
    ok = np.all(np.isfinite(T[:, :, -w:]), axis=(0, 2))
    return amp, np.max(d, axis=0), d[1], T[:, :, -1].copy(), ok


def _run_pair(F, X0, P, R, n_total, st):
    with np.errstate(all="ignore"):
        traj = F(X0, P)
    return _late(traj, R, n_total, st.n_steps, st.window_periods)


def sweep_diagram(model, spec: BifurcationSpec, settings: SweepSettings = SweepSettings(), *, compiled: bool = True,
                  progress=None) -> SweepDiagram:
    """The up and down sweeps, the upright Floquet exponents, the bistable bands and the capture amplitudes of one
    family on ``model`` (any family; the hull model's radiation states carried from value to value)."""
    settings.check()
    spec = resolve_sweep_spec(model, spec)
    st = settings
    lam = np.linspace(spec.lam_min, spec.lam_max, int(st.n_lam))
    conds = [spec.condition(float(v)) for v in lam]
    if any(c.omega_e <= 0 for c in conds):
        raise ConditionError("the sweep needs head waves met at a positive encounter frequency")
    P = _parameters(model, conds, spec.extrapolate)
    n_total = int(st.periods) * int(st.n_steps)
    F = phase_map(model, st.n_steps, st.periods, compiled)
    nx = model.n_states
    kick = np.radians(st.kick_deg)
    n = lam.size
    roll = {"up": np.full(n, np.nan), "down": np.full(n, np.nan)}
    res = {"up": np.full(n, np.nan), "down": np.full(n, np.nan)}
    res_roll = {"up": np.full(n, np.nan), "down": np.full(n, np.nan)}
    xs = {"up": np.full((n, nx), np.nan), "down": np.full((n, nx), np.nan)}
    x = np.zeros((nx, 2))
    x[0] = [conds[0].z0, conds[-1].z0]
    for k in range(n):
        i_up, i_dn = k, n - 1 - k
        for j in range(2):
            if not np.all(np.isfinite(x[:, j])):
                x[:, j] = 0.0
            x[6, j] = np.mod(x[6, j], 2 * np.pi)
            if abs(x[1, j]) < kick:
                x[1, j] = kick if x[1, j] >= 0 else -kick
        amp, r_all, r_roll, xf, ok = _run_pair(F, x, P[:, [i_up, i_dn]], 2, n_total, st)
        for j, (key, i) in enumerate((("up", i_up), ("down", i_dn))):
            if ok[j]:
                roll[key][i], res[key][i], res_roll[key][i] = np.degrees(amp[j]), r_all[j], np.degrees(r_roll[j])
                xs[key][i] = xf[:, j]
                xs[key][i, 6] = np.mod(xf[6, j], 2 * np.pi)
        x = xf
        if progress:
            progress(k + 1, n)
    expo = _upright_exponents(model, spec, lam, conds, compiled, st.n_steps, x_settled=xs["up"][0])
    big = np.fmax(roll["up"], roll["down"]) >= st.level_deg
    mask = (expo <= 0) & big
    cap = np.where(expo > 0, 0.0, np.nan)
    idx = np.flatnonzero(mask)
    if st.bisections and idx.size:
        large = np.radians(np.fmax(roll["up"], roll["down"])[idx])
        cap[idx] = _capture(model, F, P[:, idx], n_total, st, np.minimum(large, np.radians(st.phi0_max_deg)))
    bands, start = [], None
    for i in range(n + 1):
        on = i < n and mask[i]
        if on and start is None:
            start = i
        if not on and start is not None:
            bands.append((float(lam[start]), float(lam[i - 1])))
            start = None
    w0 = model.roll_natural_frequency()
    if not _is_hull(model):  # the 3rd-order model's ω_0 depends on the condition: its mean over the grid
        w0 = float(np.mean([model.roll_natural_frequency(c.omega, c.U) for c in conds]))
    notes = tuple(getattr(model, "notes", None) or getattr(getattr(model, "source", None), "notes", ()))
    return SweepDiagram(ship=model.ship, model=getattr(model, "family", "3rd-order"), spec=spec, settings=st, lam=lam,
                        omega_0=float(w0), upright_exponent=expo, up_roll_deg=roll["up"], down_roll_deg=roll["down"],
                        up_residual=res["up"], down_residual=res["down"], up_residual_roll_deg=res_roll["up"],
                        down_residual_roll_deg=res_roll["down"], up_x=xs["up"], down_x=xs["down"], capture_deg=cap,
                        bistable=tuple(bands), notes=notes)


def _capture(model, F, P, n_total, st, top) -> np.ndarray:
    """Capture amplitudes [deg] at the parameter columns of ``P`` (pairs of runs from rest, bisection on φ0 in
    [0, ``top``] [rad]: the large orbit's amplitude, at most φ0_max; a start far above the orbit can overshoot its
    basin)."""
    m = P.shape[1]
    nx = model.n_states

    def late(phi0):
        out = np.empty(m)
        for a in range(0, m, 2):
            cols = list(range(a, min(a + 2, m)))
            pc = P[:, cols + [cols[-1]] * (2 - len(cols))]
            X0 = np.zeros((nx, 2))
            X0[1] = np.r_[phi0[cols], [phi0[cols[-1]]] * (2 - len(cols))]
            amp, _, _, _, ok = _run_pair(F, X0, pc, 2, n_total, st)
            amp = np.where(ok, amp, np.inf)
            out[cols] = amp[: len(cols)]
        return out

    top = np.asarray(top, dtype=float)
    level = np.radians(st.level_deg)
    big = late(top)
    caught = big >= level
    lo, hi = np.zeros(m), top.copy()
    for _ in range(int(st.bisections)):
        mid = 0.5 * (lo + hi)
        lt = late(mid)
        yes = (lt >= level) & (lt >= 0.75 * np.where(np.isfinite(big), big, mid))
        hi = np.where(yes, mid, hi)
        lo = np.where(yes, lo, mid)
    return np.where(caught, np.degrees(hi), np.inf)


def write_sweep_diagrams(results: list[SweepDiagram], out: str | Path, *, formats: tuple = ("png",)) -> dict:
    """branches.csv (one row per model, family and grid value), bistable.csv, bifurcation.png (in each of
    ``formats``: png, svg, pdf) and summary.json (the method, the settings, each family's bands in λ and tuning)
    into ``out``; returns the summary."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows, brow = [], []
    for k, r in enumerate(results):
        rows += [{"family": k + 1, **row} for row in r.rows()]
        t = dict(zip(r.lam.tolist(), r.tuning.tolist(), strict=True))
        for lo, hi in r.bistable:
            sel = (r.lam >= lo) & (r.lam <= hi) & np.isfinite(r.capture_deg)
            brow.append({"family": k + 1, "model": r.model, "sweep": r.spec.sweep, "A_w_m": r.spec.condition(lo).A_w,
                         "lam_lo": lo, "lam_hi": hi, "tuning_lo": t[lo], "tuning_hi": t[hi],
                         "capture_min_deg": float(np.min(r.capture_deg[sel])) if sel.any() else float("nan"),
                         "capture_max_deg": float(np.max(r.capture_deg[sel])) if sel.any() else float("nan")})
    write_csv(out / "branches.csv", rows, ["family", *ROW_COLUMNS])
    write_csv(out / "bistable.csv", brow, ["family", "model", "sweep", "A_w_m", "lam_lo", "lam_hi", "tuning_lo",
                                           "tuning_hi", "capture_min_deg", "capture_max_deg"])
    summary = {"method": METHOD, "ship": results[0].ship if results else None,
               "families": [{"model": r.model, "spec": asdict(r.spec), "settings": asdict(r.settings),
                             "omega_0_rad_s": r.omega_0, "tuning_range": [float(r.tuning[0]), float(r.tuning[-1])],
                             "bistable_lam": [list(b) for b in r.bistable],
                             "bistable_tuning": [[float(r.tuning[r.lam == lo][0]), float(r.tuning[r.lam == hi][0])]
                                                 for lo, hi in r.bistable],
                             "largest_residual_roll_deg": float(np.nanmax(np.r_[r.up_residual_roll_deg,
                                                                                r.down_residual_roll_deg])),
                             "notes": list(r.notes)} for r in results]}
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    plot_sweep_diagrams(results, out / "bifurcation.png", formats=formats)
    return summary


def plot_sweep_diagrams(results: list[SweepDiagram], path: Path, *, formats=None) -> None:
    from matplotlib.figure import Figure

    n = max(1, len(results))
    fig = Figure(figsize=(8, 3.0 * n))
    axes = fig.subplots(n, 1, squeeze=False)
    for ax, r in zip(axes[:, 0], results, strict=False):
        xax = r.lam if r.spec.sweep == "A_w" else r.tuning
        un = r.upright_exponent > 0
        for i in np.flatnonzero(un):
            lo = xax[max(i - 1, 0)] if i > 0 else xax[i]
            ax.axvspan(0.5 * (lo + xax[i]), 0.5 * (xax[i] + xax[min(i + 1, len(xax) - 1)]), color="0.88", lw=0)
        ax.plot(xax, r.up_roll_deg, "C0->", ms=4, label="sweep up (increasing)")
        ax.plot(xax, r.down_roll_deg, "C3-<", ms=4, lw=1, label="sweep down (decreasing)")
        m = r.bistable_mask()
        ax.plot(xax[m], np.zeros(m.sum()), "ks", ms=5, label="bistable (upright stable + large roll)")
        cap = np.where(np.isfinite(r.capture_deg) & (r.capture_deg > 0), r.capture_deg, np.nan)
        if np.isfinite(cap).any():
            ax.plot(xax, cap, "C2v", ms=5, label="capture amplitude (from rest)")
        A = "swept" if r.spec.sweep == "A_w" else f"{r.spec.A_w:g} m"
        ax.set_title(f"{r.ship}, {r.model} model: A_w = {A}, sweep {r.spec.sweep} (grey: upright unstable)",
                     fontsize=9)
        ax.set_ylabel("settled roll [deg]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, loc="upper left")
        ax.set_xlabel("A_w [m]" if r.spec.sweep == "A_w" else "tuning omega_e / omega_0 (the model's own)")
    fig.suptitle("brute-force up/down sweeps of settled amplitudes (not a continuation)", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, formats=formats, dpi=100)
