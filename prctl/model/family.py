"""Model families: the interface every ship model implements, and the registry of families by name.

Two families exist:

* ``"3rd-order"``: the paper's 3rd-order model of eq. (2) with condition-dependent coefficients
  (:class:`prctl.model.third_order.ShipModel`; the benchmark, the default for the paper's ship);
* ``"hull"``: forces from the instantaneous wetted hull, radiation by Cummins' equation, Ikeda's viscous roll
  damping (:class:`prctl.model.hull_model.HullModel`; for every ship with a hull).

A family is one module: a class that satisfies :class:`ModelFamily` and a builder registered with
:func:`register_family` (``builder(ship) -> model``; the builder of the hull family lives in the hull layer, which
knows the geometry). The simulator (:func:`prctl.simulation.simulator.simulate_batch`) needs only this interface, so a
new
family runs through it unchanged (``tests/test_family.py`` adds a toy family in the test file alone).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol, runtime_checkable

import casadi as ca
import numpy as np

from prctl.errors import ConditionError

__all__ = ["ModelFamily", "register_family", "family_builder", "FAMILIES", "DEFAULT_FAMILY"]

#: the family a ship gets when none is asked for
DEFAULT_FAMILY = "3rd-order"


@runtime_checkable
class ModelFamily(Protocol):
    """What the simulator and the CLI's simulate need of a ship model.

    Attributes
    ----------
    family : str
        The family's registered name (every result names it).
    ship : str
        The ship's name.
    state_labels : tuple of str
        The state's labels; the first seven are always ``z, phi, theta, z_dot, phi_dot, theta_dot, psi`` (SI),
        internal states (e.g. radiation memory) follow.
    n_states : int
    f : casadi.Function
        ``f(x, u, p) -> ẋ`` (u = [K_u], an external roll moment [N m]) for one regular wave.
    functions : prctl._runtime.cache.FunctionCache
        Functions built for this model (simulator batches, ...).
    """

    family: str
    ship: str
    state_labels: tuple[str, ...]
    n_states: int
    f: ca.Function

    def parameters_many(self, conds: Sequence, *, extrapolate: bool = False) -> list[tuple[np.ndarray, bool]]:
        """The parameter vector of ``f`` for each condition and whether it left the model's data range."""
        ...

    def initial_state(self, cond) -> np.ndarray:
        """The state at t = 0 of a run in condition ``cond`` (its z0 and phi0, the rest at rest)."""
        ...

    def roll_natural_frequency(self) -> float:
        """ω_0 [rad/s] of the upright ship in calm water."""
        ...


#: name -> builder(ship) -> model
FAMILIES: dict[str, Callable] = {}


def register_family(name: str, builder: Callable) -> None:
    """Register a family's builder under ``name`` (a second registration of the same name replaces the first)."""
    if not name or not isinstance(name, str):
        raise ValueError("a model family needs a non-empty name")
    FAMILIES[name] = builder


def family_builder(name: str) -> Callable:
    """The builder of family ``name``, or a :class:`ConditionError` naming the registered ones."""
    if name not in FAMILIES:
        raise ConditionError(f"unknown model family {name!r}; choose one of {', '.join(sorted(FAMILIES))}")
    return FAMILIES[name]
