"""Clearance figures on analytic decays C* = exp(-t / tau) with known answers."""

import math

import numpy as np
import pytest

from roomflow.metrics.clearance import decay_metrics, first_time_at_or_below_interpolated


def exponential(tau: float, dt: float, end: float) -> tuple[np.ndarray, np.ndarray]:
    times = np.arange(0.0, end + dt / 2, dt)
    return times, np.exp(-times / tau)


def test_t50_is_tau_ln2_within_the_linear_interpolation_error():
    tau, dt = 120.0, 10.0
    figures = decay_metrics(*exponential(tau, dt, 1200.0))
    # chord between samples h apart over a convex exp: time error <= h^2 / (8 tau)
    assert figures.t50_s == pytest.approx(tau * math.log(2), abs=dt**2 / (8 * tau))
    assert figures.t50_s % dt != 0  # interpolated, not a sampled instant


def test_t80_t90_are_the_first_sampled_instants_below_the_thresholds():
    tau, dt = 120.0, 7.0
    figures = decay_metrics(*exponential(tau, dt, 1200.0))
    assert figures.t80_s == math.ceil(tau * math.log(5) / dt) * dt
    assert figures.t90_s == math.ceil(tau * math.log(10) / dt) * dt


def test_auc_and_mean_age_with_the_exponential_tail():
    tau, end = 150.0, 300.0  # window of 2 tau: C*(T) = 0.135, the tail matters
    figures = decay_metrics(*exponential(tau, 1.0, end), nominal_time_constant_s=tau)
    assert figures.auc_s == pytest.approx(tau * (1 - math.exp(-end / tau)), rel=1e-4)
    assert figures.c_star_end == pytest.approx(math.exp(-end / tau))
    assert figures.tail_decay_rate_per_s == pytest.approx(1 / tau, rel=1e-6)
    assert figures.mean_age_s == pytest.approx(tau, rel=1e-4)  # integral of C* to infinity
    assert figures.local_air_change_index == pytest.approx(1.0, rel=1e-4)


def test_thresholds_not_reached_are_none_and_a_flat_curve_has_no_mean_age():
    times, c_star = exponential(1000.0, 5.0, 500.0)  # C*(T) = 0.61
    figures = decay_metrics(times, c_star)
    assert figures.t50_s is None and figures.t80_s is None and figures.t90_s is None
    flat = decay_metrics(times, np.ones_like(times))
    assert flat.mean_age_s is None and flat.auc_s == pytest.approx(500.0)


def test_t50_at_an_exact_sample_and_at_time_zero():
    times = np.array([0.0, 10.0, 20.0, 30.0])
    assert first_time_at_or_below_interpolated(times, np.array([1.0, 0.8, 0.5, 0.2]), 0.5) == 20.0
    assert first_time_at_or_below_interpolated(times, np.array([0.4, 0.3, 0.2, 0.1]), 0.5) == 0.0
    assert first_time_at_or_below_interpolated(times, np.array([1.0, 0.7, 0.3, 0.2]), 0.5) == pytest.approx(15.0)
