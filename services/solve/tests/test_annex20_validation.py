"""IEA Annex 20 on its coarse mesh with real OpenFOAM (blockMesh + simpleFoam), via the CLI's writer."""

from __future__ import annotations

import json

import numpy as np
import pytest

from roomflow.solve.annex20 import Annex20Params, MESHES, block_mesh_dict, mesh_spec, write_case
from roomflow.solve.annex20_reference import measured_profile, measured_stations
from roomflow.solve.validate_annex20 import Annex20Summary, validate_annex20

#: RMSE against the LDA profiles, measured here on the coarse mesh: x/H = 1 0.0533, x/H = 2 0.0547
COARSE_RMSE_BOUND = {"x1.0": 0.058, "x2.0": 0.06}


def test_measured_profiles_at_both_stations_are_floor_up():
    """The LDA sheet measures y down from the ceiling; ours is from the floor: the wall jet is at the top,
    the return flow along the floor, and 2D continuity holds (net flow through a section ~ U_in h)."""
    assert measured_stations() == (1.0, 2.0)
    for station in (1.0, 2.0):
        y, u = measured_profile(station)
        assert np.all(np.diff(y) > 0) and 0 < y[0] < 0.05 and 0.95 < y[-1] < 1
        assert y[np.argmax(u)] > 0.9 and u.max() > 0.6 and np.interp(0.05, y, u) < -0.09
        assert abs(np.trapezoid(u, y)) < 0.1
    with pytest.raises(KeyError, match="x/H = 3"):
        measured_profile(3.0)


def test_inlet_turbulence_from_intensity_and_length_scale():
    params = Annex20Params(inlet_turbulence_intensity=0.04, inlet_length_scale_over_slot=0.1)
    assert params.inlet_k == pytest.approx(1.5 * (0.04 * 0.455) ** 2)
    assert params.inlet_epsilon == pytest.approx(0.09 ** 0.75 * params.inlet_k ** 1.5 / (0.1 * 0.168))
    assert params.reynolds == pytest.approx(0.455 * 0.168 / 1.5e-5)


def test_block_mesh_puts_the_slot_and_the_outlet_on_the_right_walls():
    entries = block_mesh_dict(Annex20Params(), MESHES["coarse"])
    vertices = np.array(entries["vertices"])
    patches = {p["__name__"]: p for p in entries["boundary"]}
    inlet = vertices[list(patches["inlet"]["faces"][0])]
    outlet = vertices[list(patches["outlet"]["faces"][0])]
    assert np.allclose(inlet[:, 0], 0.0) and inlet[:, 1].min() == pytest.approx(3.0 - 0.168) and inlet[:, 1].max() == 3.0
    assert np.allclose(outlet[:, 0], 9.0) and outlet[:, 1].min() == 0.0 and outlet[:, 1].max() == pytest.approx(0.48)
    assert patches["frontAndBack"]["type"] == "empty" and len(patches["frontAndBack"]["faces"]) == 6


def test_3d_geometry_is_half_the_room_with_a_side_wall_and_a_centre_symmetry_plane(tmp_path):
    """Nielsen's room is W = H wide: the 3d case spans z 0..W/2, the side wall at z = 0 is a wall, the
    centre plane a symmetry plane in every field, and the profiles are sampled in that plane."""
    params = Annex20Params(geometry="3d")
    spec = mesh_spec("coarse", params)
    assert spec.nz > 1 and spec.cells == MESHES["coarse"].cells * spec.nz
    entries = block_mesh_dict(params, spec)
    vertices = np.array(entries["vertices"])
    patches = {p["__name__"]: p for p in entries["boundary"]}
    assert "frontAndBack" not in patches and patches["centrePlane"]["type"] == "symmetryPlane"
    assert np.allclose(vertices[list(patches["centrePlane"]["faces"][0])][:, 2], 1.5)
    assert any(np.allclose(vertices[list(face)][:, 2], 0.0) for face in patches["walls"]["faces"])
    write_case(tmp_path, params, spec)
    for field in ("U", "p", "k", "epsilon", "nut"):
        text = (tmp_path / "0" / field).read_text()
        assert "centrePlane" in text and "symmetryPlane" in text.split("centrePlane", 1)[1].split("}", 1)[0]
    assert "(3.0 0.0 1.49" in (tmp_path / "system/controlDict").read_text()  # x/H = 1 line, just inside the plane


@pytest.mark.slow
def test_coarse_annex20_profile_and_outputs(tmp_path):
    summary = validate_annex20(tmp_path, ["coarse"])
    run = summary.meshes[0]
    assert run.converged and run.iterations < summary.params.max_iterations
    table = np.loadtxt(tmp_path / "profile_coarse_x1.0.csv", delimiter=",", skiprows=1)
    y, u = table[:, 0], table[:, 1]
    assert open(tmp_path / "profile_coarse_x1.0.csv").readline().strip() == "y_over_h,ux_over_uin"
    assert np.interp(0.95, y, u) > 0.5  # the ceiling jet
    assert np.interp(0.05, y, u) < -0.05  # the return flow along the floor
    assert u.max() < 1.0 and y[np.argmax(u)] > 0.9
    # continuity in 2D: the net flow through the section is the slot's, U_in h
    assert np.trapezoid(u, y) == pytest.approx(0.056, rel=0.05)
    station2 = np.loadtxt(tmp_path / "profile_coarse_x2.0.csv", delimiter=",", skiprows=1)
    assert np.interp(0.95, station2[:, 0], station2[:, 1]) > 0.3  # the jet still on the ceiling at x/H = 2
    for tag, (py, pu) in {"x1.0": (y, u), "x2.0": (station2[:, 0], station2[:, 1])}.items():
        my, mu = measured_profile(float(tag[1:]))
        assert run.rmse[tag] == pytest.approx(np.sqrt(np.mean((np.interp(my, py, pu) - mu) ** 2)), rel=1e-3)
        assert run.rmse[tag] < COARSE_RMSE_BOUND[tag]
    assert summary.meets_target == (max(run.rmse.values()) <= 0.05)
    for name in ("annex20_x1.0.png", "annex20_x2.0.png"):
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG"
    saved = Annex20Summary.model_validate(json.loads((tmp_path / "summary.json").read_text()))
    assert saved.meshes[0].rmse == run.rmse and "RMSE" in (tmp_path / "summary.html").read_text()
