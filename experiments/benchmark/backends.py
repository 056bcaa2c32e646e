"""Where the cells of a benchmark run: in this process, in a local process pool, or on Ray.

Every backend runs the same function (by default :func:`experiments.benchmark.cell.execute_run`;
any module-level ``function(cell, out, threads)`` may be given, e.g. by another grid of cells) on
the same cells and reports each finished cell to the driver, which alone writes the session log, the
failure list and the tables. Results, tables and resume therefore do not depend on the backend.

* ``local`` -- ``jobs == 1``: the cells one after the other in this process; ``jobs > 1``: a
  :class:`~concurrent.futures.ProcessPoolExecutor` of ``jobs`` spawned processes.
* ``ray`` -- each cell a Ray task declaring ``num_cpus=threads``. Without ``address`` the command
  starts a local Ray instance with ``jobs * threads`` CPUs (small object store, no dashboard,
  worker logs not forwarded, its session files in a temporary folder) and stops it at the end;
  with ``address`` (``auto``, ``host:port`` or ``ray://host:port``) it joins that cluster and
  leaves it running. A task whose worker process dies (killed, out of memory, node lost) is
  retried by Ray up to ``max_retries`` times; an exception raised by the cell itself is not
  retried, it is recorded as that cell's failure.
"""

from __future__ import annotations

import contextlib
import shutil
import socket
import tempfile
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from agents.errors import ConfigError

__all__ = [
    "BACKENDS",
    "DISTRIBUTED_HINT",
    "CellFunction",
    "Done",
    "check_address",
    "check_backend",
    "import_ray",
    "ray_session",
    "run_cells",
]

#: The backends of ``--backend``.
BACKENDS = ("local", "ray")

#: How to install what ``--backend ray`` needs.
DISTRIBUTED_HINT = 'pip install "releq_gym[distributed]"'

#: ``done(spec, error)``: a cell finished (``error`` is ``None``) or raised ``error``.
Done = Callable[[Any, "BaseException | None"], None]
#: ``function(cell, out, threads)``: runs one cell, writes its result under ``out``.
CellFunction = Callable[[Any, Any, int], Any]


def run_cells(
    todo: Sequence[Any],
    out: Path,
    done: Done,
    *,
    backend: str = "local",
    jobs: int = 1,
    threads: int = 1,
    address: str | None = None,
    max_retries: int = 3,
    started: Callable[[], None] | None = None,
    function: CellFunction | None = None,
) -> None:
    """Run every cell of ``todo`` on ``backend``, calling ``done`` as each one ends.

    ``started()`` is called once the backend is ready (Ray connected), before the first cell.
    ``function(cell, out, threads)`` runs one cell (default
    :func:`~experiments.benchmark.cell.execute_run`); it must be importable by name (module
    level) so that worker processes and Ray workers can load it.

    Raises:
        ConfigError: For an unknown backend, a missing Ray installation or an unreachable
            ``address``.
    """
    check_backend(backend, address)
    if function is None:
        from .cell import execute_run

        function = execute_run
    run: CellFunction = function
    on_ready = started or (lambda: None)
    if not todo:
        on_ready()
        return
    if backend == "local":
        on_ready()
        _run_local(run, todo, out, done, jobs, threads)
    else:
        _run_ray(run, todo, out, done, jobs, threads, address, max_retries, on_ready)


def check_backend(backend: str, address: str | None = None) -> None:
    """Check the backend's name, that it is installed, and that ``address`` answers.

    Raises:
        ConfigError: Naming ``--backend`` or ``--address``.
    """
    if backend not in BACKENDS:
        raise ConfigError(f"--backend {backend!r}: expected one of {', '.join(BACKENDS)}")
    if address is not None and backend != "ray":
        raise ConfigError(f"--address {address!r} needs --backend ray")
    if backend == "ray":
        import_ray()
        if address is not None:
            check_address(address)


# ------------------------------------------------------------------------------------ local
def _run_local(
    execute_run: CellFunction,
    todo: Sequence[Any],
    out: Path,
    done: Done,
    jobs: int,
    threads: int,
) -> None:
    if jobs <= 1:
        for spec in todo:
            try:
                execute_run(spec, out, threads)
            except Exception as error:  # noqa: BLE001 - recorded by the driver, the grid goes on
                done(spec, error)
            else:
                done(spec, None)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
        futures = {pool.submit(execute_run, spec, str(out), threads): spec for spec in todo}
        for future in as_completed(futures):
            try:
                future.result()
            except Exception as error:  # noqa: BLE001 - recorded by the driver
                done(futures[future], error)
            else:
                done(futures[future], None)


