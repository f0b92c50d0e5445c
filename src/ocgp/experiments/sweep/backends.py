"""Where a sweep's episodes run: a local pool of worker processes, or a Ray cluster.

Both backends take the same jobs (one episode each, :class:`SweepJob`), run each with
:func:`sweep_job` (one BLAS thread, its row returned), and call ``on_row(row)`` in the parent
as each episode ends, in the order they end; the sweep appends every row to ``rows.jsonl``
there, so ``--resume`` works whichever backend ran the first attempt. One tqdm bar counts all
episodes.

* ``local``: spawned processes (:class:`~concurrent.futures.ProcessPoolExecutor`). Workers end
  with their parent, whatever ends it: they ignore Ctrl-C (the parent stops them), and each
  watches its parent's pid and exits when it is gone (SIGKILL included).
* ``ray``: one Ray task per episode. With an ``address`` it joins a running cluster (``ray
  start --head`` on one machine, ``ray start --address=HEAD:PORT`` on the others); without one
  it starts a local cluster of ``workers`` CPUs and shuts it down at the end. Ray is imported
  only here, only for this backend.
"""

from __future__ import annotations

import importlib
import itertools
import logging
import multiprocessing
import os
import re
import signal
import socket
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Literal

from tqdm import tqdm

from ocgp.errors import InvalidInputError
from ocgp.experiments.plan.episode import PlanConfig, run_episode

__all__ = ["BACKENDS", "Backend", "SweepJob", "error_row", "parse_address", "require_backend",
           "run_jobs", "sweep_job"]

Backend = Literal["local", "ray"]
BACKENDS: tuple[Backend, ...] = ("local", "ray")

OnRow = Callable[[dict[str, Any]], None]

_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


@dataclass(frozen=True)
class SweepJob:
    """One episode of a sweep: its config (seed, planner and model set), the fields its row
    starts with (pair, cell, grid values), its run directory (None: no figures) and, for a
    file scene, the file's text (read once by the sweep's driver, so that no worker, on this
    machine or on a Ray cluster's, reads the file)."""

    cfg: PlanConfig
    fields: dict[str, Any] = field(default_factory=dict)
    out: str | None = None
    scene_text: str | None = None
    plugins: tuple[str, ...] = ()
    """Modules outside ocgp that registered scene families, models or planners in the
    driver (:meth:`~ocgp.experiments.registry.Registry.modules`): the worker imports them
    first, so that it knows the same names."""
    library: str | None = None
    """The model library the episode reads and extends (``--library DIR``), or None."""


def error_row(job: SweepJob, message: str) -> dict[str, Any]:
    """The row of an episode that failed: counted in the table, the sweep goes on."""
    return {**job.fields, "seed": job.cfg.seed, "scene": job.cfg.scene, "success": False,
            "reached_goal": False, "fallen": 0, "max_tip_deg": float("nan"), "violations": 0,
            "steps": 0, "observations": 0, "planner_ms_median": None, "wall_s": 0.0,
            "end": f"error: {message}", "error": True}


def sweep_job(job: SweepJob) -> dict[str, Any]:
    """Run one sweep episode with one BLAS thread; a failure becomes a row saying so
    instead of ending the sweep.

    The row's ``cpu_s`` is the CPU time the episode took in its process (seconds): unlike
    ``wall_s`` it does not grow with other work on the machine, so it says what a sweep
    costs on cores of its own."""
    from threadpoolctl import threadpool_limits

    cpu = time.process_time()
    try:
        for module in job.plugins:  # a spawned worker: the driver's registrations
            importlib.import_module(module)
        with threadpool_limits(limits=1):
            result = run_episode(job.cfg, job.out, overwrite=True, progress=False,
                                 scene_text=job.scene_text, library=job.library)
    except Exception as exc:  # noqa: BLE001 - reported in the table, the sweep goes on
        return error_row(job, f"{type(exc).__name__}: {exc}")
    return {**job.fields, "seed": job.cfg.seed, **result.metrics,
            "cpu_s": round(time.process_time() - cpu, 2)}


