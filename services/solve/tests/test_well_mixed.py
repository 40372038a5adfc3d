"""Well-mixed target: the volume-average t50 of a strongly stirred small room is within 10% of ln2 V/Q."""

from __future__ import annotations

import numpy as np
import pytest

from roomflow.mesh.build import PRESETS, build_case
from roomflow.solve.solve_case import SolveParams, solve_case
from roomflow.solve.wellmixed import first_crossing_time, stirred_room_scene, well_mixed_figures


def test_first_crossing_interpolates():
    times = np.array([0.0, 1.0, 2.0, 3.0])
    assert first_crossing_time(times, np.array([1.0, 0.8, 0.4, 0.2]), 0.5) == pytest.approx(1.75)
    assert np.isnan(first_crossing_time(times, np.array([1.0, 0.9, 0.8, 0.7]), 0.5))


@pytest.mark.slow
def test_stirred_room_decays_like_a_well_mixed_tank(tmp_path):
    scene = stirred_room_scene()
    settings = PRESETS["coarse"].model_copy(update={"base_cell_m": 0.1})
    build_case(scene, "empty", settings, tmp_path / "case")
    params = SolveParams(iterations=150, end_time_constants=1.5, steps_per_time_constant=60)
    solve_case(tmp_path / "case", params, tmp_path / "work", tmp_path / "results")
    figures = well_mixed_figures(tmp_path / "results")
    assert abs(figures["relative_difference"]) < 0.10, figures
