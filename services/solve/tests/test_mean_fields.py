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


def test_a_time_averaged_energy_balance_averages_the_window(tmp_path):
    """Heat carried out per iteration swings +-20 % around 70 W: the last iterate is off by 20 %,
    the mean over the averaged iterations closes."""
    from types import SimpleNamespace

    from roomflow.core.foam_thermal import CP, RHO
    from roomflow.solve.thermal import ThermalParams, energy_balance

    def table(name, values):
        folder = tmp_path / "postProcessing" / name / "0"
        folder.mkdir(parents=True)
        rows = "".join(f"{i}\t{v!r}\n" for i, v in enumerate(values, start=1))
        (folder / "surfaceFieldValue.dat").write_text("# Time\tsum(phi)\n" + rows)

    flow, supply_t = 0.045, 291.15
    swing = [70.0 * (1 + 0.2 * (-1) ** i) for i in range(1, 201)]  # W carried above the supply temperature
    table("heat_s1", [-flow * supply_t] * 200)
    table("heat_e1", [flow * supply_t + w / (RHO * CP) for w in swing])
    table("flow_e1", [flow] * 200)
    table("flow_s1", [-flow] * 200)
    info = SimpleNamespace(patches=[SimpleNamespace(id="s1", group="inlet"), SimpleNamespace(id="e1", group="outlet")])
    sources = [SimpleNamespace(watts=70.0)]
    last = energy_balance(tmp_path, info, sources, ThermalParams())
    mean = energy_balance(tmp_path, info, sources, ThermalParams(), averaged_after=100)
    assert abs(last["closure_error"]) > 0.15
    assert abs(mean["closure_error"]) < 1e-6 and mean["averaged_iterations_after"] == 100
