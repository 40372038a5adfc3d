"""Session fixtures: one nats-server and one nanio S3 server for all integration tests."""

from __future__ import annotations

import os
import sys
import uuid
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

import servers  # noqa: E402


@pytest.fixture(scope="session")
def server_root(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("servers")


@pytest.fixture(scope="session")
def nats_server(server_root):
    process = servers.start_nats(server_root)
    yield process
    process.stop()


@pytest.fixture(scope="session")
def s3_server(server_root):
    process = servers.start_nanio(server_root)
    yield process
    process.stop()


@pytest.fixture(scope="session", autouse=False)
def s3_credentials():
    saved = {key: os.environ.get(key) for key in servers.s3_env()}
    os.environ.update(servers.s3_env())
    yield servers.s3_env()
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


@pytest.fixture()
def s3_store_url(s3_server, s3_credentials) -> str:
    """A fresh bucket per test, as a roomflow store URL."""
    bucket = f"rf-{uuid.uuid4().hex[:12]}"
    servers.make_bucket(s3_server.extra["endpoint"], bucket)
    return f"s3+http://{s3_server.extra['endpoint']}/{bucket}"


@pytest.fixture()
def own_nats(tmp_path):
    """A nats-server of this test alone (fresh streams, consumers and KV buckets)."""
    process = servers.start_nats(tmp_path / "own-nats")
    yield process
    process.stop()
