"""Actuators for roll prevention, sized for the 281 m container ship, with their physical bounds.

Every bound is derived here from the ship's size or the actuator's dimensions (no unbounded moment):

* :class:`UTank` — an active U-tank (Lloyd 1989, *Seakeeping*; Perez 2005, *Ship Motion Control*,
  ch. 12; Holden, Perez & Fossen 2011, *Ocean Eng.* 38). Tank fluid angle τ (relative to the ship):

      a_ττ τ'' + b_ττ τ' + c_ττ τ = −a_τ4 φ'' − c_τ4 φ + u_p,     roll moment on the ship −(a_4τ τ'' + c_4τ τ)

  with Q_t = ρ A_r W²/2, a_ττ = Q_t (h_r + W A_r / (2 A_d)), c_ττ = c_τ4 = c_4τ = Q_t g,
  a_τ4 = a_4τ = Q_t (r_d + h_r), A_r = x_t w_r, A_d = x_t h_d. (The kinetic energy of the fluid column,
  ½ρ(W/2)²τ'²(2A_r h_r + W A_r²/A_d), gives a_ττ; its weight shift, ρ g A_r (W/2)² τ², gives c_ττ.)
  b_ττ = 2 ζ_t sqrt(a_ττ c_ττ). The duct height is chosen so that the tank's natural frequency
  sqrt(c_ττ/a_ττ) equals the ship's ω_0. u_p is the pump's generalised force [N m] on the fluid.
* :class:`IdealTank` — an ideal roll moment with the same largest moment as the U-tank (its quasi-static
  moment c_4τ τ_max) and a rate bound (full moment in ``rise_time`` seconds).
* :class:`SpeedActuator` — surge as a first-order lag U' = (U_c − U)/T_U, −a_dec ≤ U' ≤ a_acc.
* :class:`HeadingActuator` — heading by the first-order Nomoto model χ' = r, T_N r' + r = K_N δ.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from prctl.waves import G

__all__ = ["UTank", "IdealTank", "SpeedActuator", "HeadingActuator", "default_utank"]


@dataclass(kw_only=True, frozen=True)
class UTank:
    """Active U-tank geometry [m], fluid density [kg/m³] and derived coefficients.

    Attributes
    ----------
    W : float
        Distance between the reservoir centres [m] (inside the 32.26 m beam).
    w_r, x_t : float
        Reservoir width and tank length along the ship [m]; A_r = x_t w_r.
    h_r : float
        Fluid height in the reservoirs above the duct centre line at rest [m].
    h_d : float
        Duct height [m]; A_d = x_t h_d.
    r_d : float
        Depth of the duct centre line below the roll axis [m] (negative: above).
    rho : float
        Tank fluid density [kg/m³].
    zeta_t : float
        Damping ratio of the tank fluid mode [-].
    tau_max : float
        Largest tank angle the controller may use [rad] (20°: a margin to the end stop, keeps the
        small-angle model valid).
    rise_time : float
        Time for the pump to reverse its full force [s] (rate bound).
    duct_speed_max : float
        Largest fluid speed in the duct [m/s]; the duct speed is A_r (W/2) τ' / A_d, so it bounds τ'.
    pump_power_max : float
        Largest pump power |u_p τ'| [W] (an assumption: a pump/air-valve system of a few MW moving ~950 t
        of fluid; about 10 % of the main engine of a ship this size).

    The reservoirs end at τ_stop = h_r/(W/2) (the fluid level reaches the reservoir bottom on one side):
    the plant has a stiff end stop there (:attr:`tau_stop`), the controller keeps |τ| ≤ τ_max.
    """

    W: float = 25.0
    w_r: float = 2.0
    x_t: float = 20.0
    h_r: float = 10.0
    h_d: float = 0.25
    r_d: float = -2.0
    rho: float = 1025.0
    zeta_t: float = 0.10
    tau_max: float = 0.35
    rise_time: float = 5.0
    duct_speed_max: float = 12.0
    pump_power_max: float = 4.0e6

    @property
    def A_r(self) -> float:
        return self.x_t * self.w_r

    @property
    def A_d(self) -> float:
        return self.x_t * self.h_d

    @property
    def Q_t(self) -> float:
        """ρ A_r W²/2 [kg m]."""
        return self.rho * self.A_r * self.W**2 / 2

    @property
    def a_tt(self) -> float:
        return self.Q_t * (self.h_r + self.W * self.A_r / (2 * self.A_d))

    @property
    def c_tt(self) -> float:
        return self.Q_t * G

    @property
    def b_tt(self) -> float:
        return 2 * self.zeta_t * np.sqrt(self.a_tt * self.c_tt)

    @property
    def a_t4(self) -> float:
        return self.Q_t * (self.r_d + self.h_r)

    @property
    def c_t4(self) -> float:
        return self.Q_t * G

    @property
    def tau_stop(self) -> float:
        """Tank angle at which one reservoir runs empty [rad]: h_r / (W/2)."""
        return self.h_r / (self.W / 2)

    @property
    def tau_dot_max(self) -> float:
        """Largest τ' [rad/s] from the duct-speed limit: v_d = A_r (W/2) τ' / A_d."""
        return self.duct_speed_max * self.A_d / (self.A_r * self.W / 2)

    @property
    def omega_t(self) -> float:
        """Natural frequency of the tank fluid [rad/s]."""
        return float(np.sqrt(self.c_tt / self.a_tt))

    @property
    def fluid_mass(self) -> float:
        """Tank fluid mass [kg] (two reservoir columns and the duct)."""
        return self.rho * self.x_t * (2 * self.w_r * self.h_r + self.W * self.h_d)

    @property
    def max_moment(self) -> float:
        """Largest quasi-static roll moment c_4τ τ_max [N m]."""
        return self.c_t4 * self.tau_max

    @property
    def u_max(self) -> float:
        """Largest pump force [N m]: holds the fluid at τ_max against gravity, c_ττ τ_max."""
        return self.c_tt * self.tau_max

    @property
    def u_rate_max(self) -> float:
        """Pump force rate bound [N m/s]: 2 u_max in ``rise_time``."""
        return 2 * self.u_max / self.rise_time

    def gm_loss(self, displacement: float) -> float:
        """Free-surface loss of metacentric height Q_t / (ρ ∇) [m]."""
        return self.Q_t / (self.rho * displacement)

    def summary(self, displacement: float, mass: float) -> dict:
        return {
            "W_m": self.W, "w_r_m": self.w_r, "x_t_m": self.x_t, "h_r_m": self.h_r, "h_d_m": self.h_d,
            "r_d_m": self.r_d, "Q_t_kg_m": self.Q_t, "a_tt": self.a_tt, "b_tt": self.b_tt, "c_tt": self.c_tt,
            "a_t4": self.a_t4, "c_t4": self.c_t4, "omega_t_rad_s": self.omega_t,
            "fluid_mass_kg": self.fluid_mass, "fluid_mass_pct_displacement": 100 * self.fluid_mass / mass,
            "max_moment_Nm": self.max_moment, "u_max_Nm": self.u_max, "gm_loss_m": self.gm_loss(displacement),
        }  # fmt: skip


def default_utank(omega_0: float, **kw) -> UTank:
    """The default tank with its duct height chosen so that ω_t = ω_0 (h_d from g/ω_0² = h_r + W A_r/(2A_d))."""
    t = UTank(**kw)
    L = G / omega_0**2 - t.h_r
    if L <= 0:
        raise ValueError("h_r too large to tune the tank to omega_0")
    h_d = t.W * t.w_r / (2 * L)
    from dataclasses import replace

    return replace(t, h_d=h_d)


@dataclass(frozen=True)
class IdealTank:
    """Ideal roll moment: |K_u| ≤ max_moment [N m], |dK_u/dt| ≤ 2 max_moment / rise_time.

    A real tank moves its moment with its fluid: a tank of fluid period T_t ≈ 21 s (tuned to the roll,
    2π/ω_0) reverses its moment from −max to +max in about half a period, so the default
    ``rise_time`` is T_t/2 = π/ω_t (10.6 s for the default tank).
    """

    max_moment: float
    rise_time: float = 10.6

    @property
    def rate_max(self) -> float:
        return 2 * self.max_moment / self.rise_time if self.rise_time > 0 else float("inf")


@dataclass(kw_only=True, frozen=True)
class SpeedActuator:
    """Surge as U' = (U_c − U)/T_U with −a_dec ≤ U' ≤ a_acc.

    From the resistance R = k U² (R ≈ 2.5 MN at 12 m/s service speed: k = 1.74e4 kg/m) and mass plus
    5 % surge added mass m' = 8.1e7 kg: the linearised time constant m'/(2 k U) is 420 s at 5.5 m/s
    (``T_U``); coasting (no thrust) decelerates at R/m' = 0.0065 m/s² at 5.5 m/s and 0.01 m/s² at 7 m/s
    (``a_dec`` = 0.01 m/s², a little astern power); the engine accelerates at (T_max − R)/m' ≈ 0.02 m/s²
    (``a_acc``). Speed limits U_min, U_max [m/s]: 3-9 m/s (the tables cover 4.66-7.67 m/s; outside them
    the coefficients are extrapolated by clamping and flagged).
    """

    a_acc: float = 0.02
    a_dec: float = 0.01
    T_U: float = 420.0
    U_min: float = 3.0
    U_max: float = 9.0

    @property
    def a_max(self) -> float:
        """The larger of the two acceleration limits [m/s²]."""
        return max(self.a_acc, self.a_dec)


@dataclass(kw_only=True, frozen=True)
class HeadingActuator:
    """Heading by a first-order Nomoto yaw model: χ' = r, T_N r' + r = K_N δ, |δ| ≤ δ_max.

    The input is the rudder angle δ [rad]. T_N = 60 s and K_N = r_max/δ_max, so that full rudder gives the
    steady turn rate r_max = U/R with a tactical turning radius R ≈ 3 L_pp ≈ 840 m: 0.0065 rad/s at
    5.5 m/s (0.37 °/s). |χ − π| ≤ dchi_max = 30°: the model's hull-wave coefficients are for head seas;
    away from χ = 180° it leaves out the direct roll excitation by oblique waves (∝ sin χ), sway and yaw
    coupling, and the change of the hull-wave coefficients with the wavelength seen along the hull
    (λ/|cos χ|). The model keeps the head-sea coefficients at the effective speed U|cos χ| and changes
    only ω_e; 30° keeps |cos χ| ≥ 0.87.
    """

    r_max: float = 0.0065
    T_N: float = 60.0
    delta_max: float = np.radians(35.0)
    dchi_max: float = np.radians(30.0)

    @property
    def K_N(self) -> float:
        return self.r_max / self.delta_max


@dataclass(kw_only=True, frozen=True)
class ActuatorSet:
    """Actuator parameters for one closed loop."""

    kind: str
    utank: UTank | None = None
    tank: IdealTank | None = None
    speed: SpeedActuator = field(default_factory=SpeedActuator)
    heading: HeadingActuator = field(default_factory=HeadingActuator)
