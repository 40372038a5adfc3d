"""N_min follows the cloud's density: a sparse but object-sized instance survives the density rule."""

from __future__ import annotations

import numpy as np

from roomflow.instance.stage import InstanceParams, separate


def sparse_box_surface(spacing: float, size=(0.45, 0.45, 0.45), origin=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Points on the top and four sides of a box at a regular spacing (m)."""
    xs, ys, zs = (np.arange(0, s + 1e-9, spacing) for s in size)
    top = np.array([(x, y, size[2]) for x in xs for y in ys])
    sides = np.array([(x, y, z) for z in zs for x in xs for y in (0.0, size[1])]
                     + [(x, y, z) for z in zs for y in ys for x in (0.0, size[0])])
    return np.unique(np.vstack([top, sides]).round(6), axis=0) + np.asarray(origin)


def test_density_rule_keeps_a_sparse_chair_the_fixed_rule_drops() -> None:
    points = sparse_box_surface(0.025)
    assert len(points) < 2048  # under the paper's N_min for chairs
    density_labels, record = separate(points, InstanceParams(), "chair")
    assert (density_labels >= 0).all() and record["n_min"] < len(points)
    fixed_labels, fixed_record = separate(points, InstanceParams(min_points_rule="fixed"), "chair")
    assert (fixed_labels == -1).all() and fixed_record["n_min"] == 2048


def test_density_rule_still_drops_a_small_blob() -> None:
    blob = sparse_box_surface(0.025, size=(0.1, 0.1, 0.1))
    labels, _ = separate(blob, InstanceParams(), "chair")
    assert (labels == -1).all()
