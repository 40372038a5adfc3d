"""mesh -> solve through the real runner and a folder store (stage contracts, read-only inputs)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from roomflow.testing.scenes import tiny_room_scene
from roomflow.core.runner import PipelineSpec, Step, run_pipeline
from roomflow.core.store.folder import FolderStore

pytestmark = pytest.mark.slow


def test_tiered_room_meshes_and_solves_on_two_ranks_through_the_runner(tmp_path):
    scene = tiny_room_scene(tiered=True)
    store = FolderStore(tmp_path / "store")
    given = {"scene": store.put_bytes(scene.model_dump_json().encode(), name="scene.json")}
    spec = PipelineSpec(steps=[
        Step(id="mesh", stage="mesh", inputs={"scene": "@scene"},
             params={"configuration": "empty", "preset": "coarse", "base_cell_m": 0.15}),
        Step(id="solve", stage="solve", inputs={"case": "mesh.case"},
             params={"iterations": 15, "scalar_end_time_s": 10.0, "scalar_dt_s": 2.0, "ranks": 2}),
    ])
    manifest = run_pipeline(spec, store, given, manifest_path=tmp_path / "manifest.json")
    mesh_result, solve_result = (record.result for record in manifest.steps)
    assert mesh_result.ok and solve_result.ok
    report = json.loads(store.get_bytes(mesh_result.outputs["mesh_report"]))
    # the tier step is cut out of the air: the meshed volume is the shell's (which subtracts tiers)
    assert report["total_volume_m3"] == pytest.approx(scene.shell.volume, rel=0.01)
    assert report["total_volume_m3"] < 2.0 * 1.6 * 1.5 - 0.9 * (2.0 * 0.4 * 0.2)
    members = store.tree_members(solve_result.outputs["results"])
    info = json.loads(store.get_bytes(members["case_info.json"]))
    assert info["scalar_end_time_s"] == 10.0 and info["simple_iterations"] == 15
    assert "tiers" in report["patch_faces"] and info["ranks"] == 2
    # the decomposed scalar run conserves C: removed = integral of the outlet flux
    average = np.loadtxt(store.materialize(members["volume_average.csv"], tmp_path / "va.csv"), delimiter=",", skiprows=1)
    flux = np.loadtxt(store.materialize(members["outlet_flux.csv"], tmp_path / "fl.csv"), delimiter=",", skiprows=1)
    removed = info["volume_m3"] * (1 - average[-1, 1])
    assert np.sum(flux[1:, -1] * np.diff(flux[:, 0])) == pytest.approx(removed, rel=0.01)
