"""Tier duplicates: a chair split into seat and back parts is counted once; whole chairs are not merged."""

import numpy as np

from roomflow.core.contracts.scene import Pose, RoomShell, Scene, SceneObject, Tier
from roomflow.fit.duplicates import merge_tier_duplicates
from roomflow.fit.fragments import Fragment
from roomflow.fit.sizing import NominalSize, size_filter
from roomflow.fit.synthetic import Corruption, instances_from_scene

NOMINAL = NominalSize.from_extents((0.5, 0.5, 0.9))


def _tiered_row(split: float, floaters: int = 0) -> tuple[Scene, list[Fragment]]:
    shell = RoomShell(kind="tiered", size=(4.0, 3.0, 3.0), tiers=[Tier(axis="y", start=1.5, end=3.0, floor_z=0.25)])
    objects = []
    for row, (y, z) in enumerate(((1.0, 0.0), (2.2, 0.25))):
        for k in range(4):
            objects.append(SceneObject(id=f"c{row}{k}", category="chair", template_id="chair-sled",
                                       pose=Pose(position=(0.8 + 0.8 * k, y, z), yaw_deg=-90.0),
                                       size=(0.5, 0.5, 0.9)))
    scene = Scene(shell=shell, objects=objects)
    sampled = instances_from_scene(scene, Corruption(split_seat_back_fraction=split, floaters_per_object=floaters), seed=5)
    return scene, [Fragment(p, np.zeros((len(p), 3), np.uint8), [i]) for i, p in enumerate(sampled.points["chair"])]


def test_split_chairs_on_tiers_are_merged_back():
    scene, fragments = _tiered_row(split=1.0, floaters=1)
    assert len(fragments) == 24  # every chair came as seat + back, plus one floater instance
    merged, pairs = merge_tier_duplicates(fragments, NOMINAL, scene.shell.floor_height_at)
    assert pairs == 8 and len(merged) == 16  # floaters are never a chair's other half
    kept, _ = size_filter(merged, NOMINAL)
    assert len(kept) == 8
    truth = np.array([o.pose.position[:2] for o in scene.objects])
    for fragment in kept:
        assert np.min(np.linalg.norm(truth - fragment.footprint.centre, axis=1)) < 0.1
        assert "duplicate_merged" in fragment.flags


def test_whole_chairs_are_left_alone():
    scene, fragments = _tiered_row(split=0.0)
    merged, pairs = merge_tier_duplicates(fragments, NOMINAL, scene.shell.floor_height_at)
    assert pairs == 0 and len(merged) == 8
