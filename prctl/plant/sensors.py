"""Sensors of a closed loop: what the controller sees of the ship (never the plant's state itself).

Measured, every ``dt`` seconds (default 1 s, 1 Hz; the plant runs at its own finer step):

=============  ==============================  =========================================================
quantity       noise (``imu``), 1 σ            instrument
=============  ==============================  =========================================================
heave z        0.05 m                          IMU accelerations integrated twice and high-pass
                                               filtered (corner ≈ 0.02 Hz, far below the 0.07-0.1 Hz
                                               encounter band); the filter's residual modelled as white
roll φ, pitch  0.05°                           IMU-grade attitude (motion reference unit)
roll rate,     0.01 °/s                        rate gyros
pitch rate
tank angle τ   0.2°                            level gauges in the two reservoirs (U-tank only)
speed U        0.05 m/s                        speed log (speed actuators)
heading χ      0.1°                            gyro compass (heading actuators)
yaw rate r     0.01 °/s                        rate gyro (heading actuators)
=============  ==============================  =========================================================

Noise is Gaussian, white, from ``numpy.random.default_rng(seed)``; ``noise="none"`` gives exact samples
of the same channels (still no wave phase, frequency or amplitude, and no heave/pitch/roll velocity that is
not listed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from prctl.errors import PrctlError

__all__ = ["Measurement", "SensorSuite", "NOISE_MODELS", "imu_sigma"]

NOISE_MODELS = ("imu", "none")

#: channel -> (state label, 1 σ in SI)
_CHANNELS = {
    "z": ("z", 0.05),
    "phi": ("phi", np.radians(0.05)),
    "theta": ("theta", np.radians(0.05)),
    "phi_dot": ("phi_dot", np.radians(0.01)),
    "theta_dot": ("theta_dot", np.radians(0.01)),
    "tau": ("tau", np.radians(0.2)),
    "U": ("U", 0.05),
    "chi": ("chi", np.radians(0.1)),
    "r": ("r", np.radians(0.01)),
}


def imu_sigma(channel: str) -> float:
    """1 σ of the ``imu`` noise model on a channel, SI units (e.g. ``imu_sigma("phi")`` [rad])."""
    if channel not in _CHANNELS:
        raise PrctlError(f"no sensor channel {channel!r}; channels are {', '.join(_CHANNELS)}")
    return float(_CHANNELS[channel][1])


@dataclass(frozen=True)
class Measurement:
    """One sample of the sensors: time [s], values ``y`` (SI) of the channels ``labels``."""

    t: float
    y: np.ndarray
    labels: tuple[str, ...]

    def get(self, name: str) -> float:
        return float(self.y[self.labels.index(name)])


class SensorSuite:
    """The sensors fitted for an actuator kind: which plant states are seen, and with what noise."""

    def __init__(self, state_labels: tuple[str, ...], *, noise: str = "imu", seed: int | None = None):
        if noise not in NOISE_MODELS:
            raise PrctlError(f"unknown noise model {noise!r}; choose one of {', '.join(NOISE_MODELS)}")
        self.noise = noise
        self.labels = tuple(c for c, (s, _) in _CHANNELS.items() if s in state_labels)
        self._idx = np.array([state_labels.index(_CHANNELS[c][0]) for c in self.labels])
        self.sigma = np.array([_CHANNELS[c][1] for c in self.labels]) if noise == "imu" else np.zeros(len(self.labels))
        self.R = np.diag(np.maximum(self.sigma, 1e-9) ** 2)  # for the estimator (tiny floor for exact sensors)
        self._rng = np.random.default_rng(seed)

    def selection(self, state_labels: tuple[str, ...]) -> np.ndarray:
        """H (m × n): y = H x for a model whose states are ``state_labels``."""
        H = np.zeros((len(self.labels), len(state_labels)))
        for i, c in enumerate(self.labels):
            H[i, state_labels.index(_CHANNELS[c][0])] = 1.0
        return H

    def measure(self, t: float, x: np.ndarray) -> Measurement:
        """Sample the plant state ``x`` (called by the closed loop; the controller gets the Measurement)."""
        y = np.asarray(x, float)[self._idx] + self.sigma * self._rng.standard_normal(len(self.labels))
        return Measurement(float(t), y, self.labels)

    def summary(self) -> dict:
        return {"noise": self.noise, "channels": list(self.labels),
                "sigma_SI": {c: float(s) for c, s in zip(self.labels, self.sigma, strict=True)}}
