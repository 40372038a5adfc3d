"""The generic bus worker: serves one registered stage from the NATS JetStream work queue.

Per message (see :mod:`roomflow.core.bus.subjects` for the layout):

1. parse the :class:`StageJob`; an invalid message is dead-lettered with the validation error
   naming the field, then ``term()``-ed: the worker never crashes on it;
2. run :func:`roomflow.core.execute.execute_job` in a thread while a heartbeat sends
   ``in_progress()`` every ``heartbeat_s`` (so hour-long OpenFOAM runs are not redelivered);
3. ok: publish the StageResult to ``roomflow.results.<run_id>``, then ack;
   error_kind 'input' / 'internal': dead-letter + publish the failed result + term;
   'transient': nak with an exponential delay (dead-lettered once ``max_deliver`` is reached).

A worker killed mid-job never acks, so JetStream redelivers the job after ``ack_wait`` to
another worker; outputs are content-addressed and execute_job caches, so a re-run is harmless.
SIGTERM/SIGINT: stop fetching, let the current job finish for ``shutdown_grace_s``, else nak it
(another worker takes it at once), drain the connection and exit.
"""

from __future__ import annotations

import asyncio
import json
import logging
import os
import signal
import socket
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from roomflow.core.bus.auth import connect_nats
from roomflow.core.bus.metrics import WorkerMetrics
from roomflow.core.bus.subjects import (
    DEAD_STREAM, JOBS_STREAM, consumer_name, dead_subject, ensure_streams, job_subject, max_deliveries_advisory,
    progress_subject, result_subject,
)
from roomflow.core.contracts.job import StageJob, StageResult, utc_now
from roomflow.core.contracts.loading import describe_validation_error
from roomflow.core.errors import InputError, RoomflowError, StoreError
from roomflow.core.execute import execute_job
from roomflow.core.redact import mask_url
from roomflow.core.stages import get_stage

log = logging.getLogger("roomflow.core.bus.worker")
T = TypeVar("T")


class WorkerConfig(BaseModel):
    """Settings of one worker process."""

    model_config = ConfigDict(extra="forbid")

    stage: str
    nats_url: str = "nats://127.0.0.1:4222"
    store_url: str
    metrics_port: int = Field(default=0, ge=0, le=65535, description="Prometheus port; 0 = off")
    metrics_host: str = Field(default="127.0.0.1", description="address the metrics server binds (0.0.0.0 in a pod)")
    ack_wait_s: float = Field(default=60.0, gt=0, description="seconds without an ack/heartbeat before redelivery")
    heartbeat_s: float = Field(default=10.0, gt=0, description="seconds between in-progress acks")
    max_deliver: int = Field(default=5, ge=1, description="deliveries before a job is dead-lettered")
    work_root: Path | None = Field(default=None, description="scratch folder for job work dirs")
    fetch_timeout_s: float = Field(default=2.0, gt=0, description="long-poll of one fetch, seconds")
    connect_wait_s: float = Field(default=60.0, gt=0, description="give up if NATS is unreachable this long, s")
    backoff_s: float = Field(default=5.0, gt=0, description="first nak delay after a transient failure, seconds")
    backoff_max_s: float = Field(default=300.0, gt=0, description="cap of the nak delay, seconds")
    shutdown_grace_s: float = Field(default=20.0, ge=0, description="on SIGTERM, wait this long for the job")
    progress_interval_s: float = Field(default=2.0, gt=0, description="min seconds between progress messages")
    max_jobs: int = Field(default=0, ge=0, description="exit after this many jobs (0 = serve forever; 1 = a KEDA ScaledJob pod)")


class DeadLetter(BaseModel):
    """What is published on ``roomflow.dead.<stage>``."""

    stage: str
    reason: str = Field(description="invalid-message | wrong-stage | input | internal | retries-exhausted | "
                                    "max-deliveries")
    error: str
    job_id: str | None = None
    run_id: str | None = None
    deliveries: int = 1
    worker: str
    message: str = Field(description="the job message as received (UTF-8, replaced where not decodable)")
    at: Any = Field(default_factory=utc_now)


def backoff_delay(deliveries: int, base_s: float, cap_s: float) -> float:
    """Nak delay in seconds after the n-th delivery failed transiently: base * 2^(n-1), capped."""
    return min(cap_s, base_s * 2 ** max(0, deliveries - 1))


