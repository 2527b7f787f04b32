"""Calibration: the robot's flat-ground advancement in dt, from which the patch length ahead
of the robot is derived (so that the same pipeline serves any robot)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .patches import patch_geometry
from .robot import GaitSpec, RobotSpec
from .simulation import Physics, simulate_runs
from .trajectory import parse_trajectories


def calibrate(
    robot: RobotSpec,
    gait: GaitSpec,
    physics: Physics,
    runs: int,
    max_time: float,
    dt: float,
    resolution: float,
    size: float,
    drop_first: float = 1.0,
    urdf_path: str | None = None,
) -> dict:
    """Walk ``runs`` times on a flat ``size`` m map from its centre (evenly spread headings)
    and return the advancement statistics and the patch geometry they give."""
    pixels = int(round(size / resolution))
    heights = np.zeros((pixels, pixels), dtype=np.float32)
    yaw = np.arange(runs) * 2 * np.pi / runs
    spawns = pd.DataFrame({"x": np.zeros(runs), "y": np.zeros(runs), "yaw": yaw})
    poses, table = simulate_runs(heights, resolution, robot, gait, spawns, max_time, physics, urdf_path)
    parsed = parse_trajectories(
        poses,
        table,
        heights.shape,
        resolution,
        dt,
        drop_first=drop_first,
        border=0.0,
        footprint_behind=robot.footprint_behind,
        footprint_ahead=robot.sensor_to_head,
    )
    if parsed.empty:
        raise RuntimeError(f"calibration produced no poses: max_time {max_time} s must exceed drop_first + dt")
    adv = parsed["advancement"].to_numpy()
    mean = float(adv.mean())
    duration = parsed.groupby("run")["t"].agg(["min", "max"])
    start = poses.groupby("run").first()
    end = poses.groupby("run").last()
    speed = float(np.mean(np.hypot(end["x"] - start["x"], end["y"] - start["y"]) / max_time))
    geometry = patch_geometry(robot.footprint_behind, robot.sensor_to_head, mean, resolution)
    return {
        "dt": dt,
        "runs": runs,
        "failed_runs": int((table["status"] != "ok").sum()),
        "advancement_mean": mean,
        "advancement_std": float(adv.std()),
        "advancement_p05": float(np.quantile(adv, 0.05)),
        "advancement_max": float(adv.max()),
        "speed": speed,
        "samples": int(len(adv)),
        "covered_seconds": float((duration["max"] - duration["min"]).sum()),
        "patch": geometry.to_dict(),
    }
