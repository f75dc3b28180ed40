"""One resolver from options to a :class:`~prctl.model.third_order.Condition` (CLI, sweeps, basins, closed loops).

Every option given is used or refused, never ignored: an experiment's initial heave and roll are replaced by
``z0``/``phi0`` when those are given; a custom condition needs ω, U and A_w; the heading must lie within the head-sea
model's range and the wave must not break; the coefficients must cover (ω, U) — unless ``extrapolate``.
"""

from __future__ import annotations

import numpy as np

from prctl.errors import ConditionError
from prctl.model.third_order import Condition, ShipModel
from prctl.seas.waves import BREAKING_STEEPNESS, HEAD_SEA_RANGE, HEAD_SEAS, heading_offset, steepness

__all__ = ["resolve_condition", "check_heading", "check_breaking", "DEFAULT_PHI0"]

#: initial roll of a custom condition when none is given [rad]: the upright state is an equilibrium, so a run
#: started at exactly φ0 = 0 stays upright even where it is unstable (Floquet).
DEFAULT_PHI0 = float(np.radians(0.5))


def check_heading(chi: float, extrapolate: bool = False, *, name: str = "heading") -> None:
    """Headings more than 30° off head seas are outside the head-sea model unless ``extrapolate``; ``name``
    labels the value in the message (the CLI: ``--chi-deg``)."""
    off = heading_offset(chi)
    if off > HEAD_SEA_RANGE + 1e-12 and not extrapolate:
        raise ConditionError(f"{name} {np.degrees(chi):g} deg is {np.degrees(off):.1f} deg off head seas; the model "
                             f"is for head seas (within {np.degrees(HEAD_SEA_RANGE):.0f} deg of 180); extrapolate "
                             "(--extrapolate) to run anyway")


def check_breaking(A_w: float, omega: float, *, name: str = "A_w") -> None:
    """A regular wave (or component) steeper than H/λ = 0.142 breaks: outside any wave model; ``name`` labels
    the amplitude in the message (the CLI: ``--A-w``)."""
    st = float(steepness(A_w, omega))
    if st > BREAKING_STEEPNESS:
        raise ConditionError(f"{name} {A_w:g} m at omega {omega:g} rad/s is a wave of steepness H/lambda = {st:.3f} > "
                             f"{BREAKING_STEEPNESS} (it breaks): outside any wave model")


def resolve_condition(model: ShipModel, *, exp=None, omega=None, U=None, A_w=None, chi: float = HEAD_SEAS,
                      z0: float | None = None, phi0: float | None = None, extrapolate: bool = False,
                      check_range: bool = True) -> Condition:
    """The condition of experiment ``exp`` (its Table 6-7 values, ``z0``/``phi0`` [m, rad] replacing the initial
    state when given) or of ``omega`` [rad/s], ``U`` [m/s], ``A_w`` [m] (initial heave ``z0`` default 0, roll
    ``phi0`` default :data:`DEFAULT_PHI0`), checked: heading, breaking, and (``check_range``) the coefficients'
    range unless ``extrapolate``."""
    if exp is not None:
        if any(v is not None for v in (omega, U, A_w)):
            raise ConditionError("give either an experiment or omega/U/A_w, not both")
        c = model.condition(exp)
        cond = Condition(omega=c.omega, U=c.U, A_w=c.A_w, chi=chi, z0=c.z0 if z0 is None else z0,
                         phi0=c.phi0 if phi0 is None else phi0,
                         label=c.label)
    else:
        missing = [n for n, v in (("omega", omega), ("U", U), ("A_w", A_w)) if v is None]
        if missing:
            raise ConditionError(f"give an experiment, or all of omega, U, A_w (missing {', '.join(missing)})")
        cond = Condition(omega=float(omega), U=float(U), A_w=float(A_w), chi=chi, z0=0.0 if z0 is None else float(z0),
                         phi0=DEFAULT_PHI0 if phi0 is None else float(phi0), label="custom")
    check_heading(cond.chi, extrapolate)
    check_breaking(cond.A_w, cond.omega)
    if check_range:
        model.coefficients.check(cond.omega, cond.U, extrapolate=extrapolate)
    return cond
