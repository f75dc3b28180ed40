"""Closed loops against the nonlinear plant, their summaries, files and plots."""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prctl.errors import ConditionError
from prctl.model import Condition

from .plant import ControlledShip

__all__ = ["ClosedLoopResult", "run_closed_loop", "write_closed_loop"]


@dataclass(frozen=True)
class ClosedLoopResult:
    """A closed-loop run.

    Attributes
    ----------
    time : (m+1,) plant times every h [s]; states : (m+1, nx) SI at those times;
    sample_time : (n,) control sample times [s]; inputs : (n, nu) applied on [t_k, t_k + Ts);
    solve_time : (n,) [s]; status : per-sample controller status; controller, kind, mode : str;
    t_engage : float [s]; condition : Condition; plant_status : "ok" or "capsized"; t_event : float | None;
    extrapolated : bool (coefficients clamped at some point of the run).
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
    mode: str
    t_engage: float
    condition: Condition
    plant_status: str
    t_event: float | None
    extrapolated: bool
    input_scale: np.ndarray

    def state(self, name: str) -> np.ndarray:
        return self.states[:, self.state_labels.index(name)]

    def summary(self) -> dict:
        t, phi = self.time, self.state("phi")
        after = t >= self.t_engage
        st = np.array([s for s in self.status])
        engaged = np.array(self.sample_time >= self.t_engage)
        solves = self.solve_time[engaged & np.isin(st, ["ok", "fallback_shifted", "fallback_safe"])]
        deg = np.degrees
        out = {
            "controller": self.controller, "actuator": self.kind, "mode": self.mode, "t_engage_s": self.t_engage,
            "experiment": self.condition.label, "max_roll_deg": float(deg(np.abs(phi).max())),
            "max_roll_after_engage_deg": float(deg(np.abs(phi[after]).max())) if after.any() else None,
            "rms_roll_deg": float(deg(np.sqrt(np.mean(phi[after] ** 2)))) if after.any() else None,
            "final_roll_amplitude_deg": float(deg(np.abs(phi[t >= t[-1] - 100]).max())),
            "plant_status": self.plant_status, "t_event_s": self.t_event, "extrapolated": self.extrapolated,
            "failures": int(np.sum(np.isin(st, ["fallback_shifted", "fallback_safe"]))),
            "status_counts": {k: int(v) for k, v in zip(*np.unique(st, return_counts=True), strict=True)},
        }  # fmt: skip
        if "U" in self.state_labels:
            U = self.state("U")
            out["speed_loss_m_s"] = float(self.condition.U - np.mean(U[after])) if after.any() else 0.0
            out["min_speed_m_s"] = float(U.min())
            out["max_speed_m_s"] = float(U.max())
        else:
            out["speed_loss_m_s"] = 0.0
        if "chi" in self.state_labels:
            out["max_heading_change_deg"] = float(deg(np.abs(self.state("chi") - self.condition.chi).max()))
        if "tau" in self.state_labels:
            out["max_tank_angle_deg"] = float(deg(np.abs(self.state("tau")).max()))
        eng_in = self.inputs[engaged]
        if self.kind in ("tank", "utank", "none") and eng_in.size:
            out["actuator_rms_fraction"] = float(np.sqrt(np.mean((eng_in[:, 0] / self.input_scale[0]) ** 2)))
            out["actuator_max_fraction"] = float(np.abs(eng_in[:, 0] / self.input_scale[0]).max())
        if solves.size:
            ms = 1e3 * solves
            out["solve_time_ms"] = {"median": float(np.median(ms)), "p95": float(np.percentile(ms, 95)),
                                    "max": float(ms.max()), "n": int(ms.size)}
        return out


def run_closed_loop(plant: ControlledShip, controller, cond: Condition, *, t_final: float = 600.0,
                    Ts: float = 2.0, mode: str = "prevention", t_engage: float = 0.0, h: float = 1.0,
                    capsize_deg: float = 60.0, extrapolate: bool = True, x0=None) -> ClosedLoopResult:
    """Run ``controller`` on the nonlinear plant (RK4, step ``h``, input held over each sample ``Ts``).

    ``mode="prevention"``: the controller acts from t = 0; ``"recovery"``: it is idle until ``t_engage``
    (roll builds up; a U-tank's valves are closed, its fluid locked at τ = 0) and acts from then on.
    A solver failure inside the controller is handled there (fallback) and logged; the loop goes on.
    A capsize (|φ| > capsize_deg) ends the run with ``plant_status = "capsized"``; all samples so far are kept.
    """
    if mode not in ("prevention", "recovery"):
        raise ConditionError(f"mode must be 'prevention' or 'recovery', got {mode!r}")
    if mode == "prevention":
        t_engage = 0.0
    if not (0 <= t_engage < t_final):
        raise ConditionError(f"t_engage={t_engage} s must lie in [0, t_final={t_final}) s")
    n = int(round(t_final / Ts))
    if abs(n * Ts - t_final) > 1e-9:
        raise ConditionError(f"t_final={t_final} s is not a whole number of samples Ts={Ts} s")
    m = int(round(Ts / h))
    if m < 1 or abs(m * h - Ts) > 1e-9:
        raise ConditionError(f"the sample time Ts={Ts} s must be a whole number of plant steps h={h} s")
    p = plant.parameters(cond, extrapolate=extrapolate)
    F = plant.step_function(h, h)
    locked = None
    if plant.kind == "utank" and t_engage > 0:
        locked = ControlledShip(plant.model, "none")
        Fl = locked.step_function(h, h)
        pl = locked.parameters(cond, extrapolate=extrapolate)
    x = plant.initial_state(cond) if x0 is None else np.asarray(x0, float)
    X, Uin, ts, sts = [x.copy()], [], [], []
    u_prev = plant.idle_input(x, cond)
    plant_status, t_event = "ok", None
    for k in range(n):
        t = k * Ts
        if t >= t_engage:
            cs = controller.step(x, t, u_prev)
            u, stt, dt = np.asarray(cs.u, float), cs.status, cs.solve_time
        else:
            u, stt, dt = plant.idle_input(x, cond), "idle", 0.0
        Uin.append(u)
        ts.append(dt)
        sts.append(stt)
        u_prev = u
        for j in range(m):  # the plant at its own step h, input held over the sample
            if locked is not None and t < t_engage:
                xs = np.array(Fl(x[:7], np.zeros(1), pl)).ravel()
                x = np.concatenate([xs, np.zeros(plant.nx - 7)])
            else:
                x = np.array(F(x, u, p)).ravel()
            X.append(x.copy())
            if not np.all(np.isfinite(x)) or abs(x[1]) > np.radians(capsize_deg):
                plant_status, t_event = "capsized", t + (j + 1) * h
                break
        if plant_status != "ok":
            break
    X = np.array(X)
    if plant.has_U or plant.has_chi:
        U = X[:, plant.state_labels.index("U")] if plant.has_U else np.full(len(X), cond.U)
        chi = X[:, plant.state_labels.index("chi")] if plant.has_chi else np.full(len(X), cond.chi)
        extrap = not all(plant.effective_speed_range_ok(a, b) for a, b in zip(U, chi, strict=True))
    else:
        extrap = not plant.model.coefficients.range.contains(cond.omega, cond.U)
    return ClosedLoopResult(
        time=np.arange(len(X)) * h, states=X, sample_time=np.arange(len(Uin)) * Ts,
        inputs=np.array(Uin).reshape(-1, plant.nu), solve_time=np.array(ts),
        status=tuple(sts), state_labels=plant.state_labels, input_labels=plant.input_labels,
        controller=controller.name, kind=plant.kind, mode=mode, t_engage=t_engage, condition=cond,
        plant_status=plant_status, t_event=t_event, extrapolated=extrap, input_scale=plant.input_scale(),
    )  # fmt: skip


def write_closed_loop(res: ClosedLoopResult, out: str | Path, *, baseline: ClosedLoopResult | None = None) -> dict:
    """Write closed_loop.csv, summary.json and closed_loop.png (against ``baseline``, e.g. uncontrolled)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with (out / "closed_loop.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time_s", "phi_deg", *[f"x_{s}" for s in res.state_labels], *[f"u_{s}" for s in res.input_labels],
                    "solve_time_ms", "solver_status"])
        Ts = res.sample_time[1] - res.sample_time[0] if len(res.sample_time) > 1 else np.inf
        for k, t in enumerate(res.time):
            x = res.states[k]
            i = int(np.floor(t / Ts + 1e-9)) if np.isfinite(Ts) else 0
            if i < len(res.inputs):
                on_sample = abs(t - res.sample_time[i]) < 1e-9
                u = res.inputs[i]
                st = res.status[i] if on_sample else ""
                dt = f"{1e3 * res.solve_time[i]:.4g}" if on_sample else ""
            else:
                u, st, dt = [""] * len(res.input_labels), "", ""
            w.writerow([f"{t:g}", f"{np.degrees(x[1]):.6g}", *[f"{v:.10g}" for v in x],
                        *[v if isinstance(v, str) else f"{v:.8g}" for v in u], dt, st])
    s = res.summary()
    if baseline is not None:
        s["uncontrolled_max_roll_deg"] = baseline.summary()["max_roll_deg"]
    (out / "summary.json").write_text(json.dumps(s, indent=2))
    from .plots import plot_closed_loop

    plot_closed_loop(res, out / "closed_loop.png", baseline=baseline)
    return s
