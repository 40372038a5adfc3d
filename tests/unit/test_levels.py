"""outer_levels: the planes bounding a coordinate, from sharp (oracle) and wide (stereo) peaks."""

import numpy as np
import pytest

from roomflow.core.errors import InputError
from roomflow.core.geometry.levels import outer_levels


def _wall_pair(noise_m: float, seed: int = 0) -> np.ndarray:
    """Walls at 0 and 5 m (20k points each, Gaussian noise), furniture between, sparse points
    beyond the 5 m wall (a window's outside view) and floaters everywhere."""
    rng = np.random.default_rng(seed)
    return np.concatenate([
        rng.normal(0.0, noise_m, 20000), rng.normal(5.0, noise_m, 20000),
        rng.uniform(0.5, 4.5, 30000),  # furniture and floor seen at all x
        rng.uniform(5.05, 5.4, 600),  # beyond the wall through a window
        rng.uniform(-1.0, 6.0, 2000)])  # floaters


@pytest.mark.parametrize("noise_m", [0.003, 0.03])
def test_walls_are_found_at_their_peaks_not_at_the_outer_tail(noise_m):
    low, high = outer_levels(_wall_pair(noise_m))
    assert abs(low - 0.0) < 0.01 and abs(high - 5.0) < 0.01  # a 3 cm stereo spread shifts nothing


def test_too_few_values_is_a_clear_error():
    with pytest.raises(InputError, match="too few points"):
        outer_levels(np.array([1.0]))


def test_a_wall_holding_most_points_does_not_pull_the_split_onto_itself():
    """A lecture hall seen from its tiers: the front wall (y = 0) that every view faces holds 60 % of the
    points, the back wall (y = 10) few; a median split lands on the front wall and put both walls there
    (a 4 mm deep room on the auditorium's stereo cloud)."""
    rng = np.random.default_rng(3)
    values = np.concatenate([rng.normal(0.0, 0.02, 60000), rng.normal(10.0, 0.02, 3000),
                             rng.uniform(0.5, 9.5, 30000), rng.uniform(-1.0, 11.0, 1000)])
    low, high = outer_levels(values)
    assert abs(low) < 0.02 and abs(high - 10.0) < 0.02
