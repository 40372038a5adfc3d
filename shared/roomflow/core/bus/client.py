"""Submit StageJobs to the bus and wait for their StageResults (the distributed shape).

:class:`BusExecutor` is a drop-in ``executor`` for :func:`roomflow.core.runner.run_pipeline`: it
publishes each job on ``roomflow.jobs.<stage>`` and waits for the result with the same
``job_id`` on ``roomflow.results.<run_id>``. Results are kept in a stream, so a result published
before the client subscribed is still found. Progress messages of the running job are logged.
"""

from __future__ import annotations

import asyncio
import json
import logging
import threading
import time
from collections.abc import Coroutine
from typing import Any, TypeVar

from roomflow.core.bus.auth import connect_nats
from roomflow.core.bus.subjects import (
    JOBS_STREAM, RESULTS_STREAM, ensure_streams, job_subject, progress_subject, result_subject,
)
from roomflow.core.contracts.job import StageJob, StageResult
from roomflow.core.errors import TransientError

log = logging.getLogger("roomflow.core.bus.client")
T = TypeVar("T")


class ResultTimeout(TransientError):
    """No result arrived for a job within the timeout."""


async def connect(nats_url: str, wait_s: float = 30.0):
    """A NATS connection and its JetStream context, with the roomflow streams in place.

    Waits at most wait_s seconds for the first connection (nats-py alone would retry for minutes);
    once connected, it reconnects for as long as it takes (results of hour-long jobs still arrive).
    """
    nc = await connect_nats(nats_url, "roomflow-client", wait_s, log,
                            hint="check the URL and that nats-server runs with JetStream (-js)")
    js = nc.jetstream()
    await ensure_streams(js)
    return nc, js


async def submit_job(js, job: StageJob) -> int:
    """Publish a job on roomflow.jobs.<stage> (deduplicated by job_id); returns its stream sequence."""
    ack = await js.publish(job_subject(job.stage), job.model_dump_json().encode(), stream=JOBS_STREAM,
                           headers={"Nats-Msg-Id": job.job_id})
    return ack.seq


async def wait_result(js, run_id: str, job_id: str, timeout_s: float = 3600.0,
                      log_every_s: float = 30.0) -> StageResult:
    """The first StageResult for job_id on roomflow.results.<run_id> (replayed from the stream start).

    Raises :class:`ResultTimeout` when none arrives within timeout_s seconds.
    """
    from nats.errors import TimeoutError as NatsTimeout
    from nats.js.api import DeliverPolicy

    subscription = await js.subscribe(result_subject(run_id), stream=RESULTS_STREAM, ordered_consumer=True,
                                      deliver_policy=DeliverPolicy.ALL)
    started = time.monotonic()
    last_log = started
    try:
        while True:
            remaining = timeout_s - (time.monotonic() - started)
            if remaining <= 0:
                raise ResultTimeout(f"no result for job {job_id} (run {run_id}) within {timeout_s:.0f} s",
                                    hint="check that a worker serves this stage (roomflow worker STAGE)")
            try:
                message = await subscription.next_msg(timeout=min(remaining, 1.0))
            except (NatsTimeout, asyncio.TimeoutError):
                if time.monotonic() - last_log >= log_every_s:
                    last_log = time.monotonic()
                    log.info("waiting for job %s: %.0f s", job_id, last_log - started)
                continue
            try:
                result = StageResult.model_validate_json(message.data)
            except ValueError:
                log.warning("ignoring a malformed result on %s", message.subject)
                continue
            if result.job_id == job_id:
                return result
    finally:
        await subscription.unsubscribe()


async def run_job(js, job: StageJob, timeout_s: float = 3600.0, log_every_s: float = 30.0) -> StageResult:
    """Submit a job and wait for its result, logging the worker's progress messages."""
    nc = js._nc  # the connection behind the JetStream context

    async def on_progress(message) -> None:
        try:
            update = json.loads(message.data)
            log.info("%s %3.0f%% %s", job.job_id, 100 * float(update.get("fraction", 0)), update.get("message", ""))
        except (ValueError, TypeError):
            pass

    progress = await nc.subscribe(progress_subject(job.run_id, job.job_id), cb=on_progress)
    try:
        waiting = asyncio.ensure_future(wait_result(js, job.run_id, job.job_id, timeout_s, log_every_s))
        await asyncio.sleep(0)
        await submit_job(js, job)
        return await waiting
    finally:
        await progress.unsubscribe()


class BusExecutor:
    """A run_pipeline executor that sends each job to the workers over NATS (job -> StageResult).

    Keeps one connection on an event loop in a background thread, so it can be called from
    plain synchronous code. Use as a context manager or call :meth:`close`.
    """

    def __init__(self, nats_url: str, timeout_s: float = 3600.0, log_every_s: float = 30.0,
                 connect_wait_s: float = 30.0) -> None:
        self.nats_url, self.timeout_s, self.log_every_s = nats_url, timeout_s, log_every_s
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._loop.run_forever, name="roomflow-bus-client", daemon=True)
        self._thread.start()
        try:
            self._nc, self._js = self._call(connect(nats_url, connect_wait_s))
        except BaseException:
            self._stop_loop()
            raise

    def _call(self, coroutine: Coroutine[Any, Any, T]) -> T:
        return asyncio.run_coroutine_threadsafe(coroutine, self._loop).result()

    def __call__(self, job: StageJob) -> StageResult:
        return self._call(run_job(self._js, job, self.timeout_s, self.log_every_s))

    def submit(self, job: StageJob) -> int:
        return self._call(submit_job(self._js, job))

    def wait(self, run_id: str, job_id: str, timeout_s: float | None = None) -> StageResult:
        return self._call(wait_result(self._js, run_id, job_id, timeout_s or self.timeout_s, self.log_every_s))

    def close(self) -> None:
        if self._loop.is_closed():
            return
        try:
            self._call(self._nc.drain())
        except Exception:  # noqa: BLE001 - closing anyway
            pass
        self._stop_loop()

    def _stop_loop(self) -> None:
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(timeout=5)
        self._loop.close()

    def __enter__(self) -> "BusExecutor":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
