"""`roomflow validate mesh` wiring on a very coarse series of the tiny room (real mesh, solve and
metrics stages through the runner): three meshes whose cell counts grow, a GCI per quantity."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from roomflow.testing.scenes import tiny_room_scene

pytestmark = pytest.mark.slow


def test_validate_mesh_runs_three_refinements_and_reports_the_gci(tmp_path):
    scene = tmp_path / "scene.json"
    scene.write_text(tiny_room_scene().model_dump_json())
    out = tmp_path / "gci"
    command = [sys.executable, "-m", "roomflow.core.cli", "validate", "mesh", "--scene", str(scene), "--out", str(out),
               "--configuration", "empty", "--base-cell", "0.3", "--ratio", "1.4",
               "--solve-params", json.dumps({"iterations": 150, "scalar_end_time_s": 150.0, "age_field": False})]
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    summary = json.loads((out / "mesh_convergence.json").read_text())
    cells = [run["cells"] for run in summary["runs"]]
    assert cells[0] > cells[1] > cells[2]  # finest first
    names = {q["quantity"] for q in summary["quantities"]}
    assert {"t50 at m1 (s)", "t50 room average (s)", "room mean age (s)", "air change efficiency"} <= names
    for quantity in summary["quantities"]:
        assert quantity["r21"] > 1.0 and quantity["r32"] > 1.0
        assert quantity["values"][0] > 0
    assert "GCI21" in done.stdout and "t50 room average" in done.stdout


def test_a_ratio_below_1_3_is_refused_in_one_line(tmp_path):
    scene = tmp_path / "scene.json"
    scene.write_text(tiny_room_scene().model_dump_json())
    done = subprocess.run([sys.executable, "-m", "roomflow.core.cli", "validate", "mesh", "--scene", str(scene),
                           "--out", str(tmp_path / "o"), "--ratio", "1.1"], capture_output=True, text=True, timeout=60)
    assert done.returncode != 0 and "ratio 1.1 is below 1.3" in done.stderr and "Traceback" not in done.stderr


def test_export_writes_plain_cases_openfoam_reads(tmp_path):
    """`roomflow export` on the validate run above: one case per solve with its .foam file."""
    scene = tmp_path / "scene.json"
    scene.write_text(tiny_room_scene().model_dump_json())
    run = tmp_path / "run"
    params = json.dumps({"iterations": 60, "scalar_end_time_s": 20.0})
    done = subprocess.run([sys.executable, "-m", "roomflow.core.cli", "validate", "mesh", "--scene", str(scene),
                           "--out", str(run), "--base-cell", "0.35", "--ratio", "1.3", "--solve-params", params],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    out = tmp_path / "export"
    done = subprocess.run([sys.executable, "-m", "roomflow.core.cli", "export", str(run), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    cases = sorted(p for p in out.iterdir() if p.is_dir())
    assert [c.name for c in cases] == ["solve_h1", "solve_h2", "solve_h3"]  # one configuration, three meshes
    case = cases[0]
    assert (case / "solve_h1.foam").exists() and (case / "constant/polyMesh/faces").exists()
    time_dir = next(p for p in case.iterdir() if p.name.isdigit() and p.name != "0")
    assert {"U.gz", "p.gz", "nut.gz", "k.gz", "epsilon.gz", "age.gz"} <= {p.name for p in time_dir.iterdir()}
    from roomflow.core.foam import run_foam_app

    run_foam_app("postProcess", case, ["-func", "mag(age)", "-latestTime"], log_path=tmp_path / "log.post")
    assert (time_dir / "mag(age)").exists()  # OpenFOAM read the gzipped field as it is
    # the solve's own dictionaries, not the mesh stage's: its relaxation (0.9), and the physics simpleFoam needs
    assert "U               0.9;" in (case / "system/fvSolution").read_text()
    assert (case / "constant/transportProperties").exists() and (case / "0/U").exists()
    run_foam_app("simpleFoam", case, ["-postProcess", "-func", "wallShearStress", "-latestTime"],
                 log_path=tmp_path / "log.wallShearStress")
    assert (time_dir / "wallShearStress").exists()
