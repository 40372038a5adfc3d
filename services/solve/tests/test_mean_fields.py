"""use_mean_fields: fieldAverage's means take the place of the last iterate (vol fields keep
their boundary conditions, phi is taken whole)."""

from __future__ import annotations

from roomflow.solve.fields import read_internal_field, use_mean_fields

HEADER = "FoamFile\n{{\n    class {cls};\n    object {name};\n}}\n"


def _field(name, cls, internal, boundary):
    return HEADER.format(cls=cls, name=name) + f"dimensions [0 1 -1 0 0 0 0];\n\ninternalField   {internal};\n\n" \
        f"boundaryField\n{{\n{boundary}}}\n"


def test_mean_fields_replace_the_last_iterate(tmp_path):
    inlet = "    s1\n    {\n        type flowRateInletVelocity;\n        volumetricFlowRate constant 0.04;\n    }\n"
    calculated = "    s1\n    {\n        type calculated;\n        value uniform (0 0 0);\n    }\n"
    (tmp_path / "U").write_text(_field("U", "volVectorField", "nonuniform List<vector> \n2\n(\n(1 0 0)\n(2 0 0)\n)\n", inlet))
    (tmp_path / "UMean").write_text(_field("UMean", "volVectorField", "nonuniform List<vector> \n2\n(\n(0.5 0 0)\n(1.5 0 0)\n)\n",
                                           calculated))
    (tmp_path / "phi").write_text(_field("phi", "surfaceScalarField", "nonuniform List<scalar> 2(0.1 0.2)", calculated))
    (tmp_path / "phiMean").write_text(_field("phiMean", "surfaceScalarField", "nonuniform List<scalar> \n2\n(\n0.15\n0.25\n)\n",
                                             "    s1\n    {\n        type calculated;\n        value uniform -0.04;\n    }\n"))
    assert use_mean_fields(tmp_path, ["U", "phi", "nut"]) == ["U", "phi"]  # no nutMean: nut stays
    velocity = (tmp_path / "U").read_text()
    assert read_internal_field(tmp_path / "U").tolist() == [[0.5, 0, 0], [1.5, 0, 0]]
    assert "flowRateInletVelocity" in velocity and "object U;" in velocity  # its own boundary conditions
    flux = (tmp_path / "phi").read_text()
    assert "object phi;" in flux and "0.15\n0.25" in flux and "uniform -0.04" in flux  # the mean's patch fluxes
    assert not list(tmp_path.glob("*Mean"))
