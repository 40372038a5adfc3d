"""`roomflow run` on the tiny preset end to end: real pycolmap, SGBM stereo, real OpenFOAM."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from roomflow.core.runs.config import RunConfig
from roomflow.workflow.demo import render_capture
from roomflow.workflow.run import run_capture

pytestmark = pytest.mark.slow


def tiny_config(configurations: list[str]) -> RunConfig:
    return RunConfig(
        backends={"sfm": "colmap", "nerf": "stereo", "segment": "oracle"},
        params={"sfm": {"rig": {"size_px": 384}},
                "solve": {"iterations": 40, "end_time_constants": 1.0, "steps_per_time_constant": 15}},
        configurations=configurations, mesh_preset="coarse")


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> tuple[Path, Path]:
    out = tmp_path_factory.mktemp("run")
    capture = render_capture(out, "tiny", frames=10, width=1024, seed=0)
    run_capture(capture, out, tiny_config(["empty", "chairs+tables"]))
    return capture, out


def test_report_has_reconstruction_and_metrics(tiny_run) -> None:
    _, out = tiny_run
    report = json.loads((out / "report.json").read_text())
    assert (out / "report.html").stat().st_size > 2000
    steps = {s["step"]: s for s in report["summary"]["stages"]}
    assert {"ingest", "sfm", "nerf", "segment", "lift", "instance", "fit", "evaluate", "mesh-empty",
            "solve-empty", "mesh-chairs+tables", "solve-chairs+tables", "metrics"} <= set(steps)
    assert all(s["ok"] for s in steps.values())
    assert steps["sfm"]["figures"]["registered_share"] >= 0.9
    evaluation = report["evaluation"]
    assert evaluation["categories"]["chair"]["true_count"] == 4
    assert evaluation["shell"]["max_abs_error_pct"] < 2.0  # levelled, scaled, walls found
    for kind in ("supply", "exhaust"):  # vents voted on the ceiling plane, then meshed as patches
        assert evaluation["patches"][kind]["matched"] == 1
        assert evaluation["patches"][kind]["centre_error_cm"]["median"] < 10
    configurations = report["metrics"]["configurations"]
    assert set(configurations) == {"empty", "chairs+tables"}
    true_volume = 3.0 * 3.5 * 2.6
    for configuration in configurations.values():
        # the coarse snapped mesh of the reconstructed shell (furniture removed) holds the room's air within 10 %
        assert abs(configuration["volume_m3"] - true_volume) / true_volume < 0.10
        assert configuration["mass_balance"]["closes"]
        assert configuration["monitors"][0]["t50_s"] is None or configuration["monitors"][0]["t50_s"] > 0
    for picture in report["pictures"]:
        assert (out / picture).stat().st_size > 1000
    html = (out / "report.html").read_text()
    assert "Reconstruction accuracy" in html and "chairs+tables" in html


def test_changed_configuration_reruns_only_cfd(tiny_run) -> None:
    capture, out = tiny_run
    manifest, summary = run_capture(capture, out, tiny_config(["empty", "chairs"]))
    recomputed = {s.step for s in summary.stages if not s.cached}
    assert recomputed == {"mesh-chairs", "solve-chairs", "metrics"}
