"""pybullet simulation of a robot walking on a heightmap: the only package that imports pybullet.

Where each part lives:

- :mod:`.world`: the physics settings (:class:`Physics`, :func:`physics_spec`) and the
  :class:`World`, a DIRECT client with one terrain and one robot: its client, its stepping and
  the walk of :meth:`World.run`. Its other concerns are mixins and helpers of their own:
  :mod:`.heightfield` (the terrain and its holes), :mod:`.body` (the URDF, joints, pose
  sensor, spawning, and the footprint at rest, :func:`measure_footprint`), :mod:`.checks`
  (how a walk ends: the reasons and the checks of every pose), :mod:`.branches` (a run
  replayed to a pose and branched from there, :meth:`World.branch`, :meth:`World.nudge`).
- :mod:`.walks`: every walk of a job: the dataset's runs (:func:`simulate_runs`, retried
  from :func:`retry_spawn`), walks from a pose (:func:`flat_start_offset`,
  :func:`spawn_pose`, :func:`simulate_ground_truth`) and the branches of replayed runs
  (:func:`branch_walks`).
- :mod:`.measure`: advancement series from a pose (threshold) and the climbing sweep (card).
- :mod:`.render`: a robot's picture (:func:`render_robot`).

One :class:`World` per job: the heightfield is built once (it costs seconds for a 10 m map)
and every run resets the robot on it. Poses of the pose sensor (the robot's base link) are
recorded at ``rate`` Hz; a run that diverges is stopped and marked with its reason.

A run whose simulation diverged (non-finite pose, thrown off, fell through the terrain) or
raised a pybullet error is retried once by :func:`simulate_runs` from a spawn jittered by
its own seed (:func:`retry_spawn`); a robot that flips over is a real outcome of the
terrain and is not retried.
"""

from .body import measure_footprint
from .checks import FELL_THROUGH, FLIPPED, LEFT_MAP, NON_FINITE, PYBULLET_ERROR, RETRIED_REASONS, THROWN_OFF
from .measure import advancement_series, climb_sweep
from .render import render_robot
from .walks import (
    POSE_COLUMNS,
    RETRY_JITTER_XY,
    RETRY_JITTER_YAW,
    RUN_COLUMNS,
    StartOffset,
    branch_walks,
    flat_start_offset,
    retry_spawn,
    simulate_ground_truth,
    simulate_runs,
    spawn_pose,
)
from .world import Physics, World, physics_spec

__all__ = [
    "FELL_THROUGH",
    "FLIPPED",
    "LEFT_MAP",
    "NON_FINITE",
    "POSE_COLUMNS",
    "PYBULLET_ERROR",
    "RETRIED_REASONS",
    "RETRY_JITTER_XY",
    "RETRY_JITTER_YAW",
    "RUN_COLUMNS",
    "THROWN_OFF",
    "Physics",
    "StartOffset",
    "World",
    "advancement_series",
    "branch_walks",
    "climb_sweep",
    "flat_start_offset",
    "measure_footprint",
    "physics_spec",
    "render_robot",
    "retry_spawn",
    "simulate_ground_truth",
    "simulate_runs",
    "spawn_pose",
]
