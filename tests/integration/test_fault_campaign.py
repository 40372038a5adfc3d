"""Fault campaign: an eight-room fleet finishes, losing nothing, while everything around it fails.

Light stage real (metrics: the real stage code, its pictures switched off by
roomflow.testing.quick_metrics), heavy stages stubbed behind the same interface
(roomflow.testing.stubs: mesh and solve, sleeping). While the fleet runs the test SIGKILLs a random worker pool every
~2 s and restarts it (as a supervisor would), restarts nats-server once, SIGKILLs the
orchestrator once (restarted a second later), and every S3 request of the workers, the
orchestrator and the client goes through a proxy that answers 503 or drops the connection on a
share of requests. A poison job (a message no StageJob validates) goes to the dead-letter stream.
The summary adds JetStream redeliveries (the workers' roomflow_jobs_redelivered) and job
publications JetStream suppressed as duplicates (the orchestrator's
roomflow_jobs_duplicate_suppressed), read from each process's /metrics right before it is killed
or stopped.
All on 127.0.0.1; every process ours, stopped by PID.
"""

from __future__ import annotations

import asyncio
import json
import os
import random
import subprocess
import time
import uuid

import pytest

import fleetkit
import servers
from faultproxy import FaultProxy
from roomflow.core.bus.state import RUNS_BUCKET, StateBus
from roomflow.core.store.s3 import S3Store
from roomflow.fleet.samples import write_campus, write_sample_scenes
from roomflow.core.runs.state import RunState

pytestmark = [pytest.mark.integration, pytest.mark.slow]

ROOMS = 8
KILL_EVERY_S = 2.0
REDELIVERED, SUPPRESSED = "roomflow_jobs_redelivered", "roomflow_jobs_duplicate_suppressed"


async def snapshot(url: str, run_ids: list[str]) -> dict[str, RunState] | None:
    try:
        bus = await StateBus.open(url, wait_s=5)
    except Exception:  # noqa: BLE001 - nats-server restarting
        return None
    try:
        runs = {}
        for run_id in run_ids:
            entry = await bus.get(RUNS_BUCKET, run_id)
            if entry is not None:
                runs[run_id] = RunState.model_validate_json(entry.value)
        return runs
    except Exception:  # noqa: BLE001
        return None
    finally:
        await bus.close()


async def bus_call(url: str, work):
    bus = await StateBus.open(url, wait_s=20)
    try:
        return await work(bus)
    finally:
        await bus.close()