def _ids_of(data: bytes) -> tuple[str | None, str | None]:
    """job_id and run_id of a message that failed validation, when they are plain strings."""
    try:
        document = json.loads(data)
    except (ValueError, UnicodeDecodeError):
        return None, None
    if not isinstance(document, dict):
        return None, None
    job_id, run_id = document.get("job_id"), document.get("run_id")
    return (job_id if isinstance(job_id, str) and job_id else None,
            run_id if isinstance(run_id, str) and run_id else None)


def _in_daemon_thread(func: Callable[[], T]) -> asyncio.Future[T]:
    """Run func in a daemon thread (like asyncio.to_thread, but it cannot keep a stopping process alive)."""
    loop = asyncio.get_running_loop()
    future: asyncio.Future[T] = loop.create_future()

    def deliver(setter, value) -> None:
        if not future.done():
            setter(value)

    def target() -> None:
        try:
            value = func()
        except BaseException as error:  # noqa: BLE001 - handed to the awaiting coroutine
            _call_soon(loop, deliver, future.set_exception, error)
        else:
            _call_soon(loop, deliver, future.set_result, value)

    threading.Thread(target=target, name="roomflow-job", daemon=True).start()
    return future


def _call_soon(loop: asyncio.AbstractEventLoop, func, *args) -> None:
    try:
        loop.call_soon_threadsafe(func, *args)
    except RuntimeError:  # the loop is closed: the worker is exiting
        pass


