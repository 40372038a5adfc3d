"""Clearance figures of one decay curve C*(t) (METHOD.md step 17) and its mean age of air.

All functions take ``times_s`` (increasing, s, starting at the release t = 0) and ``c_star``
(C / C0, dimensionless) as 1-D arrays of the same length.
"""

from __future__ import annotations

import numpy as np

from roomflow.core.contracts.metrics import DecayMetrics

TAIL_METHOD = ("exponential tail: C* ~ C*(T) exp(-lambda (t - T)) beyond the window, lambda fitted by least "
               "squares to ln C* over the last {fraction:.0%} of the window; tail integral = C*(T) / lambda "
               "(no tail, and no mean age, when the curve is not decaying there)")


def first_time_at_or_below_interpolated(times_s: np.ndarray, c_star: np.ndarray, level: float) -> float | None:
    """First time C* <= ``level``, linearly interpolated between the two samples around the crossing."""
    hits = np.flatnonzero(c_star <= level)
    if hits.size == 0:
        return None
    index = int(hits[0])
    if index == 0:
        return float(times_s[0])
    t0, t1, c0, c1 = times_s[index - 1], times_s[index], c_star[index - 1], c_star[index]
    return float(t0 + (c0 - level) / (c0 - c1) * (t1 - t0))


def first_sampled_time_below(times_s: np.ndarray, c_star: np.ndarray, level: float) -> float | None:
    """First SAMPLED time with C* strictly below ``level`` (no interpolation)."""
    hits = np.flatnonzero(c_star < level)
    return float(times_s[hits[0]]) if hits.size else None


def exponential_tail_rate(times_s: np.ndarray, c_star: np.ndarray, fraction: float = 0.25) -> float | None:
    """Decay rate lambda (1/s) of ln C* over the last ``fraction`` of the window; None if not decaying."""
    start = times_s[-1] - fraction * (times_s[-1] - times_s[0])
    chosen = (times_s >= start) & (c_star > 1e-12)
    if np.count_nonzero(chosen) < 3:
        return None
    slope = np.polyfit(times_s[chosen], np.log(c_star[chosen]), 1)[0]
    return float(-slope) if slope < 0 else None


def decay_metrics(times_s: np.ndarray, c_star: np.ndarray, nominal_time_constant_s: float | None = None,
                  tail_fraction: float = 0.25) -> DecayMetrics:
    """t50, t80, t90, AUC, C*(T) and the mean age of air (AUC + exponential tail) of one curve."""
    times_s, c_star = np.asarray(times_s, dtype=float), np.asarray(c_star, dtype=float)
    auc = float(np.trapezoid(c_star, times_s))
    rate = exponential_tail_rate(times_s, c_star, tail_fraction)
    tail = float(max(c_star[-1], 0.0) / rate) if rate is not None else None
    mean_age = auc + tail if tail is not None else None
    index = (nominal_time_constant_s / mean_age) if (mean_age and nominal_time_constant_s) else None
    return DecayMetrics(
        t50_s=first_time_at_or_below_interpolated(times_s, c_star, 0.5),
        t80_s=first_sampled_time_below(times_s, c_star, 0.2),
        t90_s=first_sampled_time_below(times_s, c_star, 0.1),
        auc_s=auc, c_star_end=float(c_star[-1]), window_s=float(times_s[-1] - times_s[0]),
        tail_decay_rate_per_s=rate, tail_auc_s=tail, mean_age_s=mean_age, local_air_change_index=index)
