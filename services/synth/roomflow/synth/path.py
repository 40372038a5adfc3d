"""The camera walk of a capture: back and forth across the width (x), sliding along the length (y).

Camera centres sit ``height_m`` above the local floor (tiers included) with small position and
rotation jitter; the panorama's forward axis (+z_pano) follows the walking direction. Rotations
are world_from_pano (roomflow.core.contracts.capture): an upright panorama has y_pano = -z_world.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy.spatial.transform import Rotation

from roomflow.core.contracts.scene import RoomShell
from roomflow.core.errors import InputError
from roomflow.synth.spec import PathSpec


def upright_world_from_pano(heading_rad: float) -> np.ndarray:
    """3x3 world_from_pano of a level panorama looking along heading (CCW from +x, about +z)."""
    forward = np.array([math.cos(heading_rad), math.sin(heading_rad), 0.0])
    down = np.array([0.0, 0.0, -1.0])
    right = np.cross(down, forward)
    return np.column_stack([right, down, forward])


def serpentine(shell: RoomShell, spec: PathSpec) -> np.ndarray:
    """(K, 2) polyline vertices of the walk: lanes along x at evenly spaced y."""
    lx, ly, _ = shell.size
    margin_x, margin_y = min(spec.margin_m, lx / 2 * 0.9), min(spec.margin_m, ly / 2 * 0.9)
    lanes = max(1, int(round((ly - 2 * margin_y) / spec.lane_spacing_m)) + 1)
    ys = np.linspace(margin_y, ly - margin_y, lanes) if lanes > 1 else np.array([ly / 2])
    vertices = []
    for index, y in enumerate(ys):
        xs = (margin_x, lx - margin_x) if index % 2 == 0 else (lx - margin_x, margin_x)
        vertices += [(xs[0], y), (xs[1], y)]
    return np.array(vertices)


def camera_path(shell: RoomShell, spec: PathSpec, frames: int, rng: np.random.Generator,
                distance: Callable[[np.ndarray], np.ndarray] | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
    """``frames`` (centre (3,), world_from_pano (3, 3)) poses evenly spaced along the walk.

    ``distance`` (room points -> distance to the nearest surface, m) keeps every centre at least
    ``spec.clearance_m`` from the geometry by re-drawing its jitter, then nudging it sideways.
    """
    polyline = serpentine(shell, spec)
    segments = np.diff(polyline, axis=0)
    lengths = np.linalg.norm(segments, axis=1)
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
    poses = []
    for index in range(frames):
        target = (index + 0.5) / frames * cumulative[-1]
        segment = min(int(np.searchsorted(cumulative, target, side="right")) - 1, len(segments) - 1)
        along = (target - cumulative[segment]) / max(lengths[segment], 1e-9)
        xy = polyline[segment] + along * segments[segment]
        heading = math.atan2(segments[segment][1], segments[segment][0])
        for attempt in range(40):
            spread = spec.jitter_m if attempt < 10 else 0.05 * (attempt - 9)
            jitter = rng.normal(scale=max(spread, 1e-9), size=3)
            x, y = np.clip(xy + jitter[:2], 0.05, np.array(shell.size[:2]) - 0.05)
            centre = np.array([x, y, shell.floor_height_at(x, y) + spec.height_m + jitter[2] * 0.5])
            if distance is None or distance(centre[None])[0] >= spec.clearance_m:
                break
        else:
            raise InputError(f"camera path: no free spot for frame {index} near ({xy[0]:.2f}, {xy[1]:.2f}) m "
                             f"{spec.height_m} m above the floor", hint="lower path.clearance_m or move objects off the walk")
        tilt = np.deg2rad(rng.normal(scale=spec.jitter_deg, size=2)) if spec.jitter_deg else np.zeros(2)
        yaw = heading + (np.deg2rad(rng.normal(scale=spec.yaw_jitter_deg)) if spec.yaw_jitter_deg else 0.0)
        rotation = Rotation.from_rotvec([tilt[0], tilt[1], 0.0]).as_matrix() @ upright_world_from_pano(yaw)
        poses.append((centre, rotation))
    return poses
