"""pybullet simulation of the robot walking forward on a heightmap.

One :class:`World` per job: the heightfield is built once (it costs seconds for a 10 m map)
and every run resets the robot on it. Poses of the pose sensor (the robot's base link) are
recorded at ``rate`` Hz; a run that diverges is stopped and marked with its reason.

A run whose simulation diverged (non-finite pose, thrown off, fell through the terrain) or
raised a pybullet error is retried once by :func:`simulate_runs` from a spawn jittered by
its own seed (:func:`retry_spawn`); a robot that flips over is a real outcome of the
terrain and is not retried.
"""

from __future__ import annotations

import logging
import math
import os
import tempfile
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd
import pybullet

from . import frames, robots
from .errors import ConfigError
from .krock import GaitSpec, RobotSpec
from .terrain import HOLE_REACH, REACHED_HOLE
from .trajectory import advancement
from .workflow import reading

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

# Reasons of World.run. The first four mean the simulation itself went wrong (a solver
# blow-up, a penetration the contact solver threw out): worth a retry from a nearby spawn.
NON_FINITE = "non-finite pose (simulation diverged)"
THROWN_OFF = "thrown off (speed above 10 m/s)"
FELL_THROUGH = "fell through the terrain"
PYBULLET_ERROR = "pybullet error"
FLIPPED = "flipped over"
LEFT_MAP = "left the map"
# a DEM's hole (terrain.fill_holes: a pit in the heightfield) ends the run as the map's edge
# does, with status ok (the poses before it are real): terrain.REACHED_HOLE, within
# terrain.HOLE_REACH of a hole pixel
RETRIED_REASONS = (NON_FINITE, THROWN_OFF, FELL_THROUGH, PYBULLET_ERROR)
# Jitter of a retried run's spawn: small next to a patch (about 1 m) and to the terrain
# features, large enough that the solver meets a different contact configuration.
RETRY_JITTER_XY = 0.02  # m, uniform in [-j, j] on x and on y
RETRY_JITTER_YAW = 0.05  # rad, uniform in [-j, j]


@dataclass(frozen=True)
class Physics:
    timestep: float = 1 / 250  # s; 250 Hz as the thesis's controller
    rate: float = 50.0  # Hz at which poses are recorded (and gait targets sent)
    solver_iterations: int = 30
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


