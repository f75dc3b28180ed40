"""prctl.analysis: validation, calibration to the tank tests, Floquet analysis and stability charts,
exceedance in irregular seas, the early-warning monitor, continuation of the roll orbits and bifurcation diagrams.

Modules (each name below is importable from this package; it is loaded on first use):

* ``bifurcation``: ``BifurcationSpec``, ``BifurcationResult``, ``ship_shooting_map``, ``bifurcation_diagram``,
  ``SWEEPS``, ``flip_points``, ``branch_rows``, ``special_rows``, ``edge_table``, ``basin``, ``write_rows``,
  ``write_bifurcation``
* ``bistability``: ``bistable_grid``
* ``calibration``: ``CalibrationSettings``, ``CalibrationResult``, ``FactorBatch``, ``Fit``, ``calibrate``,
  ``fit_factors``, ``write_calibration``, ``DEFAULT_BOUNDS``, ``DEFAULT_FACTORS``, ``SERIES``
* ``charts``: ``ChartSpec``, ``ChartResult``, ``stability_chart``, ``amplitude_map``, ``tuning_to_condition``,
  ``boundary``
* ``detection``: ``MonitorConfig``, ``Monitor``, ``Alarm``, ``AlarmLatch``, ``detect_record``, ``weibull_glrt``,
  ``glrt_threshold``, ``phase_correlation``, ``spectral_test``, ``null_indicator_samples``, ``DETECTORS``,
  ``DetectionResult``
* ``exceedance``: ``ExceedanceSpec``, ``ExceedanceResult``, ``exceedance``, ``clopper_pearson``,
  ``poisson_interval``
* ``floquet``: ``PeriodMap``, ``floquet_multipliers``, ``classify``, ``hill_system``, ``hill_monodromy``,
  ``Verdict``
* ``growth``: ``FloquetGrid``, ``floquet_grid``
* ``orbits``: ``ShootingMap``, ``OrbitPoint``, ``Branch``, ``newton_orbit``, ``continue_orbit``
* ``ship_floquet``: ``FloquetResult``, ``ship_period_map``, ``ship_floquet``, ``ship_floquet_batch``
* ``stability``: ``floquet_cases``, ``write_floquet_cases``, ``write_chart``
* ``validation``: ``ValidationRow``, ``ValidationResult``, ``run_validation``, ``write_validation``, ``is_resonant``
"""

from __future__ import annotations

from prctl.lazy import lazy_exports

#: public name -> the module that defines it
_WHERE = {
    "BifurcationSpec": "bifurcation",
    "BifurcationResult": "bifurcation",
    "ship_shooting_map": "bifurcation",
    "bifurcation_diagram": "bifurcation",
    "SWEEPS": "bifurcation",
    "flip_points": "bifurcation",
    "branch_rows": "bifurcation",
    "special_rows": "bifurcation",
    "edge_table": "bifurcation",
    "basin": "bifurcation",
    "write_rows": "bifurcation",
    "write_bifurcation": "bifurcation",
    "bistable_grid": "bistability",
    "CalibrationSettings": "calibration",
    "CalibrationResult": "calibration",
    "FactorBatch": "calibration",
    "Fit": "calibration",
    "calibrate": "calibration",
    "fit_factors": "calibration",
    "write_calibration": "calibration",
    "DEFAULT_BOUNDS": "calibration",
    "DEFAULT_FACTORS": "calibration",
    "SERIES": "calibration",
    "ChartSpec": "charts",
    "ChartResult": "charts",
    "stability_chart": "charts",
    "amplitude_map": "charts",
    "tuning_to_condition": "charts",
    "boundary": "charts",
    "MonitorConfig": "detection",
    "Monitor": "detection",
    "Alarm": "detection",
    "AlarmLatch": "detection",
    "detect_record": "detection",
    "weibull_glrt": "detection",
    "glrt_threshold": "detection",
    "phase_correlation": "detection",
    "spectral_test": "detection",
    "null_indicator_samples": "detection",
    "DETECTORS": "detection",
    "DetectionResult": "detection",
    "ExceedanceSpec": "exceedance",
    "ExceedanceResult": "exceedance",
    "exceedance": "exceedance",
    "clopper_pearson": "exceedance",
    "poisson_interval": "exceedance",
    "PeriodMap": "floquet",
    "floquet_multipliers": "floquet",
    "classify": "floquet",
    "hill_system": "floquet",
    "hill_monodromy": "floquet",
    "Verdict": "floquet",
    "FloquetGrid": "growth",
    "floquet_grid": "growth",
    "ShootingMap": "orbits",
    "OrbitPoint": "orbits",
    "Branch": "orbits",
    "newton_orbit": "orbits",
    "continue_orbit": "orbits",
    "FloquetResult": "ship_floquet",
    "ship_period_map": "ship_floquet",
    "ship_floquet": "ship_floquet",
    "ship_floquet_batch": "ship_floquet",
    "floquet_cases": "stability",
    "write_floquet_cases": "stability",
    "write_chart": "stability",
    "ValidationRow": "validation",
    "ValidationResult": "validation",
    "run_validation": "validation",
    "write_validation": "validation",
    "is_resonant": "validation",
}

__all__ = sorted(_WHERE)
__getattr__, __dir__ = lazy_exports(__name__, _WHERE)

# names that are also submodules' names: bound now, so that importing the submodule cannot shadow them
from .exceedance import exceedance as exceedance  # noqa: E402
from .ship_floquet import ship_floquet as ship_floquet  # noqa: E402
