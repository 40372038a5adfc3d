"""instance: 26-connected voxel components (exact partition), fragment merging before N_min, the stage."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from roomflow.core.errors import InputError
from roomflow.core.geometry.components import attach_fragments, median_spacing, voxel_components
from roomflow.instance.stage import InstanceParams, instance
from roomflow.testing.boxscene import chair
from roomflow.testing.stages import stage_context


def _reference_components(points: np.ndarray, voxel: float) -> np.ndarray:
    """Brute force: voxels are neighbours when their integer coordinates differ by <= 1 on every axis."""
    cells = np.floor((points - points.min(axis=0)) / voxel).astype(np.int64)
    unique, inverse = np.unique(cells, axis=0, return_inverse=True)
    pairs = cKDTree(unique).query_pairs(r=1.0, p=np.inf, output_type="ndarray")
    from scipy.sparse import coo_matrix

    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(unique),) * 2)
    return connected_components(graph, directed=False)[1][inverse.ravel()]


def _same_partition(a: np.ndarray, b: np.ndarray) -> bool:
    pairs = np.unique(np.stack([a, b], axis=1), axis=0)
    return len(pairs) == len(np.unique(a)) == len(np.unique(b))


def test_components_match_brute_force_26_connectivity():
    rng = np.random.default_rng(3)
    points = rng.uniform(0, 1, size=(1500, 3))  # sparse (below percolation): many components, diagonal contacts included
    labels = voxel_components(points, 0.04)
    assert 50 < len(np.unique(labels)) < 1500
    assert _same_partition(labels, _reference_components(points, 0.04))


def test_diagonal_neighbours_connect_and_a_gap_separates():
    points = np.array([[0.05, 0.05, 0.05], [0.15, 0.15, 0.15], [0.35, 0.35, 0.35]])  # corner-touching, then a gap
    labels = voxel_components(points, 0.1)
    assert labels[0] == labels[1] != labels[2]


def _chair_points(x: float, rng: np.random.Generator, spacing: float = 0.01, leg_gap: float = 0.0):
    """Surface points of a box chair; the first leg is detached by ``leg_gap`` metres (occlusion cut)."""
    parts = chair(x, 0.0).parts
    points, is_leg = [], []
    for index, (low, high) in enumerate(parts):
        if index == 2:
            high = high.copy()
            high[2] -= leg_gap
        extent = high - low
        count = max(50, int(2 * (extent[0] * extent[1] + extent[1] * extent[2] + extent[0] * extent[2]) / spacing ** 2))
        areas = np.array([extent[1] * extent[2], extent[0] * extent[2], extent[0] * extent[1]])
        face = rng.choice(3, size=count, p=areas / areas.sum())  # uniform density over the surface
        sample = low + rng.random((count, 3)) * extent
        sample[np.arange(count), face] = np.where(rng.random(count) < 0.5, low[face], high[face])
        points.append(sample), is_leg.append(np.full(count, index == 2))
    return np.concatenate(points), np.concatenate(is_leg)


def test_detached_legs_survive_when_merged_before_the_size_filter():
    """METHOD.md trap: legs cut off by 5 mm must not be deleted before healing."""
    rng = np.random.default_rng(0)
    chairs = [_chair_points(1.0 * k, rng, leg_gap=0.02) for k in range(5)]
    points = np.concatenate([c[0] for c in chairs])
    is_leg = np.concatenate([c[1] for c in chairs])
    owner = np.concatenate([np.full(len(c[0]), k) for k, c in enumerate(chairs)])
    voxel = 2.5 * median_spacing(points)
    raw = voxel_components(points, voxel)
    assert not set(raw[is_leg]) & set(raw[~is_leg])  # every cut leg is its own component
    n_min = int(np.bincount(raw).max() * 0.5)
    assert (np.bincount(raw)[raw[is_leg]] < n_min).all()  # and a small one
    merged, record = attach_fragments(points, raw, n_min, gap=0.05)
    assert len(np.unique(merged)) == 5 and sum(len(v) for v in record.values()) >= 5
    assert _same_partition(merged, owner)  # every leg joined its own chair
    paper = np.where(np.bincount(raw)[raw] < n_min, -1, raw)
    assert (paper[is_leg] == -1).all()  # the paper's order deletes every leg


def _lifted_folder(tmp_path, points, name="chair"):
    folder = tmp_path / "lifted"
    folder.mkdir(exist_ok=True)
    np.savez(folder / f"{name}.npz", points=points.astype(np.float32),
             colors=np.zeros((len(points), 3), np.uint8), index=np.arange(len(points)))
    return folder


@pytest.mark.parametrize("stage_order, legs_kept", [("after-merge", True), ("before-merge", False), ("keep", True)])
def test_stage_orders_of_filtering(tmp_path, stage_order, legs_kept):
    rng = np.random.default_rng(1)
    chairs = [_chair_points(1.0 * k, rng, leg_gap=0.04) for k in range(3)]  # 4 cm cut, delta_gap 5 cm
    points = np.concatenate([c[0] for c in chairs])
    is_leg = np.concatenate([c[1] for c in chairs])
    stray = rng.uniform([0, 2, 0], [0.05, 2.05, 0.05], size=(20, 3))  # a floater blob far from every chair
    folder = _lifted_folder(tmp_path, np.concatenate([points, stray]))
    params = InstanceParams(min_points={"chair": 1500}, min_points_stage=stage_order)
    out = instance(stage_context("instance", {"lifted": folder}, tmp_path / "work"), params)["instances"]
    labels = np.load(out / "chair.npz")["labels"]
    document = json.loads((out / "instances.json").read_text())["chair"]
    assert (labels[:len(points)][is_leg] >= 0).all() == legs_kept
    big = [i for i in document["instances"] if not i["small"]]
    assert len(big) == 3 and document["voxel_rule"] == "spacing" and document["voxel_size_m"] > 0
    if stage_order == "keep":
        assert (labels[len(points):] >= 0).all() and any(i["small"] for i in document["instances"])
    else:
        assert (labels[len(points):] == -1).all() and len(document["instances"]) == 3
    for item in document["instances"]:
        member = np.concatenate([points, stray])[labels == item["id"]]
        assert item["points"] == len(member) and np.allclose(item["bbox_min"], member.min(axis=0), atol=1e-3)


def test_level_rule_records_its_voxel(tmp_path):
    points, _ = _chair_points(0.0, np.random.default_rng(2))
    out = instance(stage_context("instance", {"lifted": _lifted_folder(tmp_path, points)}, tmp_path / "w"),
                   InstanceParams(voxel_rule="level", level=6, min_points={"chair": 100}))["instances"]
    record = json.loads((out / "instances.json").read_text())["chair"]
    assert record["voxel_size_m"] == pytest.approx(float(np.ptp(points, axis=0).max()) / 64, rel=1e-4)


def test_missing_category_is_an_error(tmp_path):
    points, _ = _chair_points(0.0, np.random.default_rng(2))
    with pytest.raises(InputError, match="table"):
        instance(stage_context("instance", {"lifted": _lifted_folder(tmp_path, points)}, tmp_path / "w"),
                 InstanceParams(categories=["table"]))


def test_an_empty_category_passes_lift_warnings_on(tmp_path):
    """A category lift left empty comes out with no instance, and lift's warning lines reach warnings.json."""
    lifted = _lifted_folder(tmp_path, _chair_points(1.0, np.random.default_rng(2), leg_gap=0.0)[0])
    np.savez(lifted / "table.npz", points=np.zeros((0, 3), np.float32), colors=np.zeros((0, 3), np.uint8))
    line = "lift: category 'table' lifted to no points (no masks in any view)"
    (lifted / "lift.json").write_text(json.dumps({"empty": ["table"], "warnings": [line]}))
    out = instance(stage_context("instance", {"lifted": lifted}, tmp_path / "w"), InstanceParams())["instances"]
    assert json.loads((out / "warnings.json").read_text()) == [line]
    document = json.loads((out / "instances.json").read_text())
    assert document["table"]["instances"] == [] and len(document["chair"]["instances"]) >= 1
