"""The parametric excitation a model's roll sees along its upright heave-pitch orbit (issue 29: which part of a model
the tank error points to).

In head seas the upright ship (φ = 0, φ̇ = 0) stays upright: its heave and pitch settle on a periodic orbit of the
encounter period, and along it the roll stiffness

    k(t) = −∂Q_φ/∂φ |_{φ = 0}   (the hull model: the exact pressure on the instantaneous wetted hull)
    k(t) = K_φ + K_zφ z + K_φθ θ + K_ζφ(t) + ½ K_zzφ z² + ½ K_θθφ θ² + K_zφθ z θ   (the 3rd-order model, eq. (31)-(34))

is periodic. Its mean k₀ and its first harmonic k₁ (at the encounter frequency, k(t) ≈ k₀ + Re[k₁ e^{iψ}], ψ the
encounter phase of the wave at G) set the principal parametric resonance: with h = |k₁|/k₀ the Mathieu form
φ̈ + 2ζω₀φ̇ + ω₀²(1 + h cos ω_e t)φ = 0 grows at exact tuning when h > 4ζ (first order), at the rate (h/4 − ζ) ω₀.
Crossing the stiffness of one model with the orbit of another separates the restoring (exact forces against their
Taylor coefficients) from the heave-pitch motions that drive it.

Functions: :func:`harmonics` (mean and first harmonic of samples over one period), :func:`taylor_roll_stiffness`
(the 3rd-order form), :func:`exact_roll_stiffness` (the hull model's, by CasADi's exact derivative of its wetted-hull
forces), :func:`upright_orbit` (the periodic heave-pitch orbit of any model family at φ = 0, by RK4 to a periodic
state).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from prctl.errors import ConditionError
from prctl.model.wetted import wetted_forces

__all__ = ["harmonics", "taylor_roll_stiffness", "exact_roll_stiffness", "exact_roll_stiffness_function",
           "upright_orbit", "UPRIGHT_STATES"]

#: the physical states every model family shares (first seven): z [m, down], φ, θ [rad], rates, ψ [rad]
UPRIGHT_STATES = ("z", "phi", "theta", "z_dot", "phi_dot", "theta_dot", "psi")


def harmonics(values, psi) -> dict:
    """Mean and first harmonic of a periodic signal sampled at ``psi`` [rad], uniformly over one period of ψ
    (``psi[i] = psi[0] + 2π i / N``): ``mean``, ``first`` (complex c₁ with values ≈ mean + Re[c₁ e^{iψ}]),
    ``amplitude`` |c₁|, ``phase_rad`` arg c₁ (the signal's maximum lies at ψ = −arg c₁), ``second`` (|c₂|).

    Raises
    ------
    ConditionError
        Unless the samples are uniform over one period (within 1e-9 rad).
    """
    v = np.asarray(values, dtype=float)
    p = np.asarray(psi, dtype=float)
    n = v.size
    if p.shape != v.shape or n < 4:
        raise ConditionError("harmonics: values and psi must be 1-D of the same length >= 4")
    if not np.allclose(np.diff(p), 2 * np.pi / n, rtol=0, atol=1e-9):
        raise ConditionError("harmonics: psi must sample one period uniformly (step 2 pi / N)")
    e = np.exp(-1j * p)
    c1 = 2.0 * np.mean(v * e)
    c2 = 2.0 * np.mean(v * e**2)
    return {"mean": float(np.mean(v)), "first": complex(c1), "amplitude": float(abs(c1)),
            "phase_rad": float(np.angle(c1)), "second": float(abs(c2))}


def taylor_roll_stiffness(restoring: dict, K_wph_c: float, K_wph_s: float, A_w: float, z, theta, psi) -> np.ndarray:
    """The 3rd-order model's roll stiffness ∂K/∂φ at φ = 0 [N m/rad] (eqs. (31)-(34) of Holden et al. 2007, the
    restoring of :meth:`prctl.model.third_order.ShipModel.restoring_expr`) at heave ``z`` [m, down], pitch ``theta``
    [rad] and encounter phase ``psi`` [rad] of a wave of amplitude ``A_w`` [m], with the hull-wave pair
    (``K_wph_c``, ``K_wph_s``) [N m/(m rad)] of Table 15 in the same phase reference as ``psi``::

        K_φ + K_zφ z + K_φθ θ + A_w (K_ζφ,c cos ψ + K_ζφ,s sin ψ) + ½ K_zzφ z² + ½ K_θθφ θ² + K_zφθ z θ
    """
    z, th, ps = (np.asarray(v, dtype=float) for v in (z, theta, psi))
    r = restoring
    return (r["K_ph"] + r["K_zph"] * z + r["K_phth"] * th + A_w * (K_wph_c * np.cos(ps) + K_wph_s * np.sin(ps))
            + 0.5 * r["K_zzph"] * z**2 + 0.5 * r["K_ththph"] * th**2 + r.get("K_zphth", 0.0) * z * th)


def exact_roll_stiffness_function(model) -> ca.Function:
    """``F(s, A, k, psi) -> (Q, k_roll)``: the hull model's generalized forces Q [N, N m, N m] at the pose s = [z, φ,
    θ] (from its calm equilibrium; ``model.data`` as :class:`prctl.model.hull_model.HullModelData`: sections, mass,
    G, equilibrium) in a head-sea regular wave (amplitude A [m], wave number k [1/m], phase ψ of the
    wave at G [rad]), and its roll stiffness −∂Q_φ/∂φ [N m/rad] there (CasADi's exact derivative), built once per
    model (``model.functions``)."""
    d = model.data

    def build():
        s = ca.MX.sym("s", 3)
        A, k, ps = ca.MX.sym("A"), ca.MX.sym("k"), ca.MX.sym("psi")
        Q = wetted_forces(d.sections, xG=d.xG, KG=d.KG, mass=d.mass, rho=d.rho, g=d.g, zG=d.zG_eq - s[0], phi=s[1],
                          theta=d.theta_eq + s[2], amplitude=[A], k=[k], phase=[ps])  # as HullModel's forces
        return ca.Function("exact_roll_stiffness", [s, A, k, ps], [Q, -ca.jacobian(Q, s)[1, 1]])

    return model.functions.get(("exact_roll_stiffness",), build)


def exact_roll_stiffness(model, z, theta, psi, A_w: float, k: float, phi=0.0) -> np.ndarray:
    """−∂Q_φ/∂φ [N m/rad] of a hull model (:class:`prctl.model.hull_model.HullModel`) at roll ``phi`` [rad] (default
    upright), heave ``z`` [m, down], pitch ``theta`` [rad] (both from its calm equilibrium) and wave phase at G ``psi``
    [rad] of a head-sea regular wave of amplitude ``A_w`` [m] and wave number ``k`` [1/m]: the exact derivative of
    the pressure on the instantaneous wetted hull (Smith effect), the restoring of its equation of motion."""
    F = exact_roll_stiffness_function(model)
    z, th, ps = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (z, theta, psi)))
    n = z.size
    S = np.vstack([z.ravel(), np.full(n, float(phi)), th.ravel()])
    Fm = F.map(n)
    _, kr = Fm(S, np.full(n, float(A_w)), np.full(n, float(k)), ps.ravel())
    return np.array(kr).ravel().reshape(z.shape)


def upright_orbit(model, cond, *, per_period: int = 32, periods: int = 30, f=None, tol: float = 1e-4) -> dict:
    """The periodic heave-pitch orbit of ``model`` (any family with ``f(x, u, p)``, ``parameters_many`` and
    ``initial_state``; the first seven states as :data:`UPRIGHT_STATES`) in the regular-wave condition ``cond``
    with roll held upright: RK4 from the calm state (φ = φ̇ = 0, z = 0, every memory state zero), ``per_period``
    steps per encounter period, for ``periods`` periods; the last period is the orbit.

    ``f``: the model's function to integrate (e.g. compiled), default ``model.f``. Returns a dict: ``psi`` (the
    encounter phase at the samples, uniform over one period, of the model's own phase reference), ``time`` [s],
    ``states`` (per_period, n_states), ``z``, ``theta`` [m, rad], ``h_s`` (the step), ``omega_e`` [rad/s] and
    ``periodicity`` (max |x(t + T) − x(t)| of z [m] and θ [rad] over the last two periods, relative to their
    amplitude: a :class:`ConditionError` above ``tol``), ``roll_max`` (the largest |φ| seen: zero by symmetry)."""
    f = model.f if f is None else f
    (p, _), = model.parameters_many([cond], extrapolate=True)
    we = float(cond.omega_e)
    if not we > 0:
        raise ConditionError(f"upright_orbit needs a positive encounter frequency, got {we}")
    h = 2 * np.pi / we / per_period
    x = np.zeros(int(f.size1_in(0)))
    u = np.zeros(1)

    def rhs(xx):
        return np.array(f(xx, u, p)).ravel()

    n = per_period * periods
    X = np.empty((n + 1, x.size))
    X[0] = x
    for i in range(n):
        k1 = rhs(x)
        k2 = rhs(x + 0.5 * h * k1)
        k3 = rhs(x + 0.5 * h * k2)
        k4 = rhs(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        X[i + 1] = x
    last, prev = X[n - per_period:n], X[n - 2 * per_period:n - per_period]
    amp = np.maximum(np.ptp(last[:, [0, 2]], axis=0) / 2, 1e-12)
    per = float(np.max(np.abs(last[:, [0, 2]] - prev[:, [0, 2]]) / amp))
    if per > tol:
        raise ConditionError(f"upright_orbit: not periodic after {periods} periods (relative change {per:.2e} > "
                             f"{tol:g}); give more periods")
    psi = last[:, 6]
    return {"psi": psi, "time": h * np.arange(n - per_period, n), "states": last, "z": last[:, 0].copy(),
            "theta": last[:, 2].copy(), "h_s": h, "omega_e": we, "periodicity": per,
            "roll_max": float(np.max(np.abs(X[:, 1])))}
