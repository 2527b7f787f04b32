"""A robot's card for the report: its picture standing on a patch, its flat-ground speed and
advancement in dt (from its calibration), the highest step it climbs and the lowest wall that
stops it (a small sweep on heightfield steps and walls), its patch and its real-time factor."""

from __future__ import annotations

import base64
import math

import numpy as np

from .robots import Robot, footprint, label_threshold
from .simulation import Physics, climb_sweep, measure_footprint, render_robot

# heights (m) of the steps and walls of the sweep: from a kerb to a Krock-stopping wall
CLIMB_HEIGHTS = (0.02, 0.05, 0.08, 0.10, 0.15, 0.20, 0.25, 0.30)


def robot_card(
    robot: Robot,
    physics: Physics,
    calibration: dict,
    threshold: dict,
    heights=CLIMB_HEIGHTS,
    urdf_path: str | None = None,
) -> dict:
    """The card of ``robot`` (a dict, JSON-ready): ``name``, ``kind``, ``image`` (base64 PNG),
    ``speed`` (m/s) and ``advancement`` (m in ``dt`` s) of its ``calibration``, ``threshold``
    (its label threshold, :func:`robots.label_threshold` of the ``threshold`` view),
    ``footprint`` and ``patch``, the sweep's ``highest_step`` and ``lowest_wall`` (m) and
    tables, and ``real_time_factor`` (simulated seconds per CPU second of the sweep, one core)."""
    import cv2

    picture = render_robot(robot.body, robot.controller, physics, urdf_path)
    ok, png = cv2.imencode(".png", np.ascontiguousarray(picture[:, :, ::-1]))
    if not ok:
        raise RuntimeError(f"robot {robot.name}: its picture could not be encoded")
    sweep = climb_sweep(robot.body, robot.controller, heights, calibration["speed"], physics, urdf_path)
    measured = footprint(robot.body) or measure_footprint(robot.body, urdf_path)
    return {
        "name": robot.name,
        "kind": robot.kind,
        "image": base64.b64encode(png.tobytes()).decode(),
        "speed": calibration["speed"],
        "dt": calibration["dt"],
        "advancement": calibration["advancement_mean"],
        "threshold": label_threshold(threshold, calibration),
        "footprint": measured.to_dict(),
        "patch": calibration["patch"],
        "highest_step": sweep["highest_step"],
        "lowest_wall": None if math.isnan(sweep["lowest_wall"]) else sweep["lowest_wall"],
        "steps": sweep["steps"],
        "walls": sweep["walls"],
        "real_time_factor": sweep["sim_seconds"] / max(sweep["cpu_seconds"], 1e-9),
    }
