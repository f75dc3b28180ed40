"""The paper's restoring and hull-wave coefficients (Tables 2-5, 12-15) computed for a hull.

Method (Section 3 of Holden et al. 2007, eqs. (22)-(30)):

* **Body-motion coefficients** (Tables 2-3, 12): the generalized restoring vector G(s) = −Q(s) of the exact
  pressure integral (:class:`~prctl.hull.hydrostatics.Hydrostatics`, eq. (23) with the weight) about the calm-water
  equilibrium, s = (z, φ, θ) with z heave downwards. Its partial derivatives up to 3rd order are taken from a
  least-squares fit of all monomials of total degree ≤ 4 on a 5 × 5 × 5 stencil of poses (steps h_z, h_φ, h_θ;
  default 0.05 T, 2.5°, 0.5°, so that the stencil spans ±0.1 T, ±5°, ±1°, the motions the 3rd-order model is
  meant for), with the constant and linear terms fixed at the exact first derivatives at the equilibrium (central
  differences over 0.001 T, 0.1°, 0.01°), so that GM, A_wp, x_f and the linear hull-wave terms are those of the
  equilibrium; the fit is repeated with the steps doubled and the difference is each coefficient's stated
  truncation error (``error`` in the result). For a real hull (flare, overhangs, a knuckle where offsets were
  extended) the restoring is not a cubic over that range and the 3rd-order terms depend on the range: the
  error says by how much. The model's coefficient of eqs. (31)-(34) is the derivative itself (e.g. Z_zz =
  ∂²G_z/∂z², K_zzφ = ∂³G_φ/∂z²∂φ).
* **Hull-wave coefficients** (Tables 4-5, 13-15): the Froude-Krylov force of eq. (25), linear in the wave
  amplitude, integrated over the hull wetted in calm water at the pose s (:meth:`Hydrostatics.linear_fk`, with the
  pressure's decay e^{kz}: the Smith effect), as a complex amplitude C(s; ω) per metre of wave amplitude
  (ζ = Re[A e^{i(kX + ψ)}], X from G, ψ = ω_e t). The model's hull-wave term A (a cos ψ + b sin ψ) multiplying
  z, θ, φ² (heave, pitch) or φ (roll) takes a − i b = the Taylor coefficient of −C(s) of that monomial (fitted
  like the body terms, real and imaginary parts). Note: eq. (35) multiplies φ² by Z_ζφφ(t) = −∂²F/∂φ² (Table 5),
  without the ½ of a Taylor series; prctl's coefficient is the Taylor coefficient ½∂²/∂φ², what the physics of
  the expansion gives.
* **Excitation** (Table 16): the same Froude-Krylov force at s = 0 (F e^{iα} = C(0)) — *without diffraction*,
  which needs a BEM solution (the issue "Hydrodynamics of a hull"); a ship.toml may give Table 16 instead.
* Coefficients of the paper's theory that the paper's model does not carry (K_ζzφ, K_ζφθ of eqs. (28)-(29),
  Z/M_ζzz, ζzθ, ζθθ) are computed and reported (``extra``) but not used by the model.

Wave frequencies: any; k = ω²/g (deep water), the coefficients are functions of ω only (the hull's pressure field
of an incident wave does not depend on the speed). The phase reference is G's longitudinal position.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from .hydrostatics import Hydrostatics, Pose

__all__ = ["RESTORING_TERMS", "WAVE_TERMS", "EXTRA_WAVE_TERMS", "HullCoefficients", "compute_coefficients",
           "taylor_fit"]

#: model restoring coefficient -> (output index 0 Z / 1 K / 2 M, exponents of (z, φ, θ)); eqs. (31)-(34)
RESTORING_TERMS: dict[str, tuple[int, tuple[int, int, int]]] = {
    "Z_z": (0, (1, 0, 0)), "Z_th": (0, (0, 0, 1)),
    "Z_zz": (0, (2, 0, 0)), "Z_zth": (0, (1, 0, 1)), "Z_phph": (0, (0, 2, 0)), "Z_thth": (0, (0, 0, 2)),
    "Z_zzz": (0, (3, 0, 0)), "Z_zzth": (0, (2, 0, 1)), "Z_ththz": (0, (1, 0, 2)), "Z_phphz": (0, (1, 2, 0)),
    "Z_phphth": (0, (0, 2, 1)), "Z_ththth": (0, (0, 0, 3)),
    "K_ph": (1, (0, 1, 0)), "K_zph": (1, (1, 1, 0)), "K_phth": (1, (0, 1, 1)), "K_phphph": (1, (0, 3, 0)),
    "K_zzph": (1, (2, 1, 0)), "K_ththph": (1, (0, 1, 2)), "K_zphth": (1, (1, 1, 1)),
    "M_z": (2, (1, 0, 0)), "M_th": (2, (0, 0, 1)),
    "M_zz": (2, (2, 0, 0)), "M_zth": (2, (1, 0, 1)), "M_phph": (2, (0, 2, 0)), "M_thth": (2, (0, 0, 2)),
    "M_zzz": (2, (3, 0, 0)), "M_zzth": (2, (2, 0, 1)), "M_ththz": (2, (1, 0, 2)), "M_phphz": (2, (1, 2, 0)),
    "M_phphth": (2, (0, 2, 1)), "M_ththth": (2, (0, 0, 3)),
}  # fmt: skip

#: model hull-wave coefficient pair (c, s) -> (output, exponents); Tables 13-15 (the Taylor coefficient)
WAVE_TERMS: dict[str, tuple[int, tuple[int, int, int]]] = {
    "Z_wz": (0, (1, 0, 0)), "Z_wth": (0, (0, 0, 1)), "Z_wphph": (0, (0, 2, 0)),
    "K_wph": (1, (0, 1, 0)),
    "M_wz": (2, (1, 0, 0)), "M_wth": (2, (0, 0, 1)), "M_wphph": (2, (0, 2, 0)),
}  # fmt: skip

#: terms of eqs. (28)-(29), (35) the paper's model does not carry (reported only)
EXTRA_WAVE_TERMS: dict[str, tuple[int, tuple[int, int, int]]] = {
    "K_wzph": (1, (1, 1, 0)), "K_wphth": (1, (0, 1, 1)),
    "Z_wzz": (0, (2, 0, 0)), "Z_wzth": (0, (1, 0, 1)), "Z_wthth": (0, (0, 0, 2)),
    "M_wzz": (2, (2, 0, 0)), "M_wzth": (2, (1, 0, 1)), "M_wthth": (2, (0, 0, 2)),
}  # fmt: skip

_MONOMIALS = [e for e in itertools.product(range(5), repeat=3) if sum(e) <= 4]


def _stencil(h: tuple[float, float, float]) -> np.ndarray:
    g = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])
    return np.array([(a * h[0], b * h[1], c * h[2]) for a in g for b in g for c in g])


def taylor_fit(S: np.ndarray, Y: np.ndarray, h, *, linear=None) -> dict[tuple[int, int, int], np.ndarray]:
    """Least-squares fit of the monomials of total degree ≤ 4 in s/h to the values ``Y`` (n, ...) at the poses
    ``S`` (n, 3); returns the partial derivatives ∂^{a+b+c}/∂z^a∂φ^b∂θ^c at 0 per exponent tuple. With
    ``linear`` = (value at 0, [∂/∂z, ∂/∂φ, ∂/∂θ]) the constant and linear terms are those given (the exact
    derivatives at the equilibrium) and only the nonlinear terms are fitted."""
    U = S / np.asarray(h)
    mons = _MONOMIALS if linear is None else [e for e in _MONOMIALS if sum(e) >= 2]
    A = np.stack([np.prod(U ** np.array(e), axis=1) for e in mons], axis=1)
    shape = Y.shape[1:]
    Yf = Y.reshape(len(Y), -1)
    if linear is not None:
        y0, d = linear
        Yf = Yf - np.asarray(y0).reshape(1, -1) - sum(S[:, [i]] * np.asarray(d[i]).reshape(1, -1) for i in range(3))
    coef, *_ = np.linalg.lstsq(A, Yf, rcond=None)
    out = {}
    if linear is not None:
        out[(0, 0, 0)] = np.asarray(linear[0]).reshape(shape)
        for i, e in enumerate(((1, 0, 0), (0, 1, 0), (0, 0, 1))):
            out[e] = np.asarray(linear[1][i]).reshape(shape)
    for i, e in enumerate(mons):
        fac = math.factorial(e[0]) * math.factorial(e[1]) * math.factorial(e[2])
        out[e] = (coef[i] * fac / (h[0] ** e[0] * h[1] ** e[1] * h[2] ** e[2])).reshape(shape)
    return out


@dataclass(kw_only=True, frozen=True)
class HullCoefficients:
    """Restoring (Table 12) and hull-wave/excitation (Tables 13-16) coefficients of a hull.

    Attributes
    ----------
    restoring : dict
        Model coefficient -> value (SI, :data:`RESTORING_TERMS`).
    restoring_error : dict
        Model coefficient -> |difference| between the fits with steps h and 2h (the truncation error estimate).
    omega : ndarray
        Wave frequencies [rad/s].
    wave : dict
        ``"Z_wz_c"``, ``"Z_wz_s"``, ..., ``"F3_re"``, ``"F3_im"``, ``"F5_re"``, ``"F5_im"`` -> arrays over ω.
    wave_error : dict
        Same keys: truncation error estimate (fits with h and 2h).
    extra : dict
        :data:`EXTRA_WAVE_TERMS` pairs over ω (not used by the model).
    steps : tuple
        (h_z [m], h_φ [rad], h_θ [rad]).
    smith : bool
        Whether the pressure decays as e^{kz} (True: the Froude-Krylov pressure; False: hydrostatic in the wave).
    """

    restoring: dict
    restoring_error: dict
    omega: np.ndarray
    wave: dict
    wave_error: dict
    extra: dict
    steps: tuple
    smith: bool = True
    notes: tuple = field(default=())


def _pair(C: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(a, b) of A (a cos ψ + b sin ψ) = Re[C A e^{iψ}]."""
    return C.real, -C.imag


