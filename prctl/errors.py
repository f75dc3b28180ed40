"""Exception types of prctl.

Every error that prctl raises on bad input derives from :class:`PrctlError`, so callers (and the CLI)
can report it as one readable line instead of a traceback.
"""

from __future__ import annotations


class PrctlError(ValueError):
    """Base class of prctl's input and data errors."""


class DataError(PrctlError):
    """A data file is missing, malformed or inconsistent."""


class ConditionError(PrctlError):
    """A sea state, speed or initial condition is invalid (NaN, negative amplitude, ...)."""


class OutOfTableError(ConditionError):
    """A frequency or speed lies outside the tabulated range and extrapolation was not requested."""


def finite_number(name: str, v) -> float:
    """``float(v)``, or a :class:`ConditionError` naming ``name`` when ``v`` is not a finite number."""
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ConditionError(f"{name} must be a number, got {v!r}") from None
    if f != f or f in (float("inf"), float("-inf")):
        raise ConditionError(f"{name} must be finite, got {v!r}")
    return f


class UnknownExperimentError(PrctlError):
    """An experiment id is not one of the 22 of Table 6."""
