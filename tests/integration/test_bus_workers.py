"""Workers over a real nats-server and a real S3 server (nanio): crash recovery, dead letters, pipelines."""

from __future__ import annotations

import asyncio
import json
import uuid

import numpy as np
import pytest

import servers
from roomflow.core.bus.client import BusExecutor, connect, submit_job, wait_result
from roomflow.core.bus.subjects import (
    DEAD_STREAM, JOBS_STREAM, RESULTS_STREAM, consumer_name, dead_subject, job_subject, result_subject,
)
from roomflow.core.contracts.job import StageJob
from roomflow.core.formats.cloud import make_cloud, open_cloud, save_cloud
from roomflow.core.runner import PipelineSpec, run_pipeline
from roomflow.core.store import open_store
from roomflow.core.store.folder import FolderStore

pytestmark = pytest.mark.integration


def _put_cloud(store, tmp_path, points: int = 100_000, seed: int = 1):
    rng = np.random.default_rng(seed)
    xyz = (rng.random((points, 3)) * [5.0, 6.0, 2.8]).astype(np.float32)
    rgb = rng.integers(0, 256, size=(points, 3), dtype=np.uint8)
    path = tmp_path / "input-cloud.npy"
    save_cloud(path, make_cloud(xyz, rgb))
    return store.put_file(path)


async def _replay(subject: str, stream: str, idle_s: float = 1.0) -> list[bytes]:
    """Every message stored on a subject, read from the start until idle."""
    from nats.errors import TimeoutError as NatsTimeout
    from nats.js.api import DeliverPolicy

    nc, js = await connect(_replay.url)
    subscription = await js.subscribe(subject, stream=stream, ordered_consumer=True, deliver_policy=DeliverPolicy.ALL)
    found = []
    try:
        while True:
            try:
                found.append((await subscription.next_msg(timeout=idle_s)).data)
            except (NatsTimeout, asyncio.TimeoutError):
                return found
    finally:
        await nc.close()


async def _submit_and_wait(url: str, job: StageJob, timeout_s: float):
    nc, js = await connect(url)
    try:
        await submit_job(js, job)
        return await wait_result(js, job.run_id, job.job_id, timeout_s=timeout_s)
    finally:
        await nc.close()


async def _consumer_backlog(url: str, stage: str) -> tuple[int, int]:
    nc, js = await connect(url)
    try:
        info = await js.consumer_info(JOBS_STREAM, consumer_name(stage))
        return info.num_pending, info.num_ack_pending
    finally:
        await nc.close()


def _start_workers(stage_names: list[str], nats_url: str, store_url: str, root, max_deliver: int = 5):
    """Start several workers at once (their imports overlap), then wait for each."""
    import time

    processes = []
    for index, stage in enumerate(stage_names):
        port = servers.free_port()
        name = f"worker-{stage}-{index}-{port}"
        argv = [str(servers.BIN / "roomflow"), "worker", stage, "--nats", nats_url, "--store", store_url,
                "--metrics-port", str(port), "--ack-wait", "3", "--heartbeat", "0.5", "--max-deliver", str(max_deliver),
                "--work-dir", str(root / name)]
        process = servers.spawn(name, argv, root, servers.s3_env())
        process.extra["metrics_port"] = port
        processes.append(process)
    deadline = time.monotonic() + 40
    for process in processes:
        servers.wait_until(lambda: "serving stage" in process.log() or not process.alive(),
                           max(1.0, deadline - time.monotonic()), process.name)
        assert process.alive(), process.log()
    return processes


@pytest.fixture()
def bus(nats_server, s3_store_url, tmp_path):
    _replay.url = nats_server.extra["url"]
    started: list[servers.Process] = []

    def start(*stage_names: str, max_deliver: int = 5):
        processes = _start_workers(list(stage_names), nats_server.extra["url"], s3_store_url, tmp_path, max_deliver)
        started.extend(processes)
        return processes

    yield nats_server.extra["url"], s3_store_url, start
    for process in started:  # SIGTERM all at once, then wait for each
        process.terminate()
    for process in started:
        process.stop()


