"""Bad input is refused before meshing, with the culprit named; surfaces are cleaned and closed."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from roomflow.core.contracts.scene import MonitorPoint, VentPatch
from roomflow.core.errors import InputError
from roomflow.mesh.build import PRESETS, build_case
from roomflow.mesh.checkmesh import parse_check_mesh
from roomflow.mesh.dicts import vent_topo_set_dict
from roomflow.testing.scenes import tiny_room_scene
from roomflow.mesh.surfaces import clean_mesh, find_air_point, inside_any, tier_blocks


def test_clean_mesh_welds_a_triangle_soup():
    box = trimesh.creation.box(extents=(1, 1, 1))
    soup = trimesh.Trimesh(vertices=box.triangles.reshape(-1, 3), faces=np.arange(36).reshape(12, 3), process=False)
    assert not soup.is_watertight
    cleaned = clean_mesh(soup, "box")
    assert cleaned.is_watertight and len(cleaned.vertices) == 8 and cleaned.volume == pytest.approx(1.0)


def test_open_mesh_error_names_the_object():
    box = trimesh.creation.box(extents=(1, 1, 1))
    box.update_faces(np.arange(len(box.faces)) != 0)
    with pytest.raises(InputError, match="'chair_7'.*not watertight"):
        clean_mesh(box, "chair_7")


def test_non_watertight_object_fails_before_meshing(tmp_path, monkeypatch):
    import roomflow.core.assets as assets

    original = assets.scene_meshes

    def broken(scene, configuration=None):
        meshes = original(scene, configuration)
        mesh = meshes["table_1"]
        mesh.update_faces(np.arange(len(mesh.faces)) > 3)
        return meshes

    monkeypatch.setattr(assets, "scene_meshes", broken)
    with pytest.raises(InputError, match="table_1"):
        build_case(tiny_room_scene(), "chairs+tables", PRESETS["coarse"], tmp_path / "case")
    assert not (tmp_path / "case/constant/polyMesh").exists()


def test_monitor_inside_furniture_is_refused(tmp_path):
    scene = tiny_room_scene()
    table = scene.object("table_1")
    x, y, _ = table.pose.position
    scene = scene.model_copy(update={"monitors": [MonitorPoint(id="in_table", position=(x, y, 0.74))]})
    with pytest.raises(InputError, match="in_table.*table_1"):
        build_case(scene, "chairs+tables", PRESETS["coarse"], tmp_path / "case")
    assert not (tmp_path / "case/constant/polyMesh").exists()


def test_overlapping_or_missing_vents_are_refused(tmp_path):
    scene = tiny_room_scene()
    overlapping = scene.model_copy(update={"patches": scene.patches + [
        VentPatch(id="exhaust_2", kind="exhaust", centre=(0.6, 0.8), size=(0.3, 0.3))]})
    with pytest.raises(InputError, match="overlap"):
        build_case(overlapping, "empty", PRESETS["coarse"], tmp_path / "a")
    no_exhaust = scene.model_copy(update={"patches": [p for p in scene.patches if p.kind == "supply"]})
    with pytest.raises(InputError, match="exhaust"):
        build_case(no_exhaust, "empty", PRESETS["coarse"], tmp_path / "b")


def test_patch_off_the_ceiling_is_a_scene_error():
    with pytest.raises(ValueError, match="leaves the ceiling"):
        scene = tiny_room_scene()
        scene.model_validate({**scene.model_dump(), "patches": [
            {"id": "s", "kind": "supply", "centre": (1.95, 0.8), "size": (0.3, 0.3)}]})


def test_air_point_is_outside_solids_and_inside_the_room():
    scene = tiny_room_scene(tiered=True)
    from roomflow.core.assets import scene_meshes

    solids = list(scene_meshes(scene, "occupants").values()) + [tier_blocks(scene, 0.1)]
    point = np.array(find_air_point(scene, solids, 0.1))
    lx, ly, h = scene.shell.size
    assert 0 < point[0] < lx and 0 < point[1] < ly and scene.shell.floor_height_at(*point[:2]) < point[2] < h
    assert not inside_any(point[None], solids)[0]


def test_tier_blocks_hold_the_raised_floor_volume():
    scene = tiny_room_scene(tiered=True)
    blocks = tier_blocks(scene, 0.0)
    assert blocks.is_watertight
    assert blocks.volume == pytest.approx(2.0 * 0.4 * 0.2)


def test_vent_faces_are_selected_on_the_ceiling_only():
    actions = vent_topo_set_dict([("s1", (0.5, 0.8), (0.3, 0.2))], 1.5)["actions"]
    assert actions[0]["box"].startswith("(0.35 0.7") and actions[1]["patch"] == "ceiling"


CHECK_FAILED = """
    cells:            100
    points:           200
    faces:            300
    Number of regions: 1 (OK).
    Min volume = 1e-06. Max volume = 0.001.  Total volume = 4.5.  Cell volumes OK.
    Mesh non-orthogonality Max: 71.2 average: 9.5
   *Number of severely non-orthogonal (> 70 degrees) faces: 3.
    Max skewness = 5.7, 9 highly skew faces detected
 ***Max skewness = 5.7, 9 highly skew faces detected which may impair the quality of the results
    Max aspect ratio = 3.2 OK.

Failed 1 mesh checks.
"""


def test_check_mesh_parser_reads_a_failed_check():
    report = parse_check_mesh(CHECK_FAILED)
    assert not report.ok and report.cells == 100 and report.total_volume_m3 == 4.5
    assert report.max_non_orthogonality_deg == 71.2 and report.max_skewness == 5.7
    assert report.failed_checks and "skewness" in report.failed_checks[0]
    assert parse_check_mesh(CHECK_FAILED.replace("Failed 1 mesh checks.", "Mesh OK.")).ok
