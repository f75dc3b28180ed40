"""Floquet stability of the upright ship in the hull model: onset of parametric roll with the radiation memory.

In a regular head wave the upright ship (φ = φ̇ = 0) moves on a periodic orbit of heave, pitch and their radiation
states (period T = 2π/ω_e). By port-starboard symmetry the roll perturbation decouples at first order: the roll
variational system in x_r = [δφ, δφ̇, δξ_roll] (the roll radiation states: the Cummins memory of roll, so roll
radiates at the frequency it moves at, ω_e/2 in principal resonance) is linear with T-periodic coefficients — the
instantaneous roll stiffness −∂Q_φ/∂φ of the wetted hull along the orbit. Its monodromy matrix Φ(T) gives the
Floquet multipliers; the upright ship is unstable (parametric roll starts) if one lies outside the unit circle.

The orbit is reached by simulation from rest (``settle_s``; heave and pitch are well damped), its periodicity
residual reported; Φ(T) is the exact Jacobian of the RK4 map over one period (the variational equation integrated
by the same RK4 steps). The quadratic viscous roll damping vanishes at first order: the verdict is that of
infinitesimal roll (onset), as the 3rd-order model's Floquet chart.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from prctl._runtime.threads import batch_threads
from prctl.model.hull_model import HullModel, balance_heave_pitch
from prctl.model.third_order import Condition
from prctl.simulation.integrators import jit_function

__all__ = ["HullFloquetResult", "hull_floquet", "quasi_static_stability", "roll_state_indices", "QUASI_STATIC_PERIODS"]


@dataclass(kw_only=True, frozen=True)
class HullFloquetResult:
    """Floquet verdict of one condition in the hull model.

    Attributes
    ----------
    condition : Condition
    multipliers : numpy.ndarray
        Floquet multipliers of the roll subsystem (complex), largest modulus first.
    exponent : float
        Largest Floquet exponent ln|μ|/T [1/s] (> 0: roll grows from the upright orbit).
    unstable : bool
    period_s : float
        T = 2π/|ω_e| [s] (infinite at ω_e = 0).
    periodicity_residual : float
        max |x(t + T) − x(t)| of the heave/pitch states at the end of the settling [m, rad, m/s, rad/s] (0 in the
        quasi-static regime).
    settings : dict
        n_steps per period and settle_s.
    regime : {"periodic", "quasi-static"}
        "quasi-static" when the encounter period exceeds :data:`QUASI_STATIC_PERIODS` roll periods (following seas
        near ω_e = 0): the ship rides each spot of the wave for longer than the roll takes to respond, and the
        verdict is that of the frozen wave (pure loss of stability where the roll stiffness on some spot is
        negative; multipliers then empty, ``exponent`` the frozen growth rate √(−C44/(I_x + A44(∞))), 0 if stable
        (damping not counted)).
    gm_min_m : float
        In the quasi-static regime: the least roll stiffness over the wave's spots as a metacentric height
        C44/(m g) [m] (heave and pitch in static equilibrium on each spot); NaN otherwise.
    """

    condition: Condition
    multipliers: np.ndarray
    exponent: float
    unstable: bool
    period_s: float
    periodicity_residual: float
    settings: dict
    regime: str = "periodic"
    gm_min_m: float = float("nan")


#: encounter periods longer than this many natural roll periods are treated as quasi-static
QUASI_STATIC_PERIODS = 10.0


def roll_state_indices(model: HullModel) -> list[int]:
    """Indices of the roll subsystem in the state: φ, φ̇ and the radiation states driven by φ̇ or feeding roll."""
    d = model.data
    xi = [7 + i for i in range(model.n_radiation) if d.Br[i, 1] != 0.0 or d.Cr[1, i] != 0.0]
    return [1, 4, *xi]


def _monodromy_function(model: HullModel, n_steps: int, n_settle: int, compiled: bool = True) -> ca.Function:
    def build():
        nx = model.n_states
        r = roll_state_indices(model)
        m = len(r)
        x = ca.MX.sym("x", nx)
        p = ca.MX.sym("p", model.f.size1_in(2))
        u0 = ca.DM.zeros(1)
        f = model.f(x, u0, p)
        J = ca.jacobian(f[r], x)[:, r]
        Phi = ca.MX.sym("Phi", m, m)
        h = 2 * np.pi / ca.fabs(p[2]) / n_steps  # p[2] = the signed encounter frequency
        F = ca.Function("F", [x, p], [f])
        G = ca.Function("G", [x, Phi, p], [f, J @ Phi])

        def rk4(fun, xx, pp):
            k1 = fun(xx, pp)
            k2 = fun(xx + h / 2 * k1, pp)
            k3 = fun(xx + h / 2 * k2, pp)
            k4 = fun(xx + h * k3, pp)
            return xx + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

        step = ca.Function("step", [x, p], [rk4(F, x, p)])

        def aug(z, pp):
            xx, PP = z[:nx], ca.reshape(z[nx:], m, m)
            a, b = G(xx, PP, pp)
            return ca.vertcat(a, ca.vec(b))

        z = ca.MX.sym("z", nx + m * m)
        astep = ca.Function("astep", [z, p], [rk4(aug, z, p)])
        settle = step.mapaccum("settle", n_settle)
        period = astep.mapaccum("period", n_steps)
        X0, P = ca.MX.sym("X0", nx), ca.MX.sym("P", p.numel())
        xs = settle(X0, ca.repmat(P, 1, n_settle))
        x_start = xs[:, -1]
        zs = period(ca.vertcat(x_start, ca.vec(ca.DM.eye(m))), ca.repmat(P, 1, n_steps))
        zT = zs[:, -1]
        hp = [0, 2, 3, 5]  # heave, pitch and their rates
        res = ca.mmax(ca.fabs(zT[hp] - x_start[hp]))
        return jit_function(f"hull_monodromy_{n_steps}_{n_settle}", [X0, P],
                            [ca.reshape(zT[nx:], m, m), res], compiled=compiled)

    return model.functions.get(("hull_monodromy", n_steps, n_settle, compiled), build)


def hull_floquet(model: HullModel, conditions: Sequence[Condition], *, n_steps: int = 64,
                 settle_s: float = 300.0, compiled: bool = True) -> list[HullFloquetResult]:
    """Floquet multipliers of the upright hull-model ship in each regular-wave condition along the hull (head or
    following seas; in oblique seas the roll is excited directly and the upright ship is no orbit: refused). An
    encounter period longer than :data:`QUASI_STATIC_PERIODS` roll periods is judged quasi-statically
    (:func:`quasi_static_stability`) instead of by a division by ω_e.

    Parameters
    ----------
    n_steps : int
        RK4 steps per encounter period (a multiple of it where a period is longer than n_steps steps of 1/32 of
        the roll period).
    settle_s : float
        Time [s] simulated from rest (upright) before the period whose monodromy is taken; rounded up to whole
        periods of the condition (the same number of steps for all conditions: that of the longest period).
    compiled : bool
        JIT-compile the period map (the same arithmetic; compiling takes a minute or two, which pays off for a
        grid of conditions, not for one or two).
    """
    conds = list(conditions)
    if not conds:
        return []
    params = model.parameters_many(conds)  # refuses waves across the hull (the upright ship is then no orbit)
    w0 = model.roll_natural_frequency()
    slow = [abs(p[2]) < w0 / QUASI_STATIC_PERIODS for p, _ in params]
    out: list[HullFloquetResult | None] = [None] * len(conds)
    for i, c in enumerate(conds):
        if slow[i]:
            out[i] = quasi_static_stability(model, c)
    # at least 32 RK4 steps per roll period: a long encounter period takes a multiple of n_steps per period
    h_max = 2 * np.pi / w0 / 32
    groups: dict[int, list[int]] = {}
    for i in range(len(conds)):
        if not slow[i]:
            T = 2 * np.pi / abs(params[i][0][2])
            groups.setdefault(int(n_steps) * int(np.ceil(T / (int(n_steps) * h_max))), []).append(i)
    for n_eff, idx in sorted(groups.items()):
        for i, r in zip(idx, _periodic([conds[i] for i in idx], [params[i] for i in idx], model, n_eff, settle_s,
                                       compiled), strict=True):
            out[i] = r
    return out


def quasi_static_stability(model: HullModel, cond: Condition, *, n_spots: int = 36) -> HullFloquetResult:
    """The frozen-wave verdict (ω_e → 0): on each of ``n_spots`` spots of the wave along the hull, heave and pitch in
    static equilibrium (Newton on the wetted-hull forces), the upright roll stiffness C44 = −∂Q_φ/∂φ; unstable
    (pure loss of stability) if it is negative on any spot."""
    d = model.data
    p = model.parameters_many([cond])[0][0]
    s, ps = ca.MX.sym("s", 3), ca.MX.sym("psi")
    Q = model._Q(s, [p[0]], [p[1]], [ps], [p[9]], None)
    F = ca.Function("Qs", [s, ps], [Q, ca.jacobian(Q, s)])
    W = d.mass * d.g
    C44 = []
    for psi in np.linspace(0, 2 * np.pi, int(n_spots), endpoint=False):
        _, _, J = balance_heave_pitch(F, np.zeros(3), psi, tol_z=1e-9 * W, tol_theta=1e-9 * W * 100, iters=60)
        C44.append(-float(J[1, 1]))
    cmin = min(C44)
    rate = float(np.sqrt(-cmin / (d.I_x + d.A_inf[1, 1]))) if cmin < 0 else 0.0
    T = 2 * np.pi / abs(p[2]) if p[2] != 0 else float("inf")
    return HullFloquetResult(condition=cond, multipliers=np.array([], dtype=complex), exponent=rate,
                             unstable=bool(cmin < 0), period_s=float(T), periodicity_residual=0.0,
                             settings={"n_spots": int(n_spots)}, regime="quasi-static", gm_min_m=cmin / W)


def _periodic(conds, params, model, n_steps, settle_s, compiled) -> list[HullFloquetResult]:
    T = np.array([2 * np.pi / abs(p[2]) for p, _ in params])
    n_settle = int(np.ceil(settle_s / T.min())) * n_steps
    F = _monodromy_function(model, int(n_steps), n_settle, compiled)
    n = len(conds)
    nt = batch_threads()
    Fm = F.map(n, "thread", nt) if n > 1 and nt > 1 else (F.map(n) if n > 1 else F)
    X0 = np.zeros((model.n_states, n))
    X0[0] = [c.z0 for c in conds]
    P = np.stack([p for p, _ in params], axis=1)
    Ms, res = Fm(X0, P)
    Ms, res = np.array(Ms), np.atleast_1d(np.array(res).ravel())
    m = Ms.shape[0]
    out = []
    for i, (c, Tc) in enumerate(zip(conds, T, strict=True)):
        mu = np.linalg.eigvals(Ms[:, i * m:(i + 1) * m])
        mu = mu[np.argsort(-np.abs(mu))]
        expo = float(np.log(np.abs(mu[0])) / Tc)
        out.append(HullFloquetResult(condition=c, multipliers=mu, exponent=expo, unstable=bool(np.abs(mu[0]) > 1.0),
                                     period_s=float(Tc), periodicity_residual=float(res[i]),
                                     settings={"n_steps": int(n_steps), "settle_s": float(n_settle * Tc / n_steps)}))
    return out
