"""What a run folder gives the editor: scene.json, the dense cloud named by the manifest, the store, CFD params."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from roomflow.core.contracts.loading import dump_model
from roomflow.core.errors import InputError
from roomflow.core.formats.cloud import open_cloud, save_cloud
from roomflow.core.store.folder import FolderStore
from roomflow.editor.sample import sample_cloud, sample_scene
from roomflow.editor.source import resolve_source


def save_and_count(path: Path, cloud):
    save_cloud(path, cloud)
    return cloud


def test_run_folder_cloud_and_cfd_params_come_from_the_manifest(tmp_path: Path) -> None:
    scene = sample_scene()
    dump_model(scene, tmp_path / "scene.json")
    store = FolderStore(tmp_path / "store")
    points = len(save_and_count(tmp_path / "dense.npy", sample_cloud(scene, 5_000)))
    cloud_ref = store.put_file(tmp_path / "dense.npy")
    (tmp_path / "dense.npy").unlink()
    manifest = {"steps": [
        {"step": "nerf", "stage": "nerf", "job": {"params": {"backend": "stereo"}},
         "result": {"outputs": {"cloud": cloud_ref.model_dump(mode="json")}}},
        {"step": "mesh-empty", "stage": "mesh", "job": {"params": {"preset": "coarse", "configuration": "empty"}}},
        {"step": "solve-empty", "stage": "solve", "job": {"params": {"iterations": 300}}},
    ]}
    (tmp_path / "manifest.json").write_text(json.dumps(manifest))
    source = resolve_source(tmp_path)
    assert source.scene_path == (tmp_path / "scene.json").resolve()
    assert len(open_cloud(source.cloud_path)) == points
    assert source.cfd.mesh == {"preset": "coarse"} and source.cfd.solve == {"iterations": 300}
    assert source.store_url == str(tmp_path / "store")
    explicit = resolve_source(tmp_path / "scene.json")
    assert explicit.cloud_path is None and explicit.store_url == str(tmp_path / ".roomflow-store")


def test_bad_targets_name_the_path(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="has no scene.json"):
        resolve_source(tmp_path)
    with pytest.raises(InputError, match="does not exist"):
        resolve_source(tmp_path / "nope.json")
    dump_model(sample_scene(), tmp_path / "scene.json")
    with pytest.raises(InputError, match="--cloud"):
        resolve_source(tmp_path / "scene.json", cloud=tmp_path / "missing.npy")
