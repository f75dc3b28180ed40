"""Regular-wave kinematics: encounter frequency (paper eq. (7)-(8); background.md)."""

from __future__ import annotations

import numpy as np

__all__ = ["G", "encounter_frequency", "HEAD_SEAS"]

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
