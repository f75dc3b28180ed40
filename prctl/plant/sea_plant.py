"""The plant of a closed loop in a sea of components (JONSWAP, Pierson-Moskowitz or given components).

The ship with its actuator (:class:`~prctl.plant.actuated_ship.ControlledShip`, the same dynamics as in regular
waves) driven by the nine wave signals of eq. (2) summed over the sea's components (:mod:`prctl.seas.spectra`,
:mod:`prctl.simulation.sea_runs`): component i's hull-wave coefficients are those of (ω_i, U) and its phase is

    ψ_i(t) = ε_i + ω_i t + (ω_i² / g) s(t),     s(t) = ∫ U dt  (head seas, eq. (7)),

so a speed change shifts every component's encounter frequency as it does at sea; added mass and damping
are taken at the sea's peak (ω_p, U) as in :mod:`prctl.simulation.sea_runs`. The state is the ship's (with ψ the
peak's phase, bookkeeping only) followed by the time t [s] and the distance run s [m]. Heading changes are
refused: the model's hull-wave terms are for head seas.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from prctl.errors import ConditionError
from prctl.model.coefficients import COEFFICIENT_NAMES
from prctl.model.third_order import Condition
from prctl.plant.actuated_ship import ControlledShip
from prctl.seas.spectra import Sea
from prctl.seas.waves import HEAD_SEAS, G
from prctl.simulation.integrators import jit_function, rk4_step

__all__ = ["SeaPlant", "sea_condition"]


def sea_condition(sea: Sea, U: float, *, chi: float = HEAD_SEAS, phi0: float = 0.0, z0: float = 0.0,
                  label: str = "") -> Condition:
    """The nominal condition of a run in ``sea``: the peak frequency and the significant amplitude Hs/2 (what a
    ship's sea-state estimate would give), the ordered speed and heading, the initial roll and heave."""
    return Condition(omega=sea.omega_peak, U=U, A_w=sea.significant_height / 2, chi=chi, z0=z0, phi0=phi0,
                     label=label)


class SeaPlant:
    """A :class:`ControlledShip` in ``sea``; the interface of a closed loop's plant (:func:`run_closed_loop`).

    Parameters
    ----------
    ship : ControlledShip
        The true ship with its actuator (``tank``, ``utank``, ``speed`` or ``none``).
    sea : Sea
    """

    def __init__(self, ship: ControlledShip, sea: Sea):
        if ship.has_chi:
            raise ConditionError(f"actuator {ship.kind!r} changes heading; the model's hull-wave terms are for "
                                 "head seas, so a heading change in a sea is not modelled")
        self.ship, self.sea = ship, sea
        self.model = ship.model
        self.kind, self.actuator = ship.kind, ship.actuator
        self.has_U, self.has_chi = ship.has_U, False
        self.utank = ship.utank
        self.state_labels = (*ship.state_labels, "t", "s")
        self.state_units = (*ship.state_units, "s", "m")
        self.input_labels, self.input_units = ship.input_labels, ship.input_units
        self.nx, self.nu = ship.nx + 2, ship.nu
        n = sea.n_components
        nc = len(COEFFICIENT_NAMES)
        coef = self.model.coefficients
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        # p = [U_order, ω_peak, ω-part at the peak (nc), ω-parts of the components (nc × n), ω (n), A (n), ε (n)]
        p = ca.SX.sym("p", 2 + nc * (n + 1) + 3 * n)
        self.np = p.numel()
        U = x[ship.index("U")] if self.has_U else p[0]
        t, s = x[ship.nx], x[ship.nx + 1]
        cw_p = p[2:2 + nc]
        o = 2 + nc * (n + 1)
        om, A, eps = p[o:o + n], p[o + n:o + 2 * n], p[o + 2 * n:o + 3 * n]
        Ueff = ca.fabs(U)
        m = self.model
        c_rad = coef.casadi_at_speed(cw_p, p[1], Ueff)
        w = 0
        for i in range(n):
            ci = coef.casadi_at_speed(p[2 + nc * (i + 1):2 + nc * (i + 2)], om[i], Ueff)
            psi = eps[i] + om[i] * t + om[i] ** 2 / G * s
            w = w + m.wave_signals_expr(ca.cos(psi), ca.sin(psi), m.scale_coefficients(ci), A[i])
        we_p = p[1] + p[1] ** 2 * U / G
        xdot = ca.vertcat(ship.rhs_signals(x[:ship.nx], u, c_rad, w, we_p), 1.0, U)
        self.f = ca.Function("f_sea", [x, u, p], [xdot], ["x", "u", "p"], ["xdot"])
        self._steps: dict = {}

    def index(self, name: str) -> int:
        return self.state_labels.index(name)

    def actuators(self) -> dict:
        return self.ship.actuators()

    def parameters(self, cond: Condition, *, extrapolate: bool = False) -> np.ndarray:
        """p for the ordered speed and heading of ``cond``, whose wave must be this sea's nominal one
        (:func:`sea_condition`): a condition naming another wave is an error, not ignored."""
        sea = self.sea
        nom = sea_condition(sea, cond.U, chi=cond.chi)
        if abs(cond.omega - nom.omega) > 1e-12 or abs(cond.A_w - nom.A_w) > 1e-12:
            raise ConditionError(f"the condition's wave (omega {cond.omega:g} rad/s, A_w {cond.A_w:g} m) is not "
                                 f"this sea's nominal one (peak {nom.omega:g} rad/s, Hs/2 {nom.A_w:g} m)")
        if abs(cond.chi - HEAD_SEAS) > 1e-12:
            raise ConditionError("a sea plant is for head seas (chi = 180 deg)")
        coef = self.model.coefficients
        coef.check_speed(cond.U, extrapolate=True)
        cw = [coef.omega_part(sea.omega_peak)] + [coef.omega_part(w) for w in sea.omega]
        return np.concatenate([[cond.U, sea.omega_peak], *cw, sea.omega, sea.amplitude, sea.phase])

    def initial_state(self, cond: Condition) -> np.ndarray:
        return np.concatenate([self.ship.initial_state(cond), [0.0, 0.0]])

    def idle_input(self, cond: Condition) -> np.ndarray:
        return self.ship.idle_input(cond)

    def input_bounds(self):
        return self.ship.input_bounds()

    def input_scale(self) -> np.ndarray:
        return self.ship.input_scale()

    @property
    def extrapolated(self) -> bool:
        """A component outside the coefficient tables' band (its coefficients clamped)."""
        r = self.model.coefficients.range
        return bool(self.sea.extrapolated or np.any((self.sea.omega < r.omega_min - 1e-12)
                                                    | (self.sea.omega > r.omega_max + 1e-12)))

    def effective_speed_range_ok(self, U: float, chi: float) -> bool:
        return self.ship.effective_speed_range_ok(U, chi)

    def step_function(self, Ts: float, h: float = 0.25, *, compiled: bool = True) -> ca.Function:
        """F(x, u, p) = x(t + Ts) by RK4 with ``Ts/h`` substeps (input held)."""
        key = (float(Ts), float(h), compiled)
        if key not in self._steps:
            n = int(round(Ts / h))
            if n < 1 or abs(n * h - Ts) > 1e-9:
                raise ConditionError(f"the sample time Ts={Ts} s must be a whole number of RK4 steps h={h} s")
            step = rk4_step(self.f, h, "sea_rk4")
            X = ca.MX.sym("x", self.nx)
            Uu = ca.MX.sym("u", self.nu)
            P = ca.MX.sym("p", self.np)
            xk = X
            for _ in range(n):
                xk = step(xk, Uu, P)
            self._steps[key] = jit_function(f"sea_plant_step_{self.kind}_{self.sea.n_components}", [X, Uu, P], [xk],
                                            compiled=compiled)
        return self._steps[key]
