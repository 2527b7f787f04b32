"""The pybullet World: one DIRECT client, one terrain, one robot, and the walk of :meth:`World.run`.

One :class:`World` per job: the heightfield is built once (it costs seconds for a 10 m map)
and every run resets the robot on it. Poses of the pose sensor (the robot's base link) are
recorded at ``rate`` Hz; a run that diverges is stopped and marked with its reason. The
World's concerns have modules of their own: the terrain (:mod:`.heightfield`), the robot's
body (:mod:`.body`), the checks of a walk (:mod:`.checks`), replays and branches
(:mod:`.branches`); this module holds the physics settings, the client and the stepping.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import pybullet

from .. import robots
from ..krock import GaitSpec, RobotSpec
from .body import Body, measure_footprint, urdf_file
from .branches import Branches
from .checks import Checks
from .heightfield import add_heightfield, near_holes


@dataclass(frozen=True)
class Physics:
    timestep: float = 1 / 250  # s; 250 Hz as the thesis's controller
    rate: float = 50.0  # Hz at which poses are recorded (and gait targets sent)
    solver_iterations: int = 15  # config.yaml's simulation.solver_iterations says why
    ground_friction: float = 1.0
    settle_time: float = 0.3  # s the robot stands still after spawning, before walking

    @property
    def substeps(self) -> int:
        n = self.rate * self.timestep
        steps = int(round(1.0 / n))
        if abs(steps * n - 1.0) > 1e-6:
            raise ValueError(
                f"simulation.rate ({self.rate} Hz) must divide the physics rate ({1 / self.timestep:g} Hz)"
            )
        return steps


def physics_spec(config: dict) -> Physics:
    fields = Physics.__dataclass_fields__
    return Physics(**{k: v for k, v in (config or {}).items() if k in fields})


class World(Body, Checks, Branches):
    """A pybullet DIRECT client holding one terrain and one robot.

    ``robot`` is a body of :mod:`traversability.robots` (RobotSpec, WheeledSpec, UrdfBody);
    the ``gait`` of :meth:`run` and :meth:`branch` its controller (GaitSpec, Gait, Wheels).
    A URDF body without a footprint gets the one :func:`measure_footprint` finds."""

    def __init__(
        self,
        heights: np.ndarray,
        resolution: float,
        robot: RobotSpec,
        physics: Physics = Physics(),
        urdf_path: str | None = None,
        holes: np.ndarray | None = None,
    ):
        self.heights = np.asarray(heights, dtype=np.float32)
        self.resolution = float(resolution)
        self.near_hole = near_holes(holes, self.resolution)  # pixels within HOLE_REACH of a hole, or None
        if robots.footprint(robot) is None:
            robot = robots.with_footprint(robot, measure_footprint(robot, urdf_path))
        self.robot = robot
        self.footprint = robots.footprint(robot)
        self.physics = physics
        self.client = pybullet.connect(pybullet.DIRECT)
        p = self._call
        p(pybullet.setGravity, 0, 0, -9.81)
        p(
            pybullet.setPhysicsEngineParameter,
            fixedTimeStep=physics.timestep,
            numSolverIterations=physics.solver_iterations,
            deterministicOverlappingPairs=1,
        )
        self.terrain = add_heightfield(p, self.heights, self.resolution, physics.ground_friction)
        self.urdf_path, self._owned_urdf = urdf_file(robot, urdf_path)
        self.body = None
        self.joints: list[int] = []
        self.sensor = -1  # link index of the pose sensor; -1: the base
        self._controls: dict = {}
        self._control = None
        self._traction = None  # a wheeled robot's uneven grip (body.Traction), set at each spawn

    def _call(self, function, *args, **kwargs):
        return function(*args, physicsClientId=self.client, **kwargs)

    def close(self) -> None:
        if self.client is not None and pybullet.isConnected(self.client):
            pybullet.disconnect(self.client)
        self.client = None
        if self._owned_urdf and os.path.exists(self.urdf_path):
            os.unlink(self.urdf_path)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def run(self, x: float, y: float, yaw: float, max_time: float, gait: GaitSpec):
        """Spawn at (x, y, yaw) and walk for ``max_time`` seconds.

        Returns (poses array of shape (samples, 8): t, x, y, z, qx, qy, qz, qw; status; reason).
        Time 0 is the moment the gait starts; the robot settles for ``settle_time`` before.
        """
        self._start(x, y, yaw, gait)
        phys = self.physics
        samples = int(round(max_time * phys.rate))
        poses = np.empty((samples + 1, 8))
        limits = self._limits()
        status, reason = "ok", ""
        flipped_for = 0
        previous = None
        n = 0
        for i in range(samples + 1):
            t = i / phys.rate
            position, orientation = self.pose()
            poses[i] = (t, *position, *orientation)
            n = i + 1
            status, reason, flipped_for = self._verdict(position, orientation, previous, flipped_for, limits)
            if reason:
                break
            previous = position
            if i == samples:
                break
            self._step(t, gait)
        return poses[:n], status, reason

    def _start(self, x: float, y: float, yaw: float, gait: GaitSpec) -> None:
        """Spawn at (x, y, yaw) and let the robot settle in the gait's first posture: time 0."""
        self.reset_robot(x, y, yaw, gait)
        self._command(0.0, settle=True)
        for _ in range(int(round(self.physics.settle_time / self.physics.timestep))):
            self._call(pybullet.stepSimulation)

    def _command(self, t: float, settle: bool = False) -> None:
        control = self._control
        values = list(map(float, control.settle if settle else control.targets(t)))
        if control.mode == "position":
            self._call(
                pybullet.setJointMotorControlArray,
                self.body,
                self.joints,
                pybullet.POSITION_CONTROL,
                targetPositions=values,
                forces=list(control.forces),
                positionGains=list(control.gains),
            )
        else:
            self._call(
                pybullet.setJointMotorControlArray,
                self.body,
                self.joints,
                pybullet.VELOCITY_CONTROL,
                targetVelocities=values,
                forces=list(control.forces),
            )

    def _step(self, t: float, gait: GaitSpec) -> None:
        """Send the gait's targets for time ``t`` and advance one recording period."""
        if self._traction is not None:
            self._traction.update(t)
        self._command(t)
        for _ in range(self.physics.substeps):
            self._call(pybullet.stepSimulation)
