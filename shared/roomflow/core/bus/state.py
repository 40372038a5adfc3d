"""Orchestration state on JetStream: KV buckets with compare-and-set, the submission stream, result feed.

What a roomflow orchestrator keeps, all in NATS JetStream (nothing of its own):

- KV bucket ``roomflow_runs``: run id -> the run's state document (JSON); every change is an
  ``update(key, value, last=revision)``: a replica that read an older revision gets
  :class:`Conflict` and must re-read, so two replicas never both move a step.
- KV bucket ``roomflow_fleets``: fleet id -> the fleet's rooms and their run ids.
- Stream ``ROOMFLOW_SUBMIT`` (work queue), subject ``roomflow.submit``: run submissions; one
  durable pull consumer ``orchestrator`` shared by every replica.
- A durable pull consumer ``orchestrator`` on ``ROOMFLOW_RESULTS`` (``roomflow.results.>``):
  every StageResult reaches exactly one replica, and results published while no orchestrator
  ran wait for the next one.

The orchestrator package reads messages through ``.data`` / ``await .ack()`` / ``await .nak()``
and never imports nats itself.
"""

from __future__ import annotations

import asyncio
import logging
from dataclasses import dataclass

from roomflow.core.bus.client import connect
from roomflow.core.bus.subjects import (
    DEAD_STREAM, DUPLICATE_WINDOW_S, JOBS_STREAM, RESULTS_PREFIX, RESULTS_STREAM, job_subject,
)
from roomflow.core.contracts.job import StageJob
from roomflow.core.errors import TransientError

log = logging.getLogger("roomflow.core.bus.state")

RUNS_BUCKET = "roomflow_runs"
FLEETS_BUCKET = "roomflow_fleets"
SUBMIT_STREAM = "ROOMFLOW_SUBMIT"
SUBMIT_SUBJECT = "roomflow.submit"
ORCHESTRATOR_CONSUMER = "orchestrator"


class Conflict(TransientError):
    """The key changed since it was read (or exists already, for create): re-read and try again."""


@dataclass(frozen=True)
class Entry:
    key: str
    value: bytes
    revision: int


