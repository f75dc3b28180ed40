"""The controlled ship: the prctl model with an actuator, as one CasADi expression ẋ = f(x, u, p).

The same Function is the plant (simulated with fixed-step RK4 between control samples) and the NMPC's
prediction model.

| kind | extra states | inputs | parameters p |
|---|---|---|---|
| none, tank | — | K_u [N m] roll moment | [coefficients(29), A_w, ω_e] |
| utank | τ, τ' [rad, rad/s] | u_p [N m] pump | same |
| speed | U [m/s] | U_c [m/s] | [c_ω(29), ω, A_w, U_ord, χ] |
| heading | χ [rad] | χ_c [rad] | [c_ω(29), ω, A_w, U, χ_ord] |
| speed+heading | U, χ | U_c, χ_c | [c_ω(29), ω, A_w, U_ord, χ_ord] |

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
from prctl.integrators import jit_function, rk4_step
from prctl.interp import COEFFICIENT_NAMES
from prctl.model import STATE_LABELS, STATE_UNITS, Condition, ShipModel
from prctl.waves import G

from .actuators import HeadingActuator, IdealTank, SpeedActuator, UTank, default_utank

__all__ = ["ControlledShip", "KINDS"]

KINDS = ("none", "tank", "utank", "speed", "heading", "speed+heading")
_U, _CHI = ("U", "m/s"), ("chi", "rad")
#: kind -> (extra states, inputs), each as (name, unit)
_LAYOUT = {
    "none": ((), (("K_u", "N m"),)),
    "tank": ((), (("K_u", "N m"),)),
    "utank": ((("tau", "rad"), ("tau_dot", "rad/s")), (("u_pump", "N m"),)),
    "speed": ((_U,), (("U_c", "m/s"),)),
    "heading": ((_CHI,), (("chi_c", "rad"),)),
    "speed+heading": ((_U, _CHI), (("U_c", "m/s"), ("chi_c", "rad"))),
}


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
    kind : str
        One of :data:`KINDS`.
    utank, tank, speed, heading : actuator parameters (defaults sized for this ship, see
        :mod:`prctl.mpc.actuators`).
    """

    def __init__(self, model: ShipModel, kind: str, *, utank: UTank | None = None, tank: IdealTank | None = None,
                 speed: SpeedActuator | None = None, heading: HeadingActuator | None = None):
        if kind not in KINDS:
            raise ConditionError(f"unknown actuator {kind!r}; choose one of {', '.join(KINDS)}")
        self.model = model
        self.kind = kind
        w0 = model.roll_natural_frequency()
        self.utank = utank or default_utank(w0)
        self.tank = tank or IdealTank(self.utank.max_moment, self.utank.rise_time)
        self.speed = speed or SpeedActuator()
        self.heading = heading or HeadingActuator()
        self.has_U = "speed" in kind
        self.has_chi = "heading" in kind
        self.fixed_coefficients = not (self.has_U or self.has_chi)
        extra, inputs = _LAYOUT[kind]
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
        self.xdot_expr = self._rhs(x, u, p)
        self.f = ca.Function("f", [x, u, p], [self.xdot_expr], ["x", "u", "p"], ["xdot"])
        self._x, self._u, self._p = x, u, p
        self._steps: dict = {}

    # ------------------------------------------------------------------ dynamics
    def _rhs(self, x, u, p):
        m = self.model
        nc = len(COEFFICIENT_NAMES)
        if self.fixed_coefficients:
            c, A_w, w_e = p[:nc], p[nc], p[nc + 1]
        else:  # p = [ω-part of the coefficients (29), ω, A_w, U, χ]
            omega, A_w = p[nc], p[nc + 1]
            U = x[self.state_labels.index("U")] if self.has_U else p[nc + 2]
            chi = x[self.state_labels.index("chi")] if self.has_chi else p[nc + 3]
            w_e = ca.fabs(omega - omega**2 * U * ca.cos(chi) / G)
            c = p[:nc] + m.coefficients.casadi_U_part(ca.fabs(U * ca.cos(chi)), clamp=True)
        xs = x[:7]
        if self.kind == "utank":
            t = self.utank
            tau, taud = x[7], x[8]
            F = m.force_expr(xs, c, A_w)
            M = m.mass_matrix(c)
            # roll + tank 2x2 block: [I44 a_4t; a_t4 a_tt] [phi''; tau''] = rhs
            I44 = M[1, 1]
            r1 = F[1] - t.c_t4 * tau
            r2 = -t.b_tt * taud - t.c_tt * tau - t.c_t4 * xs[1] + u[0]
            det = I44 * t.a_tt - t.a_t4 * t.a_t4
            phdd = (t.a_tt * r1 - t.a_t4 * r2) / det
            taudd = (-t.a_t4 * r1 + I44 * r2) / det
            base = m.rhs_expr(xs, ca.DM.zeros(1), c, A_w, w_e)
            return ca.vertcat(base[0:4], phdd, base[5], base[6], taud, taudd)
        K = u[0] if self.kind in ("none", "tank") else 0.0
        base = m.rhs_expr(xs, ca.vertcat(K), c, A_w, w_e)
        extra = []
        if self.has_U:
            s = self.speed
            U = x[self.state_labels.index("U")]
            Uc = u[self.input_labels.index("U_c")]
            extra.append(ca.fmin(ca.fmax((Uc - U) / s.T_U, -s.a_max), s.a_max))
        if self.has_chi:
            h = self.heading
            chi = x[self.state_labels.index("chi")]
            chic = u[self.input_labels.index("chi_c")]
            extra.append(ca.fmin(ca.fmax((chic - chi) / h.T_chi, -h.r_max), h.r_max))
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
            x0[self.state_labels.index("U")] = cond.U
        if self.has_chi:
            x0[self.state_labels.index("chi")] = cond.chi
        return x0

    def idle_input(self, x: np.ndarray, cond: Condition) -> np.ndarray:
        """The input of an inactive controller: no tank force, hold the ordered speed and heading."""
        u = np.zeros(self.nu)
        if self.has_U:
            u[self.input_labels.index("U_c")] = cond.U
        if self.has_chi:
            u[self.input_labels.index("chi_c")] = cond.chi
        return u

    def input_bounds(self, cond: Condition) -> InputBounds:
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
            elif name == "U_c":
                s = self.speed
                lo.append(s.U_min - s.a_max * s.T_U)
                hi.append(s.U_max + s.a_max * s.T_U)
                rate.append(np.inf)
            elif name == "chi_c":
                h = self.heading
                lo.append(cond.chi - h.dchi_max - h.r_max * h.T_chi)
                hi.append(cond.chi + h.dchi_max + h.r_max * h.T_chi)
                rate.append(np.inf)
        return InputBounds(np.array(lo), np.array(hi), np.array(rate))

    def input_scale(self) -> np.ndarray:
        """Typical size of each input, for cost scaling."""
        s = []
        for name in self.input_labels:
            s.append({"K_u": self.tank.max_moment, "u_pump": self.utank.u_max, "U_c": 1.0,
                      "chi_c": np.radians(10.0)}[name])
        return np.array(s)

    def step_function(self, Ts: float, h: float = 1.0, *, compiled: bool = True) -> ca.Function:
        """F(x, u, p) = x(t + Ts) by RK4 with ``Ts/h`` substeps (ZOH input)."""
        key = (float(Ts), float(h), compiled)
        if key not in self._steps:
            n = int(round(Ts / h))
            if n < 1 or abs(n * h - Ts) > 1e-9:
                raise ConditionError(f"the sample time Ts={Ts} s must be a whole number of RK4 steps h={h} s")
            step = rk4_step(self.f, h)
            x, u, p = ca.SX.sym("x", self.nx), ca.SX.sym("u", self.nu), ca.SX.sym("p", self.np)
            xk = x
            for _ in range(n):
                xk = step(xk, u, p)
            self._steps[key] = jit_function("plant_step", [x, u, p], [xk], compiled=compiled)
        return self._steps[key]

    def effective_speed_range_ok(self, U: float, chi: float) -> bool:
        r = self.model.coefficients.range
        return r.U_min - 1e-9 <= abs(U * np.cos(chi)) <= r.U_max + 1e-9
