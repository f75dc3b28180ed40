"""Closed loops: a plant and a controller that are separate objects, joined by sensors only.

* The **plant** is a :class:`ControlledShip` of the *true* ship (the scenario's mismatch applied to the
  paper's coefficients; the U-tank with its end stop), integrated by RK4 at its own step ``h_plant``; or the
  ship's hull model with the actuator (:class:`~prctl.plant.hull_plant.HullPlant`, ``prctl mpc --model hull``),
  while the controller keeps the 3rd-order model (every result says ``plant_model`` and ``controller_model``).
* The **controller** has its own model (the paper's ship) and sees :class:`Measurement` samples every
  ``dt_sensor`` seconds: noisy heave, roll, pitch, rates and the actuator's own states (output feedback), or,
  only when the scenario says ``feedback="state"`` (and the results are labelled so), the plant's exact state
  and wave.
* A :class:`Scenario` (condition, mode, durations, feedback, noise, mismatch, seed) flows through the run as
  one value; the controller gets what a ship would know of it (:class:`RunInfo`: its orders and a sea
  prior that is wrong by the scenario's prior errors).
"""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from prctl._runtime.formats import write_csv
from prctl.errors import ConditionError
from prctl.model.third_order import Condition
from prctl.plant.actuated_ship import ACTUATOR_KINDS, ControlledShip
from prctl.plant.sensors import Measurement, SensorSuite
from prctl.seas.spectra import Sea
from prctl.seas.waves import encounter_frequency

from .controllers import RunInfo
from .mismatch import Mismatch

__all__ = ["Scenario", "ClosedLoopResult", "run_closed_loop", "write_closed_loop", "FEEDBACKS"]

FEEDBACKS = ("output", "state")


@dataclass(kw_only=True, frozen=True)
class Scenario:
    """One closed-loop run.

    Attributes
    ----------
    condition : Condition
        The true sea and the ordered speed and heading.
    mode : {"prevention", "recovery"}
        Prevention: the controller acts from t = 0; recovery: from ``t_engage`` (roll builds up before; a
        U-tank's valves are closed, its fluid locked at τ = 0).
    t_final, t_engage : float [s]
    feedback : {"output", "state"}
    noise : {"imu", "none"}
    mismatch : Mismatch
        The plant's factors (drawn, reported in the summary).
    seed : int
        Seeds the sensor noise and the signs of the prior errors.
    prior_error : (float, float)
        Relative error magnitudes of the sea prior handed to the controller: ω_e (default 10 %) and A_w
        (50 %); their signs are drawn from ``seed``. Zero with state feedback.
    h_plant, dt_sensor : float [s]
        Plant RK4 step (0.25 s) and sensor sample time (1 s, the estimator's step).
    capsize_deg : float
    sea : Sea, optional
        The plant's sea of components (a :class:`~prctl.plant.sea_plant.SeaPlant`); ``condition`` is then its
        nominal condition (:func:`~prctl.plant.sea_plant.sea_condition`: peak frequency, Hs/2), which is also
        what the controller's sea prior is made of.
    """

    condition: Condition
    mode: str = "prevention"
    t_final: float = 600.0
    t_engage: float = 0.0
    feedback: str = "output"
    noise: str = "imu"
    mismatch: Mismatch = field(default_factory=Mismatch)
    seed: int = 0
    prior_error: tuple[float, float] = (0.10, 0.50)
    h_plant: float = 0.25
    dt_sensor: float = 1.0
    capsize_deg: float = 60.0
    sea: Sea | None = None

    def __post_init__(self):
        if self.mode not in ("prevention", "recovery"):
            raise ConditionError(f"mode must be 'prevention' or 'recovery', got {self.mode!r}")
        if self.feedback not in FEEDBACKS:
            raise ConditionError(f"feedback must be one of {', '.join(FEEDBACKS)}, got {self.feedback!r}")
        if self.mode == "prevention" and self.t_engage != 0:
            raise ConditionError("t_engage applies to recovery mode only")
        if self.mode == "recovery" and not 0 < self.t_engage < self.t_final:
            raise ConditionError(f"t_engage={self.t_engage} s must lie in (0, t_final={self.t_final}) s")
        if self.sea is not None and self.mode == "recovery":
            raise ConditionError("recovery mode is for regular waves; in a sea, engage by supervision")
        m = round(self.dt_sensor / self.h_plant)
        if m < 1 or abs(m * self.h_plant - self.dt_sensor) > 1e-9:
            raise ConditionError("the sensor sample time must be a whole number of plant steps")

    def run_info(self) -> RunInfo:
        """What the controller is told: the orders and the sea prior (wrong by ``prior_error``)."""
        c = self.condition
        if self.feedback == "state":
            return RunInfo(U_ord=c.U, chi_ord=c.chi, omega_e_prior=c.omega_e, A_w_prior=c.A_w)
        rng = np.random.default_rng([self.seed, 7])
        s1, s2 = rng.choice([-1.0, 1.0], size=2)
        return RunInfo(U_ord=c.U, chi_ord=c.chi, omega_e_prior=c.omega_e * (1 + s1 * self.prior_error[0]),
                       A_w_prior=c.A_w * (1 + s2 * self.prior_error[1]))

    def summary(self) -> dict:
        c = self.condition
        sea = None if self.sea is None else self.sea.to_dict()
        return {"sea": sea, "feedback": self.feedback,
                "noise": self.noise if self.feedback == "output" else "none (state)",
                "mismatch": self.mismatch.summary(), "seed": self.seed, "mode": self.mode,
                "t_final_s": self.t_final, "t_engage_s": self.t_engage,
                "experiment": int(c.label) if c.label.isdigit() else None,
                "condition": {"omega_rad_s": c.omega, "U_m_s": c.U, "A_w_m": c.A_w,
                              "chi_deg": float(np.degrees(c.chi)), "omega_e_rad_s": c.omega_e}}


