"""The worker's per-message decisions (ack / nak with backoff / dead-letter + term), with a fake bus.

The real stage (voxeldown) runs on a folder store; only the NATS message and JetStream publish
are stand-ins that record what the worker did, in order.
"""

from __future__ import annotations

import asyncio
import json
from types import SimpleNamespace

import numpy as np
import pytest

from roomflow.core.bus.subjects import dead_subject, progress_subject, result_subject
from roomflow.core.bus.worker import Worker, WorkerConfig, backoff_delay
from roomflow.core.contracts.job import StageJob, StageResult
from roomflow.core.errors import StoreError
from roomflow.core.formats.cloud import make_cloud, save_cloud
from roomflow.core.store.folder import FolderStore


class FakeMessage:
    def __init__(self, data: bytes, deliveries: int, log: list) -> None:
        self.data, self.metadata, self.log = data, SimpleNamespace(num_delivered=deliveries), log

    async def ack(self) -> None:
        self.log.append(("ack",))

    async def nak(self, delay: float | None = None) -> None:
        self.log.append(("nak", delay))

    async def term(self) -> None:
        self.log.append(("term",))

    async def in_progress(self) -> None:
        self.log.append(("in_progress",))


class FakeJetStream:
    def __init__(self, log: list) -> None:
        self.log = log

    async def publish(self, subject: str, payload: bytes, stream: str | None = None, headers: dict | None = None):
        self.log.append(("publish", subject, json.loads(payload), headers))


class FakeCore:
    def __init__(self) -> None:
        self.published: list[tuple[str, dict]] = []

    async def publish(self, subject: str, payload: bytes) -> None:
        self.published.append((subject, json.loads(payload)))


@pytest.fixture()
def setup(tmp_path):
    store = FolderStore(tmp_path / "store")
    rng = np.random.default_rng(0)
    path = tmp_path / "cloud.npy"
    save_cloud(path, make_cloud((rng.random((20_000, 3)) * 4).astype(np.float32),
                                rng.integers(0, 255, (20_000, 3), dtype=np.uint8)))
    cloud = store.put_file(path)
    log: list = []

    def make(**overrides) -> Worker:
        config = WorkerConfig(stage="voxeldown", store_url=str(tmp_path / "store"), work_root=tmp_path / "work",
                              heartbeat_s=0.05, ack_wait_s=5, max_deliver=3, **overrides)
        worker = Worker(config, store=store)
        worker.js, worker.nc = FakeJetStream(log), FakeCore()
        return worker

    return make, cloud, log


def _job(cloud, **params) -> StageJob:
    return StageJob(job_id="j1", run_id="r1", stage="voxeldown", inputs={"cloud": cloud}, params=params)


def _kinds(log: list) -> list[str]:
    return [entry[0] if entry[0] != "publish" else f"publish:{entry[1]}" for entry in log if entry[0] != "in_progress"]


def test_ok_publishes_the_result_then_acks_with_heartbeats_meanwhile(setup):
    make, cloud, log = setup
    worker = make()

    async def handle_and_let_progress_publish() -> None:
        await worker.handle(FakeMessage(_job(cloud, passes=20, voxel_m=0.01).model_dump_json().encode(), 1, log))
        await asyncio.sleep(0.05)  # progress publishes are scheduled on the loop from the job thread

    asyncio.run(handle_and_let_progress_publish())
    assert _kinds(log) == [f"publish:{result_subject('r1')}", "ack"]
    published = log[[e[0] for e in log].index("publish")]
    assert published[2]["ok"] and published[2]["outputs"]["cloud"]["sha256"]
    assert published[3] == {"Nats-Msg-Id": "result-j1"}
    assert ("in_progress",) in log, "heartbeats while the job ran"
    assert worker.metrics.done.labels("voxeldown")._value.get() == 1
    progress = [update for subject, update in worker.nc.published if subject == progress_subject("r1", "j1")]
    assert progress and progress[-1]["fraction"] == 1.0 and progress[-1]["message"] == "passes 20/20"


def test_input_error_is_dead_lettered_with_a_failed_result_and_termed(setup):
    make, cloud, log = setup
    job = StageJob(job_id="j1", run_id="r1", stage="voxeldown", inputs={})  # missing input 'cloud'
    asyncio.run(make().handle(FakeMessage(job.model_dump_json().encode(), 1, log)))
    assert _kinds(log) == [f"publish:{dead_subject('voxeldown')}", f"publish:{result_subject('r1')}", "term"]
    letter, result = log[0][2], log[1][2]
    assert letter["reason"] == "input" and "missing input" in letter["error"] and letter["job_id"] == "j1"
    assert not result["ok"] and result["error_kind"] == "input"


