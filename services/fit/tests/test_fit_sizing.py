"""Size classes: undersized dropped, oversized rows split into one segment per chair."""

import numpy as np

from roomflow.fit.fragments import Fragment, merge
from roomflow.fit.sizing import NominalSize, SizeClass, classify, size_filter
from roomflow.fit.synthetic import Corruption, sample_visible
from roomflow.core.contracts.scene import Pose, SceneObject
from roomflow.core import assets

NOMINAL = NominalSize.from_extents((0.5, 0.5, 0.9))


def _chair_points(x: float, y: float, yaw: float, seed: int) -> np.ndarray:
    obj = SceneObject(id="c", category="chair", template_id="chair-four-leg",
                      pose=Pose(position=(x, y, 0.0), yaw_deg=yaw), size=(0.45, 0.45, 0.85))
    cameras = np.array([[x + 2, y + 2, 1.5], [x - 2, y - 2, 1.5]])
    points, _ = sample_visible(assets.object_mesh(obj), Corruption(), cameras, np.random.default_rng(seed))
    return points


def _fragment(points: np.ndarray) -> Fragment:
    return Fragment(points, np.zeros((len(points), 3), np.uint8), [0])


def test_classes():
    chair = _fragment(_chair_points(1.0, 1.0, 20.0, 0))
    assert classify(chair, NOMINAL) is SizeClass.NORMAL
    blob = _fragment(np.random.default_rng(0).normal(scale=0.03, size=(200, 3)) + [1, 1, 0.5])
    assert classify(blob, NOMINAL) is SizeClass.UNDERSIZED
    assert classify(_fragment(chair.points[:10]), NOMINAL) is SizeClass.UNDERSIZED  # too few points


def test_row_of_touching_chairs_is_split_into_one_per_chair():
    xs = [1.0, 1.47, 1.94]  # side by side, 2 cm gaps: one connected component
    row = merge([_fragment(_chair_points(x, 1.0, 90.0, k)) for k, x in enumerate(xs)])
    assert classify(row, NOMINAL) is SizeClass.OVERSIZED
    kept, dropped = size_filter([row], NOMINAL)
    assert len(kept) == 3 and not dropped
    centres = sorted(f.footprint.centre[0] for f in kept)
    np.testing.assert_allclose(centres, xs, atol=0.04)
    assert all("split" in f.flags for f in kept)


def _table_points(x: float, y: float, length: float, yaw: float, seed: int) -> np.ndarray:
    from roomflow.core.contracts.scene import ProceduralTable

    table = ProceduralTable(top_length=length, top_width=0.7, height=0.74)
    obj = SceneObject(id="t", category="table", procedural=table, pose=Pose(position=(x, y, 0.0), yaw_deg=yaw),
                      size=(length, 0.7, 0.74))
    cameras = np.array([[x + 2, y + 2, 1.5], [x - 2, y - 2, 1.5], [x + 2, y - 2, 1.5]])
    points, _ = sample_visible(assets.object_mesh(obj), Corruption(), cameras, np.random.default_rng(seed))
    return points


def test_a_long_table_stays_whole_and_tables_end_to_end_split_at_the_gap_in_their_tops():
    """Tables are split only where the top has a gap: a 1.9 m table (1.6 x a 1.2 m nominal) is one table
    (k-means cut it in two), two 1.1 m tables 6 cm apart joined by floor bleed are two."""
    nominal = NominalSize.from_extents((1.2, 0.6, 0.75))
    long_table = _fragment(_table_points(2.0, 2.0, 1.9, 45.0, 0))
    assert classify(long_table, nominal) is SizeClass.OVERSIZED
    assert len(size_filter([long_table], nominal)[0]) == 2  # the count-based split
    kept, _ = size_filter([long_table], nominal, split_rule="top-gaps")
    assert len(kept) == 1 and len(kept[0]) == len(long_table)
    bleed = np.column_stack([np.linspace(1.0, 3.4, 200), np.full(200, 1.0), np.full(200, 0.01)])
    pair = merge([_fragment(_table_points(1.55, 1.0, 1.1, 0.0, 1)), _fragment(_table_points(2.71, 1.0, 1.1, 0.0, 2)),
                  _fragment(bleed)])
    kept, _ = size_filter([pair], nominal, split_rule="top-gaps")
    tops = sorted((f.points[f.points[:, 2] > 0.7, 0].min(), f.points[f.points[:, 2] > 0.7, 0].max()) for f in kept)
    assert len(kept) == 2 and tops[0][1] < 2.13 < tops[1][0]  # the cut lies in the 2.10..2.16 m gap
