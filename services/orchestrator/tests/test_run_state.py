"""Run state transitions without NATS: what becomes ready, how results land, retries, run ids."""

from __future__ import annotations

from roomflow.core.contracts.artifact import ArtifactRef
from roomflow.core.contracts.job import StageResult
from roomflow.core.runner import PipelineSpec
from roomflow.core.runs.state import Submission, apply_result, manifest_of, mark_ready, new_run
from roomflow.core.runs.plan import cfd_steps


def ref(char: str) -> ArtifactRef:
    return ArtifactRef(uri=f"s3://b/{char}", sha256=char * 64, size=1, name="x.json")


def submission(scene: str = "a", configurations=("empty", "chairs")) -> Submission:
    spec = PipelineSpec(steps=cfd_steps("@scene", list(configurations), {"preset": "coarse"}, {}, {}))
    return Submission(spec=spec, given={"scene": ref(scene)}, labels={"room": "A1"})


def ok(run, step_id: str, outputs: dict) -> StageResult:
    state = run.steps[step_id]
    return StageResult(job_id=state.job_id, run_id=run.run_id, stage=step_id.split("-")[0], ok=True, outputs=outputs)


def test_run_id_hashes_steps_and_inputs_not_labels() -> None:
    assert submission().run_id == Submission(**{**submission().model_dump(), "labels": {}}).run_id
    assert submission("a").run_id != submission("b").run_id
    assert submission(configurations=("empty",)).run_id != submission().run_id


def test_steps_queue_when_their_inputs_exist_and_the_run_finishes() -> None:
    run = new_run(submission())
    jobs = mark_ready(run, now=1.0)
    assert sorted(job.stage for job in jobs) == ["mesh", "mesh"]
    assert mark_ready(run, now=2.0) == []  # queued already: nothing twice
    apply_result(run, ok(run, "mesh-empty", {"case": ref("c"), "mesh_report": ref("d")}), 3.0, 3)
    assert [job.job_id for job in mark_ready(run, 4.0)] == [f"{run.run_id}-solve-empty"]
    apply_result(run, ok(run, "mesh-chairs", {"case": ref("e"), "mesh_report": ref("f")}), 5.0, 3)
    mark_ready(run, 6.0)
    for step in ("solve-empty", "solve-chairs"):
        apply_result(run, ok(run, step, {"results": ref("1" if "empty" in step else "2")}), 7.0, 3)
    (metrics,) = mark_ready(run, 8.0)
    assert set(metrics.inputs) == {"results:empty", "results:chairs", "scene"}
    assert run.status == "running"
    apply_result(run, ok(run, "metrics", {"metrics": ref("3")}), 9.0, 3)
    assert run.status == "done" and run.progress() == 1.0
    assert [record.step for record in manifest_of(run, "s3+http://x/b").steps][-1] == "metrics"


def test_a_dead_worker_retries_with_a_new_job_id_and_an_input_error_fails_the_run() -> None:
    run = new_run(submission())
    mark_ready(run, 1.0)
    first = run.steps["mesh-empty"].job_id
    died = StageResult(job_id=first, run_id=run.run_id, stage="mesh", ok=False, error="never acked",
                       error_kind="internal")
    apply_result(run, died, 2.0, max_attempts=3)
    (again,) = mark_ready(run, 3.0)
    assert again.job_id == f"{first}-r1" and run.steps["mesh-empty"].attempt == 2
    assert apply_result(run, died, 4.0, 3) is None  # the old attempt's result is stale now
    bad = StageResult(job_id=again.job_id, run_id=run.run_id, stage="mesh", ok=False, error="scene invalid",
                      error_kind="input")
    apply_result(run, bad, 5.0, 3)
    assert run.status == "failed" and "scene invalid" in run.error
