"""Running jobs: in this process, in `-j N` spawned local processes, or on a Dask cluster;
a worker that dies is retried once in a fresh pool.

A local worker writes each result to a file and sends only its name (`result_by_file`):
the pool's workers share one result pipe, and a worker killed halfway through writing a
large message would leave the pool's reader waiting for the rest of it for ever. A
message that small is written to the pipe whole or not at all (POSIX: a pipe write of
at most PIPE_BUF bytes is atomic).
"""

from __future__ import annotations

import os
import pickle
import sys
import tempfile
import time
import uuid

from cg4render.errors import UserError
from cg4render.tools.compare.worker import run_job


class Progress:
    """A one-line progress bar on stderr, drawn only when stderr is a terminal."""

    def __init__(self, total: int, enabled: bool):
        self.total, self.done, self.enabled = total, 0, enabled and total > 0
        self.t0 = time.perf_counter()

    def step(self, label: str = ""):
        self.done += 1
        if not self.enabled:
            return
        width = 30
        filled = int(width * self.done / self.total)
        bar = "#" * filled + "." * (width - filled)
        elapsed = time.perf_counter() - self.t0
        sys.stderr.write(f"\r[{bar}] {self.done}/{self.total} {elapsed:6.1f} s {label[:40]:<40}")
        sys.stderr.flush()

    def close(self):
        if self.enabled:
            sys.stderr.write("\n")
            sys.stderr.flush()


def execute(jobs, n_procs: int = 1, scheduler: str | None = None, progress=None,
            on_result=None, run=None) -> dict:
    """Run every job. Each result goes to ``on_result(job, result)`` as it arrives (then
    nothing is kept here); without it, the results come back as a dict key -> result.
    A job whose worker dies is retried once in a fresh pool of workers, then comes back
    failed, like any other failure.

    run : the function a worker applies to a job (a module-level function, so that it
    pickles; it never raises), `run_job` unless given; jobs need a `key`.
    """
    progress = progress or Progress(len(jobs), False)
    run = run or run_job
    results = {}

    def done(job, res):
        if on_result is None:
            results[job.key] = res
        else:
            on_result(job, res)
        progress.step(job.key)

    try:
        if scheduler:
            _execute_dask(jobs, scheduler, done, run)
        elif n_procs > 1 and len(jobs) > 1:
            with tempfile.TemporaryDirectory(prefix="cg4render-results-") as folder:
                _execute_local(jobs, n_procs, done, run, folder)
        else:
            for job in jobs:
                done(job, run(job))
    finally:
        progress.close()
    return results


def _execute_local(jobs, n_procs: int, done, run, folder: str) -> None:
    """The jobs on a pool of `n_procs` spawned processes, their results through files in
    `folder` (see the module docstring)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    # spawn, not fork: the parent may hold OpenImageIO and numpy threads
    context = multiprocessing.get_context("spawn")
    # a worker that dies (killed, out of memory) breaks the whole pool: every unfinished
    # job goes to a fresh pool, and a job in two broken pools fails
    pending, broken = list(jobs), {}
    while pending:
        with ProcessPoolExecutor(max_workers=n_procs, mp_context=context) as pool:
            futures = {pool.submit(result_by_file, run, job, folder): job for job in pending}
            pending = []
            for future in as_completed(futures):
                job = futures[future]
                try:
                    res = read_result_file(future.result())
                except BrokenProcessPool as exc:
                    broken[job.key] = broken.get(job.key, 0) + 1
                    if broken[job.key] < 2:
                        pending.append(job)
                        continue
                    res = _failed(job, exc)
                except Exception as exc:  # the job could not be sent or returned
                    res = _failed(job, exc)
                done(job, res)


def result_by_file(run, job, folder: str) -> str:
    """In a worker: run(job), its result pickled to a new file in `folder`; the file's
    name (a message of about 100 bytes, written to the result pipe in one piece, and
    only once the file is whole: a worker killed while writing sends no name)."""
    res = run(job)
    fd, path = tempfile.mkstemp(dir=folder, suffix=".pickle")
    with os.fdopen(fd, "wb") as fh:
        pickle.dump(res, fh, protocol=pickle.HIGHEST_PROTOCOL)
    return path


def read_result_file(path: str):
    """In the parent: the result `result_by_file` wrote to `path`, the file removed."""
    with open(path, "rb") as fh:
        res = pickle.load(fh)
    os.remove(path)
    return res


def _failed(job, exc) -> dict:
    return {"key": job.key, "status": "failed",
            "error": " ".join(f"{type(exc).__name__}: {exc}".split())}


def _execute_dask(jobs, address: str, done, run=run_job) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise UserError("--scheduler needs Dask distributed: pip install 'cg4render[dask]'") \
            from None
    try:
        client = Client(address, timeout="10s")
    except Exception as exc:  # OSError, TimeoutError, ValueError for a bad address
        raise UserError(f"cannot connect to the Dask scheduler at {address}: "
                        f"{' '.join(str(exc).split())}") from None
    try:
        token = uuid.uuid4().hex[:8]
        futures = {client.submit(run, job, key=f"cg4render-{token}-{i}", pure=False): job
                   for i, job in enumerate(jobs)}
        for future in as_completed(list(futures)):
            job = futures[future]
            try:
                done(job, future.result())
            except Exception as exc:  # a worker lost, or the task erred outside run_job
                done(job, _failed(job, exc))
    finally:
        client.close()
