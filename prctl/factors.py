"""Correction factors on a ship's coefficients: the calibrated ship and the plant of a mismatch study.

A factor multiplies one physical group of coefficients of eq. (2):

==============  =========================  ===========================================================
group           coefficients               meaning
==============  =========================  ===========================================================
``B44``         B44                        linear roll damping (eq. (6), Table 11)
``B44q``        B44q                       quadratic roll damping (eq. (6), Table 11)
``K_zeta_phi``  K_wph_c, K_wph_s           amplitude of the roll-restoring variation in waves (eq. (27))
``K_ph``        K_ph (restoring)           calm-water roll stiffness ρ g ∇ GM_t (eq. (31))
``K_phphph``    K_phphph (restoring)       cubic roll restoring, the GZ curve's bend (eq. (34))
``A44``         A44                        roll added inertia (eq. (4), Table 10)
``K_coupling``  K_zph, K_phth (restoring)  change of roll stiffness with heave and pitch (eq. (32))
==============  =========================  ===========================================================

The two K_ζφ components share one factor (the amplitude of the parametric excitation changes, not its
phase). Every factor is positive; 1 everywhere is the unchanged ship.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from .errors import ConditionError

if TYPE_CHECKING:
    from .model import ShipModel

__all__ = ["FACTOR_GROUPS", "DEFAULT_CALIBRATION_FACTORS", "apply_factors", "check_factors"]

#: group -> (coefficient names, True if they are body-motion restoring terms of Table 12)
FACTOR_GROUPS: dict[str, tuple[tuple[str, ...], bool]] = {
    "B44": (("B44",), False),
    "B44q": (("B44q",), False),
    "K_zeta_phi": (("K_wph_c", "K_wph_s"), False),
    "K_ph": (("K_ph",), True),
    "K_phphph": (("K_phphph",), True),
    "A44": (("A44",), False),
    "K_coupling": (("K_zph", "K_phth"), True),
}

#: the groups ``prctl calibrate`` fits by default: one each on damping, excitation and stiffness
DEFAULT_CALIBRATION_FACTORS = ("B44", "K_zeta_phi", "K_ph")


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


def apply_factors(model: ShipModel, factors: Mapping[str, float]) -> ShipModel:
    """``model`` with each group of :data:`FACTOR_GROUPS` multiplied by its factor (``model`` itself if none)."""
    factors = check_factors(factors)
    if not factors:
        return model
    coef, rest = {}, {}
    for g, f in factors.items():
        names, restoring = FACTOR_GROUPS[g]
        for n in names:
            (rest if restoring else coef)[n] = f
    return model.perturbed(coefficient_factors=coef, restoring_factors=rest)
