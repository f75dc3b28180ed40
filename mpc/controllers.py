"""Controllers for the closed loop: the NMPC and the baselines it is compared with.

Each controller has ``name`` and ``step(x, t, u_prev) -> ControlStep``.

* :class:`NMPCController` — :class:`~prctl.mpc.nmpc.NMPC` with the wave known.
* :class:`NoControl` — no tank force, ordered speed and heading held.
* :class:`LQRTank` — linear tank controller: LQR on the calm-water linearisation of the roll (and tank)
  states, computed with python-control (``control.lqr``), saturated and rate-limited like the NMPC's input.
* :class:`SpeedRule` — fixed speed-change rule: once |φ| exceeds ``threshold_deg``, order
  ``U_ord + dU`` (default −2 m/s) at full deceleration.
"""

from __future__ import annotations

import casadi as ca
import control
import numpy as np

from prctl.model import Condition

from .nmpc import NMPC, ControlStep, NMPCConfig
from .plant import ControlledShip

__all__ = ["NMPCController", "NoControl", "LQRTank", "SpeedRule"]


class NoControl:
    name = "none"

    def __init__(self, plant: ControlledShip, cond: Condition):
        self.plant, self.cond = plant, cond

    def step(self, x, t, u_prev) -> ControlStep:
        return ControlStep(self.plant.idle_input(x, self.cond), "idle", 0.0)


class NMPCController:
    name = "nmpc"

    def __init__(self, plant: ControlledShip, cond: Condition, *, config: NMPCConfig | None = None,
                 nmpc: NMPC | None = None, extrapolate: bool = True):
        self.plant, self.cond = plant, cond
        self.nmpc = nmpc or NMPC(plant, cond, config)
        self.nmpc.reset()
        self.p = plant.parameters(cond, extrapolate=extrapolate)

    def step(self, x, t, u_prev) -> ControlStep:
        return self.nmpc.step(x, self.p, u_prev, U_ord=self.cond.U, chi_ord=self.cond.chi)


class _Limited:
    """Saturation and rate limit of a baseline's input, with the plant's bounds."""

    def __init__(self, plant, cond, Ts):
        self.b = plant.input_bounds(cond)
        self.Ts = Ts

    def limit(self, u, u_prev):
        r = np.where(np.isfinite(self.b.rate), self.b.rate * self.Ts, np.inf)
        u = np.clip(u, u_prev - r, u_prev + r)
        return np.clip(u, self.b.lower, self.b.upper)


class LQRTank(_Limited):
    """LQR on the calm-water linear model of the roll (+ tank) states; weights Q = diag(1/φ_s², 1/φ̇_s², ...),
    R = ρ/u_max², with φ_s = 1°, φ̇_s = ω_0 φ_s (the NMPC's scales) and ρ = 10: of ρ ∈ {1e-3 ... 100} on
    exp 1172 the aggressive gains (ρ ≤ 0.1) saturate the input and, for the U-tank, drive the tank far past
    τ_max and lose the roll; ρ = 10 is the smallest that keeps both tanks within their bounds."""

    name = "lqr"

    def __init__(self, plant: ControlledShip, cond: Condition, *, Ts: float = 2.0, rho: float = 10.0):
        if plant.kind not in ("tank", "utank"):
            raise ValueError("LQRTank needs the tank or utank actuator")
        super().__init__(plant, cond, Ts)
        self.plant, self.cond = plant, cond
        p = plant.parameters(Condition(cond.omega, cond.U, 0.0), extrapolate=True)
        idx = [1, 4] + ([7, 8] if plant.kind == "utank" else [])
        x0 = np.zeros(plant.nx)
        A = np.array(ca.Function("A", [plant._x, plant._u, plant._p], [ca.jacobian(plant.xdot_expr, plant._x)])(
            x0, np.zeros(plant.nu), p))[np.ix_(idx, idx)]
        B = np.array(ca.Function("B", [plant._x, plant._u, plant._p], [ca.jacobian(plant.xdot_expr, plant._u)])(
            x0, np.zeros(plant.nu), p))[idx, :]
        w0 = plant.model.roll_natural_frequency()
        s = np.radians(1.0)
        q = [1 / s**2, 1 / (w0 * s) ** 2] + ([1 / 0.1**2, 1 / (0.1 * w0) ** 2] if plant.kind == "utank" else [])
        umax = plant.input_scale()[0]
        self.K, _, _ = control.lqr(control.ss(A, B, np.eye(len(idx)), 0), np.diag(q), np.array([[rho / umax**2]]))
        self.idx = idx

    def step(self, x, t, u_prev) -> ControlStep:
        u = -self.K @ x[self.idx]
        return ControlStep(self.limit(np.atleast_1d(u), u_prev), "ok", 0.0)


class SpeedRule(_Limited):
    """Once |φ| > threshold: order U_ord + dU (full acceleration or deceleration there, then hold)."""

    name = "rule"

    def __init__(self, plant: ControlledShip, cond: Condition, *, threshold_deg: float = 2.0, dU: float = -2.0,
                 Ts: float = 5.0):
        if not plant.has_U:
            raise ValueError("SpeedRule needs the speed actuator")
        super().__init__(plant, cond, Ts)
        self.plant, self.cond = plant, cond
        self.thr = np.radians(threshold_deg)
        s = plant.speed
        self.target = float(np.clip(cond.U + dU, s.U_min, s.U_max))
        self.triggered = False

    def step(self, x, t, u_prev) -> ControlStep:
        u = self.plant.idle_input(x, self.cond)
        self.triggered |= abs(x[1]) > self.thr
        if self.triggered:
            s = self.plant.speed
            U = x[self.plant.state_labels.index("U")]
            j = self.plant.input_labels.index("U_c")
            # full acceleration towards the target, then hold it
            u[j] = U + np.clip(self.target - U, -s.a_max * s.T_U, s.a_max * s.T_U)
        return ControlStep(self.limit(u, u_prev), "ok", 0.0)
