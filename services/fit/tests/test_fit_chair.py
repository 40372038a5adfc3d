"""Chair fitting: facing from the backrest, ICP pose kept (not the box centre), yaw within 10 degrees."""

import numpy as np
import pytest

from roomflow.core import assets
from roomflow.core.contracts.scene import Pose, SceneObject
from roomflow.fit.chair_fit import facing_prior, fit_chair
from roomflow.fit.fragments import Fragment
from roomflow.fit.registration import angle_difference_deg
from roomflow.fit.sizing import NominalSize
from roomflow.fit.synthetic import Corruption, sample_visible

NOMINAL = NominalSize.from_extents((0.5, 0.5, 0.9))


def _points(template: str, yaw: float, seed: int, camera_side: float = 1.0) -> np.ndarray:
    size = (0.45, 0.45, 0.85) if template == "chair-four-leg" else (0.5, 0.5, 0.9)
    obj = SceneObject(id="c", category="chair", template_id=template,
                      pose=Pose(position=(2.0, 2.0, 0.0), yaw_deg=yaw), size=size)
    cameras = np.array([[2.0 + 2.0 * camera_side, 2.5, 1.5], [2.0 + 1.5 * camera_side, 0.5, 1.5]])
    points, _ = sample_visible(assets.object_mesh(obj), Corruption(), cameras, np.random.default_rng(seed))
    return points


@pytest.mark.parametrize("yaw", [0.0, 90.0, 200.0, 315.0])
def test_facing_prior_reads_the_backrest(yaw):
    prior = facing_prior(_points("chair-four-leg", yaw, 1), 0.0, NOMINAL, band=0.35, min_offset=0.2)
    assert prior is not None and angle_difference_deg(prior, yaw) < 20


@pytest.mark.parametrize("template, yaw", [("chair-four-leg", 100.0), ("chair-sled", 227.0)])
def test_fit_keeps_the_icp_pose_and_the_right_template(template, yaw):
    points = _points(template, yaw, 2, camera_side=-1.0)  # seen from one side only: the centroid is biased
    assert np.hypot(*(points[:, :2].mean(axis=0) - 2.0)) > 0.04  # a centroid placement would miss
    fragment = Fragment(points, np.zeros((len(points), 3), np.uint8), [7])
    placement = fit_chair(fragment, ["chair-four-leg", "chair-sled"], NOMINAL, floor_z=0.0)
    assert placement.template_id == template
    assert angle_difference_deg(placement.yaw_deg, yaw) < 5
    assert np.hypot(placement.position[0] - 2.0, placement.position[1] - 2.0) < 0.02
    assert placement.position[2] == 0.0 and placement.fitness > 0.05 and "low_confidence" not in placement.flags
    assert placement.instance_ids == [7]
    assert len(placement.candidates) == 2 * 8 + 8  # 8 coarse per template + 8 fine


def test_a_chair_whose_icp_slides_off_stays_on_its_points(monkeypatch):
    """Every ICP start sliding 2 m away (a sparse or odd fragment) must not move the chair off its
    points: it is placed on their footprint centre at its facing, flagged."""
    from roomflow.fit import chair_fit
    from roomflow.fit.registration import UprightPose

    def slid_off(template_points, target, yaw_deg, floor_z, *args, **kwargs):
        return UprightPose(yaw_deg % 360.0, (4.0, 0.0, floor_z), 0.4)

    monkeypatch.setattr(chair_fit, "register_upright", slid_off)
    points = _points("chair-four-leg", 90.0, 3)
    placement = fit_chair(Fragment(points, np.zeros((len(points), 3), np.uint8), [1]), ["chair-four-leg"], NOMINAL,
                          floor_z=0.0)
    centre = Fragment(points, np.zeros((len(points), 3), np.uint8)).footprint.centre
    assert np.allclose(placement.position[:2], centre) and placement.position[2] == 0.0
    assert angle_difference_deg(placement.yaw_deg, 90.0) < 30  # the backrest's facing, not a slid ICP yaw
    assert {"low_confidence", "icp_diverged"} <= set(placement.flags)
