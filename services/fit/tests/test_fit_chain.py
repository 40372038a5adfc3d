"""Fit on real upstream outputs: `roomflow run` with services/fit/accuracy_chain.yaml (oracle poses,
oracle dense cloud with noise and floaters, oracle masks with default corruption -> lift -> instance
-> fit) on the tiny preset and a small tiered room, scored by roomflow.evaluate against the capture's
truth: the issue's targets."""

from __future__ import annotations

import pytest

from roomflow.core.contracts.scene import Scene
from roomflow.evaluate.scoring import evaluate_scenes
from roomflow.fit.measure_upstream import ACCURACY_CHAIN
from roomflow.core.runs.config import load_run_config
from roomflow.workflow.run import run_capture
from roomflow.synth.generate import SynthParams, synthesize

pytestmark = pytest.mark.slow


def test_tiny_through_the_real_chain_meets_the_targets(tmp_path):
    capture = tmp_path / "capture"
    synthesize(SynthParams(preset="tiny", frames=10, width=1024, video=False), capture)
    run_capture(capture, tmp_path / "run", load_run_config(ACCURACY_CHAIN))
    truth = Scene.model_validate_json((capture / "truth" / "scene.json").read_text())
    report = evaluate_scenes(truth, Scene.model_validate_json((tmp_path / "run" / "scene.json").read_text()))
    chair, table = report.categories["chair"], report.categories["table"]
    assert chair.count_error == 0 and table.count_error == 0 and chair.matched == chair.true_count
    assert chair.centre_error_cm.median <= 3 and chair.centre_error_cm.p95 <= 8
    assert all(m.yaw_error_deg <= 10 for m in chair.matches)
    assert table.size_error_cm.max <= 3
    assert report.shell.max_abs_error_pct <= 1
    assert set(report.patches) == {"supply", "exhaust"}
    for kind, patches in report.patches.items():
        assert patches.count_error == 0 and patches.centre_error_cm.max <= 10, kind


SMALL_TIERED = {  # three 0.95 m x 0.25 m steps of six sled chairs behind a front table
    "name": "small-tiered", "size": [6.0, 6.5, 3.5],
    "layouts": [{"kind": "tier-seats", "tiers": 3, "start_y": 2.5, "depth_m": 0.95, "rise_m": 0.25,
                 "seats_per_row": 6, "seat_pitch_m": 0.6, "aisle_m": 1.0, "seat_offset_m": 0.4,
                 "chair_template": "chair-sled", "facing": "-y"}],
    "objects": [{"category": "table", "procedural": {"top_length": 1.4, "top_width": 0.7, "height": 0.76},
                 "position": [3.0, 1.2]}],
    "yaw_jitter_deg": 3.0, "position_jitter_m": 0.015,
    "vents": [{"kind": "supply", "centre": [3.0, 3.0]}, {"kind": "exhaust", "centre": [0.6, 0.4]}],
    "markers_per_wall": 4, "marker_size_m": 0.25, "frames": 24,
}


def test_a_small_tiered_room_through_the_real_chain_counts_every_chair_once(tmp_path):
    capture = tmp_path / "capture"
    synthesize(SynthParams(spec=SMALL_TIERED, frames=24, width=1024, video=False), capture)
    run_capture(capture, tmp_path / "run", load_run_config(ACCURACY_CHAIN))
    truth = Scene.model_validate_json((capture / "truth" / "scene.json").read_text())
    scene = Scene.model_validate_json((tmp_path / "run" / "scene.json").read_text())
    report = evaluate_scenes(truth, scene)
    chair = report.categories["chair"]
    assert chair.true_count == 18 and chair.count_error == 0 and chair.matched == 18
    assert chair.centre_error_cm.p95 <= 8 and all(m.yaw_error_deg <= 10 for m in chair.matches)
    assert scene.shell.kind == "tiered" and len(scene.shell.tiers) == 3
    assert report.shell.max_abs_error_pct <= 1
