"""Closed-loop studies (library functions behind ``prctl mpc``, ``prctl mpc-compare`` and ``prctl mpc-robust``).

The Floquet map of the controller's model (:func:`prctl.stability.growth_grid.floquet_grid`, core) feeds the
speed/heading
guidance and judges where a run ends; :class:`Loops` builds the plant (the true ship, :mod:`prctl.plant.actuated_ship`),
the sensors and the controller (the paper's ship) and runs them.

One :class:`~prctl.mpc.closed_loop.Scenario` value carries a run's condition, mode, feedback, noise,
mismatch and seed. Compiled NMPC solvers are shared across runs of the same actuator; everything that
belongs to a run (orders, bounds relative to the order, fallback target, sea estimate) comes from the
run's own scenario.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prctl._runtime.formats import write_csv
from prctl.errors import ConditionError
from prctl.model.hull_model import HullModel
from prctl.model.third_order import Condition, ShipModel, damping_of
from prctl.plant.actuated_ship import ACTUATOR_KINDS, KINDS, ControlledShip
from prctl.plant.hull_plant import HULL_PLANT_KINDS, HullPlant
from prctl.plant.sea_plant import SeaPlant
from prctl.plant.sensors import SensorSuite
from prctl.stability.bistability import capture_grid
from prctl.stability.growth_grid import floquet_grid
from prctl.stability.ship_floquet import ship_floquet
from prctl.study_runner import Workspace, run_tasks

from .closed_loop import ClosedLoopResult, Scenario, run_closed_loop, write_closed_loop
from .controllers import EKFObserver, LQRTank, NMPCController, NoControl, PolarSpeedOrder, SpeedRule, StateObserver
from .guidance import ModelStabilityMap, StabilityMap, check_guidance
from .mismatch import draw_mismatch
from .nmpc import NMPC, NMPCConfig

__all__ = ["CompareSpec", "RobustSpec", "scenario", "run_scenario", "compare_controllers", "robust_study",
           "CONTROLLERS", "ACTUATORS", "actuator_names", "Loops", "judge_run", "stability_map", "guidance_map",
           "guidance_grid", "guidance_outcome", "shared_loops"]

CONTROLLERS = ("nmpc", "lqr", "rule", "none")
#: the built-in actuators a closed loop can use (registered ones are taken by name too)
ACTUATORS = tuple(k for k in KINDS if k != "none")


def actuator_names() -> tuple[str, ...]:
    """The actuators a closed loop can use now: the built-ins and every one registered with
    :func:`prctl.plant.actuated_ship.register_actuator` (what a sweep or a report checks an actuator name against)."""
    from prctl.plant.actuated_ship import ACTUATOR_KINDS

    return tuple(k for k in ACTUATOR_KINDS if k != "none")


def stability_map(model: ShipModel, *, capture: bool = False) -> StabilityMap:
    """The guidance's map of the upright ship's Floquet multipliers over (U_eff, ω, A_w), built once per model;
    ``capture``: with the large orbits' capture amplitudes (:func:`prctl.stability.bistability.capture_grid`), which the
    basin-aware guidance needs. Both maps share one Floquet grid."""
    def build():
        g = model.functions.get(("guidance_floquet_grid",), lambda: floquet_grid(model))
        return StabilityMap(U_eff=g.U_eff, omega=g.omega, A_w=g.A_w, log_mu=g.log_mu, U_table=g.U_table,
                            capture=capture_grid(model, g) if capture else None)
    return model.functions.get(("stability_map", capture), build)


def guidance_grid(cm: ControlledShip) -> np.ndarray:
    """The U_eff grid [m/s] of a guided NMPC's line: 2.5-9.5 m/s every 0.125 m/s (the Floquet grid's), widened to
    half a metre per second beyond the speed actuator's limits (the S175: 4-12 m/s), so that every speed the NMPC
    may plan lies on it."""
    lo, hi = 2.5, 9.5
    if cm.has_U:
        lo, hi = min(lo, cm.speed.U_min - 0.5), max(hi, cm.speed.U_max + 0.5)
    lo = max(lo, 0.0)
    return np.round(lo + 0.125 * np.arange(int(round((hi - lo) / 0.125)) + 1), 6)


def guidance_map(model: ShipModel, cm: ControlledShip, *, capture: bool = True) -> StabilityMap | ModelStabilityMap:
    """The guidance's map of a guided NMPC on ``model`` (built once per model and grid).

    A ship from its hull: :class:`~prctl.mpc.guidance.ModelStabilityMap`, the lines computed from the controller's
    model at the estimated sea on :func:`guidance_grid` (cached by sea; issue 28: the grid's blend failed on the
    S175). The paper's ship (its tables, ``model.data``): the grid :func:`stability_map`, with which its closed-loop
    studies were built and measured (``reports/mpc``); with the lines at the estimate its speed recovery comparison
    fell from 12/13 to 9/13 (1174, 1186, 1188: at 2° of roll the exact capture amplitude of the first stable speed
    above the tongue, 2.8° against the grid's 3.9°, turns a successful escape by the fast side into a slow one
    through the tongue's peak; measured, docs/studies/hull-closed-loops.md), so it keeps the grid until that choice
    is studied on its own."""
    if model.data is not None:
        return stability_map(model, capture=capture)
    U = guidance_grid(cm)
    r = model.coefficients.range
    return model.functions.get(("guidance_map", capture, tuple(U)),
                               lambda: ModelStabilityMap(model, U, U_table=(r.U_min, r.U_max), capture=capture))


@dataclass
class Loops:
    """Builds plants and controllers for one actuator; the compiled NMPC is built once and shared.

    ``hull``: the plant is this hull model of the same ship (:class:`~prctl.plant.hull_plant.HullPlant`, no
    mismatch draws) while the controller keeps ``model`` (the 3rd-order model); None: the plant is ``model``'s
    (with the scenario's mismatch)."""

    model: ShipModel
    actuator: str
    compiled: bool = True
    guidance: str | None = None  # None: the kind's default (prctl.mpc.guidance.default_guidance)
    hull: HullModel | None = None

    def __post_init__(self):
        if self.actuator == "none" or self.actuator not in ACTUATOR_KINDS:
            known = [k for k in ACTUATOR_KINDS if k != "none"]
            raise ConditionError(f"unknown actuator {self.actuator!r}; choose one of {', '.join(known)}")
        if self.hull is not None and self.actuator not in HULL_PLANT_KINDS:
            kinds = ", ".join(k for k in HULL_PLANT_KINDS if k != "none")
            raise ConditionError(f"the hull plant has the actuators {kinds}, not {self.actuator!r}")
        if self.hull is not None and self.hull.ship != self.model.ship:
            raise ConditionError(f"the hull plant ({self.hull.ship!r}) and the controller's model "
                                 f"({self.model.ship!r}) must be the same ship")
        self.guidance = check_guidance(self.actuator, self.guidance)
        self.ctl_model = ControlledShip(self.model, self.actuator)  # the controller's model: the paper's ship
        self.cfg = NMPCConfig.for_kind(self.actuator, compiled=self.compiled)
        self.guided = self.ctl_model.has_U or self.ctl_model.has_chi
        self._map = None  # the guidance's stability map, built when first used (the NMPC, a run's verdict)
        self._nmpc = None

    @property
    def map(self) -> StabilityMap | None:
        """The Floquet map of a speed/heading actuator's guidance (None for the tanks), built on first use: the
        rule and the polar speed order never need it."""
        if self._map is None and self.guided:
            self._map = guidance_map(self.model, self.ctl_model, capture=self.guidance == "basin")
        return self._map

    @property
    def Ts(self) -> float:
        return self.cfg.Ts

    def nmpc(self) -> NMPC:
        if self._nmpc is None:
            self._nmpc = NMPC(self.ctl_model, self.cfg, stability_grid=None if self.map is None else self.map.U_eff)
        return self._nmpc

    @property
    def plant_model(self) -> str:
        """The plant's model family: "hull" or "3rd-order"."""
        return "3rd-order" if self.hull is None else "hull"

    def plant(self, sc: Scenario):
        """The true ship of the scenario, with the same actuator hardware as the controller's model: the 3rd-order
        model with the scenario's mismatch, or the hull model (in the scenario's sea, if it has one)."""
        if self.hull is not None:
            if sc.mismatch.profile != "none":
                raise ConditionError(f"the hull plant is the ship's own hull model: no mismatch draws (got "
                                     f"{sc.mismatch.profile!r})")
            return HullPlant(self.hull, self.actuator, end_stop=True, sea=sc.sea, compiled=self.compiled,
                             **self.ctl_model.actuators())
        return ControlledShip(sc.mismatch.plant_model(self.model), self.actuator, end_stop=True,
                              **self.ctl_model.actuators())

    def sea_plant(self, sc: Scenario):
        """The plant of a run in the scenario's sea (:class:`~prctl.plant.sea_plant.SeaPlant` of the 3rd-order
        plant, or the hull plant in that sea)."""
        if self.hull is not None:
            return self.plant(sc)
        return SeaPlant(self.plant(sc), sc.sea)

    def controller(self, name: str, sc: Scenario, plant: ControlledShip, *, advisor=None):
        """Controller ``name`` behind the scenario's observer; ``"polar"`` (the polar map's speed order) needs
        ``advisor`` (:class:`~prctl.mpc.supervisor.PolarAdvisor`) and the speed actuator."""
        if name == "polar" and (advisor is None or not self.ctl_model.has_U):
            raise ConditionError("the polar controller orders the polar map's safe speed: it needs a polar map and "
                                 f"the speed actuator, not {self.actuator!r}")
        if sc.feedback == "state":
            obs = StateObserver(self.ctl_model.state_labels if self.hull is not None else None)
        else:
            obs = EKFObserver(self.ctl_model, SensorSuite(plant.state_labels, noise=sc.noise, seed=sc.seed),
                              dt=sc.dt_sensor)
        if name == "nmpc":
            return NMPCController(self.nmpc(), obs, stability_map=self.map, guidance=self.guidance)
        if name == "lqr":
            if not self.ctl_model.actuator.tank:
                raise ConditionError(f"the LQR baseline is for the tank actuators, not {self.actuator!r}")
            return LQRTank(self.ctl_model, obs, Ts=self.Ts)
        if name == "rule":
            if not self.ctl_model.has_U:
                raise ConditionError(f"the speed-change rule needs a speed actuator, not {self.actuator!r}")
            return SpeedRule(self.ctl_model, obs, Ts=self.Ts)
        if name == "none":
            return NoControl(self.ctl_model, obs, Ts=self.Ts)
        if name == "polar":
            return PolarSpeedOrder(self.ctl_model, obs, advisor=advisor, Ts=self.Ts)
        raise ConditionError(f"unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}")

    def run(self, name: str, sc: Scenario, *, progress=None) -> ClosedLoopResult:
        plant = self.plant(sc) if sc.sea is None else self.sea_plant(sc)
        ctl = self.controller(name, sc, plant)
        # the same sensors object the observer was given, so the loop's samples are the ones it reads
        sensors = ctl.observer.ekf.sensors if sc.feedback == "output" else None
        return run_closed_loop(plant, ctl, sc, sensors=sensors, progress=progress)


def judge_run(res: ClosedLoopResult, model: ShipModel, smap: StabilityMap | ModelStabilityMap | None) -> dict:
    """Floquet verdict of the controller's model at the run's final speed/heading, and (speed/heading runs)
    whether the speed trajectory crossed the unstable band from one side to the other."""
    c = res.condition
    s = res.summary()
    U, chi = s["final_U_m_s"], np.radians(s["final_chi_deg"])
    Ueff = abs(U * np.cos(chi))
    cond = Condition(omega=c.omega, U=Ueff, A_w=c.A_w)
    f = ship_floquet(model, cond, extrapolate=True)
    w0 = model.roll_natural_frequency()
    out = {"final_tuning": float(cond.omega_e / w0), "final_max_abs_multiplier": float(f.verdict.max_abs),
           "final_U_eff_extrapolated": bool(not model.coefficients.range.contains(c.omega, Ueff))}
    if smap is not None and ("U" in res.state_labels or "chi" in res.state_labels):
        Us = res.state("U") if "U" in res.state_labels else np.full(len(res.time), c.U)
        chis = res.state("chi") if "chi" in res.state_labels else np.full(len(res.time), c.chi)
        sides = [smap.side(abs(u * np.cos(x)), c.omega, c.A_w) for u, x in zip(Us, chis, strict=True)]
        seen = [v for v in sides if v != 0]
        out["crossed_unstable_region"] = bool(len(set(seen)) > 1)
    return out


def scenario(model: ShipModel, exp, *, mode: str = "prevention", t_final: float = 800.0, t_engage: float = 400.0,
             feedback: str = "output", noise: str = "imu", mismatch: str = "none", seed: int = 0) -> Scenario:
    """The :class:`~prctl.mpc.closed_loop.Scenario` of experiment ``exp`` (a ship with tank tests) or of the
    :class:`Condition` ``exp`` (any ship), its plant drawn from the ``mismatch`` profile with ``seed``;
    ``t_engage`` applies in recovery mode only."""
    cond = exp if isinstance(exp, Condition) else model.condition(exp)
    return Scenario(condition=cond, mode=mode, t_final=t_final, t_engage=t_engage if mode == "recovery" else 0.0,
                    feedback=feedback, noise=noise, mismatch=draw_mismatch(mismatch, seed), seed=seed)


def run_scenario(sc: Scenario, actuator: str, *, controller: str = "nmpc", model: ShipModel | None = None,
                 compiled: bool = True, guidance: str | None = None, out: str | Path | None = None,
                 progress=None, hull: HullModel | None = None, formats: tuple = ("png",)) -> dict:
    """One closed loop of the scenario ``sc`` (:func:`scenario` builds one) and its uncontrolled twin on the same
    plant; the summary (written into ``out`` with the time series and figure, in each of ``formats``, if given).
    ``guidance``: of the speed/heading NMPC (None: the kind's default). ``hull``: the plant is this hull model of
    the ship (the controller keeps ``model``, the 3rd-order model; :class:`Loops`)."""
    model = model or ShipModel()
    loops = Loops(model, actuator, compiled=compiled, guidance=guidance, hull=hull)
    base = loops.run("none", sc)
    res = loops.run(controller, sc, progress=progress)
    extra = judge_run(res, model, loops.map) | {"ship": model.ship, "ship_notes": list(model.source.notes),
                                                "damping": damping_of(model),
                                                "actuator_hardware": loops.ctl_model.hardware_summary()}
    if hull is not None:
        extra |= {"plant_notes": list(loops.plant(sc).notes), "plant_damping": dict(hull.damping),
                  "floquet_verdict_model": "3rd-order (the controller's model)"}
    if loops.guided and controller == "nmpc":
        extra["guidance_map"] = loops.map.describe()
        extra |= guidance_outcome(res.summary()["final_roll_amplitude_deg"], base.summary()["final_roll_amplitude_deg"])
    if out is not None:
        return write_closed_loop(res, out, baseline=base, extra=extra, formats=formats)
    s = res.summary()
    sb = base.summary()
    s["uncontrolled_max_roll_deg"] = sb["max_roll_deg"]
    s["uncontrolled_final_roll_amplitude_deg"] = sb["final_roll_amplitude_deg"]
    s.update(extra)
    return s


#: a guided run "ends worse than uncontrolled" when its settled roll exceeds the uncontrolled twin's by more than
#: this [deg] or 5 % of it, whichever is larger (the sensors' noise alone leaves 0.04-0.08° of settled roll)
WORSE_TOLERANCE_DEG = 0.1


def guidance_outcome(settled_deg: float, uncontrolled_settled_deg: float) -> dict:
    """The summary's verdict on a speed/heading NMPC run against its uncontrolled twin on the same plant:
    ``guidance_failed`` (its settled roll, the largest |φ| over the last 100 s, exceeds the uncontrolled one's by
    more than :data:`WORSE_TOLERANCE_DEG` or 5 %) and ``status`` ("partial" then, else "ok"); ``prctl mpc`` exits 3
    on a failed guidance, so that a controller that makes the roll worse than doing nothing is never silent."""
    tol = max(WORSE_TOLERANCE_DEG, 0.05 * uncontrolled_settled_deg)
    failed = bool(settled_deg > uncontrolled_settled_deg + tol)
    return {"guidance_failed": failed, "status": "partial" if failed else "ok",
            "guidance_check": f"settled roll {settled_deg:.2f} deg against {uncontrolled_settled_deg:.2f} deg "
                              f"uncontrolled (worse if above by more than {tol:.2f} deg)"}


def _compared(actuator: str) -> tuple:
    """The controllers compared on one actuator: the NMPC and the actuator's baselines (:class:`Actuator`)."""
    return ("nmpc", *ACTUATOR_KINDS[actuator].baselines)


COMPARE_COLUMNS = ("exp", "actuator", "controller", "guidance", "feedback", "mode", "max_roll_deg",
                   "max_roll_after_engage_deg",
                   "rms_roll_deg", "final_roll_amplitude_deg", "speed_loss_m_s", "final_U_m_s",
                   "speed_order_variation_m_s",
                   "final_max_abs_multiplier", "crossed_unstable_region", "actuator_rms_fraction",
                   "max_tank_angle_deg", "solve_median_ms", "solve_p95_ms", "failures", "extrapolated",
                   "plant_status")


def _row(e, a, cname, s):
    st = s.get("solve_time_ms", {})
    return {"exp": e, "actuator": a, "controller": cname, "guidance": s.get("guidance"),
            **{k: s.get(k) for k in COMPARE_COLUMNS if k in s},
            "solve_median_ms": st.get("median") if cname == "nmpc" else None,
            "solve_p95_ms": st.get("p95") if cname == "nmpc" else None}


def _write_rows(path: Path, rows, cols):
    write_csv(path, rows, list(cols), float_fmt=".4g")


@dataclass(frozen=True, kw_only=True)
class CompareSpec:
    """What :func:`compare_controllers` runs: the actuators, the experiments (``None`` = those that resonated
    in the tank, Table 8 ≥ 5°), the mode and its times [s], the feedback and the sensor noise; the plant is
    the controller's ship (no mismatch); ``guidance`` of the speed/heading NMPC (None: each kind's default)."""

    actuators: tuple = ("tank", "speed")
    exps: tuple | None = None
    mode: str = "prevention"
    t_final: float = 600.0
    t_engage: float = 300.0
    feedback: str = "output"
    noise: str = "imu"
    guidance: str | None = None


@dataclass(frozen=True, kw_only=True)
class RobustSpec:
    """What :func:`robust_study` runs: the actuators, the experiments (``None`` = the resonant ones), the plant
    draws per experiment, their seed and mismatch profile, the mode and its times [s] (``t_engage``: recovery
    only) and the sensor noise; the feedback of each run is that of its variant in :data:`ROBUST_VARIANTS`;
    ``guidance`` of the speed NMPC (None: the kind's default)."""

    actuators: tuple = ("tank", "utank", "speed")
    exps: tuple | None = None
    draws: int = 5
    seed: int = 1
    mismatch: str = "tank-test"
    mode: str = "prevention"
    t_final: float = 600.0
    t_engage: float = 0.0
    noise: str = "imu"
    guidance: str | None = None


def _resonant_exps(model: ShipModel, exps) -> list:
    if exps is not None:
        return list(exps)
    return [e.exp for e in model.require_experiments("the resonant experiments") if e.max_roll_exp_deg >= 5.0]


def _guidance_for(actuator: str, guidance: str | None) -> str | None:
    """A study's guidance for one of its actuators: it applies to the guided kinds that can take it (a study of
    tanks and speed with ``guidance="basin"`` guides its speed runs so); the study checks beforehand that it
    applies to one of them at least (:func:`check_study_guidance`)."""
    k = ACTUATOR_KINDS[actuator]
    if guidance is None or not k.guided or (guidance == "basin" and not k.speed):
        return None
    return guidance


def check_study_guidance(actuators, guidance: str | None) -> None:
    """A guidance that none of a study's actuators takes is an error before any run."""
    if guidance is None:
        return
    if not any(_guidance_for(a, guidance) for a in actuators):
        check_guidance(actuators[0], guidance)  # raises with the reason
        raise ConditionError(f"--guidance {guidance} applies to none of {', '.join(actuators)}")


def compare_controllers(spec: CompareSpec, out: str | Path, *, compiled: bool = True,
                        model: ShipModel | None = None, progress=None) -> list[dict]:
    """NMPC against the baselines (per actuator) on the spec's experiments, on the paper's ship as plant.

    Writes ``compare.csv``, ``compare.md`` and ``compare.json`` into ``out``.
    """
    model = model or ShipModel()
    check_study_guidance(spec.actuators, spec.guidance)
    exps = _resonant_exps(model, spec.exps)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    total = sum(len(_compared(a)) for a in spec.actuators) * len(exps)
    for a in spec.actuators:
        loops = Loops(model, a, compiled=compiled, guidance=_guidance_for(a, spec.guidance))
        for e in exps:
            sc = scenario(model, e, mode=spec.mode, t_final=spec.t_final, t_engage=spec.t_engage,
                          feedback=spec.feedback, noise=spec.noise)
            for cname in _compared(a):
                r = loops.run(cname, sc)
                s = {**r.summary(), **judge_run(r, model, loops.map)}
                rows.append(_row(e, a, cname, s))
                if progress:
                    progress(len(rows), total)
    _write_rows(out / "compare.csv", rows, COMPARE_COLUMNS)
    (out / "compare.json").write_text(json.dumps(rows, indent=1))
    (out / "compare.md").write_text(compare_markdown(rows))
    return rows


def compare_markdown(rows) -> str:
    def f(v, fmt="{:.2f}"):
        return "" if v is None else fmt.format(v)

    lines = ["| exp | actuator | controller | max roll [°] | roll after engage: max / rms [°] | final amplitude [°] | "
             "speed loss [m/s] | final max abs(mu) | crossed tongue | max tank angle [°] | solve median / p95 [ms] "
             "| failures | extrapolated |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        cr = r.get("crossed_unstable_region")
        ctl = r["controller"] + (f" ({r['guidance']} guidance)" if r.get("guidance") else "")
        lines.append(
            f"| {r['exp']} | {r['actuator']} | {ctl} | {f(r.get('max_roll_deg'))} | "
            f"{f(r.get('max_roll_after_engage_deg'))} / {f(r.get('rms_roll_deg'))} | "
            f"{f(r.get('final_roll_amplitude_deg'))} | {f(r.get('speed_loss_m_s'))} | "
            f"{f(r.get('final_max_abs_multiplier'), '{:.3f}')} | {'' if cr is None else ('yes' if cr else 'no')} | "
            f"{f(r.get('max_tank_angle_deg'), '{:.1f}')} | "
            f"{f(r.get('solve_median_ms'), '{:.1f}')} / {f(r.get('solve_p95_ms'), '{:.1f}')} | "
            f"{r.get('failures', '')} | {'yes' if r.get('extrapolated') else 'no'} |")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------- robustness study
#: (controller, feedback) pairs compared per actuator
ROBUST_VARIANTS = {
    "tank": (("nmpc", "output"), ("nmpc", "state"), ("lqr", "output"), ("none", "output")),
    "utank": (("nmpc", "output"), ("nmpc", "state"), ("lqr", "output"), ("none", "output")),
    "speed": (("nmpc", "output"), ("nmpc", "state"), ("rule", "output"), ("none", "output")),
}
ROBUST_COLUMNS = ("exp", "actuator", "controller", "guidance", "feedback", "draw", "seed", "mode", "mismatch",
                  "success", "max_roll_after_engage_deg",
                  "final_roll_amplitude_deg", "speed_loss_m_s", "max_tank_angle_deg", "solve_median_ms",
                  "solve_p95_ms", "failures", "final_max_abs_multiplier", "crossed_unstable_region",
                  "f_B44", "f_B44q", "f_K_ph", "f_K_zeta_phi", "f_A44", "f_K_phphph", "f_K_coupling", "extrapolated",
                  "plant_status")
SUCCESS_DEG = 5.0


def robust_point(params: dict, ws: Workspace) -> dict:
    """One run of the robustness study (a point of the engine): plant drawn from the point's mismatch profile
    with the point's seed."""
    model = ws.model(params.get("ship"))
    a, cname, fb = params["actuator"], params["controller"], params["feedback"]
    loops = shared_loops(ws, a, params.get("compiled", True), params.get("ship"), params.get("guidance"))
    sc = scenario(model, params["exp"], mode=params.get("mode", "prevention"), t_final=params["t_final"],
                   t_engage=params.get("t_engage", 0.0), feedback=fb, noise=params.get("noise", "imu"),
                   mismatch=params.get("mismatch", "tank-test"), seed=int(params["seed"]))
    r = loops.run(cname, sc)
    s = {**r.summary(), **judge_run(r, model, loops.map)}
    st = s.get("solve_time_ms", {})
    f = s["mismatch"]["factors"]
    after = s.get("max_roll_after_engage_deg")
    if params.get("mode", "prevention") == "recovery":
        ok = s["final_roll_amplitude_deg"] < SUCCESS_DEG
    else:
        ok = after is not None and after < SUCCESS_DEG
    return {**{k: params.get(k) for k in ("exp", "actuator", "controller", "feedback", "draw", "seed", "mode",
                                          "mismatch")}, "guidance": s.get("guidance"),
            "success": bool(s["plant_status"] == "ok" and ok),
            **{k: s.get(k) for k in ("max_roll_after_engage_deg", "final_roll_amplitude_deg", "speed_loss_m_s",
                                     "max_tank_angle_deg", "failures", "final_max_abs_multiplier",
                                     "crossed_unstable_region", "extrapolated", "plant_status")},
            "solve_median_ms": st.get("median"), "solve_p95_ms": st.get("p95"),
            **{f"f_{g}": f.get(g) for g in ("B44", "B44q", "K_ph", "K_zeta_phi", "A44", "K_phphph", "K_coupling")}}


def shared_loops(ws: Workspace, a: str, compiled: bool, ship: str | None = None,
                 guidance: str | None = None, *, plant_model: str = "3rd-order") -> Loops:
    """The :class:`Loops` of an actuator, built once in the workspace (its compiled NMPC is shared by the
    points that process evaluates); ``guidance`` of its speed/heading NMPC (None: the kind's default);
    ``plant_model`` "hull": the plant is the ship's hull model (built once in the workspace too)."""
    from prctl.hull.ship import load_model

    if plant_model not in ("3rd-order", "hull"):
        raise ConditionError(f"the plant model is 3rd-order or hull, got {plant_model!r}")
    name = ship or "container-2007"

    def build():
        hull = None
        if plant_model == "hull":
            hull = ws.get(("hull_model", name), lambda: load_model(ship, family="hull"))
        return Loops(ws.model(ship), a, compiled=compiled, guidance=guidance, hull=hull)

    key = ("loops", a, compiled, name, guidance) + (("hull",) if plant_model == "hull" else ())
    return ws.get(key, build)


def robust_points(*, actuators, exps, draws: int, seed: int, t_final: float, mode: str = "prevention",
                  t_engage: float = 0.0, mismatch: str = "tank-test", guidance: str | None = None) -> list[dict]:
    pts = []
    for a in actuators:
        g = check_guidance(a, _guidance_for(a, guidance))  # resolved, so that a resumed study keeps its own
        for e in exps:
            for d in range(draws):
                for cname, fb in ROBUST_VARIANTS[a]:
                    pts.append({"exp": int(e), "actuator": a, "controller": cname, "feedback": fb, "draw": d,
                                "seed": int(seed * 1000 + d), "t_final": t_final, "mode": mode,
                                "t_engage": t_engage, "mismatch": mismatch, "guidance": g})
    return pts


def summarise_robust(rows: list[dict]) -> list[dict]:
    """Per (actuator, controller, guidance, feedback): success rate, median/p95 max roll, speed loss, tank angle,
    solve time, fallbacks."""
    groups: dict = {}
    for r in rows:
        if r.get("status", "ok") != "ok":
            continue
        groups.setdefault((r["actuator"], r["controller"], r.get("guidance") or None, r["feedback"]), []).append(r)
    out = []
    for (a, c, gd, fb), rs in groups.items():
        def col(k, rs=rs):
            v = [float(r[k]) for r in rs if r.get(k) not in (None, "")]
            return np.array(v)

        roll = col("max_roll_after_engage_deg")
        succ = np.array([str(r["success"]).lower() == "true" for r in rs])
        sm, sp = col("solve_median_ms"), col("solve_p95_ms")
        tank = col("max_tank_angle_deg")
        out.append({"actuator": a, "controller": c, "guidance": gd, "feedback": fb, "runs": len(rs),
                    "success_pct": float(100 * succ.mean()),
                    "max_roll_median_deg": float(np.median(roll)) if roll.size else None,
                    "max_roll_p95_deg": float(np.percentile(roll, 95)) if roll.size else None,
                    "speed_loss_mean_m_s": float(np.mean(col("speed_loss_m_s"))) if ACTUATOR_KINDS[a].speed else None,
                    "max_tank_angle_deg": float(tank.max()) if tank.size else None,
                    "solve_median_ms": float(np.median(sm)) if sm.size else None,
                    "solve_p95_ms": float(np.median(sp)) if sp.size else None,
                    "fallbacks": int(col("failures").sum())})
    return out


def robust_markdown(summary: list[dict]) -> str:
    def f(v, fmt="{:.2f}"):
        return "" if v is None else fmt.format(v)

    lines = ["| actuator | controller | feedback | runs | success [%] | max roll median / p95 [°] | speed loss [m/s] "
             "| max tank angle [°] | solve median / p95 [ms] | fallbacks |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in summary:
        ctl = r["controller"] + (f" ({r['guidance']} guidance)" if r.get("guidance") else "")
        lines.append(f"| {r['actuator']} | {ctl} | {r['feedback']} | {r['runs']} | "
                     f"{f(r['success_pct'], '{:.1f}')} | {f(r['max_roll_median_deg'])} / {f(r['max_roll_p95_deg'])} | "
                     f"{f(r['speed_loss_mean_m_s'])} | {f(r['max_tank_angle_deg'], '{:.1f}')} | "
                     f"{f(r['solve_median_ms'], '{:.1f}')} / {f(r['solve_p95_ms'], '{:.1f}')} | {r['fallbacks']} |")
    return "\n".join(lines) + "\n"


def robust_study(spec: RobustSpec, out: str | Path, *, workers: int | None = None, scheduler: str | None = None,
                 compiled: bool = True, model: ShipModel | None = None, resume: bool = True, progress=None) -> dict:
    """The robustness study on the study engine: every (experiment, draw, controller, feedback) a point, the
    plant drawn from ``spec.mismatch``.

    Writes ``runs.csv`` (one row a run, resumable unless ``resume=False``), ``robust.csv``/``robust.md``/``robust.json``
    (the summary).
    """
    from prctl.hull.ship import load_model

    model = model or ShipModel()
    exps = _resonant_exps(model, spec.exps)
    check_study_guidance(spec.actuators, spec.guidance)
    for a in spec.actuators:
        if a not in ROBUST_VARIANTS:
            raise ConditionError(f"the robustness study covers {', '.join(ROBUST_VARIANTS)}, not {a!r}")
    pts = robust_points(actuators=spec.actuators, exps=exps, draws=spec.draws, seed=spec.seed,
                        t_final=spec.t_final, mode=spec.mode,
                        t_engage=spec.t_engage if spec.mode == "recovery" else 0.0, mismatch=spec.mismatch,
                        guidance=spec.guidance)
    for i, p in enumerate(pts):
        p["point"], p["compiled"], p["ship"], p["noise"] = i, compiled, model.ship, spec.noise
    ws = Workspace(load_model)
    ws.get(("model", model.ship), lambda: model)  # a serial run uses the given model itself
    rows = run_tasks(robust_point, pts, Path(out), "runs.csv", list(ROBUST_COLUMNS),
                     meta={"kind": "mpc-robust", "points": pts}, workers=workers, scheduler=scheduler,
                     loader=load_model, workspace=ws, resume=resume, progress=progress)
    summ = summarise_robust(rows)
    out = Path(out)
    cols = list(summ[0]) if summ else ["actuator"]
    _write_rows(out / "robust.csv", summ, cols)
    (out / "robust.json").write_text(json.dumps(summ, indent=1))
    (out / "robust.md").write_text(robust_markdown(summ))
    n_err = sum(r.get("status") == "error" for r in rows)
    return {"summary": summ, "rows": rows, "errors": n_err}
