"""S3Store against nanio, a real S3-compatible server on 127.0.0.1 that checks credentials."""

from __future__ import annotations

import hashlib
import os
import tracemalloc

import pytest

import servers
from roomflow.core.errors import NotFoundError, StoreError
from roomflow.core.store import open_store
from roomflow.core.store.s3 import S3Store

pytestmark = pytest.mark.integration

LARGE_BYTES = 64 * 1024 * 1024


def test_round_trip_bytes_files_trees_and_records(s3_store_url, tmp_path):
    store = open_store(s3_store_url)
    ref = store.put_bytes(b"roomflow bytes", name="note.txt")
    assert ref.sha256 == hashlib.sha256(b"roomflow bytes").hexdigest()
    assert ref.uri.startswith(f"s3://{s3_store_url.rsplit('/', 1)[-1]}/objects/")
    assert store.exists(ref) and store.get_bytes(ref) == b"roomflow bytes"
    assert store.put_bytes(b"roomflow bytes").sha256 == ref.sha256  # same bytes, same object
    assert len(store.list_objects()) == 1

    folder = tmp_path / "tree"
    (folder / "sub").mkdir(parents=True)
    (folder / "a.txt").write_text("alpha")
    (folder / "sub" / "b.txt").write_text("beta")
    tree = store.put_tree(folder)
    copy = store.materialize(tree, tmp_path / "copy")
    assert (copy / "a.txt").read_text() == "alpha" and (copy / "sub" / "b.txt").read_text() == "beta"

    store.put_record("cache/x.json", b'{"k": 1}')
    assert store.get_record("cache/x.json") == b'{"k": 1}'
    assert store.list_records("cache/") == ["cache/x.json"]
    assert store.get_record("cache/absent.json") is None


def test_large_file_streams_both_ways_in_bounded_memory(s3_store_url, tmp_path):
    """A 64 MB file goes up and comes back without being held whole in memory."""
    store = open_store(s3_store_url)
    path = tmp_path / "large.bin"
    digest = hashlib.sha256()
    with open(path, "wb") as handle:
        for index in range(LARGE_BYTES // (1 << 20)):
            block = os.urandom(1 << 20)
            digest.update(block)
            handle.write(block)
    tracemalloc.start()
    try:
        ref = store.put_file(path)
        copy = store.materialize(ref, tmp_path / "back" / "large.bin")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert ref.size == LARGE_BYTES and ref.sha256 == digest.hexdigest()
    assert copy.stat().st_size == LARGE_BYTES
    assert hashlib.sha256(copy.read_bytes()).hexdigest() == digest.hexdigest()
    assert peak < 0.75 * LARGE_BYTES, f"peak Python allocation {peak / 2**20:.1f} MiB for a 64 MiB file"


def test_missing_object_raises_not_found(s3_store_url):
    store = open_store(s3_store_url)
    ref = store.put_bytes(b"present")
    absent = ref.model_copy(update={"sha256": "0" * 64})
    assert not store.exists(absent)
    with pytest.raises(NotFoundError, match="has no object objects/00/"):
        store.get_bytes(absent)


def test_missing_bucket_names_the_bucket(s3_server, s3_credentials):
    with pytest.raises(StoreError, match="bucket 'no-such-bucket' does not exist") as raised:
        open_store(f"s3+http://{s3_server.extra['endpoint']}/no-such-bucket")
    assert "create the bucket 'no-such-bucket'" in raised.value.hint


@pytest.mark.parametrize("access_key,secret_key", [
    (servers.ACCESS_KEY, "wrong-secret-key"),
    ("unknown-access-key", servers.SECRET_KEY),
])
def test_bad_credentials_name_the_credentials(s3_store_url, access_key, secret_key):
    endpoint, bucket = s3_store_url.removeprefix("s3+http://").split("/", 1)
    with pytest.raises(StoreError, match="refused the credentials") as raised:
        S3Store(endpoint, bucket, access_key=access_key, secret_key=secret_key)
    assert "ROOMFLOW_S3_ACCESS_KEY" in raised.value.hint


def test_unreachable_endpoint_is_a_store_error(s3_credentials):
    port = servers.free_port()
    with pytest.raises(StoreError, match=f"127.0.0.1:{port}"):
        S3Store(f"127.0.0.1:{port}", "some-bucket", access_key="a", secret_key="b")
