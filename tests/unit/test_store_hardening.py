"""Store hardening: no path leaves its folder, objects are immutable and checked, disk full is retryable."""

from __future__ import annotations

import errno
import json
import os
import stat
from pathlib import Path

import numpy as np
import pytest

from roomflow.core.contracts.artifact import ArtifactRef, MediaType
from roomflow.core.contracts.job import StageJob
from roomflow.core.contracts.loading import parse_model
from roomflow.core.errors import InputError
from roomflow.core.execute import execute_job
from roomflow.core.formats.cloud import make_cloud, save_cloud
from roomflow.core.store.base import CorruptObject, StoreWriteError
from roomflow.core.store.folder import FolderStore


def _hostile_tree(store: FolderStore, member_path: str) -> ArtifactRef:
    """A TREE artifact whose manifest names member_path (as a hostile client could store one)."""
    member = store.put_bytes(b"payload", name="escaped.txt")
    manifest = {"kind": "tree", "members": {"ok.txt": member.model_dump(mode="json"),
                                            member_path: member.model_dump(mode="json")}}
    return store.put_bytes(json.dumps(manifest).encode(), media_type=MediaType.TREE, name="tree")


@pytest.mark.parametrize("member_path", ["../escaped.txt", "a/../../escaped.txt", "a/../../../x",
                                         "ABSOLUTE", "a\\..\\..\\x", "", "./"])
def test_tree_member_outside_the_destination_is_refused_before_a_byte_is_written(tmp_path, member_path):
    absolute = tmp_path / "absolute-escape.txt"
    member_path = str(absolute) if member_path == "ABSOLUTE" else member_path
    store = FolderStore(tmp_path / "store")
    tree = _hostile_tree(store, member_path)
    destination = tmp_path / "out" / "dest"
    with pytest.raises(InputError, match="member"):
        store.materialize(tree, destination)
    assert not (tmp_path / "out" / "escaped.txt").exists() and not (tmp_path / "escaped.txt").exists()
    assert not absolute.exists()
    assert not destination.exists()  # refused before anything, the safe member included


def test_tree_member_through_a_symlink_in_the_destination_is_refused(tmp_path):
    store = FolderStore(tmp_path / "store")
    outside = tmp_path / "outside"
    outside.mkdir()
    destination = tmp_path / "dest"
    destination.mkdir()
    (destination / "link").symlink_to(outside)
    tree = _hostile_tree(store, "link/escaped.txt")
    with pytest.raises(InputError, match="symbolic link"):
        store.materialize(tree, destination)
    assert list(outside.iterdir()) == []


def test_artifact_name_and_job_input_name_cannot_be_paths():
    ref = {"uri": "file:///x", "sha256": "a" * 64, "size": 1}
    for name in ("../../victim.txt", "/etc/victim", "a/b", "..", "x\\y", ""):
        with pytest.raises(InputError, match="name"):
            parse_model(ArtifactRef, {**ref, "name": name}, "ref")
        with pytest.raises(InputError, match="input name"):
            parse_model(StageJob, {"job_id": "j", "run_id": "r", "stage": "voxeldown", "inputs": {name: ref}}, "job")


def test_a_job_naming_a_file_elsewhere_does_not_touch_it(tmp_path):
    """A job built without validation (model_construct) still cannot write outside its work dir."""
    store = FolderStore(tmp_path / "store")
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    stored = store.put_bytes(b"attacker bytes", name="x")
    hostile = ArtifactRef.model_construct(**{**stored.model_dump(), "name": str(victim)})
    job = StageJob.model_construct(job_id="j", run_id="r", stage="voxeldown", inputs={"cloud": hostile},
                                   params={})
    result = execute_job(job, store, work_root=tmp_path / "work")
    assert not result.ok and result.error_kind == "input" and "absolute" in result.error
    assert victim.read_text() == "precious" and victim.stat().st_nlink == 1


@pytest.mark.parametrize("name", ["../../escaped.json", "/tmp/escaped.json", "cache/../../x", ""])
def test_record_names_stay_inside_the_store(tmp_path, name):
    store = FolderStore(tmp_path / "deep" / "store")
    with pytest.raises(InputError, match="record name"):
        store.put_record(name, b"{}")
    with pytest.raises(InputError, match="record name"):
        store.get_record(name)
    assert not (tmp_path / "escaped.json").exists() and not (tmp_path / "deep" / "escaped.json").exists()
    if name:
        with pytest.raises(InputError, match="record prefix"):
            store.list_records(name)


def _cloud_file(path: Path) -> Path:
    rng = np.random.default_rng(3)
    return save_cloud(path, make_cloud(rng.uniform(0, 3, (2000, 3)).astype(np.float32)))


def test_objects_are_read_only_and_materialised_outputs_are_independent_copies(tmp_path):
    store = FolderStore(tmp_path / "store")
    ref = store.put_bytes(b'{"name": "room"}', name="scene.json")
    object_path = store.root / "objects" / ref.sha256[:2] / ref.sha256
    assert stat.S_IMODE(object_path.stat().st_mode) == 0o444
    out = store.materialize(ref, tmp_path / "OUT" / "scene.json")
    assert out.stat().st_ino != object_path.stat().st_ino and out.stat().st_nlink == 1
    with open(out, "r+b") as handle:  # edit in place, as an editor (or root, ignoring 0444) would
        handle.write(b'{"name": "EDIT"}')
    assert store.get_bytes(ref) == b'{"name": "room"}'


