"""Local plane projection (roomflow.nerf.planes): layered stereo surfaces collapse onto their plane;
corners, rods and points far off the plane are left where they are."""

from __future__ import annotations

import numpy as np

from roomflow.nerf.planes import PlaneProjectionParams, project_onto_local_planes


def _layered_wall(rng, points=40_000, layers=(-0.012, -0.004, 0.006, 0.014), noise=0.002):
    """A 2 x 2 m wall at x = 1 as stereo fuses it: depth maps offset by up to 1.4 cm (correlated error)."""
    yz = rng.uniform(0, 2, (points, 2))
    x = 1.0 + rng.choice(layers, points) + rng.normal(0, noise, points)
    return np.column_stack([x, yz])


def test_layers_of_a_wall_collapse_onto_its_plane():
    rng = np.random.default_rng(0)
    wall = _layered_wall(rng)
    projected, moved = project_onto_local_planes(wall, PlaneProjectionParams())
    before, after = np.abs(wall[:, 0] - 1.0), np.abs(projected[:, 0] - 1.0)
    assert moved > 0.95
    assert np.mean(before < 0.005) < 0.45 and np.mean(after < 0.005) > 0.95  # within 5 mm of the wall
    assert np.allclose(projected[:, 1:], wall[:, 1:], atol=0.002)  # moved along the normal only


def test_a_rod_a_blob_and_far_points_stay():
    rng = np.random.default_rng(1)
    rod = np.column_stack([rng.normal(3.0, 0.008, 3000), rng.normal(3.0, 0.008, 3000), rng.uniform(0, 0.45, 3000)])
    blob = rng.normal((5.0, 5.0, 1.0), 0.03, (3000, 3))  # no plane in it
    projected, _ = project_onto_local_planes(np.concatenate([rod, blob]), PlaneProjectionParams())
    assert np.allclose(projected, np.concatenate([rod, blob]), atol=1e-6)
    # a few floor points in the cells of a wall are not dragged onto the wall
    wall = _layered_wall(rng)
    floor = np.column_stack([rng.uniform(0.85, 0.94, 30), rng.uniform(0, 2, 30), np.zeros(30)])
    projected, _ = project_onto_local_planes(np.concatenate([wall, floor]), PlaneProjectionParams())
    assert np.allclose(projected[-30:], floor, atol=1e-6)


def test_disabled_is_the_identity():
    rng = np.random.default_rng(2)
    wall = _layered_wall(rng, points=2000)
    projected, moved = project_onto_local_planes(wall, PlaneProjectionParams(enabled=False))
    assert moved == 0.0 and np.allclose(projected, wall)
