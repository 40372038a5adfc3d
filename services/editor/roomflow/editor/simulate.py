"""Simulate jobs: mesh -> solve -> metrics of one configuration through the core runner and stage cache.

The steps and their parameters are those of ``roomflow run`` (read from the run's manifest, see
roomflow.editor.source), run against the run's own store, so a configuration the run (or an
earlier Simulate) computed comes back from the cache at once. Jobs run one at a time in a
daemon thread (in-process executor, or the bus when the server was started with ``--bus``), so
stopping the editor never waits for a running simulation.
"""

from __future__ import annotations

import io
import logging
import queue
import threading
import uuid
from collections.abc import Callable
from pathlib import Path

import numpy as np

from roomflow.core.contracts.job import StageJob, StageResult
from roomflow.core.contracts.metrics import MetricsReport
from roomflow.core.execute import cache_key, cached_result, execute_job, validate_job
from roomflow.core.runner import PipelineSpec, Step, run_pipeline
from roomflow.core.runs.plan import cfd_steps
from roomflow.core.store.base import ArtifactStore
from roomflow.editor.api import DecayCurve, Job, ResultRow
from roomflow.editor.source import CfdSettings

log = logging.getLogger("roomflow.editor.simulate")

#: a cached_only job's error when its mesh or solve would have to run
NOT_CACHED = "not cached"
#: the steps a cached_only job never runs (metrics, seconds, may)
CACHED_ONLY_STAGES = ("mesh", "solve")


class NotCached(Exception):
    """A cached_only job met a mesh or solve step the store does not hold."""


def configuration_steps(configuration: str, cfd: CfdSettings) -> list[Step]:
    """mesh-<name>, solve-<name> and a metrics step for that one configuration: the run's own step
    builder (roomflow.core.runs.plan.cfd_steps) on the params the run's manifest recorded."""
    return cfd_steps("@scene", [configuration], cfd.mesh, cfd.solve, cfd.metrics)


def decay_curve(store: ArtifactStore, results_ref) -> DecayCurve:
    """The volume-average C*(t) of a solve results folder (volume_average.csv: time_s, C_mean)."""
    members = store.tree_members(results_ref)
    table = np.loadtxt(io.BytesIO(store.get_bytes(members["volume_average.csv"])), delimiter=",", skiprows=1, ndmin=2)
    start = table[0, 1] if len(table) and table[0, 1] > 0 else 1.0
    return DecayCurve(time_s=[round(float(t), 4) for t in table[:, 0]],
                      c_star=[round(float(c) / start, 6) for c in table[:, 1]])


def result_row(report: MetricsReport, configuration: str) -> ResultRow:
    figures = report.configurations[configuration]
    return ResultRow(configuration=configuration, t50_s=figures.volume_average.t50_s,
                     t90_s=figures.volume_average.t90_s, mean_age_s=figures.room_mean_age_s,
                     air_changes_per_hour=figures.air_changes_per_hour,
                     air_change_efficiency=figures.air_change_efficiency, cells=figures.cells)