def run_jobs(jobs: Iterable[Any], backend: Backend, workers: int, address: str | None,
             on_row: Callable[[Any], None], progress: bool, done: int, total: int,
             run: Callable[[Any], Any] | None = None, unit: str = "episode") -> None:
    """Run ``jobs`` (``total - done`` of them, taken from the iterable only as workers free
    up: a few per worker are queued at a time) on ``backend`` with ``workers`` processes
    (Ray: the CPUs of the local cluster it starts; with ``address`` the cluster's own CPUs
    count), calling ``on_row(row)`` as each ends; one bar shows ``done`` of ``total``
    episodes and counts on. On any exception (Ctrl-C and termination signals included) the
    running episodes are stopped before it propagates.

    ``run``: what a local worker calls on each job (:func:`sweep_job` when None; the lifelong
    sweep's chains, :mod:`ocgp.experiments.sweep.lifelong`, bring their own), ``on_row`` then gets
    what it returns; ``unit`` names the jobs on the bar. Ray runs :func:`sweep_job` only."""
    if backend not in BACKENDS:
        raise InvalidInputError(f"backend={backend!r}; expected one of {list(BACKENDS)}")
    if address is not None and backend != "ray":
        raise InvalidInputError(f"address={address!r} is a Ray cluster's; it needs "
                                "backend = \"ray\" (--backend ray)")
    if run is not None and backend != "local":
        raise InvalidInputError(f"these jobs run on the local backend only; got backend = "
                                f"{backend!r}")
    ray = _import_ray() if backend == "ray" else None  # a missing Ray fails before any work
    if done >= total:
        return
    with tqdm(total=total, initial=done, desc="plan-sweep", unit=unit,
              disable=not progress) as bar:
        def counted(row: Any) -> None:
            on_row(row)
            bar.update(1)

        if ray is None:
            with _one_blas_thread():
                _run_pool(jobs, workers, counted, sweep_job if run is None else run)
        else:
            _run_ray(ray, jobs, workers, address, counted)


# ---------------------------------------------------------------------------- local pool
def _watch_parent(parent: int) -> None:
    """Exit this worker as soon as its parent is gone (re-parented: ``getppid`` changes)."""
    while True:
        time.sleep(0.2)
        if os.getppid() != parent:
            os._exit(1)