class Worker:
    """Serves one stage: fetch, execute, publish, ack; see the module docstring."""

    def __init__(self, config: WorkerConfig, store=None, metrics: WorkerMetrics | None = None) -> None:
        from roomflow.core.store import open_store

        self.config = config
        self.spec = get_stage(config.stage)  # NotFoundError (clear) for an unknown stage
        self.store = store or open_store(config.store_url)
        self.metrics = metrics or WorkerMetrics()
        self.hostname = f"{socket.gethostname()}:{os.getpid()}"
        self.stopping = asyncio.Event()
        self.jobs_handled = 0
        self.nc = None
        self.js = None

    # --- lifecycle ----------------------------------------------------------------------
    async def connect(self) -> bool:
        """Connect, create the streams and this stage's consumer; False when stopped while connecting."""
        from nats.js.api import AckPolicy, ConsumerConfig, DeliverPolicy

        # nats-py retries the first connection forever: bound it, and let SIGTERM end the wait
        self.nc = await connect_nats(self.config.nats_url, f"roomflow-worker-{self.spec.name}",
                                     self.config.connect_wait_s, log, stopping=self.stopping,
                                     hint="check --nats (and --connect-wait) and that nats-server runs with "
                                          "JetStream (-js)")
        if self.nc is None:
            return False
        self.js = self.nc.jetstream()
        await ensure_streams(self.js)
        durable = consumer_name(self.spec.name)
        consumer = ConsumerConfig(
            name=durable, durable_name=durable, ack_policy=AckPolicy.EXPLICIT, deliver_policy=DeliverPolicy.ALL,
            ack_wait=self.config.ack_wait_s, max_deliver=self.config.max_deliver,
            filter_subject=job_subject(self.spec.name), max_ack_pending=-1)
        try:
            await self.js.add_consumer(JOBS_STREAM, config=consumer)  # create, or update ack_wait/max_deliver
        except Exception as error:  # noqa: BLE001 - e.g. an old consumer with settings that cannot change
            raise RoomflowError(f"cannot create or update the JetStream consumer {durable!r} on {JOBS_STREAM}: "
                                f"{error}", hint=f"delete it (nats consumer rm {JOBS_STREAM} {durable}) and "
                                "restart the workers") from None
        self.subscription = await self.js.pull_subscribe_bind(durable=durable, stream=JOBS_STREAM)
        # a job whose every delivery died unacked (worker killed, OOM, hung) is dead-lettered by one
        # worker of the stage (queue group) when JetStream gives up on it
        self.advisories = await self.nc.subscribe(max_deliveries_advisory(JOBS_STREAM, durable), queue=durable,
                                                  cb=self._on_max_deliveries)
        log.info("worker %s serving stage %r from %s (consumer %s, ack_wait %.1f s, heartbeat %.1f s)",
                 self.hostname, self.spec.name, mask_url(self.config.nats_url), durable, self.config.ack_wait_s,
                 self.config.heartbeat_s)
        return True

    async def run(self) -> None:
        """Serve until stop() is called (SIGTERM / SIGINT)."""
        from nats.errors import TimeoutError as NatsTimeout

        if not await self.connect():
            return
        try:
            while not self.stopping.is_set():
                try:
                    messages = await self.subscription.fetch(1, timeout=self.config.fetch_timeout_s)
                except (NatsTimeout, asyncio.TimeoutError):
                    continue
                except Exception as error:  # noqa: BLE001 - reconnects are the client's job; keep polling
                    log.warning("fetch failed: %s", error)
                    await asyncio.sleep(1.0)
                    continue
                for message in messages:
                    try:
                        await self.handle(message)
                    except Exception:  # noqa: BLE001 - e.g. the connection dropped mid-publish: unacked, so
                        log.exception("handling a job message failed; JetStream will redeliver it")
                    self.jobs_handled += 1
                    if self.config.max_jobs and self.jobs_handled >= self.config.max_jobs:
                        log.info("handled %d job(s) (--max-jobs): exiting", self.jobs_handled)
                        self.stopping.set()
        finally:
            await self.close()

    def stop(self) -> None:
        if not self.stopping.is_set():
            log.info("stopping: no new jobs; the current one gets %.0f s", self.config.shutdown_grace_s)
        self.stopping.set()

    async def close(self) -> None:
        """Unsubscribe, flush what was published (results, acks) and close the connection."""
        if self.nc is None or self.nc.is_closed:
            return
        try:
            for subscription in (getattr(self, "subscription", None), getattr(self, "advisories", None)):
                if subscription is not None:
                    await subscription.unsubscribe()
            await self.nc.flush(timeout=5)
        except Exception as error:  # noqa: BLE001 - closing anyway
            log.warning("flush before close failed: %s", error)
        await self.nc.close()

    # --- one message --------------------------------------------------------------------
    async def handle(self, message) -> None:
        stage = self.spec.name
        deliveries = message.metadata.num_delivered
        if deliveries > 1:
            self.metrics.redelivered.labels(stage).inc()
        try:
            job = StageJob.model_validate_json(message.data)
        except ValidationError as error:
            text = describe_validation_error(error, "job message")
            job_id, run_id = _ids_of(message.data)
            log.error("invalid job message dead-lettered: %s", text)
            await self.dead_letter(message, "invalid-message", text, job_id, run_id)
            if job_id and run_id:
                await self.publish_result(StageResult(job_id=job_id, run_id=run_id, stage=stage, ok=False,
                                                      error=text, error_kind="input", worker=self.hostname))
            await message.term()
            return
        if job.stage != stage:
            text = f"job {job.job_id} is for stage {job.stage!r} but came on {job_subject(stage)}"
            log.error("job %s dead-lettered (wrong-stage): %s", job.job_id, text)
            await self.dead_letter(message, "wrong-stage", text, job.job_id, job.run_id)
            await self.publish_result(StageResult(job_id=job.job_id, run_id=job.run_id, stage=job.stage, ok=False,
                                                  error=text, error_kind="input", worker=self.hostname))
            await message.term()
            return

        log.info("job %s (run %s, delivery %d) started", job.job_id, job.run_id, deliveries)
        self.loop = asyncio.get_running_loop()
        self.metrics.in_flight.labels(stage).inc()
        started = time.monotonic()
        heartbeat = asyncio.create_task(self._heartbeat(message, job))
        running = _in_daemon_thread(lambda: self._execute(job))
        try:
            result = await self._wait_for_job(running)
        finally:
            heartbeat.cancel()
            self.metrics.in_flight.labels(stage).dec()
        if result is None:  # shutting down and the job did not finish in the grace period
            log.warning("job %s not finished at shutdown: nak'ed for another worker", job.job_id)
            await message.nak()
            return
        result = result.model_copy(update={"worker": self.hostname})
        if not result.cached:
            self.metrics.duration.labels(stage).observe(time.monotonic() - started)
        await self.settle(message, job, result, deliveries)

    def _execute(self, job: StageJob) -> StageResult:
        """execute_job in the job thread; a store outage it lets through becomes a transient failure."""
        listener = self._progress_publisher(job)
        try:
            return execute_job(job, self.store, work_root=self.config.work_root, show_bar=False,
                               progress_listener=listener)
        except StoreError as error:
            kind, text = "transient", str(error)
        except Exception as error:  # noqa: BLE001 - reported as an internal failure with its type
            log.exception("job %s raised", job.job_id)
            kind, text = "internal", f"{type(error).__name__}: {error}"
        return StageResult(job_id=job.job_id, run_id=job.run_id, stage=job.stage, ok=False, error=text,
                           error_kind=kind, worker=self.hostname)

    async def _wait_for_job(self, running: asyncio.Future) -> StageResult | None:
        stop_wait = asyncio.create_task(self.stopping.wait())
        try:
            await asyncio.wait({running, stop_wait}, return_when=asyncio.FIRST_COMPLETED)
            if not running.done():
                await asyncio.wait({running}, timeout=self.config.shutdown_grace_s)
            if not running.done():
                return None
        finally:
            stop_wait.cancel()
        return running.result()

    async def settle(self, message, job: StageJob, result: StageResult, deliveries: int) -> None:
        """Publish and ack, dead-letter and term, or nak for a retry, by the result's outcome."""
        stage = self.spec.name
        if result.ok:
            await self.publish_result(result)
            await message.ack()
            self.metrics.done.labels(stage).inc()
            if result.cached:
                self.metrics.cached.labels(stage).inc()
            log.info("job %s ok in %.1f s%s", job.job_id, result.wall_seconds, " (cached)" if result.cached else "")
            return
        kind = result.error_kind or "internal"
        self.metrics.failed.labels(stage, kind).inc()
        if kind == "transient" and deliveries < self.config.max_deliver:
            delay = backoff_delay(deliveries, self.config.backoff_s, self.config.backoff_max_s)
            log.warning("job %s transient failure (delivery %d): retry in %.0f s: %s", job.job_id, deliveries,
                        delay, result.error)
            self.metrics.retried.labels(stage).inc()
            await message.nak(delay=delay)
            return
        reason = "retries-exhausted" if kind == "transient" else kind
        log.error("job %s failed (%s): %s", job.job_id, reason, result.error)
        await self.dead_letter(message, reason, result.error or "", job.job_id, job.run_id)
        await self.publish_result(result)
        await message.term()

    # --- publishing ---------------------------------------------------------------------
    async def publish_result(self, result: StageResult) -> None:
        """Publish on roomflow.results.<run_id>; a redelivered job's second result is deduplicated."""
        await self.js.publish(result_subject(result.run_id), result.model_dump_json().encode(),
                              headers={"Nats-Msg-Id": f"result-{result.job_id}"})

    async def dead_letter(self, message, reason: str, error: str, job_id: str | None, run_id: str | None,
                          data: bytes | None = None, deliveries: int | None = None) -> None:
        """Publish a DeadLetter for a received message (or for raw data with its delivery count)."""
        data = message.data if data is None else data
        deliveries = message.metadata.num_delivered if deliveries is None else deliveries
        letter = DeadLetter(stage=self.spec.name, reason=reason, error=error, job_id=job_id, run_id=run_id,
                            deliveries=deliveries, worker=self.hostname,
                            message=data.decode("utf-8", errors="replace"))
        # one letter per job: a redelivery after a worker died between publishing and term() is a duplicate
        headers = {"Nats-Msg-Id": f"dead-{self.spec.name}-{job_id}"} if job_id else None
        await self.js.publish(dead_subject(self.spec.name), letter.model_dump_json().encode(), stream=DEAD_STREAM,
                              headers=headers)
        self.metrics.dead_lettered.labels(self.spec.name, reason).inc()

    async def _on_max_deliveries(self, advisory) -> None:
        """JetStream stopped redelivering a job that was never acked: dead-letter it, tell the client, delete it."""
        from nats.js.errors import NotFoundError as StreamMessageGone

        try:
            event = json.loads(advisory.data)
            sequence, deliveries = int(event["stream_seq"]), int(event.get("deliveries", 0))
        except (ValueError, KeyError, TypeError):
            return
        try:
            stored = await self.js.get_msg(JOBS_STREAM, sequence)
        except StreamMessageGone:
            return  # acked or handled already
        except Exception as error:  # noqa: BLE001
            log.warning("cannot read job message %d after max deliveries: %s", sequence, error)
            return
        data = stored.data or b""
        job_id, run_id = _ids_of(data)
        text = (f"job {job_id or sequence} was delivered {deliveries} time(s) and never acknowledged: its worker "
                f"died or hung each time (killed, out of memory?); giving up after --max-deliver {deliveries}")
        log.error("%s", text)
        await self.dead_letter(None, "max-deliveries", text, job_id, run_id, data=data, deliveries=deliveries)
        if job_id and run_id:
            await self.publish_result(StageResult(job_id=job_id, run_id=run_id, stage=self.spec.name, ok=False,
                                                  error=text, error_kind="internal", worker=self.hostname))
        try:
            await self.js.delete_msg(JOBS_STREAM, sequence)
        except Exception as error:  # noqa: BLE001 - already gone
            log.debug("delete of job message %d: %s", sequence, error)

    async def _heartbeat(self, message, job: StageJob) -> None:
        """in_progress() every heartbeat_s so JetStream does not redeliver a long job."""
        while True:
            await asyncio.sleep(self.config.heartbeat_s)
            try:
                await message.in_progress()
            except Exception as error:  # noqa: BLE001 - a missed beat is retried on the next tick
                log.warning("heartbeat of job %s failed: %s", job.job_id, error)

    def _progress_publisher(self, job: StageJob) -> Callable[[float, str], None]:
        """A listener (called from the job thread) that publishes throttled progress on core NATS."""
        loop = self.loop
        subject = progress_subject(job.run_id, job.job_id)
        last = [0.0]

        def listener(fraction: float, text: str) -> None:
            now = time.monotonic()
            if now - last[0] < self.config.progress_interval_s and fraction < 1.0:
                return
            last[0] = now
            payload = json.dumps({"job_id": job.job_id, "stage": job.stage, "fraction": fraction,
                                  "message": text}).encode()
            _call_soon(loop, lambda: asyncio.ensure_future(self._publish_quietly(subject, payload)))

        return listener

    async def _publish_quietly(self, subject: str, payload: bytes) -> None:
        try:
            await self.nc.publish(subject, payload)
        except Exception:  # noqa: BLE001 - progress is best effort
            pass


