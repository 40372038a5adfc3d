"""Asset library: watertight meshes of the documented sizes in the documented object frame."""

import numpy as np
import pytest

from roomflow.core import assets
from roomflow.core.contracts.scene import Occupant, Pose, ProceduralTable, RoomShell, Scene, SceneObject


@pytest.mark.parametrize("template_id", assets.TEMPLATE_IDS)
def test_template_is_watertight_single_body_on_the_floor(template_id):
    mesh = assets.template_mesh(template_id)
    assert mesh.is_watertight and mesh.is_volume
    assert mesh.body_count == 1
    assert abs(mesh.bounds[0, 2]) < 1e-9  # stands on z = 0
    info = assets.template_info(template_id)
    np.testing.assert_allclose(mesh.extents, info.size, atol=0.011)


@pytest.mark.parametrize("template_id", ["chair-four-leg", "chair-sled", "table-rect", "table-square", "mannequin-standing"])
def test_footprint_is_centred_on_the_origin(template_id):
    bounds = assets.template_mesh(template_id).bounds
    centre_xy = bounds.mean(axis=0)[:2]
    assert np.all(np.abs(centre_xy) < 0.04), centre_xy


def test_chair_backrest_is_on_minus_x():
    mesh = assets.template_mesh("chair-four-leg")
    high = mesh.vertices[mesh.vertices[:, 2] > 0.6]
    assert high[:, 0].max() < -0.15  # everything above the seat sits at the back (-x)
    hits, _, _ = mesh.ray.intersects_location([[0.0, 0.0, 2.0]], [[0.0, 0.0, -1.0]])
    assert abs(hits[:, 2].max() - 0.45) < 1e-6  # seat top at 0.45 m


def test_seated_mannequin_sits_in_its_chair_frame():
    mesh = assets.template_mesh("mannequin-seated")
    assert 1.25 <= mesh.bounds[1, 2] <= 1.35
    feet = mesh.vertices[mesh.vertices[:, 2] < 0.05]
    assert feet[:, 0].min() > 0.2  # feet in front (+x) of the seat
    standing = assets.template_mesh("mannequin-standing")
    assert 1.70 <= standing.bounds[1, 2] <= 1.80


def test_symmetries_and_procedural_table():
    assert assets.template_info("chair-four-leg").yaw_symmetry_deg == 360
    assert assets.template_info("table-rect").yaw_symmetry_deg == 180
    assert assets.template_info("table-square").yaw_symmetry_deg == 90
    params = ProceduralTable(top_length=1.6, top_width=0.7, height=0.72)
    mesh = assets.procedural_table_mesh(params)
    assert mesh.is_watertight
    np.testing.assert_allclose(mesh.extents, (1.6, 0.7, 0.72), atol=1e-9)
    assert assets.procedural_table_info(params).yaw_symmetry_deg == 180


def test_object_and_occupant_meshes_are_posed_in_the_room():
    chair = SceneObject(id="c1", category="chair", template_id="chair-four-leg",
                        pose=Pose(position=(2.0, 1.0, 0.3), yaw_deg=90.0), size=(0.45, 0.45, 0.85))
    table = SceneObject(id="t1", category="table", procedural=ProceduralTable(top_length=1.2, top_width=0.6, height=0.75),
                        pose=Pose(position=(1.0, 2.0, 0.0), yaw_deg=90.0), size=(1.2, 0.6, 0.75))
    scene = Scene(shell=RoomShell(size=(4, 4, 3)), objects=[chair, table],
                  occupants=[Occupant(id="p1", posture="seated", chair_id="c1")])
    chair_mesh = assets.object_mesh(chair)
    assert abs(chair_mesh.bounds[0, 2] - 0.3) < 1e-9
    back = chair_mesh.vertices[chair_mesh.vertices[:, 2] > 0.3 + 0.6]
    assert back[:, 1].max() < 1.0 - 0.15  # yaw 90: object -x is room -y
    table_mesh = assets.object_mesh(table)
    np.testing.assert_allclose(table_mesh.extents, (0.6, 1.2, 0.75), atol=1e-9)
    meshes = assets.scene_meshes(scene)
    assert set(meshes) == {"c1", "t1", "p1"}
    person = meshes["p1"]
    assert abs(person.bounds[1, 2] - (0.3 + 1.30)) < 0.01
    assert person.vertices[person.vertices[:, 2] < 0.35][:, 1].min() > 1.2  # feet in front: room +y


def test_size_scales_templates_and_surface_sampling_density():
    chair = SceneObject(id="c", category="chair", template_id="chair-four-leg",
                        pose=Pose(position=(0, 0, 0)), size=(0.45, 0.45, 1.0))
    assert abs(assets.object_mesh(chair).extents[2] - 1.0) < 1e-6
    mesh = assets.template_mesh("table-rect")
    points, normals = assets.sample_surface_points(mesh, 0.02, np.random.default_rng(0))
    assert abs(len(points) - mesh.area / 0.02**2) <= 1
    closest, distance, _ = mesh.nearest.on_surface(points[:200])
    assert distance.max() < 1e-6
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-9)
