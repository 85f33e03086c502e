"""Run independent units of work in one process, on local processes, or on a Ray cluster.

    from uact_gym.execution import run_units
    report = run_units(units, worker)                          # local processes, all cores
    report = run_units(units, worker, workers=1)               # a plain loop in this process
    report = run_units(units, worker, backend="ray")           # RAY_ADDRESS, a running local Ray, or a new one
    report = run_units(units, worker, backend="ray", address="ray://head:10001")
    results = report.raise_for_failures().results              # plan order

A *unit* is any picklable object and ``worker(unit)`` a module-level function returning
a picklable result. Units are meant to be coarse (seconds of work each, e.g. many
episodes), so what a backend costs per unit — a few ms on loky, ≈ 0.5 ms on Ray — does
not matter; start-up (a process pool, or a Ray instance) does, once per call.

Backends:

* ``"loky"`` (default): joblib's loky process pool, ``workers`` processes (default: the
  usable cores, ``joblib.cpu_count()``). ``workers=1`` runs the units in a plain loop in
  this process, exactly the serial path. The pool is joblib's reusable one: a second call
  finds its processes warm; they exit with this process.
* ``"serial"``: the plain loop, whatever ``workers`` says.
* ``"ray"``: every unit a Ray task (one CPU each). ``address``: ``None`` uses
  ``RAY_ADDRESS``, else a Ray already running on this machine, else starts a local one
  (``ray_init`` passes more ``ray.init`` arguments, e.g. ``num_cpus=2``); ``"auto"``
  requires a running cluster; ``"ray://HOST:PORT"`` connects through Ray Client;
  ``"HOST:PORT"`` to a cluster's GCS from one of its nodes. A Ray this call started is
  shut down when it returns; one that was already initialized is left running.
  ``workers`` caps the tasks in flight (default: no cap, Ray schedules by free CPUs).

Results come back in plan order whatever order the units finish in; a unit's result
depends only on the unit (seeds are part of the unit), never on which worker ran it.

Failures: a unit that raises does not stop the others. ``run_units`` returns a
:class:`RunReport` with every unit's result (``None`` for a failed one) and a
:class:`UnitFailure` per failed unit (its index, the unit's own ``describe()`` — for
episodes: env, policy and seeds —, the error and the worker's traceback). A worker
process that dies (segfault, out of memory) fails the units that did not finish, with the
same report. ``report.raise_for_failures()`` raises :class:`UnitsFailed`, which carries the
report, so a caller can choose either style. Ctrl-C (``KeyboardInterrupt``) propagates
after the workers are stopped: loky's processes are killed, Ray's tasks cancelled and a
Ray this call started shut down. A bad or unreachable address raises
:class:`AddressError` (a ``ValueError``) with a one-line message before anything runs.
"""

from __future__ import annotations

import dataclasses
import os
import re
import socket
import time
import traceback
from typing import Any, Callable, Sequence

BACKENDS = ("loky", "serial", "ray")

#: ``progress`` may be a function called as ``progress(done, total)`` after each unit
ProgressFn = Callable[[int, int], None]


class AddressError(ValueError):
    """A Ray address that is malformed or where no cluster answers (message says which)."""


@dataclasses.dataclass(frozen=True)
class UnitFailure:
    """One unit that did not produce a result.

    Attributes:
        index: the unit's position in the plan.
        unit: the unit itself (re-runnable: ``worker(failure.unit)``).
        error: ``"ExceptionType: message"``.
        traceback: the worker's formatted traceback ("" when the worker process died).
    """

    index: int
    unit: Any
    error: str
    traceback: str = ""

    def __str__(self) -> str:
        return f"unit {self.index} ({describe(self.unit)}): {self.error}"


@dataclasses.dataclass
class RunReport:
    """What :func:`run_units` did: results in plan order (``None`` where a unit failed),
    the failures, the backend, and times in seconds (``first_result_s``: from the call to
    the first finished unit, i.e. start-up plus one unit)."""

    results: list[Any]
    failures: list[UnitFailure]
    backend: str
    workers: int | None
    seconds: float
    first_result_s: float | None

    @property
    def ok(self) -> bool:
        return not self.failures

    def raise_for_failures(self) -> "RunReport":
        """``self`` if every unit succeeded, else raise :class:`UnitsFailed` carrying it."""
        if self.failures:
            raise UnitsFailed(self)
        return self