async def serve(config: WorkerConfig, store=None, metrics: WorkerMetrics | None = None) -> None:
    """Run a worker until SIGTERM/SIGINT."""
    worker = Worker(config, store=store, metrics=metrics)
    loop = asyncio.get_running_loop()
    for signum in (signal.SIGTERM, signal.SIGINT):
        try:
            loop.add_signal_handler(signum, worker.stop)
        except (NotImplementedError, RuntimeError):  # not the main thread (tests)
            pass
    worker.metrics.serve(config.metrics_port, host=config.metrics_host)
    await worker.run()


def run_worker(stage: str, nats_url: str, store_url: str, metrics_port: int = 0, ack_wait_s: float = 60.0,
               max_deliver: int = 5, heartbeat_s: float = 10.0, work_root: str | Path | None = None,
               metrics_host: str = "127.0.0.1", connect_wait_s: float = 60.0, max_jobs: int = 0) -> int:
    """Entry point of ``roomflow worker``: serve one stage until SIGTERM; 0 on a clean stop."""
    if heartbeat_s >= ack_wait_s:
        raise InputError(f"--heartbeat ({heartbeat_s} s) must be shorter than --ack-wait ({ack_wait_s} s)",
                         hint="e.g. --heartbeat 10 --ack-wait 60, or JetStream redelivers running jobs")
    config = WorkerConfig(stage=stage, nats_url=nats_url, store_url=store_url, metrics_port=metrics_port,
                          ack_wait_s=ack_wait_s, max_deliver=max_deliver, heartbeat_s=heartbeat_s,
                          work_root=Path(work_root) if work_root else None, metrics_host=metrics_host,
                          connect_wait_s=connect_wait_s, max_jobs=max_jobs)
    asyncio.run(serve(config))
    log.info("worker for %r stopped", stage)
    return 0
