"""A cached re-run shows the seconds each stage took when it ran, marked cached (not 0 s)."""

from __future__ import annotations

from pathlib import Path

from roomflow.core.runner import PipelineSpec, Step, run_pipeline
from roomflow.core.store.folder import FolderStore
from roomflow.core.runs.report import render_html


def _spec() -> PipelineSpec:
    return PipelineSpec(steps=[
        Step(id="sample", stage="samplecloud", params={"points": 20_000, "room_size": [3, 4, 2.5]}),
        Step(id="down", stage="voxeldown", inputs={"cloud": "sample.cloud"}, params={"voxel_m": 0.1}),
    ])


def test_cached_results_keep_the_original_seconds(tmp_path: Path) -> None:
    store = FolderStore(tmp_path / "store")
    first = run_pipeline(_spec(), store)
    again = run_pipeline(_spec(), store)
    for before, after in zip(first.steps, again.steps):
        assert after.result.cached and after.result.wall_seconds == 0.0
        assert after.result.original_wall_seconds == before.result.wall_seconds > 0
    third = run_pipeline(_spec(), store)  # a cache hit of a cache hit still knows the first run's time
    assert [r.result.original_wall_seconds for r in third.steps] == [r.result.wall_seconds for r in first.steps]


def test_report_shows_cached_stage_times(tmp_path: Path) -> None:
    stages = [{"step": "mesh-empty", "stage": "mesh", "backend": None, "ok": True, "cached": True, "wall_seconds": 0.0,
               "original_seconds": 41.26, "figures": {}, "error": None}]
    summary = {"capture": "c", "out": "o", "run_id": "r", "stages": stages, "total_seconds": 2.0}
    page = render_html({"summary": summary, "backends": {}, "configurations": [], "metrics": None},
                       {"pictures": []})
    assert "41.3 (cached)" in page and "41 s of stage time served from the cache" in page


def test_report_numbers_are_rounded_with_units() -> None:
    """Seconds to 0.1 s (whole above 100 s) and the t50 change in % (it printed 0.7746 s and -0.3077)."""
    from roomflow.core.runs.report import _metrics_rows, _stage_seconds

    assert _stage_seconds({"cached": False, "wall_seconds": 0.7746}) == "0.8"
    assert _stage_seconds({"cached": False, "wall_seconds": 180.34}) == "180"
    metrics = {"what_if": [{"configuration": "a", "monitor_id": "m", "t50_s": 96.85, "t80_s": 1, "t90_s": 2,
                            "auc_s": 3, "c_star_end": 0.04, "mean_age_s": 150, "air_changes_per_hour": 20.6,
                            "t50_change_vs_baseline": -0.3077}], "configurations": {}}
    assert _metrics_rows(metrics)[0]["t50 vs baseline"] == "-30.8 %"
