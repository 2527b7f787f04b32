"""Calibration: the robot's flat-ground advancement in dt, from which the patch length ahead
of the robot is derived (so that the same pipeline serves any robot), and its footprint."""

from __future__ import annotations

import numpy as np
import pandas as pd

from . import robots
from .errors import ConfigError
from .krock import GaitSpec, RobotSpec
from .patches import patch_geometry
from .simulation import Physics, measure_footprint, simulate_runs
from .trajectory import parse_trajectories

# below this flat-ground speed (m/s) a robot "does not move": its controller is wrong
STILL_SPEED = 0.01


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
    patch_shift: float = 0.0,
) -> dict:
    """Walk ``runs`` times on a flat ``size`` m map from its centre (evenly spread headings)
    and return the advancement statistics, the footprint (``robots.footprint``: the spec's
    for a generated robot, measured at rest for a URDF) and the patch geometry they give.
    ``robot`` and ``gait``: a body and its controller (``robots``). A robot that does not
    move (slower than STILL_SPEED) or whose runs all fail is a ConfigError naming it.
    ``patch_shift`` (m) moves the patch forward, its size kept (``patches.patch_geometry``);
    one that leaves the sensor outside the patch is a ConfigError naming
    ``calibration.patch_shift``."""
    footprint = robots.footprint(robot) or measure_footprint(robot, urdf_path)
    robot = robots.with_footprint(robot, footprint)
    name = getattr(robot, "name", "?")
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
        footprint_behind=footprint.behind,
        footprint_ahead=footprint.ahead,
    )
    failed = table[table["status"] != "ok"]
    if len(failed) == runs:
        raise ConfigError(f"robot {name}: every calibration run on flat ground failed ({failed['reason'].iloc[0]})")
    if parsed.empty:
        raise RuntimeError(f"calibration produced no poses: max_time {max_time} s must exceed drop_first + dt")
    adv = parsed["advancement"].to_numpy()
    mean = float(adv.mean())
    duration = parsed.groupby("run")["t"].agg(["min", "max"])
    start = poses.groupby("run").first()
    end = poses.groupby("run").last()
    speed = float(np.mean(np.hypot(end["x"] - start["x"], end["y"] - start["y"]) / max_time))
    if speed < STILL_SPEED or mean <= 0:
        raise ConfigError(
            f"robot {name}: does not move forward on flat ground in calibration "
            f"(speed {speed:.3f} m/s, advancement in {dt:g} s {mean:.3f} m): check its controller"
        )
    try:
        geometry = patch_geometry(footprint.behind, footprint.ahead, mean, resolution, shift=patch_shift)
    except ValueError as error:
        raise ConfigError(f"calibration.patch_shift, robot {name}: {error}") from None
    return {
        "robot": name,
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
        "footprint": footprint.to_dict(),
        "patch": geometry.to_dict(),
    }
