"""Where the runs of an ensemble execute: serially, on a process pool, or on Dask.

Whatever the mode, :func:`execute` yields one :class:`RunRecord` per run
index in ``todo``; the numbers depend only on each run's seed.
"""

from __future__ import annotations

import ctypes
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

import numpy as np
from tqdm.auto import tqdm

from .._errors import BackendUnavailableError, CondpercError
from .._record import RunRecord
from ._task import run_one

__all__ = ["execute"]

#: Runs executed in this process on arrays of at least this many wires also
#: show the etch's progress over its steps (a 100 x 100 etch takes about half
#: a minute, a 1000 x 1000 one hours).
STEP_PROGRESS_MIN = 10_000


def _progress_bar(total: int, initial: int, enabled: bool):
    return tqdm(total=total, initial=initial, desc="etch runs", unit="run",
                disable=not enabled, file=sys.stderr, dynamic_ncols=True)


def execute(params, seeds: Sequence[np.random.SeedSequence], times: np.ndarray,
            todo: Sequence[int], *, backend: str, workers: int | None, client,
            progress: bool, total: int, initial: int = 0,
            checkpoints: dict[int, str] | None = None,
            mechanics_options=None) -> Iterator[RunRecord]:
    """Run ``run_one`` for each index in ``todo``, yielding records as they finish.

    ``checkpoints``: the etch checkpoint file of each run (local modes).
    """
    checkpoints = checkpoints or {}
    # what every run of the ensemble shares
    common = dict(times=times, backend=backend, mechanics_options=mechanics_options)
    bar = _progress_bar(total, initial, progress)
    try:
        if client is not None:
            yield from _dask(client, params, seeds, todo, common, bar)
        elif workers is None or workers == 1 or len(todo) <= 1:
            steps = progress and params.n_wires >= STEP_PROGRESS_MIN
            for k in todo:
                rec = run_one(params, k=k, rng=seeds[k], progress=steps,
                              checkpoint=checkpoints.get(k), **common)
                bar.update(1)
                yield rec
        else:
            yield from _pool(workers, params, seeds, todo, common, bar, checkpoints)
    finally:
        bar.close()


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists (a zombie counts: its parent has yet to reap it)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover (someone else's process)
        return True
    return True


def _exit_with_parent(parent: int) -> None:
    """Pool-worker initializer: end this worker when ``parent`` dies, kill -9 included.

    ``parent`` is the process that runs the ensemble.  The worker's own
    parent is the pool's fork server, which ends when ``parent`` does.  On
    Linux the kernel sends SIGKILL to the worker when the fork server exits
    (``prctl(PR_SET_PDEATHSIG)``), at once even inside a compiled kernel;
    elsewhere, and as a second line, a daemon thread checks every second
    that the worker's parent is the same and ``parent`` is alive.  Without
    this a worker deep in an etch of hours would run on after its parent
    was killed, with no one to take its result.
    """
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover (not Linux)
        pass
    server = os.getppid()
    if not _alive(parent):  # the parent died before the line above
        os._exit(1)

    def watch():
        while True:
            time.sleep(1.0)
            if os.getppid() != server or not _alive(parent):
                os._exit(1)

    threading.Thread(target=watch, name="condperc-parent-watch", daemon=True).start()


def _context():
    """The pool's start method: a fork server that has imported condperc.

    The workers are forked from a server process started fresh (as 'spawn'
    starts its workers), so they hold none of the parent's threads (numba,
    BLAS, PySpice), and they start with condperc and its compiled kernels
    loaded, which a worker would otherwise import again (about 2.5 s of CPU
    each).  The server is started by the first pool of the process and
    lives as long as it; workers inherit its environment variables, those
    of that moment.  It does not import the parent's ``__main__``: each
    worker runs it as 'spawn' does, so a script without a main guard fails
    the same way.  Where there is no fork server (Windows): 'spawn'.
    """
    if "forkserver" not in mp.get_all_start_methods():  # pragma: no cover (Windows)
        return mp.get_context("spawn")
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload([__name__])
    return ctx


def _pool(workers, params, seeds, todo, common, bar, checkpoints):
    if getattr(mp.current_process(), "_inheriting", False):
        # a worker re-importing a script without a main guard: its pool would fail
        # to start anyway (multiprocessing refuses), after creating the locks of its
        # queues, which the resource tracker then reports as leaked
        raise CondpercError("workers: the ensemble was started while a worker imported "
                            "the script; start it under 'if __name__ == \"__main__\":'")
    ctx = _context()
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_exit_with_parent,
                             initargs=(os.getpid(),)) as pool:
        pending = {pool.submit(run_one, params, k=k, rng=seeds[k],
                               checkpoint=checkpoints.get(k), **common)
                   for k in todo}
        try:
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in finished:
                    bar.update(1)
                    yield fut.result()
        except BrokenProcessPool:
            for fut in pending:
                fut.cancel()
            raise CondpercError(
                "workers: a worker process ended abruptly (killed, out of memory, or a script "
                "that starts the ensemble outside 'if __name__ == \"__main__\":', which each "
                "worker re-imports); finished runs are kept, run again to resume") from None
        except BaseException:
            for fut in pending:
                fut.cancel()
            raise


def _dask(client, params, seeds, todo, common, bar):
    try:  # dask is an optional extra, imported only for a Dask client
        from dask.distributed import as_completed  # optional dependency
    except ImportError:  # pragma: no cover - dask is an extra
        raise BackendUnavailableError(
            "dask.distributed is not installed: pip install 'condperc[distributed]'"
        ) from None
    futures = [client.submit(run_one, params, k=k, rng=seeds[k], pure=False, **common)
               for k in todo]
    try:
        for fut in as_completed(futures):
            rec = fut.result()
            bar.update(1)
            yield rec
    except BaseException:
        client.cancel(futures)
        raise
