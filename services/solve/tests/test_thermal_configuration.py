"""A configuration the scene flags ``thermal`` is meshed castellated and solved buoyant; one flagged
off is solved isothermal, in the same run with the same (non-thermal) stage params: the flag
travels scene.json -> mesh (roomflow_case.json) -> solve -> metrics (what-if rows)."""

from __future__ import annotations

import json

import pytest

from roomflow.core.contracts.scene import Configuration
from roomflow.core.runner import PipelineSpec, Step, run_pipeline
from roomflow.core.store.folder import FolderStore
from roomflow.testing.scenes import tiny_room_scene

pytestmark = pytest.mark.slow
MESH = {"preset": "coarse", "base_cell_m": 0.15}
SOLVE = {"iterations": 40, "scalar_end_time_s": 10.0, "scalar_dt_s": 2.0, "age_field": False}


def test_the_scene_flag_picks_the_buoyant_or_the_isothermal_solve(tmp_path):
    scene = tiny_room_scene()
    people = scene.configuration("occupants")
    scene.configurations = [people.model_copy(update={"name": "warm", "thermal": True}),
                            people.model_copy(update={"name": "cold", "thermal": False})]
    assert Configuration.model_validate_json(scene.configurations[0].model_dump_json()).thermal is True
    store = FolderStore(tmp_path / "store")
    steps = []
    for name in ("warm", "cold"):
        steps += [Step(id=f"mesh-{name}", stage="mesh", inputs={"scene": "@scene"}, params={**MESH, "configuration": name}),
                  Step(id=f"solve-{name}", stage="solve", inputs={"case": f"mesh-{name}.case"}, params=SOLVE)]
    steps.append(Step(id="metrics", stage="metrics", params={"baseline_configuration": "cold"},
                      inputs={"scene": "@scene", "results:warm": "solve-warm.results",
                              "results:cold": "solve-cold.results"}))
    given = {"scene": store.put_bytes(scene.model_dump_json().encode(), name="scene.json")}
    manifest = run_pipeline(PipelineSpec(steps=steps), store, given, manifest_path=tmp_path / "manifest.json")
    assert all(record.result.ok for record in manifest.steps), [r.result.error for r in manifest.steps]

    def member(step: str, output: str, name: str) -> dict:
        return json.loads(store.get_bytes(store.tree_members(manifest.output(step, output))[name]))

    warm_case, cold_case = member("mesh-warm", "case", "roomflow_case.json"), member("mesh-cold", "case", "roomflow_case.json")
    assert warm_case["thermal"] is True and warm_case["snapped"] is False  # castellated although snap defaults on
    assert cold_case["thermal"] is False and cold_case["snapped"] is True
    warm, cold = member("solve-warm", "results", "case_info.json"), member("solve-cold", "results", "case_info.json")
    assert warm["physics"] == "thermal" and warm["steady_application"] == "buoyantBoussinesqSimpleFoam"
    assert warm["energy_balance"]["heat_in_w"] == pytest.approx(70.0)  # the seated occupant, ASHRAE very light work
    assert cold["physics"] == "isothermal" and cold["steady_application"] == "simpleFoam"
    metrics = json.loads(store.get_bytes(manifest.output("metrics", "metrics")))
    assert {row["configuration"]: row["physics"] for row in metrics["what_if"]} == {"warm": "thermal", "cold": "isothermal"}
