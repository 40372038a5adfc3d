"""Vents: ``vent`` instances lifted to supply / exhaust rectangles on the ceiling (VentPatch).

Each vent (fragments within ``link_gap_m`` joined first) becomes the axis-aligned rectangle of its
points near the ceiling (robust ``edge_quantile`` extents), clipped to the ceiling. Documented
rule, a parameter the user can override (and every patch's ``kind`` can be edited in scene.json):
synth draws supply diffusers as 0.60 x 0.60 m squares and exhaust grilles as 0.60 x 0.30 m
rectangles, so an aspect ratio (long / short side) >= ``exhaust_aspect_ratio`` means exhaust,
anything squarer supply.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roomflow.core.contracts.scene import VentPatch
from roomflow.fit.fragments import Fragment
from roomflow.fit.healing import link_fragments
from roomflow.fit.sizing import NominalSize


@dataclass(frozen=True)
class VentSettings:
    exhaust_aspect_ratio: float = 1.5
    link_gap_m: float = 0.05
    ceiling_band_m: float = 0.15
    edge_quantile: float = 0.003
    min_side_m: float = 0.08
    min_points: int = 20


def vent_kind(size: tuple[float, float], exhaust_aspect_ratio: float) -> str:
    """'exhaust' for elongated rectangles (long/short >= ratio), else 'supply'."""
    long, short = max(size), min(size)
    return "exhaust" if short <= 0 or long / short >= exhaust_aspect_ratio else "supply"


def fit_vents(fragments: list[Fragment], ceiling_z: float, room_xy: tuple[float, float],
              settings: VentSettings = VentSettings()) -> tuple[list[VentPatch], int]:
    """(patches, number of vent fragments dropped as too small / not on the ceiling)."""
    joined = link_fragments(fragments, NominalSize(0.6, 0.6, 1.0), settings.link_gap_m, 0.01, max_size_ratio=2.0)
    patches: list[VentPatch] = []
    dropped = 0
    counters = {"supply": 0, "exhaust": 0}
    for fragment in joined:
        near = fragment.points[fragment.points[:, 2] > ceiling_z - settings.ceiling_band_m]
        if len(near) < settings.min_points:
            dropped += 1
            continue
        low, high = np.quantile(near[:, :2], [settings.edge_quantile, 1 - settings.edge_quantile], axis=0)
        low, high = np.maximum(low, 0.0), np.minimum(high, room_xy)
        size = high - low
        if size.min() < settings.min_side_m:
            dropped += 1
            continue
        kind = vent_kind((float(size[0]), float(size[1])), settings.exhaust_aspect_ratio)
        patch_id = f"{kind}-{counters[kind]}"
        counters[kind] += 1
        patches.append(VentPatch(id=patch_id, kind=kind, centre=tuple(float(v) for v in (low + high) / 2),
                                 size=tuple(float(v) for v in size),
                                 provenance=f"detected from vent instances {fragment.instance_ids}"))
    return patches, dropped
