"""Correction factors on a ship's coefficients: the calibrated ship and the plant of a mismatch study.

A factor multiplies one physical group of coefficients of eq. (2):

=========================  =========================  =============================================================
group                      coefficients               meaning
=========================  =========================  =============================================================
``B44``                    B44                        linear roll damping (eq. (6), Table 11)
``B44q``                   B44q                       quadratic roll damping (eq. (6), Table 11)
``K_zeta_phi``             K_wph_c, K_wph_s           amplitude of the roll-restoring variation in waves (eq. (27))
``K_ph``                   K_ph (restoring)           calm-water roll stiffness ρ g ∇ GM_t (eq. (31))
``K_phphph``               K_phphph (restoring)       cubic roll restoring, the GZ curve's bend (eq. (34))
``A44``                    A44                        roll added inertia (eq. (4), Table 10)
``K_coupling``             K_zph, K_phth (restoring)  change of roll stiffness with heave and pitch (eq. (32))
``K_zeta_phi_wavelength``  K_wph_c, K_wph_s           how the K_ζφ correction changes with the wavelength (below)
=========================  =========================  =============================================================

The two K_ζφ components share one factor (the amplitude of the parametric excitation changes, not its
phase). Every factor is positive; 1 everywhere is the unchanged ship.

``K_zeta_phi_wavelength`` = s makes the K_ζφ correction a power of the wavelength λ = 2πg/ω²: K_ζφ(ω) is
multiplied by s^(ln(λ/λ_ref) / ln 1.1), i.e. by s for every 10 % longer wave, with λ_ref the wavelength of the
ship's reference condition (the coefficient source's centre; 0.464 rad/s, λ = 286 m ≈ L_pp for the paper's
ship). The GM variation in waves is governed by λ/L (Froude-Krylov with the Smith effect: the paper's Table
14), and what Froude-Krylov neglects (diffraction, the ship's own wave) changes with it too; the power law is
the simplest correction that can vary with λ/L. ω is clamped to the coefficient source's range: the
correction never extrapolates beyond the wavelengths of the data.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from prctl.errors import ConditionError

if TYPE_CHECKING:
    from prctl.model.third_order import ShipModel

__all__ = ["FACTOR_GROUPS", "DEFAULT_CALIBRATION_FACTORS", "WAVELENGTH_GROUPS", "apply_factors", "check_factors",
           "wavelength_scale"]

#: group -> (coefficient names, True if they are body-motion restoring terms of Table 12)
FACTOR_GROUPS: dict[str, tuple[tuple[str, ...], bool]] = {
    "B44": (("B44",), False),
    "B44q": (("B44q",), False),
    "K_zeta_phi": (("K_wph_c", "K_wph_s"), False),
    "K_ph": (("K_ph",), True),
    "K_phphph": (("K_phphph",), True),
    "A44": (("A44",), False),
    "K_coupling": (("K_zph", "K_phth"), True),
    "K_zeta_phi_wavelength": ((), False),  # not a constant factor: see WAVELENGTH_GROUPS
}

#: wavelength-dependent groups: name -> (the constant group it modulates, its coefficients)
WAVELENGTH_GROUPS: dict[str, tuple[str, tuple[str, ...]]] = {
    "K_zeta_phi_wavelength": ("K_zeta_phi", ("K_wph_c", "K_wph_s")),
}

#: the wavelength step over which a wavelength factor applies once (10 % longer wave)
WAVELENGTH_STEP = 1.1

#: the groups ``prctl calibrate`` fits by default: one each on damping, excitation and stiffness, and the change of
#: the excitation's correction with the wavelength (the set whose cross-validation meets issue 20's must; README)
DEFAULT_CALIBRATION_FACTORS = ("B44", "K_zeta_phi", "K_ph", "K_zeta_phi_wavelength")


def check_factors(factors: Mapping[str, float], *, where: str = "factors") -> dict[str, float]:
    """``factors`` as a dict of positive finite floats with known group names, or a :class:`ConditionError`."""
    out = {}
    for k, v in dict(factors).items():
        if k not in FACTOR_GROUPS:
            raise ConditionError(f"{where}: unknown factor {k!r}; known: {', '.join(FACTOR_GROUPS)}")
        try:
            f = float(v)
        except (TypeError, ValueError):
            raise ConditionError(f"{where}: factor {k} must be a number, got {v!r}") from None
        if not (np.isfinite(f) and f > 0):
            raise ConditionError(f"{where}: factor {k} must be positive and finite, got {v!r}")
        out[k] = f
    return out


def wavelength_scale(model: ShipModel, s: float, omega) -> np.ndarray:
    """The multiplier s^(ln(λ/λ_ref) / ln 1.1) of a wavelength group at wave frequencies ``omega`` [rad/s]
    (λ = 2πg/ω², ω clamped to the coefficient source's range, λ_ref at its centre); 1 for s = 1."""
    r = model.coefficients.range
    om = np.clip(np.asarray(omega, dtype=float), r.omega_min, r.omega_max)
    om_ref = float(model.coefficients.centre[0])
    # λ/λ_ref = (ω_ref/ω)²
    return np.exp(np.log(np.asarray(s, dtype=float)) * 2.0 * np.log(om_ref / om) / np.log(WAVELENGTH_STEP))


def apply_factors(model: ShipModel, factors: Mapping[str, float]) -> ShipModel:
    """``model`` with each group of :data:`FACTOR_GROUPS` multiplied by its factor (``model`` itself if none).

    A wavelength group (:data:`WAVELENGTH_GROUPS`) rewrites its coefficients' splines in ω: the values at the
    spline's knots times :func:`wavelength_scale` (exact at the knots, which for the paper's ship are the
    tank tests' wave frequencies)."""
    factors = check_factors(factors)
    if not factors:
        return model
    coef, rest = {}, {}
    for g, f in factors.items():
        names, restoring = FACTOR_GROUPS[g]
        for n in names:
            (rest if restoring else coef)[n] = f
    coefficients = None  # the source with rewritten splines, if a wavelength group is given
    for g, f in factors.items():
        if g not in WAVELENGTH_GROUPS or f == 1.0:
            continue
        src = model.coefficients if coefficients is None else coefficients
        values, grid = {}, None
        for n in WAVELENGTH_GROUPS[g][1]:
            spline = src.omega_spline(n)
            if spline is None or (grid is not None and not np.array_equal(grid, spline.x)):
                raise ConditionError(f"factor {g}: the ship's {n} is not a spline in the wave frequency")
            grid = spline.x
            values[n] = spline.y * wavelength_scale(model, f, grid)
        coefficients = src.with_omega_coefficients(grid, values, source=f"{src.source}, {g} = {f:g}")
    return model.perturbed(coefficient_factors=coef, restoring_factors=rest, coefficients=coefficients)
