"""Unit tests of the OpenFOAM dictionary writer and log runner (fast; real binaries only where cheap)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from roomflow.core.foam import (FoamRunError, InletPatch, PatchGroups, boundary_fields, box_block_mesh_dict,
                                 control_dict, foam_text, relaxation_keys_matching, run_foam_app,
                                 scalar_fv_solution, set_patch_entry, steady_fv_solution, write_foam_file)


def test_foam_text_writes_lists_exactly_and_quotes_nothing():
    text = foam_text({"a": (1, 2, 3), "b": [0.5, 0.25, 1.0, 2.0, 3.0, 4.0], "c": {"d": "uniform (0 0 -0.5)"},
                      "flag": True, "#includeEtc": '"x.cfg"'})
    assert re.search(r"^a\s+\(1 2 3\);$", text, re.M)
    assert re.search(r"^b\s+\(0\.5 0\.25 1\.0 2\.0 3\.0 4\.0\);$", text, re.M)  # 6 scalars stay a list of 6
    assert re.search(r"^\s+d\s+uniform \(0 0 -0\.5\);$", text, re.M)
    assert "flag            true;" in text
    assert '#includeEtc "x.cfg"\n' in text


def test_non_finite_numbers_are_refused():
    with pytest.raises(ValueError):
        foam_text({"x": float("nan")})


def test_no_relaxation_factor_matches_the_scalar():
    scalar = foam_text(scalar_fv_solution())
    assert relaxation_keys_matching(scalar, "C") == []
    steady = foam_text(steady_fv_solution("kEpsilon"))
    assert relaxation_keys_matching(steady, "C") == []
    assert relaxation_keys_matching(steady, "U") == ["U"]
    # the checker itself catches the trap a leftover ".*" would set
    trap = steady.replace("equations\n    {", 'equations\n    {\n        ".*" 0.7;')
    assert relaxation_keys_matching(trap, "C") == ['".*"']


def test_boundary_fields_follow_method_table():
    groups = PatchGroups(inlets=[InletPatch(name="s1", velocity=(0, 0, -0.5))], outlets=["e1"])
    fields = boundary_fields(groups, "kEpsilon", with_scalar=True)
    assert fields["U"][2]["s1"] == {"type": "fixedValue", "value": "uniform (0.0 0.0 -0.5)"}
    assert fields["U"][2]['".*"'] == {"type": "noSlip"}
    assert fields["p"][2]["e1"]["type"] == "fixedValue" and fields["p"][2]["s1"]["type"] == "zeroGradient"
    assert fields["k"][2]['".*"']["type"] == "kqRWallFunction"
    assert fields["epsilon"][2]['".*"']["type"] == "epsilonWallFunction"
    assert fields["C"][2]["s1"]["value"] == "uniform 0.0" and fields["C"][1] == "uniform 1.0"
    sst = boundary_fields(groups, "kOmegaSST")
    assert "omega" in sst and "epsilon" not in sst
    assert float(sst["omega"][2]["s1"]["value"].split()[1]) == pytest.approx(0.004 / (0.09 * 0.015))


def test_set_patch_entry_replaces_only_that_patch():
    text = ("boundaryField\n{\n    walls\n    {\n        type nutkWallFunction;\n    }\n"
            "    s1\n    {\n        type calculated;\n        value uniform 0.005;\n    }\n}\n")
    out = set_patch_entry(text, "s1", {"type": "fixedValue", "value": "uniform 0"})
    assert "nutkWallFunction" in out and "uniform 0.005" not in out and "fixedValue" in out


def _block_case(tmp_path: Path) -> Path:
    faces = {key: ("walls", "wall") for key in ("xmin", "xmax", "ymin", "ymax", "zmin", "zmax")}
    write_foam_file(tmp_path / "system/blockMeshDict", box_block_mesh_dict((0, 0, 0), (1, 1, 1), (3, 3, 3), faces))
    write_foam_file(tmp_path / "system/controlDict", control_dict("blockMesh", 1, 1, 1))
    write_foam_file(tmp_path / "system/fvSchemes", {})
    write_foam_file(tmp_path / "system/fvSolution", {})
    return tmp_path


def test_run_foam_app_runs_blockmesh_and_keeps_log(tmp_path):
    case = _block_case(tmp_path)
    run_foam_app("blockMesh", case, log_path=case / "logs/log.blockMesh")
    assert (case / "constant/polyMesh/faces").exists()
    assert "End" in (case / "logs/log.blockMesh").read_text()


def test_run_foam_app_reports_fatal_error_with_log(tmp_path):
    case = _block_case(tmp_path)
    (case / "system/blockMeshDict").write_text("FoamFile { version 2.0; format ascii; class dictionary; object blockMeshDict; }\nvertices (")
    with pytest.raises(FoamRunError) as error:
        run_foam_app("blockMesh", case, log_path=case / "log.bad")
    assert "log kept at" in str(error.value) and (case / "log.bad").exists()


def test_run_foam_app_detects_nan_residual(tmp_path, monkeypatch):
    script = tmp_path / "fakeFoam"
    script.write_text("#!/bin/sh\necho 'Time = 1'\necho 'DILUPBiCGStab:  Solving for Ux, Initial residual = 0.5, "
                      "Final residual = 0.01, No Iterations 2'\necho 'Time = 2'\necho 'DILUPBiCGStab:  Solving for Ux, "
                      "Initial residual = nan, Final residual = nan, No Iterations 1000'\nsleep 5\n")
    script.chmod(0o755)
    import os

    monkeypatch.setenv("PATH", f"{tmp_path}:{os.environ['PATH']}")
    with pytest.raises(FoamRunError, match="Ux initial residual nan"):
        run_foam_app("fakeFoam", tmp_path, log_path=tmp_path / "log.fake")
    assert "nan" in (tmp_path / "log.fake").read_text()


@pytest.mark.parametrize("model", ["kEpsilon", "realizableKE", "kOmegaSST"])
def test_every_turbulence_model_runs_in_simplefoam(tmp_path, model):
    """A 4x4x4 box with a ceiling inlet and outlet runs 3 SIMPLE iterations with each model."""
    from roomflow.core.foam import PhysicsParams, write_steady_case

    faces = {key: ("walls", "wall") for key in ("xmin", "xmax", "ymin", "ymax", "zmin")}
    faces["zmax"] = ("ceiling", "wall")
    write_foam_file(tmp_path / "system/blockMeshDict", box_block_mesh_dict((0, 0, 0), (1, 1, 1), (4, 4, 4), faces))
    write_foam_file(tmp_path / "system/controlDict", control_dict("blockMesh", 1, 1, 1))
    write_foam_file(tmp_path / "system/fvSchemes", {})
    write_foam_file(tmp_path / "system/fvSolution", {})
    run_foam_app("blockMesh", tmp_path)
    # a 2-face supply and a 2-face exhaust on the ceiling via topoSet + createPatch
    from roomflow.mesh.dicts import vent_create_patch_dict, vent_topo_set_dict

    write_foam_file(tmp_path / "system/topoSetDict",
                    vent_topo_set_dict([("s1", (0.25, 0.25), (0.5, 0.25)), ("e1", (0.75, 0.75), (0.5, 0.25))], 1.0))
    run_foam_app("topoSet", tmp_path)
    write_foam_file(tmp_path / "system/createPatchDict", vent_create_patch_dict([("s1", "inlet"), ("e1", "outlet")]))
    run_foam_app("createPatch", tmp_path, ["-overwrite"])
    groups = PatchGroups(inlets=[InletPatch(name="s1")], outlets=["e1"])
    write_steady_case(tmp_path, groups, PhysicsParams(turbulence_model=model, iterations=3))
    parsed = run_foam_app("simpleFoam", tmp_path)
    assert len(parsed.residuals) == 3
    expected = "omega" if model == "kOmegaSST" else "epsilon"
    assert expected in parsed.final_residuals and "k" in parsed.final_residuals
    assert (tmp_path / "3" / "U").exists()


def test_log_parser_reads_times_residuals_and_cpu_time(tmp_path, monkeypatch):
    import os

    lines = []
    for step in range(1, 4):
        lines += [f"Time = {step}", f"smoothSolver:  Solving for Ux, Initial residual = {0.1 / step}, Final residual = 0.001, "
                  "No Iterations 2", f"DICPCG:  Solving for p, Initial residual = {0.2 / step}, Final residual = 0.002, "
                  "No Iterations 9", f"ExecutionTime = {0.5 * step} s  ClockTime = {step} s"]
    script = tmp_path / "okFoam"
    script.write_text("#!/bin/sh\ncat <<'LOG'\n" + "\n".join(lines) + "\nEnd\nLOG\n")
    script.chmod(0o755)
    monkeypatch.setenv("PATH", f"{tmp_path}:{os.environ['PATH']}")
    parsed = run_foam_app("okFoam", tmp_path)
    assert parsed.times == [1.0, 2.0, 3.0]
    assert [r["p"] for r in parsed.residuals] == pytest.approx([0.2, 0.1, 0.2 / 3])
    assert parsed.final_residuals["Ux"] == pytest.approx(0.1 / 3)
    assert parsed.cpu_seconds_per_step == pytest.approx(0.5)
