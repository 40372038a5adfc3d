"""The orchestrator on a real nats-server: compare-and-set between replicas, SIGKILL, restart, fleets.

Heavy stages are the stand-ins of roomflow.testing.stubs (same interface, sleeping), metrics
is the real stage; every process is ours, on 127.0.0.1, stopped by PID.
"""

from __future__ import annotations

import asyncio
import csv
import json
import time

import pytest

import fleetkit
import servers
from roomflow.core.bus.state import RUNS_BUCKET, StateBus
from roomflow.core.contracts.artifact import ArtifactRef
from roomflow.core.runner import PipelineSpec
from roomflow.fleet.samples import write_campus, write_sample_scenes
from roomflow.orchestrator.engine import Orchestrator, OrchestratorConfig
from roomflow.core.runs.state import Submission, new_run
from roomflow.core.runs.plan import cfd_steps

pytestmark = pytest.mark.integration


def two_config_submission(tag: str) -> Submission:
    scene = ArtifactRef(uri="s3://b/objects/x", sha256=(tag * 64)[:64], size=1, name="scene.json")
    spec = PipelineSpec(steps=cfd_steps("@scene", ["empty", "chairs"], {"preset": "coarse"}, {}, {}))
    return Submission(spec=spec, given={"scene": scene})


async def race(nats_url: str, compare_and_set: bool, tag: str) -> tuple[float, float, float]:
    """Two replicas read the same revision, then both try to queue the run's ready steps."""
    barrier = asyncio.Barrier(2)

    class Racing(Orchestrator):
        raced = False

        async def read(self, run_id):
            found = await super().read(run_id)
            if not self.raced:  # both have read revision r before either writes
                self.raced = True
                await barrier.wait()
            return found

    buses = [await StateBus.open(nats_url) for _ in range(2)]
    try:
        replicas = [Racing(bus, OrchestratorConfig(compare_and_set=compare_and_set)) for bus in buses]
        run = new_run(two_config_submission(tag))
        await buses[0].create(RUNS_BUCKET, run.run_id, run.model_dump_json().encode())
        await asyncio.gather(*(replica.schedule(run.run_id) for replica in replicas))
        total = lambda name: sum(r.metrics.total(name) for r in replicas)  # noqa: E731
        return (total("roomflow_steps_scheduled"), total("roomflow_state_conflicts"),
                total("roomflow_jobs_duplicate_suppressed"))
    finally:
        for bus in buses:
            await bus.close()


def test_two_replicas_never_both_schedule_a_step(own_nats) -> None:
    url = own_nats.extra["url"]
    scheduled, conflicts, duplicates = asyncio.run(race(url, True, "a"))
    assert scheduled == 2  # mesh-empty and mesh-chairs, once each
    assert conflicts == 1 and duplicates == 0
    # the same race with last-writer-wins puts: both replicas schedule both steps
    scheduled, conflicts, duplicates = asyncio.run(race(url, False, "b"))
    assert scheduled == 4 and conflicts == 0 and duplicates == 2


