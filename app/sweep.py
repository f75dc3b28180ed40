"""One sweep engine for parameter studies: a grid (or list) of conditions × an evaluation -> a labelled
result set (CSV), on local processes or a dask.distributed cluster.

* evaluations: ``"floquet"`` (largest multiplier of the upright roll), ``"simulate"`` (max and steady roll
  of a nonlinear run), ``"closed_loop"`` (an NMPC or baseline closed loop, see :mod:`prctl.mpc`);
* executors: ``"local"`` (a process pool, ``workers`` processes, default all cores) or a dask scheduler
  address (``scheduler="tcp://..."``, needs the optional ``dask[distributed]``); ``"serial"`` for debugging;
* results are appended to ``out/points.csv`` as each point finishes (fsync'ed), so a killed sweep loses
  nothing finished: ``resume=True`` (the default) skips the points already there. A point that raises is
  recorded with ``status="error"`` and its message, and the sweep goes on.
"""

from __future__ import annotations

import csv
import itertools
import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from prctl.errors import PrctlError
from prctl.tables import read_toml

__all__ = ["SweepSpec", "run_sweep", "evaluate_point", "EVALUATIONS", "grid_points"]

EVALUATIONS = ("floquet", "simulate", "closed_loop")
_RESULT_COLS = {
    "floquet": ["max_abs_multiplier", "exponent", "kind", "tuning"],
    "simulate": ["max_roll_deg", "steady_roll_deg", "sim_status", "tuning"],
    "closed_loop": ["max_roll_deg", "final_roll_amplitude_deg", "speed_loss_m_s", "failures", "plant_status"],
}
_PARAMS = ("omega", "U", "A_w", "phi0_deg", "z0", "t_final", "exp", "actuator", "controller", "mode")


@dataclass(frozen=True)
class SweepSpec:
    """What to sweep: ``grid`` maps parameter names to lists of values (their product is swept), or
    ``points`` lists the parameter dicts explicitly. ``fixed`` values apply to every point."""

    evaluation: str
    grid: dict | None = None
    points: tuple | None = None
    fixed: dict | None = None
    extrapolate: bool = False

    @classmethod
    def from_toml(cls, path: str | Path) -> SweepSpec:
        """A sweep file: ``evaluation``, ``[grid]`` or ``points``, optional ``[fixed]`` and ``extrapolate``."""
        cfg = read_toml(path, "sweep file")
        bad = set(cfg) - {"evaluation", "grid", "points", "fixed", "extrapolate"}
        if bad or "evaluation" not in cfg:
            raise PrctlError(f"sweep file {path}: needs 'evaluation'; unknown keys: {', '.join(sorted(bad))}")
        return cls(cfg["evaluation"], grid=cfg.get("grid"), points=tuple(cfg.get("points", ())) or None,
                   fixed=cfg.get("fixed"), extrapolate=bool(cfg.get("extrapolate", False)))

    def expand(self) -> list[dict]:
        if self.evaluation not in EVALUATIONS:
            raise PrctlError(f"unknown evaluation {self.evaluation!r}; choose one of {', '.join(EVALUATIONS)}")
        fixed = dict(self.fixed or {})
        pts = list(grid_points(self.grid)) if self.grid else [dict(p) for p in (self.points or ())]
        if not pts:
            raise PrctlError("the sweep has no points (give grid or points)")
        out = []
        for i, p in enumerate(pts):
            q = {**fixed, **p}
            bad = set(q) - set(_PARAMS)
            if bad:
                raise PrctlError(f"unknown sweep parameters: {', '.join(sorted(bad))}")
            out.append({"point": i, **q})
        return out


def grid_points(grid: dict):
    keys = list(grid)
    for vals in itertools.product(*[list(np.atleast_1d(grid[k])) for k in keys]):
        yield {k: (v.item() if hasattr(v, "item") else v) for k, v in zip(keys, vals, strict=True)}


_MODEL = None


def _model():
    global _MODEL
    if _MODEL is None:
        from prctl.model import ShipModel

        _MODEL = ShipModel()
    return _MODEL


