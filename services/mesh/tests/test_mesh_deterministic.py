"""Two runs of the same mesh step (other stores, other work folders) give the same case tree: the
OpenFOAM logs (dates, hosts, PIDs, case paths, times) and step timings live in the ``logs`` and
``mesh_report`` outputs, outside the case, so the solve step's cache key depends only on the inputs."""

from __future__ import annotations

import json

from roomflow.core.local_run import run_stage_locally
from roomflow.testing.scenes import tiny_room_scene

PARAMS = {"configuration": "occupants", "preset": "coarse", "base_cell_m": 0.3}


def test_two_mesh_runs_give_one_case_hash(tmp_path, monkeypatch):
    monkeypatch.setenv("WM_PROJECT_DIR", "/usr/share/openfoam")
    (tmp_path / "scene.json").write_text(tiny_room_scene().model_dump_json())
    first, second = (run_stage_locally("mesh", {"scene": tmp_path / "scene.json"}, PARAMS, tmp_path / run)
                     for run in ("a", "b"))
    assert first.refs["case"].sha256 == second.refs["case"].sha256
    assert not (first.outputs["case"] / "logs").exists() and not (first.outputs["case"] / "mesh_report.json").exists()
    assert "checkMesh" in (first.outputs["logs"] / "log.checkMesh").read_text()
    assert first.refs["logs"].sha256 != second.refs["logs"].sha256  # the logs do differ (times, paths)
    assert set(json.loads(first.outputs["mesh_report"].read_text())["seconds"]) >= {"blockMesh", "checkMesh"}
