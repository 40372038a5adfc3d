"""`roomflow run --bus --store` on real workers gives the in-process run's cache keys and bytes.

Tiny preset, oracle sfm/nerf/segment, the coarse mesh preset and a short solve: the same steps
run once in this process on a folder store and once on workers (one process serving every
stage) behind a real nats-server with a real S3 server (nanio); scene.json and metrics.json
must have equal SHA-256 and the steps the same cache keys (the keys are store-neutral).
"""

from __future__ import annotations

import hashlib
import json
import subprocess
from pathlib import Path

import pytest
import yaml

import servers
from roomflow.core.contracts.job import StageJob
from roomflow.core.execute import cache_key, validate_job
from roomflow.core.runs.config import RunConfig
from roomflow.workflow.demo import render_capture
from roomflow.workflow.run import run_capture

pytestmark = [pytest.mark.integration, pytest.mark.slow]

STAGES = "ingest,sfm,nerf,segment,lift,instance,fit,evaluate,mesh,solve,metrics"
CONFIG = {"backends": {"sfm": "oracle", "nerf": "oracle", "segment": "oracle"},
          "params": {"solve": {"iterations": 20, "end_time_constants": 0.5, "steps_per_time_constant": 10}},
          "configurations": ["empty"], "mesh_preset": "coarse"}


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def cache_keys(out: Path) -> dict[str, str]:
    manifest = json.loads((out / "manifest.json").read_text())
    return {record["step"]: record["result"]["cache_key"] for record in manifest["steps"]}


def _steps(out: Path) -> dict[str, dict]:
    return {record["step"]: record for record in json.loads((out / "manifest.json").read_text())["steps"]}


def test_bus_run_matches_in_process(tmp_path, nats_server, s3_store_url, monkeypatch) -> None:
    monkeypatch.setenv("WM_PROJECT_DIR", "/usr/share/openfoam")
    capture = render_capture(tmp_path / "render", "tiny", frames=6, width=512, seed=0)
    local = tmp_path / "local"
    run_capture(capture, local, RunConfig.model_validate(CONFIG))

    pool = servers.spawn("pool", [str(servers.BIN / "python"), "-m", "roomflow.core.bus.pool", STAGES,
                                  "--nats", nats_server.extra["url"], "--store", s3_store_url,
                                  "--ack-wait", "30", "--heartbeat", "2", "--work-dir", str(tmp_path / "work")],
                         tmp_path, servers.s3_env())
    try:
        servers.wait_until(lambda: pool.log().count("serving stage") == STAGES.count(",") + 1, 90, "worker pool")
        config = tmp_path / "config.yaml"
        config.write_text(yaml.safe_dump(CONFIG))
        bus = tmp_path / "bus"
        done = subprocess.run([str(servers.BIN / "roomflow"), "run", str(capture), "--out", str(bus),
                               "--config", str(config), "--bus", nats_server.extra["url"], "--store", s3_store_url],
                              capture_output=True, text=True, timeout=600, env={**servers.os.environ,
                                                                                 **servers.s3_env()})
        assert done.returncode == 0, done.stdout + done.stderr + pool.log()[-3000:]
    finally:
        pool.stop()
    assert not (bus / "store").exists()  # every artifact went to S3
    local_keys, bus_keys = cache_keys(local), cache_keys(bus)
    assert set(bus_keys) == set(local_keys)
    # every step has byte-equal inputs (the meshed case and the solve results keep no logs or
    # timings: those are separate outputs no step reads) and the same key, metrics included; every
    # key is the one this process computes
    assert bus_keys == local_keys
    local_steps, bus_steps = (_steps(out) for out in (local, bus))
    assert local_steps["solve-empty"]["job"]["inputs"]["case"]["sha256"] == \
        bus_steps["solve-empty"]["job"]["inputs"]["case"]["sha256"]
    assert {name: ref["sha256"] for name, ref in local_steps["metrics"]["job"]["inputs"].items()} == \
        {name: ref["sha256"] for name, ref in bus_steps["metrics"]["job"]["inputs"].items()}
    for record in json.loads((bus / "manifest.json").read_text())["steps"]:
        job = StageJob.model_validate(record["job"])
        spec, params = validate_job(job)
        assert record["result"]["cache_key"] == cache_key(spec, job.inputs, params.model_dump(mode="json"))
    for name in ("scene.json", "metrics.json"):
        assert sha256(bus / name) == sha256(local / name), name
    workers = {record["result"]["worker"] for record in json.loads((bus / "manifest.json").read_text())["steps"]}
    assert all(worker and ":" in worker for worker in workers)  # host:pid of the pool, not this process