@dataclass(kw_only=True, frozen=True)
class ClosedLoopResult:
    """A closed-loop run.

    Its fields: time : (m+1,) plant record times every ``dt_sensor`` [s]; states : (m+1, nx) the plant's SI states;
    sample_time : (n,) control sample times [s]; inputs : (n, nu) applied on [t_k, t_k + Ts);
    solve_time : (n,) [s]; status : per-sample controller status; controller, kind : str;
    scenario : Scenario; plant_status : "ok" or "capsized"; t_event : float | None;
    extrapolated : bool (coefficients clamped at some point of the run); estimates : (m+1, 4) the
    observer's (t, ω̂, Â_w, ψ̂); guidance : the speed/heading NMPC's guidance ("floquet", "basin") or None,
    guidance_verdicts : how many control samples had each verdict (:class:`~prctl.mpc.guidance.GuidanceLine`);
    plant_model, controller_model : the model families of the plant ("3rd-order" or "hull") and of the controller.

    The hull plant is :class:`~prctl.plant.hull_plant.HullPlant`; the controller's model is that of its estimator
    and prediction.
    """

    time: np.ndarray
    states: np.ndarray
    sample_time: np.ndarray
    inputs: np.ndarray
    solve_time: np.ndarray
    status: tuple[str, ...]
    state_labels: tuple[str, ...]
    input_labels: tuple[str, ...]
    controller: str
    kind: str
    scenario: Scenario
    plant_status: str
    t_event: float | None
    extrapolated: bool
    input_scale: np.ndarray
    estimates: np.ndarray
    tank_angle_limit: float | None = None
    guidance: str | None = None
    guidance_verdicts: dict | None = None
    plant_model: str = "3rd-order"
    controller_model: str = "3rd-order"

    @property
    def condition(self) -> Condition:
        return self.scenario.condition

    @property
    def mode(self) -> str:
        return self.scenario.mode

    @property
    def t_engage(self) -> float:
        return self.scenario.t_engage

    def state(self, name: str) -> np.ndarray:
        return self.states[:, self.state_labels.index(name)]

    def estimator_errors(self) -> dict:
        """Final relative errors of ω_e and A_w [%] and the rms phase error over the last 200 s [deg]."""
        c = self.condition
        E = self.estimates
        if E.size == 0:
            return {}
        t, om, A, psi = E[:, 0], E[:, 1], E[:, 2], E[:, 3]
        U = self.state("U")[: len(t)] if "U" in self.state_labels else np.full(len(t), c.U)
        chi = self.state("chi")[: len(t)] if "chi" in self.state_labels else np.full(len(t), c.chi)
        we_hat = encounter_frequency(om, U, chi)
        we = encounter_frequency(c.omega, U, chi)
        dpsi = (psi - self.state("psi")[: len(t)] + np.pi) % (2 * np.pi) - np.pi
        last = t >= t[-1] - 200
        if self.scenario.sea is not None:  # one estimated component against the sea's peak and Hs/2
            return {"reference": "the sea's peak encounter frequency and Hs/2 (the EKF estimates one component)",
                    "omega_e_error_pct_median_last_200s": float(100 * np.median(we_hat[last] / we[last] - 1)),
                    "A_w_error_pct_median_last_200s": float(100 * np.median(A[last] / c.A_w - 1))}
        return {"omega_e_error_pct_final": float(100 * (we_hat[-1] / we[-1] - 1)),
                "A_w_error_pct_final": float(100 * (A[-1] / c.A_w - 1)) if c.A_w > 0 else None,
                "phase_error_deg_rms_last_200s": float(np.degrees(np.sqrt(np.mean(dpsi[last] ** 2))))}

    def summary(self) -> dict:
        t, phi = self.time, self.state("phi")
        after = t >= self.t_engage
        st = np.array(self.status)
        engaged = np.array(self.sample_time >= self.t_engage)
        solves = self.solve_time[engaged & np.isin(st, ["ok", "fallback_shifted", "fallback_safe"])]
        deg = np.degrees
        out = {
            "controller": self.controller, "actuator": self.kind, "plant_model": self.plant_model,
            "controller_model": self.controller_model, **self.scenario.summary(),
            "max_roll_deg": float(deg(np.abs(phi).max())),
            "max_roll_after_engage_deg": float(deg(np.abs(phi[after]).max())) if after.any() else None,
            "rms_roll_deg": float(deg(np.sqrt(np.mean(phi[after] ** 2)))) if after.any() else None,
            "final_roll_amplitude_deg": float(deg(np.abs(phi[t >= t[-1] - 100]).max())),
            "plant_status": self.plant_status, "t_event_s": self.t_event, "extrapolated": bool(self.extrapolated),
            "failures": int(np.sum(np.isin(st, ["fallback_shifted", "fallback_safe"]))),
            "status_counts": {str(k): int(v) for k, v in zip(*np.unique(st, return_counts=True), strict=True)},
            "estimator": self.estimator_errors() if self.scenario.feedback == "output" else None,
        }  # fmt: skip
        if self.guidance is not None:
            out["guidance"] = self.guidance
            out["guidance_verdicts"] = dict(self.guidance_verdicts or {})
        if "U" in self.state_labels:
            U = self.state("U")
            out["speed_loss_m_s"] = float(self.condition.U - np.mean(U[after])) if after.any() else 0.0
            out["min_speed_m_s"] = float(U.min())
            out["max_speed_m_s"] = float(U.max())
            out["final_U_m_s"] = float(U[-1])
            Uc = self.inputs[engaged, self.input_labels.index("U_c")] if "U_c" in self.input_labels else np.zeros(0)
            out["speed_order_variation_m_s"] = float(np.abs(np.diff(Uc)).sum()) if Uc.size > 1 else 0.0
        else:
            out["speed_loss_m_s"] = 0.0
            out["final_U_m_s"] = float(self.condition.U)
        chi = self.state("chi") if "chi" in self.state_labels else np.full(len(t), self.condition.chi)
        out["final_chi_deg"] = float(deg(chi[-1]))
        if "chi" in self.state_labels:
            out["max_heading_change_deg"] = float(deg(np.abs(chi - self.condition.chi).max()))
        if "tau" in self.state_labels:
            out["max_tank_angle_deg"] = float(deg(np.abs(self.state("tau")).max()))
            out["tank_angle_limit_deg"] = float(deg(self.tank_angle_limit))
        eng_in = self.inputs[engaged]
        if not ACTUATOR_KINDS[self.kind].guided and eng_in.size:
            out["actuator_rms_fraction"] = float(np.sqrt(np.mean((eng_in[:, 0] / self.input_scale[0]) ** 2)))
            out["actuator_max_fraction"] = float(np.abs(eng_in[:, 0] / self.input_scale[0]).max())
        if solves.size:
            ms = 1e3 * solves
            out["solve_time_ms"] = {"median": float(np.median(ms)), "p95": float(np.percentile(ms, 95)),
                                    "max": float(ms.max()), "n": int(ms.size)}
        return out


