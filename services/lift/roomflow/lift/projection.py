"""Point -> pixel projection of many points into one view, and frustum culling of point chunks.

Convention (roomflow.core.contracts.cameras): X_cam = R X + t, u = fx x/z + cx, v = fy y/z + cy, the
top-left pixel centre at (0.5, 0.5): pixel column = floor(u), row = floor(v).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roomflow.core.contracts.cameras import CameraView

NEAR_M = 1e-3  # points closer than this along the optical axis are not projected


@dataclass(frozen=True)
class ViewProjector:
    """float32 P = K R and K t of one view, for fast projection of (3, N) coordinate blocks."""

    name: str
    width: int
    height: int
    projection: np.ndarray  # (3,3) float32 K R
    offset: np.ndarray  # (3,1) float32 K t
    planes: np.ndarray  # (5,4) frustum half-spaces n.X + d >= 0 in the world frame

    @classmethod
    def of(cls, view: CameraView) -> "ViewProjector":
        R, t, K = view.R, view.t, view.K
        # camera-frame planes through the optical centre: x >= (0 - cx) z / fx etc., and z >= near
        normals_cam = np.array([[view.fx, 0, view.cx], [-view.fx, 0, view.width - view.cx],
                                [0, view.fy, view.cy], [0, -view.fy, view.height - view.cy], [0, 0, 1.0]])
        offsets = np.array([0, 0, 0, 0, -NEAR_M])
        normals_world = normals_cam @ R  # n_w = R^T n_c (row vectors)
        d_world = normals_cam @ t + offsets
        planes = np.concatenate([normals_world, d_world[:, None]], axis=1)
        return cls(view.name, view.width, view.height, (K @ R).astype(np.float32),
                   (K @ t).astype(np.float32).reshape(3, 1), planes)

    def sees_box(self, low: np.ndarray, high: np.ndarray) -> bool:
        """False when the axis-aligned box [low, high] lies entirely outside one frustum plane (conservative)."""
        normals, offsets = self.planes[:, :3], self.planes[:, 3]
        farthest = np.where(normals > 0, high, low)  # the corner furthest along each normal
        return bool(np.all(np.einsum("ij,ij->i", normals, farthest) + offsets >= 0))

    def pixels(self, xyz_t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Project (3, N) float32 world points: flat pixel index row * width + col (-1 outside the image
        or behind the camera), depth z along the optical axis, and the column; each (N,)."""
        homogeneous = self.projection @ xyz_t
        homogeneous += self.offset
        z = homogeneous[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            inverse = np.float32(1.0) / z
            u = homogeneous[0]
            u *= inverse
            v = homogeneous[1]
            v *= inverse
            inside = z > NEAR_M
            inside &= u >= 0
            inside &= u < self.width
            inside &= v >= 0
            inside &= v < self.height
            col = u.astype(np.int32)
            row = v.astype(np.int32)
        flat = row
        flat *= np.int32(self.width)
        flat += col
        return np.where(inside, flat, np.int32(-1)), z, col