class UnitsFailed(RuntimeError):
    """Some units failed; ``.report`` holds every other unit's result."""

    def __init__(self, report: RunReport):
        self.report = report
        lines = [f"{len(report.failures)} of {len(report.results)} units failed:"]
        lines += [f"  {failure}" for failure in report.failures]
        super().__init__("\n".join(lines))


def describe(unit: Any) -> str:
    """A unit's own ``describe()`` when it has one, else a shortened ``repr``."""
    if hasattr(unit, "describe"):
        try:
            return str(unit.describe())
        except Exception:  # a description must never hide the real error
            pass
    text = repr(unit)
    return text if len(text) <= 200 else text[:197] + "..."


def default_workers() -> int:
    """The cores this process may use (joblib's count: affinity and cgroup limits included)."""
    import joblib

    return max(1, joblib.cpu_count())


def _guarded(worker: Callable[[Any], Any], index: int, unit: Any) -> tuple[int, bool, Any]:
    """``(index, True, result)`` or ``(index, False, (error, traceback))``; runs in the worker."""
    try:
        return index, True, worker(unit)
    except Exception as error:  # reported per unit; KeyboardInterrupt/SystemExit propagate
        return index, False, (f"{type(error).__name__}: {error}", traceback.format_exc())


class _Collector:
    """Puts finished units in their plan slots and drives the progress display."""

    def __init__(self, units: Sequence[Any], progress: bool | ProgressFn, label: str):
        self.units = units
        self.results: list[Any] = [None] * len(units)
        self.failures: dict[int, UnitFailure] = {}
        self.done: set[int] = set()
        self.start = time.perf_counter()
        self.first: float | None = None
        self._callback = progress if callable(progress) else None
        self._bar = None
        if progress is True and units:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

            self._bar = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                                 TimeElapsedColumn(), console=Console(stderr=True), transient=True)
            self._task = self._bar.add_task(label, total=len(units))
            self._bar.start()

    def add(self, index: int, ok: bool, payload: Any) -> None:
        if self.first is None:
            self.first = time.perf_counter() - self.start
        self.done.add(index)
        if ok:
            self.results[index] = payload
        else:
            error, trace = payload
            self.failures[index] = UnitFailure(index, self.units[index], error, trace)
        if self._bar is not None:
            self._bar.advance(self._task)
        if self._callback is not None:
            self._callback(len(self.done), len(self.units))

    def fail_unfinished(self, error: str) -> None:
        for index in range(len(self.units)):
            if index not in self.done:
                self.failures[index] = UnitFailure(index, self.units[index], error)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()
            self._bar = None

    def report(self, backend: str, workers: int | None) -> RunReport:
        return RunReport(self.results, [self.failures[i] for i in sorted(self.failures)], backend, workers,
                         time.perf_counter() - self.start, self.first)