class World:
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
        self.near_hole = None  # pixels within HOLE_REACH of a hole (bool), None: no holes
        if holes is not None and np.any(holes):
            import cv2

            distance = cv2.distanceTransform((~np.asarray(holes, dtype=bool)).astype(np.uint8), cv2.DIST_L2, 5)
            self.near_hole = distance * self.resolution <= HOLE_REACH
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
        self.terrain = self._add_heightfield()
        self.urdf_path, self._owned_urdf = _urdf_file(robot, urdf_path)
        self.body = None
        self.joints: list[int] = []
        self.sensor = -1  # link index of the pose sensor; -1: the base
        self._controls: dict = {}
        self._control = None

    def _call(self, function, *args, **kwargs):
        return function(*args, physicsClientId=self.client, **kwargs)

    def _add_heightfield(self) -> int:
        rows, cols = self.heights.shape
        # pybullet lays array row r at y = (r - (R-1)/2) * res, i.e. row 0 south, and names
        # the axes the other way round from numpy: flip so that row 0 is north (frames.py).
        data = np.flipud(self.heights).astype(np.float64).ravel()
        shape = self._call(
            pybullet.createCollisionShape,
            pybullet.GEOM_HEIGHTFIELD,
            meshScale=[self.resolution, self.resolution, 1.0],
            heightfieldData=data.tolist(),
            numHeightfieldRows=cols,
            numHeightfieldColumns=rows,
        )
        # pybullet centres the heights on (min + max) / 2; raise the body to undo it
        offset = (float(self.heights.min()) + float(self.heights.max())) / 2.0
        body = self._call(pybullet.createMultiBody, 0, shape, -1, [0, 0, offset], [0, 0, 0, 1])
        self._call(pybullet.changeDynamics, body, -1, lateralFriction=self.physics.ground_friction)
        return body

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

    # -- robot -------------------------------------------------------------------------
    def spawn_height(self, x: float, y: float, yaw: float) -> float:
        """Base height that puts the feet just above the highest ground under the footprint."""
        footprint = self.footprint
        along = np.linspace(-footprint.behind, footprint.ahead, 24)
        across = np.linspace(-footprint.width / 2, footprint.width / 2, 9)
        a, c = np.meshgrid(along, across)
        wx = x + a * math.cos(yaw) - c * math.sin(yaw)
        wy = y + a * math.sin(yaw) + c * math.cos(yaw)
        ground = float(np.max(frames.height_at(self.heights, self.resolution, wx, wy)))
        return ground + footprint.height + 0.02

    def reset_robot(self, x: float, y: float, yaw: float, gait=None) -> None:
        """Load the robot at (x, y, yaw), feet above the ground; ``gait`` (its controller) names
        the joints to drive. A joint or sensor link missing from the URDF is a ConfigError."""
        if self.body is not None:
            self._call(pybullet.removeBody, self.body)
        z = self.spawn_height(x, y, yaw)
        orientation = pybullet.getQuaternionFromEuler([0, 0, yaw])
        self.body = self._call(pybullet.loadURDF, reading(self.urdf_path), [x, y, z], orientation)
        joints, links = _joints_and_links(self._call, self.body)
        self.sensor = _sensor_index(self.robot, links)
        if gait is not None:
            self._control = self._control_of(gait)
            missing = [name for name in self._control.joints if name not in joints]
            if missing:
                raise ConfigError(
                    f"robot {_name(self.robot)}: no joint {missing[0]!r} in {self.urdf_path} "
                    f"(joints: {', '.join(joints) or 'none'})"
                )
            self.joints = [joints[name] for name in self._control.joints]
            if self._control.reset:
                for j, angle in zip(self.joints, self._control.settle):
                    self._call(pybullet.resetJointState, self.body, j, float(angle))
        link_friction = robots.friction(self.robot)
        if link_friction is not None:
            for j in range(-1, self._call(pybullet.getNumJoints, self.body)):
                self._call(pybullet.changeDynamics, self.body, j, lateralFriction=link_friction)

    def _control_of(self, gait) -> robots.Control:
        """The robot's :class:`robots.Control` for controller ``gait`` (wheel radii measured
        where a Wheels controller leaves them out), one per controller."""
        key = id(gait)
        if key not in self._controls:
            if isinstance(gait, robots.Wheels) and gait.wheel_radius is None:
                joints, _ = _joints_and_links(self._call, self.body)
                radii = []
                for name, _ in gait.joints:
                    if name not in joints:
                        raise ConfigError(f"robot {_name(self.robot)}: no wheel joint {name!r} in {self.urdf_path}")
                    low, high = self._call(pybullet.getAABB, self.body, joints[name])
                    radii.append((high[2] - low[2]) / 2)
                gait = replace(gait, wheel_radius=float(np.mean(radii)))
            self._controls[key] = robots.control(self.robot, gait)
        return self._controls[key]

    def pose(self):
        """Position and orientation (quaternion x, y, z, w) of the pose sensor: the base's
        centre of mass frame, or the sensor link's."""
        if self.sensor < 0:
            return self._call(pybullet.getBasePositionAndOrientation, self.body)
        state = self._call(pybullet.getLinkState, self.body, self.sensor, computeForwardKinematics=1)
        return state[0], state[1]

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

    def _limits(self) -> tuple[float, float, float]:
        """(lowest z, half extents x and y) past which a walk has fallen through or left the map."""
        lowest = float(self.heights.min()) - 0.5
        # half extent of the map, less a body width: past it the robot walks off the terrain
        inside_x = self.heights.shape[1] * self.resolution / 2 - 0.1
        inside_y = self.heights.shape[0] * self.resolution / 2 - 0.1
        return lowest, inside_x, inside_y

    def _verdict(self, position, orientation, previous, flipped_for: int, limits) -> tuple[str, str, int]:
        """The checks of one recorded pose: (status, reason, recorded poses flipped in a
        row so far); the reason is empty while the walk goes on. Leaving the map is a normal
        end (status ok): parsing cuts runs at the border anyway."""
        lowest, inside_x, inside_y = limits
        rate = self.physics.rate
        if not (np.all(np.isfinite(position)) and np.all(np.isfinite(orientation))):
            return "failed", NON_FINITE, flipped_for
        if previous is not None and math.dist(position, previous) * rate > 10.0:
            return "failed", THROWN_OFF, flipped_for
        if abs(position[0]) > inside_x or abs(position[1]) > inside_y:
            return "ok", LEFT_MAP, flipped_for
        if self.near_hole is not None and self._over(self.near_hole, position):
            return "ok", REACHED_HOLE, flipped_for
        if position[2] < lowest:
            return "failed", FELL_THROUGH, flipped_for
        roll, pitch, _ = pybullet.getEulerFromQuaternion(orientation)
        flipped_for = flipped_for + 1 if max(abs(roll), abs(pitch)) > 2.0 else 0
        if flipped_for > rate:
            return "failed", FLIPPED, flipped_for
        return "ok", "", flipped_for

    def _over(self, mask: np.ndarray, position) -> bool:
        """True when the pixel under world point ``position`` (x, y, ...) is set in ``mask``."""
        row, col = frames.world_to_pixel(position[0], position[1], mask.shape, self.resolution)
        row = min(max(int(round(float(row))), 0), mask.shape[0] - 1)
        col = min(max(int(round(float(col))), 0), mask.shape[1] - 1)
        return bool(mask[row, col])

    def _step(self, t: float, gait: GaitSpec) -> None:
        """Send the gait's targets for time ``t`` and advance one recording period."""
        self._command(t)
        for _ in range(self.physics.substeps):
            self._call(pybullet.stepSimulation)

    def nudge(self, dx: float, dy: float, dyaw: float) -> None:
        """Move the base by (dx, dy) metres and turn it by ``dyaw`` radians about the vertical,
        joints untouched. Moving a base in pybullet stops it: its linear and angular velocity
        are given back, turned by ``dyaw`` with it."""
        position, orientation = self.pose()
        linear, angular = self._call(pybullet.getBaseVelocity, self.body)
        roll, pitch, heading = pybullet.getEulerFromQuaternion(orientation)
        self._call(
            pybullet.resetBasePositionAndOrientation,
            self.body,
            [position[0] + dx, position[1] + dy, position[2]],
            pybullet.getQuaternionFromEuler([roll, pitch, heading + dyaw]),
        )
        c, s = math.cos(dyaw), math.sin(dyaw)
        turn = lambda v: [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]  # noqa: E731 - a 2-D rotation
        self._call(pybullet.resetBaseVelocity, self.body, turn(linear), turn(angular))

    def branch(self, x: float, y: float, yaw: float, gait: GaitSpec, at: float, dt: float, nudges) -> dict:
        """Replay the run spawned at (x, y, yaw) up to ``at`` seconds of gait, then walk on
        for ``dt`` seconds once per nudge, each time from the state the replay reached.

        ``nudges``: (dx, dy, dyaw) in metres and radians added to the base's position and
        heading at ``at``, one branch each; the joints, the gait phase and the base's linear
        and angular velocity (turned by dyaw with the base) are kept. The replay is the run
        of :meth:`run` step for step, so it reaches the pose that the run recorded at ``at``
        bit for bit; the branches start from pybullet's saved state, which it restores
        closely but not exactly, so that even a zero nudge walks on a little differently
        from the run. Each branch is checked as :meth:`run` checks a walk.

        Returns a dict: ``pose`` (t, x, y, z, qx, qy, qz, qw) reached at ``at``;
        ``advancements`` (one per nudge, metres: the displacement over ``dt`` projected on
        the heading at the start of the branch), NaN where the branch failed, left the map
        or the replay itself did not reach ``at``; ``reasons``, one per nudge: why its
        advancement is NaN, empty where it is not.
        """
        nudges = [tuple(map(float, n)) for n in nudges]
        phys = self.physics
        limits = self._limits()
        self._start(x, y, yaw, gait)
        start, steps = int(round(at * phys.rate)), int(round(dt * phys.rate))
        for i in range(start):
            self._step(i / phys.rate, gait)
        position, orientation = self.pose()
        pose = np.array([start / phys.rate, *position, *orientation])
        advancements = np.full(len(nudges), np.nan)
        if not np.all(np.isfinite(pose)):
            return {"pose": pose, "advancements": advancements, "reasons": [f"replay: {NON_FINITE}"] * len(nudges)}
        reasons = [""] * len(nudges)
        state = self._call(pybullet.saveState)
        try:
            for k, (dx, dy, dyaw) in enumerate(nudges):
                # restoring is close to, not bit for bit, the state saved (pybullet keeps no
                # solver warm start), and moving the base drops its contacts' caches too:
                # perturbations of their own, far below a centimetre, the smallest this can do
                self._call(pybullet.restoreState, state)
                if dx or dy or dyaw:
                    self.nudge(dx, dy, dyaw)
                here, turned = self.pose()
                first, heading = np.asarray(here), pybullet.getEulerFromQuaternion(turned)[2]
                previous, flipped_for, reason = first, 0, ""
                for i in range(steps):
                    self._step((start + i) / phys.rate, gait)
                    here, turned = self.pose()
                    _, reason, flipped_for = self._verdict(here, turned, previous, flipped_for, limits)
                    if reason:
                        break
                    previous = here
                if reason:
                    reasons[k] = reason
                else:
                    advancements[k] = (previous[0] - first[0]) * math.cos(heading) + (
                        previous[1] - first[1]
                    ) * math.sin(heading)
        finally:
            self._call(pybullet.removeState, state)
        return {"pose": pose, "advancements": advancements, "reasons": reasons}