class Simulator:
    """Queue of simulate jobs against one store; ``bus_executor`` replaces the in-process executor."""

    def __init__(self, store: ArtifactStore, cfd: CfdSettings, work_root: Path,
                 bus_executor: Callable[[StageJob], StageResult] | None = None) -> None:
        self.store, self.cfd, self.work_root, self.bus_executor = store, cfd, Path(work_root), bus_executor
        self._jobs: dict[str, Job] = {}
        self._lock = threading.Lock()
        self._queue: queue.Queue[tuple[str, bytes, str]] = queue.Queue()
        self._thread = threading.Thread(target=self._serve, name="roomflow-simulate", daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        while True:
            self._run(*self._queue.get())

    def jobs(self) -> list[Job]:
        """Every job so far, oldest first."""
        with self._lock:
            return list(self._jobs.values())

    def get(self, job_id: str) -> Job | None:
        with self._lock:
            job = self._jobs.get(job_id)
            return job.model_copy() if job else None

    def _update(self, job_id: str, **changes) -> None:
        with self._lock:
            self._jobs[job_id] = self._jobs[job_id].model_copy(update=changes)

    def submit(self, scene_bytes: bytes, configuration: str, cached_only: bool = False) -> Job:
        """Queue mesh -> solve -> metrics of ``configuration``; ``cached_only``: fail with NOT_CACHED
        instead of meshing or solving what the store does not hold."""
        job = Job(id=uuid.uuid4().hex[:12], configuration=configuration, state="queued", progress=0.0,
                  message="queued")
        with self._lock:
            self._jobs[job.id] = job
        self._queue.put((job.id, scene_bytes, configuration, cached_only))
        return job

    def wait(self, job_id: str, timeout_s: float) -> Job | None:
        """The job once done/failed, or as it is after ``timeout_s`` (cached jobs finish well within 1 s)."""
        import time

        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            job = self.get(job_id)
            if job is None or job.state in ("done", "failed"):
                return job
            time.sleep(0.02)
        return self.get(job_id)

    def _cached(self, stage_job: StageJob) -> StageResult | None:
        """A cache hit in the shared store, answered here instead of by a round trip to the workers."""
        try:
            spec, params = validate_job(stage_job)
        except Exception:  # noqa: BLE001 - the worker reports bad jobs
            return None
        hit = cached_result(self.store, cache_key(spec, stage_job.inputs, params.model_dump(mode="json")))
        if hit is None:
            return None
        return hit.model_copy(update={"job_id": stage_job.job_id, "run_id": stage_job.run_id, "cached": True,
                                      "wall_seconds": 0.0})

    def _run(self, job_id: str, scene_bytes: bytes, configuration: str, cached_only: bool = False) -> None:
        steps = configuration_steps(configuration, self.cfd)
        index = {f"{step.id}": k for k, step in enumerate(steps)}
        done_cached: list[bool] = []

        def report(step_id: str, fraction: float, message: str) -> None:
            k = index.get(step_id, 0)
            self._update(job_id, state="running", progress=round(min(0.99, (k + fraction) / len(steps)), 4),
                         message=f"{step_id}: {message}".rstrip(": "))

        def executor(stage_job: StageJob) -> StageResult:
            step_id = stage_job.job_id.split("-", 1)[1]
            report(step_id, 0.0, "started")
            if cached_only and stage_job.stage in CACHED_ONLY_STAGES:
                hit = self._cached(stage_job)
                if hit is None:
                    raise NotCached(f"{step_id} is {NOT_CACHED}")
                return hit
            if self.bus_executor is not None:
                return self._cached(stage_job) or self.bus_executor(stage_job)
            return execute_job(stage_job, self.store, work_root=self.work_root, show_bar=False,
                               progress_listener=lambda fraction, message: report(step_id, fraction, message))

        def on_step(step: Step, result: StageResult) -> None:
            done_cached.append(result.cached)
            report(step.id, 1.0, "cached" if result.cached else f"done in {result.wall_seconds:.1f} s")

        try:
            self._update(job_id, state="running", message="storing the scene")
            scene_ref = self.store.put_bytes(scene_bytes, media_type="application/json", name="scene.json")
            manifest = run_pipeline(PipelineSpec(steps=steps), self.store, given={"scene": scene_ref},
                                    executor=executor, run_id=f"edit{job_id}", on_step=on_step)
            report_model = MetricsReport.model_validate_json(
                self.store.get_bytes(manifest.output("metrics", "metrics")))
            curve = decay_curve(self.store, manifest.output(f"solve-{configuration}", "results"))
            self._update(job_id, state="done", progress=1.0, message="done", cached=all(done_cached),
                         row=result_row(report_model, configuration), curve=curve)
        except Exception as error:  # noqa: BLE001 - reported to the page as the job's error
            message = getattr(error, "message", None) or f"{type(error).__name__}: {error}"
            if cached_only and NOT_CACHED in message:
                message = f"{configuration}: {NOT_CACHED} (Simulate computes it)"
                log.info("simulate %s: %s", configuration, message)
            else:
                log.warning("simulate %s failed: %s", configuration, message)
            self._update(job_id, state="failed", message="failed", error=message)
