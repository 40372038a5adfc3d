"""Dominant levels of a coordinate: floor and ceiling heights, opposite walls (used by lift and fit)."""

from __future__ import annotations

import numpy as np

from roomflow.core.errors import InputError


def outer_levels(values: np.ndarray, fraction: float = 0.2, bin_m: float = 0.01,
                 background_m: float = 0.3) -> tuple[float, float]:
    """(low, high): the outermost dense levels of a coordinate, metres.

    A plane (floor, ceiling, wall) is a sharp peak in the 1 cm histogram of its coordinate; floaters
    and furniture are a broad background. Each bin's peak strength is its count above the running
    median of the counts within +-``background_m``. Each half of the values (split at the middle of
    their 5th-95th percentile extent, not at their median: a wall that most views face, the front of
    a lecture hall, holds most points and would pull a median split onto itself) is searched on its own: its outermost bin whose strength reaches ``fraction`` of that half's
    strongest, climbed to the top of its peak (3-bin smoothed strength: a noisy stereo wall is a
    peak several cm wide whose outer tail would put the wall outside the room), refined to the
    median of the values within 2 cm. So a sparsely seen ceiling or wall
    is not lost beside a dense floor (stereo clouds see the floor far more than the ceiling), and
    diffuse floaters beyond a wall or above the ceiling do not count.
    """
    from scipy.ndimage import median_filter

    values = np.asarray(values, dtype=np.float64)
    values = values[np.isfinite(values)]
    if len(values) < 2:
        raise InputError("the cloud has too few points to find its floor, ceiling and walls",
                         hint="pass the whole levelled dense cloud of the room")
    edges = np.arange(values.min(), values.max() + 2 * bin_m, bin_m)
    counts, edges = np.histogram(values, bins=edges)
    window = max(3, int(2 * background_m / bin_m) | 1)
    strength = counts - median_filter(counts.astype(float), size=window, mode="constant")
    centres = 0.5 * (edges[:-1] + edges[1:])
    smooth = np.convolve(strength, np.ones(3) / 3, mode="same")
    middle = float(np.mean(np.percentile(values, [5, 95])))
    levels = []
    for half, outermost in ((edges[:-1] <= middle, 0), (edges[1:] > middle, -1)):
        if not half.any() or strength[half].max() <= 0:
            raise InputError("the room cloud shows no plane on one side of an axis; cannot find opposite walls / "
                             "floor and ceiling", hint="pass the whole levelled dense cloud of the room")
        candidates = np.flatnonzero(half & (strength >= fraction * strength[half].max()))
        centre = centres[peak_top(smooth, int(candidates[outermost]))]
        levels.append(float(np.median(values[np.abs(values - centre) < 0.02])))
    return levels[0], levels[1]


def peak_top(values: np.ndarray, index: int) -> int:
    """Index of the local maximum of ``values`` reached from ``index`` by steps to a larger neighbour."""
    while True:
        neighbours = [i for i in (index - 1, index + 1) if 0 <= i < len(values)]
        best = max(neighbours, key=lambda i: values[i], default=index)
        if values[best] <= values[index]:
            return index
        index = best
