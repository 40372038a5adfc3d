"""Folder store: content addressing, atomic writes, trees, streaming, clear errors."""

from __future__ import annotations

import errno
import hashlib
import os
from pathlib import Path

import pytest

from roomflow.core.contracts.artifact import ArtifactRef, MediaType
from roomflow.core.errors import NotFoundError
from roomflow.core.store import open_store
from roomflow.core.store.base import StoreWriteError
from roomflow.core.store.folder import FolderStore


def test_put_is_content_addressed_and_idempotent(tmp_path: Path) -> None:
    store = open_store(tmp_path / "store")
    source = tmp_path / "a.txt"
    source.write_bytes(b"hello room")
    first, second = store.put_file(source), store.put_file(source)
    assert first.sha256 == hashlib.sha256(b"hello room").hexdigest() == second.sha256
    assert first.size == 10 and first.media_type == MediaType.TEXT
    assert store.list_objects() == [first.sha256]
    assert store.get_bytes(first) == b"hello room"


def test_tree_round_trip(tmp_path: Path) -> None:
    folder = tmp_path / "capture"
    (folder / "frames").mkdir(parents=True)
    (folder / "frames" / "f0.jpg").write_bytes(b"\xff\xd8 frame")
    (folder / "capture.json").write_text("{}")
    store = FolderStore(tmp_path / "store")
    tree = store.put_tree(folder)
    assert tree.is_tree and tree.size == len(b"\xff\xd8 frame") + 2
    assert set(store.tree_members(tree)) == {"frames/f0.jpg", "capture.json"}
    out = store.materialize(tree, tmp_path / "copy")
    assert (out / "frames" / "f0.jpg").read_bytes() == b"\xff\xd8 frame"
    assert store.put_tree(folder).sha256 == tree.sha256  # same content, same manifest


def test_large_file_is_streamed_not_read_whole(tmp_path: Path, monkeypatch) -> None:
    """A 40 MB file goes in with reads of at most 8 MiB each."""
    big = tmp_path / "big.bin"
    with open(big, "wb") as handle:
        for index in range(40):
            handle.write(os.urandom(1024 * 1024))
    largest_read = 0
    real_open = open

    class Spy:
        def __init__(self, handle):
            self.handle = handle

        def read(self, size=-1):
            nonlocal largest_read
            data = self.handle.read(size)
            largest_read = max(largest_read, len(data))
            return data

        def __getattr__(self, name):
            return getattr(self.handle, name)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.handle.close()

    def spying_open(path, mode="r", *args, **kwargs):
        handle = real_open(path, mode, *args, **kwargs)
        return Spy(handle) if "r" in mode and "b" in mode and str(path) == str(big) else handle

    import builtins
    monkeypatch.setattr(builtins, "open", spying_open)
    store = FolderStore(tmp_path / "store")
    ref = store.put_file(big)
    monkeypatch.undo()
    assert ref.size == 40 * 1024 * 1024
    assert 0 < largest_read <= 8 * 1024 * 1024
    assert hashlib.sha256(big.read_bytes()).hexdigest() == ref.sha256


def test_missing_object_is_a_clear_error(tmp_path: Path) -> None:
    store = FolderStore(tmp_path / "store")
    ghost = ArtifactRef(uri="file:///nowhere", sha256="0" * 64, size=1)
    with pytest.raises(NotFoundError, match="no object objects/00/"):
        store.materialize(ghost, tmp_path / "x")
    assert not (tmp_path / "x").exists()


def test_no_partial_objects_after_a_failed_copy(tmp_path: Path, monkeypatch) -> None:
    store = FolderStore(tmp_path / "store")
    source = tmp_path / "f.bin"
    source.write_bytes(b"x" * 1000)

    def failing_fsync(_):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", failing_fsync)
    with pytest.raises(StoreWriteError, match="no space left"):
        store.put_file(source)
    assert store.list_objects() == []
    assert list((store.root / "tmp").iterdir()) == []  # no .part left behind


def test_records(tmp_path: Path) -> None:
    store = FolderStore(tmp_path / "store")
    assert store.get_record("cache/none.json") is None
    store.put_record("cache/k.json", b"{}")
    assert store.get_record("cache/k.json") == b"{}"
    assert store.list_records("cache/") == ["cache/k.json"]
