"""A stage from another distribution (tests/plugins/toystage) found through entry points alone.

Follows docs/architecture.md "Add a stage": its own pyproject with a ``roomflow.stages`` and a
``roomflow.commands`` entry point, params derived from StageParams; nothing in roomflow names it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from roomflow.core.formats.cloud import make_cloud, save_cloud
from roomflow.testing.plugins import install_toy_plugin

ROOMFLOW = [sys.executable, "-m", "roomflow.core.cli"]


@pytest.fixture(scope="module")
def plugin_env(tmp_path_factory) -> dict[str, str]:
    site = install_toy_plugin(tmp_path_factory.mktemp("toy"))
    return {**os.environ, "PYTHONPATH": str(site)}


def run(env: dict, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*ROOMFLOW, *args], capture_output=True, text=True, env=env, timeout=120)


def test_the_core_does_not_know_the_toy_stage_without_the_plugin():
    listing = run(dict(os.environ), "stages")
    assert listing.returncode == 0 and "toycount" not in listing.stdout


def test_plugin_stage_is_listed_and_runs_through_roomflow_stage(plugin_env, tmp_path):
    listing = run(plugin_env, "stages")
    assert "toycount  (v1, cpu)  Count the points of a cloud above a height." in listing.stdout
    assert "param min_height_m = 1.0" in listing.stdout
    cloud = tmp_path / "cloud.npy"
    z = np.array([0.5, 1.5, 2.5, 0.2], dtype=np.float32)
    save_cloud(cloud, make_cloud(np.stack([z * 0, z * 0, z], axis=1), np.zeros((4, 3), np.uint8)))
    done = run(plugin_env, "stage", "toycount", "--in", f"cloud={cloud}", "--param", "min_height_m=1.0",
               "--store", str(tmp_path / "store"), "--out", str(tmp_path / "out"))
    assert done.returncode == 0, done.stderr
    assert json.loads((tmp_path / "out" / "count.json").read_text()) == {"above": 2, "points": 4}


def test_plugin_params_are_strict_with_a_suggestion(plugin_env):
    bad = run(plugin_env, "stage", "toycount", "--param", "min_heigth_m=1")
    assert bad.returncode == 2
    assert "min_heigth_m: unknown parameter of toycount (did you mean min_height_m?)" in bad.stderr


def test_plugin_cli_command_is_registered(plugin_env):
    assert "toy" in run(plugin_env, "--help").stdout
    hello = run(plugin_env, "toy", "--name", "lab")
    assert hello.returncode == 0 and hello.stdout.strip() == "toy plugin says hello to lab"
