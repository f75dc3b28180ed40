"""The hull model: a ship at large roll, from its instantaneous wetted hull, with radiation by Cummins' equation.

Equation of motion (heave z downwards, roll φ, pitch θ from the calm-water equilibrium; s = [z, φ, θ])::

    (M_RB + A(∞)) s̈ + μ + B_v(φ̇) = Q(s, ζ(·, t)) + F_D(t) + [0, K_u, 0]
    ξ̇ = A_r ξ + B_r ṡ,     μ = C_r ξ          (Cummins: μ ≈ ∫₀ᵗ K(t − τ) ṡ(τ) dτ)

* Q: hydrostatic + Froude-Krylov (Smith effect) pressure on the hull below the instantaneous free surface, weight
  included (:func:`prctl.model.wetted.wetted_forces`): exact GZ at every heel, the wave's effect on stability
  nonlinear in
  roll and in wave height, for any sum of wave components.
* A(∞), (A_r, B_r, C_r): the radiation of the BEM's A(ω), B(ω) identified as a state space
  (:mod:`prctl.model.radiation`): every mode radiates at the frequency it moves at, in a regular wave or a sea.
* B_v(φ̇) = B_44,v(U) φ̇ + B_44q(U) |φ̇| φ̇: Ikeda's viscous components (friction, eddy, lift, bilge keel) as
  nonlinear damping in the time domain (their linear + quadratic fit over roll amplitudes), at the run's speed.
* F_D: diffraction from the BEM at each component's wave frequency and heading, encountered at the ship's speed;
  outside the BEM's frequency grid it decays as the Smith factor e^{−k T} above it and as ω² below it (stated in
  every result that uses it).

Headings (χ: the direction the waves travel relative to the bow; π head seas, 0 following seas, π/2 waves from
starboard): each component ζ_j = A_j cos(−k_j cos χ X − k_j sin χ Y + ψ_j) with ψ̇_j = ω_j − k_j U cos χ, signed —
in following seas the pattern overtakes the ship (positive) or is overtaken (negative), and at ω_e = 0 the ship
rides one spot of the wave (quasi-static: no division by ω_e anywhere). Across the hull (oblique seas) the
sections' surface is its tangent plane at the centreline and the roll excitation is the sections' Froude-Krylov
moment plus the BEM's diffraction plus the linear correction that makes the small-amplitude Froude-Krylov roll
moment the mesh's. The model is 3-DOF: sway and yaw (and their coupling with roll through A24, A26, A46, B's) are
left out in every heading — stated in every result, with the linear measure of that neglect
(:func:`prctl.hull.timedomain.sway_yaw_neglect`).

The state is x = [z, φ, θ, ż, φ̇, θ̇, ψ, ξ, ζ]: ψ is the encounter phase of a regular wave (ψ̇ = ω_e, as the
3rd-order model's) or the time of a sea of components (ψ̇ = 1, each component's phase ω_e,j ψ + ε_j); ζ the
forward-speed memory (below). Forward speed enters through the encounter frequency, the viscous lift damping, the
diffraction's encounter and the radiation's speed terms.

Forward speed in the radiation (:meth:`HullModel.speed_memory`): Salvesen, Tuck & Faltinsen's (1970) speed terms
(A35 − U B33/ω², A53 + U B33/ω², B35 + U A33, B53 − U A33, A55 + U² A33/ω², B55 + U² B33/ω², no transom terms)
applied to the zero-speed kernel at *every* frequency, in the time domain. With Z(s) = s A(∞) + K(s) the impedance
of the zero-speed heave kernel K33 (ż → force), the terms are ΔZ35 = (U/s) Z33, ΔZ53 = −(U/s) Z33, ΔZ55 =
−(U/s)² Z33, i.e. the memory forces::

    μ_U,3 = U A33(∞) θ̇ + U K33·θ
    μ_U,5 = −U A33(∞) ż − U K33·z − U² A33(∞) θ − U² (K33/s)·θ

(K33·v: the heave kernel's state space driven by v instead of a velocity). The constant parts U A33(∞) θ̇,
−U A33(∞) ż are the infinite-frequency speed terms of Perez & Fossen's time-domain seakeeping models (the
U A(∞) L coupling of Perez & Fossen 2007, "Kinematic models for manoeuvring and seakeeping of marine vessels",
Modeling, Identification and Control 28(1), 19-30; Fossen 2011, Handbook of Marine Craft Hydrodynamics, §5.4), a
gyroscopic pair that does no work; −U² A33(∞) θ − U² (K33/s)·θ carries the Munk moment U² A33(0) θ at low
frequency. K33·z comes from the existing heave states ξ_33 (driven by ż: K33·z = C A⁻¹(ξ_33 − B z)), K33·θ and
(K33/s)·θ from ζ, a copy of the heave block driven by θ (its C and C A⁻¹, exact since the fitted K33 has its zero
at s = 0). Over a cycle the terms neither add nor remove dissipation (the Hermitian part of the heave-pitch
impedance keeps its determinant), so the radiation stays passive where the zero-speed fit is. At U = 0 they vanish
exactly.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from prctl._runtime.cache import FunctionCache
from prctl.errors import ConditionError, DataError
from prctl.model.third_order import STATE_LABELS as PHYSICAL_STATES
from prctl.model.third_order import Condition
from prctl.model.wetted import HullSections, wetted_forces

__all__ = ["HullModelData", "HullModel", "FAMILY"]

FAMILY = "hull"

#: regular-wave parameters p = [A_w, k, omega_e, B44_viscous, B44q, FD3_re, FD3_im, FD5_re, FD5_im, kx, U]: a wave
#: along the hull (head seas, kx = k, or following seas, kx = −k); omega_e is the signed rate of the encounter phase
#: ω − k U cos χ (negative when the ship overtakes the waves); U the ship's speed [m/s] (the radiation's speed terms)
PARAMETER_LABELS = ("A_w", "k", "omega_e", "B44_viscous", "B44q", "FD3_re", "FD3_im", "FD5_re", "FD5_im", "kx", "U")
#: per-component parameters of a sea (kx = −k cos χ, ky = −k sin χ; rate = ω − k U cos χ)
COMPONENT_LABELS = ("A", "k", "kx", "ky", "rate", "phase", "FD3_re", "FD3_im", "FD4_re", "FD4_im", "FD5_re",
                    "FD5_im")
#: the tolerance below which sin χ or cos χ is zero by symmetry (head, following or beam seas exactly)
_SYMMETRIC = 1e-12


@dataclass(kw_only=True, frozen=True)
class HullModelData:
    """Everything the hull model takes from a ship (built by :func:`prctl.hull.timedomain.hull_model_data`).

    Attributes
    ----------
    ship : str
    sections : HullSections
        The hull (hull frame: x forward, y to port, z up from the keel) [m].
    mass, I_x, I_y : float
        Mass [kg] and moments of inertia about G [kg m²].
    xG, KG : float
        Centre of gravity in the hull frame [m].
    zG_eq, theta_eq : float
        Calm-water equilibrium of the sections: height of G above the water [m], trim [rad].
    rho, g : float
    A_inf : numpy.ndarray (3, 3)
        Infinite-frequency added mass [kg, kg m, kg m²] (heave down, roll, pitch; row = equation).
    Ar, Br, Cr : numpy.ndarray
        The radiation memory's state space (n_r × n_r, n_r × 3, 3 × n_r).
    damping_U : numpy.ndarray
        Speeds [m/s] of the viscous roll damping table.
    B44_viscous, B44q : numpy.ndarray
        Linear [N m s] and quadratic [N m s²] viscous roll damping at ``damping_U``.
    omega_bem : numpy.ndarray
        The BEM's wave frequencies [rad/s].
    diffraction : numpy.ndarray (n_omega, 3), complex
        Diffraction force per metre of wave amplitude (heave, roll, pitch), Re[F e^{iψ}], phase at G.
    A44_bem : numpy.ndarray
        The BEM's roll added mass on ``omega_bem`` [kg m²] (for ω_0).
    draught_m : float
        Mean draught [m] (the Smith decay of the diffraction above the BEM grid).
    headings : numpy.ndarray, optional
        Wave directions [rad] (0 following, π head seas) of the BEM's headings table; without it the model is
        for head seas only.
    diffraction_headings : numpy.ndarray (n_omega, n_headings, 3), complex, optional
        Diffraction (heave, roll, pitch) per metre of amplitude at ``headings``, phase at G.
    froude_krylov_headings : numpy.ndarray (n_omega, n_headings, 3), complex, optional
        The BEM mesh's linear Froude-Krylov force (heave, roll, pitch) at ``headings``: in oblique seas the
        excitation gets the difference between it and the sections' own linear Froude-Krylov force (their
        tangent-plane surface across the beam misses its curvature), so that at small amplitude it is the mesh's
        (:meth:`HullModel.fk_correction`).
    heave_block : tuple of int, optional
        (start, stop) of the zero-speed heave kernel K33's states in ξ (the entry driven by ż into the heave force):
        the radiation's forward-speed terms are built from it (:meth:`HullModel.speed_memory`); None: no speed terms
        (the radiation of the zero-speed table at every speed).
    tables : prctl.model.sectional_tables.SectionTables, optional
        The sections' tables: the wetted-hull forces from their splines (``wetted = "tables"``) instead of the
        closed-form clipping of the polygons (None, the default and the reference).
    notes : tuple of str
        What every result of this model states.
    """

    ship: str
    sections: HullSections
    mass: float
    I_x: float
    I_y: float
    xG: float
    KG: float
    zG_eq: float
    theta_eq: float
    rho: float
    g: float
    A_inf: np.ndarray
    Ar: np.ndarray
    Br: np.ndarray
    Cr: np.ndarray
    damping_U: np.ndarray
    B44_viscous: np.ndarray
    B44q: np.ndarray
    omega_bem: np.ndarray
    diffraction: np.ndarray
    A44_bem: np.ndarray
    draught_m: float
    headings: np.ndarray | None = None
    diffraction_headings: np.ndarray | None = None
    froude_krylov_headings: np.ndarray | None = None
    heave_block: tuple | None = None
    tables: object | None = field(default=None, compare=False)
    notes: tuple = ()
    provenance: dict = field(default_factory=dict, compare=False)

    def __post_init__(self):
        if self.heave_block is not None:
            i0, i1 = (int(v) for v in self.heave_block)
            if not (0 <= i0 < i1 <= self.Ar.shape[0]) or not np.any(self.Br[i0:i1, 0]) or not np.any(self.Cr[0, i0:i1]):
                raise DataError(f"heave_block {self.heave_block} is not the heave kernel K33's block of the radiation "
                                f"state space ({self.Ar.shape[0]} states): give its (start, stop), or None for no "
                                "forward-speed terms")

    @property
    def n_radiation(self) -> int:
        return int(self.Ar.shape[0])

    @property
    def n_speed(self) -> int:
        """States of the forward-speed memory ζ (the order of K33; 0 without speed terms)."""
        return 0 if self.heave_block is None else int(self.heave_block[1] - self.heave_block[0])


class HullModel:
    """The hull model of a ship (family ``"hull"``, :class:`prctl.model.family.ModelFamily`).

    Attributes
    ----------
    f : casadi.Function
        ``f(x, u, p) -> ẋ`` in a regular wave, p as :data:`PARAMETER_LABELS`.
    """

    family = FAMILY

    def __init__(self, data: HullModelData):
        self.data = data
        self.ship = data.ship
        self.n_radiation = data.n_radiation
        self.n_speed = data.n_speed
        self.state_labels = (PHYSICAL_STATES + tuple(f"xi_{i}" for i in range(self.n_radiation))
                             + tuple(f"zeta_{i}" for i in range(self.n_speed)))
        self.n_states = len(self.state_labels)
        self.notes = tuple(data.notes)
        #: how the wetted-hull forces are evaluated: "exact" (closed-form clipping) or "tables" (sectional tables)
        self.wetted = "exact" if data.tables is None else "tables"
        #: which roll damping the model uses (:func:`prctl.model.third_order.damping_of`), from its data
        self.damping = dict((data.provenance or {}).get("damping", {}))
        self.functions = FunctionCache()
        self._M = np.diag([data.mass, data.I_x, data.I_y]) + np.asarray(data.A_inf, dtype=float)
        self._Minv = np.linalg.inv(self._M)
        x = ca.MX.sym("x", self.n_states)
        u = ca.MX.sym("u", 1)
        p = ca.MX.sym("p", len(PARAMETER_LABELS))
        comp = ca.vertcat(p[0], p[1], p[9], 0.0, 1.0, 0.0, p[5], p[6], 0.0, 0.0, p[7], p[8])
        xdot = self._rhs(x, u, p[3], p[4], [comp], rate=p[2], oblique=False, U=p[10])
        self.f = ca.Function("f_hull", [x, u, p], [xdot], ["x", "u", "p"], ["xdot"])

    def speed_memory(self) -> dict:
        """The pieces of the radiation's forward-speed terms (module docstring): the heave kernel's block ``A``,
        ``B``, ``C`` (K33(s) = C (sI − A)⁻¹ B), ``CAinv`` = C A⁻¹, ``A33_inf`` [kg], the block's slice ``block`` in ξ
        and ``K33_0`` = −C A⁻¹ B (zero for a kernel with its zero at s = 0; the (K33/s)·θ term assumes it). Empty
        without speed terms."""
        d = self.data
        if d.heave_block is None:
            return {}
        i0, i1 = (int(v) for v in d.heave_block)
        A = np.asarray(d.Ar[i0:i1, i0:i1], float)
        B = np.asarray(d.Br[i0:i1, 0], float).reshape(-1, 1)
        C = np.asarray(d.Cr[0, i0:i1], float).reshape(1, -1)
        CAinv = np.linalg.solve(A.T, C.T).T
        return {"A": A, "B": B, "C": C, "CAinv": CAinv, "A33_inf": float(d.A_inf[0, 0]), "block": (i0, i1),
                "K33_0": float(-(CAinv @ B)[0, 0])}

    def speed_forces(self, s, sd, xi, zeta, U):
        """(μ_U, ζ̇): the radiation's forward-speed memory forces [N, N m, N m] (added to μ: the force is −μ − μ_U)
        and the rate of its states ζ, for CasADi or NumPy arguments (module docstring)."""
        sm = self.speed_memory()
        if not sm:
            return ca.DM.zeros(3, 1), ca.DM.zeros(0, 1)
        i0, i1 = sm["block"]
        A, B, C, CAi, a33 = (ca.DM(sm[k]) if k != "A33_inf" else sm[k] for k in ("A", "B", "C", "CAinv", "A33_inf"))
        k33_theta = C @ zeta  # K33·θ
        k33s_theta = CAi @ zeta  # (K33/s)·θ
        k33_z = CAi @ (xi[i0:i1] - B * s[0])  # K33·z from the heave states driven by ż
        mu = ca.vertcat(U * a33 * sd[2] + U * k33_theta,
                        0,
                        -U * a33 * sd[0] - U * k33_z - U**2 * a33 * s[2] - U**2 * k33s_theta)
        return mu, A @ zeta + B * s[2]

    @property
    def mass_matrix(self) -> np.ndarray:
        """M_RB + A(∞) (3 × 3, heave down, roll, pitch; row = equation) [kg, kg m, kg m²]."""
        return self._M.copy()

    def rhs_expr(self, x, u, B44v, B44q, comps, *, rate, U, oblique: bool = False):
        """ẋ (symbolic) for the state ``x``, the external roll moment ``u[0]`` [N m], the viscous roll damping
        ``B44v`` [N m s], ``B44q`` [N m s²] and wave components ``comps`` (each a vector as :data:`COMPONENT_LABELS`,
        any entry may be an expression: e.g. a phase run from a speed state); ψ̇ = ``rate``; ``U`` the ship's speed
        [m/s] of the radiation's forward-speed terms (may be an expression: a speed state). :attr:`f` is the
        regular wave's case; a plant with actuators (:mod:`prctl.plant.hull_plant`) builds on it."""
        return self._rhs(x, u, B44v, B44q, comps, rate=rate, oblique=oblique, U=U)

    # ------------------------------------------------------------------ symbolic pieces
    def _Q(self, s, amplitude, k, phase, kx=None, ky=None):
        d = self.data
        return wetted_forces(d.sections, xG=d.xG, KG=d.KG, mass=d.mass, rho=d.rho, g=d.g, zG=d.zG_eq - s[0],
                             phi=s[1], theta=d.theta_eq + s[2], amplitude=amplitude, k=k, phase=phase, kx=kx, ky=ky,
                             tables=d.tables)

    def _rhs(self, x, u, B44v, B44q, comps, *, rate, oblique: bool, U):
        """ẋ for wave components ``comps`` (each as :data:`COMPONENT_LABELS`); ψ̇ = rate; U the ship's speed [m/s].
        Without ``oblique`` the components' ky and roll excitation are not read (waves along the hull)."""
        nr = self.n_radiation
        s, sd, psi, xi, zeta = x[0:3], x[3:6], x[6], x[7:7 + nr], x[7 + nr:]
        phases = [c[4] * psi + c[5] for c in comps]
        Q = self._Q(s, [c[0] for c in comps], [c[1] for c in comps], phases, [c[2] for c in comps],
                    [c[3] for c in comps] if oblique else None)
        FD = ca.DM.zeros(3, 1)
        for c, ph in zip(comps, phases, strict=True):
            cs, sn = ca.cos(ph), ca.sin(ph)
            roll = c[8] * cs - c[9] * sn if oblique else 0
            FD = FD + c[0] * ca.vertcat(c[6] * cs - c[7] * sn, roll, c[10] * cs - c[11] * sn)
        visc = ca.vertcat(0, B44v * sd[1] + B44q * ca.fabs(sd[1]) * sd[1], 0)
        d = self.data
        if self.n_radiation:
            mu = ca.DM(d.Cr) @ xi
            xi_dot = ca.DM(d.Ar) @ xi + ca.DM(d.Br) @ sd
        else:
            mu, xi_dot = ca.DM.zeros(3, 1), ca.DM.zeros(0, 1)
        mu_U, zeta_dot = self.speed_forces(s, sd, xi, zeta, U)
        F = Q + FD - mu - mu_U - visc + ca.vertcat(0, u[0], 0)
        acc = ca.DM(self._Minv) @ F
        return ca.vertcat(sd, acc, rate, xi_dot, zeta_dot)

    def sea_function(self, n_components: int, *, oblique: bool = False) -> ca.Function:
        """``f(x, u, p) -> ẋ`` in a long-crested sea of ``n_components`` components: p = [B44_viscous, B44q, then
        per component :data:`COMPONENT_LABELS`, then U (the ship's speed, m/s)]; ψ is time. ``oblique``: waves
        across the hull (ky ≠ 0: the tilted surface across each section, the lateral pressure gradient, the roll
        excitation); without it the components must run along the hull (ky = 0 and no roll excitation, checked by
        :meth:`sea_parameters`)."""
        n = int(n_components)

        def build():
            x = ca.MX.sym("x", self.n_states)
            u = ca.MX.sym("u", 1)
            p = ca.MX.sym("p", 2 + len(COMPONENT_LABELS) * n + 1)
            m = len(COMPONENT_LABELS)
            comps = [p[2 + m * j: 2 + m * (j + 1)] for j in range(n)]
            return ca.Function(f"f_hull_sea{n}{'_oblique' if oblique else ''}", [x, u, p],
                               [self._rhs(x, u, p[0], p[1], comps, rate=1.0, oblique=oblique, U=p[-1])],
                               ["x", "u", "p"], ["xdot"])

        return self.functions.get(("sea_function", n, bool(oblique)), build)

    # ------------------------------------------------------------------ numbers
    def damping_at(self, U: float, *, extrapolate: bool = False) -> tuple[float, float, bool]:
        """(B44_viscous, B44q, outside) at speed U [m/s]: a :class:`ConditionError` outside the damping table unless
        ``extrapolate`` (then clamped to it, ``outside`` True)."""
        d = self.data
        lo, hi = float(d.damping_U[0]), float(d.damping_U[-1])
        outside = not (lo - 1e-9 <= U <= hi + 1e-9)
        if outside and not extrapolate:
            raise ConditionError(f"U = {U:g} m/s is outside the viscous roll damping table [{lo:g}, {hi:g}] m/s "
                                 "(use extrapolate to clamp)")
        Uc = float(np.clip(U, lo, hi))
        return float(np.interp(Uc, d.damping_U, d.B44_viscous)), float(np.interp(Uc, d.damping_U, d.B44q)), outside

    def check_heading(self, chi: float) -> None:
        """A :class:`ConditionError` for a heading [rad] the model's data do not cover (any heading with the BEM's
        headings table, else head seas only)."""
        _check_heading(self, chi)

    @property
    def any_heading(self) -> bool:
        """Whether the model has the BEM's headings table (waves from any direction), or head seas only."""
        return self.data.headings is not None

    def diffraction_at(self, omega, chi: float = np.pi) -> tuple[np.ndarray, np.ndarray]:
        """Wave excitation beyond the sections' Froude-Krylov pressure, per metre of amplitude (n, 3) complex
        (heave, roll, pitch), at wave frequencies ``omega`` [rad/s] from the direction ``chi`` [rad] (π head seas):
        the BEM's diffraction, and in oblique seas the linear Froude-Krylov correction of :class:`HullModelData`;
        and whether each frequency lies outside the BEM grid (then the stated asymptotics). Head seas from the
        head-sea table, other headings interpolated linearly in χ on the headings table (χ and 2π − χ mirror each
        other: the roll excitation changes sign); roll excitation exactly zero in head and following seas
        (port-starboard symmetry)."""
        d = self.data
        om = np.atleast_1d(np.asarray(omega, dtype=float))
        w = d.omega_bem
        chi = float(np.mod(chi, 2 * np.pi))
        mirror = chi > np.pi
        c = 2 * np.pi - chi if mirror else chi
        if abs(np.sin(c)) < _SYMMETRIC and abs(np.cos(c) + 1) < _SYMMETRIC:
            table = d.diffraction.copy()
            table[:, 1] = 0.0  # the BEM's roll diffraction in head seas is its round-off (symmetry: zero)
        else:
            _check_heading(self, c)
            hd = d.headings
            j = int(np.clip(np.searchsorted(hd, c) - 1, 0, len(hd) - 2))
            t = (c - hd[j]) / (hd[j + 1] - hd[j])
            table = (1 - t) * d.diffraction_headings[:, j] + t * d.diffraction_headings[:, j + 1]
            if abs(np.sin(c)) < _SYMMETRIC:  # following seas: no correction, no roll excitation
                table = table.copy()
                table[:, 1] = 0.0
            else:
                table = table + (1 - t) * self.fk_correction(j) + (t * self.fk_correction(j + 1) if t > 0 else 0)
            if mirror:
                table[:, 1] *= -1
        F = np.stack([np.interp(om, w, table[:, i].real) + 1j * np.interp(om, w, table[:, i].imag)
                      for i in range(3)], axis=-1)
        hi, lo = om > w[-1], om < w[0]
        if hi.any():  # deep-water Smith decay of the scattered pressure's source, from the grid's last value
            k, kmax = om[hi] ** 2 / d.g, w[-1] ** 2 / d.g
            F[hi] = table[-1] * np.exp(-(k - kmax) * d.draught_m)[:, None]
        if lo.any():  # diffraction vanishes in long waves as the fluid's acceleration, ~ ω²
            F[lo] = table[0] * ((om[lo] / w[0]) ** 2)[:, None]
        return F, hi | lo

    def fk_correction(self, j: int) -> np.ndarray:
        """The BEM mesh's linear Froude-Krylov force minus the sections' (the exact derivative of the wetted-hull
        forces with respect to the amplitude at A = 0, :meth:`linear_froude_krylov`) at the headings table's
        column ``j``, (n_omega, 3) complex; zero along the hull (head and following seas), where the sections'
        pressure is used as it is. Computed once per column (about a second)."""
        def build():
            d = self.data
            if abs(np.sin(d.headings[j])) < _SYMMETRIC:
                return np.zeros((d.omega_bem.size, 3), dtype=complex)
            return d.froude_krylov_headings[:, j] - self.linear_froude_krylov(d.omega_bem, [d.headings[j]])[:, 0]

        return self.functions.get(("fk_correction", int(j)), build)

    def linear_froude_krylov(self, omega, headings) -> np.ndarray:
        """The sections' linear Froude-Krylov force per metre of amplitude, (n_ω, n_χ, 3) complex (Re[F e^{iψ}]),
        at the calm equilibrium, for waves of frequencies ``omega`` [rad/s] travelling in the directions
        ``headings`` [rad]: the exact derivative of the wetted-hull forces with respect to the amplitude at A = 0."""
        from prctl._runtime.threads import batch_threads

        d = self.data

        def build():
            A, k, kx, ky, ps = (ca.MX.sym(n) for n in ("A", "k", "kx", "ky", "psi"))
            Q = self._Q(ca.DM.zeros(3), [A], [k], [ps], [kx], [ky])
            return ca.Function("dQdA", [A, k, kx, ky, ps], [ca.jacobian(Q, A)])

        J = self.functions.get(("linear_froude_krylov",), build)
        om, hd = np.atleast_1d(np.asarray(omega, float)), np.atleast_1d(np.asarray(headings, float))
        K = np.repeat(om**2 / d.g, hd.size)
        C, S = np.tile(np.cos(hd), om.size), np.tile(np.sin(hd), om.size)
        n, nt = K.size, batch_threads()
        Jm = J.map(n, "thread", nt) if nt > 1 else J.map(n)
        d0 = np.array(Jm(np.zeros(n), K, -K * C, -K * S, np.zeros(n)))
        d1 = np.array(Jm(np.zeros(n), K, -K * C, -K * S, np.full(n, np.pi / 2)))
        return (d0 - 1j * d1).T.reshape(om.size, hd.size, 3)

    def parameters_many(self, conds: Sequence[Condition], *, extrapolate: bool = False):
        """p of :attr:`f` for each regular-wave condition, and whether it left the data (speed outside the damping
        table or frequency outside the BEM grid); waves along the hull (head or following seas: an oblique regular
        wave is a one-component sea, :meth:`sea_function`)."""
        out = []
        for c in conds:
            if abs(np.sin(c.chi)) > _SYMMETRIC:
                raise ConditionError(f"a regular wave at {np.degrees(c.chi):g} deg runs across the hull: the "
                                     "regular-wave function is for head and following seas; run it as a sea of one "
                                     "component (simulate_hull_sea)")
            _check_heading(self, c.chi)
            B44v, B44q, u_out = self.damping_at(c.U, extrapolate=extrapolate)
            F, om_out = self.diffraction_at(c.omega, c.chi)
            k = c.omega**2 / self.data.g
            cx, _ = _direction(c.chi)
            # signed: the encounter phase runs backwards when the ship overtakes the waves
            rate = c.omega_e if c.omega - k * c.U * cx >= 0 else -c.omega_e
            p = np.array([c.A_w, k, rate, B44v, B44q, F[0, 0].real, F[0, 0].imag, F[0, 2].real, F[0, 2].imag,
                          -k * cx, c.U])
            out.append((p, bool(u_out or om_out[0])))
        return out

    def sea_parameters(self, amplitude, omega, phase, U: float, *, chi: float = np.pi, extrapolate: bool = False):
        """p of :meth:`sea_function` for a long-crested sea of components (amplitudes [m], wave frequencies
        [rad/s], phases [rad]) travelling in the direction ``chi`` [rad] (π head seas) at speed U [m/s]; returns
        (p, whether each component lies outside the BEM grid, whether the speed lies outside the damping table,
        whether the sea runs across the hull, i.e. needs ``sea_function(n, oblique=True)``)."""
        amplitude, omega, phase = (np.asarray(v, dtype=float) for v in (amplitude, omega, phase))
        B44v, B44q, u_out = self.damping_at(U, extrapolate=extrapolate)
        F, out = self.diffraction_at(omega, chi)
        k = omega**2 / self.data.g
        cx, sx = _direction(chi)
        rate = omega - k * U * cx  # signed encounter frequency of each component
        rows = np.column_stack([amplitude, k, -k * cx, -k * sx, rate, phase, F[:, 0].real, F[:, 0].imag,
                                F[:, 1].real, F[:, 1].imag, F[:, 2].real, F[:, 2].imag])
        return np.concatenate([[B44v, B44q], rows.ravel(), [U]]), out, u_out, sx != 0.0

    def initial_state(self, cond) -> np.ndarray:
        x0 = np.zeros(self.n_states)
        x0[0], x0[1] = cond.z0, cond.phi0
        return x0

    def stiffness(self) -> np.ndarray:
        """The calm-water restoring matrix C = −∂Q/∂s at the equilibrium (3 × 3) [N/m, N, N m/rad]."""
        def build():
            s = ca.MX.sym("s", 3)
            return -np.array(ca.Function("J", [s], [ca.jacobian(self._Q(s, [], [], []), s)])(np.zeros(3)))

        return self.functions.get(("stiffness",), build).copy()

    def roll_natural_frequency(self, *_args) -> float:
        """ω_0 = sqrt(C44 / (I_x + A44(ω_0))) [rad/s] with the BEM's A44 (fixed point)."""
        d = self.data
        C44 = float(self.stiffness()[1, 1])
        w = float(np.sqrt(C44 / (d.I_x + d.A_inf[1, 1])))
        for _ in range(60):
            w = float(np.sqrt(C44 / (d.I_x + np.interp(w, d.omega_bem, d.A44_bem))))
        return w

    def gz(self, heel) -> np.ndarray:
        """GZ [m] of the sections at heels ``heel`` [rad], free sinkage and trim (Newton on the exact forces)."""
        s = ca.MX.sym("s", 3)
        Q = self._Q(s, [], [], [])
        F = ca.Function("Q", [s], [Q, ca.jacobian(Q, s)])
        d = self.data
        W = d.mass * d.g
        out, s = [], np.zeros(3)
        for ph in np.atleast_1d(np.asarray(heel, dtype=float)):
            s[1] = ph
            s, q, _ = balance_heave_pitch(F, s, tol_z=1e-10 * W, tol_theta=1e-10 * W * 10, iters=50)
            out.append(-q[1] / W)
        return np.array(out)


