"""In-process pipeline runner: a DAG of stage steps with content-addressed caching.

A :class:`PipelineSpec` lists steps; a step's input is either ``"<step id>.<output>"`` (an
output of an earlier step) or ``"@<name>"`` (an artifact given to the run). Steps run in
dependency order through an executor: :class:`LocalExecutor` here (embedded shape), or the bus
executor in :mod:`roomflow.core.bus.client` (distributed shape) with the same specs and results.
A repeated run hits the cache for every step; a changed parameter re-runs only that step and
what depends on it. Every run writes a manifest of all artifacts and their producers.
"""

from __future__ import annotations

import logging
import time
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

from pydantic import BaseModel, ConfigDict, Field

from roomflow.core.contracts.artifact import ArtifactRef
from roomflow.core.contracts.job import StageJob, StageResult, utc_now
from roomflow.core.errors import InputError, RoomflowError
from roomflow.core.execute import execute_job
from roomflow.core.store.base import ArtifactStore

log = logging.getLogger("roomflow.core.runner")


class Step(BaseModel):
    """One stage invocation in a pipeline."""

    model_config = ConfigDict(extra="forbid")

    id: str = Field(min_length=1, description="unique within the pipeline (defaults to the stage name)")
    stage: str
    inputs: dict[str, str] = Field(default_factory=dict, description="input -> '<step>.<output>' or '@<given>'")
    params: dict[str, Any] = Field(default_factory=dict)


class PipelineSpec(BaseModel):
    model_config = ConfigDict(extra="forbid")

    steps: list[Step]

    def ordered(self) -> list[Step]:
        """Steps in dependency order; InputError on an unknown reference or a cycle."""
        by_id = {step.id: step for step in self.steps}
        if len(by_id) != len(self.steps):
            raise InputError("pipeline has duplicate step ids")
        order: list[Step] = []
        state: dict[str, int] = {}

        def visit(step: Step, chain: tuple[str, ...]) -> None:
            if state.get(step.id) == 2:
                return
            if state.get(step.id) == 1:
                raise InputError(f"pipeline has a cycle: {' -> '.join(chain + (step.id,))}")
            state[step.id] = 1
            for source in step.inputs.values():
                if source.startswith("@"):
                    continue
                producer = source.split(".", 1)[0]
                if producer not in by_id:
                    raise InputError(f"step {step.id!r} reads {source!r} but no step is called {producer!r}")
                visit(by_id[producer], chain + (step.id,))
            state[step.id] = 2
            order.append(step)

        for step in self.steps:
            visit(step, ())
        return order


class StepRecord(BaseModel):
    step: str
    stage: str
    job: StageJob
    result: StageResult


class RunManifest(BaseModel):
    """Everything a run produced: per step its job and result; every artifact with its producer."""

    run_id: str
    store: str
    started_at: Any = Field(default_factory=utc_now)
    finished_at: Any = None
    given: dict[str, ArtifactRef] = Field(default_factory=dict)
    steps: list[StepRecord] = Field(default_factory=list)
    artifacts: list[dict[str, Any]] = Field(default_factory=list, description="{name, producer, ref}")

    def output(self, step_id: str, name: str) -> ArtifactRef:
        for record in self.steps:
            if record.step == step_id:
                return record.result.outputs[name]
        raise KeyError(f"{step_id}.{name}")

    def result(self, step_id: str) -> StageResult:
        for record in self.steps:
            if record.step == step_id:
                return record.result
        raise KeyError(step_id)


class Executor(Protocol):
    def __call__(self, job: StageJob) -> StageResult: ...


class LocalExecutor:
    """Run jobs in this process (the embedded shape)."""

    def __init__(self, store: ArtifactStore, work_root: Path | None = None, show_bar: bool | None = None,
                 use_cache: bool = True) -> None:
        self.store, self.work_root, self.show_bar, self.use_cache = store, work_root, show_bar, use_cache

    def __call__(self, job: StageJob) -> StageResult:
        return execute_job(job, self.store, work_root=self.work_root, show_bar=self.show_bar,
                           use_cache=self.use_cache)


class StageFailed(RoomflowError):
    """A pipeline step failed; carries the manifest so far."""

    def __init__(self, message: str, manifest: RunManifest, hint: str | None = None) -> None:
        super().__init__(message, hint)
        self.manifest = manifest


def run_pipeline(spec: PipelineSpec, store: ArtifactStore, given: dict[str, ArtifactRef] | None = None,
                 executor: Executor | None = None, run_id: str | None = None,
                 on_step: Callable[[Step, StageResult], None] | None = None,
                 manifest_path: Path | None = None) -> RunManifest:
    """Run every step in dependency order. Raises StageFailed at the first failing step."""
    given = dict(given or {})
    executor = executor or LocalExecutor(store)
    manifest = RunManifest(run_id=run_id or uuid.uuid4().hex[:12], store=store.url, given=given)
    for name, ref in given.items():
        manifest.artifacts.append({"name": f"@{name}", "producer": "given", "ref": ref.model_dump(mode="json")})
    produced: dict[str, ArtifactRef] = {f"@{name}": ref for name, ref in given.items()}
    for step in spec.ordered():
        inputs: dict[str, ArtifactRef] = {}
        for input_name, source in step.inputs.items():
            if source not in produced:
                raise InputError(f"step {step.id!r} needs {source!r}, which nothing produced",
                                 hint="give it to the run or check the producing step's output names")
            inputs[input_name] = produced[source]
        job = StageJob(job_id=f"{manifest.run_id}-{step.id}", run_id=manifest.run_id, stage=step.stage,
                       inputs=inputs, params=step.params)
        started = time.monotonic()
        result = executor(job)
        log.info("%s %s in %.1f s%s", step.id, "ok" if result.ok else "FAILED", time.monotonic() - started,
                 " (cached)" if result.cached else "")
        manifest.steps.append(StepRecord(step=step.id, stage=step.stage, job=job, result=result))
        if on_step is not None:
            on_step(step, result)
        if not result.ok:
            manifest.finished_at = utc_now()
            _write_manifest(store, manifest, manifest_path)
            raise StageFailed(f"stage {step.id!r} failed: {result.error}", manifest)
        for name, ref in result.outputs.items():
            produced[f"{step.id}.{name}"] = ref
            manifest.artifacts.append({"name": f"{step.id}.{name}", "producer": step.id,
                                       "ref": ref.model_dump(mode="json")})
    manifest.finished_at = utc_now()
    _write_manifest(store, manifest, manifest_path)
    return manifest


def _write_manifest(store: ArtifactStore, manifest: RunManifest, path: Path | None) -> None:
    data = manifest.model_dump_json(indent=1).encode()
    store.put_record(f"runs/{manifest.run_id}.json", data)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
