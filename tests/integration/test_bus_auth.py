"""NATS with authentication: workers take credentials from the environment, wrong ones stop them with one
line, and no password reaches a log line or an error (``nats://alice:***@host``)."""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

import servers
from roomflow.core.bus.client import BusExecutor
from roomflow.core.contracts.job import StageJob
from roomflow.core.errors import RoomflowError
from roomflow.core.formats.cloud import make_cloud, save_cloud
from roomflow.core.store.folder import FolderStore
from roomflow.testing import k8s

pytestmark = pytest.mark.integration

USER, PASSWORD = "alice", "s3cret-nats-pw"


def _start_nats(root: Path, argv: list[str], env: dict | None = None) -> servers.Process:
    port = servers.free_port()
    process = servers.spawn(f"nats-auth-{port}", [str(servers.BIN / "nats-server"), "-js", "-sd",
                                                  str(root / f"js-{port}"), "-a", "127.0.0.1", "-p", str(port), *argv],
                            root, env)
    servers.wait_until(lambda: servers.port_open(port), 15, "nats-server")
    process.extra["port"] = port
    return process


@pytest.fixture(scope="module")
def auth_nats(tmp_path_factory):
    process = _start_nats(tmp_path_factory.mktemp("nats-auth"), ["--user", USER, "--pass", PASSWORD])
    yield process
    process.stop()


def _worker(url: str, store: Path, root: Path, env: dict, wait_s: float = 20.0) -> subprocess.Popen:
    argv = [str(servers.BIN / "roomflow"), "worker", "cloudstats", "--nats", url, "--store", str(store),
            "--work-dir", str(root / "work"), "--connect-wait", str(wait_s)]
    log = open(root / "worker.log", "wb")
    return subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                            env={**servers.os.environ, **env})


def test_a_worker_with_credentials_from_the_environment_serves_jobs_and_logs_no_secret(auth_nats, tmp_path,
                                                                                      monkeypatch):
    url = f"nats://127.0.0.1:{auth_nats.extra['port']}"
    store = FolderStore(tmp_path / "store")
    xyz = np.random.default_rng(0).uniform(0, 3, (500, 3)).astype(np.float32)
    cloud = store.put_file(save_cloud(tmp_path / "c.npy", make_cloud(xyz)))
    worker = _worker(url, store.root, tmp_path, {"ROOMFLOW_NATS_USER": USER, "ROOMFLOW_NATS_PASSWORD": PASSWORD})
    try:
        servers.wait_until(lambda: "serving stage" in (tmp_path / "worker.log").read_text(), 30, "worker")
        monkeypatch.setenv("ROOMFLOW_NATS_USER", USER)
        monkeypatch.setenv("ROOMFLOW_NATS_PASSWORD", PASSWORD)
        with BusExecutor(url, timeout_s=30) as executor:
            result = executor(StageJob(job_id="auth-1", run_id="auth", stage="cloudstats", inputs={"cloud": cloud}))
        assert result.ok, result.error
    finally:
        servers.Process("worker", worker, tmp_path / "worker.log").stop()
    assert PASSWORD not in (tmp_path / "worker.log").read_text()


def test_a_password_in_the_url_is_masked_in_every_log_line(auth_nats, tmp_path):
    url = f"nats://{USER}:{PASSWORD}@127.0.0.1:{auth_nats.extra['port']}"
    worker = _worker(url, tmp_path / "store", tmp_path, {})
    try:
        servers.wait_until(lambda: "serving stage" in (tmp_path / "worker.log").read_text(), 30, "worker")
    finally:
        servers.Process("worker", worker, tmp_path / "worker.log").stop()
    text = (tmp_path / "worker.log").read_text()
    assert f"nats://{USER}:***@127.0.0.1" in text and PASSWORD not in text


def test_wrong_credentials_stop_the_worker_at_once_with_one_line(auth_nats, tmp_path):
    url = f"nats://127.0.0.1:{auth_nats.extra['port']}"
    started = time.monotonic()
    worker = _worker(url, tmp_path / "store", tmp_path,
                     {"ROOMFLOW_NATS_USER": USER, "ROOMFLOW_NATS_PASSWORD": "wrong-password"}, wait_s=60)
    code = worker.wait(timeout=30)
    text = (tmp_path / "worker.log").read_text()
    assert code == 2 and time.monotonic() - started < 20  # not the 60 s connect wait
    assert "refused the credentials" in text and "ROOMFLOW_NATS_PASSWORD" in text
    assert "Traceback" not in text and "wrong-password" not in text
    assert text.count("error:") == 1


def test_a_client_with_a_wrong_password_in_the_url_gets_one_masked_error(auth_nats):
    url = f"nats://{USER}:not-it-either@127.0.0.1:{auth_nats.extra['port']}"
    with pytest.raises(RoomflowError) as caught:
        BusExecutor(url, connect_wait_s=10)
    assert "refused the credentials" in str(caught.value) and "not-it-either" not in str(caught.value)
    assert f"nats://{USER}:***@" in str(caught.value)


@pytest.mark.parametrize("overlay", k8s.OVERLAYS)
def test_the_k8s_manifests_run_nats_with_the_secret_and_workers_take_it_from_the_environment(tmp_path, overlay):
    documents = k8s.render(overlay)
    secret = next(d for d in documents if d["kind"] == "Secret" and d["metadata"]["name"] == "roomflow-nats-auth")
    assert {"ROOMFLOW_NATS_USER", "ROOMFLOW_NATS_PASSWORD"} <= set(secret["stringData"])
    workers = k8s.worker_pods(documents)
    assert workers
    for name, pod in workers.items():
        container = pod["containers"][0]
        assert {"secretRef": {"name": "roomflow-nats-auth"}} in container["envFrom"], name
        assert not any("PASSWORD" in arg or "--pass" in arg for arg in container.get("args", []))
    nats = next(d for d in documents if d["kind"] == "StatefulSet" and d["metadata"]["name"] == "nats")
    container = nats["spec"]["template"]["spec"]["containers"][0]
    assert {"secretRef": {"name": "roomflow-nats-auth"}} in container["envFrom"]
    config = next(d for d in documents if d["kind"] == "ConfigMap" and d["metadata"]["name"] == "nats-config")
    # the server's own config, as deployed, with the Secret's values in its environment
    conf = tmp_path / "nats.conf"
    conf.write_text(config["data"]["nats.conf"])
    env = {key: str(value) for key, value in secret["stringData"].items()}
    server = _start_nats(tmp_path, ["-c", str(conf)], env)
    try:
        url = f"nats://127.0.0.1:{server.extra['port']}"
        with pytest.raises(RoomflowError, match="refused the credentials"):
            BusExecutor(url, connect_wait_s=10)
        creds = f"nats://{env['ROOMFLOW_NATS_USER']}:{env['ROOMFLOW_NATS_PASSWORD']}@127.0.0.1:{server.extra['port']}"
        BusExecutor(creds, connect_wait_s=10).close()
    finally:
        server.stop()