def test_transient_failure_naks_with_growing_delay_then_dead_letters_at_max_deliver(setup):
    make, cloud, log = setup
    worker = make(backoff_s=4.0)
    worker._execute = lambda job: StageResult(job_id=job.job_id, run_id=job.run_id, stage=job.stage, ok=False,
                                             error="store busy", error_kind="transient")
    data = _job(cloud).model_dump_json().encode()
    for deliveries in (1, 2):
        asyncio.run(worker.handle(FakeMessage(data, deliveries, log)))
    assert [entry for entry in log if entry[0] == "nak"] == [("nak", 4.0), ("nak", 8.0)]
    log.clear()
    asyncio.run(worker.handle(FakeMessage(data, 3, log)))  # the last allowed delivery
    assert _kinds(log) == [f"publish:{dead_subject('voxeldown')}", f"publish:{result_subject('r1')}", "term"]
    assert log[0][2]["reason"] == "retries-exhausted"
    assert worker.metrics.redelivered.labels("voxeldown")._value.get() == 2


def test_invalid_message_names_the_field_and_is_termed(setup):
    make, _, log = setup
    message = json.dumps({"job_id": "j9", "run_id": "r9", "stage": "voxeldown", "params": [1]}).encode()
    asyncio.run(make().handle(FakeMessage(message, 1, log)))
    assert _kinds(log) == [f"publish:{dead_subject('voxeldown')}", f"publish:{result_subject('r9')}", "term"]
    assert log[0][2]["error"].startswith("job message: params: Input should be")
    assert log[0][2]["reason"] == "invalid-message" and log[1][2]["error_kind"] == "input"


def test_job_for_another_stage_is_not_run(setup):
    make, cloud, log = setup
    job = StageJob(job_id="j1", run_id="r1", stage="cloudstats", inputs={"cloud": cloud})
    asyncio.run(make().handle(FakeMessage(job.model_dump_json().encode(), 1, log)))
    assert log[0][2]["reason"] == "wrong-stage" and _kinds(log)[-1] == "term"


def test_stop_during_a_long_job_naks_it_for_another_worker(setup):
    make, cloud, log = setup
    worker = make(shutdown_grace_s=0.1)

    async def scenario() -> None:
        worker.stopping = asyncio.Event()
        handling = asyncio.create_task(worker.handle(
            FakeMessage(_job(cloud, passes=100, voxel_m=0.005).model_dump_json().encode(), 1, log)))
        await asyncio.sleep(0.2)
        worker.stop()
        await handling

    asyncio.run(scenario())
    assert _kinds(log) == ["nak"] and log[-1] == ("nak", None)


def test_backoff_doubles_and_is_capped():
    assert [backoff_delay(n, 5.0, 60.0) for n in (1, 2, 3, 4, 5)] == [5.0, 10.0, 20.0, 40.0, 60.0]


def test_store_outage_while_fetching_inputs_is_retried_not_dead_lettered(setup, tmp_path):
    make, cloud, log = setup
    worker = make(backoff_s=2.0)

    class FlakyStore(FolderStore):
        def _fetch_key_to(self, key, destination):
            raise StoreError("cannot reach S3 at s3+http://x:9000/b: connection refused")

    worker.store = FlakyStore(tmp_path / "store")
    asyncio.run(worker.handle(FakeMessage(_job(cloud).model_dump_json().encode(), 1, log)))
    assert _kinds(log) == ["nak"] and log[-1] == ("nak", 2.0)
    assert worker.metrics.failed.labels("voxeldown", "transient")._value.get() == 1


def _closed_port() -> int:
    import socket

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_unreachable_nats_is_one_clear_error_and_sigterm_ends_the_wait(tmp_path):
    import time

    from roomflow.core.errors import RoomflowError

    url = f"nats://127.0.0.1:{_closed_port()}"
    config = WorkerConfig(stage="voxeldown", nats_url=url, store_url=str(tmp_path / "s"), connect_wait_s=1.0)
    started = time.monotonic()
    with pytest.raises(RoomflowError, match=f"cannot connect to NATS at {url} within 1 s"):
        asyncio.run(Worker(config).run())
    assert time.monotonic() - started < 5

    async def stopped_while_connecting() -> None:
        worker = Worker(config.model_copy(update={"connect_wait_s": 60.0}))
        asyncio.get_running_loop().call_later(0.3, worker.stop)
        await worker.run()  # returns, no error: it was asked to stop

    started = time.monotonic()
    asyncio.run(stopped_while_connecting())
    assert time.monotonic() - started < 5


def test_bus_executor_with_no_nats_fails_fast_with_the_url():
    import time

    from roomflow.core.bus.client import BusExecutor
    from roomflow.core.errors import RoomflowError

    url = f"nats://127.0.0.1:{_closed_port()}"
    started = time.monotonic()
    with pytest.raises(RoomflowError, match=f"cannot connect to NATS at {url}"):
        BusExecutor(url, connect_wait_s=1.0)
    assert time.monotonic() - started < 5
