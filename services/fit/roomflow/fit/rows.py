"""Where a fused row of chairs is cut: at the gaps between chairs the points show, not at guesses.

A row of chairs whose backrests fused into one fragment still has fewer points where one chair ends
and the next begins. Along the fragment's long axis the points are counted in bins (1-3 cm: about
``points_per_bin`` points each at the row's mean density, lightly smoothed) per height band: the
whole fragment and the seat band (seats stay apart when backrests fuse; legs are no band: a sled
chair's runners leave its own middle empty). Each band's profile is divided by its local upper level
(the median within one chair width each side, at least ``reference_floor`` x the row's
median: a sparse chair beside dense ones is no gap) and capped at 1; the evidence at a position is
the mean of the bands with enough points (a seat not reconstructed under a whole backrest halves it,
a gap empties both). The row's core runs from its first to its last bin the whole band occupies (at
least ``valley_ratio``): stray points beyond it are no chair.

Cuts go to the deepest minima first whose evidence is under ``valley_ratio`` (a gap), each at least
``min_width_ratio`` x the chair width from every other cut and ``end_margin_ratio`` x it inside the
core's ends (the end chair may be seen in part). A span still
wider than ``max_width_ratio`` chair widths (two chairs with no gap seen between them) is cut at its
deepest minimum under ``weak_valley_ratio`` if it has one, else into equal pieces by the row's own
pitch (the median span between its gaps; the chair width where fewer than two are seen). Without a
gap, a core at most ``one_chair_ratio`` chair widths long is one chair (stray points made it look
oversized); a longer one is flat evidence: the caller falls back to the pitch rule.

Every segment records the rule that cut it: ``split_gaps`` (both its sides at gaps or the row's ends)
or ``split_pitch`` (a side cut by the pitch, here or further up).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d

from roomflow.fit.fragments import Fragment


@dataclass(frozen=True)
class RowSplitSettings:
    """Gap search along a fused row (metres, or ratios to the chair width / the local density)."""

    points_per_bin: float = 10.0  # bin width: this many points per bin at the row's mean density ...
    bin_range_m: tuple[float, float] = (0.01, 0.03)  # ... within these bounds, m
    smooth_bins: float = 0.75  # Gaussian sigma, bins
    min_band_points_per_bin: float = 4.0  # a band with fewer points per bin (on average) reads no gaps
    seat_band: tuple[float, float] = (0.3, 0.6)  # share of the fragment's height above its lowest points
    reference_window_ratio: float = 1.0
    reference_percentile: float = 50.0
    reference_floor: float = 0.3  # the local reference is at least this share of the row's median density
    valley_ratio: float = 0.35
    weak_valley_ratio: float = 0.6
    min_width_ratio: float = 0.7  # cuts at least this x the chair width apart ...
    end_margin_ratio: float = 0.4  # ... and this far inside the core's ends (a chair seen in part)
    max_width_ratio: float = 1.7  # a span between cuts wider than this x the chair width holds two chairs
    one_chair_ratio: float = 1.5  # a core without a gap at most this x the chair width long is one chair
    plateau: float = 0.05  # bins within this evidence of a minimum are its valley; the cut goes to its middle
    end_quantile: float = 0.005  # the profile's ends: stray points beyond these quantiles are ignored


@dataclass(frozen=True)
class RowCut:
    """One boundary between neighbouring chairs: position along the axis (m), evidence, rule."""

    at_m: float
    evidence: float
    rule: str  # "gaps" or "pitch"


@dataclass(frozen=True)
class RowEvidence:
    """The density evidence along a row: bin centres (m along the axis), evidence per bin (0 empty ..
    1 as dense as the chairs beside it) and the core's ends (m)."""

    centres: np.ndarray
    evidence: np.ndarray
    core: tuple[float, float]