def compute_coefficients(H: Hydrostatics, eq_zG: float, eq_theta: float, omega, *, g: float = 9.81,
                         steps: tuple[float, float, float] | None = None, smith: bool = True,
                         progress=None) -> HullCoefficients:
    """All restoring and hull-wave coefficients of the hull ``H`` about the equilibrium (Z_G, θ); with
    ``omega=None`` the restoring coefficients only (calm water, fast). ``progress(k, n)`` after each of the n
    poses of the hull evaluated."""
    omega = np.atleast_1d(np.asarray([] if omega is None else omega, dtype=float))
    T = max(H.KG - H.z_keel - eq_zG, 1e-3)
    if steps is None:  # the stencil spans the motions the 3rd-order model is meant for (±2 steps)
        steps = (0.05 * T, np.radians(2.5), np.radians(0.5))
    k = omega**2 / g

    n_poses = 7 + 2 * len(_stencil(steps))
    done = [0]

    def evaluate_at(S):
        G = np.empty((len(S), 3))
        C = np.empty((len(S), len(k), 3), dtype=complex)
        for i, (z, ph, th) in enumerate(S):
            pose = Pose(eq_zG - z, ph, eq_theta + th)
            G[i] = -H.generalized_forces(pose)
            if len(k):
                C[i] = -H.linear_fk(pose, k, smith=smith)
            done[0] += 1
            if progress is not None:
                progress(done[0], n_poses)
        return G, C

    # exact first derivatives at the equilibrium (central differences with small steps), so that the linear
    # coefficients (GM, A_wp, x_f, ..., the linear hull-wave terms) are those of the equilibrium itself
    d_small = (1e-3 * T, np.radians(0.1), np.radians(0.01))
    Sd = np.array([[sg * d_small[i] if j == i else 0.0 for j in range(3)] for i in range(3) for sg in (1, -1)]
                  + [[0.0, 0.0, 0.0]])
    Gd, Cd = evaluate_at(Sd)
    lin_G = (Gd[-1], [(Gd[2 * i] - Gd[2 * i + 1]) / (2 * d_small[i]) for i in range(3)])
    lin_C = (Cd[-1], [(Cd[2 * i] - Cd[2 * i + 1]) / (2 * d_small[i]) for i in range(3)])
    fits = []
    for h in (steps, tuple(2 * v for v in steps)):
        S = _stencil(h)
        G, C = evaluate_at(S)
        fits.append((taylor_fit(S, G, h, linear=lin_G), taylor_fit(S, C, h, linear=lin_C), Cd[-1]))
    (dG, dC, C0), (dG2, dC2, _) = fits
    restoring = {n: float(dG[e][i]) for n, (i, e) in RESTORING_TERMS.items()}
    restoring_error = {n: float(abs(dG[e][i] - dG2[e][i])) for n, (i, e) in RESTORING_TERMS.items()}

    def taylor(d, e):
        return d[e] / (math.factorial(e[0]) * math.factorial(e[1]) * math.factorial(e[2]))

    wave, wave_err, extra = {}, {}, {}
    for terms, target in ((WAVE_TERMS, wave), (EXTRA_WAVE_TERMS, extra)):
        for n, (i, e) in terms.items():
            a, b = _pair(taylor(dC, e)[:, i])
            a2, b2 = _pair(taylor(dC2, e)[:, i])
            target[n + "_c"], target[n + "_s"] = a, b
            if terms is WAVE_TERMS:
                wave_err[n + "_c"], wave_err[n + "_s"] = np.abs(a - a2), np.abs(b - b2)
    # excitation: c_ext = +Q_FK at s = 0 (the force on the ship), per unit amplitude
    Q0 = -C0
    for n, i in (("F3", 0), ("F5", 2)):
        wave[n + "_re"], wave[n + "_im"] = Q0[:, i].real.copy(), Q0[:, i].imag.copy()
        wave_err[n + "_re"] = wave_err[n + "_im"] = np.zeros_like(omega)
    return HullCoefficients(restoring=restoring, restoring_error=restoring_error, omega=omega, wave=wave,
                            wave_error=wave_err, extra=extra, steps=tuple(steps), smith=smith)
