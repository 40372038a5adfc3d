"""Equirectangular (360) images and the pinhole views cut from them.

Panorama frame (the same as pycolmap.panorama): x right, y down, z forward, so an upright
panorama has y pointing at the floor. Pixel (u, v) of a W x 2W... W x H = 2H x H image, with
pixel centres at +0.5:
    yaw   = atan2(x, z)              in (-pi, pi], 0 at the image centre column, + to the right
    pitch = -atan2(y, hypot(x, z))   + up
    u = (1 + yaw / pi) / 2 * W,   v = (1 - 2 pitch / pi) / 2 * H
A virtual view is a pinhole camera at the panorama centre with camera-from-panorama rotation R:
a ray d_cam in the view maps to d_pano = R^T d_cam.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np


def pixel_to_ray(u: np.ndarray, v: np.ndarray, width: int, height: int) -> np.ndarray:
    """Equirect pixel coordinates (continuous, centre of top-left pixel = 0.5) -> unit rays (N,3)."""
    yaw = (2.0 * np.asarray(u) / width - 1.0) * np.pi
    pitch = (1.0 - 2.0 * np.asarray(v) / height) * np.pi / 2.0
    cos_pitch = np.cos(pitch)
    return np.stack([cos_pitch * np.sin(yaw), -np.sin(pitch), cos_pitch * np.cos(yaw)], axis=-1)


def ray_to_pixel(rays: np.ndarray, width: int, height: int) -> np.ndarray:
    """Rays (..., 3) in the panorama frame -> equirect pixel coordinates (..., 2)."""
    x, y, z = rays[..., 0], rays[..., 1], rays[..., 2]
    yaw = np.arctan2(x, z)
    pitch = -np.arctan2(y, np.hypot(x, z))
    return np.stack([(1.0 + yaw / np.pi) / 2.0 * width, (1.0 - 2.0 * pitch / np.pi) / 2.0 * height], axis=-1)


def equirect_rays(width: int, height: int) -> np.ndarray:
    """(H, W, 3) unit rays of every equirect pixel centre, panorama frame."""
    u, v = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    return pixel_to_ray(u, v, width, height)


def virtual_rotations(num_yaw: int, pitches_deg: Sequence[float]) -> list[np.ndarray]:
    """Camera-from-panorama rotations of a ring of virtual views per pitch (pitch + = up).

    Rings with a positive pitch are offset by half a yaw step so neighbouring rings interleave.
    """
    rotations = []
    for pitch_deg in pitches_deg:
        offset = 180.0 / num_yaw if pitch_deg > 0 else 0.0
        for yaw_deg in np.linspace(0.0, 360.0, num_yaw, endpoint=False) + offset:
            pitch, yaw = np.deg2rad(-pitch_deg), np.deg2rad(-yaw_deg)
            rot_x = np.array([[1, 0, 0], [0, np.cos(pitch), -np.sin(pitch)], [0, np.sin(pitch), np.cos(pitch)]])
            rot_y = np.array([[np.cos(yaw), 0, np.sin(yaw)], [0, 1, 0], [-np.sin(yaw), 0, np.cos(yaw)]])
            rotations.append(rot_x @ rot_y)
    return rotations


def pinhole_intrinsics(size: int, fov_deg: float) -> np.ndarray:
    """3x3 K of a square size x size pinhole view with the given full field of view."""
    focal = size / 2.0 / np.tan(np.deg2rad(fov_deg) / 2.0)
    return np.array([[focal, 0, size / 2.0], [0, focal, size / 2.0], [0, 0, 1.0]])


def pinhole_maps(cam_from_pano: np.ndarray, K: np.ndarray, width: int, height: int,
                 pano_width: int, pano_height: int) -> tuple[np.ndarray, np.ndarray]:
    """cv2.remap maps (float32) sampling an equirect image for a pinhole view."""
    u, v = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    pixels = np.stack([u, v, np.ones_like(u)], axis=-1)
    rays_cam = pixels @ np.linalg.inv(K).T
    rays_pano = rays_cam @ np.asarray(cam_from_pano)  # R^T d for row vectors
    uv = ray_to_pixel(rays_pano, pano_width, pano_height) - 0.5  # remap uses pixel-centre = integer
    return uv[..., 0].astype(np.float32), uv[..., 1].astype(np.float32)


def equirect_to_pinhole(image: np.ndarray, cam_from_pano: np.ndarray, K: np.ndarray,
                        width: int, height: int, nearest: bool = False) -> np.ndarray:
    """Cut a pinhole view from an equirect image. ``nearest`` for label/id maps, linear otherwise."""
    map_x, map_y = pinhole_maps(cam_from_pano, K, width, height, image.shape[1], image.shape[0])
    interpolation = cv2.INTER_NEAREST if nearest else cv2.INTER_LINEAR
    return cv2.remap(image, map_x, map_y, interpolation, borderMode=cv2.BORDER_WRAP)
