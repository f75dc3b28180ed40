"""prctl.analysis: validation, calibration to the tank tests, Floquet analysis and stability charts,
exceedance in irregular seas, the early-warning monitor, continuation of the roll orbits and bifurcation diagrams.

Modules (each name below is importable from this package; it is loaded on first use). The Floquet theory of the
upright orbit is physics the controllers need too (guidance, judging a run), so it sits in the core and is
re-exported here:

* ``bifurcation``: ``BifurcationSpec``, ``BifurcationResult``, ``ship_shooting_map``, ``bifurcation_diagram``,
  ``SWEEPS``, ``flip_points``, ``branch_rows``, ``special_rows``, ``edge_table``, ``basin``, ``BasinResult``,
  ``write_basin``,
  ``write_rows``, ``write_bifurcation``
* ``prctl.stability.bistability`` (core, re-exported): ``bistable_grid``, ``capture_grid``
* ``calibration``: ``CalibrationSettings``, ``CalibrationResult``, ``FactorBatch``, ``Fit``, ``calibrate``,
  ``fit_factors``, ``write_calibration``, ``DEFAULT_BOUNDS``, ``DEFAULT_FACTORS``, ``SERIES``
* ``charts``: ``ChartSpec``, ``ChartResult``, ``stability_chart``, ``amplitude_map``, ``tuning_to_condition``,
  ``boundary``
* ``detection``: ``MonitorConfig``, ``Monitor``, ``Alarm``, ``AlarmLatch``, ``detect_record``, ``weibull_glrt``,
  ``glrt_threshold``, ``phase_correlation``, ``spectral_test``, ``null_indicator_samples``, ``DETECTORS``,
  ``DetectionResult``
* ``exceedance``: ``ExceedanceSpec``, ``ExceedanceResult``, ``exceedance``, ``clopper_pearson``,
  ``poisson_interval``
* ``prctl.stability.floquet`` (core, re-exported): ``PeriodMap``, ``floquet_multipliers``, ``classify``,
  ``hill_system``,
  ``hill_monodromy``, ``HillMap``, ``Verdict``
* ``prctl.stability.growth_grid`` (core, re-exported): ``FloquetGrid``, ``floquet_grid``
* ``monitor_eval``: ``read_series``, ``check_series``, ``run_detect``, ``evaluate_monitor``, ``Record``,
  ``measure_record``, ``forced_roll_function``, ``FORCED_WARMUP_S``
* ``orbits``: ``ShootingMap``, ``ArclengthSettings``, ``OrbitPoint``, ``Branch``, ``newton_orbit``, ``continue_orbit``
* ``prctl.stability.ship_floquet`` (core, re-exported): ``FloquetResult``, ``ship_period_map``, ``ship_floquet``,
  ``ship_floquet_batch``
* ``stability``: ``floquet_cases``, ``write_floquet_cases``, ``write_chart``
* ``tank_chart``: ``tank_chart``, ``write_tank_chart``, ``tank_modes``
* ``validation``: ``ValidationRow``, ``ValidationResult``, ``run_validation``, ``write_validation``, ``is_resonant``,
  ``tank_scores``
"""

from __future__ import annotations

from prctl._runtime.lazy import lazy_exports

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
    "write_basin": "bifurcation",
    "BasinResult": "bifurcation",
    "write_rows": "bifurcation",
    "write_bifurcation": "bifurcation",
    "bistable_grid": "prctl.stability.bistability",
    "capture_grid": "prctl.stability.bistability",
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
    "PeriodMap": "prctl.stability.floquet",
    "floquet_multipliers": "prctl.stability.floquet",
    "classify": "prctl.stability.floquet",
    "hill_system": "prctl.stability.floquet",
    "hill_monodromy": "prctl.stability.floquet",
    "HillMap": "prctl.stability.floquet",
    "Verdict": "prctl.stability.floquet",
    "FloquetGrid": "prctl.stability.growth_grid",
    "floquet_grid": "prctl.stability.growth_grid",
    "read_series": "monitor_eval",
    "check_series": "monitor_eval",
    "run_detect": "monitor_eval",
    "evaluate_monitor": "monitor_eval",
    "Record": "monitor_eval",
    "measure_record": "monitor_eval",
    "forced_roll_function": "monitor_eval",
    "FORCED_WARMUP_S": "monitor_eval",
    "ShootingMap": "orbits",
    "ArclengthSettings": "orbits",
    "OrbitPoint": "orbits",
    "Branch": "orbits",
    "newton_orbit": "orbits",
    "continue_orbit": "orbits",
    "FloquetResult": "prctl.stability.ship_floquet",
    "ship_period_map": "prctl.stability.ship_floquet",
    "ship_floquet": "prctl.stability.ship_floquet",
    "ship_floquet_batch": "prctl.stability.ship_floquet",
    "floquet_cases": "stability",
    "write_floquet_cases": "stability",
    "write_chart": "stability",
    "tank_chart": "tank_chart",
    "write_tank_chart": "tank_chart",
    "tank_modes": "tank_chart",
    "ValidationRow": "validation",
    "ValidationResult": "validation",
    "run_validation": "validation",
    "write_validation": "validation",
    "is_resonant": "validation",
    "tank_scores": "validation",
}

__all__ = sorted(_WHERE)
__getattr__, __dir__ = lazy_exports(__name__, _WHERE)

# a name that is also a submodule's name: bound now, so that importing the submodule cannot shadow it
from .exceedance import exceedance as exceedance  # noqa: E402
