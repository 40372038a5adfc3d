"""Duplicates on tiers: one chair split into two partial parts (seat seen from above, back from below).

The paper's auditorium counted 242 chairs as 273 because connected components took such a pair as
two chairs. A pair is merged when (1) neither part is a complete object (footprint or height below
``complete_ratio`` x nominal), (2) the parts come within ``max_gap_m`` of each other, (3) together
they fit one object's footprint (<= ``max_size_ratio`` x nominal) and (4) they stack: the union
reaches from its floor to at least ``complete_ratio`` x the nominal height, which neither part does
alone, and one part floats above its floor (>= 0.2 x nominal height) and reaches higher than the
other. Floaters (fewer than ``min_points``, or under ``part_ratio`` x nominal in footprint and
height) never take part. ``floor_at(x, y)`` gives the floor height (the tier) under a point.
Greedy, closest pairs first.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.spatial import cKDTree

from roomflow.fit.fragments import Fragment, merge
from roomflow.fit.sizing import NominalSize


def _top_above_floor(fragment: Fragment, floor_at: Callable[[float, float], float]) -> float:
    cx, cy = fragment.footprint.centre
    return fragment.z_range[1] - floor_at(cx, cy)


def _substantial(fragment: Fragment, nominal: NominalSize, ratio: float) -> bool:
    """A real part (seat or back), not a floater: spans ``ratio`` of the nominal footprint or height."""
    return max(fragment.footprint.long / nominal.long, fragment.height / nominal.height) >= ratio


def _stacked(a: Fragment, b: Fragment, nominal: NominalSize, floor_at: Callable[[float, float], float],
             lift_ratio: float = 0.2) -> bool:
    """One part floats above its floor (the back seen from below) while the other stands lower."""
    def lift(fragment: Fragment) -> float:
        cx, cy = fragment.footprint.centre
        return fragment.z_range[0] - floor_at(cx, cy)

    high, low = sorted((a, b), key=lift, reverse=True)
    return lift(high) >= lift_ratio * nominal.height and high.z_range[1] > low.z_range[1]


def is_complete(fragment: Fragment, nominal: NominalSize, floor_at: Callable[[float, float], float],
                ratio: float) -> bool:
    """Spans the nominal footprint and reaches the nominal height above its floor."""
    return (fragment.footprint.long >= ratio * nominal.long and fragment.height >= ratio * nominal.height
            and _top_above_floor(fragment, floor_at) >= ratio * nominal.height)


def merge_tier_duplicates(fragments: list[Fragment], nominal: NominalSize,
                          floor_at: Callable[[float, float], float] = lambda x, y: 0.0,
                          max_gap_m: float = 0.25, complete_ratio: float = 0.75,
                          max_size_ratio: float = 1.3, min_points: int = 30,
                          part_ratio: float = 0.5) -> tuple[list[Fragment], int]:
    """(fragments with stacked partial pairs merged, number of pairs merged)."""
    partial = [i for i, f in enumerate(fragments)
               if len(f) >= min_points and _substantial(f, nominal, part_ratio)
               and not is_complete(f, nominal, floor_at, complete_ratio)]
    if len(partial) < 2:
        return list(fragments), 0
    centres = np.array([fragments[i].footprint.centre for i in partial])
    reach = np.hypot(nominal.long, nominal.short) * max_size_ratio
    candidates = []
    for a, b in cKDTree(centres).query_pairs(reach):
        i, j = partial[a], partial[b]
        gap = float(cKDTree(fragments[i].points).query(fragments[j].points, k=1)[0].min())
        if gap <= max_gap_m:
            candidates.append((gap, i, j))
    used: set[int] = set()
    replaced: dict[int, Fragment] = {}
    for gap, i, j in sorted(candidates):
        if i in used or j in used:
            continue
        union = merge([fragments[i], fragments[j]], flag="duplicate_merged")
        fits = (union.footprint.long <= max_size_ratio * nominal.long
                and union.footprint.short <= max_size_ratio * nominal.short
                and union.height <= max_size_ratio * nominal.height)
        if fits and _stacked(fragments[i], fragments[j], nominal, floor_at) \
                and is_complete(union, nominal, floor_at, complete_ratio):
            used.update((i, j))
            replaced[i] = union
    result = [replaced[i] if i in replaced else f for i, f in enumerate(fragments) if i not in used or i in replaced]
    return result, len(replaced)
