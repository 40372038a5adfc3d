"""The oracle segmenter reports vents (scene patches with instance id 0) as one mask per region."""

from __future__ import annotations

import numpy as np

from roomflow.segment.oracle import _truth_masks


def test_vent_regions_without_instance_ids_become_separate_masks() -> None:
    instance = np.zeros((40, 60), dtype=np.int32)
    category = np.zeros((40, 60), dtype=np.uint8)
    category[5:10, 5:15] = 3   # vent A (instance 0)
    category[20:30, 40:50] = 3  # vent B (instance 0)
    category[30:35, 5:10] = 1  # a chair with an instance id
    instance[30:35, 5:10] = 7
    vents = _truth_masks(instance, category == 3)
    assert sorted(int(m.sum()) for m in vents) == [50, 100]
    chairs = _truth_masks(instance, category == 1)
    assert len(chairs) == 1 and chairs[0].sum() == 25
