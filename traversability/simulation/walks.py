"""Every walk of a job on one terrain: the dataset's runs (:func:`simulate_runs`, retried
from a jittered spawn when the simulation diverged), walks from a pose
(:func:`flat_start_offset`, :func:`spawn_pose`, :func:`simulate_ground_truth`) and the
branches of replayed runs (:func:`branch_walks`).

A run whose simulation diverged (non-finite pose, thrown off, fell through the terrain) or
raised a pybullet error is retried once by :func:`simulate_runs` from a spawn jittered by
its own seed (:func:`retry_spawn`); a robot that flips over is a real outcome of the
terrain and is not retried.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
import pybullet

from .. import frames
from ..krock import GaitSpec, RobotSpec
from ..terrain import REACHED_HOLE
from ..trajectory import advancement
from .checks import PYBULLET_ERROR, RETRIED_REASONS
from .world import Physics, World

log = logging.getLogger(__name__)

POSE_COLUMNS = ["run", "t", "x", "y", "z", "qx", "qy", "qz", "qw"]
RUN_COLUMNS = [
    "run",
    "spawn_x",
    "spawn_y",
    "spawn_yaw",
    "status",
    "reason",
    "duration",
    "samples",
    "attempts",
    "first_reason",
]

# Jitter of a retried run's spawn: small next to a patch (about 1 m) and to the terrain
# features, large enough that the solver meets a different contact configuration.
RETRY_JITTER_XY = 0.02  # m, uniform in [-j, j] on x and on y
RETRY_JITTER_YAW = 0.05  # rad, uniform in [-j, j]


def retry_spawn(x: float, y: float, yaw: float, seed: int, run: int, attempt: int = 1) -> tuple[float, float, float]:
    """The spawn of run ``run``'s ``attempt``-th retry: (x, y, yaw) plus a jitter uniform in
    ±RETRY_JITTER_XY m on x and y and ±RETRY_JITTER_YAW rad on yaw, drawn from a generator
    seeded by (``seed``, ``run``, ``attempt``) only, so that the same job gives the same
    retry whatever happened to its other runs."""
    dx, dy, dyaw = np.random.default_rng([int(seed), int(run), int(attempt)]).uniform(-1.0, 1.0, 3)
    return (float(x) + RETRY_JITTER_XY * dx, float(y) + RETRY_JITTER_XY * dy, float(yaw) + RETRY_JITTER_YAW * dyaw)


def simulate_runs(
    heights: np.ndarray,
    resolution: float,
    robot: RobotSpec,
    gait: GaitSpec,
    spawns: pd.DataFrame,
    max_time: float,
    physics: Physics = Physics(),
    urdf_path: str | None = None,
    seed: int = 0,
    retries: int = 1,
    holes: np.ndarray | None = None,
):
    """Run one simulation per spawn row (columns x, y, yaw) on one terrain; ``holes``: the
    map's hole mask (a run that reaches one ends, reason REACHED_HOLE), None: no holes.

    Returns (poses DataFrame with POSE_COLUMNS, runs DataFrame with RUN_COLUMNS). Poses of
    failed runs are kept in the trajectory file (for inspection) and marked in the run table;
    parsing leaves them out.

    A run that ends for one of RETRIED_REASONS is run again, up to ``retries`` more times,
    from :func:`retry_spawn` of its spawn, drawn with the job's ``seed``; after
    a pybullet error the World is rebuilt first, as the client's state is unknown. Only the
    last attempt is kept: its poses, its spawn (``spawn_x``, ``spawn_y``, ``spawn_yaw``: the
    spawns file keeps the intended one), its status and reason. ``attempts`` counts the
    attempts and ``first_reason`` is the first attempt's reason. The output depends on the
    inputs and ``seed`` only: the same call gives identical frames.
    """
    pose_frames, run_rows = [], []
    world = World(heights, resolution, robot, physics, urdf_path, holes)
    try:
        for run, spawn in enumerate(spawns.itertuples(index=False)):
            x, y, yaw = float(spawn.x), float(spawn.y), float(spawn.yaw)
            first_reason = reason = None
            for attempt in range(retries + 1):
                if attempt:
                    x, y, yaw = retry_spawn(spawn.x, spawn.y, spawn.yaw, seed, run, attempt)
                    log.warning(
                        "run %d/%d: %s; retrying from (%.3f, %.3f, %.3f)", run + 1, len(spawns), reason, x, y, yaw
                    )
                try:
                    poses, status, reason = world.run(x, y, yaw, max_time, gait)
                except pybullet.error as error:
                    poses, status, reason = np.empty((0, 8)), "failed", f"{PYBULLET_ERROR}: {error}"
                    # the client may be half-way through a step or gone: start from a new one
                    world.close()
                    world = World(heights, resolution, robot, physics, urdf_path, holes)
                if first_reason is None:
                    first_reason = reason
                if status == "ok" or not reason.startswith(RETRIED_REASONS):
                    break
            frame = pd.DataFrame(poses, columns=POSE_COLUMNS[1:])
            frame.insert(0, "run", run)
            pose_frames.append(frame)
            duration = float(poses[-1, 0]) if len(poses) else 0.0
            run_rows.append((run, x, y, yaw, status, reason, duration, len(poses), attempt + 1, first_reason))
            log.info(
                "run %d/%d: %s %s (%.1f s, %d poses, %d attempt%s)",
                run + 1,
                len(spawns),
                status,
                reason,
                duration,
                len(poses),
                attempt + 1,
                "s" if attempt else "",
            )
    finally:
        world.close()
    if holes is not None and np.any(holes):
        ended = sum(row[5] == REACHED_HOLE for row in run_rows)
        log.info("%d of %d runs ended at a hole of the map", ended, len(run_rows))
    poses = pd.concat(pose_frames, ignore_index=True) if pose_frames else pd.DataFrame(columns=POSE_COLUMNS)
    poses["run"] = poses["run"].astype("int32")
    runs = pd.DataFrame(run_rows, columns=RUN_COLUMNS)
    runs["attempts"] = runs["attempts"].astype("int64")
    return poses, runs


# -- walks from a pose ---------------------------------------------------------------------
# The dataset's runs start where the spawns say; the walks below start so as to reach a given
# pose (robustness, repeatability's fresh walks), replay a run to one of its poses and branch
# from there (repeatability under way).


@dataclass(frozen=True)
class StartOffset:
    """Where the robot is ``drop_first`` seconds after the gait starts on flat ground, in the
    frame of its spawn pose: ``forward`` and ``left`` metres, ``yaw`` radians."""

    forward: float = 0.0
    left: float = 0.0
    yaw: float = 0.0


def flat_start_offset(
    robot: RobotSpec,
    gait: GaitSpec,
    physics: Physics = Physics(),
    drop_first: float = 1.0,
    resolution: float = 0.02,
    urdf_path: str | None = None,
) -> StartOffset:
    """Measure :class:`StartOffset` with one run on flat ground (the walk is deterministic).

    Spawning a run that far behind the intended pose puts the robot near it when the
    measured window starts, so the ground it meets is the ground of the patch.
    """
    pixels = int(round(3.0 / resolution))
    heights = np.zeros((pixels, pixels), dtype=np.float32)
    with World(heights, resolution, robot, physics, urdf_path) as world:
        poses, status, reason = world.run(0.0, 0.0, 0.0, drop_first, gait)
    if status != "ok" or poses[-1, 0] < drop_first - 1e-9:
        raise RuntimeError(f"flat-ground run for the start offset ended early: {status} {reason}")
    _, _, yaw = frames.quaternion_to_euler(*poses[-1, 4:8])
    return StartOffset(forward=float(poses[-1, 1]), left=float(poses[-1, 2]), yaw=float(yaw))


def spawn_pose(pose, offset: StartOffset):
    """Spawn (x, y, yaw) from which a flat-ground walk reaches ``pose`` after the offset's
    time: the inverse of composing the spawn with ``offset``."""
    x, y, yaw = pose
    spawn_yaw = yaw - offset.yaw
    c, s = math.cos(spawn_yaw), math.sin(spawn_yaw)
    return x - (c * offset.forward - s * offset.left), y - (s * offset.forward + c * offset.left), spawn_yaw


def simulate_ground_truth(
    heights: np.ndarray,
    resolution: float,
    pose,
    robot: RobotSpec,
    gait: GaitSpec,
    physics: Physics = Physics(),
    dt: float = 2.0,
    runs: int = 3,
    seed: int = 0,
    drop_first: float = 1.0,
    offset: StartOffset | None = None,
    position_jitter: float = 0.02,
    yaw_jitter: float = 0.05,
    urdf_path: str | None = None,
) -> dict:
    """Walk the robot ``runs`` times on one crafted terrain and measure its advancement.

    ``pose`` (x, y, yaw) is where the pose sensor should be when the measured window starts.
    Each run spawns at :func:`spawn_pose` of that pose (``offset`` from
    :func:`flat_start_offset`; None measures it here) plus a uniform jitter of up to
    ``position_jitter`` metres in x and y and ``yaw_jitter`` radians, drawn from ``seed``.
    The advancement is measured from where the robot actually is at ``drop_first`` seconds
    (not from the intended pose) to ``dt`` seconds later, as the dataset measures it.

    Returns a dict: ``mean`` and ``std`` (metres, over the completed runs; NaN if none),
    ``advancements`` (runs,) metres with NaN for a run that failed or ended before the window
    did, ``start_shift`` (runs,) metres the actual start lies ahead (+) or behind (-) of the
    intended pose along its heading, ``status`` and ``reason`` per run, and ``failed``
    (runs without an advancement).
    """
    if offset is None:
        offset = flat_start_offset(robot, gait, physics, drop_first, resolution, urdf_path)
    rng = np.random.default_rng(seed)
    x, y, yaw = spawn_pose(pose, offset)
    start = int(round(drop_first * physics.rate))
    advancements = np.full(runs, np.nan)
    shifts = np.full(runs, np.nan)
    statuses, reasons = [], []
    with World(heights, resolution, robot, physics, urdf_path) as world:
        for k in range(runs):
            jx, jy = rng.uniform(-position_jitter, position_jitter, 2)
            jyaw = rng.uniform(-yaw_jitter, yaw_jitter)
            poses, status, reason = world.run(x + jx, y + jy, yaw + jyaw, drop_first + dt, gait)
            statuses.append(status)
            reasons.append(reason)
            if len(poses) <= start:
                continue
            ahead_x, ahead_y = poses[start, 1] - pose[0], poses[start, 2] - pose[1]
            shifts[k] = ahead_x * math.cos(pose[2]) + ahead_y * math.sin(pose[2])
            if status != "ok":
                continue  # as in parsing: a diverged or flipped run says nothing of the terrain
            _, _, run_yaw = frames.quaternion_to_euler(*poses[:, 4:8].T)
            advancements[k] = advancement(poses[:, 0], poses[:, 1], poses[:, 2], run_yaw, dt)[start]
    done = advancements[np.isfinite(advancements)]
    return {
        "mean": float(done.mean()) if len(done) else float("nan"),
        "std": float(done.std()) if len(done) else float("nan"),
        "advancements": advancements,
        "start_shift": shifts,
        "status": statuses,
        "reason": reasons,
        "failed": int(runs - len(done)),
    }


def branch_walks(
    heights: np.ndarray,
    resolution: float,
    robot: RobotSpec,
    gait: GaitSpec,
    physics: Physics,
    branches,
    dt: float,
    urdf_path: str | None = None,
) -> list[dict]:
    """The walks of ``branches``, items ((x, y, yaw) of the run's spawn, ``at`` seconds,
    nudges (n, 3)), one World for all: one dict of :meth:`World.branch` per item, in their
    order. The items of one spawn (the poses of one run) share one replay
    (:meth:`World.branch_poses`). After a pybullet error the items of that run get ``pose``
    None, NaN advancements and the error as every reason, and the next run a new World (the
    client's state is unknown)."""
    runs: dict[tuple, list[int]] = {}
    for k, (spawn, _, _) in enumerate(branches):
        runs.setdefault(tuple(map(float, spawn)), []).append(k)
    out, world = [None] * len(branches), None
    try:
        for (x, y, yaw), items in runs.items():
            world = world or World(heights, resolution, robot, physics, urdf_path)
            ats, nudges = [branches[k][1] for k in items], [branches[k][2] for k in items]
            try:
                walked = world.branch_poses(x, y, yaw, gait, ats, dt, nudges)
            except pybullet.error as error:
                world.close()
                world = None
                walked = [
                    {
                        "pose": None,
                        "advancements": np.full(len(n), np.nan),
                        "reasons": [f"{PYBULLET_ERROR}: {error}"] * len(n),
                    }
                    for n in nudges
                ]
            for k, result in zip(items, walked):
                out[k] = result
    finally:
        if world is not None:
            world.close()
    return out
