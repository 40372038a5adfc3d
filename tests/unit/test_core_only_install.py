"""A venv with only the core installed: roomflow imports, lists every stage, and names the fix for each missing extra.

The venv gets the project without its extras (``pip install --no-deps``) and the core requirement
list of pyproject.toml at the versions of the development venv (pip's cache serves them), nothing
else. `roomflow stages` must list each stage whose extra is missing as unavailable with the exact
install command, `roomflow stage sfm` must refuse in one error line and one fix line, and a
core-only stage must really run.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import pytest
from packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parents[2]
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
#: stage -> the packages of its extra that the core does not bring (pyproject.toml's extras)
EXPECTED = {
    "sfm": "pycolmap, open3d are not installed",
    "synth": "open3d, imageio-ffmpeg are not installed",
    "fit": "open3d is not installed",
    "segment": "onnxruntime is not installed",
    "solve": "matplotlib is not installed",
}


def core_requirements() -> list[str]:
    """The core dependency list, pinned to the versions this development venv runs."""
    pinned = []
    for line in PROJECT["dependencies"]:
        name = Requirement(line).name
        try:
            pinned.append(f"{name}=={metadata.version(name)}")
        except metadata.PackageNotFoundError:
            pinned.append(line)
    return pinned


def project_source(target: Path) -> Path:
    """pyproject.toml, README.md and every package folder, copied (the build's litter stays out of the tree)."""
    target.mkdir(parents=True)
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, target / name)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "node_modules")
    for folder in [ROOT / "shared" / "roomflow", *sorted(ROOT.glob("services/*/roomflow"))]:
        shutil.copytree(folder, target / folder.relative_to(ROOT), ignore=ignore)
    return target


def pip(python: Path, *arguments: str) -> None:
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "-q",
                    "--disable-pip-version-check", *arguments], check=True, capture_output=True, timeout=600)


@pytest.fixture(scope="module")
def core_venv(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("core-only")
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(root / "venv")], check=True, timeout=120)
    python = root / "venv" / "bin" / "python"
    pip(python, *core_requirements())
    pip(python, "--no-deps", str(project_source(root / "src")))
    return root / "venv" / "bin"


def run(bin_dir: Path, *arguments: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    env = {key: value for key, value in os.environ.items() if key not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    return subprocess.run([str(bin_dir / arguments[0]), *arguments[1:]], capture_output=True, text=True,
                          timeout=300, env=env, cwd=cwd)


@pytest.mark.slow
def test_core_only_venv_lists_missing_extras_with_the_install_command(core_venv, tmp_path):
    probe = run(core_venv, "python", "-c", "import importlib.util as u, roomflow.core.stages as s; "
                "print([m for m in ('open3d', 'pycolmap', 'onnxruntime', 'matplotlib') if u.find_spec(m)]); "
                "print(s.__file__)", cwd=tmp_path)
    assert probe.returncode == 0, probe.stderr
    heavy, core_file = probe.stdout.splitlines()
    assert heavy == "[]" and str(ROOT) not in core_file  # the venv's own copy, no heavy package

    listing = run(core_venv, "roomflow", "stages", cwd=tmp_path)
    assert listing.returncode == 0 and "Traceback" not in listing.stderr, listing.stderr
    lines = listing.stdout.splitlines()
    for name, missing in EXPECTED.items():
        assert f"{name}  (unavailable: {missing}; install with: pip install 'roomflow[{name}]')" in lines, listing.stdout
    assert any(line.startswith("voxeldown  (v") for line in lines)  # core stages are listed as usable

    refused = run(core_venv, "roomflow", "stage", "sfm", "--in", f"frames={tmp_path}", cwd=tmp_path)
    assert refused.returncode != 0 and refused.stdout == ""
    assert refused.stderr.splitlines() == ["roomflow stage: error: stage sfm is unavailable: pycolmap, open3d are not installed",
                                           "  fix: pip install 'roomflow[sfm]'"]

    sampled = run(core_venv, "roomflow", "stage", "samplecloud", "--param", "points=2000", "--out", str(tmp_path / "out"),
                  cwd=tmp_path)
    assert sampled.returncode == 0, sampled.stderr
    assert any((tmp_path / "out").rglob("*.npy"))