class StateBus:
    """One NATS connection with the orchestration buckets, streams and consumers (async API)."""

    def __init__(self, nc, js, buckets: dict) -> None:
        self.nc, self.js, self._buckets = nc, js, buckets
        self._subscriptions: dict[str, object] = {}

    @classmethod
    async def open(cls, nats_url: str, wait_s: float = 30.0, ack_wait_s: float = 10.0) -> "StateBus":
        """Connect; create (or find) the KV buckets, the submission stream and the shared consumers."""
        from nats.js.api import (
            AckPolicy, ConsumerConfig, DeliverPolicy, KeyValueConfig, RetentionPolicy, StorageType, StreamConfig,
        )
        from nats.js.errors import BucketNotFoundError, NotFoundError

        nc, js = await connect(nats_url, wait_s)
        buckets = {}
        for name in (RUNS_BUCKET, FLEETS_BUCKET):
            try:
                buckets[name] = await js.key_value(name)
            except BucketNotFoundError:
                buckets[name] = await js.create_key_value(KeyValueConfig(bucket=name, history=5,
                                                                         storage=StorageType.FILE))
        submit = StreamConfig(name=SUBMIT_STREAM, subjects=[SUBMIT_SUBJECT], retention=RetentionPolicy.WORK_QUEUE,
                              storage=StorageType.FILE, duplicate_window=DUPLICATE_WINDOW_S)
        try:
            await js.stream_info(SUBMIT_STREAM)
        except NotFoundError:
            try:
                await js.add_stream(submit)
            except Exception:  # noqa: BLE001 - created by another process meanwhile
                pass
        for stream, subject in ((SUBMIT_STREAM, SUBMIT_SUBJECT), (RESULTS_STREAM, f"{RESULTS_PREFIX}.>")):
            await js.add_consumer(stream, config=ConsumerConfig(
                name=ORCHESTRATOR_CONSUMER, durable_name=ORCHESTRATOR_CONSUMER, ack_policy=AckPolicy.EXPLICIT,
                deliver_policy=DeliverPolicy.ALL, ack_wait=ack_wait_s, filter_subject=subject,
                max_ack_pending=-1))
        return cls(nc, js, buckets)

    async def close(self) -> None:
        if not self.nc.is_closed:
            try:
                await self.nc.drain()
            except Exception:  # noqa: BLE001 - closing anyway
                await self.nc.close()

    # --- KV with compare-and-set ----------------------------------------------------------
    async def get(self, bucket: str, key: str) -> Entry | None:
        from nats.js.errors import KeyNotFoundError

        try:
            entry = await self._buckets[bucket].get(key)
        except KeyNotFoundError:
            return None
        if entry.value is None:
            return None
        return Entry(key, entry.value, entry.revision)

    async def create(self, bucket: str, key: str, value: bytes) -> int:
        """Write a new key; Conflict when it exists already."""
        from nats.js.errors import KeyWrongLastSequenceError

        try:
            return await self._buckets[bucket].create(key, value)
        except KeyWrongLastSequenceError:
            raise Conflict(f"{bucket}/{key} exists already") from None

    async def update(self, bucket: str, key: str, value: bytes, revision: int) -> int:
        """Write key only if its revision is still ``revision``; Conflict otherwise."""
        from nats.js.errors import KeyWrongLastSequenceError

        try:
            return await self._buckets[bucket].update(key, value, last=revision)
        except KeyWrongLastSequenceError:
            raise Conflict(f"{bucket}/{key} changed since revision {revision}") from None

    async def put(self, bucket: str, key: str, value: bytes) -> int:
        """Unconditional write (last writer wins): only for showing what compare-and-set prevents."""
        return await self._buckets[bucket].put(key, value)

    async def keys(self, bucket: str) -> list[str]:
        from nats.js.errors import NoKeysError

        try:
            return sorted(await self._buckets[bucket].keys())
        except NoKeysError:
            return []

    # --- jobs, submissions, results -------------------------------------------------------
    async def publish_job(self, job: StageJob) -> bool:
        """Publish a job (deduplicated by job_id); True when JetStream had it already (a duplicate)."""
        ack = await self.js.publish(job_subject(job.stage), job.model_dump_json().encode(), stream=JOBS_STREAM,
                                    headers={"Nats-Msg-Id": job.job_id})
        return bool(ack.duplicate)

    async def submit(self, payload: bytes, message_id: str) -> bool:
        """Publish a run submission; True when it was a duplicate within the window."""
        ack = await self.js.publish(SUBMIT_SUBJECT, payload, stream=SUBMIT_STREAM,
                                    headers={"Nats-Msg-Id": message_id})
        return bool(ack.duplicate)

    async def _pull(self, stream: str, batch: int, timeout_s: float) -> list:
        from nats.errors import TimeoutError as NatsTimeout

        subscription = self._subscriptions.get(stream)
        if subscription is None:
            subscription = await self.js.pull_subscribe_bind(durable=ORCHESTRATOR_CONSUMER, stream=stream)
            self._subscriptions[stream] = subscription
        try:  # one message, waiting for it: a lingering fetch of many waits for all of them until its timeout
            messages = await subscription.fetch(1, timeout=timeout_s)
        except (NatsTimeout, asyncio.TimeoutError):
            return []
        if batch > 1:
            try:  # and whatever else is there already
                messages += await subscription.fetch(batch - 1, timeout=0.005)
            except (NatsTimeout, asyncio.TimeoutError):
                pass
        return messages

    async def pull_submissions(self, batch: int = 16, timeout_s: float = 1.0) -> list:
        return await self._pull(SUBMIT_STREAM, batch, timeout_s)

    async def pull_results(self, batch: int = 64, timeout_s: float = 1.0) -> list:
        return await self._pull(RESULTS_STREAM, batch, timeout_s)

    async def queue_depths(self) -> dict[str, int]:
        """Jobs waiting or running, per stage: the work-queue stream's messages per subject."""
        info = await self.js.stream_info(JOBS_STREAM, subjects_filter=">")
        depths: dict[str, int] = {}
        for subject, count in (info.state.subjects or {}).items():
            depths[subject.rsplit(".", 1)[-1]] = int(count)
        return depths

    async def dead_letters(self, limit: int = 1000) -> list[bytes]:
        """The dead-letter stream's messages, oldest first (at most ``limit``)."""
        from nats.js.errors import NotFoundError

        info = await self.js.stream_info(DEAD_STREAM)
        letters = []
        for sequence in range(max(info.state.first_seq, info.state.last_seq - limit + 1), info.state.last_seq + 1):
            try:
                letters.append((await self.js.get_msg(DEAD_STREAM, sequence)).data or b"")
            except NotFoundError:
                continue
        return letters

    async def jobs_published(self) -> int:
        """Sequence of the last job message ever published (a counter of all job publications)."""
        return int((await self.js.stream_info(JOBS_STREAM)).state.last_seq)

    async def results_count(self, run_id: str) -> int:
        """StageResults stored for a run (one per job id: workers publish them deduplicated)."""
        from roomflow.core.bus.subjects import result_subject

        subject = result_subject(run_id)
        info = await self.js.stream_info(RESULTS_STREAM, subjects_filter=subject)
        return int((info.state.subjects or {}).get(subject, 0))

    async def publish_raw_job(self, stage: str, data: bytes, message_id: str) -> None:
        """Publish bytes as a job message (tests: a poison message no StageJob validates)."""
        await self.js.publish(job_subject(stage), data, stream=JOBS_STREAM, headers={"Nats-Msg-Id": message_id})
