"""CLI: help everywhere, one clear line and a non-zero exit on error."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOMFLOW = [sys.executable, "-m", "roomflow.core.cli"]


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([*ROOMFLOW, *args], capture_output=True, text=True, cwd=cwd, timeout=120)


def test_stages_lists_params_with_defaults() -> None:
    listing = run("stages")
    assert listing.returncode == 0
    assert "voxeldown" in listing.stdout and "param voxel_m = 0.02" in listing.stdout
    machine = json.loads(run("stages", "--json").stdout)
    assert {"samplecloud", "voxeldown", "cloudstats"} <= {s["name"] for s in machine}


def test_stage_command_runs_and_bad_param_is_one_line(tmp_path: Path) -> None:
    ok = run("stage", "samplecloud", "--param", "points=500", "--store", str(tmp_path / "s"), "--out", str(tmp_path / "o"))
    assert ok.returncode == 0, ok.stderr
    assert (tmp_path / "o" / "cloud.npy").exists()
    bad = run("stage", "samplecloud", "--param", "points=-1", "--store", str(tmp_path / "s"), "--out", str(tmp_path / "o"))
    assert bad.returncode == 2
    assert "points" in bad.stderr and "Traceback" not in bad.stderr
    missing = run("stage", "voxeldown", "--in", f"cloud={tmp_path / 'absent.npy'}", "--store", str(tmp_path / "s"))
    assert missing.returncode == 2 and "does not exist" in missing.stderr and "Traceback" not in missing.stderr


def test_help_for_every_command() -> None:
    top = run("--help")
    assert top.returncode == 0
    commands = ["stages", "stage", "pipeline", "worker", "schemas", "demo", "run", "whatif", "validate", "export"]
    for command in commands:
        assert command in top.stdout
        assert run(command, "--help").returncode == 0


def test_whatif_rejects_an_unknown_configuration_before_meshing(tmp_path: Path) -> None:
    scene = {"shell": {"size": [3.0, 3.0, 2.6]}, "configurations": [{"name": "empty"}]}
    (tmp_path / "scene.json").write_text(json.dumps(scene))
    bad = run("whatif", "--scene", str(tmp_path / "scene.json"), "--out", str(tmp_path / "o"), "--configuration", "nope")
    assert bad.returncode == 2 and "no configuration 'nope' (known: empty)" in bad.stderr
    assert not (tmp_path / "o").exists()


def test_whatif_on_a_scene_without_configurations_says_so(tmp_path: Path) -> None:
    (tmp_path / "scene.json").write_text(json.dumps({"shell": {"size": [3.0, 3.0, 2.6]}, "configurations": []}))
    bad = run("whatif", "--scene", str(tmp_path / "scene.json"), "--out", str(tmp_path / "o"))
    assert bad.returncode == 2 and "the scene has no configurations to simulate" in bad.stderr
    assert "Traceback" not in bad.stderr and not (tmp_path / "o").exists()


def test_run_on_a_missing_capture_creates_nothing(tmp_path: Path) -> None:
    bad = run("run", str(tmp_path / "missing.mp4"), "--out", str(tmp_path / "out"))
    assert bad.returncode == 2 and "does not exist" in bad.stderr and "Traceback" not in bad.stderr
    assert not (tmp_path / "out").exists()


def test_export_has_its_own_entry_point() -> None:
    """`roomflow export` is registered as itself, not as a side effect of loading `validate`."""
    from importlib.metadata import entry_points

    points = {point.name: point.value for point in entry_points(group="roomflow.commands")}
    assert points.get("export") == "roomflow.solve.export:register"
