"""One thread-count policy for the batched CasADi maps (simulations, Floquet batches, sea statistics, calibration).

``batch_threads()`` is ``PRCTL_THREADS`` when set (a positive integer), else ``min(2, os.cpu_count())``: the
machines this project targets have 2 cores, and more threads per process than cores only adds switching. A
process pool of the study engine sets ``PRCTL_THREADS=1`` in each worker (``worker_initializer``), so that N
workers use N cores, not N × 2 threads (oversubscription).
"""

from __future__ import annotations

import os

from prctl.errors import PrctlError

__all__ = ["batch_threads", "worker_initializer", "ENV"]

ENV = "PRCTL_THREADS"


def batch_threads() -> int:
    """Threads of one batched map in this process."""
    v = os.environ.get(ENV)
    if v is None or v == "":
        return max(1, min(2, os.cpu_count() or 1))
    try:
        n = int(v)
    except ValueError:
        raise PrctlError(f"{ENV} must be a positive integer, got {v!r}") from None
    if n < 1:
        raise PrctlError(f"{ENV} must be a positive integer, got {v!r}")
    return n


def worker_initializer() -> None:
    """Run in each worker process of a pool: one thread per worker."""
    os.environ[ENV] = "1"
