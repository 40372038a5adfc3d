"""`roomflow run`: a capture -> every stage -> report.html / report.json, in one process.

Artifacts live in a folder store under ``OUT/store`` (so a re-run reuses every cached stage);
the files a person looks at are copied to ``OUT``: scene.json, evaluation.json, metrics.json,
report.html, report.json, report_files/ (pictures), manifest.json.
"""

from __future__ import annotations

import logging
import shutil
import sys
import time
from pathlib import Path

from pydantic import BaseModel, Field

from roomflow.core.contracts.artifact import ArtifactRef
from roomflow.core.errors import InputError, RoomflowError
from roomflow.core.contracts.capture import VIDEO_SUFFIXES
from roomflow.workflow.config import RunConfig
from roomflow.workflow.steps import build_pipeline
from roomflow.core.runner import LocalExecutor, RunManifest, StageFailed, Step, run_pipeline
from roomflow.core.store.base import ArtifactStore
from roomflow.core.store.folder import FolderStore

log = logging.getLogger("roomflow.workflow")


class StageSummary(BaseModel):
    step: str
    stage: str
    backend: str | None = None
    ok: bool
    cached: bool
    wall_seconds: float
    original_seconds: float | None = Field(default=None, description="cached: the seconds the stage took when it ran")
    figures: dict = Field(default_factory=dict)
    error: str | None = None


class RunSummary(BaseModel):
    capture: str
    out: str
    run_id: str
    stages: list[StageSummary]
    total_seconds: float
    failed_step: str | None = None
    error: str | None = None


def check_capture(capture: Path) -> None:
    """InputError unless ``capture`` is a folder or a video file (nothing is written)."""
    capture = Path(capture)
    if capture.is_dir() or (capture.is_file() and capture.suffix.lower() in VIDEO_SUFFIXES):
        return
    hint = "pass a 360 video, a folder of equirect frames, or a `roomflow synth` output folder"
    if not capture.exists():
        raise InputError(f"capture {capture} does not exist", hint=hint)
    raise InputError(f"capture {capture} is neither a folder nor a video ({', '.join(sorted(VIDEO_SUFFIXES))})",
                     hint=hint)


def stage_capture(capture: Path, staging: Path) -> Path:
    """A capture folder for the store: a folder as is, a single video wrapped in a folder."""
    capture = Path(capture)
    check_capture(capture)
    if capture.is_dir():
        return capture
    staging.mkdir(parents=True, exist_ok=True)
    target = staging / f"video{capture.suffix.lower()}"
    if target.exists():
        target.unlink()
    try:
        target.hardlink_to(capture)
    except OSError:
        shutil.copyfile(capture, target)
    return staging


def store_capture(capture: Path, store: ArtifactStore, staging: Path) -> dict[str, ArtifactRef]:
    """Put a capture (folder or video) into ``store``: the run's given inputs, ``capture`` and, for a
    synthetic capture, ``truth`` (its truth/scene.json)."""
    capture_ref = store.put_tree(stage_capture(capture, staging), name="capture")
    given: dict[str, ArtifactRef] = {"capture": capture_ref}
    members = store.tree_members(capture_ref)
    if "truth/scene.json" in members:
        given["truth"] = members["truth/scene.json"]
    return given


def _print_step(step: Step, result) -> None:
    status = "cached" if result.cached else (f"{result.wall_seconds:7.1f} s" if result.ok else "FAILED")
    print(f"  {step.id:<24} {status}", flush=True)


def run_capture(capture: Path, out: Path, config: RunConfig, executor=None,
                store: ArtifactStore | None = None) -> tuple[RunManifest | None, RunSummary]:
    """Run the pipeline on a capture and write the report; raises RoomflowError at the first failed stage.

    ``store`` defaults to a folder store under OUT/store; with ``roomflow run --bus --store`` it is
    the workers' shared store and ``executor`` a BusExecutor (same steps, same cache keys).
    """
    started = time.monotonic()
    out = Path(out)
    check_capture(capture)  # a bad capture path is one line, before OUT or its store is created
    out.mkdir(parents=True, exist_ok=True)
    store = store if store is not None else FolderStore(out / "store")
    given = store_capture(capture, store, out / ".capture-staging")
    spec = build_pipeline(config, has_truth="truth" in given)
    print(f"roomflow run: {len(spec.steps)} stages on {capture} -> {out}", flush=True)
    executor = executor or LocalExecutor(store, work_root=out / ".work", show_bar=sys.stderr.isatty())
    manifest: RunManifest | None = None
    failure: StageFailed | None = None
    try:
        manifest = run_pipeline(spec, store, given=given, executor=executor, on_step=_print_step,
                                manifest_path=out / "manifest.json")
    except StageFailed as error:
        failure, manifest = error, error.manifest
    summary = summarise(manifest, spec, config, capture, out, time.monotonic() - started, failure)
    from roomflow.workflow.html import write_report

    write_report(store, manifest, summary, config, out)
    if failure is not None:
        raise RoomflowError(failure.message, hint=failure.hint or "see the stage's message above; "
                            "`--backend STAGE=NAME` picks another backend, `--until STAGE` stops earlier")
    return manifest, summary


def summarise(manifest: RunManifest | None, spec, config: RunConfig, capture: Path, out: Path,
              total: float, failure: StageFailed | None) -> RunSummary:
    stages = []
    for record in (manifest.steps if manifest else []):
        result = record.result
        stages.append(StageSummary(step=record.step, stage=record.stage, backend=record.job.params.get("backend"),
                                   ok=result.ok, cached=result.cached, wall_seconds=result.wall_seconds,
                                   original_seconds=result.original_wall_seconds,
                                   figures=result.figures, error=result.error))
    failed = next((s.step for s in stages if not s.ok), None)
    return RunSummary(capture=str(capture), out=str(out), run_id=manifest.run_id if manifest else "",
                      stages=stages, total_seconds=total, failed_step=failed,
                      error=failure.message if failure else None)


def print_summary(summary: RunSummary) -> None:
    print("\nstage                     backend      seconds  cached")
    for stage in summary.stages:
        seconds = stage.original_seconds if stage.cached and stage.original_seconds is not None else stage.wall_seconds
        print(f"  {stage.step:<24}{(stage.backend or '-'):<12}{seconds:8.1f}  {'yes' if stage.cached else ''}")
    print(f"total {summary.total_seconds:.1f} s; report: {Path(summary.out) / 'report.html'}")
