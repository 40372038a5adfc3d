"""Random rooms through the real chain (synth --random -> run -> evaluate): every room yields a scene."""

from __future__ import annotations

import json
import math

import pytest

from roomflow.fit.measure_upstream import ACCURACY_CHAIN, distribution, room_figures, run_random


@pytest.mark.slow
def test_every_random_room_of_every_kind_yields_a_scene(tmp_path, capsys):
    """Three kinds at a coarse capture (frames 2.5 m apart, 256 px, 160 px views): sparse enough that a category may come
    out empty -- a warning on the scene, never a failed room or a traceback."""
    config = tmp_path / "coarse_chain.yaml"  # the accuracy chain on 160 px views
    config.write_text(ACCURACY_CHAIN.read_text().replace("size_px: 600", "size_px: 160")
                      .replace("pixel_stride: 4", "pixel_stride: 2"))
    rows = run_random(3, "mixed", 5, 256, tmp_path, str(config), metres_per_frame=2.5)
    printed = capsys.readouterr().out
    assert "FAILED" not in printed and "Traceback" not in printed and "3 of 3 rooms ran" in printed
    assert len(rows) == 3 and "chair count error" in printed
    for kind, seed in (("classroom", 5), ("chairs", 6), ("tiered", 7)):
        scene = json.loads((tmp_path / f"run-random-{kind}-{seed}-256-2.5m-coarse_chain" / "scene.json").read_text())
        assert scene["shell"]["size"][0] > 4 and isinstance(scene["warnings"], list)
    assert all(row["shell_error_pct"] < 5 for row in rows)


def test_room_figures_and_their_distribution():
    report = {"categories": {
        "chair": {"count_error": -1, "pred_count": 3, "true_count": 4, "centre_error_cm": {"median": 2.0, "p95": 6.0},
                  "size_error_cm": {}, "matches": [{"yaw_error_deg": 3.0}, {"yaw_error_deg": 12.0}, {"yaw_error_deg": 1.0}]},
        "table": {"count_error": 0, "pred_count": 1, "true_count": 1, "centre_error_cm": {"median": 1.0, "p95": 1.0},
                  "size_error_cm": {"median": 2.5}, "matches": [{"yaw_error_deg": 0.0}]}},
        "shell": {"max_abs_error_pct": 0.4}}
    row = room_figures(report, warnings=2)
    assert row["chair_count_error"] == 1 and row["chairs"] == "3/4" and row["warnings"] == 2
    assert row["chair_yaw_within_10_pct"] == pytest.approx(200 / 3) and row["table_size_median_cm"] == 2.5
    other = {**row, "chair_count_error": 0.0, "chair_yaw_within_10_pct": 100.0, "table_centre_median_cm": math.nan}
    text = distribution([row, other])
    assert "chair count error" in text and " 0.50 " in text and " 66.67" in text  # median 0.5, worst yaw 66.7 %
