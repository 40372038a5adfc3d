"""The orchestrator's loops: accept submissions, publish ready steps, apply results, reconcile.

Every change to a run is read-modify-write on roomflow_runs/<run_id> with compare-and-set
(:meth:`Orchestrator.mutate`): the replica whose write lands moves the step and publishes its
job; a replica that read an older revision re-reads and finds nothing left to do. A job is
published only after the write that queued it landed, and its message id is the job id, so a
republish after a crash (queued but ``published`` false) is a JetStream duplicate, not new work.
Finished steps are never published again: a restarted or second replica resumes from the KV.
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Callable
from typing import Any

from pydantic import BaseModel, Field, ValidationError

from roomflow.core.bus.state import RUNS_BUCKET, Conflict, StateBus
from roomflow.core.contracts.job import StageResult
from roomflow.core.contracts.loading import describe_validation_error
from roomflow.core.errors import RoomflowError
from roomflow.orchestrator.metrics import OrchestratorMetrics
from roomflow.core.runs.state import (
    RunState, Submission, apply_result, job_of, manifest_of, mark_ready, new_run,
)

log = logging.getLogger("roomflow.orchestrator")


class OrchestratorConfig(BaseModel):
    nats_url: str = "nats://127.0.0.1:4222"
    store_url: str = ""
    metrics_port: int = Field(default=0, ge=0, le=65535)
    metrics_host: str = "127.0.0.1"
    reconcile_s: float = Field(default=2.0, gt=0, description="seconds between reconcile passes")
    republish_after_s: float = Field(default=3.0, gt=0, description="queued but unconfirmed this long: publish again")
    max_attempts: int = Field(default=3, ge=1, description="publications of a step before its failure fails the run")
    compare_and_set: bool = Field(default=True, description="False only to show what CAS prevents (tests)")
    replica: str = "orchestrator"


class Orchestrator:
    def __init__(self, bus: StateBus, config: OrchestratorConfig, metrics: OrchestratorMetrics | None = None,
                 store=None) -> None:
        self.bus, self.config = bus, config
        self.metrics = metrics or OrchestratorMetrics()
        self.store = store
        self.stopping = asyncio.Event()

    # --- compare-and-set ------------------------------------------------------------------
    async def read(self, run_id: str) -> tuple[RunState, int] | None:
        entry = await self.bus.get(RUNS_BUCKET, run_id)
        if entry is None:
            return None
        return RunState.model_validate_json(entry.value), entry.revision

    async def write(self, run: RunState, revision: int) -> int:
        data = run.model_dump_json().encode()
        if self.config.compare_and_set:
            return await self.bus.update(RUNS_BUCKET, run.run_id, data, revision)
        return await self.bus.put(RUNS_BUCKET, run.run_id, data)

    async def mutate(self, run_id: str, change: Callable[[RunState], Any]) -> tuple[RunState, Any] | None:
        """Apply ``change`` (in place; returns a value, or False for 'nothing to write') with CAS retries."""
        for _ in range(50):
            found = await self.read(run_id)
            if found is None:
                return None
            run, revision = found
            outcome = change(run)
            if outcome is False or outcome is None or outcome == []:
                return run, outcome
            try:
                await self.write(run, revision)
                return run, outcome
            except Conflict:
                self.metrics.conflicts.inc()
                await asyncio.sleep(0.005)
        raise RoomflowError(f"run {run_id}: 50 compare-and-set conflicts in a row",
                            hint="too many replicas writing one run; check the orchestrator replicas")

    # --- one step of work -------------------------------------------------------------------
    async def accept(self, submission: Submission) -> tuple[str, bool]:
        """Create the run's KV entry (once); (run id, True when it is new)."""
        run = new_run(submission)
        try:
            await self.bus.create(RUNS_BUCKET, run.run_id, run.model_dump_json().encode())
        except Conflict:
            existing = await self.read(run.run_id)
            if existing is not None and existing[0].status == "failed":  # a re-submission retries a failed run
                await self.mutate(run.run_id, _reset_failed)
                await self.schedule(run.run_id)
                return run.run_id, True
            return run.run_id, False
        self.metrics.submitted.inc()
        log.info("run %s accepted (%d steps, %s)", run.run_id, len(run.steps), run.labels or "no labels")
        await self.schedule(run.run_id)
        return run.run_id, True

    async def schedule(self, run_id: str) -> int:
        """Queue and publish every ready step of a run; the number of jobs this replica published."""
        now = time.time()
        outcome = await self.mutate(run_id, lambda run: mark_ready(run, now))
        if outcome is None or not outcome[1]:
            return 0
        run, jobs = outcome
        for job in jobs:
            self.metrics.scheduled.labels(job.stage).inc()
        await self.publish(run.run_id, [job.job_id for job in jobs], run)
        return len(jobs)

    async def publish(self, run_id: str, job_ids: list[str], run: RunState | None = None) -> None:
        """Publish queued jobs, then record that JetStream has them (a failure leaves them for reconcile)."""
        if run is None:
            found = await self.read(run_id)
            if found is None:
                return
            run, _ = found
        confirmed = []
        for step_id, state in run.steps.items():
            if state.job_id in job_ids and state.status == "queued":
                try:
                    if await self.bus.publish_job(job_of(run, step_id)):
                        self.metrics.duplicates.inc()
                    confirmed.append(state.job_id)
                except Exception as error:  # noqa: BLE001 - NATS away: reconcile publishes it again
                    log.warning("publishing %s failed: %s", state.job_id, error)

        def mark(run: RunState) -> bool:
            changed = False
            for state in run.steps.values():
                if state.job_id in confirmed and state.status == "queued" and not state.published:
                    state.published, changed = True, True
            return changed

        if confirmed:
            await self.mutate(run_id, mark)

    async def on_result(self, result: StageResult) -> None:
        now = time.time()
        outcome = await self.mutate(result.run_id, lambda run: apply_result(run, result, now,
                                                                            self.config.max_attempts))
        if outcome is None or not outcome[1]:
            return  # another run's client (roomflow run --bus), or a stale duplicate
        run, step_id = outcome
        state = run.steps[step_id]
        if state.queued_at is not None:
            self.metrics.latency.labels(result.stage).observe(max(0.0, now - state.queued_at))
        log.info("run %s: %s %s%s", run.run_id, step_id, "ok" if result.ok else f"FAILED ({result.error_kind})",
                 " (cached)" if result.cached else "")
        if run.status == "running":
            await self.schedule(run.run_id)
        else:
            await self.finish(run)

    async def finish(self, run: RunState) -> None:
        """Write the run manifest to the store once (``recorded``; reconcile retries a failed write)."""
        if self.store is None or run.recorded:
            return
        try:
            manifest = manifest_of(run, self.store.url)
            await asyncio.to_thread(self.store.put_record, f"runs/{run.run_id}.json",
                                    manifest.model_dump_json(indent=1).encode())
        except Exception as error:  # noqa: BLE001 - the next reconcile pass writes it
            log.warning("writing the manifest of run %s failed (retried): %s", run.run_id, error)
            return

        def mark(state: RunState) -> bool:
            if state.recorded:
                return False
            state.recorded = True
            return True

        outcome = await self.mutate(run.run_id, mark)
        if outcome is not None and outcome[1]:
            self.metrics.finished.labels(run.status).inc()
            log.info("run %s %s", run.run_id, run.status if not run.error else f"{run.status}: {run.error}")

    async def reconcile(self) -> None:
        """Publish what is ready or unconfirmed in every running run; refresh the gauges."""
        in_flight = 0
        now = time.time()
        for run_id in await self.bus.keys(RUNS_BUCKET):
            found = await self.read(run_id)
            if found is None:
                continue
            run, _ = found
            if run.status != "running":
                if not run.recorded and self.store is not None:
                    await self.finish(run)
                continue
            in_flight += 1
            await self.schedule(run_id)
            stale = [s.job_id for s in run.steps.values() if s.status == "queued" and not s.published
                     and s.queued_at is not None and now - s.queued_at > self.config.republish_after_s]
            if stale:
                self.metrics.republished.inc(len(stale))
                await self.publish(run_id, stale)
        self.metrics.in_flight.set(in_flight)
        try:
            for stage, depth in (await self.bus.queue_depths()).items():
                self.metrics.queue_depth.labels(stage).set(depth)
        except Exception as error:  # noqa: BLE001 - a gauge must not stop the loop
            log.debug("queue depths: %s", error)

    # --- loops ------------------------------------------------------------------------------
    async def submissions_loop(self) -> None:
        while not self.stopping.is_set():
            for message in await _quietly(self.bus.pull_submissions(), []):
                try:
                    submission = Submission.model_validate_json(message.data)
                except ValidationError as error:
                    log.error("%s", describe_validation_error(error, "run submission"))
                    await message.term()
                    continue
                try:
                    await self.accept(submission)
                except RoomflowError as error:
                    log.error("submission refused: %s", error)
                    await message.term()
                    continue
                except Exception as error:  # noqa: BLE001 - NATS or KV away: redelivered after ack_wait
                    log.warning("submission not accepted yet: %s", error)
                    await _quietly(message.nak(delay=1.0), None)
                    continue
                await _quietly(message.ack(), None)

    async def results_loop(self) -> None:
        """Apply results as they come; a batch is applied concurrently (one run's results meet in CAS)."""
        while not self.stopping.is_set():
            messages = await _quietly(self.bus.pull_results(), [])
            await asyncio.gather(*(self._result_message(message) for message in messages))

    async def _result_message(self, message) -> None:
        try:
            result = StageResult.model_validate_json(message.data)
        except ValidationError:
            await _quietly(message.ack(), None)
            return
        try:
            await self.on_result(result)
        except Exception as error:  # noqa: BLE001 - NATS or KV away: redelivered after ack_wait
            log.warning("result %s not applied yet: %s", result.job_id, error)
            await _quietly(message.nak(delay=1.0), None)
            return
        await _quietly(message.ack(), None)

    async def reconcile_loop(self) -> None:
        while not self.stopping.is_set():
            await _quietly(self.reconcile(), None)
            try:
                await asyncio.wait_for(self.stopping.wait(), timeout=self.config.reconcile_s)
            except asyncio.TimeoutError:
                pass

    async def run(self) -> None:
        await asyncio.gather(self.submissions_loop(), self.results_loop(), self.reconcile_loop())


def _reset_failed(run: RunState) -> bool:
    for state in run.steps.values():
        if state.status == "failed":
            state.status, state.result, state.published = "waiting", None, False  # attempt goes on: new job ids
    run.status, run.error, run.finished_at = "running", None, None
    return True


async def _quietly(coroutine, default):
    """Await; log and return default on a connection problem (nats-py reconnects meanwhile)."""
    try:
        return await coroutine
    except asyncio.CancelledError:
        raise
    except Exception as error:  # noqa: BLE001 - the loops outlive a NATS restart
        log.warning("%s: %s", type(error).__name__, error)
        await asyncio.sleep(0.5)
        return default