def balance_heave_pitch(F: ca.Function, s0, *args, tol_z: float, tol_theta: float, iters: int):
    """Newton on heave and pitch (s[0], s[2]) with the roll s[1] held, ``F(s, *args) -> (Q, ∂Q/∂s)``: from ``s0``
    until |Q_z| < ``tol_z`` [N] and |Q_θ| < ``tol_theta`` [N m] or ``iters`` steps; returns (s, Q, ∂Q/∂s) with Q and
    its Jacobian those of the last state evaluated."""
    s = np.array(s0, dtype=float)
    for _ in range(iters):
        q, J = (np.array(v) for v in F(s, *args))
        q = q.ravel()
        if abs(q[0]) < tol_z and abs(q[2]) < tol_theta:
            break
        s[[0, 2]] -= np.linalg.solve(J[np.ix_([0, 2], [0, 2])], q[[0, 2]])
    return s, q, J


def _direction(chi: float) -> tuple[float, float]:
    """(cos χ, sin χ) with the values of the symmetric headings exact (0, ±1 within :data:`_SYMMETRIC`)."""
    def snap(v):
        return 0.0 if abs(v) < _SYMMETRIC else (float(np.round(v)) if abs(abs(v) - 1) < _SYMMETRIC else float(v))

    return snap(np.cos(chi)), snap(np.sin(chi))


def _check_heading(model: HullModel, chi: float) -> None:
    """A model without the BEM's headings table runs head seas only."""
    if model.any_heading:
        return
    if abs(np.cos(chi) + 1.0) > 1e-9:
        raise ConditionError(f"ship {model.ship!r} has no BEM headings table ([bem] headings_table in its ship.toml): "
                             f"its hull model runs head seas (chi = 180 deg) only, got {np.degrees(chi):g} deg")