def run_closed_loop(plant: ControlledShip, controller, scenario: Scenario, *, sensors: SensorSuite | None = None,
                    progress=None) -> ClosedLoopResult:
    """Run ``controller`` on ``plant`` for ``scenario``.

    The plant steps at ``scenario.h_plant``; every ``dt_sensor`` the sensors sample it and the controller
    observes; every ``controller.Ts`` it acts (input held over the sample). Output feedback: the controller
    gets ``sensors.measure(...)`` only. A solver failure inside the controller is handled there (fallback) and
    logged; the loop goes on. A capsize (|φ| > capsize_deg) ends the run with ``plant_status = "capsized"``;
    all samples so far are kept.
    """
    sc = scenario
    cond = sc.condition
    Ts = float(controller.Ts)
    ratio = round(Ts / sc.dt_sensor)
    if ratio < 1 or abs(ratio * sc.dt_sensor - Ts) > 1e-9:
        raise ConditionError(f"the controller's sample time Ts={Ts} s must be a whole number of sensor samples "
                             f"({sc.dt_sensor} s)")
    n = int(round(sc.t_final / Ts))
    if abs(n * Ts - sc.t_final) > 1e-9:
        raise ConditionError(f"t_final={sc.t_final} s is not a whole number of samples Ts={Ts} s")
    if sc.mode == "recovery" and abs(round(sc.t_engage / Ts) * Ts - sc.t_engage) > 1e-9:
        raise ConditionError(f"t_engage={sc.t_engage} s is not a whole number of samples Ts={Ts} s")
    if sensors is None:
        sensors = SensorSuite(plant.state_labels, noise=sc.noise, seed=sc.seed)
    if (sc.sea is None) != (getattr(plant, "sea", None) is None) or (sc.sea is not None and plant.sea is not sc.sea):
        raise ConditionError("a run in a sea needs the SeaPlant of that sea, and a run in regular waves a "
                             "ControlledShip")
    p = plant.parameters(cond, extrapolate=True)
    F = plant.step_function(sc.dt_sensor, sc.h_plant)
    locked = None
    if plant.actuator.u_tank and sc.t_engage > 0 and hasattr(plant, "locked_step"):  # the hull plant's own
        locked = plant.locked_step(sc.dt_sensor, sc.h_plant, cond)
    elif plant.actuator.u_tank and sc.t_engage > 0:
        lock = ControlledShip(plant.model, "none")
        Fl = lock.step_function(sc.dt_sensor, sc.h_plant)
        pl = lock.parameters(cond, extrapolate=True)

        def locked(x):
            return np.concatenate([np.array(Fl(x[:7], np.zeros(1), pl)).ravel(), np.zeros(plant.nx - 7)])
    wave = np.array([cond.omega, cond.A_w])

    def measure(t, x):
        if sc.feedback == "state":  # labelled state feedback: the plant's exact state and wave
            return Measurement(t, np.concatenate([x, wave]), (*plant.state_labels, "omega", "A_w"))
        return sensors.measure(t, x)

    x = plant.initial_state(cond)
    info = sc.run_info()
    controller.start(measure(0.0, x), info)
    X, Uin, ts, sts = [x.copy()], [], [], []
    u = np.zeros(plant.nu)
    if plant.has_U:
        u[plant.input_labels.index("U_c")] = cond.U
    plant_status, t_event = "ok", None
    cap = np.radians(sc.capsize_deg)
    for k in range(n):
        t = k * Ts
        if t >= sc.t_engage:
            cs = controller.control(t, u)
            u, stt, dt = np.asarray(cs.u, float), cs.status, cs.solve_time
        else:
            u, stt, dt = controller.idle(), "idle", 0.0
        Uin.append(u)
        ts.append(dt)
        sts.append(stt)
        for j in range(ratio):  # the plant at its own step, input held over the sample
            if locked is not None and t < sc.t_engage:
                x = locked(x)
            else:
                x = np.array(F(x, u, p)).ravel()
            X.append(x.copy())
            tj = t + (j + 1) * sc.dt_sensor
            if not np.all(np.isfinite(x)) or abs(x[1]) > cap:
                plant_status, t_event = "capsized", tj
                break
            controller.observe(measure(tj, x), u)
        if plant_status != "ok":
            break
        if progress:
            progress(k + 1, n)
    X = np.array(X)
    if hasattr(plant, "outside_data"):  # the hull plant: its BEM grid and damping table
        extrap = plant.outside_data(cond, X[:, plant.index("U")] if plant.has_U else None)
    elif plant.has_U or plant.has_chi:
        U = X[:, plant.index("U")] if plant.has_U else np.full(len(X), cond.U)
        chi = X[:, plant.index("chi")] if plant.has_chi else np.full(len(X), cond.chi)
        extrap = not all(plant.effective_speed_range_ok(a, b) for a, b in zip(U, chi, strict=True))
    else:
        extrap = not plant.model.coefficients.range.contains(cond.omega, cond.U)
    extrap = bool(extrap or getattr(plant, "extrapolated", False))
    hist = getattr(getattr(controller, "observer", None), "history", None)
    est = np.array(hist).reshape(-1, 4) if hist else np.zeros((0, 4))
    guidance = getattr(controller, "guidance", None)
    verdicts = None if guidance is None else dict(Counter(v for _, v, _ in controller.guidance_log))
    return ClosedLoopResult(
        time=np.arange(len(X)) * sc.dt_sensor, states=X, sample_time=np.arange(len(Uin)) * Ts,
        inputs=np.array(Uin).reshape(-1, plant.nu), solve_time=np.array(ts),
        status=tuple(sts), state_labels=plant.state_labels, input_labels=plant.input_labels,
        controller=controller.name, kind=plant.kind, scenario=sc, plant_status=plant_status, t_event=t_event,
        extrapolated=extrap, input_scale=plant.input_scale(), estimates=est,
        tank_angle_limit=plant.utank.tau_max if plant.actuator.u_tank else None,
        guidance=guidance, guidance_verdicts=verdicts, plant_model=getattr(plant, "family", "3rd-order"),
        controller_model=_family(controller),
    )  # fmt: skip


