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
