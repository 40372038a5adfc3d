"""Real IoU (not over the smaller volume) and the overlap pass."""

import math

import pytest

from roomflow.fit.chair_fit import Placement
from roomflow.fit.overlap import clip_convex, drop_overlaps, iou_3d, polygon_area, rectangle


def _box(x, y, yaw=0.0, size=(1.0, 1.0, 1.0), fitness=0.5, z=0.0):
    return Placement("chair", (x, y, z), yaw, size, fitness)


def test_iou_of_shifted_squares_is_intersection_over_union():
    assert iou_3d(_box(0, 0), _box(0.5, 0)) == pytest.approx(0.5 / 1.5)
    assert iou_3d(_box(0, 0), _box(0, 0)) == pytest.approx(1.0)
    assert iou_3d(_box(0, 0), _box(2, 0)) == 0.0
    # a small box inside a big one: intersection over the smaller volume would say 1.0
    assert iou_3d(_box(0, 0, size=(2, 2, 1)), _box(0, 0, size=(1, 1, 1))) == pytest.approx(0.25)
    assert iou_3d(_box(0, 0), _box(0, 0, z=0.5)) == pytest.approx(0.5 / 1.5)


def test_rotated_square_clip_is_exact():
    square = rectangle((0, 0), (1, 1), 0)
    diamond = rectangle((0, 0), (1, 1), 45)
    area = polygon_area(clip_convex(square, diamond))
    side = 1 / (1 + math.sqrt(2))  # corner triangles cut from the square: legs of (1 - 1/sqrt2)... octagon
    octagon = 2 * (1 + math.sqrt(2)) * side ** 2
    assert area == pytest.approx(octagon, rel=1e-9)


def test_lower_fitness_of_an_overlapping_pair_is_dropped():
    a, b, c = _box(0, 0, fitness=0.9), _box(0.1, 0, fitness=0.4), _box(3, 0, fitness=0.1)
    kept, dropped = drop_overlaps([b, a, c], threshold=0.3)
    assert kept == [a, c] or set(map(id, kept)) == {id(a), id(c)}
    assert dropped == [b]
    other = Placement("table", (0.1, 0, 0), 0.0, (1, 1, 1), 0.1)
    kept, _ = drop_overlaps([a, other])
    assert len(kept) == 2  # different categories (a chair tucked under a table) never compete


def test_chairs_overlapping_by_a_fifth_are_one_chair_tables_are_not():
    """Two 0.5 m chair boxes 0.3 m apart (IoU 0.25, a duplicate as fit makes them) keep one chair with the
    fit's default per-category threshold; touching chairs (IoU 0) and tables at that IoU both stay."""
    from roomflow.fit.fit_scene import FitParams

    by_category = FitParams().iou_threshold_by_category
    size = (0.5, 0.5, 0.9)
    real, duplicate, neighbour = _box(0, 0, size=size, fitness=0.6), _box(0.3, 0, size=size, fitness=0.1), \
        _box(-0.5, 0, size=size, fitness=0.4)
    assert iou_3d(real, duplicate) == pytest.approx(0.25) and iou_3d(real, neighbour) == 0.0
    kept, dropped = drop_overlaps([real, duplicate, neighbour], 0.3, by_category)
    assert dropped == [duplicate] and len(kept) == 2
    tables = [Placement("table", (0, 0, 0), 0.0, size, 0.6), Placement("table", (0.3, 0, 0), 0.0, size, 0.1)]
    assert len(drop_overlaps(tables, 0.3, by_category)[0]) == 2
