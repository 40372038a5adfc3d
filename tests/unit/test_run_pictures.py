"""The report's plan view says what its colours mean: a legend entry per category, low confidence, vents."""

from __future__ import annotations

from roomflow.core.runs.pictures import _legend_handles, top_view_png
from roomflow.testing.scenes import tiny_room_scene


def test_plan_view_legend_names_every_kind_drawn(tmp_path) -> None:
    scene = tiny_room_scene()
    scene.objects[0].flags = ["low_confidence"]
    labels = [handle.get_label() for handle in _legend_handles(scene, {"chair": "tab:blue", "table": "tab:orange"})]
    assert labels == ["chair", "table", "low confidence", "exhaust vent", "supply vent", "monitor"]
    assert top_view_png(None, scene, tmp_path / "plan.png").stat().st_size > 5000
