"""A robot's picture for its card: pybullet's software renderer, without a display."""

from __future__ import annotations

import numpy as np
import pybullet

from .. import robots
from .body import measure_footprint
from .world import Physics, World


def render_robot(
    body, gait, physics: Physics = Physics(), urdf_path: str | None = None, size: int = 320, settle: float = 1.0
) -> np.ndarray:
    """An RGB picture (size, size, 3) uint8 of the robot standing on a flat patch after
    ``settle`` seconds, seen from its front left: pybullet's own software renderer
    (ER_TINY_RENDERER), which works in DIRECT mode without a display."""
    footprint = robots.footprint(body) or measure_footprint(body, urdf_path)
    side = max(2.0, 3 * (footprint.behind + footprint.ahead))
    pixels = int(round(side / 0.02))
    with World(np.zeros((pixels, pixels), np.float32), 0.02, body, physics, urdf_path) as world:
        world._start(0.0, 0.0, 0.0, gait)
        for _ in range(int(round(settle * physics.rate))):
            world._command(0.0, settle=True)
            for _ in range(physics.substeps):
                world._call(pybullet.stepSimulation)
        (x, y, z), _ = world.pose()
        extent = world.footprint.behind + world.footprint.ahead
        view = world._call(
            pybullet.computeViewMatrixFromYawPitchRoll,
            cameraTargetPosition=[x, y, z * 0.6],
            distance=max(1.2, 1.8 * extent),
            yaw=50,
            pitch=-25,
            roll=0,
            upAxisIndex=2,
        )
        projection = world._call(pybullet.computeProjectionMatrixFOV, fov=45, aspect=1.0, nearVal=0.05, farVal=20.0)
        _, _, rgba, _, _ = world._call(
            pybullet.getCameraImage, size, size, view, projection, renderer=pybullet.ER_TINY_RENDERER
        )
    return np.reshape(np.asarray(rgba, dtype=np.uint8), (size, size, 4))[:, :, :3]
