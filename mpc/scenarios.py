"""Scenario runners behind ``prctl mpc`` and ``prctl mpc-compare``."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from prctl.errors import ConditionError
from prctl.model import ShipModel

from .closed_loop import run_closed_loop, write_closed_loop
from .controllers import LQRTank, NMPCController, NoControl, SpeedRule
from .nmpc import NMPC, NMPCConfig
from .plant import KINDS, ControlledShip

__all__ = ["run_scenario", "compare_controllers", "CONTROLLERS", "ACTUATORS"]

CONTROLLERS = ("nmpc", "lqr", "rule", "none")
ACTUATORS = tuple(k for k in KINDS if k != "none")


def _controller(name, plant, cond, cfg, nmpc=None):
    if name == "nmpc":
        return NMPCController(plant, cond, config=cfg, nmpc=nmpc)
    if name == "lqr":
        if plant.kind not in ("tank", "utank"):
            raise ConditionError(f"the LQR baseline is for the tank actuators, not {plant.kind!r}")
        return LQRTank(plant, cond, Ts=cfg.Ts)
    if name == "rule":
        if not plant.has_U:
            raise ConditionError(f"the speed-change rule needs a speed actuator, not {plant.kind!r}")
        return SpeedRule(plant, cond, Ts=cfg.Ts)
    if name == "none":
        return NoControl(plant, cond)
    raise ConditionError(f"unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}")


def run_scenario(exp, actuator: str, *, mode: str = "prevention", controller: str = "nmpc", t_final: float = 800.0,
                 t_engage: float = 400.0, out: str | Path | None = None, compiled: bool = True,
                 model: ShipModel | None = None) -> dict:
    """One closed loop for experiment ``exp`` (and its uncontrolled twin); writes into ``out``."""
    model = model or ShipModel()
    cond = model.condition(exp)
    if actuator not in ACTUATORS:
        raise ConditionError(f"unknown actuator {actuator!r}; choose one of {', '.join(ACTUATORS)}")
    plant = ControlledShip(model, actuator)
    cfg = NMPCConfig.for_kind(actuator, compiled=compiled)
    ctl = _controller(controller, plant, cond, cfg)
    kw = dict(t_final=t_final, Ts=cfg.Ts, mode=mode, t_engage=t_engage)
    base = run_closed_loop(plant, NoControl(plant, cond), cond, **kw)
    res = run_closed_loop(plant, ctl, cond, **kw)
    if out is not None:
        return write_closed_loop(res, out, baseline=base)
    s = res.summary()
    s["uncontrolled_max_roll_deg"] = base.summary()["max_roll_deg"]
    return s


_COMPARE = {"tank": ("nmpc", "lqr", "none"), "utank": ("nmpc", "lqr", "none"), "speed": ("nmpc", "rule", "none"),
            "heading": ("nmpc", "none"), "speed+heading": ("nmpc", "none")}
COMPARE_COLUMNS = ("exp", "actuator", "controller", "mode", "max_roll_deg", "max_roll_after_engage_deg",
                   "rms_roll_deg", "final_roll_amplitude_deg", "speed_loss_m_s", "actuator_rms_fraction",
                   "max_tank_angle_deg", "solve_median_ms", "solve_p95_ms", "failures", "extrapolated", "plant_status")


def compare_controllers(out: str | Path, *, actuators=("tank", "speed"), exps=None, mode: str = "prevention",
                        t_final: float = 600.0, t_engage: float = 300.0, compiled: bool = True,
                        model: ShipModel | None = None, progress=None) -> list[dict]:
    """NMPC against the baselines on the experiments that resonated in the tank (Table 8 ≥ 5°).

    Writes ``compare.csv``, ``compare.md`` and ``compare.json`` into ``out``.
    """
    model = model or ShipModel()
    if exps is None:
        exps = [e.exp for e in model.data.experiments if e.max_roll_exp_deg >= 5.0]
    rows = []
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for a in actuators:
        if a not in _COMPARE:
            raise ConditionError(f"unknown actuator {a!r}")
        plant = ControlledShip(model, a)
        cfg = NMPCConfig.for_kind(a, compiled=compiled)
        nmpc = None
        for e in exps:
            cond = model.condition(e)
            for cname in _COMPARE[a]:
                if cname == "nmpc" and nmpc is None:
                    nmpc = NMPC(plant, cond, cfg)  # built once per actuator: the wave enters as parameters
                ctl = _controller(cname, plant, cond, cfg, nmpc=nmpc)
                r = run_closed_loop(plant, ctl, cond, t_final=t_final, Ts=cfg.Ts, mode=mode, t_engage=t_engage)
                s = r.summary()
                st = s.get("solve_time_ms", {})
                rows.append({"exp": e, "actuator": a, "controller": cname, "mode": mode,
                             **{k: s.get(k) for k in COMPARE_COLUMNS if k in s},
                             "solve_median_ms": st.get("median") if cname == "nmpc" else None,
                             "solve_p95_ms": st.get("p95") if cname == "nmpc" else None})
                if progress:
                    progress(len(rows))
    with (out / "compare.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(COMPARE_COLUMNS))
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else (f"{r[k]:.4g}" if isinstance(r[k], float) else r[k]))
                        for k in COMPARE_COLUMNS})
    (out / "compare.json").write_text(json.dumps(rows, indent=1))
    (out / "compare.md").write_text(compare_markdown(rows))
    return rows


def compare_markdown(rows) -> str:
    def f(v, fmt="{:.2f}"):
        return "" if v is None else fmt.format(v)

    lines = ["| exp | actuator | controller | max roll [°] | roll after engage: max / rms [°] | final amplitude [°] | "
             "speed loss [m/s] | effort (rms) | max tank angle [°] | solve median / p95 [ms] | failures | "
             "extrapolated |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['exp']} | {r['actuator']} | {r['controller']} | {f(r.get('max_roll_deg'))} | "
            f"{f(r.get('max_roll_after_engage_deg'))} / {f(r.get('rms_roll_deg'))} | "
            f"{f(r.get('final_roll_amplitude_deg'))} | {f(r.get('speed_loss_m_s'))} | "
            f"{f(r.get('actuator_rms_fraction'))} | {f(r.get('max_tank_angle_deg'), '{:.1f}')} | "
            f"{f(r.get('solve_median_ms'), '{:.1f}')} / {f(r.get('solve_p95_ms'), '{:.1f}')} | "
            f"{r.get('failures', '')} | {'yes' if r.get('extrapolated') else 'no'} |")
    return "\n".join(lines) + "\n"
