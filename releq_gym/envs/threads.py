"""How many threads a batched step uses, and when it runs on one.

The task kernels (:mod:`releq_gym.envs.task_kernels`) have a serial and a parallel compiled form
(numba ``prange`` over contiguous chunks of blocks); both give the same numbers bit for bit, so the
choice below only changes the speed:

* ``num_threads`` (the vector environment's keyword), else the environment variable
  :data:`ENV_VAR` (``RELEQ_NUM_THREADS``), else every thread of numba's pool
  (``numba.config.NUMBA_NUM_THREADS``, the machine's cores by default). At most that pool.
* A step runs on one thread when the batch has fewer than :data:`PARALLEL_MIN_ROWS` rows per
  thread (where starting threads costs about what they save; the single environment always), when
  another thread of the process is inside a parallel step (numba's ``workqueue`` threading layer
  cannot run two at once; the step then runs serially instead of waiting), and in a process forked
  from one that has used the thread pool (GNU OpenMP's pool does not survive ``fork``).
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from typing import Any

import numba

from ..validation import positive_int

__all__ = ["ENV_VAR", "PARALLEL_MIN_ROWS", "max_threads", "resolve_threads", "run_step"]

#: The environment variable read when ``num_threads`` is not given.
ENV_VAR = "RELEQ_NUM_THREADS"
#: Rows per thread below which a step stays on one thread (2-core Intel Xeon: at 256 rows per
#: thread two threads are about 1.5x one; below 128 they are slower than one).
PARALLEL_MIN_ROWS = 256

_LOCK = threading.Lock()
_POOL_PID: list[int] = []  # the process that started numba's thread pool, once it has


def max_threads() -> int:
    """The size of numba's thread pool (``NUMBA_NUM_THREADS``)."""
    return int(numba.config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]


def resolve_threads(value: Any = None) -> int:
    """The thread count for ``num_threads=value`` (see the module docstring); a clear error
    naming ``num_threads`` or :data:`ENV_VAR` for anything but an int in ``[1, max_threads()]``."""
    limit = max_threads()
    if value is not None:
        return positive_int(f"num_threads (at most NUMBA_NUM_THREADS = {limit})", value, limit)
    text = os.environ.get(ENV_VAR, "").strip()
    if not text:
        return limit
    name = f"the environment variable {ENV_VAR} (at most NUMBA_NUM_THREADS = {limit})"
    try:
        number = int(text)
    except ValueError:
        raise ValueError(f"{name} must be a positive integer, got {text!r}") from None
    return positive_int(name, number, limit)


def run_step(
    serial: Callable[..., int],
    parallel: Callable[..., int],
    args: tuple[Any, ...],
    rows: int,
    threads: int,
) -> int:
    """``parallel(*args, threads)`` when threads pay and are safe, else ``serial(*args)``."""
    if threads > 1 and rows >= threads * PARALLEL_MIN_ROWS:
        pid = os.getpid()
        if (not _POOL_PID or _POOL_PID[0] == pid) and _LOCK.acquire(blocking=False):
            try:
                if not _POOL_PID:
                    _POOL_PID.append(pid)
                return parallel(*args, threads)
            finally:
                _LOCK.release()
    return serial(*args)