# -------------------------------------------------------------------------------------- ray
def import_ray() -> Any:
    """The ``ray`` module; :class:`ConfigError` naming the extra to install if it is missing."""
    try:
        import ray
    except ImportError as error:
        raise ConfigError(
            f"--backend ray needs Ray, which is not installed ({error}): {DISTRIBUTED_HINT}"
        ) from None
    return ray


def check_address(address: str, timeout: float = 5.0) -> None:
    """Check that a Ray ``address`` (``host:port`` or ``ray://host:port``) accepts connections.

    ``auto`` is left to Ray (it finds the local cluster or says there is none).

    Raises:
        ConfigError: Naming the address, if it is malformed or nothing answers there.
    """
    if address == "auto":
        return
    hostport = address.removeprefix("ray://")
    host, sep, port_text = hostport.rpartition(":")
    if not sep or not host or not port_text.isdigit() or not 0 < int(port_text) < 65536:
        raise ConfigError(f"--address {address!r}: expected auto, host:port or ray://host:port")
    try:
        with socket.create_connection((host.strip("[]"), int(port_text)), timeout=timeout):
            pass
    except OSError as error:
        raise ConfigError(
            f"--address {address!r}: cannot reach a Ray cluster there ({error}); start one with "
            "`ray start --head` or check the host and port"
        ) from None


@contextlib.contextmanager
def ray_session(
    address: str | None = None, num_cpus: int = 1, temp_root: str | None = None
) -> Iterator[Any]:
    """Ray, initialised for the duration of the block.

    Without ``address``: a local instance of ``num_cpus`` CPUs, started here and shut down at
    the end (its session files in a fresh temporary folder under ``temp_root``, default the
    system's, removed afterwards). With ``address``: a connection to that cluster. If Ray is
    already initialised in this process, it is used as it is and left running.
    """
    ray = import_ray()
    if ray.is_initialized():
        yield ray
        return
    quiet: dict[str, Any] = {"log_to_driver": False, "logging_level": "ERROR"}
    temp_dir: str | None = None
    if address is None:
        temp_dir = tempfile.mkdtemp(prefix="releq_ray_", dir=temp_root)
        ray.init(
            num_cpus=num_cpus,
            object_store_memory=100 * 1024 * 1024,
            include_dashboard=False,
            _temp_dir=temp_dir,
            **quiet,
        )
    else:
        check_address(address)
        try:
            ray.init(address=address, **quiet)
        except (ConnectionError, RuntimeError, TimeoutError, ValueError) as error:
            raise ConfigError(
                f"--address {address!r}: cannot connect to a Ray cluster ({error})"
            ) from None
    try:
        yield ray
    finally:
        ray.shutdown()
        if temp_dir is not None:
            shutil.rmtree(temp_dir, ignore_errors=True)


def _run_ray(
    execute_run: CellFunction,
    todo: Sequence[Any],
    out: Path,
    done: Done,
    jobs: int,
    threads: int,
    address: str | None,
    max_retries: int,
    on_ready: Callable[[], None],
) -> None:
    import_ray()
    with ray_session(address, num_cpus=jobs * threads) as ray:
        on_ready()
        task = ray.remote(num_cpus=threads, max_retries=max_retries, retry_exceptions=False)(
            execute_run
        )
        pending = {task.remote(spec, str(out), threads): spec for spec in todo}
        try:
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1)
                for ref in ready:
                    spec = pending.pop(ref)
                    try:
                        ray.get(ref)
                    except ray.exceptions.RayTaskError as error:
                        cause = error.cause if isinstance(error.cause, BaseException) else error
                        done(spec, cause)
                    except ray.exceptions.RayError as error:  # worker lost beyond retries
                        done(spec, error)
                    else:
                        done(spec, None)
        finally:
            for ref in pending:  # interrupted: stop what is still running
                with contextlib.suppress(Exception):
                    ray.cancel(ref, force=True)
