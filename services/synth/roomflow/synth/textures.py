"""Procedural textures evaluated at 3D hit points (room frame, metres), vectorised over pixels.

Multi-scale (pink) noise, projected triplanar onto every surface with a per-surface offset,
gives non-repeating detail that SIFT can match between views; patterns on top (ceiling tiles, diffuser rings, exhaust slats, door and window
frames) make the patches recognisable, and ArUco markers are looked up from cv2.aruco bitmaps.
All colours are linear RGB in 0..1.
"""

from __future__ import annotations

import colorsys

import cv2
import numpy as np
import scipy.fft

TEXTURE_PX = 2048  # texture image edge, pixels
TEXEL_M = 0.005  # metres per texel: the texture repeats every 10.24 m


class NoiseTexture:
    """A seeded periodic 2D pink-noise image (amplitude ~ 1/f, no detail finer than ``finest_m``).

    Surfaces are textured by triplanar projection: a hit point's two coordinates across the
    dominant axis of its normal (metres, plus a per-surface offset) index the image through
    cv2.remap (bilinear, wrapping), which costs a few milliseconds per megapixel.
    """

    def __init__(self, seed: int, size_px: int = TEXTURE_PX, texel_m: float = TEXEL_M,
                 finest_m: float = 0.012, coarsest_m: float = 1.5) -> None:
        rng = np.random.default_rng(seed)
        fy = (np.fft.fftfreq(size_px)[:, None] / texel_m).astype(np.float32)  # cycles per metre
        fx = (np.fft.rfftfreq(size_px)[None, :] / texel_m).astype(np.float32)
        f = np.hypot(fx, fy)
        gain = np.where((f > 1 / coarsest_m) & (f < 1 / finest_m), 1.0 / np.maximum(f, 1e-6) ** 0.75, 0.0)
        spectrum = (rng.standard_normal(f.shape, dtype=np.float32)
                    + 1j * rng.standard_normal(f.shape, dtype=np.float32)) * gain
        image = scipy.fft.irfft2(spectrum.astype(np.complex64), s=(size_px, size_px), workers=2).astype(np.float32)
        self.image = (image - image.mean()) / (image.std() * 2.5)  # about -1..1
        self.texel_m = texel_m

    def lookup(self, a_m: np.ndarray, b_m: np.ndarray) -> np.ndarray:
        """Noise (about -1..1) at surface coordinates (metres), any matching shapes."""
        shape = np.shape(a_m)
        count = int(np.prod(shape))
        rows = -(-count // 4096)
        period = float(self.image.shape[0])
        maps = []
        for coordinate in (a_m, b_m):
            flat = np.zeros(rows * 4096, np.float32)  # remap wants maps under 32767 px a side
            flat[:count] = np.ravel(coordinate)
            flat *= np.float32(1.0 / self.texel_m)
            np.mod(flat, np.float32(period), out=flat)
            maps.append(flat.reshape(rows, 4096))
        values = cv2.remap(self.image, maps[0], maps[1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)
        return values.ravel()[:count].reshape(shape)


def instance_tint(instance: int, category: str, seed: int) -> np.ndarray:
    """A per-object base colour: varied hues for chairs, wood for tables, clothes for people."""
    rng = np.random.default_rng([seed, instance, 7])
    if category == "table":
        hue, sat, val = rng.uniform(0.06, 0.11), rng.uniform(0.45, 0.65), rng.uniform(0.45, 0.7)
    elif category == "person":
        hue, sat, val = rng.random(), rng.uniform(0.2, 0.5), rng.uniform(0.3, 0.7)
    else:
        hue, sat, val = rng.random(), rng.uniform(0.45, 0.85), rng.uniform(0.35, 0.8)
    return np.array(colorsys.hsv_to_rgb(hue, sat, val), dtype=np.float32)


def ceiling_tiles(x: np.ndarray, y: np.ndarray, pitch: float = 0.6, line: float = 0.012) -> np.ndarray:
    """1 on tile faces, 0 on the grid of dark lines between suspended-ceiling tiles."""
    fx, fy = np.mod(x, pitch), np.mod(y, pitch)
    on_line = (np.minimum(fx, pitch - fx) < line / 2) | (np.minimum(fy, pitch - fy) < line / 2)
    return (~on_line).astype(np.float32)


def supply_pattern(dx: np.ndarray, dy: np.ndarray, half: float) -> np.ndarray:
    """Square diffuser: concentric square rings (0 dark slot .. 1 bright vane), dx, dy from its centre."""
    r = np.maximum(np.abs(dx), np.abs(dy)) / half
    rings = (np.mod(r * 6.0, 1.0) < 0.55).astype(np.float32)
    return np.where(r < 0.25, 1.0, rings) * 0.6 + 0.35


def exhaust_pattern(along_short: np.ndarray, spacing: float = 0.025) -> np.ndarray:
    """Exhaust grille: parallel dark slats across the short side."""
    return np.where(np.mod(along_short, spacing) < spacing * 0.45, 0.12, 0.45).astype(np.float32)


def aruco_bitmap(marker_id: int, dictionary: str = "DICT_4X4_50", pixels: int = 240) -> np.ndarray:
    """The marker's bitmap (pixels x pixels, 0 black .. 1 white), row 0 at the top."""
    aruco = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary))
    image = cv2.aruco.generateImageMarker(aruco, marker_id, pixels)
    return (image.astype(np.float32) / 255.0)
