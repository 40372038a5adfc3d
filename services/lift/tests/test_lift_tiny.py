"""End to end, segment -> lift -> instance scored against truth: the synth `tiny` preset with the
oracle segmenter (default corruption), and a box scene with the onnx backend on its tiny model."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from roomflow.core.contracts.cameras import CameraSet
from roomflow.core.contracts.loading import load_model
from roomflow.instance.stage import InstanceParams, instance
from roomflow.testing.boxscene import CATEGORY_COLOURS, build_case, write_views
from roomflow.testing.stages import stage_context
from roomflow.lift.evaluation import covered_instances, precision_recall
from roomflow.lift.stage import LiftParams, lift
from roomflow.segment.stage import SegmentParams, segment

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "segment" / "tests"))


def _rules(chair_tau: int, table_tau: int) -> dict:
    """The published consensus (no vote ratio) with tau_mv set for the view count."""
    return {**LiftParams().rules, "chair": {"patch_px": 32, "sigma": 0.75, "tau_mv": chair_tau, "min_vote_ratio": 0},
            "table": {"patch_px": 48, "sigma": 1.25, "tau_mv": table_tau, "min_vote_ratio": 0}}


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("roomflow.synth.generate") is None, reason="synth not installed")
def test_tiny_oracle_precision_recall_and_coverage(tmp_path):
    """tiny, 12 frames (96 views), truth-depth cloud with 5% floaters and 3 mm noise, oracle masks, default
    lift parameters (METHOD.md's S_patch, sigma, tau_mv plus the vote ratio)."""
    from roomflow.lift.evaluate_capture import evaluate
    from roomflow.synth.generate import SynthParams, synthesize

    synthesize(SynthParams(preset="tiny", frames=12, width=512, video=False), tmp_path / "capture")
    report = evaluate(tmp_path / "capture", tmp_path / "work", size_px=160, stride=2)
    for category in ("chair", "table"):
        figures = report["categories"][category]
        assert figures["precision"] >= 0.95 and figures["recall"] >= 0.85, report
        assert figures["covered"] == figures["true_instances"] > 0, report


@pytest.mark.slow
def test_onnx_masks_lift_and_separate_the_box_scene(tmp_path):
    from test_segment_backends import _colour_model

    case = build_case(tmp_path, frames=12, points_per_frame=20000)
    write_views(case.scene, load_model(CameraSet, case.cameras), tmp_path / "views")
    prompts = ["chair", "table"]
    _colour_model(tmp_path / "model.onnx", [CATEGORY_COLOURS[c][::-1] for c in prompts])
    masks = segment(stage_context("segment", {"cameras": case.cameras, "views": tmp_path / "views"}, tmp_path / "s"),
                    SegmentParams(backend="onnx", onnx_model=str(tmp_path / "model.onnx"), categories=prompts))["masks"]
    lifted = lift(stage_context("lift", {"cloud": case.cloud, "cameras": case.cameras, "masks": masks}, tmp_path / "l"),
                  LiftParams(rules=_rules(7, 9)))["lifted"]
    out = instance(stage_context("instance", {"lifted": lifted}, tmp_path / "i"),
                   InstanceParams(min_points={"chair": 200, "table": 300}))["instances"]
    document = json.loads((out / "instances.json").read_text())
    for category in prompts:
        index = np.load(lifted / f"{category}.npz")["index"]
        precision, recall = precision_recall(index, case.truth_of(category))
        assert precision >= 0.95 and recall >= 0.7, (category, precision, recall)
        labels = np.load(out / f"{category}.npz")["labels"]
        true_ids = {k + 1 for k, o in enumerate(case.scene.objects) if o.category == category}
        assert covered_instances(labels, case.truth_instance[index]) >= true_ids, category
        assert len(document[category]["instances"]) >= len(true_ids)
