"""Objects across categories and levels: chair fragments that are a fitted table are dropped (tucked
chairs stay); every object stands on the floor level under it."""

import numpy as np

from roomflow.core import assets
from roomflow.core.contracts.scene import Pose, ProceduralTable, RoomShell, SceneObject
from roomflow.fit.chair_fit import Placement
from roomflow.fit.cross_category import share_on_tables, table_surface_tree
from roomflow.fit.fragments import Fragment
from roomflow.fit.instances_io import CategoryInstances
from roomflow.fit.fit_scene import FitParams, fit_scene

TABLE = ProceduralTable(top_length=1.2, top_width=0.6, height=0.75, leg_inset=0.03)


def _table_placement(flags=()) -> Placement:
    return Placement("table", (2.0, 2.0, 0.0), 0.0, (1.2, 0.6, 0.75), 0.9, procedural=TABLE, flags=list(flags))


def _surface(obj: SceneObject, seed: int, spacing: float = 0.01) -> np.ndarray:
    return assets.sample_surface_points(assets.object_mesh(obj), spacing, np.random.default_rng(seed))[0]


def _table_object() -> SceneObject:
    return SceneObject(id="t", category="table", procedural=TABLE, pose=Pose(position=(2.0, 2.0, 0.0)),
                       size=(1.2, 0.6, 0.75))


def _tucked_chair() -> SceneObject:  # seat half under the table's long edge, facing the table (-y)
    return SceneObject(id="c", category="chair", template_id="chair-four-leg",
                       pose=Pose(position=(2.0, 2.4, 0.0), yaw_deg=-90.0), size=(0.45, 0.45, 0.85))


def test_table_points_lie_on_the_table_and_a_tucked_chair_does_not():
    tree = table_surface_tree([_table_placement()])
    table_points = _surface(_table_object(), 1)
    leg = table_points[(table_points[:, 2] < 0.6) & (table_points[:, 0] < 1.5) & (table_points[:, 1] < 1.8)]
    assert len(leg) > 50 and share_on_tables(leg, tree, 0.03) > 0.95
    assert share_on_tables(table_points, tree, 0.03) > 0.95
    assert share_on_tables(_surface(_tucked_chair(), 2), tree, 0.03) < 0.2
    assert table_surface_tree([_table_placement(["low_confidence"])]) is None  # unsure tables judge nothing


def test_fit_scene_drops_a_table_leg_labelled_chair_but_keeps_the_tucked_chair():
    table_points = _surface(_table_object(), 3)
    corner = np.hypot(table_points[:, 0] - 1.43, table_points[:, 1] - 1.73) < 0.3
    leg = table_points[corner]  # a leg and the corner of the top, seen through a chair mask
    chair_points = _surface(_tucked_chair(), 4)
    chair_points = chair_points[chair_points[:, 1] > 2.3]  # the part not under the top
    grey = lambda n: np.full((n, 3), 128, np.uint8)  # noqa: E731
    instances = {
        "table": CategoryInstances("table", [Fragment(table_points, grey(len(table_points)), [0])], 0.01),
        "chair": CategoryInstances("chair", [Fragment(chair_points, grey(len(chair_points)), [0]),
                                             Fragment(leg, grey(len(leg)), [1])], 0.01)}
    scene, report = fit_scene(instances, RoomShell(size=(4.0, 4.0, 2.8)), FitParams())
    chairs = [o for o in scene.objects if o.category == "chair"]
    assert report.steps["chair_on_table_dropped"] == 1
    assert len(chairs) == 1 and np.hypot(chairs[0].pose.position[0] - 2.0, chairs[0].pose.position[1] - 2.4) < 0.08


