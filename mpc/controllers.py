"""Controllers for the closed loop: the NMPC and the baselines, each behind an observer.

A controller is built on the *controller's model* (a :class:`ControlledShip` of the paper's ship) and an
observer; the closed loop hands it :class:`~prctl.plant.sensors.Measurement` samples only:

* ``start(meas0, info)`` — the first sample and :class:`RunInfo` (the ship's own orders and a sea prior);
* ``observe(meas, u_applied)`` — every sensor sample (the observer updates its estimate);
* ``control(t, u_prev) -> ControlStep`` — every control sample Ts.

Observers: :class:`EKFObserver` (output feedback: the EKF of :mod:`prctl.mpc.estimator`) and
:class:`StateObserver` (``--feedback state``: the loop passes the plant's exact state and wave; results
are labelled so).

* :class:`NMPCController` — :class:`~prctl.mpc.nmpc.NMPC`; a failed solve uses the stored plan for at most
  ``max_plan_age`` samples, then the safe input (no tank force; speed/heading: hold the current speed if the
  Floquet map says it is stable, else go to the nearest stable speed; rudder amidships).
* :class:`NoControl` — no tank force, ordered speed, rudder amidships.
* :class:`LQRTank` — LQR on the calm-water linearisation of the roll (and tank) states (python-control),
  on the observer's estimate, saturated and rate-limited like the NMPC's input.
* :class:`SpeedRule` — once the estimated |φ| exceeds ``threshold_deg``, order U_ord + dU.
* :class:`PolarSpeedOrder` — order the polar map's nearest safe speed at the ordered heading (inside the speed
  actuator's range), the actuated part of the supervisor's polar guidance (:mod:`prctl.mpc.supervisor`).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from prctl.model.third_order import Condition
from prctl.plant.actuated_ship import ControlledShip
from prctl.plant.sensors import Measurement, SensorSuite

from .estimator import WaveEKF
from .guidance import MU_TARGET, StabilityMap, basin_line, check_guidance
from .nmpc import NMPC, ControlStep

__all__ = ["RunInfo", "EKFObserver", "StateObserver", "NMPCController", "NoControl", "LQRTank", "SpeedRule",
           "PolarSpeedOrder"]


@dataclass(kw_only=True, frozen=True)
class RunInfo:
    """What a controller may know of a run: the ship's own orders and a prior of the sea (e.g. a forecast).

    Attributes: ``U_ord`` [m/s], ``chi_ord`` [rad], ``omega_e_prior`` [rad/s], ``A_w_prior`` [m].
    """

    U_ord: float
    chi_ord: float
    omega_e_prior: float
    A_w_prior: float


# ---------------------------------------------------------------------- observers
class EKFObserver:
    """Output feedback: states and wave from the sensors through :class:`WaveEKF`."""

    feedback = "output"

    def __init__(self, model: ControlledShip, sensors: SensorSuite, *, dt: float = 1.0):
        self.ekf = WaveEKF(model, sensors, dt=dt)
        self.history: list[tuple[float, float, float, float]] = []  # (t, ω̂, Â_w, ψ̂)

    def start(self, meas: Measurement, info: RunInfo):
        known = {}
        if "U" in self.ekf.cm.state_labels:
            known["U"] = info.U_ord
        if "chi" in self.ekf.cm.state_labels:
            known["chi"] = info.chi_ord
        self.ekf.start(meas, omega_e_prior=info.omega_e_prior, A_w_prior=info.A_w_prior, U=info.U_ord,
                       chi=info.chi_ord, x_known=known)
        self._log(meas.t)

    def observe(self, meas: Measurement, u_applied):
        self.ekf.update(meas, u_applied)
        self._log(meas.t)

    def _log(self, t):
        e = self.ekf
        self.history.append((t, e.omega, e.A_w, float(e.x[6])))

    def estimate(self) -> tuple[np.ndarray, float, float]:
        """(state of the controller's model, ω [rad/s], A_w [m])."""
        e = self.ekf
        return e.state, e.omega, e.A_w


class StateObserver:
    """State feedback (labelled ``feedback = "state"``): the loop hands over the plant's exact state and wave.

    ``labels``: the controller model's state labels, read from the plant's state by name (a hull plant has its
    radiation states besides, :class:`~prctl.plant.hull_plant.HullPlant`); None: the plant's state as it is."""

    feedback = "state"

    def __init__(self, labels: tuple[str, ...] | None = None):
        self.history = []
        self.labels = None if labels is None else tuple(labels)
        self._x = self._om = self._A = None

    def start(self, meas: Measurement, info: RunInfo):
        self.observe(meas, None)

    def observe(self, meas: Measurement, u_applied):
        if self.labels is None:
            self._x = meas.y[:-2].copy()
        else:
            self._x = np.array([meas.y[meas.labels.index(n)] for n in self.labels])
        self._om, self._A = float(meas.y[-2]), float(meas.y[-1])
        self.history.append((meas.t, self._om, self._A, float(self._x[6])))

    def estimate(self):
        return self._x.copy(), self._om, self._A


# ---------------------------------------------------------------------- controllers
class _Base:
    name = "base"

    def __init__(self, model: ControlledShip, observer, *, Ts: float):
        self.model = model
        self.observer = observer
        self.Ts = float(Ts)
        self.info: RunInfo | None = None

    def start(self, meas: Measurement, info: RunInfo):
        self.info = info
        self.observer.start(meas, info)

    def observe(self, meas: Measurement, u_applied):
        self.observer.observe(meas, u_applied)

    def idle(self) -> np.ndarray:
        u = np.zeros(self.model.nu)
        if self.model.has_U:
            u[self.model.input_labels.index("U_c")] = self.info.U_ord
        return u

    def _limit(self, u, u_prev):
        b = self.model.input_bounds()
        r = np.where(np.isfinite(b.rate), b.rate * self.Ts, np.inf)
        u = np.clip(u, u_prev - r, u_prev + r)
        return np.clip(u, b.lower, b.upper)


class NoControl(_Base):
    name = "none"

    def control(self, t, u_prev) -> ControlStep:
        return ControlStep(u=self.idle(), status="idle", solve_time=0.0)


class NMPCController(_Base):
    """The NMPC on the observer's estimate, with the run's own orders, sea estimate and Floquet line.

    ``guidance`` (speed/heading kinds): ``"floquet"`` steers by the Floquet line alone; ``"basin"`` by
    :func:`~prctl.mpc.guidance.basin_line` (the map needs its ``capture``), with the roll amplitude estimated from
    the observer's roll and roll rate (max of √(φ̂² + (φ̂'/ω_0)²) over the last ``amplitude_window`` seconds)
    and the unstable-orbit ``margin``; None: :func:`~prctl.mpc.guidance.default_guidance` of the kind. Each control
    sample's verdict is kept in ``guidance_log`` (t, verdict, interval).
    """

    name = "nmpc"

    def __init__(self, nmpc: NMPC, observer, *, stability_map: StabilityMap | None = None,
                 guidance: str | None = None, margin: float = 1.5, amplitude_window: float = 30.0):
        super().__init__(nmpc.model, observer, Ts=nmpc.cfg.Ts)
        if nmpc.guided and stability_map is None:
            raise ValueError("a speed/heading NMPC needs its Floquet stability map")
        guidance = check_guidance(nmpc.model.kind, guidance)
        if guidance == "basin" and not stability_map.has_capture:
            raise ValueError("the basin guidance needs a stability map with capture amplitudes")
        self.nmpc = nmpc
        self.map = stability_map
        self.guidance = guidance  # None for the tanks
        self.margin = float(margin)
        self.amplitude_window = float(amplitude_window)
        self._plan = None
        self._age = 0
        self.guidance_log: list[tuple[float, str, tuple[float, float] | None]] = []

    def start(self, meas, info):
        super().start(meas, info)
        self.nmpc.start_run()
        self._plan, self._age = None, 0
        self._amps: list[tuple[float, float]] = []
        self._interval = None
        self.guidance_log = []

    def _line(self, t, x, om, A):
        if not self.nmpc.guided:
            return None
        if self.guidance == "floquet":
            self.guidance_log.append((t, "floquet", None))
            return self.map.line(om, A)
        m = self.model
        w0 = m.model.roll_natural_frequency()
        self._amps.append((t, float(np.hypot(x[1], x[4] / w0))))
        self._amps = [(s, a) for s, a in self._amps if s > t - self.amplitude_window - 1e-9]
        amp = max(a for _, a in self._amps)
        U = float(x[m.index("U")]) if m.has_U else self.info.U_ord
        chi = float(x[m.index("chi")]) if m.has_chi else self.info.chi_ord
        g = basin_line(self.map, om, A, U_eff=abs(U * np.cos(chi)), roll_amplitude=amp, margin=self.margin,
                       keep=self._interval, speed=m.speed if m.has_U else None)
        self._interval = g.interval
        self.guidance_log.append((t, g.verdict, g.interval))
        return g.values

    def _sea(self):
        x, om, A = self.observer.estimate()
        om = max(om, 1e-3)
        A = max(A, 0.0)
        return x, om, A

    def control(self, t, u_prev) -> ControlStep:
        x, om, A = self._sea()
        info = self.info
        m = self.model
        cond = Condition(omega=om, U=info.U_ord, A_w=A, chi=info.chi_ord)
        p = m.parameters(cond, extrapolate=True)
        line = self._line(t, x, om, A)
        ok, plan, dt, msg, it = self.nmpc.solve(x, p, u_prev, U_ord=info.U_ord, chi_ord=info.chi_ord, line=line)
        if ok:
            self._plan, self._age = plan, 0
            return ControlStep(u=plan[:, 0].copy(), status="ok", solve_time=dt, message=msg, iterations=it)
        b = m.input_bounds()
        if self._plan is not None and self._age + 1 < min(self.nmpc.cfg.max_plan_age + 1, self.nmpc.N):
            self._age += 1
            u = np.clip(self._plan[:, self._age], b.lower, b.upper)
            return ControlStep(u=u, status="fallback_shifted", solve_time=dt, message=msg, iterations=it)
        self._plan = None
        return ControlStep(u=self.safe_input(x, om, A), status="fallback_safe", solve_time=dt, message=msg,
                           iterations=it)

    def safe_input(self, x, om, A) -> np.ndarray:
        """No tank force; rudder amidships; speed: hold the present speed where the Floquet map says it is
        stable (max|μ| ≤ target), else order the nearest stable speed. Never the ordered speed blindly."""
        m = self.model
        u = np.zeros(m.nu)
        if m.has_U:
            U_now = float(x[m.index("U")])
            chi = float(x[m.index("chi")]) if m.has_chi else self.info.chi_ord
            c = max(abs(np.cos(chi)), 1e-3)
            Ueff = U_now * c
            target = U_now
            if self.map.max_abs_multiplier(Ueff, om, A) > MU_TARGET:
                near = self.map.nearest_stable(Ueff, om, A)
                if near is not None:
                    target = near / c
            u[m.input_labels.index("U_c")] = float(np.clip(target, m.speed.U_min, m.speed.U_max))
        return u


class LQRTank(_Base):
    """LQR on the calm-water linear model of the roll (+ tank) states; weights Q = diag(1/φ_s², 1/φ̇_s², ...),
    R = ρ/u_max², with φ_s = 1°, φ̇_s = ω_0 φ_s (the NMPC's scales) and ρ = 10: of ρ ∈ {1e-3 ... 100} on
    exp 1172 the aggressive gains (ρ ≤ 0.1) saturate the input and, for the U-tank, drive the tank far past
    τ_max and lose the roll; ρ = 10 is the smallest that keeps both tanks within their bounds."""

    name = "lqr"

    def __init__(self, model: ControlledShip, observer, *, Ts: float = 2.0, rho: float = 10.0):
        if not model.actuator.tank:
            raise ValueError("LQRTank needs the tank or utank actuator")
        super().__init__(model, observer, Ts=Ts)
        self.rho = rho
        self.K = None

    def start(self, meas, info):
        super().start(meas, info)
        m = self.model
        # calm water (A_w = 0) at the ordered speed; the wave frequency enters only through the added mass
        # and damping, taken at the table centre (0.464 rad/s)
        p = m.parameters(Condition(omega=0.4640, U=info.U_ord, A_w=0.0), extrapolate=True)
        idx = [1, 4] + ([7, 8] if m.actuator.u_tank else [])
        x0 = np.zeros(m.nx)
        A, B = m.jacobians(x0, np.zeros(m.nu), p)
        A, B = A[np.ix_(idx, idx)], B[idx, :]
        w0 = m.model.roll_natural_frequency()
        s = np.radians(1.0)
        q = [1 / s**2, 1 / (w0 * s) ** 2] + ([1 / 0.1**2, 1 / (0.1 * w0) ** 2] if m.actuator.u_tank else [])
        umax = m.input_scale()[0]
        self.K, _, _ = control.lqr(control.ss(A, B, np.eye(len(idx)), 0), np.diag(q),
                                   np.array([[self.rho / umax**2]]))
        self.idx = idx

    def control(self, t, u_prev) -> ControlStep:
        x, _, _ = self.observer.estimate()
        u = -self.K @ x[self.idx]
        return ControlStep(u=self._limit(np.atleast_1d(u), u_prev), status="ok", solve_time=0.0)


class SpeedRule(_Base):
    """Once the estimated |φ| > threshold: order U_ord + dU (full acceleration or deceleration, then hold)."""

    name = "rule"

    def __init__(self, model: ControlledShip, observer, *, threshold_deg: float = 2.0, dU: float = -2.0,
                 Ts: float = 5.0):
        if not model.has_U:
            raise ValueError("SpeedRule needs the speed actuator")
        super().__init__(model, observer, Ts=Ts)
        self.thr = np.radians(threshold_deg)
        self.dU = dU
        self.triggered = False

    def start(self, meas, info):
        super().start(meas, info)
        self.triggered = False

    def control(self, t, u_prev) -> ControlStep:
        x, _, _ = self.observer.estimate()
        u = self.idle()
        self.triggered |= abs(x[1]) > self.thr
        if self.triggered:
            s = self.model.speed
            u[self.model.input_labels.index("U_c")] = float(np.clip(self.info.U_ord + self.dU, s.U_min, s.U_max))
        return ControlStep(u=self._limit(u, u_prev), status="ok", solve_time=0.0)


class PolarSpeedOrder(_Base):
    """Order the nearest safe speed of a polar map at the ordered heading (full acceleration or deceleration
    within the actuator's limits, then hold); with no safe speed in the actuator's range it keeps the ordered speed
    and says so (``polar_order``).

    Parameters
    ----------
    advisor : prctl.mpc.supervisor.PolarAdvisor
        The map and the search's settings; the candidate speeds are those in [U_min, U_max] of the speed
        actuator, the heading the ordered one (the plant does not turn).
    """

    name = "polar"

    def __init__(self, model: ControlledShip, observer, *, advisor, Ts: float = 5.0):
        if not model.has_U:
            raise ValueError("PolarSpeedOrder needs the speed actuator")
        super().__init__(model, observer, Ts=Ts)
        self.advisor = advisor
        #: what it orders: the speed [m/s], the map's cell, why (set by start)
        self.polar_order: dict | None = None

    def start(self, meas, info):
        super().start(meas, info)
        s = self.model.speed
        a = self.advisor.speed_only(info.U_ord, info.chi_ord, (s.U_min, s.U_max))
        cell = None if a.safe is None else {k: a.safe[k] for k in ("speed_m_s", "heading_deg", "p_exceed", "p_low",
                                                                  "p_high")}
        self.polar_order = {"U_c_m_s": float(info.U_ord if a.safe is None else a.safe["speed_m_s"]),
                            "cell": cell, "speed_range_m_s": [float(s.U_min), float(s.U_max)],
                            "reason": a.reason if a.safe is None else None,
                            "what": "no safe speed at this heading inside the actuator's range: the ordered speed "
                                    "is kept" if a.safe is None else
                                    "the nearest safe speed at the ordered heading inside the actuator's range"}

    def control(self, t, u_prev) -> ControlStep:
        u = self.idle()
        u[self.model.input_labels.index("U_c")] = self.polar_order["U_c_m_s"]
        return ControlStep(u=self._limit(u, u_prev), status="ok", solve_time=0.0)
