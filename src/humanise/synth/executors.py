"""Where synthesis tasks run: this process, local worker processes, or a Ray cluster.

All three take ``submit(fn, *args)`` and give back results with ``completed(handles)``, in
the order they finish. Workers are started first. The tasks that make clips load the body
model (torch, anny) in the worker, once; the alignment tasks need numpy-level modules
only.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Iterator
from typing import Any

from humanise.errors import UserError

WORKER_DIED = ("a synthesis worker died; finished pairs are saved: run the same command "
               "again to resume")


MIN_PAIRS_PER_TASK = 4  # pairs of one scene per task, at least (see pipeline.tasks)


def ray_environment() -> dict[str, str]:
    """Keeps Ray on loopback and quiet: without RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0 Ray
    probes a public address to find its own IP, and it reports usage unless told not to."""
    return {"RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0", "RAY_USAGE_STATS_ENABLED": "0",
            "RAY_DEDUP_LOGS": "0"}


class Serial:
    """Runs the tasks here, one by one, as their results are asked for."""

    workers = 1
    min_pairs_per_task = 1  # nothing to balance: report every pair as it is done

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        return fn, args

    def completed(self, handles: Iterable[Any]) -> Iterator[Any]:
        for fn, args in handles:
            yield fn(*args)

    def close(self) -> None:
        pass


class LocalProcesses:
    """A pool of spawned worker processes (the parent holds torch and warp: no fork)."""

    min_pairs_per_task = MIN_PAIRS_PER_TASK

    def __init__(self, workers: int) -> None:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        self.workers = workers
        self.pool = ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"),
                                        initializer=_exit_with, initargs=(os.getpid(),))
        for _ in range(workers):  # start them now, while the main process works
            self.pool.submit(_warm_up)

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        return self.pool.submit(fn, *args)

    def completed(self, handles: Iterable[Any]) -> Iterator[Any]:
        from concurrent.futures import as_completed
        from concurrent.futures.process import BrokenProcessPool

        try:
            for future in as_completed(list(handles)):
                yield future.result()
        except BrokenProcessPool:
            raise UserError(WORKER_DIED) from None

    def close(self) -> None:
        self.pool.shutdown(cancel_futures=True)


def _exit_with(parent: int, every: float = 1.0) -> None:
    """Worker start-up: a thread that ends the worker once ``parent`` is gone (a main
    process killed with SIGKILL cannot tell its workers), so no orphan keeps computing."""
    import threading
    import time

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(every)
        os._exit(3)

    threading.Thread(target=watch, daemon=True, name="parent-watch").start()


def reachable(address: str, timeout: float = 5.0) -> None:
    """A one-line error, in seconds, for a Ray address nothing answers at (``ray.init``
    itself would wait for ever); ``auto`` and ``ray://`` client addresses are left to Ray."""
    import socket

    if address == "auto":
        return
    host, _, port = address.removeprefix("ray://").rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise UserError(f"--ray-address {address!r}: expected HOST:PORT (or auto)")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            pass
    except OSError as err:
        raise UserError(f"--ray-address {address}: no Ray cluster answers there "
                        f"({err.strerror or err}); start one with `ray start --head`") from None


def _warm_up() -> None:
    import humanise.synth.shard  # noqa: F401  (the modules every task needs)


class Ray:
    """Tasks on a Ray cluster: ``address``, or a local one on 127.0.0.1 with ``workers``
    CPUs. A task whose worker dies is retried (up to 3 times)."""

    min_pairs_per_task = MIN_PAIRS_PER_TASK

    def __init__(self, workers: int, address: str | None) -> None:
        os.environ.update(ray_environment())
        import ray

        self.ray = ray
        self.started = not ray.is_initialized()
        if self.started:
            if address:
                reachable(address)
                ray.init(address=address, include_dashboard=False, log_to_driver=False)
            else:
                env = {"OMP_NUM_THREADS": "1", **ray_environment()}
                ray.init(num_cpus=max(workers, 1), include_dashboard=False,
                         log_to_driver=False, _node_ip_address="127.0.0.1",
                         runtime_env={"env_vars": env})
        self.remote: dict[Callable[..., Any], Any] = {}
        self.workers = max(int(ray.cluster_resources().get("CPU", workers)), 1)

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        if fn not in self.remote:
            self.remote[fn] = self.ray.remote(num_cpus=1, max_retries=3,
                                              retry_exceptions=False)(fn)
        return self.remote[fn].remote(*args)

    def completed(self, handles: Iterable[Any]) -> Iterator[Any]:
        pending = list(handles)
        while pending:
            done, pending = self.ray.wait(pending, num_returns=1)
            try:
                yield self.ray.get(done[0])
            except self.ray.exceptions.WorkerCrashedError:
                raise UserError(WORKER_DIED) from None

    def close(self) -> None:
        if self.started:
            self.ray.shutdown()


def executor(backend: str, workers: int, address: str | None = None
             ) -> Serial | LocalProcesses | Ray:
    if backend == "ray":
        from humanise.extras import require

        require("ray", "--backend ray")
        return Ray(workers, address)
    return LocalProcesses(workers) if workers > 1 else Serial()
