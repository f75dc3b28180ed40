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

The classes' defaults are the paper ship's (281 m). Any other ship takes its actuators from its ship.toml's
``[actuators]`` table, and what that does not give is scaled from the ship by :func:`actuator_spec` (the
speed range from the speeds its hydrodynamics cover, the dynamics Froude-scaled, the tank with the beam), with
every default stated in the results' notes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from prctl.seas.waves import G

__all__ = ["UTank", "IdealTank", "SpeedActuator", "HeadingActuator", "default_utank", "actuator_spec",
           "PAPER_L_PP_M", "PAPER_B_M"]

#: the paper ship's length and beam [m], the reference of the scaled defaults
PAPER_L_PP_M, PAPER_B_M = 281.0, 32.26
#: the paper ship's service speed [m/s], from which :class:`SpeedActuator`'s surge model is derived: its largest
#: engine order (full ahead)
PAPER_SERVICE_SPEED_M_S = 12.0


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

    Notes
    -----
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
        from prctl.errors import ConditionError

        raise ConditionError(f"the U-tank cannot be tuned to the roll natural frequency {omega_0:.4g} rad/s: its fluid "
                             f"height h_r = {t.h_r:.3g} m is at or above g/omega_0^2 = {G / omega_0**2:.3g} m (give a "
                             "smaller [actuators] tank_fluid_height_m)")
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
    the coefficients are extrapolated by clamping and flagged). Engine orders U_c lie in [U_order_min,
    U_order_max]: no astern order (``U_order_min`` = 0: engine stopped) and none above the ship's maximum speed
    (``U_order_max``, full ahead: the 12 m/s service speed above).
    """

    a_acc: float = 0.02
    a_dec: float = 0.01
    T_U: float = 420.0
    U_min: float = 3.0
    U_max: float = 9.0
    U_order_min: float = 0.0
    U_order_max: float = PAPER_SERVICE_SPEED_M_S

    def __post_init__(self):
        if not 0.0 <= self.U_order_min <= self.U_min < self.U_max <= self.U_order_max:
            raise ValueError(f"speeds need 0 <= U_order_min <= U_min < U_max <= U_order_max, got "
                             f"{self.U_order_min}, {self.U_min}, {self.U_max}, {self.U_order_max} m/s")

    @property
    def order_range(self) -> tuple[float, float]:
        """The engine orders allowed [m/s]: (U_order_min, U_order_max)."""
        return self.U_order_min, self.U_order_max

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
    delta_rate_max: float = np.radians(2.3)  # steering gear: 35° to 35° in 30 s (SOLAS: 28 s)

    @property
    def K_N(self) -> float:
        return self.r_max / self.delta_max


def _fmt(v: float) -> str:
    return f"{v:.4g}"


def actuator_spec(ship) -> dict:
    """The actuators of ``ship`` (a :class:`prctl.model.ships.Ship`): its ship.toml's ``[actuators]`` values, the rest
    defaults, checked.

    The paper ship (``kind = "tables"``) has the classes' defaults. A hull ship's defaults are scaled from it:

    * speed: the maximum U_max = the ship's ``[grid] U_max_m_s`` (the highest speed its hydrodynamics are
      computed for), the minimum manoeuvring speed U_min = U_max / 3 (the paper ship's 3 of 9 m/s); orders from
      0 (no astern) to U_max (full ahead: the ship's maximum speed); accelerations as the paper ship's and the
      surge time constant T_U times sqrt(L_pp / 281 m) (Froude scaling keeps accelerations and scales times with
      sqrt(L)). The paper ship keeps the speed state within 3-9 m/s (its tables end at 7.67 m/s) and orders
      within 0-12 m/s, 12 m/s being the service speed its surge model is derived from (:class:`SpeedActuator`);
    * heading: the turn rate r_max times sqrt(281 m / L_pp) and T_N times sqrt(L_pp / 281 m) (Froude), the rudder
      and heading limits as the paper ship's;
    * U-tank: ``tank = "scaled"`` (default) scales the paper ship's tank with the beam (W, w_r, h_r, r_d times
      B / 32.26 m) and the length (x_t times L_pp / 281 m); ``tank = "container-2007"`` takes the paper ship's
      tank unchanged (``tank_reason`` says why); ``tank_*`` keys override single dimensions. The duct is always
      sized to tune the tank to the ship's roll natural frequency (:func:`default_utank`).

    Returns
    -------
    dict
        ``speed``, ``heading``, ``utank`` (keyword arguments of :class:`SpeedActuator`, :class:`HeadingActuator`,
        :func:`default_utank`), ``tank_rise_time`` (s, or None: half the tank's period), ``notes`` (every
        default used, stated) and ``tank`` (``"paper"``, ``"scaled"`` or ``"given"``).

    Raises
    ------
    prctl.errors.DataError
        A speed range that is empty, above the speeds the hydrodynamics cover, a tank wider than the beam or a
        tank angle beyond its reservoirs' end stop.
    """
    from prctl.errors import DataError

    a = dict(ship.actuators)
    where = "ship.toml: [actuators]"
    paper = ship.kind == "tables"
    notes: list[str] = []
    if paper:
        L, B, U_top = PAPER_L_PP_M, PAPER_B_M, None
    else:
        L, B = float(ship.particulars["L_pp_m"]), float(ship.particulars["B_m"])
        U_top = float(ship.grid.get("U_max_m_s", 12.0))
    fl = np.sqrt(L / PAPER_L_PP_M)  # Froude scale of times
    sp0, hd0 = SpeedActuator(), HeadingActuator()
    # speed
    d = {"U_max": sp0.U_max if paper else U_top}
    d["U_min"] = sp0.U_min if paper else d["U_max"] / 3.0
    d |= {"U_order_min": 0.0, "U_order_max": PAPER_SERVICE_SPEED_M_S if paper else d["U_max"], "a_acc": sp0.a_acc,
          "a_dec": sp0.a_dec, "T_U": sp0.T_U * (1.0 if paper else fl)}
    keys = {"U_max": "speed_max_m_s", "U_min": "speed_min_m_s", "U_order_min": "order_min_m_s",
            "U_order_max": "order_max_m_s", "a_acc": "acceleration_m_s2", "a_dec": "deceleration_m_s2",
            "T_U": "speed_time_constant_s"}
    speed = {k: float(a.get(keys[k], v)) for k, v in d.items()}
    if "speed_max_m_s" in a and not paper:
        if "speed_min_m_s" not in a:
            speed["U_min"] = speed["U_max"] / 3.0
        if "order_max_m_s" not in a:
            speed["U_order_max"] = speed["U_max"]
    if not 0.0 <= speed["U_order_min"] <= speed["U_min"] < speed["U_max"] <= speed["U_order_max"]:
        raise DataError(f"{where} speeds need 0 <= order_min_m_s <= speed_min_m_s < speed_max_m_s <= order_max_m_s, "
                        f"got {speed['U_order_min']:g}, {speed['U_min']:g}, {speed['U_max']:g}, "
                        f"{speed['U_order_max']:g} m/s")
    if U_top is not None and speed["U_max"] > U_top + 1e-9:
        raise DataError(f"{where} speed_max_m_s = {speed['U_max']:g} m/s is above the speeds the ship's "
                        f"hydrodynamics cover ([grid] U_max_m_s = {U_top:g} m/s)")
    given = [keys[k] for k in d if keys[k] in a]
    src = "the paper ship's" if paper else ("scaled from the ship (maximum = [grid] U_max_m_s, minimum a third of "
                                            "it, T_U = 420 s x sqrt(L_pp/281 m))")
    notes.append(f"speed actuator: {_fmt(speed['U_min'])}-{_fmt(speed['U_max'])} m/s, orders "
                 f"{_fmt(speed['U_order_min'])}-{_fmt(speed['U_order_max'])} m/s (no astern, none above the "
                 "maximum speed), acceleration "
                 f"{_fmt(speed['a_acc'])} / deceleration {_fmt(speed['a_dec'])} m/s2, T_U {_fmt(speed['T_U'])} s"
                 + (f" ({', '.join(given)} from ship.toml, the rest {src})" if given else f" ({src})"))
    # heading
    d = {"r_max": hd0.r_max / (1.0 if paper else fl), "T_N": hd0.T_N * (1.0 if paper else fl),
         "delta_max": hd0.delta_max, "dchi_max": hd0.dchi_max, "delta_rate_max": hd0.delta_rate_max}
    keys = {"r_max": "turn_rate_max_rad_s", "T_N": "yaw_time_constant_s", "delta_max": "rudder_max_deg",
            "dchi_max": "heading_offset_max_deg", "delta_rate_max": "rudder_rate_deg_s"}
    heading = {}
    for k, v in d.items():
        x = a.get(keys[k])
        heading[k] = float(v) if x is None else float(np.radians(x) if keys[k].endswith("_deg") or
                                                     keys[k].endswith("_deg_s") else x)
    given = [keys[k] for k in d if keys[k] in a]
    src = "the paper ship's" if paper else "Froude-scaled from the paper ship's"
    notes.append(f"heading actuator: turn rate {_fmt(heading['r_max'])} rad/s at full rudder "
                 f"{_fmt(np.degrees(heading['delta_max']))} deg, T_N {_fmt(heading['T_N'])} s, heading within "
                 f"{_fmt(np.degrees(heading['dchi_max']))} deg of head seas"
                 + (f" ({', '.join(given)} from ship.toml, the rest {src})" if given else f" ({src})"))
    # U-tank
    t0 = UTank()
    mode = a.get("tank", "container-2007" if paper else "scaled")
    f_b, f_l = (1.0, 1.0) if mode == "container-2007" else (B / PAPER_B_M, L / PAPER_L_PP_M)
    d = {"W": t0.W * f_b, "w_r": t0.w_r * f_b, "x_t": t0.x_t * f_l, "h_r": t0.h_r * f_b, "r_d": t0.r_d * f_b,
         "tau_max": t0.tau_max, "zeta_t": t0.zeta_t, "pump_power_max": t0.pump_power_max * f_b**3 * f_l}
    keys = {"W": "tank_reservoir_spacing_m", "w_r": "tank_reservoir_width_m", "x_t": "tank_length_m",
            "h_r": "tank_fluid_height_m", "r_d": "tank_duct_depth_m", "tau_max": "tank_angle_max_deg",
            "zeta_t": "tank_damping_ratio", "pump_power_max": "tank_pump_power_max_W"}
    utank = {k: float(np.radians(a[keys[k]]) if k == "tau_max" else a[keys[k]]) if keys[k] in a else float(v)
             for k, v in d.items()}
    given = [keys[k] for k in d if keys[k] in a]
    if mode == "container-2007":
        kind = "paper"
        src = "the paper ship's tank" + ("" if paper else ", not sized for this ship: "
                                         + str(a.get("tank_reason", "tank = \"container-2007\" in ship.toml")))
    else:
        kind = "given" if given else "scaled"
        src = f"scaled from the paper ship's tank (x B/{PAPER_B_M:g} m across, x L_pp/{PAPER_L_PP_M:g} m along)"
    outer = utank["W"] / 2 + utank["w_r"] / 2
    if not paper and outer > B / 2 + 1e-9:
        msg = (f"the U-tank's reservoirs reach {outer:.3g} m from the centre line, beyond the half-beam "
               f"{B / 2:g} m")
        if mode != "container-2007" or given:
            raise DataError(f"{where} {msg}: reduce tank_reservoir_spacing_m or tank_reservoir_width_m")
        src += f" ({msg})"
    if utank["tau_max"] >= utank["h_r"] / (utank["W"] / 2):
        raise DataError(f"{where} tank_angle_max_deg = {np.degrees(utank['tau_max']):.3g} deg is at or beyond the "
                        f"reservoirs' end stop {np.degrees(utank['h_r'] / (utank['W'] / 2)):.3g} deg (h_r / (W/2))")
    notes.append(f"U-tank: reservoirs {_fmt(utank['W'])} m apart, {_fmt(utank['w_r'])} m wide, "
                 f"{_fmt(utank['x_t'])} m long, fluid {_fmt(utank['h_r'])} m above the duct, angle within "
                 f"{_fmt(np.degrees(utank['tau_max']))} deg, duct tuned to the roll natural frequency"
                 + (f" ({', '.join(given)} from ship.toml, the rest {src})" if given else f" ({src})"))
    rise = a.get("tank_rise_time_s")
    return {"speed": speed, "heading": heading, "utank": utank, "tank": kind,
            "tank_rise_time": None if rise is None else float(rise), "notes": notes}
