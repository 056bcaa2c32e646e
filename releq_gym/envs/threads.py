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
* On a machine whose cores are busy with other work a parallel step waits for the operating system
  to schedule its threads, which can cost more than the whole serial step. The vector environment
  therefore times its steps (:class:`AdaptiveThreads`): it runs the mode (one thread or all) whose
  recent median time per step is lower, and re-tries the other one at intervals that double while
  it stays the slower (from 64 to 4096 steps).
"""

from __future__ import annotations

import os
import statistics
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any, TypeVar

from .._numba import nb, numba
from ..validation import positive_int

__all__ = [
    "ENV_VAR",
    "PARALLEL_MIN_ROWS",
    "AdaptiveThreads",
    "chunk_blocks",
    "max_threads",
    "resolve_threads",
    "run_step",
]

#: The environment variable read when ``num_threads`` is not given.
ENV_VAR = "RELEQ_NUM_THREADS"
#: Rows per thread below which a step stays on one thread (2-core Intel Xeon: at 256 rows per
#: thread two threads are about 1.5x one; below 128 they are slower than one).
PARALLEL_MIN_ROWS = 256

_LOCK = threading.Lock()
_POOL_PID: list[int] = []  # the process that started numba's thread pool, once it has


R = TypeVar("R")


@nb.njit(cache=True, nogil=True, inline="always")
def chunk_blocks(chunk, blocks, threads):  # noqa: ANN001, ANN201
    """Blocks ``b0 .. b1 - 1`` of thread ``chunk`` of ``threads`` in a parallel pass over
    ``blocks`` blocks (contiguous, sizes within one): the one split of the parallel task step and
    of the full ``info``'s copy, so that each thread copies the rows it has just stepped."""
    return chunk * blocks // threads, (chunk + 1) * blocks // threads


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
    serial: Callable[..., R],
    parallel: Callable[..., R],
    args: tuple[Any, ...],
    rows: int,
    threads: int,
) -> R:
    """``parallel(*args, threads)`` when threads pay and are safe, else ``serial(*args)``."""
    if _parallel_allowed(rows, threads):
        pid = os.getpid()
        if (not _POOL_PID or _POOL_PID[0] == pid) and _LOCK.acquire(blocking=False):
            try:
                if not _POOL_PID:
                    _POOL_PID.append(pid)
                return parallel(*args, threads)
            finally:
                _LOCK.release()
    return serial(*args)


def _parallel_allowed(rows: int, threads: int) -> bool:
    return threads > 1 and rows >= threads * PARALLEL_MIN_ROWS


class AdaptiveThreads:
    """Runs each step on one thread or on ``threads``, whichever has been faster lately.

    Both modes give the same numbers bit for bit; only the wall time differs. The preferred mode
    keeps its last :attr:`WINDOW` step times, their median recomputed every :attr:`WINDOW` steps.
    The other mode is re-tried after :attr:`FIRST_RETRY` steps, then after twice as many each time
    it is still the slower, up to :attr:`LAST_RETRY`: a re-try is a *trial* of :attr:`TRIAL`
    consecutive steps whose median alone stands for that mode (its older times are dropped, so a
    mode that was slow for a while is judged on how it runs now, not on stale samples). The
    preferred mode is dropped as soon as its median exceeds the other's. A bad mode costs at most
    about ``TRIAL / 64`` of the steps at first, ``TRIAL / 4096`` later.
    """

    WINDOW = 8
    TRIAL = 3
    FIRST_RETRY = 64
    LAST_RETRY = 4096

    def __init__(
        self, adaptive: bool = True, clock: Callable[[], float] = time.perf_counter
    ) -> None:
        #: ``False``: always the threads where they are allowed (no timing; for tests).
        self.adaptive = adaptive
        self.clock = clock
        self.times: tuple[deque[float], deque[float]] = (
            deque(maxlen=self.WINDOW),
            deque(maxlen=self.WINDOW),
        )
        self.median: list[float | None] = [None, None]  # one thread, parallel
        self.preferred = 1
        self.retry = self.FIRST_RETRY
        self.countdown = 0
        self.trial = 0  # steps left in the current trial of the other mode
        self._since = 0  # steps of the preferred mode since its median was recomputed
        #: Steps run in each mode (one thread, parallel), for the record.
        self.counts = [0, 0]
        #: The threads the last step was given (1, or ``threads`` where they were allowed).
        self.last_threads = 1

    def run(
        self,
        serial: Callable[..., R],
        parallel: Callable[..., R],
        args: tuple[Any, ...],
        rows: int,
        threads: int,
    ) -> R:
        """``serial(*args)`` or ``run_step(serial, parallel, args, rows, threads)``."""
        if not _parallel_allowed(rows, threads):
            self.last_threads = 1
            return serial(*args)
        if not self.adaptive:
            self.counts[1] += 1
            self.last_threads = threads
            return run_step(serial, parallel, args, rows, threads)
        if self.trial == 0:
            self.countdown -= 1
            if self.countdown <= 0:  # start a trial of the other mode, on fresh times only
                self.trial = self.TRIAL
                self.times[1 - self.preferred].clear()
        trying = self.trial > 0
        mode = 1 - self.preferred if trying else self.preferred
        self.last_threads = threads if mode else 1
        start = self.clock()
        result = run_step(serial, parallel, args, rows, threads) if mode else serial(*args)
        self.times[mode].append(self.clock() - start)
        self.counts[mode] += 1
        if trying:
            self.trial -= 1
            if self.trial == 0:
                self._decide(True)
        else:
            self._since += 1
            if self._since >= self.WINDOW:
                self._decide(False)
        return result

    def _decide(self, after_trial: bool) -> None:
        """Switch to the other mode if its median is the lower; after a trial that loses, wait
        twice as long before the next."""
        for mode in (0, 1):
            if self.times[mode]:
                self.median[mode] = statistics.median(self.times[mode])
        self._since = 0
        mine, other = self.median[self.preferred], self.median[1 - self.preferred]
        if mine is not None and other is not None and other < mine:
            self.preferred, self.retry = 1 - self.preferred, self.FIRST_RETRY
            self.countdown = self.retry
        elif after_trial:
            if mine is not None and other is not None:
                self.retry = min(2 * self.retry, self.LAST_RETRY)
            self.countdown = self.retry