def run_units(
    units: Sequence[Any],
    worker: Callable[[Any], Any],
    *,
    backend: str = "loky",
    workers: int | None = None,
    address: str | None = None,
    progress: bool | ProgressFn = True,
    label: str = "units",
    ray_init: dict[str, Any] | None = None,
) -> RunReport:
    """Run ``worker(unit)`` for every unit; see the module docstring for the backends.

    Args:
        units: picklable units, in plan order.
        worker: a picklable (module-level) function of one unit.
        backend: ``"loky"`` (default), ``"serial"`` or ``"ray"``.
        workers: processes (loky) or tasks in flight (Ray); ``None``: all cores (loky),
            no cap (Ray). Must be ≥ 1.
        address: Ray only (see the module docstring); ``None`` also reads ``RAY_ADDRESS``.
        progress: ``True``: a progress bar over units on stderr; ``False``: none; a
            function: called as ``progress(done, total)`` after each unit.
        label: the progress bar's title.
        ray_init: more ``ray.init`` keyword arguments (e.g. ``num_cpus``, ``runtime_env``).

    Returns:
        A :class:`RunReport`; call ``.raise_for_failures()`` to turn failures into an error.
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; use one of {BACKENDS}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    if address is not None and backend != "ray":
        raise ValueError(f"an address ({address!r}) needs backend='ray'")
    units = list(units)
    if backend == "ray":
        return _run_ray(units, worker, workers, address, progress, label, ray_init or {})
    n_workers = workers or default_workers()
    if backend == "serial" or n_workers == 1 or len(units) <= 1:
        return _run_serial(units, worker, progress, label, "serial" if backend == "serial" else backend)
    return _run_loky(units, worker, n_workers, progress, label)


def _run_serial(units, worker, progress, label, backend) -> RunReport:
    collector = _Collector(units, progress, label)
    try:
        for index, unit in enumerate(units):
            collector.add(*_guarded(worker, index, unit))
    finally:
        collector.close()
    return collector.report(backend, 1)


def _run_loky(units, worker, n_workers, progress, label) -> RunReport:
    from joblib import Parallel, delayed
    from joblib.externals.loky.process_executor import BrokenProcessPool

    collector = _Collector(units, progress, label)
    parallel = Parallel(n_jobs=n_workers, backend="loky", return_as="generator_unordered")
    outputs = parallel(delayed(_guarded)(worker, index, unit) for index, unit in enumerate(units))
    try:
        # a KeyboardInterrupt here reaches joblib's generator, which kills the workers
        for output in outputs:
            collector.add(*output)
    except BrokenProcessPool as error:  # a worker process died; the finished units are kept
        first_line = str(error).strip().splitlines()[0] if str(error).strip() else ""
        collector.fail_unfinished(f"worker process died before this unit finished ({type(error).__name__}: {first_line})")
    finally:
        collector.close()
    return collector.report("loky", n_workers)


_ADDRESS = re.compile(r"(?P<scheme>ray://)?(?P<host>[A-Za-z0-9_.\-]+|\[[0-9A-Fa-f:]+\]):(?P<port>\d{1,5})")


def resolve_address(address: str | None) -> str | None:
    """The Ray address to use, checked: ``None`` (start or find a local Ray), ``"auto"`` or
    a reachable ``[ray://]HOST:PORT``. ``None`` falls back to ``RAY_ADDRESS``.

    Raises:
        AddressError: malformed, or nothing listens at HOST:PORT (checked with a 5 s TCP
            connect, so a typo fails at once instead of after Ray's long retries).
    """
    source = "--address"
    if address is None:
        address, source = os.environ.get("RAY_ADDRESS") or None, "RAY_ADDRESS"
    if address is None or address in ("auto", "local"):
        return address
    match = _ADDRESS.fullmatch(address.strip())
    if match is None:
        raise AddressError(f"bad Ray address {address!r} ({source}): use 'auto', 'ray://HOST:PORT' (Ray Client, "
                           f"port 10001 by default) or 'HOST:PORT' (the head's GCS port, 6379 by default)")
    host, port = match["host"].strip("[]"), int(match["port"])
    try:
        socket.create_connection((host, port), timeout=5).close()
    except OSError as error:
        reason = error.strerror or type(error).__name__
        raise AddressError(f"no Ray cluster answers at {address} ({source}): {reason}; start one with "
                           f"'ray start --head' or correct the address") from None
    return address.strip()


def _run_ray(units, worker, workers, address, progress, label, ray_init) -> RunReport:
    try:
        import ray
    except ImportError:
        raise ValueError("backend 'ray' needs Ray: pip install 'uact_gym[ray]'") from None
    started = False
    resolved = resolve_address(address) if address is not None else None  # a bad address fails first
    if not ray.is_initialized():
        if address is None:
            resolved = resolve_address(None)  # RAY_ADDRESS
        options = {"include_dashboard": False, "logging_level": "WARNING", **ray_init}
        try:
            ray.init(address=resolved, **options)
        except ConnectionError as error:
            where = resolved or "this machine"
            raise AddressError(f"could not connect to Ray at {where}: {str(error).splitlines()[0]}") from None
        started = True
    elif address is not None:
        raise ValueError(f"Ray is already initialized in this process; cannot connect to {address!r} as well")

    collector = _Collector(units, progress, label)
    task = ray.remote(num_cpus=1)(_guarded)
    # ship the worker function once, not with every task
    worker_ref = ray.put(worker)
    queue = list(enumerate(units))[::-1]
    pending: dict[Any, int] = {}
    try:
        while queue or pending:
            while queue and (workers is None or len(pending) < workers):
                index, unit = queue.pop()
                pending[task.remote(worker_ref, index, unit)] = index
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                index = pending.pop(ref)
                try:
                    collector.add(*ray.get(ref))
                except ray.exceptions.RayError as error:  # the worker died, or the node was lost
                    lines = str(error).strip().splitlines()
                    message = f"Ray task failed: {type(error).__name__}: {lines[0] if lines else ''}"
                    collector.add(index, False, (message, str(error)))
    except KeyboardInterrupt:
        for ref in pending:
            ray.cancel(ref, force=True)
        raise
    finally:
        collector.close()
        if started:
            ray.shutdown()
    return collector.report("ray", workers)
