"""The robot's body in pybullet: its URDF file, joints, links and pose sensor, its footprint
at rest (:func:`measure_footprint`), and the :class:`Body` a World loads, spawns and reads."""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import replace

import numpy as np
import pybullet

from .. import frames, robots
from ..errors import ConfigError
from ..workflow import reading


def robot_name(body) -> str:
    return getattr(body, "name", "?")


def urdf_file(body, urdf_path):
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


def joints_and_links(call, body) -> tuple[dict[str, int], dict[str, int]]:
    """Joint index by joint name and link index by link name (the base link: -1)."""
    joints, links = {}, {call(pybullet.getBodyInfo, body)[0].decode(): -1}
    for j in range(call(pybullet.getNumJoints, body)):
        info = call(pybullet.getJointInfo, body, j)
        joints[info[1].decode()] = j
        links[info[12].decode()] = j
    return joints, links


def sensor_index(body, links: dict[str, int]) -> int:
    sensor = getattr(body, "sensor_link", None)
    if sensor is None:
        return -1
    if sensor not in links:
        raise ConfigError(
            f"robot {robot_name(body)}: no sensor link {sensor!r} in {body.path} (links: {', '.join(links)})"
        )
    return links[sensor]


def measure_footprint(body, urdf_path: str | None = None) -> robots.Footprint:
    """The footprint of ``body`` at rest (joints at zero, in the air): the union of every
    link's collision bounding box (pybullet's getAABB, which adds its small contact margin),
    in the frame of the pose sensor with the robot facing +x. ``height``: the sensor above
    the lowest point."""
    path, owned = urdf_file(body, urdf_path)
    client = pybullet.connect(pybullet.DIRECT)
    try:
        call = lambda f, *a, **k: f(*a, physicsClientId=client, **k)  # noqa: E731 - bind the client
        try:
            loaded = call(pybullet.loadURDF, reading(path), [0, 0, 0], [0, 0, 0, 1])
        except pybullet.error as error:
            raise ConfigError(f"robot {robot_name(body)}: pybullet cannot load {path} ({error})") from None
        _, links = joints_and_links(call, loaded)
        sensor = sensor_index(body, links)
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


class Traction:
    """Uneven grip of a wheeled robot (``WheeledSpec.traction_noise``): in period k of
    ``period`` seconds, wheel i's friction is ``friction`` times exp(noise z - noise^2 / 2),
    z standard normal, a factor of mean 1.

    The draws are a function of the spawn pose and k alone, not of a generator's state, so a
    run's replay and each of its branches (:mod:`.branches`) meet the same grip at the same
    time, and the same spawn gives the same run."""

    def __init__(self, call, body: int, links: list[int], friction: float, noise: float, period: float, spawn):
        self._call, self._body, self._links = call, body, list(links)
        self._friction, self._noise, self._period = float(friction), float(noise), float(period)
        # the seed's words: the spawn pose's float64 bits
        self._seed = np.frombuffer(np.asarray(spawn, dtype=np.float64).tobytes(), dtype=np.uint32).tolist()
        self._period_index = None

    def factors(self, k: int) -> np.ndarray:
        """The wheels' friction factors in period ``k``."""
        z = np.random.default_rng([*self._seed, int(k)]).standard_normal(len(self._links))
        return np.exp(self._noise * z - self._noise**2 / 2)

    def forget(self) -> None:
        """Set the friction again at the next :meth:`update`: pybullet's restoreState brings
        the bodies' state back, not the friction last set."""
        self._period_index = None

    def update(self, t: float) -> None:
        """Set the wheels' friction for time ``t`` (s since the walk began) when its period is new."""
        k = int(np.floor(t / self._period + 1e-9))
        if k == self._period_index:
            return
        self._period_index = k
        for link, factor in zip(self._links, self.factors(k)):
            self._call(pybullet.changeDynamics, self._body, link, lateralFriction=self._friction * float(factor))


class Body:
    """The World's robot (a mixin: it reads the World's ``heights``, ``resolution``, ``robot``,
    ``footprint`` and ``urdf_path``, and sets ``body``, ``joints``, ``sensor`` and the
    controller's commands)."""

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
        joints, links = joints_and_links(self._call, self.body)
        self.sensor = sensor_index(self.robot, links)
        if gait is not None:
            self._control = self._control_of(gait)
            missing = [name for name in self._control.joints if name not in joints]
            if missing:
                raise ConfigError(
                    f"robot {robot_name(self.robot)}: no joint {missing[0]!r} in {self.urdf_path} "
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
        scale = getattr(self.robot, "inertia_scale", 1.0)
        if scale != 1.0:  # the chassis is the base link; pybullet took its inertia from its box
            diagonal = self._call(pybullet.getDynamicsInfo, self.body, -1)[2]
            self._call(pybullet.changeDynamics, self.body, -1, localInertiaDiagonal=[scale * v for v in diagonal])
        across = getattr(self.robot, "lateral_friction", 1.0)
        if across != 1.0:  # a wheel link's y is its axle: scale the friction along it
            for name in robots.WHEEL_JOINTS:
                self._call(pybullet.changeDynamics, self.body, joints[name], anisotropicFriction=[1.0, across, 1.0])
        noise = getattr(self.robot, "traction_noise", 0.0)
        self._traction = None
        if noise > 0:
            wheels = [joints[name] for name in robots.WHEEL_JOINTS]
            self._traction = Traction(
                self._call, self.body, wheels, link_friction, noise, self.robot.traction_period, (x, y, yaw)
            )

    def _control_of(self, gait) -> robots.Control:
        """The robot's :class:`robots.Control` for controller ``gait`` (wheel radii measured
        where a Wheels controller leaves them out), one per controller."""
        key = id(gait)
        if key not in self._controls:
            if isinstance(gait, robots.Wheels) and gait.wheel_radius is None:
                joints, _ = joints_and_links(self._call, self.body)
                radii = []
                for name, _ in gait.joints:
                    if name not in joints:
                        raise ConfigError(
                            f"robot {robot_name(self.robot)}: no wheel joint {name!r} in {self.urdf_path}"
                        )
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
