"""The toy plugin stage served by a real bus worker (nats-server + S3): entry points reach workers too."""

from __future__ import annotations

import json

import numpy as np
import pytest

import servers
from roomflow.core.bus.client import BusExecutor
from roomflow.core.formats.cloud import make_cloud, save_cloud
from roomflow.core.runner import PipelineSpec, run_pipeline
from roomflow.core.store import open_store
from roomflow.testing.plugins import install_toy_plugin

pytestmark = pytest.mark.integration


def test_a_worker_serves_the_plugin_stage(nats_server, s3_store_url, tmp_path, monkeypatch):
    site = install_toy_plugin(tmp_path / "toy")
    monkeypatch.setenv("PYTHONPATH", str(site))  # the worker subprocess inherits it
    worker = servers.start_worker("toycount", nats_server.extra["url"], s3_store_url, tmp_path)
    try:
        store = open_store(s3_store_url)
        cloud = tmp_path / "cloud.npy"
        z = np.linspace(0.0, 3.0, 31, dtype=np.float32)
        save_cloud(cloud, make_cloud(np.stack([z * 0, z * 0, z], axis=1), np.zeros((31, 3), np.uint8)))
        spec = PipelineSpec.model_validate({"steps": [
            {"id": "count", "stage": "toycount", "inputs": {"cloud": "@cloud"}, "params": {"min_height_m": 2.0}}]})
        with BusExecutor(nats_server.extra["url"], timeout_s=60) as executor:
            manifest = run_pipeline(spec, store, given={"cloud": store.put_file(cloud)}, executor=executor)
        result = manifest.result("count")
        assert result.ok and result.worker and result.figures["above"] == 10
        counted = json.loads(store.get_bytes(manifest.output("count", "count")))
        assert counted == {"above": 10, "points": 31}
        metrics = servers.scrape(worker.extra["metrics_port"])
        assert metrics['roomflow_jobs_done_total{stage="toycount"}'] == 1
    finally:
        worker.stop()
