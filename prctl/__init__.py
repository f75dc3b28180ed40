"""prctl: parametric roll resonance of ships.

The 3-DOF container-ship benchmark of Holden et al. (2007) built symbolically in CasADi, its simulation
and validation, Floquet stability analysis (``prctl.analysis``) and roll-prevention NMPC (``prctl.mpc``).
"""

from .errors import ConditionError, DataError, OutOfTableError, PrctlError, UnknownExperimentError
from .linear import linearize, natural_modes
from .model import Condition, ShipModel
from .simulate import SimulationResult, simulate, simulate_batch
from .tables import load_ship_data
from .waves import encounter_frequency

__version__ = "0.1.0"

__all__ = [
    "Condition",
    "ConditionError",
    "DataError",
    "OutOfTableError",
    "PrctlError",
    "ShipModel",
    "SimulationResult",
    "UnknownExperimentError",
    "encounter_frequency",
    "linearize",
    "load_ship_data",
    "natural_modes",
    "simulate",
    "simulate_batch",
]
