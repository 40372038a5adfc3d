"""The orchestrator's clients: build a submission, submit it, read a run's state, fetch its result.

A capture (360 video, frames folder or synth capture) is uploaded to the store as a tree and
runs every step of ``roomflow run``; a scene.json runs only mesh -> solve -> metrics per
configuration. Run ids hash the steps and the given artifacts, so submitting the same work
again is recognised before anything is published.
"""

from __future__ import annotations

import asyncio
import json
import time
from pathlib import Path

from roomflow.core.bus.state import RUNS_BUCKET, StateBus
from roomflow.core.contracts.artifact import MediaType
from roomflow.core.errors import InputError, NotFoundError
from roomflow.core.store.base import ArtifactStore
from roomflow.core.runs.capture import store_capture
from roomflow.core.runs.report import write_report
from roomflow.core.runs.state import RunState, Submission, manifest_of
from roomflow.core.runs.summary import summarise
from roomflow.core.runs.config import RunConfig
from roomflow.core.runs.plan import build_pipeline, config_cfd_steps


def is_scene_file(path: Path) -> bool:
    """True for a scene document (a .json file that is not a capture folder)."""
    return path.is_file() and path.suffix.lower() == ".json"


def capture_submission(capture: Path, store: ArtifactStore, config: RunConfig, labels: dict[str, str] | None = None,
                       staging: Path | None = None) -> Submission:
    """Upload a capture (tree) and describe the whole pipeline on it."""
    given = store_capture(Path(capture), store, staging or Path(capture).parent / ".capture-staging")
    spec = build_pipeline(config, has_truth="truth" in given)
    return Submission(spec=spec, given=given, labels={"capture": str(capture), **(labels or {})},
                      report_config=config.model_dump(mode="json"))


def scene_submission(scene: Path, store: ArtifactStore, config: RunConfig,
                     labels: dict[str, str] | None = None) -> Submission:
    """Upload an (edited) scene.json and describe mesh -> solve -> metrics for its configurations."""
    from roomflow.core.contracts.loading import load_model
    from roomflow.core.contracts.scene import Scene

    load_model(Scene, scene)  # one clear line for a scene that is not valid, before anything is stored
    ref = store.put_file(scene, media_type=MediaType.JSON, name="scene.json")
    spec_steps = config_cfd_steps(config, "@scene")
    from roomflow.core.runner import PipelineSpec

    return Submission(spec=PipelineSpec(steps=spec_steps), given={"scene": ref},
                      labels={"scene": str(scene), **(labels or {})}, report_config=config.model_dump(mode="json"))


def build_submission(source: Path, store: ArtifactStore, config: RunConfig,
                     labels: dict[str, str] | None = None) -> Submission:
    source = Path(source)
    if not source.exists():
        raise InputError(f"{source} does not exist", hint="pass a capture (video, frames folder) or a scene.json")
    if is_scene_file(source):
        return scene_submission(source, store, config, labels)
    return capture_submission(source, store, config, labels)


async def submit_async(bus: StateBus, submission: Submission) -> tuple[str, bool]:
    """Publish a submission unless its run exists and has not failed; (run id, True when queued)."""
    run_id = submission.run_id
    existing = await bus.get(RUNS_BUCKET, run_id)
    if existing is not None and RunState.model_validate_json(existing.value).status != "failed":
        return run_id, False
    await bus.submit(submission.model_dump_json().encode(), f"submit-{run_id}-{time.time_ns()}")
    return run_id, True


async def read_run(bus: StateBus, run_id: str) -> RunState:
    entry = await bus.get(RUNS_BUCKET, run_id)
    if entry is None:
        raise NotFoundError(f"no run {run_id} in the orchestrator's state ({RUNS_BUCKET})",
                            hint="check the id `roomflow submit` printed, and --nats")
    return RunState.model_validate_json(entry.value)


def with_bus(nats_url: str, work):
    """Run ``work(bus)`` (a coroutine function) on a fresh connection, from synchronous code."""

    async def main():
        bus = await StateBus.open(nats_url, wait_s=15)
        try:
            return await work(bus)
        finally:
            await bus.close()

    return asyncio.run(main())


def wait_done(nats_url: str, run_ids: list[str], timeout_s: float = 600.0, poll_s: float = 0.5) -> dict[str, RunState]:
    """Poll until every run is done or failed; TimeoutError naming the unfinished ones."""

    async def work(bus: StateBus):
        deadline = time.monotonic() + timeout_s
        while True:
            runs = {run_id: await read_run(bus, run_id) for run_id in run_ids}
            if all(run.status != "running" for run in runs.values()):
                return runs
            if time.monotonic() > deadline:
                unfinished = [r for r, run in runs.items() if run.status == "running"]
                raise TimeoutError(f"runs not finished within {timeout_s:.0f} s: {unfinished}")
            await asyncio.sleep(poll_s)

    return with_bus(nats_url, work)


def status_lines(run: RunState) -> list[str]:
    """Per step: state, attempt, worker, seconds, progress (for ``roomflow status``)."""
    now = time.time()
    lines = [f"run {run.run_id}: {run.status}  {100 * run.progress():.0f}% of {len(run.steps)} steps"
             + (f"  {run.labels}" if run.labels else ""), f"  {'step':<24} {'state':<8} {'try':>3}  {'worker':<28} seconds"]
    for step in run.spec.ordered():
        state = run.steps[step.id]
        result = state.result
        seconds = (f"{result.wall_seconds:7.1f}" + (" cached" if result.cached else "")) if result else (
            f"{now - state.queued_at:7.1f} waiting" if state.queued_at and state.status == "queued" else "")
        worker = (result.worker if result else "") or ""
        lines.append(f"  {step.id:<24} {state.status:<8} {state.attempt:>3}  {worker:<28} {seconds}")
    if run.error:
        lines.append(f"  error: {run.error}")
    return lines


def write_result(run: RunState, store: ArtifactStore, out: Path) -> list[Path]:
    """report.html, report.json, scene.json and metrics.json of a finished run in ``out``."""
    if run.status == "running":
        raise InputError(f"run {run.run_id} is still running ({100 * run.progress():.0f}% done)",
                         hint="`roomflow status RUN` shows where it is; fetch the result when it is done")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    manifest = manifest_of(run, store.url)
    config = RunConfig.model_validate(run.report_config) if run.report_config else RunConfig()
    total = (run.finished_at or time.time()) - run.submitted_at
    summary = summarise(manifest, run.spec, config, Path(run.labels.get("capture", run.labels.get("scene", ""))),
                        out, total, None)
    if run.error:
        summary = summary.model_copy(update={"error": run.error})
    if "scene" in run.given:  # a scene submission: its scene is the given one
        store.materialize(run.given["scene"], out / "scene.json")
    write_report(store, manifest, summary, config, out)
    (out / "manifest.json").write_text(manifest.model_dump_json(indent=1))
    return [out / name for name in ("report.html", "scene.json", "metrics.json") if (out / name).exists()]


def metrics_of(run: RunState, store: ArtifactStore) -> dict | None:
    """The run's metrics.json as a dict (None when it has no finished metrics step)."""
    state = run.steps.get("metrics")
    if state is None or state.result is None or "metrics" not in state.result.outputs:
        return None
    return json.loads(store.get_bytes(state.result.outputs["metrics"]))
