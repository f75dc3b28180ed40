"""The 3-DOF (heave-roll-pitch) 3rd-order nonlinear container-ship model, built symbolically in CasADi.

Equation of motion, eq. (2) of Holden et al. (2007)::

    (M + A) s̈ + B(φ̇) ṡ + c_res(s, ζ) = c_ext(ζ) + τ_u,      s = [z, φ, θ]

with M of eq. (3), A and B of eqs. (4)-(6), c_res the sum of eqs. (31)-(35) and c_ext of eqs. (20)-(21).
The state is x = [z, φ, θ, ż, φ̇, θ̇, ψ] with ψ the encounter wave phase, ψ̇ = ω_e, so that
cos(ω_e t) = cos ψ; the input u = [K_u] is an external roll moment [N m] (an anti-roll tank; zero by
default). One SX expression gives the simulator, its Jacobians and the NMPC's prediction model.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from prctl._runtime.cache import FunctionCache
from prctl.errors import ConditionError, finite_number
from prctl.model.coefficients import COEFFICIENT_NAMES, CoefficientModel
from prctl.model.tables import Experiment, ShipData, load_ship_data
from prctl.seas.waves import HEAD_SEAS, encounter_frequency

__all__ = ["ShipModel", "ModelSource", "Condition", "STATE_LABELS", "STATE_UNITS", "N_STATES", "N_INPUTS",
           "WAVE_SIGNALS"]

STATE_LABELS = ("z", "phi", "theta", "z_dot", "phi_dot", "theta_dot", "psi")
STATE_UNITS = ("m", "rad", "rad", "m/s", "rad/s", "rad/s", "rad")
N_STATES = 7
N_INPUTS = 1
#: Parameter vector p = [coefficients (COEFFICIENT_NAMES), A_w, omega_e]
PARAMETER_LABELS = (*COEFFICIENT_NAMES, "A_w", "omega_e")
#: The wave-linear terms as time signals: coefficients of z, θ, φ² and the excitation in heave; of φ in roll;
#: of z, θ, φ² and the excitation in pitch (:meth:`ShipModel.wave_signals_expr`).
WAVE_SIGNALS = ("Z_z", "Z_th", "Z_phph", "Z_ext", "K_ph", "M_z", "M_th", "M_phph", "M_ext")


@dataclass(kw_only=True, frozen=True)
class Condition:
    """A sea state and ship speed (regular waves).

    Attributes
    ----------
    omega : float
        Wave frequency [rad/s], > 0.
    U : float
        Ship speed [m/s], >= 0.
    A_w : float
        Wave amplitude [m], >= 0.
    chi : float
        Wave heading [rad]; π = head seas (the model's hull-wave terms are for head seas).
    z0, phi0 : float
        Initial heave [m] and roll [rad]; other initial states zero.
    label : str
        Free text (e.g. the experiment id).
    """

    omega: float
    U: float
    A_w: float
    chi: float = HEAD_SEAS
    z0: float = 0.0
    phi0: float = 0.0
    label: str = ""
    extras: dict = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self):
        for n in ("omega", "U", "A_w", "chi", "z0", "phi0"):
            object.__setattr__(self, n, finite_number(n, getattr(self, n)))
        if self.omega <= 0:
            raise ConditionError(f"wave frequency omega must be positive, got {self.omega} rad/s")
        if self.U < 0:
            raise ConditionError(f"ship speed U must be non-negative, got {self.U} m/s")
        if self.A_w < 0:
            raise ConditionError(f"wave amplitude A_w must be non-negative, got {self.A_w} m")

    @property
    def omega_e(self) -> float:
        """Encounter frequency [rad/s]."""
        return float(encounter_frequency(self.omega, self.U, self.chi))

    @classmethod
    def from_experiment(cls, e: Experiment) -> Condition:
        return cls(omega=e.omega, U=e.U, A_w=e.A_w, z0=e.z0, phi0=e.phi0, label=str(e.exp))

    def initial_state(self) -> np.ndarray:
        x0 = np.zeros(N_STATES)
        x0[0], x0[1] = self.z0, self.phi0
        return x0


@dataclass(kw_only=True, frozen=True)
class ModelSource:
    """Everything the model takes from a ship: the coefficient source and the constant coefficients.

    Attributes
    ----------
    ship : str
        The ship's name (every result names it).
    coefficients : CoefficientModel
        Condition-dependent coefficients in (ω, U) (the coefficient-source interface).
    rigid : mapping
        ``m`` [kg], ``I_x``, ``I_y`` [kg m²] (Table 9).
    restoring : mapping
        Body-motion restoring coefficients of eqs. (31)-(34) (Table 12; absent terms are zero).
    experiments : tuple
        Tank experiments of this ship (Tables 6-8; the paper ship only).
    data : ShipData or None
        The paper's tables when the source is the paper.
    notes : tuple of str
        What every result of this ship must state (e.g. sides extended, damping not from a BEM).
    damping : mapping
        Which roll damping the model uses (every summary states it): ``method`` (``"tables"`` for the paper's,
        ``"ikeda"``, ``"measured"`` or ``"values"`` for a hull ship), ``source``, ``outside_limits`` (Ikeda's
        violated applicability limits) and ``accepted`` (the ship.toml's reason for using them anyway, or None).
    actuators : mapping
        The ship's actuators (:func:`prctl.plant.actuators.actuator_spec`: speed, heading and U-tank parameters with the
        notes that state their defaults); empty: the paper ship's (the classes' defaults).
    """

    ship: str
    coefficients: CoefficientModel
    rigid: dict
    restoring: dict
    experiments: tuple = ()
    data: ShipData | None = None
    notes: tuple = ()
    damping: dict = field(default_factory=dict)
    actuators: dict = field(default_factory=dict)

    @classmethod
    def paper(cls, data: ShipData | None = None, name: str = "container-2007") -> ModelSource:
        data = data if data is not None else load_ship_data()
        return cls(ship=name, coefficients=CoefficientModel(data), rigid=dict(data.rigid),
                   restoring=dict(data.restoring), experiments=tuple(data.experiments), data=data,
                   damping=dict(PAPER_DAMPING))


#: the paper ship's roll damping (every result of it states it)
PAPER_DAMPING = {"method": "tables", "source": "the paper's Tables 10-11 (B44 linear and B44q quadratic roll "
                                               "damping of Holden et al. 2007, fitted to its tank tests)",
                 "outside_limits": [], "accepted": None}


def damping_of(model) -> dict:
    """Which roll damping ``model`` uses (:attr:`ModelSource.damping`; any model family with a ``source`` or a
    ``damping`` attribute), for summaries; ``{"method": "unknown"}`` when the model does not say."""
    d = getattr(model, "damping", None)
    if d is None:
        d = getattr(getattr(model, "source", None), "damping", None)
    return dict(d) if d else {"method": "unknown"}


def damping_line(damping: dict) -> str:
    """One line for stdout: which roll damping a result used (:func:`damping_of`)."""
    m = damping.get("method", "unknown")
    what = {"tables": "the paper's tables", "ikeda": "Ikeda's simplified method (computed, not measured)",
            "measured": "measured values from ship.toml", "values": "values from ship.toml"}.get(m, "not stated")
    line = f"roll damping: {what}"
    if damping.get("outside_limits"):
        line += f", OUTSIDE its limits ({'; '.join(damping['outside_limits'])})"
    elif m == "ikeda":
        line += ", inside its limits"
    if damping.get("accepted"):
        line += f", accepted in ship.toml: {damping['accepted']}"
    if "zeta_eq_min" in damping:
        line += (f"; lowest equivalent damping ratio {100 * damping['zeta_eq_min']:.2f} % at "
                 f"{damping['zeta_eq_at_deg']:g} deg (U = {damping['zeta_eq_min_U_m_s']:g} m/s)")
    return line + f" [{damping.get('source', '')}]" if damping.get("source") else line


#: restoring coefficients of eq. (34) that the paper's Table 12 does not list (zero for the paper's ship)
OPTIONAL_RESTORING = ("Z_zzz", "Z_zzth", "Z_ththz", "M_zzz", "M_zzth", "M_ththz", "K_zphth")


class ShipModel:
    """A ship as a CasADi model (default: the container ship of Holden et al. 2007).

    Parameters
    ----------
    data : ShipData, optional
        The paper's tables (default: those shipped in ``prctl.data``).
    source : ModelSource, optional
        Any ship's coefficients (a hull ship: :func:`prctl.hull.load_model`); overrides ``data``.

    Attributes
    ----------
    f : casadi.Function
        ``f(x, u, p) -> ẋ`` with p = [coefficients, A_w, ω_e] (:data:`PARAMETER_LABELS`).
    jac_x, jac_u : casadi.Function
        Jacobians ∂f/∂x and ∂f/∂u, same arguments.
    coefficients : CoefficientModel
        Interpolation of the condition-dependent coefficients in (ω, U).
    """

    family = "3rd-order"
    state_labels = STATE_LABELS
    state_units = STATE_UNITS
    n_states = N_STATES
    input_labels = ("K_u",)
    input_units = ("N m",)

    def __init__(self, data: ShipData | None = None, *, source: ModelSource | None = None,
                 coefficient_factors: dict | None = None, restoring_factors: dict | None = None):
        self.source = source if source is not None else ModelSource.paper(data)
        self.data = self.source.data
        self.ship = self.source.ship
        self.coefficients = self.source.coefficients
        self.rigid = dict(self.source.rigid)
        self.restoring = {k: 0.0 for k in OPTIONAL_RESTORING} | dict(self.source.restoring)
        bad = set(coefficient_factors or {}) - set(COEFFICIENT_NAMES) | set(restoring_factors or {}) - set(
            self.restoring)
        if bad:
            raise ConditionError(f"unknown coefficients to scale: {', '.join(sorted(bad))}")
        #: multiplicative factors on the condition coefficients (a perturbed 'true' ship; 1 = the paper's)
        self.coefficient_factors = np.array([(coefficient_factors or {}).get(n, 1.0) for n in COEFFICIENT_NAMES])
        self.restoring_factors = dict(restoring_factors or {})
        for k, v in self.restoring_factors.items():
            self.restoring[k] = self.restoring[k] * float(v)
        x = ca.SX.sym("x", N_STATES)
        u = ca.SX.sym("u", N_INPUTS)
        p = ca.SX.sym("p", len(PARAMETER_LABELS))
        nc = len(COEFFICIENT_NAMES)
        xdot = self.rhs_expr(x, u, p[:nc], p[nc], p[nc + 1])
        self.f = ca.Function("f", [x, u, p], [xdot], ["x", "u", "p"], ["xdot"])
        self.jac_x = ca.Function("jac_x", [x, u, p], [ca.jacobian(xdot, x)], ["x", "u", "p"], ["A"])
        self.jac_u = ca.Function("jac_u", [x, u, p], [ca.jacobian(xdot, u)], ["x", "u", "p"], ["B"])
        #: Functions built for this model (simulator batches, period maps, ...), shared by all users
        self.functions = FunctionCache()

    # ------------------------------------------------------------------ symbolic pieces
    def mass_matrix(self, c) -> ca.SX:
        """Generalized mass M + A of eqs. (3)-(4) from the coefficient vector ``c``."""
        k = {n: c[i] for i, n in enumerate(COEFFICIENT_NAMES)}
        r = self.rigid
        return ca.vertcat(
            ca.horzcat(r["m"] + k["A33"], 0, k["A35"]),
            ca.horzcat(0, r["I_x"] + k["A44"], 0),
            ca.horzcat(k["A53"], 0, r["I_y"] + k["A55"]),
        )

    def wave_signals_expr(self, cs, sn, c, A_w):
        """The wave-linear terms of eqs. (20)-(21) and (33), (35), (27) as nine signals [:data:`WAVE_SIGNALS`].

        For a regular wave of amplitude ``A_w`` and encounter phase ψ (``cs`` = cos ψ, ``sn`` = sin ψ)::

            w = A_w (a cos ψ + b sin ψ)

        with (a, b) the hull-wave coefficient pair of Tables 13-15 (restoring terms, entering with a minus
        sign) or (F_re, −F_im) of Table 16 (the excitation F_i A_w cos(ψ + α_i)). Every term is linear in the
        wave, so a sea of components is the sum of these signals over its components, each with its own
        coefficients (:mod:`prctl.seas.spectra`).
        """
        k = {n: c[i] for i, n in enumerate(COEFFICIENT_NAMES)}

        def pair(a, b):
            return A_w * (k[a] * cs + k[b] * sn)

        return ca.vertcat(
            pair("Z_wz_c", "Z_wz_s"), pair("Z_wth_c", "Z_wth_s"), pair("Z_wphph_c", "Z_wphph_s"),
            A_w * (k["F3_re"] * cs - k["F3_im"] * sn),
            pair("K_wph_c", "K_wph_s"),
            pair("M_wz_c", "M_wz_s"), pair("M_wth_c", "M_wth_s"), pair("M_wphph_c", "M_wphph_s"),
            A_w * (k["F5_re"] * cs - k["F5_im"] * sn),
        )

    def restoring_expr(self, s, w):
        """c_res(s, ζ) of eq. (10): the sum of eqs. (31)-(35) [N, N m, N m]; ``w`` the wave signals."""
        r = self.restoring
        z, ph, th = s[0], s[1], s[2]
        def cubic(X, r):  # the heave/pitch terms of eq. (34) Table 12 has no entry for (zero for the paper)
            t = [(f"{X}_zzz", z**3), (f"{X}_zzth", 3 * z**2 * th), (f"{X}_ththz", 3 * th**2 * z)]
            return sum((r[n] * e for n, e in t if r[n] != 0.0), 0) / 6

        Z = (
            r["Z_z"] * z + r["Z_th"] * th  # (31)
            + 0.5 * (r["Z_zz"] * z**2 + 2 * r["Z_zth"] * z * th + r["Z_phph"] * ph**2 + r["Z_thth"] * th**2)  # (32)
            + w[0] * z + w[1] * th  # (33)
            + (r["Z_ththth"] * th**3 + 3 * r["Z_phphz"] * ph**2 * z + 3 * r["Z_phphth"] * ph**2 * th) / 6  # (34)
            + cubic("Z", r)
            + w[2] * ph**2  # (35)
        )
        K = (
            r["K_ph"] * ph  # (31)
            + r["K_zph"] * z * ph + r["K_phth"] * ph * th  # (32)
            + w[4] * ph  # (33), (27)
            + (r["K_phphph"] * ph**3 + 3 * r["K_zzph"] * z**2 * ph + 3 * r["K_ththph"] * th**2 * ph) / 6  # (34)
            + (r["K_zphth"] * z * ph * th if r["K_zphth"] != 0.0 else 0)
        )
        M = (
            r["M_z"] * z + r["M_th"] * th
            + 0.5 * (r["M_zz"] * z**2 + 2 * r["M_zth"] * z * th + r["M_phph"] * ph**2 + r["M_thth"] * th**2)
            + w[5] * z + w[6] * th
            + (r["M_ththth"] * th**3 + 3 * r["M_phphz"] * ph**2 * z + 3 * r["M_phphth"] * ph**2 * th) / 6
            + cubic("M", r)
            + w[7] * ph**2
        )  # fmt: skip
        return ca.vertcat(Z, K, M)

    def excitation_expr(self, w):
        """c_ext of eqs. (20)-(21) from the wave signals: [F3 A_w cos(ψ + α3), 0, F5 A_w cos(ψ + α5)]."""
        return ca.vertcat(w[3], 0, w[8])

    def damping_expr(self, sdot, c):
        """B(φ̇) ṡ of eqs. (5)-(6)."""
        k = {n: c[i] for i, n in enumerate(COEFFICIENT_NAMES)}
        zd, phd, thd = sdot[0], sdot[1], sdot[2]
        return ca.vertcat(
            k["B33"] * zd + k["B35"] * thd,
            k["B44"] * phd + k["B44q"] * ca.fabs(phd) * phd,
            k["B53"] * zd + k["B55"] * thd,
        )

    def force_expr(self, x, c, A_w):
        """Right-hand side of eq. (2) without the mass: c_ext − B ṡ − c_res (regular wave, phase x[6])."""
        w = self.wave_signals_expr(ca.cos(x[6]), ca.sin(x[6]), c, A_w)
        return self.force_from_signals(x[0:6], c, w)

    def force_from_signals(self, x6, c, w):
        """c_ext − B ṡ − c_res for the wave signals ``w`` (any sea) and radiation coefficients ``c``."""
        return self.excitation_expr(w) - self.damping_expr(x6[3:6], c) - self.restoring_expr(x6[0:3], w)

    def accelerations(self, F, c):
        """s̈ = (M + A)⁻¹ F; the heave-pitch block inverted in closed form (2×2), roll decoupled."""
        Mm = self.mass_matrix(c)
        a, b, cc, d = Mm[0, 0], Mm[0, 2], Mm[2, 0], Mm[2, 2]
        det = a * d - b * cc
        return ca.vertcat((d * F[0] - b * F[2]) / det, F[1] / Mm[1, 1], (-cc * F[0] + a * F[2]) / det)

    def rhs_expr(self, x, u, c, A_w, omega_e, tau=None):
        """ẋ = f(x, u) for symbolic (or numeric CasADi) arguments (regular wave).

        ``tau`` (optional 3-vector) adds generalized forces [N, N m, N m]; ``u[0]`` is the roll moment.
        """
        c = self.scale_coefficients(c)
        F = self.force_expr(x, c, A_w) + ca.vertcat(0, u[0], 0)
        if tau is not None:
            F = F + tau
        acc = self.accelerations(F, c)
        return ca.vertcat(x[3], x[4], x[5], acc, omega_e)

    def sea_rhs_expr(self, x6, u, c, w, tau=None):
        """ṡ, s̈ of eq. (2) in a sea given by its wave signals ``w`` (:meth:`wave_signals_expr` summed over the
        components); ``c`` gives the radiation coefficients (added mass, damping), ``x6`` = [z, φ, θ, ż, φ̇, θ̇]."""
        c = self.scale_coefficients(c)
        F = self.force_from_signals(x6, c, w) + ca.vertcat(0, u[0], 0)
        if tau is not None:
            F = F + tau
        return ca.vertcat(x6[3], x6[4], x6[5], self.accelerations(F, c))

    def signal_basis(self) -> ca.Function:
        """``B(c) -> (9, 2)``: the wave signals of a unit wave are ``B(c) @ [cos ψ, sin ψ]`` (coefficients scaled
        as this ship's)."""
        def build():
            c = ca.SX.sym("c", len(COEFFICIENT_NAMES))
            q = ca.SX.sym("q", 2)
            w = self.wave_signals_expr(q[0], q[1], self.scale_coefficients(c), 1.0)
            return ca.Function("signal_basis", [c], [ca.jacobian(w, q)])
        return self.functions.get(("signal_basis",), build)

    def scale_coefficients(self, c):
        """``c`` times :attr:`coefficient_factors` (identity for the paper's ship)."""
        if np.all(self.coefficient_factors == 1.0):
            return c
        return c * ca.DM(self.coefficient_factors)

    def perturbed(self, *, coefficient_factors: dict | None = None, restoring_factors: dict | None = None,
                  coefficients: CoefficientModel | None = None) -> ShipModel:
        """A ship whose coefficients differ from this one's by the given factors (e.g. the 'true' plant of a
        robustness study: ``{"B44": 1.2}``, ``{"K_ph": 0.95}``); the coefficient source is shared (or replaced by
        ``coefficients``, e.g. rewritten splines) and the factors compose with this model's own (a perturbed
        calibrated ship keeps its calibration)."""
        coef = {n: float(f) for n, f in zip(COEFFICIENT_NAMES, self.coefficient_factors, strict=True) if f != 1.0}
        for n, f in (coefficient_factors or {}).items():
            coef[n] = coef.get(n, 1.0) * float(f)
        rest = dict(self.restoring_factors)
        for n, f in (restoring_factors or {}).items():
            rest[n] = rest.get(n, 1.0) * float(f)
        source = self.source if coefficients is None else replace(self.source, coefficients=coefficients)
        return ShipModel(source=source, coefficient_factors=coef, restoring_factors=rest)

    @property
    def is_nominal(self) -> bool:
        return bool(np.all(self.coefficient_factors == 1.0) and all(v == 1.0 for v in self.restoring_factors.values()))

    # ------------------------------------------------------------------ numeric helpers
    def parameters(self, cond: Condition, *, extrapolate: bool = False) -> tuple[np.ndarray, bool]:
        """Parameter vector p for ``cond`` and whether the coefficients were extrapolated."""
        c, flagged = self.coefficients.evaluate(cond.omega, cond.U, extrapolate=extrapolate)
        return np.concatenate([c, [cond.A_w, cond.omega_e]]), flagged

    def parameters_many(self, conds, *, extrapolate: bool = False) -> list[tuple[np.ndarray, bool]]:
        """:meth:`parameters` for many conditions (one vectorised interpolation)."""
        if not conds:
            return []
        c, flags = self.coefficients.evaluate_many([k.omega for k in conds], [k.U for k in conds],
                                                   extrapolate=extrapolate)
        extra = np.array([[k.A_w for k in conds], [k.omega_e for k in conds]])
        P = np.concatenate([c, extra], axis=0)
        return [(P[:, i], bool(flags[i])) for i in range(len(conds))]

    def roll_natural_frequency(self, omega: float | None = None, U: float | None = None) -> float:
        """ω_0 = sqrt(K_φ / (I_x + A44)) [rad/s], calm-water roll stiffness over roll inertia."""
        om, u = self.coefficients.centre if omega is None else (omega, U)
        A44 = self.coefficients.as_dict(om, u, extrapolate=True)["A44"]
        A44 *= self.coefficient_factors[COEFFICIENT_NAMES.index("A44")]
        return float(np.sqrt(self.restoring["K_ph"] / (self.rigid["I_x"] + A44)))

    def initial_state(self, cond: Condition) -> np.ndarray:
        """The state at t = 0 of a run in ``cond`` (its z0 and phi0, the rest at rest)."""
        return cond.initial_state()

    @property
    def experiments(self) -> tuple:
        """This ship's tank experiments (Tables 6-8; empty for a ship that is not the paper's)."""
        return self.source.experiments

    def require_experiments(self, what: str) -> tuple:
        """The experiments, or a :class:`ConditionError` saying that ``what`` needs them."""
        if not self.source.experiments:
            raise ConditionError(f"{what} needs the paper ship's tank experiments (Tables 6-8); ship "
                                 f"{self.ship!r} has none (use --ship container-2007)")
        return self.source.experiments

    def condition(self, exp: int | str) -> Condition:
        """The :class:`Condition` of experiment ``exp`` (Tables 6-7)."""
        self.require_experiments(f"experiment {exp}")
        return Condition.from_experiment(self.data.experiment(exp))