def test_fault_campaign(tmp_path, own_nats, s3_server, s3_credentials) -> None:
    rng = random.Random(15)
    url = own_nats.extra["url"]
    bucket = f"campaign-{uuid.uuid4().hex[:8]}"
    endpoint = s3_server.extra["endpoint"]
    servers.make_bucket(endpoint, bucket)
    proxy = FaultProxy(upstream_port=int(endpoint.rsplit(":", 1)[1]), p_503=0.08, p_drop=0.04, seed=15).start()
    store_url = f"s3+http://127.0.0.1:{proxy.port}/{bucket}"
    stub_log = tmp_path / "stub.log"
    stub_env = {"ROOMFLOW_STUB_LOG": str(stub_log), "ROOMFLOW_STUB_SECONDS": "1.0"}
    scenes = write_sample_scenes(tmp_path / "scenes", ROOMS)
    campus = write_campus(tmp_path / "campus.yaml", "campaign", scenes)
    nats = own_nats
    pools: dict[str, servers.Process] = {}
    orchestrators: list[servers.Process] = []
    killed_pids: set[str] = set()
    counts = {"worker kills": 0, "worker restarts": 0, "nats restarts": 0, "orchestrator kills": 0}
    worker_tally: dict[str, int] = {}  # Prometheus counters of every worker process, read before it dies
    orchestrator_tally: dict[str, int] = {}
    try:
        options = {"ack_wait_s": 3.0, "heartbeat_s": 0.5, "max_deliver": 10}
        for name, stages, stub in (("stubs-1", "mesh,solve", True), ("stubs-2", "mesh,solve", True),
                                   ("light-1", "metrics", False), ("light-2", "metrics", False)):
            pools[name] = fleetkit.start_pool(name, stages, url, store_url, tmp_path, stub=stub,
                                              env=stub_env if stub else None,
                                              preload=() if stub else ("roomflow.testing.quick_metrics",), **options)
        orchestrators.append(fleetkit.start_orchestrator("orchestrator", url, store_url, tmp_path))
        submitting = subprocess.Popen([str(servers.BIN / "roomflow"), "fleet", "submit", str(campus), "--nats", url,
                                       "--store", store_url], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                      env={**os.environ, **servers.s3_env()})
        started = time.monotonic()  # the faults begin while the rooms are being submitted
        next_kill, orchestrator_killed, nats_restarted = started + 1.0, False, False
        run_ids: list[str] = []
        runs: dict[str, RunState] = {}
        while time.monotonic() - started < 150:
            now = time.monotonic()
            if not run_ids and submitting.poll() is not None:
                out, err = submitting.communicate()
                assert submitting.returncode == 0, err
                run_ids = [line.split()[1] for line in out.splitlines() if line.strip().startswith("R1")]
                assert len(run_ids) == ROOMS
                poison = b'{"job_id": "poison-1", "run_id": "poison", "stage": "metrics", "params": {"bogus": 1}}'
                asyncio.run(bus_call(url, lambda bus: bus.publish_raw_job("metrics", poison, "poison-1")))
            if now >= next_kill:
                name = rng.choice(sorted(pools))
                killed_pids.add(str(pools[name].pid))
                fleetkit.harvest(pools[name], (REDELIVERED,), worker_tally)
                pools[name].kill()
                counts["worker kills"] += 1
                pools[name] = fleetkit.restart(pools[name], tmp_path)
                counts["worker restarts"] += 1
                next_kill = now + KILL_EVERY_S
            if not orchestrator_killed and now - started > 3:
                fleetkit.harvest(orchestrators[-1], (SUPPRESSED,), orchestrator_tally)
                orchestrators[-1].kill()
                counts["orchestrator kills"] += 1
                time.sleep(1.0)
                orchestrators.append(fleetkit.restart(orchestrators[-1], tmp_path))
                orchestrator_killed = True
            if not nats_restarted and now - started > 6:
                nats = fleetkit.restart_nats(nats, tmp_path)
                counts["nats restarts"] += 1
                nats_restarted = True
            found = asyncio.run(snapshot(url, run_ids)) if run_ids else None
            if found is not None:
                runs = found
                if nats_restarted and len(runs) == ROOMS and all(r.status != "running" and r.recorded
                                                                 for r in runs.values()):
                    break
            time.sleep(0.3)
        elapsed = time.monotonic() - started
        proxy.enabled = False  # verification reads the store without faults

        assert {run_id: run.status for run_id, run in runs.items()} == {run_id: "done" for run_id in run_ids}, \
            {r: (s.status, s.error) for r, s in runs.items()}
        direct = S3Store.from_url(f"s3+http://{endpoint}/{bucket}")
        verified = 0
        for run in runs.values():  # every artifact a result names exists and matches its hash
            for step in run.steps.values():
                for ref in step.result.outputs.values():
                    direct.verify(ref)
                    verified += 1
        records = [name for name in direct.list_records("runs/")]
        assert sorted(records) == sorted(f"runs/{run_id}.json" for run_id in run_ids)  # one result per run
        for run_id in run_ids:
            manifest = json.loads(direct.get_record(f"runs/{run_id}.json"))
            assert len(manifest["steps"]) == len({record["step"] for record in manifest["steps"]}) == 5

        async def stream_facts(bus: StateBus):
            results = {run_id: await bus.results_count(run_id) for run_id in run_ids}
            return results, [json.loads(letter) for letter in await bus.dead_letters()]

        results, letters = asyncio.run(bus_call(url, stream_facts))
        attempts = {run_id: sum(s.attempt for s in runs[run_id].steps.values()) for run_id in run_ids}
        assert results == attempts  # exactly one stored result per published attempt: duplicates suppressed
        poisoned = [letter for letter in letters if letter.get("job_id") == "poison-1"]
        assert len(poisoned) == 1 and poisoned[0]["reason"] in {"input", "invalid-message"}
        assert "bogus" in poisoned[0]["error"] or "inputs" in poisoned[0]["error"]

        starts, cut_short, ran_in = fleetkit.stub_log(stub_log)
        assert len(starts) == ROOMS * 2 * 2  # each mesh and solve step of every room
        # an execution counts as hit when its process was SIGKILLed afterwards: mid-stage (cut_short),
        # while storing outputs, or before its ack cannot be told apart from outside; each allows one more
        hits = {key: sum(pid in killed_pids for pid in pids) for key, pids in ran_in.items()}
        over = {key: (count, hits[key]) for key, count in starts.items() if count > 1 + hits[key]}
        assert not over  # no step executed more often than one plus the kills that hit it
        redeliveries = sum(attempts.values()) - ROOMS * 5
        # the last kill may have restarted a pool a moment ago: give it time to open its /metrics port
        read = [fleetkit.harvest(pool, (REDELIVERED,), worker_tally, wait_s=30) for pool in pools.values()]
        read.append(fleetkit.harvest(orchestrators[-1], (SUPPRESSED,), orchestrator_tally, wait_s=30))
        assert all(read), "a live worker pool or the orchestrator did not serve /metrics"
        jetstream = {"JetStream redeliveries": worker_tally.get(REDELIVERED, 0),
                     "duplicate publications suppressed": orchestrator_tally.get(SUPPRESSED, 0),
                     "processes whose counters were unread": worker_tally.get("unread", 0)
                     + orchestrator_tally.get("unread", 0)}
        report = {**counts, "S3 requests": proxy.counts["requests"], "injected 503": proxy.counts["503"],
                  "injected drops": proxy.counts["dropped"], "stub executions": sum(starts.values()),
                  "cut short by kills": sum(cut_short.values()), "step retries (new attempts)": redeliveries,
                  "re-executions": sum(starts.values()) - len(starts),
                  "artifacts verified": verified, "dead letters": len(letters), **jetstream,
                  "seconds": round(elapsed, 1)}
        printed = json.dumps(report)
        print("\nfault campaign:", printed)
        for key, value in jetstream.items():
            assert isinstance(value, int) and value >= 0 and f'"{key}": {value}' in printed, (key, value)
        assert proxy.counts["503"] > 0 and proxy.counts["dropped"] > 0 and counts["worker kills"] >= 3
    finally:
        proxy.stop()
        for process in [*pools.values(), *orchestrators]:
            process.stop()
        nats.stop()
