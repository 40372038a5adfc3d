"""A hostile or unlucky job on the bus: path escapes are dead-lettered as input before a byte is written,
disk full is retried, a wrong-stage job is logged; credentials never reach a log line."""

from __future__ import annotations

import asyncio
import errno
import json
import logging
import os
from types import SimpleNamespace

import numpy as np
import pytest

from roomflow.core.bus.worker import Worker, WorkerConfig
from roomflow.core.contracts.artifact import MediaType
from roomflow.core.formats.cloud import make_cloud, save_cloud
from roomflow.core.redact import mask_url, redact
from roomflow.core.store.folder import FolderStore


class Message:
    def __init__(self, data: bytes, log: list) -> None:
        self.data, self.metadata, self.log = data, SimpleNamespace(num_delivered=1), log

    async def ack(self):
        self.log.append(("ack",))

    async def nak(self, delay=None):
        self.log.append(("nak", delay))

    async def term(self):
        self.log.append(("term",))

    async def in_progress(self):
        pass


class JetStream:
    def __init__(self, log: list) -> None:
        self.log = log

    async def publish(self, subject, payload, stream=None, headers=None):
        self.log.append(("publish", subject, json.loads(payload)))


class Core:
    async def publish(self, subject, payload):
        pass


@pytest.fixture()
def bus(tmp_path):
    store = FolderStore(tmp_path / "store")
    xyz = np.random.default_rng(0).uniform(0, 3, (2000, 3)).astype(np.float32)
    cloud = store.put_file(save_cloud(tmp_path / "cloud.npy", make_cloud(xyz)))
    log: list = []
    config = WorkerConfig(stage="voxeldown", store_url=str(store.root), work_root=tmp_path / "work",
                          heartbeat_s=0.05, ack_wait_s=5, max_deliver=3)
    worker = Worker(config, store=store)
    worker.js, worker.nc = JetStream(log), Core()

    def handle(document: dict) -> list:
        asyncio.run(worker.handle(Message(json.dumps(document).encode(), log)))
        return log

    return store, cloud, handle


def _dead(log: list) -> dict:
    return next(entry[2] for entry in log if entry[0] == "publish" and entry[1].startswith("roomflow.dead."))


@pytest.mark.parametrize("field,value", [("input", "../../victim.txt"), ("name", "../../victim.txt"),
                                         ("name", "VICTIM")])
def test_a_job_naming_a_file_outside_the_work_dir_is_dead_lettered_as_input(bus, tmp_path, field, value):
    store, cloud, handle = bus
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    value = str(victim) if value == "VICTIM" else value
    ref = cloud.model_dump(mode="json") | ({"name": value} if field == "name" else {})
    document = {"job_id": "j1", "run_id": "r1", "stage": "voxeldown",
                "inputs": {value if field == "input" else "cloud": ref}, "params": {}}
    log = handle(document)
    letter = _dead(log)
    assert letter["reason"] == "invalid-message" and "name" in letter["error"]
    assert log[-1] == ("term",)
    assert victim.read_text() == "precious" and victim.stat().st_nlink == 1
    assert not (tmp_path / "work").exists() or not any((tmp_path / "work").rglob("victim.txt"))


def test_a_tree_input_with_an_escaping_member_is_dead_lettered_as_input(bus, tmp_path):
    store, cloud, handle = bus
    manifest = {"kind": "tree", "members": {"../../../escaped.npy": cloud.model_dump(mode="json")}}
    tree = store.put_bytes(json.dumps(manifest).encode(), media_type=MediaType.TREE, name="cloud")
    log = handle({"job_id": "j2", "run_id": "r1", "stage": "voxeldown",
                  "inputs": {"cloud": tree.model_dump(mode="json")}, "params": {}})
    letter = _dead(log)
    assert letter["reason"] == "input" and "contains '..'" in letter["error"]
    assert not list(tmp_path.rglob("escaped.npy"))


def test_disk_full_in_the_store_is_retried_not_dead_lettered(bus, monkeypatch):
    store, cloud, handle = bus

    def full(_fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    log = handle({"job_id": "j3", "run_id": "r1", "stage": "voxeldown",
                  "inputs": {"cloud": cloud.model_dump(mode="json")}, "params": {"voxel_m": 0.5}})
    assert [entry[0] for entry in log] == ["nak"] and log[0][1] > 0
    assert list((store.root / "tmp").iterdir()) == []


def test_a_wrong_stage_job_is_logged(bus, caplog):
    store, cloud, handle = bus
    with caplog.at_level(logging.ERROR, logger="roomflow.core.bus.worker"):
        handle({"job_id": "j4", "run_id": "r1", "stage": "cloudstats", "inputs": {}, "params": {}})
    assert "wrong-stage" in caplog.text and "j4" in caplog.text


def test_masking():
    assert mask_url("nats://alice:s3cret@nats:4222") == "nats://alice:***@nats:4222"
    assert mask_url("connect to tls://tok3n@host failed") == "connect to tls://***@host failed"
    assert mask_url("nats://nats:4222") == "nats://nats:4222"
    assert redact("auth s3cret-pw failed for nats://bob:s3cret-pw@h", "s3cret-pw") == \
        "auth *** failed for nats://bob:***@h"


def test_waiting_for_nats_warns_once_not_every_attempt(tmp_path, caplog):
    """nats-py reports each failed attempt; the worker says so once per WARN_EVERY_S (15 s), then one error."""
    import socket

    from roomflow.core.errors import RoomflowError

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    config = WorkerConfig(stage="voxeldown", nats_url=f"nats://bob:pw-123@127.0.0.1:{port}",
                          store_url=str(tmp_path / "s"), connect_wait_s=3.0)
    with caplog.at_level(logging.WARNING, logger="roomflow.core.bus.worker"):
        with pytest.raises(RoomflowError, match=r"nats://bob:\*\*\*@127\.0\.0\.1:\d+ within 3 s") as caught:
            asyncio.run(Worker(config).run())
    warnings = [record for record in caplog.records if record.levelno == logging.WARNING]
    assert len(warnings) <= 1 and "pw-123" not in caplog.text + str(caught.value)
