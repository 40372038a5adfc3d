"""Roache's GCI against the worked example of Celik et al. (ASME J. Fluids Eng. 2008, Table 1, phi = the
first column): N = 18000 / 8000 / 4500, r21 = 1.5, r32 = 1.333, phi = 6.063 / 5.972 / 5.863 ->
p = 1.53, phi_ext21 = 6.1685, e_a21 = 1.5 %, e_ext21 = 1.7 %, GCI_fine21 = 2.2 %."""

from __future__ import annotations

import pytest

from roomflow.solve.gci import grid_convergence_h, observed_order


def test_celik_worked_example():
    h1 = 1.0
    result = grid_convergence_h("x_r/H", (18000, 8000, 4500), (h1, 1.5 * h1, 1.5 * 1.333 * h1), (6.063, 5.972, 5.863))
    assert result.r21 == pytest.approx(1.5) and result.r32 == pytest.approx(1.333)
    assert result.observed_order == pytest.approx(1.53, abs=0.01)
    assert result.extrapolated == pytest.approx(6.1685, abs=5e-4)
    assert result.approximate_error == pytest.approx(0.015, abs=5e-4)
    assert result.extrapolated_error == pytest.approx(0.017, abs=5e-4)
    assert result.gci_fine == pytest.approx(0.022, abs=5e-4)
    assert not result.oscillatory and not result.conservative


def test_second_order_data_give_order_two_and_the_exact_limit():
    # phi = 10 + 3 h^2 on h = 1, 1.5, 2.25: p = 2 exactly and phi_ext = 10
    values = tuple(10 + 3 * h**2 for h in (1.0, 1.5, 2.25))
    result = grid_convergence_h("phi", (8000, 2370, 702), (1.0, 1.5, 2.25), values)
    assert result.observed_order == pytest.approx(2.0, rel=1e-6)
    assert result.extrapolated == pytest.approx(10.0, rel=1e-9)


def test_oscillatory_and_flat_series():
    result = grid_convergence_h("phi", (3, 2, 1), (1.0, 1.5, 2.25), (1.0, 1.1, 0.95))
    assert result.oscillatory and result.conservative and result.extrapolated is None
    assert result.gci_fine == pytest.approx(3.0 * 0.5 * (1.1 - 0.95) / 1.0)  # Fs 3 x half the range
    steep = grid_convergence_h("phi", (3, 2, 1), (1.0, 1.5, 2.25), (1.0, 1.001, 1.1))  # p ~ 11: clipped to 2
    assert steep.observed_order > 5 and steep.conservative
    assert steep.gci_fine == pytest.approx(3.0 * 0.001 / (1.5**2 - 1))
    assert observed_order(1.5, 1.5, 0.0, 0.1) is None
