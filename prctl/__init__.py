"""prctl: parametric roll resonance of ships.

The 3-DOF container-ship benchmark of Holden et al. (2007) built symbolically in CasADi, its simulation in
regular waves and in seas of components (``prctl.seas``, ``prctl.irregular``), validation, Floquet stability,
exceedance, early warning and continuation (``prctl.analysis``), roll-prevention NMPC (``prctl.mpc``) and the
application layer (``prctl.app``: CLI, reports, sweeps).
"""

from .errors import ConditionError, DataError, OutOfTableError, PrctlError, UnknownExperimentError
from .irregular import SeaRun, sea_statistics, simulate_sea
from .linear import linearize, natural_modes
from .model import Condition, ShipModel
from .seas import Jonswap, PiersonMoskowitz, Sea
from .simulate import SimulationResult, simulate, simulate_batch
from .tables import load_ship_data
from .waves import encounter_frequency

__version__ = "0.1.0"

__all__ = [
    "Condition",
    "ConditionError",
    "Jonswap",
    "PiersonMoskowitz",
    "Sea",
    "SeaRun",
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
    "sea_statistics",
    "simulate",
    "simulate_batch",
    "simulate_sea",
]
