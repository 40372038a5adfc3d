"""Walls a stereo cloud barely sees are still found: above the furniture, away from the other walls."""

from __future__ import annotations

import numpy as np

from roomflow.fit.shell import fit_shell


def test_sparse_x_walls_beside_dense_furniture() -> None:
    rng = np.random.default_rng(3)
    lx, ly, h = 5.7, 7.2, 2.9
    floor = np.c_[rng.uniform(1, 4.8, (60000, 2)) * [1, ly / 4.8], np.zeros(60000)]
    ceiling = np.c_[rng.uniform(0, 1, (20000, 2)) * [lx, ly], np.full(20000, h)]
    y_walls = np.c_[rng.uniform(0, lx, 30000), rng.choice([0.0, ly], 30000), rng.uniform(0, h, 30000)]
    furniture = np.c_[rng.uniform(1.0, 4.8, (250000, 2)) * [1, ly / 4.8], rng.uniform(0.0, 0.9, 250000)]
    x_walls = np.c_[rng.choice([0.0, lx], 120), rng.uniform(0.3, ly - 0.3, 120), rng.uniform(0, h, 120)]
    cloud = np.vstack([floor, ceiling, y_walls, furniture, x_walls]) + rng.normal(0, 0.003, (360120, 3))
    size = fit_shell(cloud).shell.size
    np.testing.assert_allclose(size, (lx, ly, h), rtol=0.01)
