"""Point cloud format: one ``.npy`` file of a structured dtype, memory-mappable and streamable.

Each record is 15 bytes: ``x, y, z`` float32 (metres in the frame the producer states, normally
the room frame) and ``r, g, b`` uint8. 90 M points -> 1.35 GB. Read with :func:`open_cloud`
(``np.load(mmap_mode='r')``: nothing is read until used) and iterate in chunks with
:func:`iter_chunks`; write incrementally with :class:`CloudWriter`. Per-point attributes (labels,
votes) are separate ``.npy`` arrays of the same length. PLY is only for export to people/tools.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from roomflow.core.errors import InputError

CLOUD_DTYPE = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("r", "u1"), ("g", "u1"), ("b", "u1")])
DEFAULT_CHUNK_POINTS = 2_000_000


def make_cloud(xyz: np.ndarray, rgb: np.ndarray | None = None) -> np.ndarray:
    """Pack (N,3) xyz and optional (N,3) uint8 rgb into a CLOUD_DTYPE array."""
    xyz = np.asarray(xyz)
    if xyz.ndim != 2 or xyz.shape[1] != 3:
        raise InputError(f"cloud xyz must have shape (N, 3), got {xyz.shape}")
    cloud = np.empty(len(xyz), dtype=CLOUD_DTYPE)
    cloud["x"], cloud["y"], cloud["z"] = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    if rgb is None:
        rgb = np.full((len(xyz), 3), 128, dtype=np.uint8)
    rgb = np.asarray(rgb)
    if rgb.dtype != np.uint8:
        rgb = np.clip(rgb * (255.0 if rgb.max(initial=0) <= 1.0 else 1.0), 0, 255).astype(np.uint8)
    cloud["r"], cloud["g"], cloud["b"] = rgb[:, 0], rgb[:, 1], rgb[:, 2]
    return cloud


def xyz_of(cloud: np.ndarray) -> np.ndarray:
    """(N,3) float32 copy of the coordinates."""
    return np.stack([cloud["x"], cloud["y"], cloud["z"]], axis=1).astype(np.float32, copy=False)


def rgb_of(cloud: np.ndarray) -> np.ndarray:
    """(N,3) uint8 copy of the colours."""
    return np.stack([cloud["r"], cloud["g"], cloud["b"]], axis=1)


def save_cloud(path: Path | str, cloud: np.ndarray) -> Path:
    """Write a CLOUD_DTYPE array atomically."""
    path = Path(path)
    if cloud.dtype != CLOUD_DTYPE:
        raise InputError(f"save_cloud expects CLOUD_DTYPE records, got {cloud.dtype}")
    if bad := count_non_finite(cloud):
        raise InputError(f"{path}: {bad} of {len(cloud)} points have a NaN or infinite coordinate: not saved",
                         hint="drop non-finite points before saving")
    temporary = path.with_name(path.name + ".tmp.npy")
    np.save(temporary, cloud)
    temporary.replace(path)
    return path


def open_cloud(path: Path | str, check_finite: bool = True) -> np.ndarray:
    """Memory-map a cloud file (read-only). Raises InputError naming the file if it is not a cloud.

    With ``check_finite`` (default) the coordinates are scanned in chunks and a cloud with any
    NaN or infinite coordinate is refused, with the count.
    """
    path = Path(path)
    try:
        cloud = np.load(path, mmap_mode="r")
    except (OSError, ValueError) as error:
        raise InputError(f"{path}: not a roomflow cloud (.npy of CLOUD_DTYPE): {error}") from None
    if cloud.dtype != CLOUD_DTYPE or cloud.ndim != 1:
        raise InputError(f"{path}: cloud records are {cloud.dtype} of shape {cloud.shape}, expected a 1-D array "
                         f"of {CLOUD_DTYPE}",
                         hint="write clouds with roomflow.core.formats.cloud.save_cloud or CloudWriter")
    if check_finite and (bad := count_non_finite(cloud)):
        raise InputError(f"{path}: {bad} of {len(cloud)} points have a NaN or infinite coordinate",
                         hint="drop them before storing the cloud (xyz = xyz[np.isfinite(xyz).all(axis=1)])")
    return cloud


def count_non_finite(cloud: np.ndarray, chunk_points: int = DEFAULT_CHUNK_POINTS) -> int:
    """Number of records with a NaN or infinite x, y or z (scanned in chunks, never whole)."""
    bad = 0
    for _, chunk in iter_chunks(cloud, chunk_points):
        finite = np.isfinite(chunk["x"]) & np.isfinite(chunk["y"]) & np.isfinite(chunk["z"])
        bad += int(len(chunk) - np.count_nonzero(finite))
    return bad


def iter_chunks(cloud: np.ndarray, chunk_points: int = DEFAULT_CHUNK_POINTS) -> Iterator[tuple[int, np.ndarray]]:
    """Yield (start index, records) slices of at most ``chunk_points`` points."""
    for start in range(0, len(cloud), chunk_points):
        yield start, np.asarray(cloud[start:start + chunk_points])


class CloudWriter:
    """Append chunks to a cloud file without holding the whole cloud in memory.

    Writes a fixed-width .npy (v1.0) header, streams records, then rewrites the header with the
    final count and renames into place, so a reader never sees a half-written cloud."""

    HEADER_BYTES = 256  # fixed, so the count can be rewritten in place

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        self._temporary = self.path.with_name(self.path.name + ".partial")
        self._handle = open(self._temporary, "wb")
        self._count = 0
        self._write_header()

    def _write_header(self) -> None:
        from numpy.lib import format as npy_format

        descr = npy_format.dtype_to_descr(CLOUD_DTYPE)
        text = "{'descr': %r, 'fortran_order': False, 'shape': (%d,), }" % (descr, self._count)
        preamble = b"\x93NUMPY\x01\x00"
        body_length = self.HEADER_BYTES - len(preamble) - 2
        body = text.ljust(body_length - 1).encode("latin1") + b"\n"
        self._handle.seek(0)
        self._handle.write(preamble + body_length.to_bytes(2, "little") + body)

    def append(self, records: np.ndarray) -> None:
        if records.dtype != CLOUD_DTYPE:
            raise InputError(f"CloudWriter.append expects CLOUD_DTYPE records, got {records.dtype}")
        self._handle.seek(0, 2)
        self._handle.write(np.ascontiguousarray(records).tobytes())
        self._count += len(records)

    @property
    def count(self) -> int:
        return self._count

    def close(self) -> Path:
        self._write_header()
        self._handle.close()
        self._temporary.replace(self.path)
        return self.path

    def abort(self) -> None:
        self._handle.close()
        self._temporary.unlink(missing_ok=True)

    def __enter__(self) -> "CloudWriter":
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is None:
            self.close()
        else:
            self.abort()


def write_ply(path: Path | str, cloud: np.ndarray) -> Path:
    """Export a cloud as binary little-endian PLY (for people and other tools)."""
    path = Path(path)
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"element vertex {len(cloud)}\n"
        "property float x\nproperty float y\nproperty float z\n"
        "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n"
    )
    with open(path, "wb") as handle:
        handle.write(header.encode("ascii"))
        for _, chunk in iter_chunks(cloud):
            handle.write(np.ascontiguousarray(chunk).tobytes())
    return path