def test_an_edited_output_never_comes_back_from_the_cache(tmp_path):
    store = FolderStore(tmp_path / "store")
    cloud = store.put_file(_cloud_file(tmp_path / "cloud.npy"))
    job = StageJob(job_id="j1", run_id="r", stage="voxeldown", inputs={"cloud": cloud}, params={"voxel_m": 0.5})
    first = execute_job(job, store, work_root=tmp_path / "work")
    assert first.ok
    out = store.materialize(first.outputs["cloud"], tmp_path / "OUT" / "cloud.npy")
    original = out.read_bytes()
    with open(out, "r+b") as handle:
        handle.seek(len(original) - 4)
        handle.write(b"\xff\xff\xff\xff")
    second = execute_job(job.model_copy(update={"job_id": "j2"}), store, work_root=tmp_path / "work")
    assert second.ok and second.cached
    assert store.materialize(second.outputs["cloud"], tmp_path / "again.npy").read_bytes() == original


def test_a_corrupt_object_is_quarantined_not_served_and_the_stage_reruns(tmp_path):
    store = FolderStore(tmp_path / "store")
    cloud = store.put_file(_cloud_file(tmp_path / "cloud.npy"))
    job = StageJob(job_id="j1", run_id="r", stage="voxeldown", inputs={"cloud": cloud}, params={"voxel_m": 0.5})
    first = execute_job(job, store, work_root=tmp_path / "work")
    output = first.outputs["cloud"]
    object_path = store.root / "objects" / output.sha256[:2] / output.sha256
    good = object_path.read_bytes()
    os.chmod(object_path, 0o644)
    object_path.write_bytes(good[:-4] + b"\x00\x00\x80\x7f")  # damaged on disk

    with pytest.raises(CorruptObject, match="was modified"):
        store.materialize(output, tmp_path / "x.npy")
    assert not (tmp_path / "x.npy").exists() and not list(tmp_path.glob(".x.npy*"))
    assert not object_path.exists() and len(list((store.root / "quarantine").iterdir())) == 1

    object_path.parent.mkdir(parents=True, exist_ok=True)  # damaged again, then asked for from the cache
    object_path.write_bytes(good[:-1] + b"!")
    second = execute_job(job.model_copy(update={"job_id": "j2"}), store, work_root=tmp_path / "work")
    assert second.ok and not second.cached  # not served: the stage ran again
    assert store.materialize(second.outputs["cloud"], tmp_path / "y.npy").read_bytes() == good
    assert len(list((store.root / "quarantine").iterdir())) == 2


def _disk_full(*_args, **_kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


def test_disk_full_while_storing_is_retryable_and_leaves_no_part_file(tmp_path, monkeypatch):
    store = FolderStore(tmp_path / "store")
    cloud = store.put_file(_cloud_file(tmp_path / "cloud.npy"))
    job = StageJob(job_id="j1", run_id="r", stage="voxeldown", inputs={"cloud": cloud}, params={"voxel_m": 0.5})
    monkeypatch.setattr(os, "fsync", _disk_full)
    result = execute_job(job, store, work_root=tmp_path / "work")
    assert not result.ok and result.error_kind == "transient" and "no space left" in result.error
    assert list((store.root / "tmp").iterdir()) == []


def test_disk_full_while_materialising_leaves_no_part_file(tmp_path, monkeypatch):
    store = FolderStore(tmp_path / "store")
    ref = store.put_bytes(b"x" * 10_000, name="blob.bin")
    real_open = open

    class FullFile:
        def __init__(self, handle):
            self.handle = handle

        def write(self, _data):
            _disk_full()

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.handle.close()

    def full_open(path, mode="r", *args, **kwargs):
        handle = real_open(path, mode, *args, **kwargs)
        return FullFile(handle) if "w" in mode and str(path).endswith(".part") else handle

    monkeypatch.setattr("builtins.open", full_open)
    with pytest.raises(StoreWriteError, match="no space left"):
        store.materialize(ref, tmp_path / "out" / "blob.bin")
    monkeypatch.undo()
    assert list((tmp_path / "out").iterdir()) == []


def test_a_stage_that_fills_the_disk_is_retried_not_dead_lettered(tmp_path):
    from roomflow.core.params import StageParams
    from roomflow.core.stages import stage

    class NoParams(StageParams):
        pass

    @stage("test-fills-disk", version="1", params=NoParams, inputs={}, outputs={"x": "nothing"})
    def fills_disk(ctx, params):
        _disk_full()

    result = execute_job(StageJob(job_id="j", run_id="r", stage="test-fills-disk"), FolderStore(tmp_path / "s"),
                         work_root=tmp_path / "work")
    assert result.error_kind == "transient" and "no space left" in result.error
