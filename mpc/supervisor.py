"""Supervision: an onset alarm engages a roll-prevention controller, quiet disengages it.

:class:`Supervisor` wraps any controller of :mod:`prctl.mpc.controllers` and has the same interface, so the
closed loop (:func:`~prctl.mpc.closed_loop.run_closed_loop`) runs it unchanged. Every sensor sample goes to
the wrapped controller's observer (its estimate is converged when it is engaged) and to the alarm, an object
with ``update(t, roll, pitch, heave) -> list of alarms`` — the onset monitor
:class:`prctl.analysis.detection.Monitor` fits (the app layer joins the two; this layer does not import
analysis). While disengaged the supervisor applies the controller's idle input (no tank force or pump, the
ordered speed); on an alarm of one of ``detectors`` it engages; it disengages when no alarm came for
``quiet_s`` seconds and the measured roll stayed within ``quiet_roll_deg`` over that time.

**Operator guidance from a polar map** (``advisor``: a :class:`PolarAdvisor` on a
:class:`prctl.plant.polar_map.PolarMap`). On every engagement the supervisor logs the map's nearest safe (speed,
heading) from the present point (the ordered speed and heading): time, present point, the advised point with its
p_exceed and interval. The plants of a supervised run hold the heading (a heading change in a sea is not modelled),
so the heading part is always advice to the operator; the speed part is actuated only by the
:class:`~prctl.mpc.controllers.PolarSpeedOrder` controller (``--controller polar`` with the speed actuator), which
orders the nearest safe speed at the present heading inside the speed actuator's range (the log names it).

:class:`ForcedAlarm` is the alarm always on (the supervised loop is then the unsupervised one, sample for
sample) or always off (no control).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from prctl.errors import ConditionError
from prctl.plant.sensors import Measurement

from .nmpc import ControlStep

__all__ = ["Supervisor", "ForcedAlarm", "PolarAdvisor"]


class PolarAdvisor:
    """The nearest safe (speed, heading) of a polar map at a present point, with the settings of the search.

    Parameters
    ----------
    polar_map : prctl.plant.polar_map.PolarMap
    max_risk : float
        Safe: the cell's ``p_high`` is at most this.
    speed_scale_m_s, heading_scale_deg : float
        The metric (:meth:`~prctl.plant.polar_map.PolarMap.nearest_safe`).
    """

    def __init__(self, polar_map, *, max_risk: float, speed_scale_m_s: float, heading_scale_deg: float):
        self.map = polar_map
        self.max_risk = float(max_risk)
        self.metric = {"speed_scale_m_s": float(speed_scale_m_s), "heading_scale_deg": float(heading_scale_deg)}
        polar_map.nearest_safe(0.0, 180.0, max_risk=self.max_risk, **self.metric)  # the settings' own checks

    def advise(self, U: float, chi: float):
        """The operator's advice at speed ``U`` [m/s] and heading ``chi`` [rad] (turns allowed)."""
        return self.map.nearest_safe(float(U), _deg(chi), max_risk=self.max_risk, **self.metric)

    def speed_only(self, U: float, chi: float, speed_range_m_s: tuple[float, float]):
        """The nearest safe speed at the present heading inside ``speed_range_m_s`` (what a speed actuator can
        do)."""
        return self.map.nearest_safe(float(U), _deg(chi), max_risk=self.max_risk, turn=False,
                                     speed_range_m_s=speed_range_m_s, **self.metric)

    def settings(self) -> dict:
        return {"max_risk": self.max_risk, **self.metric, "map": self.map.provenance()}


def _deg(chi: float) -> float:
    """A heading [rad] in [0, 360) deg, rounded to 1e-9 deg (π is 180, not 180 + 3e-14)."""
    return round(float(np.degrees(chi)) % 360.0, 9) % 360.0


def _cell(c):
    return None if c is None else {k: c[k] for k in ("speed_m_s", "heading_deg", "p_exceed", "p_low", "p_high")}


class ForcedAlarm:
    """An alarm that is always on (``on=True``) or never (``on=False``)."""

    def __init__(self, on: bool):
        self.on = bool(on)

    def update(self, t, roll, pitch, heave=0.0) -> list:
        return []


