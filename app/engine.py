"""The engine of every study: points -> rows on local processes, serially or on a dask.distributed cluster.

``run_tasks(fn, points, out, filename, columns, meta=...)`` evaluates ``fn(point) -> row`` for every point, appends
each row to ``out/filename`` (fsync'ed) as it finishes and skips the points already there on a re-run with the
same ``meta`` (resumable; a killed study loses nothing finished). A point that raises is recorded with
``status="error"`` and its message; the study goes on. :func:`worker_model` gives each (worker) process one model
per ship.
"""

from __future__ import annotations

import csv
import json
import os
import time
from collections.abc import Callable
from pathlib import Path

from prctl.errors import PrctlError
from prctl.formats import csv_cell
from prctl.model import ShipModel
from prctl.threads import worker_initializer

__all__ = ["run_tasks", "worker_model", "csv_cell"]

_MODELS: dict = {}


def worker_model(ship: str | None = None) -> ShipModel:
    """The ship's model (default: the paper's), built once per (worker) process and ship and shared by every
    point it evaluates."""
    from prctl.hull.ship import load_model

    key = ship or "container-2007"
    if key not in _MODELS:
        _MODELS[key] = ShipModel() if key == "container-2007" else load_model(key)
    return _MODELS[key]


def _done(path: Path) -> dict[int, dict]:
    if not path.exists():
        return {}
    with path.open() as fh:
        return {int(r["point"]): r for r in csv.DictReader(fh) if r.get("status") in ("ok", "error")}


def _guarded(fn, p: dict) -> dict:
    """``fn(p)`` with the time taken; an exception becomes a row with status=error (the sweep goes on)."""
    t0 = time.perf_counter()
    try:
        row = {"point": p["point"], **fn(p)}
        row.setdefault("status", "ok")
        row.setdefault("error", "")
    except Exception as exc:  # noqa: BLE001 - a failing point is recorded and the sweep goes on
        row = {"point": p["point"], **{k: v for k, v in p.items() if k != "compiled"}, "status": "error",
               "error": f"{type(exc).__name__}: {str(exc).splitlines()[0][:300] if str(exc) else ''}"}
    row.setdefault("seconds", time.perf_counter() - t0)
    return row


def run_tasks(fn, points: list[dict], out: Path, filename: str, columns: list[str], *, meta: dict,
              workers: int | None = None, scheduler: str | None = None, resume: bool = True,
              progress: Callable[[int, int], None] | None = None) -> list[dict]:
    """The engine: ``fn(point) -> row`` for every point (each has an integer ``point``), rows appended to
    ``out/filename`` (fsync'ed) as they finish, resumable (``meta`` identifies the study in ``study.json``).

    ``scheduler``: ``None`` = local processes (``workers``, default ``os.cpu_count()``), ``"serial"``, or
    the address of a dask.distributed scheduler (``tcp://host:8786``; requires ``pip install prctl[dask]``).
    """
    import functools

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cols = ["point", *columns, "status", "error", "seconds"]
    mpath, path = out / (Path(filename).stem + ".json"), out / filename
    if path.exists() and resume:
        old = json.loads(mpath.read_text()) if mpath.exists() else None
        if old != json.loads(json.dumps(meta)):
            raise PrctlError(f"{path} holds another sweep; use another --out or --restart")
    elif path.exists():
        path.unlink()
    mpath.write_text(json.dumps(meta, indent=1))
    done = _done(path) if resume else {}
    todo = [p for p in points if p["point"] not in done]
    new_file = not path.exists()
    fh = path.open("a", newline="")
    w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
    if new_file:
        w.writeheader()
    rows = dict(done)
    n_total, n_done = len(points), len(done)
    task = functools.partial(_guarded, fn)

    def record(p, row):
        nonlocal n_done
        w.writerow({k: csv_cell(row.get(k)) for k in cols})
        fh.flush()
        os.fsync(fh.fileno())
        rows[p["point"]] = row
        n_done += 1
        if progress:
            progress(n_done, n_total)

    try:
        if scheduler == "serial" or not todo:
            for p in todo:
                record(p, task(p))
        elif scheduler is None:
            from concurrent.futures import ProcessPoolExecutor, as_completed

            with ProcessPoolExecutor(max_workers=workers or os.cpu_count(), initializer=worker_initializer) as ex:
                futs = {ex.submit(task, p): p for p in todo}
                for f in as_completed(futs):
                    record(futs[f], f.result())
        else:
            try:
                from dask.distributed import Client, as_completed
            except ImportError:
                raise PrctlError("--scheduler needs dask.distributed: pip install 'prctl[dask]'") from None
            with Client(scheduler, timeout=30) as client:
                futs = [client.submit(task, p, pure=False) for p in todo]
                index = {f.key: p for f, p in zip(futs, todo, strict=True)}
                for f in as_completed(futs):
                    record(index[f.key], f.result())
    finally:
        fh.close()
    return [rows[i] for i in sorted(rows)]
