"""Calm-water linearisation of the ship model as a python-control state-space system."""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from prctl.model.third_order import Condition, ShipModel

__all__ = ["linearize", "NaturalMode", "natural_modes"]

_LIN_STATES = ("z", "phi", "theta", "z_dot", "phi_dot", "theta_dot")


def linearize(model: ShipModel, omega: float, U: float, *, extrapolate: bool = False) -> control.StateSpace:
    """Linear calm-water model about rest, with the coefficients of the condition (ω, U).

    ẋ = A x + B K_u, y = x, x = [z, φ, θ, ż, φ̇, θ̇] (SI), input K_u the external roll moment [N m].
    The Jacobians come from the CasADi model (``model.jac_x``/``jac_u``); A_w = 0 (calm water), so
    the wave phase drops out.
    """
    cond = Condition(omega=omega, U=U, A_w=0.0)
    p, _ = model.parameters(cond, extrapolate=extrapolate)
    x0 = np.zeros(7)
    A = np.array(model.jac_x(x0, 0.0, p))[:6, :6]
    B = np.array(model.jac_u(x0, 0.0, p))[:6, :]
    return control.ss(A, B, np.eye(6), np.zeros((6, 1)), states=list(_LIN_STATES), inputs=["K_u"],
                      outputs=list(_LIN_STATES), name="ship_calm_water")


@dataclass(kw_only=True, frozen=True)
class NaturalMode:
    """One oscillatory mode of the calm-water linear model.

    Attributes
    ----------
    dof : str
        ``"heave"``, ``"roll"`` or ``"pitch"``.
    omega_n : float
        Undamped natural frequency of the coupled mode [rad/s] (|λ|).
    zeta : float
        Damping ratio [-] (−Re λ / |λ|).
    omega_uncoupled : float
        sqrt(stiffness / (mass + added mass)) of that DOF alone [rad/s].
    period : float
        2π/ω_n [s].
    """

    dof: str
    omega_n: float
    zeta: float
    omega_uncoupled: float

    @property
    def period(self) -> float:
        return 2 * np.pi / self.omega_n


def natural_modes(model: ShipModel, omega: float, U: float, *, extrapolate: bool = False) -> list[NaturalMode]:
    """Heave, roll and pitch natural frequencies and damping ratios of the linearised model."""
    sys = linearize(model, omega, U, extrapolate=extrapolate)
    c = model.coefficients.as_dict(omega, U, extrapolate=extrapolate)
    r, m = model.restoring, model.rigid
    unc = {
        "heave": np.sqrt(r["Z_z"] / (m["m"] + c["A33"])),
        "roll": np.sqrt(r["K_ph"] / (m["I_x"] + c["A44"])),
        "pitch": np.sqrt(r["M_th"] / (m["I_y"] + c["A55"])),
    }
    lam = np.linalg.eigvals(sys.A)
    lam = lam[lam.imag > 0]
    # roll decouples in calm water: its pair has an eigenvector purely in (phi, phi_dot)
    w, V = np.linalg.eig(sys.A)
    modes = []
    used = set()
    for k in np.flatnonzero(w.imag > 0):
        v = np.abs(V[:, k])
        roll_share = (v[1] + v[4]) / v.sum()
        wn, zeta = abs(w[k]), -w[k].real / abs(w[k])
        if roll_share > 0.99:
            dof = "roll"
        else:
            cand = [d for d in ("heave", "pitch") if d not in used]
            dof = min(cand, key=lambda d: abs(unc[d] - wn))
        used.add(dof)
        modes.append(NaturalMode(dof=dof, omega_n=float(wn), zeta=float(zeta), omega_uncoupled=float(unc[dof])))
    order = {"heave": 0, "roll": 1, "pitch": 2}
    return sorted(modes, key=lambda mo: order[mo.dof])