class Supervisor:
    """Engage ``controller`` on an alarm of ``alarm``; disengage after ``quiet_s`` of quiet.

    Parameters
    ----------
    controller : a controller (``start``, ``observe``, ``control``, ``idle``, ``Ts``, ``name``)
    alarm : object with ``update(t, roll, pitch, heave)`` returning the alarms that sample raised
    detectors : tuple of str
        Alarms of these detectors engage (items without a ``detector`` attribute always do).
    engage_roll_deg : float, optional
        A plain rule beside the alarm: engage when the measured |φ| exceeds it [deg].
    alarm_min_roll_deg : float, optional
        An alarm engages only if the measured max |φ| over the last ``window_s`` seconds reached it [deg]
        (fewer engagements for a roll too small to matter).
    quiet_s : float
        Disengage after this long without an alarm and with |φ| ≤ ``quiet_roll_deg`` [s].
    quiet_roll_deg : float
    advisor : PolarAdvisor, optional
        On every engagement, log the polar map's advice at the ordered speed and heading (``advice``).
    """

    def __init__(self, controller, alarm, *, detectors=("glrt", "spectral", "combined"), quiet_s: float = 300.0,
                 quiet_roll_deg: float = 3.0, engage_roll_deg: float | None = None,
                 alarm_min_roll_deg: float | None = None, window_s: float = 60.0,
                 advisor: PolarAdvisor | None = None):
        if not (quiet_s > 0 and quiet_roll_deg > 0):
            raise ConditionError("quiet_s and quiet_roll_deg must be positive")
        if engage_roll_deg is not None and not engage_roll_deg > 0:
            raise ConditionError("engage_roll_deg must be positive")
        #: a plain rule beside the alarm: engage once the measured |φ| exceeds this [rad] (None: alarm only)
        self.engage_roll = None if engage_roll_deg is None else float(np.radians(engage_roll_deg))
        if alarm_min_roll_deg is not None and not alarm_min_roll_deg > 0:
            raise ConditionError("alarm_min_roll_deg must be positive")
        #: an alarm engages only if the measured max |φ| over the last ``window_s`` reached this [rad]
        self.alarm_min_roll = None if alarm_min_roll_deg is None else float(np.radians(alarm_min_roll_deg))
        self.window_s = float(window_s)
        self._recent: deque = deque()  # (t, |φ|) over the last window
        self.inner = controller
        self.alarm = alarm
        self.detectors = tuple(detectors)
        self.quiet_s = float(quiet_s)
        self.quiet_roll = float(np.radians(quiet_roll_deg))
        self.Ts = controller.Ts
        self.name = f"supervised-{controller.name}"
        self.forced = alarm.on if isinstance(alarm, ForcedAlarm) else None
        self.engaged = False
        self.engagements: list[list] = []
        self.alarm_times: list[float] = []
        self._loud: deque = deque()  # times of samples with |φ| above the quiet level
        self.advisor = advisor
        #: the polar map's advice, one entry per engagement (time, present point, advised point, what is actuated)
        self.advice: list[dict] = []
        self._present: tuple[float, float] | None = None

    @property
    def observer(self):
        return self.inner.observer

    @property
    def model(self):
        return self.inner.model

    @property
    def guidance(self):
        """The inner controller's speed/heading guidance (None if it has none)."""
        return getattr(self.inner, "guidance", None)

    @property
    def guidance_log(self):
        return getattr(self.inner, "guidance_log", [])

    def _engage(self, t: float):
        if not self.engaged:
            self.engaged = True
            self.engagements.append([t, None])
            if self.advisor is not None:
                self._advise(t)

    def _advise(self, t: float):
        """Log the map's advice at the present point (the ordered speed and heading: disengaged, the ship sails
        at its orders)."""
        U, chi = self._present
        a = self.advisor.advise(U, chi)
        act = getattr(self.inner, "polar_order", None)
        entry = {"t_s": float(t), "present": {"speed_m_s": float(U), "heading_deg": _deg(chi)},
                 "present_cell": a.at_cell, "outside_map": a.outside, "advised": _cell(a.safe), "change": a.change,
                 "alternatives": list(a.alternatives), "reason": a.reason,
                 "heading": "advised to the operator (the supervised plant holds its heading)"}
        if act is None:
            entry["speed"] = (f"advised to the operator; the engaged controller ({self.inner.name}) acts by its "
                              "own rule, not by the map")
            entry["actuated"] = None
        else:
            entry["speed"] = f"actuated by the polar controller: {act['what']}"
            entry["actuated"] = act
        self.advice.append(entry)

    def start(self, meas: Measurement, info):
        self._present = (float(info.U_ord), float(info.chi_ord))
        self.inner.start(meas, info)
        if self.forced:
            self._engage(meas.t)

    def observe(self, meas: Measurement, u_applied):
        self.inner.observe(meas, u_applied)
        t = meas.t
        roll = meas.get("phi")
        pitch = meas.get("theta")
        heave = meas.get("z") if "z" in meas.labels else 0.0
        raised = self.alarm.update(t, roll, pitch, heave)
        self._recent.append((t, abs(roll)))
        while self._recent and self._recent[0][0] < t - self.window_s:
            self._recent.popleft()
        if raised and self.alarm_min_roll is not None and max(a for _, a in self._recent) < self.alarm_min_roll:
            raised = []  # an alarm on a roll too small to matter does not engage
        alarmed = any(getattr(a, "detector", None) in self.detectors or not hasattr(a, "detector") for a in raised)
        rule = self.engage_roll is not None and abs(roll) > self.engage_roll and self.forced is None
        if alarmed or rule:
            self.alarm_times.append(t)
            if self.forced is None:
                self._engage(t)
        if abs(roll) > self.quiet_roll:
            self._loud.append(t)
        while self._loud and self._loud[0] < t - self.quiet_s:
            self._loud.popleft()
        if self.engaged and self.forced is None:
            since = t - self.engagements[-1][0]
            last_alarm = self.alarm_times[-1] if self.alarm_times else -np.inf
            if since >= self.quiet_s and t - last_alarm >= self.quiet_s and not self._loud:
                self.engaged = False
                self.engagements[-1][1] = t

    def control(self, t, u_prev) -> ControlStep:
        if self.engaged:
            return self.inner.control(t, u_prev)
        return ControlStep(u=self.inner.idle(), status="standby", solve_time=0.0)

    def idle(self) -> np.ndarray:
        return self.inner.idle()

    def summary(self, t_end: float) -> dict:
        """Engagements (on/off times), their count and the time engaged [s]."""
        spans = [(a, t_end if b is None else b) for a, b in self.engagements]
        return {"engagements": [[a, b] for a, b in self.engagements], "n_engagements": len(self.engagements),
                "time_engaged_s": float(sum(b - a for a, b in spans)), "alarms": len(self.alarm_times),
                "detectors": list(self.detectors), "quiet_s": self.quiet_s,
                "engage_roll_deg": None if self.engage_roll is None else float(np.degrees(self.engage_roll)),
                "alarm_min_roll_deg": None if self.alarm_min_roll is None else float(np.degrees(self.alarm_min_roll)),
                "quiet_roll_deg": float(np.degrees(self.quiet_roll)),
                **({} if self.advisor is None else {"polar_guidance": self.advisor.settings(),
                                                      "polar_advice": self.advice})}
