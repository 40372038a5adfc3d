"""People instances become occupants: seated on the chair under them, or standing where they are."""

import numpy as np

from roomflow.core import assets
from roomflow.core.contracts.scene import Occupant, Pose, RoomShell, Scene, SceneObject
from roomflow.fit.fragments import Fragment
from roomflow.fit.instances_io import CategoryInstances
from roomflow.fit.fit_scene import FitParams, fit_scene
from roomflow.fit.synthetic import Corruption, sample_visible


def test_seated_and_standing_people():
    chair = SceneObject(id="c", category="chair", template_id="chair-four-leg",
                        pose=Pose(position=(1.5, 1.5, 0.0), yaw_deg=0.0), size=(0.45, 0.45, 0.85))
    truth = Scene(shell=RoomShell(size=(4.0, 4.0, 2.8)), objects=[chair], occupants=[
        Occupant(id="p0", posture="seated", chair_id="c"),
        Occupant(id="p1", posture="standing", pose=Pose(position=(3.0, 3.0, 0.0), yaw_deg=0.0))])
    rng = np.random.default_rng(0)
    cameras = np.array([[0.5, 0.5, 1.5], [3.5, 0.5, 1.5], [0.5, 3.5, 1.5], [3.5, 3.5, 1.5]])

    def fragment(mesh, index):
        points, _ = sample_visible(mesh, Corruption(), cameras, rng)
        return Fragment(points, np.zeros((len(points), 3), np.uint8), [index])

    instances = {
        "chair": CategoryInstances("chair", [fragment(assets.object_mesh(chair), 0)], 0.008),
        "person": CategoryInstances("person", [fragment(assets.occupant_mesh(o, truth), i)
                                               for i, o in enumerate(truth.occupants)], 0.008)}
    scene, report = fit_scene(instances, truth.shell, FitParams())
    postures = sorted((o.posture, o.chair_id) for o in scene.occupants)
    assert postures == [("seated", scene.objects[0].id), ("standing", None)]
    standing = next(o for o in scene.occupants if o.posture == "standing")
    assert np.hypot(standing.pose.position[0] - 3.0, standing.pose.position[1] - 3.0) < 0.15
    assert [c.name for c in scene.configurations][-1] == "occupants"
