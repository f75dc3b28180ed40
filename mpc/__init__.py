"""prctl.mpc: roll-prevention controllers (NMPC and baselines), estimator, guidance, closed loops,
supervision and plant-model mismatch. The ship with its actuators (the plant) and its sensors are physics that
the analysis needs too, so they sit in the core: :mod:`prctl.plant.actuators`, :mod:`prctl.plant.actuated_ship`,
:mod:`prctl.plant.sea_plant`, :mod:`prctl.plant.sensors`.

Modules (each name below is importable from this package; it is loaded on first use):

* ``closed_loop``: ``Scenario``, ``ClosedLoopResult``, ``run_closed_loop``, ``write_closed_loop``, ``FEEDBACKS``
* ``controllers``: ``RunInfo``, ``EKFObserver``, ``StateObserver``, ``NMPCController``, ``NoControl``, ``LQRTank``,
  ``SpeedRule``
* ``estimator``: ``WaveEKF``, ``EKFTuning``, ``omega_from_encounter``
* ``guidance``: ``StabilityMap``, ``ModelStabilityMap``, ``smooth_line``, ``MU_TARGET``, ``basin_line``,
  ``GuidanceLine``, ``GUIDANCES``, ``default_guidance``, ``check_guidance``
* ``mismatch``: ``Mismatch``, ``PROFILES``, ``draw_mismatch``
* ``nmpc``: ``NMPCConfig``, ``NMPC``, ``ControlStep``, ``StepStatus``
* ``studies``: ``CompareSpec``, ``RobustSpec``, ``scenario``, ``run_scenario``, ``compare_controllers``,
  ``robust_study``, ``Loops``, ``judge_run``, ``stability_map``, ``guidance_map``,
  ``guidance_grid``, ``guidance_outcome``, ``shared_loops``, ``CONTROLLERS``, ``ACTUATORS``,
  ``actuator_names``
* ``supervisor``: ``Supervisor``, ``ForcedAlarm``
"""

from __future__ import annotations

from prctl._runtime.lazy import lazy_exports

#: public name -> the module that defines it
_WHERE = {
    "Scenario": "closed_loop",
    "ClosedLoopResult": "closed_loop",
    "run_closed_loop": "closed_loop",
    "write_closed_loop": "closed_loop",
    "FEEDBACKS": "closed_loop",
    "RunInfo": "controllers",
    "EKFObserver": "controllers",
    "StateObserver": "controllers",
    "NMPCController": "controllers",
    "NoControl": "controllers",
    "LQRTank": "controllers",
    "SpeedRule": "controllers",
    "WaveEKF": "estimator",
    "EKFTuning": "estimator",
    "omega_from_encounter": "estimator",
    "StabilityMap": "guidance",
    "ModelStabilityMap": "guidance",
    "smooth_line": "guidance",
    "MU_TARGET": "guidance",
    "basin_line": "guidance",
    "GuidanceLine": "guidance",
    "GUIDANCES": "guidance",
    "default_guidance": "guidance",
    "check_guidance": "guidance",
    "Mismatch": "mismatch",
    "PROFILES": "mismatch",
    "draw_mismatch": "mismatch",
    "NMPCConfig": "nmpc",
    "NMPC": "nmpc",
    "ControlStep": "nmpc",
    "StepStatus": "nmpc",
    "CompareSpec": "studies",
    "RobustSpec": "studies",
    "scenario": "studies",
    "run_scenario": "studies",
    "compare_controllers": "studies",
    "robust_study": "studies",
    "Loops": "studies",
    "judge_run": "studies",
    "stability_map": "studies",
    "guidance_map": "studies",
    "guidance_grid": "studies",
    "guidance_outcome": "studies",
    "shared_loops": "studies",
    "CONTROLLERS": "studies",
    "ACTUATORS": "studies",
    "actuator_names": "studies",
    "Supervisor": "supervisor",
    "ForcedAlarm": "supervisor",
}

__all__ = sorted(_WHERE)
__getattr__, __dir__ = lazy_exports(__name__, _WHERE)
