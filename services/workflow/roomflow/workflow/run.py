"""`roomflow run`: a capture -> every stage -> report.html / report.json, in one process.

Artifacts live in a folder store under ``OUT/store`` (so a re-run reuses every cached stage);
the files a person looks at are copied to ``OUT``: scene.json, evaluation.json, metrics.json,
report.html, report.json, report_files/ (pictures), manifest.json.
"""

from __future__ import annotations

import logging
import sys
import time
from pathlib import Path

from roomflow.core.errors import RoomflowError
from roomflow.core.runner import LocalExecutor, RunManifest, StageFailed, Step, run_pipeline
from roomflow.core.runs.capture import check_capture, store_capture
from roomflow.core.runs.config import RunConfig
from roomflow.core.runs.plan import build_pipeline
from roomflow.core.runs.report import write_report
from roomflow.core.runs.summary import RunSummary, summarise
from roomflow.core.store.base import ArtifactStore
from roomflow.core.store.folder import FolderStore

log = logging.getLogger("roomflow.workflow")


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
    write_report(store, manifest, summary, config, out)
    if failure is not None:
        raise RoomflowError(failure.message, hint=failure.hint or "see the stage's message above; "
                            "`--backend STAGE=NAME` picks another backend, `--until STAGE` stops earlier")
    return manifest, summary


def print_summary(summary: RunSummary) -> None:
    print("\nstage                     backend      seconds  cached")
    for stage in summary.stages:
        seconds = stage.original_seconds if stage.cached and stage.original_seconds is not None else stage.wall_seconds
        print(f"  {stage.step:<24}{(stage.backend or '-'):<12}{seconds:8.1f}  {'yes' if stage.cached else ''}")
    print(f"total {summary.total_seconds:.1f} s; report: {Path(summary.out) / 'report.html'}")
