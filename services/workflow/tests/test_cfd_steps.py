"""CFD steps of a run: `--thermal` (RunConfig.thermal / whatif --thermal) makes every configuration's solve
buoyant and its mesh castellated; run config mesh_convergence brings a validate-mesh GCI to metrics."""

from __future__ import annotations

from roomflow.core.runs.config import RunConfig, validate_run_config
from roomflow.core.runs.plan import build_pipeline, cfd_steps, with_thermal


def _params(spec, stage: str) -> list[dict]:
    return [step.params for step in spec.steps if step.stage == stage]


def test_run_thermal_sets_every_solve_and_mesh() -> None:
    config = validate_run_config(RunConfig(thermal=True, params={"solve": {"thermal": {"supply_temperature_c": 16}}}))
    spec = build_pipeline(config, has_truth=False)
    solves, meshes = _params(spec, "solve"), _params(spec, "mesh")
    assert len(solves) == len(meshes) == 2
    assert all(p["thermal"] == {"supply_temperature_c": 16, "enabled": True} for p in solves)
    assert all(p["snap"] is False for p in meshes)
    plain = build_pipeline(validate_run_config(RunConfig()), has_truth=False)
    assert all("thermal" not in p for p in _params(plain, "solve")) and all("snap" not in p for p in _params(plain, "mesh"))


def test_whatif_thermal_and_an_explicit_snap() -> None:
    steps = cfd_steps("@scene", ["a"], {"preset": "coarse"}, with_thermal({"iterations": 9}, True))
    assert steps[0].params["snap"] is False and steps[1].params["thermal"] == {"enabled": True}
    kept = cfd_steps("@scene", ["a"], {"snap": True}, with_thermal({}, True))
    assert kept[0].params["snap"] is True  # given: the solve then refuses the snapped mesh with its fix


def test_a_validate_mesh_gci_reaches_the_metrics_params(tmp_path) -> None:
    import json

    import pytest

    from roomflow.core.errors import InputError

    summary = {"preset": "coarse", "configuration": "empty", "t50_volume_gci": 0.031, "refinement_ratio": 1.45,
               "runs": [{"base_cell_m": 0.2}, {"base_cell_m": 0.29}, {"base_cell_m": 0.4205}]}
    (tmp_path / "mc.json").write_text(json.dumps(summary))
    spec = build_pipeline(validate_run_config(RunConfig(mesh_convergence=[str(tmp_path / "mc.json")])), False)
    assert _params(spec, "metrics") == [{"gci_t50": {"empty": 0.031}}]
    summary["runs"][0]["base_cell_m"] = 0.2 / 1.45 ** 2  # validated with the preset's own base cell: finer meshes
    (tmp_path / "mc.json").write_text(json.dumps(summary))
    with pytest.raises(InputError) as caught:
        build_pipeline(validate_run_config(RunConfig(mesh_convergence=[str(tmp_path / "mc.json")])), False)
    assert "finest mesh" in str(caught.value) and "--base-cell 0.4205" in caught.value.hint


def test_the_dense_step_gets_the_frames_when_its_backend_cuts_from_them() -> None:
    def nerf_inputs(config: RunConfig) -> dict:
        spec = build_pipeline(validate_run_config(config), has_truth=False)
        return next(step.inputs for step in spec.steps if step.stage == "nerf")

    assert "frames" not in nerf_inputs(RunConfig(backends={"nerf": "stereo"}))
    assert nerf_inputs(RunConfig(backends={"nerf": "multiview"}))["frames"] == "ingest.frames"
    assert nerf_inputs(RunConfig(backends={"nerf": "stereo"}, params={"nerf": {"view_size_px": 640}}))["frames"] \
        == "ingest.frames"


def test_a_scene_submitted_to_the_fleet_gets_the_same_cfd_steps_as_a_run(tmp_path) -> None:
    """`roomflow submit scene.json --config C`: thermal and mesh_convergence as in `roomflow run` (the
    submission once built its steps without them: an isothermal, GCI-less run of a thermal config)."""
    import json

    from roomflow.core.runs.client import scene_submission
    from roomflow.core.store.folder import FolderStore
    from roomflow.testing.scenes import tiny_room_scene

    summary = {"preset": "coarse", "configuration": "empty", "t50_volume_gci": 0.02, "refinement_ratio": 1.45,
               "runs": [{"base_cell_m": 0.2}]}
    (tmp_path / "mc.json").write_text(json.dumps(summary))
    scene = tmp_path / "scene.json"
    scene.write_text(tiny_room_scene().model_dump_json())
    config = validate_run_config(RunConfig(thermal=True, mesh_convergence=[str(tmp_path / "mc.json")]))
    submitted = scene_submission(scene, FolderStore(tmp_path / "store"), config).spec
    run = build_pipeline(config, has_truth=False)
    for stage in ("mesh", "solve", "metrics"):
        assert _params(submitted, stage) == _params(run, stage)
    assert all(p["thermal"]["enabled"] for p in _params(submitted, "solve"))
    assert _params(submitted, "metrics")[0]["gci_t50"] == {"empty": 0.02}
