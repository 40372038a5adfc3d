"""Size classes: undersized dropped, oversized rows split into one segment per chair."""

import numpy as np

from roomflow.fit.fit_scene import FitParams
from roomflow.fit.fragments import Fragment, merge
from roomflow.fit.sizing import NominalSize, SizeClass, classify, size_filter
from roomflow.fit.synthetic import Corruption, sample_visible
from roomflow.core.contracts.scene import Pose, SceneObject
from roomflow.core import assets

NOMINAL = NominalSize.from_extents((0.5, 0.5, 0.9))


def _chair_points(x: float, y: float, yaw: float, seed: int, template: str = "chair-four-leg") -> np.ndarray:
    obj = SceneObject(id="c", category="chair", template_id=template,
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


def test_fused_row_at_uneven_spacing_is_cut_at_the_gaps_between_its_chairs():
    """Five sled chairs (0.5 m wide) at 0.56-0.81 m pitch whose backrests fused (a smear of backrest
    points at 30 % of their density across every gap): the 3.04 m row is 6 chairs by the nominal pitch,
    and k-means cuts through chairs; the density along the row has a minimum at each gap."""
    xs = [1.0, 1.58, 2.14, 2.95, 3.52]
    chairs = [_chair_points(x, 1.0, 90.0, k, "chair-sled") for k, x in enumerate(xs)]
    rng = np.random.default_rng(7)
    backrest_per_m = (chairs[0][:, 2] > 0.46).sum() / 0.5
    smear = []
    for left, right in zip(xs[:-1], xs[1:]):
        start, end = left + 0.24, right - 0.24
        n = int(0.3 * backrest_per_m * (end - start))
        smear.append(np.column_stack([rng.uniform(start, end, n), rng.normal(0.78, 0.01, n), rng.uniform(0.46, 0.9, n)]))
    row = merge([_fragment(p) for p in chairs] + [_fragment(np.concatenate(smear))])
    assert classify(row, NOMINAL) is SizeClass.OVERSIZED
    kept, _ = size_filter([row], NOMINAL, split_rule=FitParams().split_rule["chair"])
    assert len(kept) == len(xs)
    for segment, chair in zip(sorted(kept, key=lambda f: f.footprint.centre[0]), chairs):
        low, high = segment.points[:, 0].min(), segment.points[:, 0].max()
        assert low <= chair[:, 0].min() and chair[:, 0].max() <= high  # the whole chair, cut in its gaps
        assert sum(((c[:, 0] >= low) & (c[:, 0] <= high)).any() for c in chairs) == 1  # and no other
        assert "split_gaps" in segment.flags and "split_pitch" not in segment.flags
    assert len(size_filter([row], NOMINAL, split_rule="kmeans")[0]) == 6  # the old rule's count


def test_row_without_gaps_falls_back_to_the_pitch_and_one_chair_with_stray_points_stays_whole():
    rng = np.random.default_rng(3)
    bar = _fragment(np.column_stack([rng.uniform(1.0, 3.0, 20_000), rng.uniform(0.75, 1.25, 20_000),
                                     rng.uniform(0.0, 0.9, 20_000)]))  # flat: no density minimum
    kept, _ = size_filter([bar], NOMINAL, split_rule="gaps")
    assert len(kept) == 4 and all("split_pitch" in f.flags and "split_gaps" not in f.flags for f in kept)
    stray = np.column_stack([rng.uniform(0.45, 0.7, 30), rng.uniform(0.8, 1.2, 30), rng.uniform(0.0, 0.1, 30)])
    chair = merge([_fragment(_chair_points(1.0, 1.0, 90.0, 9, "chair-sled")), _fragment(stray)])
    assert classify(chair, NOMINAL) is SizeClass.OVERSIZED  # 0.8 m long with the stray points
    kept, _ = size_filter([chair], NOMINAL, split_rule="gaps")
    assert len(kept) == 1 and len(kept[0]) == len(chair) and "split" not in kept[0].flags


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
