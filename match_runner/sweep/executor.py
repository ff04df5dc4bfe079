"""Playing a sweep's pending runs as tasks of a dask.distributed cluster: a ``LocalCluster`` of
worker processes on this machine (``--workers N``) or a running scheduler (``--cluster
tcp://HOST:PORT``): the same code path either way. Each worker thread plays one match at a time.

Results come back to this process, which records them in the sweep folder as they arrive, so a
sweep stopped at any moment keeps every run that had ended. A stop (Ctrl-C, SIGTERM, or
``SweepFolder.request_stop``) writes the folder's STOP file: runs in progress end early and are
not recorded, runs not yet started end at once.
"""

from __future__ import annotations

import contextlib
import logging
import signal
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import FrameType

from distributed import Client, Future, LocalCluster, as_completed, wait

from match_runner.sweep.folder import SweepFolder
from match_runner.sweep.plan import RunSpec, SweepPlan
from match_runner.sweep.result import RunResult
from match_runner.sweep.run import RunOptions, play_run

STOP_GRACE = 60.0  # wall seconds to wait, after a stop, for runs to end before leaving them


@contextmanager
def local_cluster(workers: int) -> Iterator[str]:
    """A cluster of ``workers`` single-threaded worker processes on loopback; its address.
    The workers ignore Ctrl-C (it is the sweep's to handle: they would die mid-match and
    leave the match's processes behind)."""
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # inherited by the workers
    try:
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            memory_limit=0,
            silence_logs=logging.ERROR,  # the progress bar, not the cluster's chatter
        )
    finally:
        signal.signal(signal.SIGINT, previous)
    with cluster:
        yield str(cluster.scheduler_address)


def execute(
    address: str,
    plan: SweepPlan,
    folder: SweepFolder,
    options: RunOptions,
    on_result: Callable[[RunResult], None] = lambda _r: None,
) -> list[RunResult]:
    """Play the pending runs on the cluster at ``address``; the results recorded this time.
    Returns when every run ended or, after a stop, when the runs in progress ended (at most
    ``STOP_GRACE`` seconds; workers that cannot see the STOP file finish their match)."""
    pending = folder.pending(plan)
    recorded: list[RunResult] = []
    if not pending:
        return recorded
    session = uuid.uuid4().hex[:8]
    with Client(address) as client, _stop_on_signals(folder):
        futures: dict[Future[RunResult], RunSpec] = {
            client.submit(
                play_run, plan, spec, options, key=f"{spec.run_id}-{session}", pure=False
            ): spec
            for spec in pending
        }
        taken: set[Future[RunResult]] = set()
        try:
            for future in as_completed(list(futures)):
                taken.add(future)
                _take(future, futures[future], folder, recorded, on_result)
        except KeyboardInterrupt:
            folder.request_stop()
            _drain(
                client, [f for f in futures if f not in taken], futures, folder, recorded, on_result
            )
    return recorded


def _take(
    future: Future[RunResult],
    spec: RunSpec,
    folder: SweepFolder,
    recorded: list[RunResult],
    on_result: Callable[[RunResult], None],
) -> None:
    try:
        result: RunResult = future.result()
    except Exception as error:  # a worker died or the task broke: a failed run, retried later
        result = RunResult(spec, "failed", error=f"{type(error).__name__}: {error}")
    kept = folder.record(result)
    if kept is not None:
        recorded.append(kept)
    on_result(kept or result)


def _drain(
    client: Client,
    untaken: list[Future[RunResult]],
    futures: dict[Future[RunResult], RunSpec],
    folder: SweepFolder,
    recorded: list[RunResult],
    on_result: Callable[[RunResult], None],
) -> None:
    """After a stop: keep what still ends within the grace time, then cancel the rest."""
    with contextlib.suppress(TimeoutError, KeyboardInterrupt):
        wait(untaken, timeout=STOP_GRACE)
    for future in untaken:
        if future.done():
            _take(future, futures[future], folder, recorded, on_result)
    client.cancel([f for f in untaken if not f.done()])


@contextmanager
def _stop_on_signals(folder: SweepFolder) -> Iterator[None]:
    """SIGTERM is handled as Ctrl-C: the sweep stops its runs and keeps what ended."""

    def terminate(_signum: int, _frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
