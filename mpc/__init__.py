"""prctl.mpc: roll-prevention controllers (NMPC and baselines), actuators, sensors, estimator, plants in
regular waves and in seas, closed loops, supervision and plant-model mismatch.

Modules (each name below is importable from this package; it is loaded on first use):

* ``actuators``: ``UTank``, ``IdealTank``, ``SpeedActuator``, ``HeadingActuator``, ``default_utank``
* ``closed_loop``: ``Scenario``, ``ClosedLoopResult``, ``run_closed_loop``, ``write_closed_loop``, ``FEEDBACKS``
* ``controllers``: ``RunInfo``, ``EKFObserver``, ``StateObserver``, ``NMPCController``, ``NoControl``, ``LQRTank``,
  ``SpeedRule``
* ``estimator``: ``WaveEKF``, ``EKFTuning``, ``omega_from_encounter``
* ``guidance``: ``StabilityMap``, ``smooth_line``, ``MU_TARGET``
* ``mismatch``: ``Mismatch``, ``PROFILES``, ``draw_mismatch``
* ``nmpc``: ``NMPCConfig``, ``NMPC``, ``ControlStep``, ``StepStatus``
* ``plant``: ``ControlledShip``, ``KINDS``, ``InputBounds``, ``ActuatorKind``, ``ACTUATOR_KINDS``
* ``sea_plant``: ``SeaPlant``, ``sea_condition``
* ``sensors``: ``Measurement``, ``SensorSuite``, ``NOISE_MODELS``, ``imu_sigma``
* ``supervisor``: ``Supervisor``, ``ForcedAlarm``
"""

from __future__ import annotations

from prctl.lazy import lazy_exports

#: public name -> the module that defines it
_WHERE = {
    "UTank": "actuators",
    "IdealTank": "actuators",
    "SpeedActuator": "actuators",
    "HeadingActuator": "actuators",
    "default_utank": "actuators",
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
    "smooth_line": "guidance",
    "MU_TARGET": "guidance",
    "Mismatch": "mismatch",
    "PROFILES": "mismatch",
    "draw_mismatch": "mismatch",
    "NMPCConfig": "nmpc",
    "NMPC": "nmpc",
    "ControlStep": "nmpc",
    "StepStatus": "nmpc",
    "ControlledShip": "plant",
    "KINDS": "plant",
    "InputBounds": "plant",
    "ActuatorKind": "plant",
    "ACTUATOR_KINDS": "plant",
    "SeaPlant": "sea_plant",
    "sea_condition": "sea_plant",
    "Measurement": "sensors",
    "SensorSuite": "sensors",
    "NOISE_MODELS": "sensors",
    "imu_sigma": "sensors",
    "Supervisor": "supervisor",
    "ForcedAlarm": "supervisor",
}

__all__ = sorted(_WHERE)
__getattr__, __dir__ = lazy_exports(__name__, _WHERE)
