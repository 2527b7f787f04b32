"""The robot in pybullet, on heightfield terrain as the data uses."""

import numpy as np
import pybullet
import pytest

from traversability import terrain
from traversability.krock import GaitSpec, RobotSpec, build_urdf, joint_names
from traversability.simulation import World

THRESHOLD = 0.20
RES = 0.02


@pytest.fixture(scope="module")
def robot():
    return RobotSpec()


def test_urdf_matches_the_spec(tmp_path, robot):
    path = tmp_path / "krock.urdf"
    path.write_text(build_urdf(robot))
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(str(path), physicsClientId=client)
        n = pybullet.getNumJoints(body, physicsClientId=client)
        mass = sum(pybullet.getDynamicsInfo(body, j, physicsClientId=client)[0] for j in range(-1, n))
        names = [pybullet.getJointInfo(body, j, physicsClientId=client)[1].decode() for j in range(n)]
        revolute = [
            pybullet.getJointInfo(body, j, physicsClientId=client)[2] == pybullet.JOINT_REVOLUTE for j in range(n)
        ]
        aabb = [pybullet.getAABB(body, j, physicsClientId=client) for j in range(-1, n)]
    finally:
        pybullet.disconnect(client)
    assert mass == pytest.approx(1.4, rel=0.01)
    assert sum(revolute) == 4 * 3 + 1 + 2  # legs, spine, two tail joints
    assert set(joint_names()) <= set(names)
    length = max(a[1][0] for a in aabb) - min(a[0][0] for a in aabb)
    assert length == pytest.approx(0.85, abs=0.03)


def walk(heights, robot, x, yaw, seconds, gait=GaitSpec()):
    with World(heights, RES, robot) as world:
        poses, status, reason = world.run(x, 0.0, yaw, seconds, gait)
    return poses, status


def test_walks_steadily_forward_on_flat_ground(robot):
    heights = np.zeros((400, 400), dtype=np.float32)
    poses, status = walk(heights, robot, -2.5, 0.0, 10.0)
    assert status == "ok"
    t, x, y, z = poses[:, 0], poses[:, 1], poses[:, 2], poses[:, 3]
    speed = (x[-1] - x[50]) / (t[-1] - t[50])
    assert 0.2 < speed < 0.5, speed
    assert abs(y[-1]) < 0.4  # goes straight
    assert np.all(np.diff(x[50::50]) > 0.1)  # every second it moves on
    assert z[50:].mean() == pytest.approx(robot.torso_height, abs=0.03)
    window = 100  # 2 s at 50 Hz
    advancement = x[50 + window :] - x[50:-window]
    assert advancement.mean() >= 1.5 * THRESHOLD


def test_climbs_a_5cm_step(robot):
    heights = terrain.step((300, 400), RES, 0, height=0.05, distance=0.3)
    poses, status = walk(heights, robot, -1.5, 0.0, 14.0)
    assert status == "ok"
    assert poses[-1, 1] > 1.2  # well past the step's edge at x = 0.3
    assert poses[-1, 3] > 0.05 + robot.torso_height - 0.04


def test_is_stopped_by_a_25cm_wall(robot):
    heights = terrain.wall((300, 400), RES, 0, height=0.25, distance=0.3, thickness=0.2)
    poses, status = walk(heights, robot, -1.0, 0.0, 12.0)
    assert poses[-1, 1] < 0.3  # never gets over the wall
    # and the advancement in the last 2 s is below the threshold: labelled not traversable
    assert poses[-1, 1] - poses[-101, 1] < THRESHOLD