def _family(controller) -> str:
    """The model family of a controller's own model (the 3rd-order model's ControlledShip, through a supervisor)."""
    inner = getattr(controller, "inner", controller)
    return str(getattr(getattr(getattr(inner, "model", None), "model", None), "family", "3rd-order"))


def write_closed_loop(res: ClosedLoopResult, out: str | Path, *, baseline: ClosedLoopResult | None = None,
                      extra: dict | None = None, formats: tuple = ("png",)) -> dict:
    """Write closed_loop.csv, summary.json and closed_loop.png (against ``baseline``, e.g. uncontrolled; in each of
    ``formats``: png, svg, pdf)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    units = dict(zip(res.state_labels, ("m", "rad", "rad", "m_s", "rad_s", "rad_s", "rad", "", "", ""),
                     strict=False))
    unit_of = {"tau": "rad", "tau_dot": "rad_s", "U": "m_s", "chi": "rad", "r": "rad_s", "t": "s", "s": "m"}

    def column(label):  # a state without a unit (the hull plant's radiation memory xi_i) keeps its label alone
        u = unit_of.get(label, units.get(label, ""))
        return f"{label}_{u}" if u else label

    xcols = [column(s) for s in res.state_labels]
    ucols = [f"u_{s}" for s in res.input_labels]
    cols = ["time_s", "phi_deg", *xcols, *ucols, "solve_time_ms", "solver_status"]
    Ts = res.sample_time[1] - res.sample_time[0] if len(res.sample_time) > 1 else np.inf
    rows = []
    for k, t in enumerate(res.time):
        x = res.states[k]
        row = {"time_s": float(t), "phi_deg": float(np.degrees(x[1])), **dict(zip(xcols, map(float, x), strict=True))}
        i = int(np.floor(t / Ts + 1e-9)) if np.isfinite(Ts) else 0
        if i < len(res.inputs):  # the input held over its sample interval; the solve on the sample itself
            row.update(zip(ucols, map(float, res.inputs[i]), strict=True))
            if abs(t - res.sample_time[i]) < 1e-9:
                row.update(solve_time_ms=float(1e3 * res.solve_time[i]), solver_status=res.status[i])
        rows.append(row)
    write_csv(out / "closed_loop.csv", rows, cols,
              float_fmt={"time_s": "g", "phi_deg": ".6g", **dict.fromkeys(xcols, ".10g"), **dict.fromkeys(ucols, ".8g"),
                         "solve_time_ms": ".4g"})
    s = res.summary()
    if baseline is not None:
        sb = baseline.summary()
        s["uncontrolled_max_roll_deg"] = sb["max_roll_deg"]
        s["uncontrolled_final_roll_amplitude_deg"] = sb["final_roll_amplitude_deg"]
    s.update(extra or {})
    (out / "summary.json").write_text(json.dumps(s, indent=2))
    from .plots import plot_closed_loop

    plot_closed_loop(res, out / "closed_loop.png", baseline=baseline, formats=formats)
    return s