@pytest.mark.slow
def test_sigkilled_replica_and_restart_finish_every_run_once(tmp_path, own_nats, s3_store_url) -> None:
    url, store = own_nats.extra["url"], s3_store_url
    stub_log = tmp_path / "stub-executions.log"
    scenes = write_sample_scenes(tmp_path / "scenes", 3)
    campus = write_campus(tmp_path / "campus.yaml", "test-campus", scenes)
    processes = []
    try:
        processes.append(fleetkit.start_pool("stubs", "mesh,solve", url, store, tmp_path, stub=True,
                                             env={"ROOMFLOW_STUB_LOG": str(stub_log), "ROOMFLOW_STUB_SECONDS": "0.6"}))
        processes.append(fleetkit.start_pool("light", "metrics", url, store, tmp_path))
        first = fleetkit.start_orchestrator("orchestrator-a", url, store, tmp_path)
        second = fleetkit.start_orchestrator("orchestrator-b", url, store, tmp_path)
        processes += [first, second]
        done = fleetkit.roomflow("fleet", "submit", str(campus), "--nats", url, "--store", store)
        assert done.returncode == 0, done.stderr
        assert "3 run(s) queued, 0 unchanged" in done.stdout
        run_ids = [line.split()[1] for line in done.stdout.splitlines() if line.strip().startswith("R1")]
        servers.wait_until(lambda: len(fleetkit.stub_executions(stub_log)) >= 3, 60, "first stub executions")
        first.kill()  # SIGKILL mid-run; B carries on
        depth_seen = 0.0
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            samples = servers.scrape(second.extra["metrics_port"])
            depth_seen = max([depth_seen] + [v for k, v in samples.items() if k.startswith("roomflow_queue_depth")])
            status = fleetkit.roomflow("fleet", "status", "test-campus", "--nats", url)
            if "3 done" in status.stdout:
                break
            time.sleep(0.5)
        assert "3 done" in status.stdout, status.stdout + second.log()[-3000:]
        restarted = fleetkit.restart(first, tmp_path)  # the killed replica comes back: nothing left to do
        processes.append(restarted)
        servers.wait_until(lambda: "serving" in restarted.log(), 30, "restarted orchestrator")

        executions = fleetkit.stub_executions(stub_log)
        assert len(executions) == 12 and set(executions.values()) == {1}  # 3 rooms x 2 configurations x 2 stages
        samples = servers.scrape(second.extra["metrics_port"])
        assert samples["roomflow_runs_in_flight"] == 0
        assert samples['roomflow_stage_latency_seconds_count{stage="metrics"}'] >= 1
        assert depth_seen >= 1

        report = fleetkit.roomflow("fleet", "report", str(campus), "--out", str(tmp_path / "report"), "--nats", url,
                                   "--store", store)
        assert report.returncode == 0, report.stderr
        rows = list(csv.DictReader(open(tmp_path / "report" / "campus.csv")))
        assert len(rows) == 6 and [int(r["rank"]) for r in rows] == list(range(1, 7))
        ratios = [float(r["oa_ratio"]) for r in rows]
        assert ratios == sorted(ratios)  # worst first
        for row in rows:
            assert (tmp_path / "report" / row["report"]).stat().st_size > 2000
            supply, people, area = float(row["supply_lps"]), int(row["occupants"]), float(row["floor_area_m2"])
            assert abs(float(row["required_lps"]) - (5.0 * people + 0.6 * area)) < 0.2  # 62.1 Table 6-1, Ez 1
            assert abs(float(row["oa_ratio"]) - supply / (5.0 * people + 0.6 * area)) < 0.01
        html = (tmp_path / "report" / "campus.html").read_text()
        assert "62.1-2022" in html and 'href="rooms/R100/report.html"' in html

        async def published() -> int:
            bus = await StateBus.open(url)
            try:
                return await bus.jobs_published()
            finally:
                await bus.close()

        before = asyncio.run(published())
        again = fleetkit.roomflow("fleet", "submit", str(campus), "--nats", url, "--store", store)
        assert "0 run(s) queued, 3 unchanged" in again.stdout, again.stdout + again.stderr
        time.sleep(1.5)  # three reconcile passes
        assert asyncio.run(published()) == before  # an unchanged campus file queues no job

        # an edited scene.json runs only mesh -> solve -> metrics
        scene = json.loads(scenes[0].read_text())
        scene["objects"][0]["pose"]["position"][0] += 0.3
        edited = tmp_path / "edited.json"
        edited.write_text(json.dumps(scene))
        submitted = fleetkit.roomflow("submit", str(edited), "--configuration", "chairs+tables", "--nats", url,
                                      "--store", store)
        assert submitted.returncode == 0, submitted.stderr
        run_id = submitted.stdout.split()[0]
        assert run_id not in run_ids
        servers.wait_until(lambda: " done " in fleetkit.roomflow("status", run_id, "--nats", url).stdout.splitlines()[0] + " ",
                           60, "edited run")
        state = json.loads(fleetkit.roomflow("status", run_id, "--json", "--nats", url).stdout)
        assert set(state["steps"]) == {"mesh-chairs+tables", "solve-chairs+tables", "metrics"}
        result = fleetkit.roomflow("result", run_id, "--out", str(tmp_path / "result"), "--nats", url, "--store", store)
        assert result.returncode == 0, result.stderr
        for name in ("report.html", "scene.json", "metrics.json"):
            assert (tmp_path / "result" / name).stat().st_size > 100
        assert json.loads((tmp_path / "result" / "scene.json").read_text()) == scene
    finally:
        for process in processes:
            process.stop()


def test_worker_with_max_jobs_exits_after_one_job(tmp_path, own_nats) -> None:
    """A KEDA ScaledJob pod runs `roomflow worker solve --max-jobs 1`: one job, then exit 0."""
    from roomflow.core.bus.client import BusExecutor
    from roomflow.core.contracts.job import StageJob

    url = own_nats.extra["url"]
    worker = servers.spawn("one-job", [str(servers.BIN / "roomflow"), "worker", "samplecloud", "--nats", url,
                                       "--store", str(tmp_path / "store"), "--max-jobs", "1", "--heartbeat", "1",
                                       "--ack-wait", "10"], tmp_path)
    try:
        servers.wait_until(lambda: "serving stage" in worker.log(), 30, "worker")
        with BusExecutor(url, timeout_s=60) as bus:
            result = bus(StageJob(job_id="one", run_id="max-jobs", stage="samplecloud", params={"points": 100}))
        assert result.ok, result.error
        assert worker.popen.wait(timeout=30) == 0
        assert "--max-jobs" in worker.log()
    finally:
        worker.stop()


@pytest.mark.slow
def test_scheduling_throughput_grows_with_sleeping_stub_workers() -> None:
    """1, 2 and 4 workers of a sleeping stub stage: the orchestrator keeps them busy (bench_orchestrator)."""
    from roomflow.orchestrator.bench_orchestrator import measure

    figures = measure(quick=True)
    rates = {workers: rate for workers, rate, _ in figures["table"]}
    print(f"\nthroughput steps/s: {rates}; overhead per step {figures['overhead_ms']:.0f} ms")
    # loose bounds for a shared 2-core machine (make bench reports the figures against the targets)
    assert rates[2] > 1.4 * rates[1] and rates[4] > 2.0 * rates[1]
    assert figures["overhead_ms"] < 500
