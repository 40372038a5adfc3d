"""Ceiling-plane lifting of vents: masks cast onto z = H recover the true rectangle."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from roomflow.core.formats.masks import MaskIndex, ViewMasks, write_index, write_view_masks
from roomflow.core.geometry.rig import RigParams, truth_camera_set
from roomflow.lift.planar import lift_on_ceiling

ROOM = (3.0, 3.5, 2.6)
VENT = ((1.0, 1.6), (2.0, 2.2))  # (x0, x1), (y0, y1) on the ceiling, m


def upright() -> np.ndarray:
    """world_from_pano of an upright panorama looking along +y (pano y down = world -z)."""
    return np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])


def vent_masks(cameras, directory: Path) -> MaskIndex:
    views = {}
    for view in cameras.views:
        u, v = np.meshgrid(np.arange(view.width) + 0.5, np.arange(view.height) + 0.5)
        rays = np.stack([u, v, np.ones_like(u)], -1) @ np.linalg.inv(view.K).T @ view.R  # R^T K^-1 p
        centre = view.centre
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (ROOM[2] - centre[2]) / rays[..., 2]
        hit = centre + t[..., None] * rays
        inside = (t > 0) & (hit[..., 0] > VENT[0][0]) & (hit[..., 0] < VENT[0][1]) \
            & (hit[..., 1] > VENT[1][0]) & (hit[..., 1] < VENT[1][1])
        write_view_masks(directory, view.name, {"vent": inside.astype(np.uint16)})
        views[view.name] = ViewMasks(width=view.width, height=view.height, scores={"vent": [0.9]} if inside.any() else {})
    index = MaskIndex(categories=["vent"], backend="test", views=views)
    write_index(directory, index)
    return index


def test_vent_rectangle_recovered_on_the_ceiling(tmp_path: Path) -> None:
    poses = [(i, upright(), np.array([x, y, 1.4])) for i, (x, y) in enumerate([(0.8, 1.0), (2.2, 1.2), (1.5, 2.6)])]
    cameras = truth_camera_set(poses, RigParams(size_px=96))
    index = vent_masks(cameras, tmp_path / "masks")
    rng = np.random.default_rng(0)
    floor = np.c_[rng.random((20000, 2)) * ROOM[:2], np.zeros(20000)]
    ceiling = np.c_[rng.random((5000, 2)) * ROOM[:2], np.full(5000, ROOM[2])]
    lifted = lift_on_ceiling(np.vstack([floor, ceiling]), cameras, tmp_path / "masks", index, "vent",
                             tau_mv=2, min_vote_ratio=0.5, cell_m=0.02)
    assert abs(lifted.ceiling_z - ROOM[2]) < 0.01
    low, high = lifted.points[:, :2].min(axis=0), lifted.points[:, :2].max(axis=0)
    np.testing.assert_allclose(low, [VENT[0][0], VENT[1][0]], atol=0.04)
    np.testing.assert_allclose(high, [VENT[0][1], VENT[1][1]], atol=0.04)
    assert (lifted.votes >= 2).all()