def density_evidence(points: np.ndarray, axis: np.ndarray, low: float, high: float, width_m: float,
                     settings: RowSplitSettings) -> RowEvidence:
    """The row's evidence over [low, high] along ``axis`` (m), see the module docstring."""
    coordinate = points[:, :2] @ axis
    inside = (coordinate >= low) & (coordinate <= high)
    length = max(high - low, 1e-6)
    bin_m = float(np.clip(settings.points_per_bin * length / max(inside.sum(), 1), *settings.bin_range_m))
    bins = max(1, int(np.ceil(length / bin_m)))
    centres = low + (np.arange(bins) + 0.5) * bin_m
    z = points[:, 2]
    floor, top = np.quantile(z, 0.01), np.quantile(z, 0.98)
    height = max(top - floor, 1e-6)
    start, end = settings.seat_band
    seat = (z >= floor + start * height) & (z < floor + end * height)
    window = max(3, int(round(2 * settings.reference_window_ratio * width_m / bin_m)) | 1)
    relative = []
    for band in (np.ones(len(points), bool), seat):
        chosen = band & inside
        if chosen.sum() < settings.min_band_points_per_bin * bins:
            continue
        index = np.minimum(((coordinate[chosen] - low) / bin_m).astype(int), bins - 1)
        profile = gaussian_filter1d(np.bincount(index, minlength=bins).astype(float), settings.smooth_bins,
                                    mode="constant")
        local = _local_percentile(profile, settings.reference_percentile, window)
        reference = np.maximum(local, settings.reference_floor * float(np.median(profile)))
        relative.append(np.minimum(profile / np.maximum(reference, 1e-9), 1.0))
    if not relative:
        return RowEvidence(centres, np.ones(bins), (low, high))
    occupied = np.flatnonzero(relative[0] >= settings.valley_ratio)
    core = ((float(centres[occupied[0]] - bin_m / 2), float(centres[occupied[-1]] + bin_m / 2))
            if len(occupied) else (low, high))
    return RowEvidence(centres, np.mean(relative, axis=0), core)


def _local_percentile(values: np.ndarray, percentile: float, window: int) -> np.ndarray:
    """``percentile`` of ``values`` within a centred window of ``window`` bins, over the bins that exist
    (no padding: the row's ends are not repeated)."""
    half = window // 2
    padded = np.r_[np.full(half, np.nan), values, np.full(half, np.nan)]
    return np.nanpercentile(np.lib.stride_tricks.sliding_window_view(padded, 2 * half + 1), percentile, axis=1)


