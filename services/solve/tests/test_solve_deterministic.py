"""Two runs of the same solve step (other stores, other work folders) give the same ``results``
tree: the OpenFOAM logs (dates, hosts, PIDs, paths) and wall/CPU times live in the ``logs`` and
``timings`` outputs, outside the results, so the metrics step's cache key depends only on the inputs."""

from __future__ import annotations

import json

from roomflow.core.local_run import run_stage_locally
from roomflow.testing.scenes import tiny_room_scene

MESH = {"configuration": "occupants", "preset": "coarse", "base_cell_m": 0.3}
SOLVE = {"iterations": 15, "end_time_constants": 0.3, "steps_per_time_constant": 10}


def test_two_solve_runs_give_one_results_hash(tmp_path, monkeypatch):
    monkeypatch.setenv("WM_PROJECT_DIR", "/usr/share/openfoam")
    (tmp_path / "scene.json").write_text(tiny_room_scene().model_dump_json())
    meshed = run_stage_locally("mesh", {"scene": tmp_path / "scene.json"}, MESH, tmp_path / "mesh")
    first, second = (run_stage_locally("solve", {"case": meshed.outputs["case"]}, SOLVE, tmp_path / run)
                     for run in ("a", "b"))
    assert first.refs["results"].sha256 == second.refs["results"].sha256
    results = first.outputs["results"]
    assert not (results / "logs").exists()
    info = json.loads((results / "case_info.json").read_text())
    assert "wall_seconds" not in info and not any(key.startswith(("seconds_per", "cpu_seconds")) for key in info)
    assert 1 <= info["simple_iterations"] <= 15  # a serial run's iteration count is deterministic: it stays
    assert any(p.name.startswith("log.simpleFoam") for p in first.outputs["logs"].iterdir())
    assert first.refs["logs"].sha256 != second.refs["logs"].sha256  # the logs do differ (times, paths)
    timings = json.loads(first.outputs["timings"].read_text())
    assert {"simple", "scalar", "case_write", "log_parse"} <= set(timings["wall_seconds"])
    assert timings["seconds_per_simple_iteration"] > 0