def _name(body) -> str:
    return getattr(body, "name", "?")


def _urdf_file(body, urdf_path):
    """(path of the URDF to load, whether it is a temporary file of this World's)."""
    if urdf_path is not None:
        return urdf_path, False
    text = robots.urdf_text(body)
    if text is None:
        return body.path, False
    handle, path = tempfile.mkstemp(suffix=".urdf")
    with os.fdopen(handle, "w") as stream:
        stream.write(text)
    return path, True


def _joints_and_links(call, body) -> tuple[dict[str, int], dict[str, int]]:
    """Joint index by joint name and link index by link name (the base link: -1)."""
    joints, links = {}, {call(pybullet.getBodyInfo, body)[0].decode(): -1}
    for j in range(call(pybullet.getNumJoints, body)):
        info = call(pybullet.getJointInfo, body, j)
        joints[info[1].decode()] = j
        links[info[12].decode()] = j
    return joints, links


def _sensor_index(body, links: dict[str, int]) -> int:
    sensor = getattr(body, "sensor_link", None)
    if sensor is None:
        return -1
    if sensor not in links:
        raise ConfigError(f"robot {_name(body)}: no sensor link {sensor!r} in {body.path} (links: {', '.join(links)})")
    return links[sensor]


def measure_footprint(body, urdf_path: str | None = None) -> robots.Footprint:
    """The footprint of ``body`` at rest (joints at zero, in the air): the union of every
    link's collision bounding box (pybullet's getAABB, which adds its small contact margin),
    in the frame of the pose sensor with the robot facing +x. ``height``: the sensor above
    the lowest point."""
    path, owned = _urdf_file(body, urdf_path)
    client = pybullet.connect(pybullet.DIRECT)
    try:
        call = lambda f, *a, **k: f(*a, physicsClientId=client, **k)  # noqa: E731 - bind the client
        try:
            loaded = call(pybullet.loadURDF, reading(path), [0, 0, 0], [0, 0, 0, 1])
        except pybullet.error as error:
            raise ConfigError(f"robot {_name(body)}: pybullet cannot load {path} ({error})") from None
        _, links = _joints_and_links(call, loaded)
        sensor = _sensor_index(body, links)
        if sensor < 0:
            origin = call(pybullet.getBasePositionAndOrientation, loaded)[0]
        else:
            origin = call(pybullet.getLinkState, loaded, sensor, computeForwardKinematics=1)[0]
        boxes = np.array(
            [np.concatenate(call(pybullet.getAABB, loaded, j)) for j in range(-1, call(pybullet.getNumJoints, loaded))]
        )
    finally:
        pybullet.disconnect(client)
        if owned:
            os.unlink(path)
    low, high = boxes[:, :3].min(axis=0) - origin, boxes[:, 3:].max(axis=0) - origin
    return robots.Footprint(
        behind=float(-low[0]), ahead=float(high[0]), width=float(high[1] - low[1]), height=float(-low[2])
    )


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
# from there (repeatability under way), or record the advancement from a pose (threshold).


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
    """:meth:`World.branch` for each of ``branches``, items ((x, y, yaw) of the run's spawn,
    ``at`` seconds, nudges (n, 3)), one World for all: one dict of :meth:`World.branch` per
    item. After a pybullet error the item gets ``pose`` None, NaN advancements and the error
    as every reason, and the next item a new World (the client's state is unknown)."""
    out, world = [], None
    try:
        for (x, y, yaw), at, nudges in branches:
            world = world or World(heights, resolution, robot, physics, urdf_path)
            try:
                out.append(world.branch(x, y, yaw, gait, at, dt, nudges))
            except pybullet.error as error:
                world.close()
                world = None
                out.append(
                    {
                        "pose": None,
                        "advancements": np.full(len(nudges), np.nan),
                        "reasons": [f"{PYBULLET_ERROR}: {error}"] * len(nudges),
                    }
                )
    finally:
        if world is not None:
            world.close()
    return out


# -- a robot's card: its picture and how high it climbs -----------------------------------------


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
    import time

    from . import terrain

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