def _local_minima(values: np.ndarray, plateau: float) -> np.ndarray:
    """Indices of the local minima of a 1-D array, each moved to the middle of the run of bins within
    ``plateau`` of its value (a wide empty gap is cut in its middle, not at its first bin)."""
    left = np.r_[np.inf, values[:-1]]
    right = np.r_[values[1:], np.inf]
    centred = set()
    for index in np.flatnonzero((values <= left) & (values <= right)):
        low = values[index] + plateau
        start, end = index, index
        while start > 0 and values[start - 1] <= low:
            start -= 1
        while end < len(values) - 1 and values[end + 1] <= low:
            end += 1
        centred.add((start + end) // 2)
    return np.array(sorted(centred), dtype=int)


def find_cuts(row: RowEvidence, width_m: float, settings: RowSplitSettings) -> list[RowCut]:
    """Cuts along the row (sorted): gaps first (deepest minima under ``valley_ratio``, kept apart by
    ``min_width_ratio`` x ``width_m``), then spans wider than ``max_width_ratio`` x ``width_m`` cut at a
    weaker minimum or by the pitch. Empty when no gap is seen (the evidence is flat)."""
    centres, evidence = row.centres, row.evidence
    low, high = row.core
    min_width, margin = settings.min_width_ratio * width_m, settings.end_margin_ratio * width_m
    minima = _local_minima(evidence, settings.plateau)
    order = minima[np.argsort(evidence[minima], kind="stable")]
    cuts: list[RowCut] = []
    for index in order:
        at, value = float(centres[index]), float(evidence[index])
        if value > settings.valley_ratio:
            break
        if at - low < margin or high - at < margin or any(abs(at - c.at_m) < min_width for c in cuts):
            continue
        cuts.append(RowCut(at, value, "gaps"))
    if not cuts:  # no clear gap: a weaker one where the core holds several chairs, else flat
        weak = _cut_wide_span(row, low, high, width_m, width_m, settings, first=True, last=True)
        return weak if any(c.rule == "gaps" for c in weak) else []
    cuts.sort(key=lambda c: c.at_m)
    bounds = [low, *[c.at_m for c in cuts], high]
    widest = settings.max_width_ratio * width_m
    # the row's own pitch: the median span between two gaps (chair + gap), where two or more are seen
    between = np.diff([c.at_m for c in cuts])
    between = between[between <= widest]
    pitch = float(np.clip(np.median(between), width_m, widest)) if len(between) >= 2 else width_m
    extra: list[RowCut] = []
    for index, (start, end) in enumerate(zip(bounds[:-1], bounds[1:])):
        extra += _cut_wide_span(row, start, end, width_m, pitch, settings, first=index == 0,
                                last=index == len(bounds) - 2)
    return sorted(cuts + extra, key=lambda c: c.at_m)


def _cut_wide_span(row: RowEvidence, start: float, end: float, width_m: float, pitch_m: float,
                   settings: RowSplitSettings, first: bool = False, last: bool = False) -> list[RowCut]:
    """Cuts in a span holding several chairs without a clear gap (none where it holds one): its deepest
    minimum under ``weak_valley_ratio`` (recursively), else equal pieces of about ``pitch_m``. ``first``
    / ``last``: the span starts / ends at the core's end (a margin there, not a chair width)."""
    if end - start <= settings.max_width_ratio * width_m:
        return []
    min_width, margin = settings.min_width_ratio * width_m, settings.end_margin_ratio * width_m
    inside = np.flatnonzero((row.centres > start + (margin if first else min_width))
                            & (row.centres < end - (margin if last else min_width)))
    minima = inside[np.isin(inside, _local_minima(row.evidence, settings.plateau))]
    if len(minima):
        best = minima[np.argmin(row.evidence[minima])]
        if row.evidence[best] <= settings.weak_valley_ratio:
            at = float(row.centres[best])
            return (_cut_wide_span(row, start, at, width_m, pitch_m, settings, first=first)
                    + [RowCut(at, float(row.evidence[best]), "gaps")]
                    + _cut_wide_span(row, at, end, width_m, pitch_m, settings, last=last))
    pieces = max(2, int(round((end - start) / pitch_m)))
    return [RowCut(start + (end - start) * k / pieces, 1.0, "pitch") for k in range(1, pieces)]


def split_row(fragment: Fragment, width_m: float,
              settings: RowSplitSettings = RowSplitSettings()) -> list[Fragment] | None:
    """The fragment cut along its footprint's long axis where the chairs' gaps are (``width_m``: one
    chair's extent along the row, m), each segment flagged ``split`` and ``split_gaps`` or
    ``split_pitch``; ``[fragment]`` when it shows no gap and its core spans at most
    ``one_chair_ratio`` chair widths (one chair with stray points beside it); None when a longer row
    shows no gap (flat evidence: the caller's pitch rule)."""
    axis = np.asarray(fragment.footprint.long_axis)
    coordinate = fragment.points[:, :2] @ axis
    low, high = np.quantile(coordinate, [settings.end_quantile, 1 - settings.end_quantile])
    row = density_evidence(fragment.points, axis, float(low), float(high), width_m, settings)
    cuts = find_cuts(row, width_m, settings)
    if not cuts:
        return [fragment] if row.core[1] - row.core[0] <= settings.one_chair_ratio * width_m else None
    positions = np.array([c.at_m for c in cuts])
    labels = np.searchsorted(positions, coordinate)
    rules = ["gaps", *[c.rule for c in cuts], "gaps"]  # the row's ends are no guess
    segments = []
    for label in range(len(cuts) + 1):
        chosen = labels == label
        if not chosen.any():
            continue
        rule = "split_gaps" if rules[label] == rules[label + 1] == "gaps" else "split_pitch"
        segments.append(Fragment(fragment.points[chosen], fragment.colors[chosen], list(fragment.instance_ids),
                                 split_flags(fragment.flags, rule)))
    return segments


def split_flags(flags: list[str], rule: str) -> list[str]:
    """A segment's flags: its parent's plus ``split`` and ``rule`` (``split_gaps`` or ``split_pitch``);
    one pitch cut anywhere up the chain makes it ``split_pitch``."""
    result = set(flags) | {"split", rule}
    if "split_pitch" in result:
        result.discard("split_gaps")
    return sorted(result)
