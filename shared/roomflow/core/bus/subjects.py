"""The bus layout: subjects, streams and consumers on NATS JetStream (one place, used by all).

- ``ROOMFLOW_JOBS`` (work-queue retention): subjects ``roomflow.jobs.<stage>``; one durable
  pull consumer per stage, ``stage-<stage>``, explicit ack. A job is removed once acked or termed.
- ``ROOMFLOW_RESULTS`` (limits retention, kept 7 days): ``roomflow.results.<run_id>``; a client
  that subscribes after a worker published still gets the result (it replays the subject).
- ``ROOMFLOW_DEAD`` (limits retention, kept 30 days): ``roomflow.dead.<stage>``: jobs that can
  never succeed (invalid message, input error, internal error, retries exhausted).
- ``roomflow.core.progress.<run_id>.<job_id>`` (core NATS, not stored): progress of a running job.
- A job never acked in ``max_deliver`` deliveries (its workers died) is announced by JetStream on
  ``$JS.EVENT.ADVISORY.CONSUMER.MAX_DELIVERIES.ROOMFLOW_JOBS.stage-<stage>``; one worker of the
  stage (queue group) dead-letters it, publishes a failed result and deletes it from the queue.
"""

from __future__ import annotations

import re

JOBS_STREAM = "ROOMFLOW_JOBS"
RESULTS_STREAM = "ROOMFLOW_RESULTS"
DEAD_STREAM = "ROOMFLOW_DEAD"

JOBS_PREFIX = "roomflow.jobs"
RESULTS_PREFIX = "roomflow.results"
DEAD_PREFIX = "roomflow.dead"
PROGRESS_PREFIX = "roomflow.core.progress"

RESULTS_MAX_AGE_S = 7 * 24 * 3600.0
DEAD_MAX_AGE_S = 30 * 24 * 3600.0
DUPLICATE_WINDOW_S = 300.0

_TOKEN = re.compile(r"[^A-Za-z0-9_-]")


def token(text: str) -> str:
    """A string made safe as one subject token (no '.', '*', '>' or whitespace)."""
    return _TOKEN.sub("_", text) or "_"


def job_subject(stage: str) -> str:
    return f"{JOBS_PREFIX}.{token(stage)}"


def result_subject(run_id: str) -> str:
    return f"{RESULTS_PREFIX}.{token(run_id)}"


def dead_subject(stage: str) -> str:
    return f"{DEAD_PREFIX}.{token(stage)}"


def progress_subject(run_id: str, job_id: str) -> str:
    return f"{PROGRESS_PREFIX}.{token(run_id)}.{token(job_id)}"


def max_deliveries_advisory(stream: str, consumer: str) -> str:
    """Subject on which JetStream announces a message that reached the consumer's max_deliver."""
    return f"$JS.EVENT.ADVISORY.CONSUMER.MAX_DELIVERIES.{stream}.{consumer}"


def consumer_name(stage: str) -> str:
    """Durable pull consumer that all workers of one stage share."""
    return f"stage-{token(stage)}"


async def ensure_streams(js) -> None:
    """Create the three streams, or update them to this layout (idempotent; any process may call it)."""
    from nats.js.api import RetentionPolicy, StorageType, StreamConfig
    from nats.js.errors import NotFoundError

    configs = [
        StreamConfig(name=JOBS_STREAM, subjects=[f"{JOBS_PREFIX}.>"], retention=RetentionPolicy.WORK_QUEUE,
                     storage=StorageType.FILE, duplicate_window=DUPLICATE_WINDOW_S),
        StreamConfig(name=RESULTS_STREAM, subjects=[f"{RESULTS_PREFIX}.>"], retention=RetentionPolicy.LIMITS,
                     storage=StorageType.FILE, max_age=RESULTS_MAX_AGE_S, duplicate_window=DUPLICATE_WINDOW_S),
        StreamConfig(name=DEAD_STREAM, subjects=[f"{DEAD_PREFIX}.>"], retention=RetentionPolicy.LIMITS,
                     storage=StorageType.FILE, max_age=DEAD_MAX_AGE_S),
    ]
    for config in configs:
        try:
            await js.stream_info(config.name)
        except NotFoundError:
            try:
                await js.add_stream(config)
                continue
            except Exception:  # noqa: BLE001 - another process created it first: fall through to update
                pass
        await js.update_stream(config)
