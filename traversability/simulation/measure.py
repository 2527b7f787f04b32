"""What a robot does on a set terrain: its advancement over time from a pose (the threshold
study, :func:`advancement_series`) and how high it climbs (a robot's card,
:func:`climb_sweep`). Its footprint at rest is measured where its URDF is loaded
(:func:`.body.measure_footprint`), since a World needs it to spawn a URDF robot."""

from __future__ import annotations

import time

import numpy as np

from .. import frames, robots, terrain
from ..krock import GaitSpec, RobotSpec
from ..trajectory import advancement
from .body import measure_footprint
from .world import Physics, World


def advancement_series(
    heights,
    resolution,
    pose,
    robot: RobotSpec,
    gait: GaitSpec,
    physics: Physics,
    max_time: float,
    dt: float,
    drop_first: float = 1.0,
    urdf_path: str | None = None,
):
    """Walk from ``pose`` for ``max_time`` seconds; (times, advancement in dt) after the first
    ``drop_first`` seconds."""
    with World(heights, resolution, robot, physics, urdf_path) as world:
        poses, status, reason = world.run(*pose, max_time, gait)
    t, x, y = poses[:, 0], poses[:, 1], poses[:, 2]
    _, _, yaw = frames.quaternion_to_euler(*poses[:, 4:8].T)
    adv = advancement(t, x, y, yaw, dt)
    keep = (t >= drop_first) & np.isfinite(adv)
    return t[keep], adv[keep], status, reason


def climb_sweep(
    body,
    gait,
    heights,
    speed: float,
    physics: Physics = Physics(),
    urdf_path: str | None = None,
    resolution: float = 0.02,
) -> dict:
    """Drive the robot at a step up and at a wall 0.2 m thick of each of ``heights`` (metres),
    heightfield terrain as the data's, its front 0.3 m before the obstacle's near face, for
    twice the time its flat-ground ``speed`` (m/s) needs to get past (at most 30 s).

    Returns ``steps`` and ``walls``: per height whether the robot got its whole footprint onto
    the step (``climbed``) and past the wall (``crossed``), from the lowest up to the first
    it failed (higher ones are not tried); ``highest_step`` (the highest of a
    run of climbed steps from the lowest, 0 if none), ``lowest_wall`` (the lowest wall not
    crossed, NaN if it crossed them all), and ``sim_seconds`` / ``cpu_seconds`` of the walks
    (their ratio the real-time factor on one core)."""
    footprint = robots.footprint(body) or measure_footprint(body, urdf_path)
    length = footprint.behind + footprint.ahead
    start = -(0.3 + footprint.ahead)  # the sensor's x: the robot's front 0.3 m before x = 0
    # room for a sideways drift of a metre and a run-out of 1.5 m past the obstacle
    rows, cols = (int(round((2.0 + footprint.width) / resolution)), int(round((2 * length + 3.0) / resolution)))
    steps, walls, sim_seconds, cpu_seconds = [], [], 0.0, 0.0
    for kind, table in (("step", steps), ("wall", walls)):
        for height in sorted(map(float, heights)):
            if table and not table[-1]["climbed" if kind == "step" else "crossed"]:
                break  # a step above one it did not climb, a wall above one that stopped it: no need
            if kind == "step":
                ground = terrain.step((rows, cols), resolution, 0, height=height, distance=0.0)
            else:
                ground = terrain.wall((rows, cols), resolution, 0, height=height, distance=0.0, thickness=0.2)
            goal = footprint.behind + (0.0 if kind == "step" else 0.2) + 0.05  # whole footprint past the edge
            with World(ground, resolution, body, physics, urdf_path) as world:
                began = time.process_time()
                seconds = min(2 * (goal - start) / max(speed, 1e-3) + 1.0, 30.0)
                poses, status, reason = world.run(start, 0.0, 0.0, seconds, gait)
                cpu_seconds += time.process_time() - began
            sim_seconds += float(poses[-1, 0])
            past = bool(status == "ok" and np.max(poses[:, 1]) >= goal)
            table.append({"height": height, "climbed" if kind == "step" else "crossed": past, "reason": reason})
    highest = 0.0
    for row in steps:
        if not row["climbed"]:
            break
        highest = row["height"]
    stopped = [row["height"] for row in walls if not row["crossed"]]
    return {
        "steps": steps,
        "walls": walls,
        "highest_step": highest,
        "lowest_wall": min(stopped) if stopped else float("nan"),
        "sim_seconds": sim_seconds,
        "cpu_seconds": cpu_seconds,
    }
