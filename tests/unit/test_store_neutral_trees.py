"""A tree's hash names its contents only: two stores (other roots, other URI schemes) agree on it."""

from __future__ import annotations

from pathlib import Path

from roomflow.core.store.folder import FolderStore


def test_tree_hash_is_store_neutral(tmp_path: Path) -> None:
    folder = tmp_path / "capture"
    (folder / "frames").mkdir(parents=True)
    (folder / "frames" / "f0.jpg").write_bytes(b"jpeg bytes")
    (folder / "capture.json").write_text("{}")
    first, second = FolderStore(tmp_path / "one"), FolderStore(tmp_path / "elsewhere" / "two")
    a, b = first.put_tree(folder), second.put_tree(folder)
    assert a.sha256 == b.sha256 and a.uri != b.uri
    # members read back point into the reading store
    members = second.tree_members(a)
    assert members["frames/f0.jpg"].uri.startswith(second.url)
    assert second.get_bytes(members["frames/f0.jpg"]) == b"jpeg bytes"
