"""Where generation work runs: this process, a local process pool, or a Ray cluster.

Each backend maps ``expert_runs.run_chunk(cfg_dict, out, env, chunk)`` over tasks and yields
the returned statistics as tasks finish (any order). A task writes its own chunk file on the
(shared) filesystem atomically, so a task lost to a crash is simply redone by a rerun; the
generator never depends on completion order. A task that raises stops the run with an error
naming its env and chunk; finished chunks stay on disk.
"""
from __future__ import annotations

import multiprocessing as mp
import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Iterable, Iterator

from .expert_runs import run_chunk


class TaskError(RuntimeError):
    pass


def _fail(task, exc) -> TaskError:
    _, _, env, chunk = task
    return TaskError(f"generation of env {env} chunk {chunk} failed: {type(exc).__name__}: {exc}")


def run_inline(tasks: Iterable[tuple]) -> Iterator[dict]:
    """In this process. numba's parallel kernels run single-threaded meanwhile (their inputs,
    a pair's few paths, are far too small to amortise waking a thread pool) and are restored after."""
    import numba

    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        for t in tasks:
            try:
                yield run_chunk(*t)
            except (KeyboardInterrupt, ValueError):
                raise
            except Exception as exc:  # noqa: BLE001
                raise _fail(t, exc) from exc
    finally:
        numba.set_num_threads(threads)


def run_processes(tasks: list[tuple], workers: int) -> Iterator[dict]:
    """A spawn-context ProcessPoolExecutor; each worker runs numba/torch single-threaded.

    At most 2 * workers tasks are in flight, so an interrupted run has not queued the rest.
    """
    ctx = mp.get_context("spawn")
    ex = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
    todo = list(tasks)[::-1]
    running = {}
    try:
        while todo or running:
            while todo and len(running) < 2 * workers:
                t = todo.pop()
                running[ex.submit(run_chunk, *t, single_thread=True)] = t
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            for fut in done:
                t = running.pop(fut)
                exc = fut.exception()
                if exc is not None:
                    raise _fail(t, exc) from exc
                yield fut.result()
    finally:
        ex.shutdown(wait=not running, cancel_futures=True)


def run_ray(tasks: list[tuple], address: str | None = None) -> Iterator[dict]:
    """One Ray task per chunk (num_cpus=1). Uses an already initialised Ray, else ``ray.init(address)``.

    ``address=None`` starts a local Ray; ``"auto"`` or ``"ray://host:10001"`` joins a cluster,
    whose nodes must share the output directory. Ray retries a task whose worker died (a chunk
    is idempotent), never a planner failure, which is a counted result.
    """
    try:
        import ray
    except ImportError:
        raise ValueError("--backend ray needs Ray: pip install 'lit_symplan[ray]'") from None
    started = False
    if not ray.is_initialized():
        try:
            ray.init(address=address, include_dashboard=False, logging_level="warning")
        except Exception as exc:  # noqa: BLE001 - ConnectionError, RuntimeError, ...: one clear line
            where = f"the Ray cluster at {address!r}" if address else "a local Ray"
            raise ValueError(f"cannot start or join {where}: {type(exc).__name__}: "
                             f"{str(exc).splitlines()[0] if str(exc) else ''}") from None
        started = True
    remote = ray.remote(num_cpus=1, max_retries=2)(run_chunk)
    refs = {remote.remote(*t, single_thread=True): t for t in tasks}
    pending = list(refs)
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            try:
                yield ray.get(done[0])
            except Exception as exc:  # noqa: BLE001 - ray wraps the task's exception
                raise _fail(refs[done[0]], getattr(exc, "cause", None) or exc) from exc
    finally:
        for r in pending:
            ray.cancel(r, force=True)
        if started:
            ray.shutdown()


def execute(tasks: list[tuple], backend: str, workers: int | None, ray_address: str | None) -> Iterator[dict]:
    """Run tasks on the chosen backend; workers=None means one process per CPU core."""
    workers = workers or os.cpu_count() or 1
    if backend == "ray":
        return run_ray(tasks, ray_address)
    if workers <= 1 or len(tasks) <= 1:
        return run_inline(tasks)
    return run_processes(tasks, min(workers, len(tasks)))