def evaluate_point(evaluation: str, params: dict, extrapolate: bool = False) -> dict:
    """Evaluate one point (runs in a worker). Returns the result columns plus status/error/seconds."""
    t0 = time.perf_counter()
    try:
        from prctl.model import Condition

        m = _model()
        if evaluation == "closed_loop":
            from prctl.mpc.scenarios import run_scenario

            s = run_scenario(params.get("exp", 1172), params.get("actuator", "tank"),
                             mode=params.get("mode", "prevention"), controller=params.get("controller", "lqr"),
                             t_final=float(params.get("t_final", 600.0)), model=m, compiled=False)
            res = {k: s.get(k) for k in _RESULT_COLS["closed_loop"]}
        else:
            if "exp" in params:
                c = m.condition(params["exp"])
                cond = Condition(c.omega, c.U, c.A_w, z0=c.z0, phi0=c.phi0)
            else:
                cond = Condition(float(params["omega"]), float(params["U"]), float(params["A_w"]),
                                 z0=float(params.get("z0", 0.05)), phi0=np.radians(float(params.get("phi0_deg", 0.5))))
            tuning = cond.omega_e / m.roll_natural_frequency()
            if evaluation == "floquet":
                from prctl.analysis.ship_floquet import ship_floquet

                f = ship_floquet(m, cond, extrapolate=extrapolate)
                res = {"max_abs_multiplier": f.verdict.max_abs, "exponent": f.verdict.exponent,
                       "kind": f.verdict.kind, "tuning": tuning}
            else:
                from prctl.simulate import simulate

                T = float(params.get("t_final", 1000.0))
                r = simulate(m, cond, t_final=T, extrapolate=extrapolate)
                res = {"max_roll_deg": float(np.degrees(r.max_abs("phi"))),
                       "steady_roll_deg": float(np.degrees(r.max_abs("phi", r.time[-1] - min(200.0, T / 4)))),
                       "sim_status": r.status, "tuning": tuning}
        res.update(status="ok", error="")
    except Exception as exc:  # noqa: BLE001 - a failing point is recorded and the sweep goes on
        res = {k: None for k in _RESULT_COLS[evaluation]}
        res.update(status="error", error=f"{type(exc).__name__}: {str(exc).splitlines()[0][:300]}")
    res["seconds"] = time.perf_counter() - t0
    return res


def _columns(evaluation):
    return ["point", *_PARAMS, *_RESULT_COLS[evaluation], "status", "error", "seconds"]


def _done(path: Path) -> dict[int, dict]:
    if not path.exists():
        return {}
    with path.open() as fh:
        return {int(r["point"]): r for r in csv.DictReader(fh) if r.get("status") in ("ok", "error")}


def run_sweep(spec: SweepSpec, out: str | Path, *, workers: int | None = None, scheduler: str | None = None,
              resume: bool = True, progress: Callable[[int, int], None] | None = None) -> list[dict]:
    """Run the sweep; returns all rows (finished earlier and now), ordered by point index.

    ``scheduler``: ``None`` = local processes (``workers``, default ``os.cpu_count()``), ``"serial"``, or
    the address of a dask.distributed scheduler (``tcp://host:8786``; requires ``pip install prctl[dask]``).
    """
    pts = spec.expand()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    meta = {"evaluation": spec.evaluation, "points": pts, "extrapolate": spec.extrapolate}
    mpath, path = out / "sweep.json", out / "points.csv"
    if path.exists() and resume:
        old = json.loads(mpath.read_text()) if mpath.exists() else None
        if old != json.loads(json.dumps(meta)):
            raise PrctlError(f"{path} holds another sweep; use another --out or --restart")
    elif path.exists():
        path.unlink()
    mpath.write_text(json.dumps(meta, indent=1))
    done = _done(path) if resume else {}
    todo = [p for p in pts if p["point"] not in done]
    cols = _columns(spec.evaluation)
    new_file = not path.exists()
    fh = path.open("a", newline="")
    w = csv.DictWriter(fh, fieldnames=cols)
    if new_file:
        w.writeheader()
    rows = dict(done)
    n_total, n_done = len(pts), len(done)

    def record(p, res):
        nonlocal n_done
        row = {**{k: p.get(k, "") for k in ("point", *_PARAMS)}, **res}
        w.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in cols})
        fh.flush()
        os.fsync(fh.fileno())
        rows[p["point"]] = row
        n_done += 1
        if progress:
            progress(n_done, n_total)

    try:
        if scheduler == "serial" or not todo:
            for p in todo:
                record(p, evaluate_point(spec.evaluation, p, spec.extrapolate))
        elif scheduler is None:
            from concurrent.futures import ProcessPoolExecutor, as_completed

            with ProcessPoolExecutor(max_workers=workers or os.cpu_count()) as ex:
                futs = {ex.submit(evaluate_point, spec.evaluation, p, spec.extrapolate): p for p in todo}
                for f in as_completed(futs):
                    record(futs[f], f.result())
        else:
            try:
                from dask.distributed import Client, as_completed
            except ImportError:
                raise PrctlError("--scheduler needs dask.distributed: pip install 'prctl[dask]'") from None
            with Client(scheduler, timeout=30) as client:
                futs = [client.submit(evaluate_point, spec.evaluation, p, spec.extrapolate, pure=False) for p in todo]
                index = {f.key: p for f, p in zip(futs, todo, strict=True)}
                for f in as_completed(futs):
                    record(index[f.key], f.result())
    finally:
        fh.close()
    return [rows[i] for i in sorted(rows)]
