"""The engine of every study: points -> rows, serially, on local processes or on a dask.distributed cluster.

``run_tasks(fn, points, out, filename, columns, meta=...)`` evaluates ``fn(point, workspace)`` for every point
(a row, or a list of rows that share the point's index), appends the rows to ``out/filename`` (fsync'ed) as each
point finishes and skips the points already there on a re-run with the same ``meta`` (resumable; a killed study
loses nothing finished). A point that raises is recorded with ``status="error"`` and its message; the study goes
on. Charts, sweeps, exceedance, robustness and supervision studies all run on it.

A :class:`Workspace` holds what one process builds once and shares between the points it evaluates (the ship's
model, a compiled controller): a serial run makes a fresh one for the run; each worker process of a pool, or
of a dask cluster, has its own for the pool's life. It is the only state the engine keeps, and it lives in
the worker processes, never in the process that called ``run_tasks``.
"""

from __future__ import annotations

import csv
import functools
import json
import os
import time
from collections.abc import Callable
from pathlib import Path

from prctl._runtime.cache import FunctionCache
from prctl._runtime.formats import CsvTable
from prctl._runtime.threads import worker_initializer
from prctl.errors import PrctlError
from prctl.model.third_order import ShipModel

__all__ = ["run_tasks", "Workspace"]


def _default_loader(ship: str | None) -> ShipModel:
    if ship not in (None, "", "container-2007"):
        raise PrctlError(f"this workspace has no ship loader: cannot build {ship!r} (pass loader=load_model)")
    return ShipModel()


class Workspace:
    """Objects built once per process and shared by the points it evaluates.

    Parameters
    ----------
    loader : callable, optional
        ``loader(ship) -> ShipModel`` for a ship name (``None`` = the paper's ship); default: the paper's ship
        only (:func:`prctl.hull.ship.load_model` loads every ship; the core cannot import it).
    """

    def __init__(self, loader: Callable[[str | None], ShipModel] | None = None):
        self.loader = loader or _default_loader
        self._items = FunctionCache()  # thread-safe: a dask worker runs its tasks in threads

    def get(self, key, build: Callable[[], object]):
        """The object under ``key``, built by ``build()`` on first use."""
        return self._items.get(key, build)

    def model(self, ship: str | None = None) -> ShipModel:
        """The ship's model (default: the paper's), built once in this workspace."""
        key = ship or "container-2007"
        return self.get(("model", key), lambda: self.loader(None if key == "container-2007" else key))


#: the workspace of a worker process (set by the pool's initializer, or on a dask worker's first task)
_WORKER: Workspace | None = None


def _init_worker(loader) -> None:
    global _WORKER
    worker_initializer()
    _WORKER = Workspace(loader)


def _in_worker(fn, loader, record_errors: bool, p: dict):
    if _WORKER is None:  # a dask worker: no initializer ran
        _init_worker(loader)
    return _guarded(fn, _WORKER, p, record_errors)


def _done(path: Path) -> dict[int, list[dict]]:
    if not path.exists():
        return {}
    rows: dict[int, list[dict]] = {}
    with path.open() as fh:
        for r in csv.DictReader(fh):
            if r.get("status") in ("ok", "error"):
                rows.setdefault(int(r["point"]), []).append(r)
    return rows


def _guarded(fn, ws: Workspace, p: dict, record_errors: bool = True) -> list[dict]:
    """``fn(p, ws)`` as rows with the time taken; an exception becomes a row with status=error (the study goes
    on), or propagates (``record_errors=False``: nothing of the point is written)."""
    t0 = time.perf_counter()
    try:
        out = fn(p, ws)
        rows = [{"point": p["point"], **r} for r in (out if isinstance(out, list) else [out])]
        for r in rows:
            r.setdefault("status", "ok")
            r.setdefault("error", "")
    except Exception as exc:  # noqa: BLE001 - a failing point is recorded and the study goes on
        if not record_errors:
            raise
        rows = [{"point": p["point"], **{k: v for k, v in p.items() if k != "compiled"}, "status": "error",
                 "error": f"{type(exc).__name__}: {str(exc).splitlines()[0][:300] if str(exc) else ''}"}]
    dt = time.perf_counter() - t0
    for r in rows:
        r.setdefault("seconds", dt)
    return rows


def run_tasks(fn, points: list[dict], out: Path, filename: str, columns: list[str], *, meta: dict,
              workers: int | None = None, scheduler: str | None = None, resume: bool = True,
              loader: Callable[[str | None], ShipModel] | None = None, workspace: Workspace | None = None,
              record_errors: bool = True, progress: Callable[[int, int], None] | None = None) -> list[dict]:
    """The engine: ``fn(point, workspace)`` for every point (each has an integer ``point``), rows appended to
    ``out/filename`` (fsync'ed) as they finish, resumable (``meta`` identifies the study in the sidecar
    ``<filename stem>.json``).

    ``scheduler``: ``None`` = local processes (``workers``, default ``os.cpu_count()``), ``"serial"`` (in this
    process, in ``workspace`` or a fresh :class:`Workspace`), or the address of a dask.distributed scheduler
    (``tcp://host:8786``; requires ``pip install prctl[dask]``). ``loader`` builds a ship's model by name in
    each workspace. ``record_errors=False``: a point that raises stops the study with its exception (the
    finished points are kept), instead of being recorded as an error row that a re-run would skip. Returns the
    rows (finished earlier and now) in point order.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cols = ["point", *columns, "status", "error", "seconds"]
    mpath, path = out / (Path(filename).stem + ".json"), out / filename
    if path.exists() and resume:
        old = json.loads(mpath.read_text()) if mpath.exists() else None
        if old != json.loads(json.dumps(meta)):
            raise PrctlError(f"{path} holds another study; use another --out or --restart")
    elif path.exists():
        path.unlink()
    mpath.write_text(json.dumps(meta, indent=1))
    done = _done(path) if resume else {}
    todo = [p for p in points if p["point"] not in done]
    table = CsvTable(path, cols, append=True, sync=True)
    rows = dict(done)
    n_total, n_done = len(points), len(done)

    def record(p, prow):
        nonlocal n_done
        table.write(*prow)
        rows[p["point"]] = prow
        n_done += 1
        if progress:
            progress(n_done, n_total)

    try:
        if scheduler == "serial" or not todo:
            ws = workspace or Workspace(loader)
            for p in todo:
                record(p, _guarded(fn, ws, p, record_errors))
        elif scheduler is None:
            from concurrent.futures import ProcessPoolExecutor, as_completed

            task = functools.partial(_in_worker, fn, loader, record_errors)
            with ProcessPoolExecutor(max_workers=workers or os.cpu_count(), initializer=_init_worker,
                                     initargs=(loader,)) as ex:
                futs = {ex.submit(task, p): p for p in todo}
                for f in as_completed(futs):
                    record(futs[f], f.result())
        else:
            try:
                from dask.distributed import Client, as_completed
            except ImportError:
                raise PrctlError("--scheduler needs dask.distributed: pip install 'prctl[dask]'") from None
            task = functools.partial(_in_worker, fn, loader, record_errors)
            with Client(scheduler, timeout=30) as client:
                futs = [client.submit(task, p, pure=False) for p in todo]
                index = {f.key: p for f, p in zip(futs, todo, strict=True)}
                for f in as_completed(futs):
                    record(index[f.key], f.result())
    finally:
        table.close()
    return [r for i in sorted(rows) for r in rows[i]]
