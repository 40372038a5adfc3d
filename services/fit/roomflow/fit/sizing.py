"""Size classes (METHOD.md step 9): undersized -> dropped, normal -> one object, oversized -> split.

Extents are compared yaw-free: the fragment's oriented footprint (long >= short) and height against
the category's nominal size sorted the same way. An oversized fragment (>= ``oversize_ratio`` x
nominal along a footprint axis) is split along its long axis, each segment classified again: chairs
(``gaps``, roomflow.fit.rows) where the points' density shows the gaps between them, and by the pitch
(``kmeans``: ``k`` = length / nominal pitch segments by 1-D k-means from equal bins) only where the
density along the row is flat; tables (``top-gaps``) only where their top has a gap. Each segment is
flagged with the rule that cut it (``split_gaps`` or ``split_pitch``).
"""

from __future__ import annotations

from dataclasses import dataclass
import warnings
from enum import StrEnum

import numpy as np
from scipy.cluster.vq import kmeans2

from roomflow.fit.fragments import Fragment
from roomflow.fit.rows import split_flags, split_row


class SizeClass(StrEnum):
    UNDERSIZED = "undersized"
    NORMAL = "normal"
    OVERSIZED = "oversized"


@dataclass(frozen=True)
class NominalSize:
    """Expected object extents, metres: footprint long >= short, and height."""

    long: float
    short: float
    height: float

    @classmethod
    def from_extents(cls, extents: tuple[float, float, float]) -> "NominalSize":
        long, short = sorted(extents[:2], reverse=True)
        return cls(float(long), float(short), float(extents[2]))


def classify(fragment: Fragment, nominal: NominalSize, undersized_ratio: float = 0.5,
             oversize_ratio: float = 1.5, min_points: int = 30, thin_ratio: float = 0.3) -> SizeClass:
    """Undersized when smaller than ``undersized_ratio`` x nominal in footprint AND height, or thinner
    than ``thin_ratio`` x the nominal short side (a lone backrest, a strip of wall or floor)."""
    footprint = fragment.footprint
    if len(fragment) < min_points:
        return SizeClass.UNDERSIZED
    if max(footprint.long / nominal.long, fragment.height / nominal.height) < undersized_ratio:
        return SizeClass.UNDERSIZED
    if footprint.short < thin_ratio * nominal.short:
        return SizeClass.UNDERSIZED
    if footprint.long >= oversize_ratio * nominal.long or footprint.short >= oversize_ratio * nominal.short:
        return SizeClass.OVERSIZED
    return SizeClass.NORMAL


def row_pitch(fragment: Fragment, nominal: NominalSize) -> float:
    """One object's extent along the fragment's long axis (m): the fragment's short side is one
    object's depth or width, the other nominal side is the pitch along the row."""
    footprint = fragment.footprint
    across_is_long = abs(footprint.short - nominal.long) < abs(footprint.short - nominal.short)
    return nominal.short if across_is_long else nominal.long


def segment_count(fragment: Fragment, nominal: NominalSize) -> int:
    """How many objects lie side by side along the long axis (>= 2 for an oversized fragment)."""
    return max(2, int(round(fragment.footprint.long / row_pitch(fragment, nominal))))


def split_along_long_axis(fragment: Fragment, k: int) -> list[Fragment]:
    """Split into ``k`` segments along the footprint's long axis (1-D k-means from equal bins)."""
    axis = np.asarray(fragment.footprint.long_axis)
    coordinate = fragment.points[:, :2] @ axis
    low, high = coordinate.min(), coordinate.max()
    init = low + (np.arange(k) + 0.5) * (high - low) / k
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # an empty cluster: handled below
        _, labels = kmeans2(coordinate[:, None], init[:, None], minit="matrix", iter=30)
    if len(np.unique(labels)) < k:  # k-means lost a segment: fall back to equal bins
        labels = np.minimum(((coordinate - low) / (high - low) * k).astype(int), k - 1)
    segments = []
    for label in range(k):
        chosen = labels == label
        if chosen.any():
            segments.append(Fragment(fragment.points[chosen], fragment.colors[chosen],
                                     list(fragment.instance_ids), split_flags(fragment.flags, "split_pitch")))
    return segments


def split_at_top_gaps(fragment: Fragment, min_gap_m: float = 0.04, bin_m: float = 0.01,
                      band_m: float = 0.02) -> list[Fragment]:
    """A table fragment cut where its top has a gap along the long axis (no top point in a run of at
    least ``min_gap_m``): two tables end to end; one long table has no gap and stays whole. The top is
    the points within ``band_m`` of the highest dense level (roomflow.fit.table_fit.top_height)."""
    from roomflow.fit.table_fit import top_height  # table_fit -> chair_fit -> sizing: import here

    points = fragment.points
    top = np.abs(points[:, 2] - top_height(points, float(points[:, 2].min()))) <= band_m
    axis = np.asarray(fragment.footprint.long_axis)
    coordinate = points[:, :2] @ axis
    if top.sum() < 10:
        return [fragment]
    low = coordinate[top].min()
    occupied = np.bincount(((coordinate[top] - low) / bin_m).astype(int))
    empty = np.r_[occupied == 0, False]
    cuts, run_start = [], None
    for index, is_empty in enumerate(empty):
        if is_empty and run_start is None:
            run_start = index
        elif not is_empty and run_start is not None:
            if (index - run_start) * bin_m >= min_gap_m:
                cuts.append(low + (run_start + index) / 2 * bin_m)
            run_start = None
    if not cuts:
        return [fragment]
    labels = np.searchsorted(np.asarray(cuts), coordinate)
    return [Fragment(points[labels == k], fragment.colors[labels == k], list(fragment.instance_ids),
                     split_flags(fragment.flags, "split_gaps")) for k in range(len(cuts) + 1) if (labels == k).any()]


def size_filter(fragments: list[Fragment], nominal: NominalSize, undersized_ratio: float = 0.5,
                oversize_ratio: float = 1.5, min_points: int = 30, max_depth: int = 3, thin_ratio: float = 0.3,
                split_rule: str = "kmeans") -> tuple[list[Fragment], list[Fragment]]:
    """(kept single-object fragments, dropped undersized ones); oversized ones are split recursively:
    ``gaps`` where the density along the row shows gaps between objects (chairs in a fused row), else
    as ``kmeans``; ``kmeans`` into the count of nominal objects along the long axis; ``top-gaps`` only
    where the top has a gap (tables: a 2 m table is one table, whatever the nominal)."""
    kept: list[Fragment] = []
    dropped: list[Fragment] = []
    pending = [(f, 0) for f in fragments]
    while pending:
        fragment, depth = pending.pop()
        size_class = classify(fragment, nominal, undersized_ratio, oversize_ratio, min_points, thin_ratio)
        if size_class is SizeClass.UNDERSIZED:
            dropped.append(fragment)
        elif size_class is SizeClass.OVERSIZED and depth < max_depth and split_rule == "top-gaps":
            segments = split_at_top_gaps(fragment)
            if len(segments) == 1:
                kept.append(fragment)
            else:
                pending.extend((s, depth + 1) for s in segments)
        elif size_class is SizeClass.OVERSIZED and depth < max_depth:
            segments = split_row(fragment, row_pitch(fragment, nominal)) if split_rule == "gaps" else None
            if segments is None:  # no gap seen in a row (or asked for): by the pitch
                segments = split_along_long_axis(fragment, segment_count(fragment, nominal))
            if len(segments) == 1:  # one object with stray points beside it
                kept.append(fragment)
            else:
                pending.extend((s, depth + 1) for s in segments)
        else:
            kept.append(fragment)
    return kept, dropped
