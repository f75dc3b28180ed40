"""Extended Kalman filter for the ship states and the wave (phase, frequency, amplitude) from the sensors.

State of the filter: x̂ = [ship + actuator states of the controller's model (ψ, the encounter phase,
included), ω (wave frequency) [rad/s], A_w (wave amplitude) [m]]. ω and A_w are random walks (slowly
varying sea); ψ' = ω_e(ω, U, χ). Prediction: one RK4 step of the controller's own model (the paper's ship,
not the plant's) per sensor sample, with the exact Jacobian of that discrete map from CasADi (one SX
Function gives the step and its Jacobian, evaluated by CasADi's virtual machine: see :class:`WaveEKF`).
Update: the linear measurement y = H x̂ + v of :class:`~prctl.plant.sensors.SensorSuite` in Joseph form
(keeps P symmetric positive definite).

The filter starts from the first measurement for the measured channels and from a *prior* for the sea
(e.g. a forecast): ω from a guessed ω_e, A_w guessed, ψ unknown (variance (π/2)²).

Why hand-written rather than filterpy: filterpy's ExtendedKalmanFilter propagates the mean with a linear
F x (its ``predict_x`` must be overridden for a nonlinear model anyway) and the package has had no release
since 2018; the filter here is ~60 lines around CasADi's exact discrete Jacobian.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from prctl.model.coefficients import COEFFICIENT_NAMES
from prctl.plant.actuated_ship import ControlledShip
from prctl.plant.sensors import Measurement, SensorSuite
from prctl.seas.waves import G
from prctl.simulation.integrators import rk4_step

__all__ = ["WaveEKF", "EKFTuning", "omega_from_encounter"]


def omega_from_encounter(omega_e: float, U: float, chi: float = np.pi) -> float:
    """Wave frequency ω from the encounter frequency ω_e = ω − ω² U cos χ / g (head seas: the root > 0)."""
    a = -U * np.cos(chi) / G
    if abs(a) < 1e-12:
        return float(omega_e)
    return float((-1 + np.sqrt(1 + 4 * a * omega_e)) / (2 * a))


@dataclass(kw_only=True, frozen=True)
class EKFTuning:
    """Process-noise standard deviations per second of the random walks and of the model error.

    ``q_phi_dot`` covers the roll-moment error of the controller's model (damping, GM, hull-wave
    amplitude: the ``tank-test`` mismatch), ``q_omega``/``q_A`` the drift of the sea.
    """

    q_z_dot: float = 0.02  # [m/s]
    q_phi_dot: float = np.radians(0.1)  # [rad/s]
    q_theta_dot: float = np.radians(0.02)
    q_psi: float = 0.01  # [rad]
    q_omega: float = 5e-4  # [rad/s]
    q_A: float = 0.01  # [m]
    q_actuator: float = 1e-3  # tank angle rate, speed, yaw rate (SI)
    p0_psi: float = np.pi / 2
    p0_omega_frac: float = 0.10
    p0_A_frac: float = 0.5


class WaveEKF:
    """EKF on the controller's model; :meth:`update` with each :class:`Measurement`.

    Parameters
    ----------
    model : ControlledShip
        The controller's model (never the plant).
    sensors : SensorSuite
        The sensors (their channels and noise covariance R).
    dt : float
        Sensor sample time [s] (the prediction step).

    Notes
    -----
    The prediction (an RK4 step and its exact Jacobian) is never compiled to C: its generated C is large (0.23-0.28
    MB for the paper's ship, 2.56 MB for the S175's coefficient tables, in one function body) and gcc takes 5-7 s
    for the paper's ship and 95-273 s for the S175 (idle or loaded 2-core machine) to save 0.11-0.16 ms (paper)
    and 0.45 ms (S175) per call — under 1 s over a 2000 s loop at 1 Hz, against NMPC solves of 10-200 ms a step.
    Measured by ``benchmarks/bench_ekf.py``.
    """

    def __init__(self, model: ControlledShip, sensors: SensorSuite, *, dt: float = 1.0,
                 tuning: EKFTuning | None = None):
        self.cm = model
        self.sensors = sensors
        self.dt = float(dt)
        self.tuning = tu = tuning or EKFTuning()
        nx = model.nx
        self.n = nx + 2
        self.i_om, self.i_A = nx, nx + 1
        xa = ca.SX.sym("xa", self.n)
        u = ca.SX.sym("u", model.nu)
        q = ca.SX.sym("q", 2)  # the ship's own speed and heading where they are not states
        f = ca.Function("fa", [xa, u, q], [ca.vertcat(model.f(xa[:nx], u, self._p_sym(xa, q)), 0, 0)])
        step = rk4_step(f, self.dt, "ekf_rk4")
        xn = step(xa, u, q)
        self._pred = ca.Function("ekf_predict", [xa, u, q], [xn, ca.jacobian(xn, xa)])
        H = sensors.selection(model.state_labels)
        self.H = np.hstack([H, np.zeros((H.shape[0], 2))])
        qd = np.zeros(self.n)
        lab = model.state_labels
        for name, v in (("z_dot", tu.q_z_dot), ("phi_dot", tu.q_phi_dot), ("theta_dot", tu.q_theta_dot),
                        ("psi", tu.q_psi), *((n, tu.q_actuator) for n in model.actuator.noisy_states)):
            qd[lab.index(name)] = v
        qd[self.i_om], qd[self.i_A] = tu.q_omega, tu.q_A
        self.Q = np.diag((qd**2) * self.dt)
        self.x = self.P = None

    def _p_sym(self, xa, q):
        """The controller model's parameter vector as a function of the filter's ω, A_w (symbolic)."""
        cm, nc = self.cm, len(COEFFICIENT_NAMES)
        om, A = xa[self.i_om], xa[self.i_A]
        co = cm.model.coefficients
        if cm.fixed_coefficients:
            U, chi = q[0], q[1]
            c = co.casadi(om, U, clamp=True)
            we = ca.fabs(om - om**2 * U * ca.cos(chi) / G)
            return ca.vertcat(c, A, we)
        c_om = co.casadi_omega_part(om, clamp=True)
        assert c_om.numel() == nc
        return ca.vertcat(c_om, om, A, q[0], q[1])

    # ------------------------------------------------------------------ filter
    def start(self, y0: Measurement, *, omega_e_prior: float, A_w_prior: float, U: float, chi: float = np.pi,
              x_known: dict | None = None):
        """Initialise from the first measurement and the sea prior (ω_e [rad/s], A_w [m])."""
        tu = self.tuning
        self.q = np.array([U, chi], float)
        x = np.zeros(self.n)
        lab = self.cm.state_labels
        for k, v in (x_known or {}).items():
            x[lab.index(k)] = v
        H = self.H
        x = x + H.T @ (y0.y - H @ x)  # measured channels from the sample
        om = omega_from_encounter(omega_e_prior, U, chi)
        x[self.i_om], x[self.i_A] = om, A_w_prior
        p0 = np.full(self.n, 1e-3)
        meas = H.sum(axis=0) > 0
        p0[meas] = np.sqrt(np.diag(H.T @ self.sensors.R @ H))[meas] * 3
        p0[lab.index("z_dot")] = 0.3
        p0[lab.index("psi")] = tu.p0_psi
        for name, v in (("tau_dot", 0.01), ("r", 1e-3)):
            if name in lab and not meas[lab.index(name)]:
                p0[lab.index(name)] = v
        p0[self.i_om] = tu.p0_omega_frac * om
        p0[self.i_A] = tu.p0_A_frac * max(A_w_prior, 0.5)
        self.x, self.P = x, np.diag(p0**2)
        return self

    def predict(self, u: np.ndarray):
        xn, F = self._pred(self.x, u, self.q)
        F = np.array(F)
        self.x = np.array(xn).ravel()
        self.P = F @ self.P @ F.T + self.Q
        self.x[self.i_A] = max(self.x[self.i_A], 0.0)

    def correct(self, meas: Measurement):
        H, R = self.H, self.sensors.R
        S = H @ self.P @ H.T + R
        K = np.linalg.solve(S, H @ self.P).T
        self.x = self.x + K @ (meas.y - H @ self.x)
        IKH = np.eye(self.n) - K @ H
        self.P = IKH @ self.P @ IKH.T + K @ R @ K.T
        self.x[self.i_A] = max(self.x[self.i_A], 0.0)

    def update(self, meas: Measurement, u_prev: np.ndarray):
        """Predict over the last sensor interval with the input that was applied, then correct."""
        self.predict(u_prev)
        self.correct(meas)
        return self

    # ------------------------------------------------------------------ read-outs
    @property
    def state(self) -> np.ndarray:
        """Estimated controller-model state (nx)."""
        return self.x[: self.cm.nx].copy()

    @property
    def omega(self) -> float:
        return float(self.x[self.i_om])

    @property
    def A_w(self) -> float:
        return float(self.x[self.i_A])

    def omega_e(self, U: float | None = None, chi: float | None = None) -> float:
        U = self.q[0] if U is None else U
        chi = self.q[1] if chi is None else chi
        return float(abs(self.omega - self.omega**2 * U * np.cos(chi) / G))