def test_killed_worker_job_completes_on_the_other_with_one_output(bus, tmp_path):
    """SIGKILL the worker running a job: the other worker finishes it; one output, one result, none lost."""
    url, store, cloud, job, victim, survivor = _slow_job_on_two_workers(bus, tmp_path, "kill", seed=1)
    import time
    time.sleep(1.0)  # well inside the job (25 passes take several seconds)
    assert 'roomflow_jobs_done_total{stage="voxeldown"}' not in servers.scrape(victim.extra["metrics_port"]) or \
        servers.scrape(victim.extra["metrics_port"])['roomflow_jobs_done_total{stage="voxeldown"}'] == 0
    victim.kill()

    result = asyncio.run(_wait_only(url, job, timeout_s=60))
    assert result.ok, result.error
    assert result.worker.endswith(f":{survivor.pid}")
    done_key = 'roomflow_jobs_done_total{stage="voxeldown"}'
    # the worker publishes the result before it settles its counters: give it a moment
    servers.wait_until(lambda: servers.scrape(survivor.extra["metrics_port"]).get(done_key) == 1, 10.0,
                       "the survivor's done counter")
    survivor_metrics = servers.scrape(survivor.extra["metrics_port"])
    assert survivor_metrics['roomflow_jobs_redelivered_total{stage="voxeldown"}'] == 1
    assert survivor_metrics[done_key] == 1

    output = result.outputs["cloud"]
    objects = sorted(store.list_objects())
    assert objects == sorted({cloud.sha256, output.sha256}), "exactly one output object besides the input"
    assert store.exists(output)
    reduced = open_cloud(store.materialize(output, tmp_path / "out" / "cloud.npy"))
    assert 0 < len(reduced) < 60_000
    results = [json.loads(data) for data in asyncio.run(_replay(result_subject(job.run_id), RESULTS_STREAM))]
    assert [item["job_id"] for item in results] == [job.job_id], "exactly one result"
    assert asyncio.run(_consumer_backlog(url, "voxeldown")) == (0, 0), "nothing pending or unacked"


def _slow_job_on_two_workers(bus, tmp_path, prefix: str, seed: int, max_deliver: int = 5):
    """Two voxeldown workers and a job of several seconds submitted to them, running on one:
    (nats url, store, input cloud ref, job, the worker running it, the other worker)."""
    url, store_url, start = bus
    store = open_store(store_url)
    cloud = _put_cloud(store, tmp_path, points=60_000, seed=seed)
    first, second = start("voxeldown", "voxeldown", max_deliver=max_deliver)
    run_id = f"{prefix}-{uuid.uuid4().hex[:8]}"
    job = StageJob(job_id=f"{run_id}-voxeldown", run_id=run_id, stage="voxeldown", inputs={"cloud": cloud},
                   params={"voxel_m": 0.03, "passes": 25})
    asyncio.run(_submit_only(url, job))
    victim = _worker_running_a_job([first, second])
    return url, store, cloud, job, victim, second if victim is first else first


def _worker_running_a_job(workers: list[servers.Process]) -> servers.Process:
    def running_on() -> servers.Process | None:
        for process in workers:
            if servers.scrape(process.extra["metrics_port"]).get('roomflow_jobs_in_flight{stage="voxeldown"}') == 1:
                return process
        return None

    servers.wait_until(lambda: running_on() is not None, 20, "a worker taking the job")
    return running_on()


def test_a_job_whose_every_delivery_dies_is_dead_lettered_and_reported(bus, tmp_path):
    """max_deliver 1: the worker running the job is killed; JetStream gives up; the other worker
    dead-letters it, publishes a failed result and removes it from the queue."""
    url, _, _, job, victim, survivor = _slow_job_on_two_workers(bus, tmp_path, "doomed", seed=2, max_deliver=1)
    victim.kill()

    result = asyncio.run(_wait_only(url, job, timeout_s=30))
    assert not result.ok and result.error_kind == "internal"
    assert "never acknowledged" in result.error and result.worker.endswith(f":{survivor.pid}")
    letters = [json.loads(data) for data in asyncio.run(_replay(dead_subject("voxeldown"), DEAD_STREAM))]
    mine = [letter for letter in letters if letter["job_id"] == job.job_id]
    assert len(mine) == 1 and mine[0]["reason"] == "max-deliveries" and mine[0]["deliveries"] == 1
    assert asyncio.run(_consumer_backlog(url, "voxeldown")) == (0, 0)
    assert asyncio.run(_stream_messages(url)) == 0, "the dead job is no longer in the work queue"
    assert survivor.alive()


async def _stream_messages(url: str) -> int:
    nc, js = await connect(url)
    try:
        return (await js.stream_info(JOBS_STREAM)).state.messages
    finally:
        await nc.close()


async def _submit_only(url: str, job: StageJob) -> None:
    nc, js = await connect(url)
    try:
        await submit_job(js, job)
    finally:
        await nc.close()


async def _wait_only(url: str, job: StageJob, timeout_s: float):
    nc, js = await connect(url)
    try:
        return await wait_result(js, job.run_id, job.job_id, timeout_s=timeout_s)
    finally:
        await nc.close()


async def _publish_raw(url: str, subject: str, payloads: list[bytes]) -> None:
    nc, js = await connect(url)
    try:
        for payload in payloads:
            await js.publish(subject, payload, stream=JOBS_STREAM)
    finally:
        await nc.close()


