"""Contracts: round trips, JSON Schemas in proto/ in sync, load errors that name the field."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from roomflow.core.contracts import (ArtifactRef, CameraSet, MonitorPoint, Occupant, Pose,
                                ProceduralTable, RoomShell, Scene, SceneObject, StageJob, StageResult,
                                Tier, VentPatch, load_model, parse_model)
from roomflow.core.errors import InputError
from roomflow.core.geometry.rig import RigParams, truth_camera_set
from roomflow.core.schemas import schema_documents

REPO = Path(__file__).resolve().parents[2]


def small_scene() -> Scene:
    chair = SceneObject(id="chair-1", category="chair", template_id="chair-four-leg",
                        pose=Pose(position=(1.0, 1.0, 0.0), yaw_deg=30.0), size=(0.5, 0.5, 0.85), fitness=0.7)
    table = SceneObject(id="table-1", category="table",
                        procedural=ProceduralTable(top_length=1.2, top_width=0.6, height=0.75),
                        pose=Pose(position=(2.0, 1.5, 0.0)), size=(1.2, 0.6, 0.75))
    scene = Scene(
        shell=RoomShell(size=(4.0, 3.0, 2.8)),
        patches=[VentPatch(id="supply-1", kind="supply", centre=(1.0, 1.5), size=(0.6, 0.6)),
                 VentPatch(id="exhaust-1", kind="exhaust", centre=(3.5, 2.5), size=(0.6, 0.3))],
        objects=[chair, table],
        occupants=[Occupant(id="person-1", posture="seated", chair_id="chair-1")],
        monitors=[MonitorPoint(id="m1", position=(2.0, 1.5, 1.1))],
    )
    return scene.with_default_configurations()


def test_scene_round_trip_and_configurations(tmp_path: Path) -> None:
    scene = small_scene()
    path = tmp_path / "scene.json"
    path.write_text(scene.model_dump_json())
    loaded = load_model(Scene, path)
    assert loaded == scene
    assert [c.name for c in loaded.configurations] == ["empty", "chairs", "chairs+tables", "occupants"]
    assert [o.id for o in loaded.objects_in("chairs")] == ["chair-1"]
    assert loaded.occupants_in("occupants")[0].chair_id == "chair-1"
    assert loaded.objects_in("empty") == []


def test_pose_matrix_rotates_object_x_to_yaw() -> None:
    matrix = Pose(position=(1.0, 2.0, 0.0), yaw_deg=90.0).to_matrix()
    front = matrix @ np.array([1.0, 0.0, 0.0, 1.0])
    np.testing.assert_allclose(front[:3], [1.0, 3.0, 0.0], atol=1e-12)


def test_tiered_shell_floor_and_volume() -> None:
    shell = RoomShell(kind="tiered", size=(10.0, 8.0, 5.0),
                      tiers=[Tier(axis="y", start=4.0, end=6.0, floor_z=0.4), Tier(axis="y", start=6.0, end=8.0, floor_z=0.8)])
    assert shell.floor_height_at(5.0, 5.0) == 0.4
    assert shell.floor_height_at(5.0, 7.0) == 0.8
    assert shell.floor_height_at(5.0, 1.0) == 0.0
    assert shell.volume == pytest.approx(10 * 8 * 5 - 2 * 10 * 0.4 - 2 * 10 * 0.8)


@pytest.mark.parametrize("mutate, field_text", [
    (lambda d: d["objects"][0]["pose"].update(position=[1.0, "x", 0.0]), "objects[0].pose.position"),
    (lambda d: d["objects"][1].update(size=[1.2, 0.0, 0.75]), "objects[1].size"),
    (lambda d: d["shell"].update(size=[4.0, -3.0, 2.8]), "shell.size"),
    (lambda d: d["patches"][0].update(kind="window"), "patches[0].kind"),
    (lambda d: d["patches"][1].update(centre=[3.9, 2.5]), "exhaust-1"),
    (lambda d: d["monitors"][0].update(position=[2.0, 1.5, 3.5]), "monitors[0]"),
    (lambda d: d["occupants"][0].update(chair_id="chair-9"), "chair-9"),
    (lambda d: d["configurations"][1]["object_ids"].append("ghost"), "ghost"),
    (lambda d: d["objects"][1].update(id="chair-1"), "duplicate id 'chair-1'"),
    (lambda d: d.update(colour="red"), "colour"),
])
def test_bad_scene_names_the_field(tmp_path: Path, mutate, field_text: str) -> None:
    document = json.loads(small_scene().model_dump_json())
    mutate(document)
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(document))
    with pytest.raises(InputError) as caught:
        load_model(Scene, path)
    assert field_text in str(caught.value)
    assert str(path) in str(caught.value)


def test_invalid_json_names_line(tmp_path: Path) -> None:
    path = tmp_path / "scene.json"
    path.write_text('{"shell": {"size": [1, 2, 3]},\n "objects": [}')
    with pytest.raises(InputError, match="line 2"):
        load_model(Scene, path)


def test_job_and_result_round_trip() -> None:
    ref = ArtifactRef(uri="file:///x/objects/ab/" + "ab" * 32, sha256="ab" * 32, size=3, media_type="text/plain")
    job = StageJob(job_id="j1", run_id="r1", stage="voxeldown", inputs={"cloud": ref}, params={"voxel_m": 0.1})
    assert StageJob.model_validate_json(job.model_dump_json()) == job
    result = StageResult(job_id="j1", run_id="r1", stage="voxeldown", ok=True, outputs={"cloud": ref})
    assert StageResult.model_validate_json(result.model_dump_json()).outputs["cloud"].sha256 == "ab" * 32
    with pytest.raises(InputError, match="sha256"):
        parse_model(ArtifactRef, {"uri": "x", "sha256": "nothex", "size": 1}, "job")


def test_camera_projection_matches_rig_rays() -> None:
    """A world point projects into a rig view where the view's ray passes through it."""
    world_from_pano = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])  # pano z forward = world +y, y down = -z
    cameras = truth_camera_set([(0, world_from_pano, np.array([1.0, 2.0, 1.4]))], RigParams(size_px=64))
    point = np.array([[3.0, 4.0, 2.5]])
    hits = 0
    for view in cameras.views:
        uv, depth = view.project(point)
        if depth[0] > 0 and (0 <= uv[0] ).all() and (uv[0] < 64).all():
            ray = view.R.T @ np.linalg.inv(view.K) @ np.array([uv[0, 0], uv[0, 1], 1.0])
            direction = point[0] - view.centre
            assert np.allclose(np.cross(ray / np.linalg.norm(ray), direction / np.linalg.norm(direction)), 0, atol=1e-9)
            hits += 1
    assert hits >= 1
    assert CameraSet.model_validate_json(cameras.model_dump_json()).views[0].name == "frame0000_v0"


def test_proto_schemas_are_in_sync() -> None:
    """proto/ must equal what `make proto` generates from the pydantic models."""
    for file_name, text in schema_documents().items():
        path = REPO / "proto" / file_name
        assert path.exists(), f"proto/{file_name} missing: run `make proto`"
        assert path.read_text() == text, f"proto/{file_name} is stale: run `make proto`"
