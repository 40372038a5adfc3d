"""Dominant levels of a coordinate: floor and ceiling heights, opposite walls (used by lift and fit)."""

from __future__ import annotations

import numpy as np

from roomflow.errors import InputError


def outer_levels(values: np.ndarray, fraction: float = 0.2, bin_m: float = 0.01) -> tuple[float, float]:
    """(low, high): the outermost dense levels of a coordinate, metres.

    Each half of the robust range (0.5 to 99.5 percentile) is searched on its own: its outermost
    1 cm bin holding at least ``fraction`` of that half's densest bin, refined to the median of
    the values within 2 cm. So a sparsely seen ceiling or wall is not lost beside a dense floor
    (stereo clouds see the floor far more than the ceiling), and stray floaters do not count.
    """
    values = np.asarray(values, dtype=np.float64)
    if len(values) < 2:
        raise InputError("the cloud has too few points to find its floor, ceiling and walls",
                         hint="pass the whole levelled dense cloud of the room")
    lowest, highest = np.quantile(values, [0.005, 0.995])
    middle = 0.5 * (lowest + highest)
    levels = []
    for part, outermost in ((values[values <= middle], 0), (values[values > middle], -1)):
        if len(part) == 0:
            raise InputError("the room cloud is flat along an axis; cannot find opposite walls / floor and ceiling",
                             hint="pass the whole levelled dense cloud of the room")
        edges = np.arange(part.min(), part.max() + 2 * bin_m, bin_m)
        counts, edges = np.histogram(part, bins=edges)
        index = np.flatnonzero(counts >= fraction * counts.max())[outermost]
        centre = 0.5 * (edges[index] + edges[index + 1])
        levels.append(float(np.median(part[np.abs(part - centre) < 0.02])))
    return levels[0], levels[1]
