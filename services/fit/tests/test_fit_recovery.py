"""Points the instance stage dropped come back as fragments; backrest-only chairs borrow their row's facing."""

import json

import numpy as np
import pytest

from roomflow.fit.chair_fit import neighbour_facing
from roomflow.fit.instances_io import load_instances


def test_dropped_points_are_recovered_as_flagged_fragments(tmp_path):
    rng = np.random.default_rng(0)
    kept = rng.uniform([0, 0, 0], [0.4, 0.4, 0.8], size=(3000, 3))
    dropped_chair = rng.uniform([2, 2, 0], [2.4, 2.4, 0.8], size=(1500, 3))  # under the instance stage's N_min
    floater = rng.normal([4, 4, 1], 0.002, size=(5, 3))
    points = np.vstack([kept, dropped_chair, floater]).astype(np.float32)
    labels = np.concatenate([np.zeros(3000), np.full(1505, -1)]).astype(np.int32)
    np.savez(tmp_path / "chair.npz", points=points, colors=np.zeros((len(points), 3), np.uint8), labels=labels)
    (tmp_path / "instances.json").write_text(json.dumps({"chair": {"voxel_size_m": 0.05, "spacing_m": 0.01,
                                                                   "instances": []}}))
    fragments = load_instances(tmp_path)["chair"].fragments
    assert len(fragments) == 2  # the 5-point floater stays out
    recovered = [f for f in fragments if "recovered" in f.flags]
    assert len(recovered) == 1 and len(recovered[0]) == 1500 and recovered[0].instance_ids == [1]
    assert len(load_instances(tmp_path, recover=False)["chair"].fragments) == 1


def test_neighbour_facing_needs_agreeing_neighbours():
    row = [((x, 2.0), 270.0 + d) for x, d in ((0.0, 2.0), (0.6, -3.0), (1.2, 1.0), (5.0, 90.0))]
    assert neighbour_facing((0.6, 2.5), row) == pytest.approx(270.0, abs=2.0)
    assert neighbour_facing((0.6, 2.5), [((0, 2.0), 270.0), ((0.6, 2.0), 90.0), ((1.2, 2.0), 0.0)]) is None
    assert neighbour_facing((20.0, 20.0), row) is None  # nobody within reach
