"""Plant-model mismatch: the 'true' ship of a closed loop differs from the controller's model (the paper's).

Profiles (seeded, reproducible; every draw is reported in the run's summary):

* ``none`` — the plant is the paper's model.
* ``tank-test`` — factors drawn uniformly, sized from the model's own error against the tank tests:

  ============================  ==============  ===================================================
  coefficient                   factor range    why
  ============================  ==============  ===================================================
  B44, B44q (roll damping)      [0.7, 1.3]      roll damping is the least certain identified term;
                                                the model's roll maxima miss the tank by up to 40 %
  K_ph (= ρ g ∇ GM_t)           [0.93, 1.07]    GM of a loaded container ship known to ±7 %
  K_wph_c, K_wph_s (K_ζφ)       [0.8, 1.2]      amplitude of the roll restoring variation in waves
  A44 (roll added inertia)      [0.9, 1.1]      strip-theory accuracy for roll
  ============================  ==============  ===================================================

The two K_ζφ components get one common factor (the amplitude of the parametric excitation changes, not
its phase); so do B44 and B44q.

* ``calibrated`` — the factors of one bootstrap replicate of the calibration to the tank tests (``prctl
  calibrate``; the replicates are ``bootstrap.csv`` of the ship ``container-2007-calibrated``), drawn with
  equal probability: the spread the data support instead of guessed ranges. The plant is the paper's
  tables times that replicate's factors (whatever calibration the controller's model carries).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field

import numpy as np

from prctl.errors import PrctlError
from prctl.model.factors import apply_factors, check_factors
from prctl.model.third_order import ShipModel

__all__ = ["Mismatch", "PROFILES", "draw_mismatch"]

PROFILES = ("none", "tank-test", "calibrated")
#: the ship whose bootstrap replicates the ``calibrated`` profile draws from
CALIBRATED_SHIP = "container-2007-calibrated"

_TANK_TEST = {  # name -> (coefficients scaled together, lower, upper, restoring?)
    "B44": (("B44", "B44q"), 0.7, 1.3, False),
    "K_ph": (("K_ph",), 0.93, 1.07, True),
    "K_zeta_phi": (("K_wph_c", "K_wph_s"), 0.8, 1.2, False),
    "A44": (("A44",), 0.9, 1.1, False),
}


@dataclass(frozen=True)
class Mismatch:
    """One draw: ``factors`` maps a group name (B44, K_ph, K_zeta_phi, A44) to its factor."""

    profile: str = "none"
    seed: int | None = None
    factors: dict = field(default_factory=dict)

    def plant_model(self, model: ShipModel) -> ShipModel:
        """The true ship: ``model`` with the drawn factors applied (``model`` itself for ``none``); for
        ``calibrated`` the paper's tables of ``model``'s source times the replicate's factors."""
        if not self.factors:
            return model
        if self.profile == "calibrated":
            if model.source.data is None:
                raise PrctlError(f"mismatch 'calibrated' is fitted to the paper ship's tank tests; ship "
                                 f"{model.ship!r} is not a tables ship")
            return apply_factors(ShipModel(source=model.source), self.factors)
        coef, rest = {}, {}
        for g, f in self.factors.items():
            names, _, _, restoring = _TANK_TEST[g]
            for n in names:
                (rest if restoring else coef)[n] = f
        return model.perturbed(coefficient_factors=coef, restoring_factors=rest)

    def summary(self) -> dict:
        return {"profile": self.profile, "seed": self.seed, "factors": {k: float(v) for k, v in self.factors.items()}}


def draw_mismatch(profile: str, seed: int | None = None) -> Mismatch:
    """Draw the plant's factors for ``profile`` from ``numpy.random.default_rng(seed)``."""
    if profile not in PROFILES:
        raise PrctlError(f"unknown mismatch profile {profile!r}; choose one of {', '.join(PROFILES)}")
    if profile == "none":
        return Mismatch("none", seed, {})
    if profile == "calibrated":
        reps = calibrated_replicates()
        rng = np.random.default_rng(seed)
        i = int(rng.integers(0, len(reps)))
        return Mismatch("calibrated", seed, dict(reps[i]))
    rng = np.random.default_rng(seed)
    return Mismatch(profile, seed, {g: float(rng.uniform(lo, hi)) for g, (_, lo, hi, _) in _TANK_TEST.items()})


def calibrated_replicates(ship: str = CALIBRATED_SHIP) -> list[dict]:
    """The bootstrap replicates of a calibrated ship (``[calibration] bootstrap``), factors by group."""
    from prctl.model.ships import load_ship

    s = load_ship(ship)
    path = s.bootstrap_file
    if path is None:
        raise PrctlError(f"ship {s.name!r} has no [calibration] bootstrap replicates")
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    reps = [check_factors({k: v for k, v in r.items() if k != "replicate"}, where=str(path)) for r in rows]
    if not reps:
        raise PrctlError(f"{path}: no bootstrap replicates")
    return reps
