"""S3 store hardening against a real S3 server (nanio): bad URLs in one line with secrets masked, an
unreachable endpoint in one line without retry noise, corrupt objects quarantined, no key escapes."""

from __future__ import annotations

import io
import json
import subprocess

import pytest

import servers
from roomflow.core.contracts.artifact import MediaType
from roomflow.core.errors import InputError, StoreError
from roomflow.core.store import open_store
from roomflow.core.store.base import CorruptObject, object_key

pytestmark = pytest.mark.integration


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(servers.BIN / "roomflow"), *args], capture_output=True, text=True, timeout=120,
                          env={**servers.os.environ, **servers.s3_env()})


@pytest.mark.parametrize("url,words", [
    ("s3+http://AKIAEXAMPLE:wJalrXUtnFEMI-secret@127.0.0.1:9/bucket", "carries credentials"),
    ("s3+http://127.0.0.1:9/Bad_Bucket", "not a valid S3 bucket name"),
    ("s3+http://127.0.0.1:9/ab", "not a valid S3 bucket name"),
    ("s3+http://127.0.0.1:9/bucket/../other", "contains '..'"),
    ("s3+http://127.0.0.1:notaport/bucket", "malformed"),
])
def test_a_bad_store_url_is_one_line_with_the_secret_masked(url, words):
    with pytest.raises(InputError, match=words) as caught:
        open_store(url)
    assert "wJalrXUtnFEMI-secret" not in str(caught.value)
    done = _cli("stage", "samplecloud", "--store", url, "--out", "/tmp/unused-roomflow-out")
    assert done.returncode == 2 and words.split()[0] in done.stderr
    assert "Traceback" not in done.stderr and "wJalrXUtnFEMI-secret" not in done.stderr + done.stdout
    assert len(done.stderr.strip().splitlines()) == 2  # error + fix


def test_an_unreachable_endpoint_is_one_line_without_retry_warnings():
    port = servers.free_port()  # nothing listens there
    done = _cli("stage", "samplecloud", "--store", f"s3+http://127.0.0.1:{port}/roomflow", "--out", "/tmp/unused-o")
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and "cannot reach S3" in lines[0] and "connection refused" in lines[0].lower()
    assert len(lines) == 2 and "Retrying" not in done.stderr and "MaxRetryError" not in done.stderr


def test_a_modified_s3_object_is_quarantined_and_not_served(s3_store_url, tmp_path):
    store = open_store(s3_store_url)
    ref = store.put_bytes(b'{"name": "room"}', name="scene.json")
    store.client.put_object(store.bucket, store._full(object_key(ref.sha256)), io.BytesIO(b'{"name": "EDIT"}'), 16)
    with pytest.raises(CorruptObject, match="was modified"):
        store.materialize(ref, tmp_path / "scene.json")
    assert not (tmp_path / "scene.json").exists() and not store.exists(ref)
    quarantined = [key for key in store._list_keys("quarantine/")]
    assert len(quarantined) == 1 and quarantined[0].startswith(f"quarantine/{ref.sha256}")
    assert isinstance(CorruptObject("x"), StoreError)  # the bus retries it: the producing stage re-runs


def test_s3_tree_members_and_record_names_cannot_escape(s3_store_url, tmp_path):
    store = open_store(s3_store_url)
    member = store.put_bytes(b"payload", name="x.txt")
    manifest = {"kind": "tree", "members": {"../../escaped.txt": member.model_dump(mode="json")}}
    tree = store.put_bytes(json.dumps(manifest).encode(), media_type=MediaType.TREE, name="t")
    with pytest.raises(InputError, match=r"contains '\.\.'"):
        store.materialize(tree, tmp_path / "a" / "b")
    assert not (tmp_path / "escaped.txt").exists() and not (tmp_path / "a").exists()
    with pytest.raises(InputError, match="record name"):
        store.put_record("../outside.json", b"{}")


def test_an_s3_cache_hit_is_checked_without_downloading(s3_store_url, monkeypatch):
    store = open_store(s3_store_url)
    ref = store.put_bytes(b"x" * 1000, name="big.bin")
    monkeypatch.setattr(store, "_open_key", lambda key: pytest.fail("verify downloaded the object"))
    store.verify(ref)  # stat only
    monkeypatch.undo()
    store.client.put_object(store.bucket, store._full(object_key(ref.sha256)), io.BytesIO(b"short"), 5)
    with pytest.raises(CorruptObject, match="size 5 B, not 1000 B"):
        store.verify(ref)
    assert not store.exists(ref)
