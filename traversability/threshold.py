"""Threshold calibration after §4.5 of the thesis: the robot against a big bump for 20 s (its
advancement bounds what "stuck" looks like from above) and up the steepest slope (what
"climbing slowly" looks like from below); a good threshold lies between the two.
"""

from __future__ import annotations

import math

import numpy as np

from . import frames, robots
from .krock import GaitSpec, RobotSpec
from .simulation import Physics, advancement_series, measure_footprint

STUCK_QUANTILE = 0.90  # "upper bound" of the advancement of a stuck robot
CLIMB_QUANTILE = 0.10  # "lower bound" of the advancement of a climbing robot


def obstacle_pose(heights: np.ndarray, resolution: float, distance: float = 0.6):
    """A pose ``distance`` metres in front of the highest point of the map, facing it, from
    the side where the ground is lowest (the robot walks into the obstacle)."""
    row, col = np.unravel_index(int(np.argmax(heights)), heights.shape)
    x, y = frames.pixel_to_world(row, col, heights.shape, resolution)
    best = None
    for angle in np.linspace(0, 2 * np.pi, 16, endpoint=False):
        sx, sy = x + distance * math.cos(angle), y + distance * math.sin(angle)
        ground = float(frames.height_at(heights, resolution, sx, sy))
        inside = max(abs(sx), abs(sy)) < heights.shape[0] * resolution / 2 - 1.0
        if inside and (best is None or ground < best[0]):
            best = (ground, sx, sy, angle + math.pi)
    if best is None:
        raise ValueError("the highest point is too close to the map edge to walk into it")
    return float(best[1]), float(best[2]), float(best[3] % (2 * math.pi))


def uphill_pose(
    heights: np.ndarray,
    resolution: float,
    run_length: float = 2.0,
    body_length: float = 0.85,
    max_degrees: float = 90.0,
):
    """A pose at the foot of the steepest stretch of the map (no steeper than ``max_degrees``),
    facing uphill. The slope is taken over a body length (a box filter), as the robot feels
    it, not pixel to pixel."""
    import cv2

    size = max(3, int(round(body_length / resolution)) | 1)
    smooth = cv2.blur(heights.astype(np.float32), (size, size), borderType=cv2.BORDER_REFLECT)
    gy, gx = np.gradient(smooth.astype(float), resolution)
    slope = np.hypot(gx, gy)
    slope = np.where(slope <= math.tan(math.radians(max_degrees)), slope, -1.0)
    margin = int(math.ceil((run_length + 1.0) / resolution))
    inner = np.zeros_like(slope, dtype=bool)
    inner[margin:-margin, margin:-margin] = True
    row, col = np.unravel_index(int(np.argmax(np.where(inner, slope, -1))), slope.shape)
    # image rows grow southwards: uphill in world y is -gy
    uphill = math.atan2(-gy[row, col], gx[row, col])
    x, y = frames.pixel_to_world(row, col, heights.shape, resolution)
    back = run_length / 2
    return (
        x - back * math.cos(uphill),
        y - back * math.sin(uphill),
        uphill % (2 * math.pi),
        math.degrees(math.atan(slope[row, col])),
    )


def calibrate_threshold(
    obstacle_map,
    slope_map,
    robot: RobotSpec,
    gait: GaitSpec,
    physics: Physics,
    dt: float,
    obstacle_time: float = 20.0,
    slope_time: float = 10.0,
    max_slope_degrees: float = 15.0,
    urdf_path: str | None = None,
) -> dict:
    """Run both experiments; maps are (heights, resolution). Returns the series, the two
    bounds (metres) and the threshold in between."""
    obstacle_heights, obstacle_res = obstacle_map
    slope_heights, slope_res = slope_map
    pose = obstacle_pose(obstacle_heights, obstacle_res)
    t_obstacle, adv_obstacle, status_o, _ = advancement_series(
        obstacle_heights, obstacle_res, pose, robot, gait, physics, obstacle_time, dt, urdf_path=urdf_path
    )
    # the Krock-like robot's spec names its length; any other robot's is its footprint's
    footprint = robots.footprint(robot) or measure_footprint(robot, urdf_path)
    length = getattr(robot, "body_length", footprint.behind + footprint.ahead)
    x, y, yaw, degrees = uphill_pose(slope_heights, slope_res, length + 1.5, length, max_slope_degrees)
    t_slope, adv_slope, status_s, _ = advancement_series(
        slope_heights, slope_res, (x, y, yaw), robot, gait, physics, slope_time, dt, urdf_path=urdf_path
    )
    stuck = float(np.quantile(adv_obstacle, STUCK_QUANTILE)) if len(adv_obstacle) else float("nan")
    climbing = float(np.quantile(adv_slope, CLIMB_QUANTILE)) if len(adv_slope) else float("nan")
    return {
        "dt": dt,
        "obstacle": {
            "t": t_obstacle.tolist(),
            "advancement": adv_obstacle.tolist(),
            "pose": list(pose),
            "status": status_o,
            "bound": stuck,
            "quantile": STUCK_QUANTILE,
        },
        "slope": {
            "t": t_slope.tolist(),
            "advancement": adv_slope.tolist(),
            "pose": [x, y, yaw],
            "steepest_degrees": degrees,
            "status": status_s,
            "bound": climbing,
            "quantile": CLIMB_QUANTILE,
        },
        "suggested_threshold": (stuck + climbing) / 2 if stuck < climbing else float("nan"),
        "separated": bool(stuck < climbing),
    }
