"""Point cloud format: structured records, memory mapping, streaming writer, PLY export."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from roomflow.core.errors import InputError
from roomflow.core.formats.cloud import CLOUD_DTYPE, CloudWriter, iter_chunks, make_cloud, open_cloud, save_cloud, write_ply, xyz_of


def test_writer_streams_chunks_and_memory_maps(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    chunks = [make_cloud(rng.random((n, 3)).astype(np.float32), rng.integers(0, 255, (n, 3), dtype=np.uint8))
              for n in (1000, 0, 2500)]
    path = tmp_path / "cloud.npy"
    with CloudWriter(path) as writer:
        for chunk in chunks:
            writer.append(chunk)
    assert not (tmp_path / "cloud.npy.partial").exists()
    cloud = open_cloud(path)
    assert isinstance(cloud, np.memmap)
    assert len(cloud) == 3500 and cloud.dtype == CLOUD_DTYPE
    np.testing.assert_array_equal(np.asarray(cloud), np.concatenate(chunks))
    assert sum(len(c) for _, c in iter_chunks(cloud, 1000)) == 3500


def test_failed_writer_leaves_nothing(tmp_path: Path) -> None:
    path = tmp_path / "cloud.npy"
    with pytest.raises(RuntimeError):
        with CloudWriter(path) as writer:
            writer.append(make_cloud(np.zeros((5, 3), np.float32)))
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_open_cloud_rejects_other_arrays(tmp_path: Path) -> None:
    path = tmp_path / "plain.npy"
    np.save(path, np.zeros((4, 3)))
    with pytest.raises(InputError, match="plain.npy"):
        open_cloud(path)


def test_ply_export_header_and_size(tmp_path: Path) -> None:
    cloud = make_cloud(np.arange(30, dtype=np.float32).reshape(10, 3))
    path = write_ply(tmp_path / "c.ply", save_cloud(tmp_path / "c.npy", cloud) and cloud)
    data = path.read_bytes()
    header_end = data.index(b"end_header\n") + len(b"end_header\n")
    assert b"element vertex 10" in data[:header_end]
    assert len(data) - header_end == 10 * 15
    np.testing.assert_array_equal(xyz_of(np.frombuffer(data[header_end:], dtype=CLOUD_DTYPE))[3], [9, 10, 11])
