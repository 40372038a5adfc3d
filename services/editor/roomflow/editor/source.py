"""What the editor opens: a run folder (scene.json, its dense cloud, its store and CFD settings) or a scene file.

A ``roomflow run`` output folder OUT holds ``scene.json``, ``manifest.json`` and the folder store
``store/``. The manifest names the dense cloud (``nerf.cloud``, a roomflow cloud .npy) and the
parameters the run gave its mesh / solve / metrics steps; the editor simulates with the same
parameters in the same store, so an unchanged configuration is a stage-cache hit. For a bare scene
file the store is ``.roomflow-store`` beside it and the CFD settings are the stage defaults with the
coarse mesh preset.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from pydantic import BaseModel, Field

from roomflow.core.errors import InputError

RUN_CLOUD_OUTPUT = ("nerf", "cloud")


class CfdSettings(BaseModel):
    """Parameters of the per-configuration steps (configuration names are added per job)."""

    mesh: dict[str, Any] = Field(default_factory=lambda: {"preset": "coarse"})
    solve: dict[str, Any] = Field(default_factory=dict)
    metrics: dict[str, Any] = Field(default_factory=dict)


class EditorSource(BaseModel):
    """Resolved paths of what is edited (absolute)."""

    scene_path: Path
    cloud_path: Path | None = None
    store_url: str
    cfd: CfdSettings = Field(default_factory=CfdSettings)
    run_dir: Path | None = None


def _from_manifest(run_dir: Path) -> tuple[Path | None, CfdSettings | None]:
    """The dense cloud (materialised beside the run as a hard link) and the CFD step params of a run."""
    manifest_path = run_dir / "manifest.json"
    if not manifest_path.is_file():
        return None, None
    try:
        manifest = json.loads(manifest_path.read_text())
    except json.JSONDecodeError:
        return None, None
    cloud, settings = None, CfdSettings()
    found = False
    for record in manifest.get("steps", []):
        stage, params = record.get("stage"), dict(record.get("job", {}).get("params", {}))
        if record.get("step") == RUN_CLOUD_OUTPUT[0]:
            ref = record.get("result", {}).get("outputs", {}).get(RUN_CLOUD_OUTPUT[1])
            if ref is not None:
                cloud = _materialise_cloud(run_dir, ref)
        if stage == "mesh":
            params.pop("configuration", None)
            settings.mesh, found = params, True
        elif stage == "solve":
            settings.solve = params
        elif stage == "metrics":
            settings.metrics = params
    return cloud, settings if found else None


def _materialise_cloud(run_dir: Path, ref: dict) -> Path | None:
    from roomflow.core.contracts.artifact import ArtifactRef
    from roomflow.core.store.folder import FolderStore

    store_dir = run_dir / "store"
    if not store_dir.is_dir():
        return None
    store = FolderStore(store_dir)
    artifact = ArtifactRef.model_validate(ref)
    if not store.exists(artifact):
        return None
    target = run_dir / ".editor" / "cloud.npy"
    if not target.exists() or target.stat().st_size != artifact.size:
        store.materialize(artifact, target)
    return target


def resolve_source(target: Path | str, cloud: Path | str | None = None, store: str | None = None) -> EditorSource:
    """An EditorSource for a run folder or a scene.json; InputError naming the path otherwise."""
    target = Path(target).expanduser()
    if target.is_dir():
        scene_path, run_dir = target / "scene.json", target
        if not scene_path.is_file():
            raise InputError(f"{target} has no scene.json",
                             hint="give a `roomflow run` output folder (run at least to --until fit) or a scene.json")
    elif target.is_file():
        scene_path, run_dir = target, None
    else:
        raise InputError(f"{target} does not exist", hint="give a run folder or a scene.json")
    run_cloud, settings = _from_manifest(run_dir) if run_dir is not None else (None, None)
    if cloud is not None:
        cloud_path: Path | None = Path(cloud).expanduser().resolve()
        if not cloud_path.is_file():
            raise InputError(f"--cloud {cloud}: file not found", hint="give a roomflow cloud .npy")
    else:
        cloud_path = run_cloud
    if store is None:
        store = str((run_dir / "store") if run_dir is not None else scene_path.parent / ".roomflow-store")
    return EditorSource(scene_path=scene_path.resolve(), cloud_path=cloud_path, store_url=store,
                        cfd=settings or CfdSettings(), run_dir=run_dir.resolve() if run_dir else None)
