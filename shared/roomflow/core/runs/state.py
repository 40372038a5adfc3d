"""The documents the orchestrator keeps in JetStream KV, and the pure state transitions on them.

A :class:`RunState` is one pipeline run: its steps (a PipelineSpec), the artifacts given to it
and, per step, where it stands (waiting -> queued -> done | failed). The functions here only
compute the next document; :mod:`roomflow.orchestrator.engine` writes it with compare-and-set.
Times are seconds since the epoch (UTC).
"""

from __future__ import annotations

import time
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from roomflow.core.contracts.artifact import ArtifactRef
from roomflow.core.contracts.job import StageJob, StageResult
from roomflow.core.hashing import canonical_json, sha256_bytes
from roomflow.core.runner import PipelineSpec, RunManifest, StepRecord

StepStatus = Literal["waiting", "queued", "done", "failed"]
RunStatus = Literal["running", "done", "failed"]


class Submission(BaseModel):
    """What ``roomflow submit`` publishes on ``roomflow.submit``."""

    model_config = ConfigDict(extra="forbid")

    spec: PipelineSpec
    given: dict[str, ArtifactRef] = Field(default_factory=dict)
    labels: dict[str, str] = Field(default_factory=dict, description="e.g. room, building, fleet")
    report_config: dict[str, Any] = Field(default_factory=dict, description="RunConfig of the report (JSON)")

    @property
    def run_id(self) -> str:
        return run_key(self.spec, self.given)


class StepState(BaseModel):
    status: StepStatus = "waiting"
    attempt: int = Field(default=0, description="publications of this step (1 + retries)")
    job_id: str | None = None
    published: bool = Field(default=False, description="JetStream acknowledged the job message")
    queued_at: float | None = None
    finished_at: float | None = None
    result: StageResult | None = None


class RunState(BaseModel):
    """roomflow_runs/<run_id>."""

    run_id: str
    spec: PipelineSpec
    given: dict[str, ArtifactRef] = Field(default_factory=dict)
    labels: dict[str, str] = Field(default_factory=dict)
    report_config: dict[str, Any] = Field(default_factory=dict)
    status: RunStatus = "running"
    error: str | None = None
    submitted_at: float = Field(default_factory=time.time)
    finished_at: float | None = None
    recorded: bool = Field(default=False, description="the run manifest is in the store (runs/<run_id>.json)")
    steps: dict[str, StepState] = Field(default_factory=dict)

    def outputs(self) -> dict[str, ArtifactRef]:
        """Everything available to later steps: '@given' and '<step>.<output>' of finished steps."""
        available = {f"@{name}": ref for name, ref in self.given.items()}
        for step_id, step in self.steps.items():
            if step.status == "done" and step.result is not None:
                available.update({f"{step_id}.{name}": ref for name, ref in step.result.outputs.items()})
        return available

    def progress(self) -> float:
        return sum(step.status == "done" for step in self.steps.values()) / max(1, len(self.steps))


def run_key(spec: PipelineSpec, given: dict[str, ArtifactRef]) -> str:
    """Run id: sha256 of the steps and the given artifacts' hashes (16 hex): the same work, the same id."""
    material = {"steps": spec.model_dump(mode="json")["steps"],
                "given": {name: ref.sha256 for name, ref in sorted(given.items())}}
    return sha256_bytes(canonical_json(material))[:16]


def new_run(submission: Submission) -> RunState:
    submission.spec.ordered()  # InputError on unknown references or cycles, before anything is stored
    return RunState(run_id=submission.run_id, spec=submission.spec, given=submission.given,
                    labels=submission.labels, report_config=submission.report_config,
                    steps={step.id: StepState() for step in submission.spec.steps})


def job_id_of(run_id: str, step_id: str, attempt: int) -> str:
    return f"{run_id}-{step_id}" + (f"-r{attempt - 1}" if attempt > 1 else "")


def mark_ready(run: RunState, now: float) -> list[StageJob]:
    """Queue every waiting step whose inputs all exist (in place); the jobs to publish."""
    if run.status != "running":
        return []
    available = run.outputs()
    jobs = []
    for step in run.spec.ordered():
        state = run.steps[step.id]
        if state.status != "waiting" or any(source not in available for source in step.inputs.values()):
            continue
        state.attempt += 1
        state.status, state.queued_at, state.published = "queued", now, False
        state.job_id = job_id_of(run.run_id, step.id, state.attempt)
        jobs.append(job_of(run, step.id))
    return jobs


def job_of(run: RunState, step_id: str) -> StageJob:
    """The job of a queued step (the same bytes every time it is built: deterministic created_at)."""
    step = next(s for s in run.spec.steps if s.id == step_id)
    state = run.steps[step_id]
    available = run.outputs()
    return StageJob(job_id=state.job_id or job_id_of(run.run_id, step_id, 1), run_id=run.run_id,
                    stage=step.stage, inputs={name: available[source] for name, source in step.inputs.items()},
                    params=step.params, created_at=state.queued_at or run.submitted_at)


def apply_result(run: RunState, result: StageResult, now: float, max_attempts: int) -> str | None:
    """Record a result on its step (in place); returns the step id, or None for a stale/unknown result.

    A failure that is not the input's fault (worker died every delivery, internal error) is
    queued again up to ``max_attempts`` publications; any other failure fails the run.
    """
    for step_id, state in run.steps.items():
        if state.job_id == result.job_id and state.status == "queued":
            break
    else:
        return None
    state.result, state.finished_at = result, now
    if result.ok:
        state.status = "done"
    elif result.error_kind != "input" and state.attempt < max_attempts:
        state.status, state.published = "waiting", False  # mark_ready publishes attempt + 1
    else:
        state.status = "failed"
        run.status, run.error, run.finished_at = "failed", f"step {step_id!r} failed: {result.error}", now
    if run.status == "running" and all(s.status == "done" for s in run.steps.values()):
        run.status, run.finished_at = "done", now
    return step_id


def manifest_of(run: RunState, store_url: str) -> RunManifest:
    """The run as a RunManifest (what `roomflow run` writes), for reports and for the store."""
    manifest = RunManifest(run_id=run.run_id, store=store_url, given=run.given)
    for name, ref in run.given.items():
        manifest.artifacts.append({"name": f"@{name}", "producer": "given", "ref": ref.model_dump(mode="json")})
    for step in run.spec.ordered():
        state = run.steps[step.id]
        if state.result is None or state.status not in {"done", "failed"}:
            continue
        manifest.steps.append(StepRecord(step=step.id, stage=step.stage, job=job_of(run, step.id),
                                         result=state.result))
        for name, ref in state.result.outputs.items():
            manifest.artifacts.append({"name": f"{step.id}.{name}", "producer": step.id,
                                       "ref": ref.model_dump(mode="json")})
    return manifest
