import numpy as np
import pybullet

from traversability import frames
from traversability.krock import RobotSpec
from traversability.simulation import World


def test_pixel_world_round_trip():
    shape, res = (100, 80), 0.02
    row, col = np.array([0, 10.5, 99]), np.array([0, 40, 79])
    x, y = frames.pixel_to_world(row, col, shape, res)
    back_r, back_c = frames.world_to_pixel(x, y, shape, res)
    np.testing.assert_allclose(back_r, row)
    np.testing.assert_allclose(back_c, col)


def test_convention_row0_north_col0_west():
    shape, res = (100, 100), 0.02
    x, y = frames.pixel_to_world(0, 0, shape, res)
    assert x < 0 and y > 0  # top-left pixel is north-west
    x, y = frames.pixel_to_world(99, 99, shape, res)
    assert x > 0 and y < 0
    np.testing.assert_allclose(frames.pixel_to_world(0, 0, shape, res), (-0.99, 0.99))


def test_probe_lands_on_one_pixel_pillar():
    """The pybullet heightfield is laid so that the array convention holds physically."""
    res = 0.02
    heights = np.zeros((101, 121), dtype=np.float32)
    row, col = 20, 90  # north-east quadrant, off-centre and asymmetric
    heights[row - 2 : row + 3, col - 2 : col + 3] = 0.3  # a 5 x 5 px pillar (10 cm), 30 cm tall
    x, y = frames.pixel_to_world(row, col, heights.shape, res)
    assert x > 0 and y > 0
    world = World(heights, res, RobotSpec())
    try:
        client = world.client
        sphere = pybullet.createCollisionShape(pybullet.GEOM_SPHERE, radius=0.02, physicsClientId=client)
        landed = {}
        for name, (px, py) in {"pillar": (x, y), "mirror": (x, -y), "beside": (x + 0.2, y)}.items():
            probe = pybullet.createMultiBody(0.01, sphere, -1, [px, py, 0.4], physicsClientId=client)
            for _ in range(400):
                pybullet.stepSimulation(physicsClientId=client)
            landed[name] = pybullet.getBasePositionAndOrientation(probe, physicsClientId=client)[0][2]
            pybullet.removeBody(probe, physicsClientId=client)
    finally:
        world.close()
    assert abs(landed["pillar"] - 0.32) < 0.02, landed
    assert abs(landed["mirror"] - 0.02) < 0.01 and abs(landed["beside"] - 0.02) < 0.01, landed


def test_height_at_matches_pixels():
    heights = np.arange(12, dtype=np.float32).reshape(3, 4)
    x, y = frames.pixel_to_world(2, 1, heights.shape, 1.0)
    assert frames.height_at(heights, 1.0, x, y) == heights[2, 1]


def test_quaternion_to_euler_matches_pybullet():
    rng = np.random.default_rng(0)
    for roll, pitch, yaw in rng.uniform(-1.4, 1.4, (20, 3)):
        q = pybullet.getQuaternionFromEuler([roll, pitch, yaw])
        np.testing.assert_allclose(frames.quaternion_to_euler(*q), (roll, pitch, yaw), atol=1e-9)
