"""lift: projection, depth band, culling invariance, bad input, and precision/recall on box scenes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from roomflow.core.contracts.cameras import CameraSet
from roomflow.core.contracts.loading import load_model
from roomflow.core.errors import InputError
from roomflow.core.formats.cloud import make_cloud, open_cloud, save_cloud, xyz_of
from roomflow.core.formats.masks import read_index
from roomflow.testing.boxscene import build_case
from roomflow.testing.stages import stage_context
from roomflow.lift.evaluation import point_truth, precision_recall
from roomflow.lift.lifting import _band_keep
from roomflow.lift.projection import ViewProjector
from roomflow.lift.stage import LiftParams, lift
from roomflow.segment.stage import SegmentParams, segment


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    root = tmp_path_factory.mktemp("lift")
    case = build_case(root, frames=12, points_per_frame=10000)
    masks = segment(stage_context("segment", {"cameras": case.cameras, "capture": case.capture}, root / "segment"),
                    SegmentParams(backend="oracle"))["masks"]
    return case, masks


def _lift(case, masks, work, **changes):
    params = LiftParams(**changes)
    ctx = stage_context("lift", {"cloud": case.cloud, "cameras": case.cameras, "masks": masks}, work)
    return lift(ctx, params), ctx


def test_projection_matches_the_camera_contract(case):
    case, _ = case
    view = load_model(CameraSet, case.cameras).views[3]
    xyz = xyz_of(open_cloud(case.cloud))[:5000]
    flat, depth, col = ViewProjector.of(view).pixels(np.ascontiguousarray(xyz.T))
    uv, expected_depth = view.project(xyz.astype(np.float64))
    inside = (expected_depth > 1e-3) & (uv[:, 0] >= 0) & (uv[:, 0] < view.width) & (uv[:, 1] >= 0) & (uv[:, 1] < view.height)
    assert inside.sum() > 100
    assert np.array_equal(flat >= 0, inside)
    expected = np.floor(uv[inside, 1]).astype(int) * view.width + np.floor(uv[inside, 0]).astype(int)
    assert np.mean(flat[inside] == expected) > 0.999  # float32 rounding at pixel edges only
    assert np.allclose(depth[inside], expected_depth[inside], rtol=1e-5)


def test_depth_band_drops_the_far_tail_of_each_patch_and_floors_mad():
    rng = np.random.default_rng(1)
    near = 1.0 + rng.normal(scale=0.01, size=90)
    far = np.full(10, 3.0)
    patch = np.r_[np.zeros(100, int), np.ones(5, int)]
    depth = np.r_[near, far, np.full(5, 2.0)]  # patch 1: all the same depth (MAD 0)
    keep = _band_keep(patch, depth, sigma=0.75, mad_floor=0.005)
    assert not keep[90:100].any() and keep[:90].mean() > 0.4 and keep[100:].all()
    median = np.median(depth[:100])
    band = 0.75 * max(np.median(np.abs(depth[:100] - median)), 0.005)
    assert np.array_equal(keep[:100], np.abs(depth[:100] - median) <= band)


def test_culling_and_block_size_do_not_change_votes_or_result(case, tmp_path):
    case, masks = case
    small, small_ctx = _lift(case, masks, tmp_path / "a", block_points=1024)
    big, big_ctx = _lift(case, masks, tmp_path / "b", block_points=10_000_000)
    assert small_ctx.figures["culled_fraction"] > 0.3 > big_ctx.figures["culled_fraction"]
    assert small_ctx.figures["point_views"] < big_ctx.figures["point_views"]
    for category in ("chair", "table"):
        assert np.array_equal(np.load(small["votes"] / f"{category}.npy"), np.load(big["votes"] / f"{category}.npy"))
        assert np.array_equal(np.load(small["lifted"] / f"{category}.npz")["index"],
                              np.load(big["lifted"] / f"{category}.npz")["index"])


def test_votes_count_views_whose_masks_hold_the_point(case, tmp_path):
    case, masks = case
    out, _ = _lift(case, masks, tmp_path)
    votes = np.load(out["votes"] / "chair.npy")
    cameras = load_model(CameraSet, case.cameras)
    xyz = xyz_of(open_cloud(case.cloud))
    probe = np.random.default_rng(0).choice(np.flatnonzero(case.truth_of("chair")), 50, replace=False)
    from roomflow.core.formats.masks import read_view_labels

    expected = np.zeros(len(probe), int)
    for view in cameras.views:
        uv, depth = view.project(xyz[probe].astype(np.float64))
        labels = read_view_labels(masks, view.name, "chair")
        ok = (depth > 1e-3) & (uv[:, 0] >= 0) & (uv[:, 0] < view.width) & (uv[:, 1] >= 0) & (uv[:, 1] < view.height)
        rows, cols = np.floor(uv[ok, 1]).astype(int), np.floor(uv[ok, 0]).astype(int)
        expected[ok] += labels[rows, cols] > 0
    assert np.mean(votes[probe] == expected) > 0.97  # float32 vs float64 at pixel edges


def test_oracle_masks_lift_chairs_and_tables_against_truth(case, tmp_path):
    """The published consensus (no vote ratio), 12 frames x 8 views, default corruption. tau_mv is a count of
    views: with 96 views (the paper had 664) chairs need 8 and tables 9 to reject the background."""
    case, masks = case
    rules = {**LiftParams().rules, "chair": {"patch_px": 32, "sigma": 0.75, "tau_mv": 8, "min_vote_ratio": 0},
             "table": {"patch_px": 48, "sigma": 1.25, "tau_mv": 9, "min_vote_ratio": 0}}
    out, ctx = _lift(case, masks, tmp_path, rules=rules)
    truth = point_truth(xyz_of(open_cloud(case.cloud)), case.capture)
    surface = case.truth_instance >= 0
    assert np.mean(truth.instance[surface] == case.truth_instance[surface]) > 0.99  # truth by depth agrees
    figures = {}
    for category in ("chair", "table"):
        index = np.load(out["lifted"] / f"{category}.npz")["index"]
        figures[category] = precision_recall(index, case.truth_of(category))
    assert figures["chair"][0] >= 0.95 and figures["chair"][1] >= 0.6, figures
    assert figures["table"][0] >= 0.95 and figures["table"][1] >= 0.95, figures
    summary = json.loads((out["lifted"] / "lift.json").read_text())
    assert summary["categories"]["chair"]["tau_mv"] == 8


def test_mask_views_not_in_the_cameras_are_an_error(case, tmp_path):
    case, masks = case
    cameras = load_model(CameraSet, case.cameras)
    renamed = cameras.model_copy(update={"views": [v.model_copy(update={"name": "other_" + v.name}) for v in cameras.views]})
    path = tmp_path / "cameras.json"
    path.write_text(renamed.model_dump_json())
    with pytest.raises(InputError, match="not in the camera set"):
        lift(stage_context("lift", {"cloud": case.cloud, "cameras": path, "masks": masks}, tmp_path), LiftParams())


def test_a_cloud_outside_every_frustum_is_an_error(case, tmp_path):
    case, masks = case
    cameras = load_model(CameraSet, case.cameras)
    downward = cameras.model_copy(update={"views": [v for v in cameras.views[:16] if v.name[-1] in "0123"]})
    (tmp_path / "down.json").write_text(downward.model_dump_json())
    masks = segment(stage_context("segment", {"cameras": tmp_path / "down.json", "capture": case.capture},
                                  tmp_path / "s"), SegmentParams(backend="oracle"))["masks"]
    above = xyz_of(open_cloud(case.cloud))[:2000] + np.float32([0, 0, 1000])  # straight up: no downward view
    save_cloud(tmp_path / "above.npy", make_cloud(above))
    with pytest.raises(InputError, match="outside every frustum"):
        lift(stage_context("lift", {"cloud": tmp_path / "above.npy", "cameras": tmp_path / "down.json",
                                    "masks": masks}, tmp_path), LiftParams())


def test_an_empty_category_is_a_warning_never_an_abort(case, tmp_path):
    """A category no point reaches (a cloud category, and a ceiling one whose rule the old warning looked up
    in the cloud rules: KeyError 'vent') comes out empty with one warning line in lift.json."""
    case, masks = case
    rules = {**LiftParams().rules, "chair": {"patch_px": 32, "sigma": 0.75, "tau_mv": 10_000},
             "vent": {"patch_px": 48, "sigma": 1.25, "tau_mv": 10_000, "surface": "ceiling"}}
    categories = [c for c in ("chair", "table", "vent") if c in read_index(masks).categories]
    out, ctx = _lift(case, masks, tmp_path, rules=rules, categories=categories)
    summary = json.loads((out["lifted"] / "lift.json").read_text())
    empty = [c for c in ("chair", "vent") if c in categories]
    assert summary["empty"] == empty and len(summary["warnings"]) == len(empty)
    assert "'chair' lifted to no points" in summary["warnings"][0] and "tau_mv=10000" in summary["warnings"][0]
    assert len(np.load(out["lifted"] / "chair.npz")["points"]) == 0
    assert summary["categories"]["table"]["points"] > 0 and ctx.figures["empty_categories"] == len(empty)
    with pytest.raises(InputError, match="not in the mask set"):
        _lift(case, masks, tmp_path / "b", categories=["sofa"])
    assert "person" in read_index(masks).categories


def test_vote_ratio_rejects_the_background_the_published_consensus_keeps(case, tmp_path):
    """Tables, 96 views: tau_mv = 5 alone keeps floor and chair points seen through table masks; the
    default vote ratio (votes / views whose image holds the point >= 0.5) removes them."""
    case, masks = case
    paper_rules = {**LiftParams().rules, "table": {"patch_px": 48, "sigma": 1.25, "tau_mv": 5, "min_vote_ratio": 0.0}}
    figures = {}
    for name, rules in (("default", LiftParams().rules), ("paper", paper_rules)):
        out, _ = _lift(case, masks, tmp_path / name, rules=rules, required=["table"])
        figures[name] = precision_recall(np.load(out["lifted"] / "table.npz")["index"], case.truth_of("table"))
    assert figures["paper"][0] < 0.8 and figures["default"][0] >= 0.95, figures
    assert figures["default"][1] >= 0.95, figures
