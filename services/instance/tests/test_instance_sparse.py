"""A chair seen sparsely (a far tier) among densely seen ones: kept as one instance, not dropped as fragments."""

import numpy as np

from roomflow.instance.stage import InstanceParams, separate


def chair_points(origin, spacing: float, rng) -> np.ndarray:
    """Seat (0.45 x 0.45 m at 0.45 m) and backrest (0.45 x 0.40 m) sampled on a jittered grid, m."""
    grid = np.arange(0.0, 0.45, spacing)
    u, v = np.meshgrid(grid, grid)
    seat = np.column_stack([u.ravel(), v.ravel(), np.full(u.size, 0.45)])
    back = np.column_stack([u.ravel(), np.full(u.size, 0.45), 0.45 + v.ravel() * 0.4 / 0.45])
    points = np.vstack([seat, back]) + np.asarray(origin)
    return points + rng.normal(0, spacing * 0.15, points.shape)


def test_sparse_chair_is_one_instance_and_lone_noise_is_dropped():
    rng = np.random.default_rng(0)
    dense = [chair_points((1.0 * i, 0.0, 0.0), 0.005, rng) for i in range(4)]
    sparse = chair_points((0.0, 3.0, 1.0), 0.025, rng)  # 648 points, 2.5 cm apart: under N_min, shattered at 1 cm voxels
    noise = rng.uniform(0, 0.3, (12, 3)) + [3.0, 3.0, 2.0]
    points = np.vstack(dense + [sparse, noise])
    labels, record = separate(points, InstanceParams(), "chair")
    assert record["n_min"] > len(sparse)
    assert len(record["instances"]) == 5
    sparse_labels = labels[sum(len(d) for d in dense):][:len(sparse)]
    assert (sparse_labels >= 0).mean() > 0.95 and len(np.unique(sparse_labels[sparse_labels >= 0])) == 1
    assert np.all(labels[-len(noise):] == -1)
    assert not any(instance["small"] for instance in record["instances"])