def _worker_init(parent: int) -> None:
    """Worker start-up: Ctrl-C is the parent's to handle (it stops the workers), and a
    watchdog ends the worker if the parent dies without doing so."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ.setdefault("MUJOCO_GL", "egl")
    # tqdm's default lock is a multiprocessing semaphore, registered with the parent's
    # resource tracker; a worker stopped mid-episode could not unregister it, and the tracker
    # would print a leak warning. A thread lock serves a worker that shows no bars.
    tqdm.set_lock(threading.RLock())
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True,
                     name="ocgp-parent-watch").start()


@contextmanager
def _one_blas_thread() -> Iterator[None]:
    """One BLAS thread per worker: the workers already use every core, and oversubscribed
    BLAS threads would inflate the planning times the sweep reports. Spawned workers read
    these variables when they import numpy."""
    saved = {k: os.environ.get(k) for k in _THREAD_VARS}
    os.environ.update({k: "1" for k in _THREAD_VARS})
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


QUEUED_PER_WORKER = 2
"""Jobs handed to the backend per worker at a time; the rest stay in the job iterable."""


def _run_pool(jobs: Iterable[Any], workers: int, on_row: Callable[[Any], None],
              run: Callable[[Any], Any] = sweep_job) -> None:
    """Run ``jobs`` on ``workers`` spawned processes, each by ``run(job)``, calling
    ``on_row(result)`` as each ends (at most :data:`QUEUED_PER_WORKER` jobs per worker
    submitted at a time). On any exception the workers are killed before it propagates."""
    pool = ProcessPoolExecutor(max_workers=workers,
                               mp_context=multiprocessing.get_context("spawn"),
                               initializer=_worker_init, initargs=(os.getpid(),))
    clean = False
    todo = iter(jobs)
    try:
        pending: set[Future[Any]] = {
            pool.submit(run, j) for j in itertools.islice(todo, QUEUED_PER_WORKER * workers)}
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            pending |= {pool.submit(run, j) for j in itertools.islice(todo, len(finished))}
            for future in finished:
                on_row(future.result())
        clean = True
    finally:
        if not clean:
            for process in list(getattr(pool, "_processes", {}).values()):
                process.terminate()  # the executor has no public way to stop running jobs
        pool.shutdown(wait=True, cancel_futures=True)


# ---------------------------------------------------------------------------- Ray
_HOST = re.compile(r"[A-Za-z0-9](?:[A-Za-z0-9.-]*[A-Za-z0-9])?|\[[0-9A-Fa-f:.]+\]")
"""A host name, an IPv4 address, or an IPv6 address in brackets."""

_CLIENT = "ray://"


def parse_address(address: str) -> tuple[str, int] | None:
    """``(host, port)`` of a Ray address ``HOST:PORT`` or ``ray://HOST:PORT``; None for
    ``auto`` and ``local`` (Ray finds the cluster). Anything else, a port outside 1-65535
    included, is an :class:`InvalidInputError` of one line: checked before any connection."""
    text = str(address).strip()
    if text in ("auto", "local"):
        return None
    host, sep, port = text.removeprefix(_CLIENT).rpartition(":")
    if not sep or not _HOST.fullmatch(host) or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise InvalidInputError(
            f"address={address!r} is not a Ray address: expected HOST:PORT (a host name or IP "
            "address, IPv6 in brackets, and a port from 1 to 65535), ray://HOST:PORT or auto")
    return host.strip("[]"), int(port)


def require_backend(backend: Backend, address: str | None = None) -> None:
    """Fail now, with one line, if ``backend`` cannot run here: Ray not installed, an
    address that is not one (:func:`parse_address`), or no cluster answering there."""
    if backend == "ray":
        where = parse_address(address) if address else None
        _import_ray()
        if where is not None:
            _check_reachable(address or "", where)


def _import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise InvalidInputError("--backend ray needs Ray, which is not installed: "
                                "pip install 'ocgp[ray]'") from None
    return ray


def _ray_env() -> dict[str, str]:
    """The environment of every Ray worker of the sweep: one BLAS thread, and MuJoCo's
    headless renderer for the figures."""
    return {**{k: "1" for k in _THREAD_VARS}, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}


def _check_reachable(address: str, where: tuple[str, int], timeout_s: float = 5.0) -> None:
    """The cluster at ``where`` (``address`` parsed) must accept a connection: Ray itself
    would retry for minutes before giving up."""
    host, port = where
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            pass
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise InvalidInputError(f"--address {address}: no Ray cluster answers there "
                                f"({reason}); start one with: ray start --head "
                                f"--port={port}") from None


_RAY_NICENESS = "RAY_worker_niceness"
"""Ray's setting (read by the raylet a local cluster starts) for its workers' ``nice``
value. Ray's default, 15, puts the episodes behind every process of normal priority that
shares their scheduling group (all of them where the kernel's autogroup is off), and the
sweep's ``wall_s`` and ``planner_ms_median`` would then measure the machine's other work."""


def _ray_init(ray: Any, workers: int, address: str | None) -> None:
    """Join the cluster at ``address``, or start a local one of ``workers`` CPUs (never
    joining a cluster found by chance: ``address="local"``); logs at warning level only.

    A local cluster's workers run at the driver's priority (nice 0 unless
    ``RAY_worker_niceness`` says otherwise), not Ray's default of 15; a joined cluster's
    workers run at the priority its ``ray start`` gave them."""
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    os.environ.setdefault(_RAY_NICENESS, "0")
    # Workers' output stays in the cluster's logs: an episode's row says what went wrong
    # (end, figures_error), and Ray's own start-up chatter would bury the progress bar.
    common: dict[str, Any] = {"runtime_env": {"env_vars": _ray_env()},
                              "logging_level": logging.WARNING, "log_to_driver": False}
    # Ray installs its own SIGTERM/SIGHUP handlers, which end the process at once; ocgp's
    # (RunInterrupted: the running tasks stopped, status.json "interrupted") are put back.
    handlers = {sig: signal.getsignal(sig) for sig in (signal.SIGTERM, signal.SIGHUP)}
    try:
        if address is None:
            ray.init(address="local", num_cpus=workers, include_dashboard=False, **common)
        else:
            ray.init(address=address, **common)
    except (ConnectionError, ValueError, RuntimeError) as exc:
        where = f"the Ray cluster at {address!r}" if address else "a local Ray cluster"
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InvalidInputError(f"--backend ray: cannot start or join {where}: "
                                f"{first}") from None
    finally:
        for sig, handler in handlers.items():
            if handler is not None:
                signal.signal(sig, handler)


def _run_ray(ray: Any, jobs: Iterable[SweepJob], workers: int, address: str | None,
             on_row: OnRow) -> None:
    """One Ray task per job, each row handed to ``on_row`` as its task ends (at most
    :data:`QUEUED_PER_WORKER` tasks per cluster CPU submitted at a time); on any exception
    the sweep's running tasks are cancelled. Ray is shut down at the end (which stops the
    cluster only if this started it). A local cluster gets a watcher that stops what the
    cluster leaves if this process is killed (:mod:`ocgp.experiments.sweep.ray_reaper`)."""
    from ocgp.experiments.sweep import ray_reaper

    reaper = ray_reaper.start(os.getpid()) if address is None else None
    try:
        _run_ray_tasks(ray, jobs, workers, address, on_row)
    finally:
        if reaper is not None:  # the cluster is shut down: nothing is left to stop
            reaper.terminate()
            reaper.wait()


def _run_ray_tasks(ray: Any, jobs: Iterable[SweepJob], workers: int, address: str | None,
                   on_row: OnRow) -> None:
    _ray_init(ray, workers, address)
    try:
        task = ray.remote(num_cpus=1)(sweep_job)
        cpus = int(ray.cluster_resources().get("CPU", workers)) if address else workers
        todo = iter(jobs)
        pending: dict[Any, SweepJob] = {
            task.remote(job): job
            for job in itertools.islice(todo, QUEUED_PER_WORKER * max(1, workers, cpus))}
        try:
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1)
                first_ready = set(ready)
                rest = [ref for ref in pending if ref not in first_ready]
                if rest:  # every other task that has ended meanwhile
                    more, _ = ray.wait(rest, num_returns=len(rest), timeout=0)
                    ready = [*ready, *more]
                for job in itertools.islice(todo, len(ready)):
                    pending[task.remote(job)] = job
                for ref in ready:
                    job = pending.pop(ref)
                    try:
                        row = ray.get(ref)
                    except ray.exceptions.RayError as exc:  # the worker died, say
                        first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
                        row = error_row(job, f"{type(exc).__name__}: {first}")
                    on_row(row)
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise
    finally:
        ray.shutdown()