def test_invalid_job_messages_are_dead_lettered_and_the_worker_keeps_serving(bus, tmp_path):
    url, store_url, start = bus
    (worker,) = start("voxeldown")
    run_id = f"bad-{uuid.uuid4().hex[:8]}"
    bad_sha = {"job_id": f"{run_id}-1", "run_id": run_id, "stage": "voxeldown",
               "inputs": {"cloud": {"uri": "s3://x/y", "sha256": "not-a-digest", "size": 3}}}
    no_stage = {"job_id": f"{run_id}-2", "run_id": run_id, "inputs": {}}
    asyncio.run(_publish_raw(url, job_subject("voxeldown"),
                             [json.dumps(bad_sha).encode(), b"{not json", json.dumps(no_stage).encode()]))

    failed = asyncio.run(_wait_only(url, StageJob(job_id=f"{run_id}-1", run_id=run_id, stage="voxeldown"), 20))
    assert not failed.ok and failed.error_kind == "input"
    assert "inputs.cloud.sha256" in failed.error

    store = open_store(store_url)
    cloud = _put_cloud(store, tmp_path, points=5_000)
    good = StageJob(job_id=f"{run_id}-good", run_id=run_id, stage="voxeldown", inputs={"cloud": cloud})
    result = asyncio.run(_submit_and_wait(url, good, 30))
    assert result.ok, result.error
    assert worker.alive()

    letters = [json.loads(data) for data in asyncio.run(_replay(dead_subject("voxeldown"), DEAD_STREAM))]
    mine = [letter for letter in letters if run_id in letter["message"]]
    assert len(mine) == 2 and all(letter["reason"] == "invalid-message" for letter in mine)
    errors = {letter["job_id"]: letter["error"] for letter in mine}
    assert "inputs.cloud.sha256" in errors[f"{run_id}-1"]
    assert "stage: Field required" in errors[f"{run_id}-2"]
    not_json = [letter for letter in letters if letter["message"] == "{not json"]
    assert not_json and "Invalid JSON" in not_json[-1]["error"]
    metrics = servers.scrape(worker.extra["metrics_port"])
    assert metrics['roomflow_jobs_dead_lettered_total{reason="invalid-message",stage="voxeldown"}'] == 3

    # SIGTERM while a job runs: the worker finishes it (grace period), publishes, acks and exits 0
    bigger = _put_cloud(store, tmp_path, points=60_000, seed=4)
    long_job = StageJob(job_id=f"{run_id}-long", run_id=run_id, stage="voxeldown", inputs={"cloud": bigger},
                        params={"passes": 15, "voxel_m": 0.03})
    asyncio.run(_submit_only(url, long_job))
    _worker_running_a_job([worker])
    worker.terminate()
    assert worker.popen.wait(timeout=30) == 0, worker.log()
    finished = asyncio.run(_wait_only(url, long_job, 5))
    assert finished.ok and finished.worker.endswith(f":{worker.pid}")
    text = worker.log()
    assert text.index("stopping: no new jobs") < text.index(f"job {long_job.job_id} ok"), "SIGTERM came mid-job"
    assert asyncio.run(_consumer_backlog(url, "voxeldown")) == (0, 0)


def test_pipeline_through_the_bus_matches_the_in_process_runner(bus, tmp_path):
    """samplecloud -> voxeldown -> cloudstats over NATS + S3 gives the same hashes as in-process."""
    url, store_url, start = bus
    workers = start("samplecloud", "voxeldown", "cloudstats")
    spec = PipelineSpec.model_validate({"steps": [
        {"id": "sample", "stage": "samplecloud", "params": {"points": 20_000, "seed": 3}},
        {"id": "down", "stage": "voxeldown", "inputs": {"cloud": "sample.cloud"}, "params": {"voxel_m": 0.1}},
        {"id": "stats", "stage": "cloudstats", "inputs": {"cloud": "down.cloud"}},
    ]})
    local = run_pipeline(spec, FolderStore(tmp_path / "local-store"))
    with BusExecutor(url, timeout_s=60) as executor:
        remote = run_pipeline(spec, open_store(store_url), executor=executor)
    for step, output in [("sample", "cloud"), ("down", "cloud"), ("stats", "stats")]:
        assert remote.output(step, output).sha256 == local.output(step, output).sha256, step
        assert remote.output(step, output).uri.startswith("s3://")
    assert all(not record.result.cached for record in remote.steps)

    # Prometheus /metrics of each worker counts its job and its duration
    for process, stage in zip(workers, ["samplecloud", "voxeldown", "cloudstats"]):
        metrics = servers.scrape(process.extra["metrics_port"])
        assert metrics[f'roomflow_jobs_done_total{{stage="{stage}"}}'] == 1
        assert metrics[f'roomflow_job_duration_seconds_count{{stage="{stage}"}}'] == 1
        assert metrics[f'roomflow_jobs_in_flight{{stage="{stage}"}}'] == 0

    # a repeated run is answered from the cache by the workers
    with BusExecutor(url, timeout_s=60) as executor:
        again = run_pipeline(spec, open_store(store_url), executor=executor)
    assert all(record.result.cached for record in again.steps)
    assert again.output("stats", "stats").sha256 == local.output("stats", "stats").sha256
