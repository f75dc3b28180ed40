"""Regular-wave kinematics: encounter frequency (paper eq. (7)-(8); background.md)."""

from __future__ import annotations

import numpy as np

__all__ = ["G", "encounter_frequency", "HEAD_SEAS", "HEAD_SEA_RANGE", "BREAKING_STEEPNESS", "TESTED_A_W_MAX",
           "wavelength", "steepness", "heading_offset"]

#: Acceleration of gravity [m/s^2] used throughout (the paper's kg-m-s system).
G = 9.81
#: Wave heading of head seas [rad] (χ = 180°).
HEAD_SEAS = np.pi


def encounter_frequency(omega, U, chi=HEAD_SEAS, g: float = G, lib=np):
    """Encounter frequency ω_e = |ω − ω² U cos χ / g| [rad/s].

    Parameters
    ----------
    omega : float or array or CasADi symbol
        Wave frequency [rad/s].
    U : float or array or CasADi symbol
        Ship speed [m/s].
    chi : float, default π
        Wave heading relative to the ship [rad]; π is head seas, where ω_e = ω + ω²U/g (Table 6).
    lib : module
        ``numpy`` or ``casadi`` (for symbolic arguments).
    """
    return lib.fabs(omega - omega**2 * U * lib.cos(chi) / g) if lib is not np else np.abs(
        omega - omega**2 * U * np.cos(chi) / g
    )


#: Largest heading offset from head seas [rad] for which the head-sea model is used (|cos Δχ| ≥ 0.87): the
#: hull-wave coefficients are head-sea quantities; oblique waves add direct roll excitation, sway and yaw.
HEAD_SEA_RANGE = np.radians(30.0)
#: Largest wave steepness H/λ of a regular wave before it breaks (Michell's limit ≈ 0.142 ≈ 1/7).
BREAKING_STEEPNESS = 0.142
#: Largest amplitude of the tank tests (Table 6) [m]: beyond it the model is used outside its identification.
TESTED_A_W_MAX = 3.5


def wavelength(omega, g: float = G):
    """Deep-water wavelength λ = 2π g / ω² [m]."""
    return 2 * np.pi * g / np.asarray(omega, float) ** 2


def steepness(A_w, omega, g: float = G):
    """Wave steepness H/λ = 2 A_w / λ of a regular deep-water wave."""
    return 2 * np.asarray(A_w, float) / wavelength(omega, g)


def heading_offset(chi) -> float:
    """|χ − π| wrapped to [0, π] [rad]: 0 in head seas."""
    return float(abs((np.asarray(chi, float) - np.pi + np.pi) % (2 * np.pi) - np.pi))