def test_objects_stand_on_the_floor_under_them_not_on_a_tier_elsewhere():
    """A table in front of the tiers whose leg ends are hidden (lowest points 0.3 m up) stands on the
    floor under it (z 0), not on the first tier (0.25 m) that starts 1 m behind it."""
    from roomflow.core.contracts.scene import Tier

    shell = RoomShell(kind="tiered", size=(4.0, 6.0, 3.0),
                      tiers=[Tier(axis="y", start=3.0, end=4.0, floor_z=0.25), Tier(axis="y", start=4.0, end=6.0,
                                                                                    floor_z=0.5)])
    points = _surface(_table_object(), 5)
    points = points[points[:, 2] > 0.3]
    fragment = Fragment(points, np.full((len(points), 3), 128, np.uint8), [0])
    scene, _ = fit_scene({"table": CategoryInstances("table", [fragment], 0.01)}, shell, FitParams())
    (table,) = scene.objects
    assert table.pose.position[2] == 0.0 and abs(table.procedural.height - 0.75) < 0.02


def test_a_sparse_table_top_seen_as_strips_becomes_one_flagged_table():
    """Stereo on a plain top: four 2 cm strips 18 cm apart across a 1.1 x 0.5 m top, from points the
    instance stage dropped. The strips heal into one table (never into the neighbour 0.35 m away),
    kept for review with low_confidence when the sparse top fits poorly."""
    rng = np.random.default_rng(7)
    strips = []
    for x0 in (1.0, 2.45):  # two tables side by side, 0.35 m apart
        for y in (1.77, 1.95, 2.13):
            strips.append(rng.uniform((x0, y, 0.735), (x0 + 1.1, y + 0.02, 0.745), size=(150, 3)))
    fragments = [Fragment(s, np.full((len(s), 3), 128, np.uint8), [k], ["recovered"]) for k, s in enumerate(strips)]
    scene, report = fit_scene({"table": CategoryInstances("table", fragments, 0.01)},
                              RoomShell(size=(5.0, 4.0, 2.8)), FitParams())
    tables = sorted((o for o in scene.objects if o.category == "table"), key=lambda o: o.pose.position[0])
    assert len(tables) == 2 and report.steps["table"]["objects"] == 2
    for table, x0 in zip(tables, (1.0, 2.45)):
        assert abs(table.pose.position[0] - (x0 + 0.55)) < 0.05 and abs(table.procedural.top_length - 1.1) < 0.05
        assert len(table.provenance.merged_instance_ids) == 2 and {"healed", "recovered"} <= set(table.flags)
    assert len(fit_scene({"table": CategoryInstances("table", fragments, 0.01)}, RoomShell(size=(5.0, 4.0, 2.8)),
                         FitParams(merge_radius_table_m=0.1, keep_unconfirmed=[]))[0].objects) == 0


def test_a_chair_seen_through_a_table_mask_is_no_table():
    """The back half of a chair's seat and its backrest labelled table (a fresh demo-chain room had one):
    fit v20 kept a 45 cm high "table" inside the chair; the table next to it stays."""
    yaw = 30.0
    chair = SceneObject(id="c", category="chair", template_id="chair-four-leg",
                        pose=Pose(position=(2.0, 2.0, 0.0), yaw_deg=yaw), size=(0.45, 0.45, 0.85))
    points = assets.sample_surface_points(assets.object_mesh(chair), 0.01, np.random.default_rng(1))[0]
    points = points + np.random.default_rng(101).normal(0, 0.003, points.shape)
    local_x = (points[:, 0] - 2.0) * np.cos(np.radians(yaw)) + (points[:, 1] - 2.0) * np.sin(np.radians(yaw))
    seen_as_table = points[(points[:, 2] > 0.3) & (local_x < 0.0)][::2]
    table = np.random.default_rng(0).uniform([0.5, 3.5, 0.72], [1.6, 4.0, 0.75], size=(3000, 3))

    def fragment(p, i):
        return Fragment(p, np.zeros((len(p), 3), np.uint8), [i])

    instances = {"chair": CategoryInstances("chair", [fragment(points, 0)], 0.01),
                 "table": CategoryInstances("table", [fragment(table, 1), fragment(seen_as_table, 2)], 0.01)}
    scene, report = fit_scene(instances, RoomShell(size=(5.0, 5.0, 2.8)), FitParams())
    assert report.steps["table_on_chair_dropped"] == 1
    assert sorted(o.category for o in scene.objects) == ["chair", "table"]
    assert [o for o in scene.objects if o.category == "table"][0].pose.position[1] > 3.5
