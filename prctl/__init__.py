"""prctl: parametric roll resonance of ships.

The 3-DOF container-ship benchmark of Holden et al. (2007) built symbolically in CasADi, its simulation in
regular waves and in seas of components (``prctl.seas.spectra``, ``prctl.simulation.sea_runs``), validation, Floquet
stability,
exceedance, early warning and continuation (``prctl.analysis``), roll-prevention NMPC (``prctl.mpc``) and the
application layer (``prctl.app``: CLI, reports, sweeps).
"""

from prctl.errors import ConditionError, DataError, OutOfTableError, PrctlError, UnknownExperimentError
from prctl.model.linearisation import linearize, natural_modes
from prctl.model.tables import load_ship_data
from prctl.model.third_order import Condition, ShipModel
from prctl.seas.spectra import Jonswap, PiersonMoskowitz, Sea
from prctl.seas.waves import encounter_frequency
from prctl.simulation.sea_runs import SeaRun, sea_statistics, simulate_sea
from prctl.simulation.simulator import SimulationResult, simulate, simulate_batch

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
