"""Strict parameters: a misspelt key fails before any work, naming the key, the stage and the closest name."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pydantic import BaseModel, Field

from roomflow.core.errors import InputError
from roomflow.core.formats.cloud import make_cloud, save_cloud
from roomflow.core.params import StageParams, lax_models, parse_params
from roomflow.core.stages import all_stages, stage

ROOMFLOW = [sys.executable, "-m", "roomflow.core.cli"]


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*ROOMFLOW, *args], capture_output=True, text=True, timeout=120)


def test_every_registered_params_model_refuses_unknown_keys_nested_ones_too():
    stages = all_stages()
    assert len(stages) >= 15
    for spec in stages:
        assert lax_models(spec.params_model) == [], spec.name


def test_stage_decorator_refuses_a_model_that_accepts_unknown_keys():
    class Inner(BaseModel):  # a nested model that ignores extras is refused too
        rate: float = 0.1

    class Lax(StageParams):
        inner: Inner = Field(default_factory=Inner)

    with pytest.raises(TypeError, match="Inner accept unknown keys"):
        stage("test-lax", version="1", params=Lax, inputs={}, outputs={})


def test_cli_misspelt_param_fails_before_inputs_are_stored(tmp_path: Path):
    cloud = tmp_path / "cloud.npy"
    save_cloud(cloud, make_cloud(np.zeros((4, 3), np.float32), np.zeros((4, 3), np.uint8)))
    store = tmp_path / "store"
    bad = run("stage", "voxeldown", "--param", "voxl_m=0.5", "--in", f"cloud={cloud}", "--store", str(store),
              "--out", str(tmp_path / "o"))
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert "voxl_m: unknown parameter of voxeldown (did you mean voxel_m?)" in bad.stderr.splitlines()[0]
    assert not store.exists(), "inputs were stored before the params were checked"


def test_cli_nested_misspelt_param_and_unknown_stage_suggest_the_name():
    nested = run("stage", "segment", "--param", 'corruption={"mis_rate": 0.1}')
    assert nested.returncode == 2
    assert "corruption.mis_rate: unknown parameter of segment (did you mean miss_rate?)" in nested.stderr
    unknown = run("stage", "voxeldwn")
    assert unknown.returncode == 2 and "no stage named 'voxeldwn' (did you mean voxeldown?)" in unknown.stderr


def test_misspelt_key_in_a_list_of_models_names_the_element():
    class Rule(StageParams):
        sigma: float = 1.0

    class WithRules(StageParams):
        rules: dict[str, Rule] = Field(default_factory=dict)

    with pytest.raises(InputError) as caught:
        parse_params("toy", WithRules, {"rules": {"chair": {"sigm": 2.0}}})
    assert caught.value.message == "rules.chair.sigm: unknown parameter of toy (did you mean sigma?)"


def _config(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "run.yaml"
    path.write_text(text)
    return path


def test_run_config_params_are_checked_per_stage_at_load(tmp_path: Path):
    from roomflow.core.runs.config import load_run_config

    with pytest.raises(InputError) as caught:
        load_run_config(_config(tmp_path, "params:\n  lift: {requird: [chair]}\n"))
    assert caught.value.message == "params.lift.requird: unknown parameter of lift (did you mean required?)"
    with pytest.raises(InputError, match=r"params.lfit: unknown stage \(did you mean"):
        load_run_config(_config(tmp_path, "params:\n  lfit: {}\n"))
    with pytest.raises(InputError, match=r"backends.nerf: 'stero' is not a backend of nerf \(did you mean stereo\?\)"):
        load_run_config(_config(tmp_path, "backends: {nerf: stero}\n"))
    with pytest.raises(InputError, match=r"params.nerf.stereo.neighbors: unknown parameter of nerf \(did you mean neighbours\?\)"):
        load_run_config(_config(tmp_path, "params:\n  nerf: {stereo: {neighbors: 4}}\n"))


def test_run_command_rejects_a_misspelt_backend_before_any_work(tmp_path: Path):
    bad = run("run", str(tmp_path / "absent.mp4"), "--out", str(tmp_path / "o"), "--backend", "nerf=stero")
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert "--backend nerf=stero: 'stero' is not a backend of nerf (did you mean stereo?)" in bad.stderr
    assert not (tmp_path / "o").exists()


def test_run_config_has_no_backend_defaults_of_its_own():
    from roomflow.core.stages import get_stage
    from roomflow.core.runs.config import RunConfig

    config = RunConfig()
    assert config.backends == {}
    assert config.resolved_backends() == {name: get_stage(name).params_model().backend  # type: ignore[attr-defined]
                                          for name in ("sfm", "nerf", "segment")}
    assert config.resolved_backends()["segment"] == "oracle"  # the backend that runs here (no weights)
