"""The controlled ship: the prctl model with an actuator, as one CasADi expression ẋ = f(x, u, p).

The same class gives the plant of a closed loop (built on the 'true' ship, possibly a perturbed
:class:`~prctl.model.third_order.ShipModel`, with the U-tank's end stop) and the controller's prediction model (built
on the paper's ship): two separate objects with their own parameters.

| kind | extra states | inputs | parameters p |
|---|---|---|---|
| none, tank | — | K_u [N m] roll moment | [coefficients(29), A_w, ω_e] |
| utank | τ, τ' [rad, rad/s] | u_p [N m] pump | same |
| speed | U [m/s] | U_c [m/s] | [c_ω(29), ω, A_w, U_ord, χ] |
| heading | χ, r [rad, rad/s] | δ [rad] rudder | [c_ω(29), ω, A_w, U, χ_ord] |
| speed+heading | U, χ, r | U_c, δ | [c_ω(29), ω, A_w, U_ord, χ_ord] |

c_ω is the ω-dependent part of the coefficients at the (fixed) wave frequency
(:meth:`CoefficientModel.omega_part`); the speed-dependent part is added symbolically.

For the speed and heading kinds the coefficients are the foundation's interpolation evaluated
symbolically at (ω, U|cos χ|), clamped to the table edges when outside (results say so), and the wave
phase follows ψ' = ω_e = ω − ω² U cos χ / g continuously.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from prctl.errors import ConditionError
from prctl.model.coefficients import COEFFICIENT_NAMES
from prctl.model.third_order import STATE_LABELS, STATE_UNITS, Condition, ShipModel
from prctl.plant.actuators import HeadingActuator, IdealTank, SpeedActuator, UTank, default_utank
from prctl.seas.waves import G
from prctl.simulation.integrators import jit_function, rk4_step

__all__ = ["ControlledShip", "KINDS", "InputBounds", "ActuatorKind", "ACTUATOR_KINDS"]

_U, _CHI, _R = ("U", "m/s"), ("chi", "rad"), ("r", "rad/s")


@dataclass(kw_only=True, frozen=True)
class ActuatorKind:
    """What an actuator does, as data (no substring tests): its extra states and inputs (name, unit), whether its
    input is a roll moment on the hull (ideal tank), whether it has the U-tank's fluid states, whether it changes
    the speed or the heading (then the coefficients follow the speed and a Floquet map guides it)."""

    name: str
    states: tuple
    inputs: tuple
    roll_moment: bool = False
    u_tank: bool = False
    speed: bool = False
    heading: bool = False

    @property
    def guided(self) -> bool:
        return self.speed or self.heading

    @property
    def tank(self) -> bool:
        """A roll-moment tank (ideal or U-tank): what the LQR baseline drives."""
        return (self.roll_moment or self.u_tank) and self.name != "none"


ACTUATOR_KINDS = {k.name: k for k in (
    ActuatorKind(name="none", states=(), inputs=(("K_u", "N m"),), roll_moment=True),
    ActuatorKind(name="tank", states=(), inputs=(("K_u", "N m"),), roll_moment=True),
    ActuatorKind(name="utank", states=(("tau", "rad"), ("tau_dot", "rad/s")), inputs=(("u_pump", "N m"),), u_tank=True),
    ActuatorKind(name="speed", states=(_U,), inputs=(("U_c", "m/s"),), speed=True),
    ActuatorKind(name="heading", states=(_CHI, _R), inputs=(("delta", "rad"),), heading=True),
    ActuatorKind(name="speed+heading", states=(_U, _CHI, _R), inputs=(("U_c", "m/s"), ("delta", "rad")), speed=True,
                 heading=True),
)}
KINDS = tuple(ACTUATOR_KINDS)


@dataclass(frozen=True)
class InputBounds:
    lower: np.ndarray
    upper: np.ndarray
    rate: np.ndarray  # |du/dt| bound per input


class ControlledShip:
    """Ship + actuator dynamics.

    Parameters
    ----------
    model : ShipModel
        The ship (the paper's, or a perturbed 'true' ship for a plant).
    kind : str
        One of :data:`KINDS`.
    utank, tank, speed, heading : actuator parameters (defaults: the ship's, ``model.source.actuators`` from its
        ship.toml ``[actuators]`` and :func:`prctl.plant.actuators.actuator_spec`; the paper ship's when the model
        states
        none). A plant and its controller share the same actuator objects.
    end_stop : bool
        U-tank only: the fluid meets a stiff end stop at |τ| = τ_stop (a reservoir runs empty), as in the
        real tank. For the plant; the controller's model leaves it out and keeps |τ| ≤ τ_max instead.
    """

    def __init__(self, model: ShipModel, kind: str, *, utank: UTank | None = None, tank: IdealTank | None = None,
                 speed: SpeedActuator | None = None, heading: HeadingActuator | None = None,
                 end_stop: bool = False):
        if kind not in KINDS:
            raise ConditionError(f"unknown actuator {kind!r}; choose one of {', '.join(KINDS)}")
        self.model = model
        self.kind = kind
        self.actuator = ACTUATOR_KINDS[kind]
        w0 = model.roll_natural_frequency()
        spec = dict(getattr(getattr(model, "source", None), "actuators", None) or {})
        self.actuator_notes = tuple(spec.get("notes", ()))
        self.utank = utank or default_utank(w0, **spec.get("utank", {}))
        rise = spec.get("tank_rise_time")
        self.tank = tank or IdealTank(self.utank.max_moment, np.pi / self.utank.omega_t if rise is None else rise)
        self.speed = speed or SpeedActuator(**spec.get("speed", {}))
        self.heading = heading or HeadingActuator(**spec.get("heading", {}))
        self.end_stop = bool(end_stop)
        self.has_U = self.actuator.speed
        self.has_chi = self.actuator.heading
        self.fixed_coefficients = not self.actuator.guided
        extra, inputs = self.actuator.states, self.actuator.inputs
        self.state_labels = (*STATE_LABELS, *(n for n, _ in extra))
        self.state_units = (*STATE_UNITS, *(u for _, u in extra))
        self.input_labels = tuple(n for n, _ in inputs)
        self.input_units = tuple(u for _, u in inputs)
        self.nx, self.nu = len(self.state_labels), len(self.input_labels)
        nc = len(COEFFICIENT_NAMES)
        self.np = nc + 2 if self.fixed_coefficients else nc + 4
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        p = ca.SX.sym("p", self.np)
        self.xdot_expr = self.rhs(x, u, p)
        self.f = ca.Function("f", [x, u, p], [self.xdot_expr], ["x", "u", "p"], ["xdot"])
        self._x, self._u, self._p = x, u, p
        self._steps: dict = {}

    def jacobians(self, x, u, p) -> tuple[np.ndarray, np.ndarray]:
        """(∂ẋ/∂x, ∂ẋ/∂u) of the right-hand side at (x, u, p) [SI] (the function is built once)."""
        if "jac" not in self._steps:
            self._steps["jac"] = ca.Function("jacobians", [self._x, self._u, self._p],
                                             [ca.jacobian(self.xdot_expr, self._x),
                                              ca.jacobian(self.xdot_expr, self._u)])
        A, B = self._steps["jac"](x, u, p)
        return np.array(A), np.array(B)

    def hardware_summary(self) -> dict:
        """The actuator hardware of this run for its summary [SI]: the speed and heading ranges, the tank's largest
        moment and size, and the notes that state where each came from (the ship.toml or a scaled default)."""
        s, h, t = self.speed, self.heading, self.utank
        used = (("U-tank",) if self.actuator.tank else ()) + (("speed actuator",) if self.has_U else ()) + \
            (("heading actuator",) if self.has_chi else ())
        out = {"kind": self.kind, "notes": [n for n in self.actuator_notes if n.startswith(used)]}
        if self.actuator.tank:
            out["tank"] = {"max_moment_N_m": self.tank.max_moment, "rise_time_s": self.tank.rise_time,
                           "reservoir_spacing_m": t.W, "reservoir_width_m": t.w_r, "length_m": t.x_t,
                           "fluid_height_m": t.h_r, "duct_height_m": t.h_d, "fluid_mass_kg": t.fluid_mass,
                           "tank_angle_max_deg": float(np.degrees(t.tau_max)), "omega_t_rad_s": t.omega_t}
        if self.has_U:
            out["speed"] = {"U_min_m_s": s.U_min, "U_max_m_s": s.U_max, "order_min_m_s": s.U_order_min,
                            "order_max_m_s": s.order_range[1], "a_acc_m_s2": s.a_acc, "a_dec_m_s2": s.a_dec,
                            "T_U_s": s.T_U}
        if self.has_chi:
            out["heading"] = {"r_max_rad_s": h.r_max, "T_N_s": h.T_N, "delta_max_deg": float(np.degrees(h.delta_max)),
                              "dchi_max_deg": float(np.degrees(h.dchi_max))}
        if not self.actuator_notes and used:
            out["notes"].append("actuators: the paper ship's (prctl.plant.actuators defaults; the model states none)")
        return out

    def actuators(self) -> dict:
        """The actuator objects, to build a twin (plant or controller model) with the same hardware."""
        return {"utank": self.utank, "tank": self.tank, "speed": self.speed, "heading": self.heading}

    def index(self, name: str) -> int:
        return self.state_labels.index(name)

    # ------------------------------------------------------------------ dynamics
    def rhs(self, x, u, p):
        """ẋ of the ship with its actuator for symbolic (x, u, p); p as :meth:`parameters` gives it."""
        m = self.model
        nc = len(COEFFICIENT_NAMES)
        if self.fixed_coefficients:
            c, A_w, w_e = p[:nc], p[nc], p[nc + 1]
        else:  # p = [ω-part of the coefficients (29), ω, A_w, U, χ]
            omega, A_w = p[nc], p[nc + 1]
            U = x[self.index("U")] if self.has_U else p[nc + 2]
            chi = x[self.index("chi")] if self.has_chi else p[nc + 3]
            w_e = ca.fabs(omega - omega**2 * U * ca.cos(chi) / G)
            c = m.coefficients.casadi_at_speed(p[:nc], omega, ca.fabs(U * ca.cos(chi)))
        w = m.wave_signals_expr(ca.cos(x[6]), ca.sin(x[6]), m.scale_coefficients(c), A_w)
        return self.rhs_signals(x, u, c, w, w_e)

    def rhs_signals(self, x, u, c, w, psi_rate):
        """ẋ for the nine wave signals ``w`` of any sea (:meth:`ShipModel.wave_signals_expr`, summed over the
        components, from the scaled coefficients), radiation coefficients ``c`` and ψ̇ = ``psi_rate``; the
        regular wave of :meth:`rhs` is the one-component case."""
        m = self.model
        xs = x[:7]
        if self.actuator.u_tank:
            t = self.utank
            tau, taud = x[7], x[8]
            cs = m.scale_coefficients(c)
            F = m.force_from_signals(xs[0:6], cs, w)
            M = m.mass_matrix(cs)
            # roll + tank 2x2 block: [I44 a_4t; a_t4 a_tt] [phi''; tau''] = rhs
            I44 = M[1, 1]
            r1 = F[1] - t.c_t4 * tau
            r2 = -t.b_tt * taud - t.c_tt * tau - t.c_t4 * xs[1] + u[0]
            if self.end_stop:  # the fluid meets the reservoir end: stiff spring + damper beyond tau_stop
                k_s = 100.0 * t.c_tt
                d_s = 2.0 * np.sqrt(k_s * t.a_tt)
                pen = ca.fmax(tau - t.tau_stop, 0) + ca.fmin(tau + t.tau_stop, 0)
                r2 = r2 - k_s * pen - d_s * taud * ca.if_else(pen != 0, 1, 0)
            det = I44 * t.a_tt - t.a_t4 * t.a_t4
            phdd = (t.a_tt * r1 - t.a_t4 * r2) / det
            taudd = (-t.a_t4 * r1 + I44 * r2) / det
            base = m.sea_rhs_expr(xs[0:6], ca.DM.zeros(1), c, w)
            return ca.vertcat(base[0:4], phdd, base[5], psi_rate, taud, taudd)
        K = u[0] if self.actuator.roll_moment else 0.0
        base = ca.vertcat(m.sea_rhs_expr(xs[0:6], ca.vertcat(K), c, w), psi_rate)
        extra = []
        if self.has_U:
            s = self.speed
            U = x[self.index("U")]
            Uc = u[self.input_labels.index("U_c")]
            extra.append(ca.fmin(ca.fmax((Uc - U) / s.T_U, -s.a_dec), s.a_acc))
        if self.has_chi:
            h = self.heading
            r = x[self.index("r")]
            delta = u[self.input_labels.index("delta")]
            extra += [r, (h.K_N * delta - r) / h.T_N]
        return ca.vertcat(base, *extra)

    # ------------------------------------------------------------------ helpers
    def parameters(self, cond: Condition, *, extrapolate: bool = False) -> np.ndarray:
        """Numeric p for a condition (the condition's U and χ are the ordered / fixed values)."""
        if self.fixed_coefficients:
            p, _ = self.model.parameters(cond, extrapolate=extrapolate)
            return p
        self.model.coefficients.check(cond.omega, cond.U, extrapolate=extrapolate)
        cw = self.model.coefficients.omega_part(cond.omega)
        return np.concatenate([cw, [cond.omega, cond.A_w, cond.U, cond.chi]])

    def initial_state(self, cond: Condition) -> np.ndarray:
        x0 = np.zeros(self.nx)
        x0[:7] = cond.initial_state()
        if self.has_U:
            x0[self.index("U")] = cond.U
        if self.has_chi:
            x0[self.index("chi")] = cond.chi
        return x0

    def idle_input(self, cond: Condition) -> np.ndarray:
        """The input of an inactive controller: no tank force, hold the ordered speed, rudder amidships."""
        u = np.zeros(self.nu)
        if self.has_U:
            u[self.input_labels.index("U_c")] = cond.U
        return u

    def input_bounds(self) -> InputBounds:
        lo, hi, rate = [], [], []
        for name in self.input_labels:
            if name == "K_u":
                lo.append(-self.tank.max_moment)
                hi.append(self.tank.max_moment)
                rate.append(self.tank.rate_max)
            elif name == "u_pump":
                lo.append(-self.utank.u_max)
                hi.append(self.utank.u_max)
                rate.append(self.utank.u_rate_max)
            elif name == "U_c":  # the engine order within the ship's range: no astern, none above U_max
                lo_o, hi_o = self.speed.order_range
                lo.append(lo_o)
                hi.append(hi_o)
                rate.append(np.inf)
            elif name == "delta":
                h = self.heading
                lo.append(-h.delta_max)
                hi.append(h.delta_max)
                rate.append(h.delta_rate_max)
        return InputBounds(np.array(lo), np.array(hi), np.array(rate))

    def input_scale(self) -> np.ndarray:
        """Typical size of each input, for cost scaling."""
        s = []
        for name in self.input_labels:
            s.append({"K_u": self.tank.max_moment, "u_pump": self.utank.u_max, "U_c": 1.0,
                      "delta": self.heading.delta_max}[name])
        return np.array(s)

    def step_function(self, Ts: float, h: float = 1.0, *, compiled: bool = True, substeps: bool = False
                      ) -> ca.Function:
        """F(x, u, p) = x(t + Ts) by RK4 with ``Ts/h`` substeps (ZOH input); with ``substeps=True`` a
        second output holds the states after each substep (nx × Ts/h), for path constraints."""
        key = (float(Ts), float(h), compiled, substeps)
        if key not in self._steps:
            n = int(round(Ts / h))
            if n < 1 or abs(n * h - Ts) > 1e-9:
                raise ConditionError(f"the sample time Ts={Ts} s must be a whole number of RK4 steps h={h} s")
            step = rk4_step(self.f, h)
            x, u, p = ca.SX.sym("x", self.nx), ca.SX.sym("u", self.nu), ca.SX.sym("p", self.np)
            xk, xs = x, []
            for _ in range(n):
                xk = step(xk, u, p)
                xs.append(xk)
            outs = [xk, ca.horzcat(*xs)] if substeps else [xk]
            self._steps[key] = jit_function("plant_step", [x, u, p], outs, compiled=compiled)
        return self._steps[key]

    def effective_speed_range_ok(self, U: float, chi: float) -> bool:
        r = self.model.coefficients.range
        return r.U_min - 1e-9 <= abs(U * np.cos(chi)) <= r.U_max + 1e-9
