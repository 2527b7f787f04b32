"""Robots as data: the ``robots:`` mapping of the config, one description per robot.

Three kinds (:data:`KINDS`), each a *body* (what is loaded into pybullet, and its footprint)
and a *controller* (what its joints are told at time t):

- ``generated_legged``: the Krock-like robot of :mod:`traversability.krock`, body
  :class:`~traversability.krock.RobotSpec`, controller :class:`~traversability.krock.GaitSpec`
  (its gait is also one instance of the general :class:`Gait`, see :func:`krock_gait`);
- ``generated_wheeled``: a four-wheel skid-steer robot from primitives, :class:`WheeledSpec`
  (Pioneer 3-AT defaults), driven by :class:`Wheels`;
- ``urdf``: a user's URDF file, :class:`UrdfBody`, driven by :class:`Wheels` or :class:`Gait`.

Bodies and controllers are plain data; :func:`control` turns a (body, controller) pair into
the :class:`Control` that :mod:`traversability.simulation` sends to pybullet (which this
module does not import). Frames: x forward, y left, z up; the pose sensor is the origin.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable
from dataclasses import dataclass, fields, replace
from pathlib import Path

import numpy as np

from .errors import ConfigError
from .krock import GaitSpec, RobotSpec, _box_inertia, _joint, _link, build_urdf, joint_names, joint_targets

KINDS = ("generated_legged", "generated_wheeled", "urdf")
CONTROLLERS = ("wheels", "gait")
WHEEL_COLLISIONS = ("file", "sphere")  # a URDF's wheels collide as the file says, or as spheres
GENERATED_WHEEL_COLLISIONS = ("sphere", "cylinder")  # a generated wheeled robot's wheels
SHAPES = ("sine", "stance", "lift")
# Krock's mean flat-ground advancement in dt = 2 s with the default spec, gait and calibration
# (config.yaml's calibrate job: 0.6251 m over 4 runs of 10 s): the thesis's 0.20 m threshold is
# 32 % of it, and a robot without a threshold of its own gets the same share of its own
# advancement (default_threshold)
KROCK_ADVANCEMENT = 0.625


@dataclass(frozen=True)
class Footprint:
    """The robot's extent at rest in the frame of its pose sensor (metres): ``behind`` and
    ``ahead`` of it along the heading, ``width`` across, and ``height`` of the sensor above
    the lowest point of the robot (where it touches flat ground)."""

    behind: float
    ahead: float
    width: float
    height: float

    def to_dict(self) -> dict:
        return {f.name: float(getattr(self, f.name)) for f in fields(self)}


@dataclass(frozen=True)
class WheeledSpec:
    """A four-wheel skid-steer robot: a box chassis on four cylinders (defaults: the Pioneer
    3-AT, 0.508 x 0.497 m over the wheels, wheels of 0.215 m, 12 kg). The pose sensor is the
    centre of the chassis; the wheels' fronts reach the chassis' ends unless ``wheelbase``
    says otherwise, and the chassis fills the width between the wheels unless ``body_width``
    does."""

    name: str = "pioneer"
    length: float = 0.508  # overall, front to back
    width: float = 0.497  # overall, over the wheels
    body_height: float = 0.15  # of the chassis box
    ground_clearance: float = 0.08  # chassis bottom above flat ground
    wheel_diameter: float = 0.215
    wheel_width: float = 0.095
    mass: float = 12.0  # kg, wheels included
    wheel_share: float = 0.25  # of the mass in the four wheels
    friction: float = 1.0
    # the wheels' friction across their rolling direction (along the axle) as a share of
    # ``friction``, pybullet's anisotropic friction: a skid-steer tyre slides sideways far more
    # easily than it slips forward, as Gazebo's mu2 < mu1 models it; 1 is isotropic
    lateral_friction: float = 1.0
    # the chassis' moments of inertia as a multiple of a uniform box's of its mass: above 1 its
    # mass sits further out (batteries at the ends), and it pitches, rolls and turns harder
    # (a public Gazebo Pioneer 3-AT model's base has some 40 times a box's)
    inertia_scale: float = 1.0
    # how unevenly the wheels grip: each wheel's friction is ``friction`` times a log-normal
    # factor of mean 1 whose log has this standard deviation, redrawn every ``traction_period``
    # seconds. On level ground the wheels roll and the grip hardly matters; where the ground
    # tilts or an edge pushes back they slip, unequally, and the robot slows and turns, as
    # Gazebo's Pioneer does on rough ground (issue 24). 0: every wheel grips alike, always.
    traction_noise: float = 0.0
    traction_period: float = 0.2  # s
    # between the front and rear axles; None: length - wheel_diameter (the wheels' fronts at
    # the chassis' ends). Shorter, the chassis overhangs its wheels, as most robots' do (their
    # Gazebo Pioneer's 0.497 m chassis on axles 0.269 m apart), and meets a step before them
    wheelbase: float | None = None
    # of the chassis box; None: width - 2 wheel_width (the wheels just beside it)
    body_width: float | None = None
    # false: the chassis has no collision shape and only the wheels touch the ground, as the
    # chassis of Chavez-Garcia et al.'s Gazebo Pioneer behaves (issue 24: README, Fitting the
    # simulated robot to recorded runs)
    chassis_collides: bool = True
    # how the wheels meet the ground: "sphere" (of the wheel's radius, ending at its outer
    # face: pybullet's sphere-heightfield contact costs a quarter to a seventh of the
    # cylinder's) or "cylinder" (the wheel's own shape, as a URDF's wheels and Gazebo's collide)
    wheel_collision: str = "sphere"
    # the wheels' contact as a spring and a damper (N/m, N s/m: pybullet's contactStiffness and
    # contactDamping, which set each contact's ERP and CFM as ODE's soft contact does from
    # Gazebo's <kp> and <kd>; Chavez-Garcia et al.'s Pioneer has 1e6 and 100). None: Bullet's
    # rigid contact. Both or neither.
    contact_stiffness: float | None = None
    contact_damping: float | None = None

    @property
    def wheel_radius(self) -> float:
        return self.wheel_diameter / 2

    @property
    def axle_x(self) -> float:
        """Each axle's distance ahead of (front) or behind (rear) the chassis' centre."""
        return self.length / 2 - self.wheel_radius if self.wheelbase is None else self.wheelbase / 2

    @property
    def chassis_width(self) -> float:
        return self.width - 2 * self.wheel_width if self.body_width is None else self.body_width

    @property
    def footprint(self) -> Footprint:
        # the chassis' ends, or the wheels' where a long wheelbase puts them further out
        reach = max(self.length / 2, self.axle_x + self.wheel_radius)
        width = max(self.width, self.chassis_width)
        return Footprint(reach, reach, width, self.ground_clearance + self.body_height / 2)


WHEEL_JOINTS = ("front_left_wheel", "front_right_wheel", "rear_left_wheel", "rear_right_wheel")


def build_wheeled_urdf(spec: WheeledSpec) -> str:
    """URDF text of a :class:`WheeledSpec` robot: chassis box (base link, origin at its
    centre) and four continuous wheel joints (axis +y: a positive speed drives forward)."""
    r, ww = spec.wheel_radius, spec.wheel_width
    body_width = spec.chassis_width
    wheel_mass = spec.mass * spec.wheel_share / 4
    body_mass = spec.mass - 4 * wheel_mass
    box = f'<box size="{spec.length:.4f} {body_width:.4f} {spec.body_height:.4f}"/>'
    parts = [f'<robot name="{spec.name}">']
    inertia = _box_inertia(body_mass, spec.length, body_width, spec.body_height)
    parts.append(_link("chassis", body_mass, box, inertia=inertia, collides=spec.chassis_collides))
    axle_z = r - spec.footprint.height
    wheel_inertia = (
        wheel_mass * (3 * r * r + ww * ww) / 12,
        wheel_mass * r * r / 2,
        wheel_mass * (3 * r * r + ww * ww) / 12,
    )
    soft = ""
    if spec.contact_stiffness is not None:  # pybullet's URDF extension, as <lateral_friction>
        soft = f'<stiffness value="{spec.contact_stiffness}"/><damping value="{spec.contact_damping}"/>'
    contact = f'<contact><lateral_friction value="{spec.friction}"/>{soft}</contact>'
    for name in WHEEL_JOINTS:
        side = 1 if "left" in name else -1
        x = spec.axle_x * (1 if name.startswith("front") else -1)
        y = (spec.width / 2 - ww / 2) * side
        # The wheel is drawn as a cylinder and by default collides as a sphere of its radius,
        # set inward so that it ends at the wheel's outer face: it meets the ground and a step's
        # edge where the cylinder's rim would, and pybullet's sphere-heightfield contact is about
        # 7 times cheaper than its cylinder-heightfield one (real-time factor 21 against 3 on
        # flat ground). Between rocks the two differ: the sphere's tread is one point.
        ixx, iyy, izz = wheel_inertia
        cylinder = f'<geometry><cylinder radius="{r:.4f}" length="{ww:.4f}"/></geometry>'
        if spec.wheel_collision == "cylinder":
            collision = f'<collision><origin xyz="0 0 0" rpy="1.5708 0 0"/>{cylinder}</collision>'
        else:
            collision = (
                f'<collision><origin xyz="0 {side * (ww / 2 - r):.4f} 0"/>'
                f'<geometry><sphere radius="{r:.4f}"/></geometry></collision>'
            )
        parts.append(
            f'<link name="{name}_link">{contact}'
            f'<inertial><mass value="{wheel_mass:.5f}"/>'
            f'<inertia ixx="{ixx:.3e}" ixy="0" ixz="0" iyy="{iyy:.3e}" iyz="0" izz="{izz:.3e}"/></inertial>'
            f'<visual><origin xyz="0 0 0" rpy="1.5708 0 0"/>{cylinder}</visual>{collision}</link>'
        )
        parts.append(_joint(name, "continuous", "chassis", f"{name}_link", (x, y, axle_z), (0, 1, 0), None))
    parts.append("</robot>")
    return "\n".join(parts)


@dataclass(frozen=True)
class UrdfBody:
    """A robot from a URDF file: ``path`` (resolved, see :func:`resolve_urdf`), the link of its
    pose sensor (None: the base link), the lateral friction of every link (None: the file's),
    its total ``mass`` in kg (every link's mass and inertia scaled by one factor to it:
    :func:`scaled_mass`; None: the file's), and its footprint, measured at rest
    (``simulation.measure_footprint``) when None."""

    name: str
    path: str
    sensor_link: str | None = None
    friction: float | None = None
    footprint: Footprint | None = None
    mass: float | None = None
    # joints whose child links' cylinder collision shapes are loaded as spheres of their
    # radius (``wheel_collision: sphere``): pybullet's cylinder-heightfield contact costs
    # about 7 times as much (benchmarks/robots.py); () loads the file's shapes as they are
    sphere_wheels: tuple[str, ...] = ()


@dataclass(frozen=True)
class Wheels:
    """Wheel joints turned at a fixed speed: ``joints`` (name, sign) pairs (sign -1 where a
    positive joint speed drives backwards), ``speed`` (m/s at the rim), ``wheel_radius`` (m),
    ``force`` (N m, the most each motor gives). A URDF robot's ``wheel_radius`` may be left
    out: ``simulation`` measures it from the wheel links' collision shapes."""

    joints: tuple[tuple[str, float], ...]
    speed: float = 0.15
    wheel_radius: float | None = None  # None: measured from the wheels' collision shapes
    force: float = 10.0


@dataclass(frozen=True)
class JointWave:
    """One joint's periodic target: ``offset + amplitude * shape(phase of the cycle)``, the
    joint ``phase`` (fraction of the cycle) behind the gait's."""

    offset: float = 0.0
    amplitude: float = 0.0
    phase: float = 0.0
    shape: str = "sine"


@dataclass(frozen=True)
class Gait:
    """Open-loop periodic joint targets, position-controlled: ``frequency`` (cycles/s),
    ``duty`` (share of the cycle in stance, for the ``stance`` and ``lift`` shapes), one
    :class:`JointWave` per joint name, ``force`` (N m) and ``gain`` (pybullet's position gain)
    of every motor. Shapes of the cycle's phase p in [0, 1) (:func:`wave`): ``sine``
    sin(2 pi p); ``stance`` +1 to -1 linearly in stance, back along a half cosine in swing
    (a foot sweeping back on the ground, then forward in the air); ``lift`` 0 in stance, a
    half sine in swing (raising the foot)."""

    joints: tuple[tuple[str, JointWave], ...]
    frequency: float = 1.0
    duty: float = 0.5
    force: float = 20.0
    gain: float = 0.3


def wave(shape: str, phase, duty: float):
    """The ``shape`` of :class:`Gait` at ``phase`` (fraction of the cycle, any real)."""
    p = np.mod(phase, 1.0)
    if shape == "sine":
        return np.sin(2 * np.pi * p)
    swing = np.clip((p - duty) / (1.0 - duty), 0.0, 1.0)
    if shape == "stance":
        return np.where(p < duty, 1.0 - 2.0 * p / duty, -np.cos(np.pi * swing))
    if shape == "lift":
        return np.where(p < duty, 0.0, np.sin(np.pi * swing))
    raise ValueError(f"unknown gait shape {shape!r} (known: {', '.join(SHAPES)})")


def gait_targets(t: float, gait: Gait) -> np.ndarray:
    """Target angle of every joint of ``gait`` at time ``t`` (seconds), in its joint order."""
    cycle = t * gait.frequency
    return np.asarray(
        [w.offset + w.amplitude * float(wave(w.shape, cycle - w.phase, gait.duty)) for _, w in gait.joints]
    )


def krock_gait(gait: GaitSpec, robot: RobotSpec = RobotSpec()) -> Gait:
    """Krock's gait (:func:`traversability.krock.joint_targets`) as a :class:`Gait`: the same
    targets (to rounding), so the general gait covers it. The dataset runs keep the original
    function, whose rounding the default trajectories were recorded with."""
    waves = [
        ("spine", JointWave(amplitude=gait.spine_swing)),
        ("tail1_joint", JointWave(amplitude=-gait.tail_swing)),
        ("tail2_joint", JointWave(amplitude=-gait.tail_swing, phase=1.0 / (2 * math.pi))),
    ]
    for leg in ("left_front", "right_front", "left_rear", "right_rear"):
        side = 1.0 if leg.startswith("left") else -1.0
        phase = gait.phases[leg]
        waves += [
            (f"{leg}_hip_yaw", JointWave(amplitude=-side * gait.hip_swing, phase=phase, shape="stance")),
            (f"{leg}_hip_roll", JointWave(amplitude=side * gait.lift, phase=phase, shape="lift")),
            (f"{leg}_knee", JointWave(amplitude=-side * gait.knee_tuck, phase=phase, shape="lift")),
        ]
    return Gait(tuple(waves), frequency=gait.frequency, duty=gait.duty, force=robot.motor_torque, gain=0.3)


# -- what simulation sends to pybullet --------------------------------------------------------


@dataclass(frozen=True)
class Control:
    """The commands of one (body, controller): ``joints`` by name, ``mode`` ("position" or
    "velocity"), ``targets(t)`` (rad or rad/s, one per joint), ``forces`` (N m) and ``gains``
    (position gains, None for velocity control), the ``settle`` targets held while the robot
    settles after spawning, and whether joints are ``reset`` to them at spawn."""

    joints: tuple[str, ...]
    mode: str
    targets: Callable[[float], np.ndarray]
    forces: tuple[float, ...]
    gains: tuple[float, ...] | None
    settle: np.ndarray
    reset: bool = False


def control(body, controller) -> Control:
    """The :class:`Control` of ``controller`` (GaitSpec, Gait or Wheels) on ``body``."""
    if isinstance(controller, GaitSpec):
        names = tuple(joint_names())
        n = len(names)
        # exactly the calls the Krock-like robot always made (the default trajectories' bytes)
        return Control(
            names,
            "position",
            lambda t: joint_targets(t, controller),
            (body.motor_torque,) * n,
            (0.3,) * n,
            joint_targets(0.0, controller),
        )
    if isinstance(controller, Gait):
        names = tuple(name for name, _ in controller.joints)
        n = len(names)
        return Control(
            names,
            "position",
            lambda t: gait_targets(t, controller),
            (controller.force,) * n,
            (controller.gain,) * n,
            gait_targets(0.0, controller),
            reset=not isinstance(body, RobotSpec),
        )
    if isinstance(controller, Wheels):
        names = tuple(name for name, _ in controller.joints)
        speeds = np.asarray([sign * controller.speed / controller.wheel_radius for _, sign in controller.joints])
        return Control(
            names, "velocity", lambda t: speeds, (controller.force,) * len(names), None, np.zeros(len(names))
        )
    raise TypeError(f"not a controller: {controller!r}")


def footprint(body) -> Footprint | None:
    """The footprint of ``body``: from the spec for the generated robots (Krock: 0.71 m behind
    its sensor, 0.14 m ahead, its legs' 0.4 m span, 0.16 m torso height), measured for a URDF
    (None until ``simulation.measure_footprint`` filled it in)."""
    if isinstance(body, RobotSpec):
        return Footprint(body.footprint_behind, body.sensor_to_head, 0.4, body.torso_height)
    if isinstance(body, WheeledSpec):
        return body.footprint
    return body.footprint


def urdf_text(body) -> str | None:
    """URDF of a generated body, or of a :class:`UrdfBody` whose wheels collide as spheres
    (:func:`spherical_wheels` of its file) or whose mass is set (:func:`scaled_mass`); None for
    a :class:`UrdfBody` loaded as it is."""
    if isinstance(body, RobotSpec):
        return build_urdf(body)
    if isinstance(body, WheeledSpec):
        return build_wheeled_urdf(body)
    if not body.sphere_wheels and body.mass is None:
        return None
    text = _absolute_meshes(body.path)
    if body.sphere_wheels:
        text = spherical_wheels(text, body.sphere_wheels, body)
    if body.mass is not None:
        text = scaled_mass(text, body.mass, body)
    return text


# pybullet's URDF importer gives a link without <inertial> this mass (kg) and a unit inertia
# diagonal in the link's frame (its warning "No inertial data for link, using mass=1")
DEFAULT_LINK_MASS = 1.0


def _loaded_inertials(text: str):
    """The parsed URDF ``text`` with an ``<inertial>`` on every link as pybullet loads it: a
    link without one gets the importer's default (:data:`DEFAULT_LINK_MASS`, unit inertia)."""
    import xml.etree.ElementTree as ElementTree

    root = ElementTree.fromstring(text)
    for link in root.iterfind("link"):
        if link.find("inertial") is None:
            inertial = ElementTree.SubElement(link, "inertial")
            ElementTree.SubElement(inertial, "mass", value=repr(DEFAULT_LINK_MASS))
            ElementTree.SubElement(inertial, "inertia", ixx="1", ixy="0", ixz="0", iyy="1", iyz="0", izz="1")
    return root


def _total_mass(root) -> float:
    return float(sum(float(m.get("value", 0.0)) for m in root.iterfind("link/inertial/mass")))


def urdf_mass(text: str) -> float:
    """The total mass (kg) of URDF ``text`` as pybullet loads it: every ``<inertial><mass>``,
    and :data:`DEFAULT_LINK_MASS` for each link without an ``<inertial>``."""
    return _total_mass(_loaded_inertials(text))


def scaled_mass(text: str, mass: float, body) -> str:
    """URDF ``text`` with every link's mass and inertia tensor scaled by the one factor that
    makes the robot weigh ``mass`` kg as pybullet loads it (:func:`urdf_mass`; a link without
    an ``<inertial>`` gets the importer's default, scaled, written out): the mass distribution,
    the centres of mass and so the balance stay the file's, as they would if the robot were
    built of a denser material. A ConfigError names the robot when the file weighs nothing."""
    import xml.etree.ElementTree as ElementTree

    root = _loaded_inertials(text)
    total = _total_mass(root)
    if total <= 0:
        raise ConfigError(f"robot {body.name}: mass {mass:g} kg, but {body.path} has no link mass to scale")
    factor = float(mass) / total
    for element in root.iterfind("link/inertial/mass"):
        element.set("value", repr(float(element.get("value", 0.0)) * factor))
    for inertia in root.iterfind("link/inertial/inertia"):
        for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            if key in inertia.attrib:
                inertia.set(key, repr(float(inertia.get(key)) * factor))
    return ElementTree.tostring(root, encoding="unicode")


def robot_urdf(body) -> str:
    """The URDF text the pipeline loads for ``body``: a generated one, or the user's file with
    every relative mesh ``filename`` made absolute (so that the copy loads from anywhere;
    ``package://`` names are left as they are)."""
    text = urdf_text(body)
    return _absolute_meshes(body.path) if text is None else text


def _absolute_meshes(path: str) -> str:
    """The URDF file ``path`` with every relative mesh ``filename`` made absolute."""
    folder = Path(path).parent

    def absolute(match):
        name = match.group(2)
        if "://" in name or os.path.isabs(name):
            return match.group(0)
        return f"{match.group(1)}{(folder / name).resolve()}{match.group(3)}"

    return re.sub(r'(filename\s*=\s*")([^"]+)(")', absolute, Path(path).read_text())


def spherical_wheels(text: str, joints, body) -> str:
    """URDF ``text`` with the cylinder collision shapes of the child links of ``joints`` made
    spheres of the same radius (their visuals, inertia and the rest unchanged). A sphere rolls
    as the cylinder does on its tread; it differs at the wheel's side, which meets the ground
    only when the robot tips over. ConfigErrors name the robot."""
    import xml.etree.ElementTree as ElementTree

    root = ElementTree.fromstring(text)
    children = {j.get("name"): j.find("child").get("link") for j in root.iter("joint") if j.find("child") is not None}
    links = {link.get("name"): link for link in root.iter("link")}
    for joint in joints:
        if joint not in children:
            raise ConfigError(
                f"robot {body.name}: no wheel joint {joint!r} in {body.path} (joints: {', '.join(children)})"
            )
        cylinders = [
            geometry
            for collision in links[children[joint]].iter("collision")
            for geometry in collision.iter("geometry")
            if geometry.find("cylinder") is not None
        ]
        if not cylinders:
            raise ConfigError(
                f"robot {body.name}: wheel_collision sphere: the link {children[joint]!r} of joint {joint!r} "
                f"has no cylinder collision shape in {body.path}"
            )
        for geometry in cylinders:
            cylinder = geometry.find("cylinder")
            geometry.remove(cylinder)
            ElementTree.SubElement(geometry, "sphere", radius=cylinder.get("radius"))
    return ElementTree.tostring(root, encoding="unicode")


def friction(body) -> float | None:
    """Lateral friction set on every link after loading (None: leave the file's)."""
    return body.foot_friction if isinstance(body, RobotSpec) else body.friction


# -- from the config ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Robot:
    """One entry of ``robots:``: its name, kind, body, controller and label ``threshold``
    (None: :func:`default_threshold` of its calibration)."""

    name: str
    kind: str
    body: object
    controller: object
    threshold: float | None = None


def robots_config(config: dict) -> dict:
    """The ``robots:`` mapping of ``config``; a config with the old single ``robot:`` key reads
    as one ``generated_legged`` robot named by its ``name``."""
    if config.get("robots"):
        return config["robots"]
    old = dict(config.get("robot") or {})
    name = old.pop("name", "krock")
    return {name: {"kind": "generated_legged", **old}}


def _dataclass(cls, values: dict, key: str, skip=()):
    known = {f.name for f in fields(cls)} - set(skip)
    unknown = sorted(set(values) - known)
    if unknown:
        raise ConfigError(f"config key {key}.{unknown[0]}: unknown (known: {', '.join(sorted(known))})")
    for name, value in values.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            if name != "name":
                raise ConfigError(f"config key {key}.{name}: {value!r} is not a number")
        elif not math.isfinite(value) or value < 0:
            raise ConfigError(f"config key {key}.{name}: {value!r} must be a finite number >= 0")
    return cls(**values)


def resolve_urdf(path: str, key: str) -> str:
    """An absolute URDF path: ``path`` itself if absolute, else relative to the working
    directory if there, else relative to ``pybullet_data`` (husky/husky.urdf, a1/a1.urdf)."""
    import pybullet_data  # a data package: its import is a path, no pybullet

    candidates = [Path(path)] if os.path.isabs(path) else [Path(path), Path(pybullet_data.getDataPath()) / path]
    for candidate in candidates:
        if candidate.is_file():
            return str(candidate.resolve())
    raise ConfigError(
        f"config key {key}: URDF {path!r} not found (absolute, relative to the working directory, or to pybullet_data)"
    )


def _controller(spec, key: str):
    if not isinstance(spec, dict) or spec.get("type") not in CONTROLLERS:
        raise ConfigError(f"config key {key}.type: one of {', '.join(CONTROLLERS)} required")
    spec = dict(spec)
    kind = spec.pop("type")
    joints = spec.pop("joints", None)
    if not isinstance(joints, dict) or not joints:
        raise ConfigError(f"config key {key}.joints: a mapping of joint names required")
    if kind == "wheels":
        pairs = []
        for name, sign in joints.items():
            if sign not in (1, -1):
                raise ConfigError(f"config key {key}.joints.{name}: the sign must be 1 or -1, not {sign!r}")
            pairs.append((str(name), float(sign)))
        return Wheels(tuple(pairs), **_numbers(spec, Wheels, key))
    waves = []
    for name, wave_spec in joints.items():
        wave_spec = dict(wave_spec or {})
        shape = wave_spec.pop("shape", "sine")
        if shape not in SHAPES:
            raise ConfigError(f"config key {key}.joints.{name}.shape: {shape!r} is not one of {', '.join(SHAPES)}")
        for k, v in wave_spec.items():
            if k not in ("offset", "amplitude", "phase"):
                raise ConfigError(
                    f"config key {key}.joints.{name}.{k}: unknown (known: amplitude, offset, phase, shape)"
                )
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ConfigError(f"config key {key}.joints.{name}.{k}: {v!r} is not a finite number")
        waves.append((str(name), JointWave(shape=shape, **{k: float(v) for k, v in wave_spec.items()})))
    gait = Gait(tuple(waves), **_numbers(spec, Gait, key))
    if not 0 < gait.duty < 1:
        raise ConfigError(f"config key {key}.duty: {gait.duty} must lie strictly between 0 and 1")
    return gait


def _numbers(spec: dict, cls, key: str) -> dict:
    """``spec``'s scalar fields of ``cls`` checked as finite numbers >= 0 (joints aside)."""
    known = {f.name for f in fields(cls)} - {"joints"}
    for name, value in spec.items():
        if name not in known:
            raise ConfigError(f"config key {key}.{name}: unknown (known: joints, type, {', '.join(sorted(known))})")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
            raise ConfigError(f"config key {key}.{name}: {value!r} must be a finite number >= 0")
    return {k: float(v) for k, v in spec.items()}


def parse_robot(name: str, spec: dict, threshold_key: bool = True) -> Robot:
    """The :class:`Robot` of ``robots.NAME``; one ConfigError naming the key at fault."""
    key = f"robots.{name}"
    if not re.match(r"^[A-Za-z0-9_]+$", str(name)):
        raise ConfigError(f"config key {key}: robot names may hold letters, digits and _ only")
    if not isinstance(spec, dict):
        raise ConfigError(f"config key {key}: a mapping required")
    spec = dict(spec)
    kind = spec.pop("kind", "generated_legged")
    if kind not in KINDS:
        raise ConfigError(f"config key {key}.kind: {kind!r} is not one of {', '.join(KINDS)}")
    threshold = spec.pop("threshold", None)
    if threshold is not None and (
        isinstance(threshold, bool) or not isinstance(threshold, (int, float)) or threshold <= 0
    ):
        raise ConfigError(f"config key {key}.threshold: {threshold!r} must be a number > 0 (metres)")
    if kind == "generated_legged":
        gait = spec.pop("gait", None) or {}
        body = _dataclass(RobotSpec, {"name": name, **spec}, key)
        controller = _dataclass(GaitSpec, dict(gait), f"{key}.gait", skip=("phases",))
    elif kind == "generated_wheeled":
        drive = {k: spec.pop(k) for k in ("speed", "wheel_force") if k in spec}
        collides = spec.pop("chassis_collides", True)
        if not isinstance(collides, bool):
            raise ConfigError(f"config key {key}.chassis_collides: {collides!r} must be true or false")
        wheel_collision = spec.pop("wheel_collision", "sphere")
        if wheel_collision not in GENERATED_WHEEL_COLLISIONS:
            raise ConfigError(
                f"config key {key}.wheel_collision: {wheel_collision!r} is not one of "
                + ", ".join(GENERATED_WHEEL_COLLISIONS)
            )
        body = replace(
            _dataclass(WheeledSpec, {"name": name, **spec}, key),
            chassis_collides=collides,
            wheel_collision=wheel_collision,
        )
        for positive in ("inertia_scale", "traction_period", "wheelbase", "body_width", "contact_stiffness"):
            if getattr(body, positive) is not None and getattr(body, positive) <= 0:
                raise ConfigError(f"config key {key}.{positive}: {getattr(body, positive)!r} must be > 0")
        if (body.contact_stiffness is None) != (body.contact_damping is None):
            given, missing = (
                ("contact_stiffness", "contact_damping")
                if body.contact_damping is None
                else ("contact_damping", "contact_stiffness")
            )
            raise ConfigError(f"config key {key}.{missing}: required with {given} (a contact's spring and damper)")
        controller = Wheels(
            tuple((joint, 1.0) for joint in WHEEL_JOINTS),
            speed=float(drive.get("speed", 0.15)),
            wheel_radius=body.wheel_radius,
            force=float(drive.get("wheel_force", 10.0)),
        )
    else:
        for required in ("urdf", "controller"):
            if required not in spec:
                raise ConfigError(f"config key {key}.{required}: required for kind 'urdf'")
        path = resolve_urdf(str(spec.pop("urdf")), f"{key}.urdf")
        controller = _controller(spec.pop("controller"), f"{key}.controller")
        sensor = spec.pop("sensor_link", None)
        link_friction = spec.pop("friction", None)
        mass = spec.pop("mass", None)
        wheel_collision = spec.pop("wheel_collision", "file")
        if spec:
            raise ConfigError(
                f"config key {key}.{sorted(spec)[0]}: unknown "
                "(known: controller, friction, kind, mass, sensor_link, threshold, urdf, wheel_collision)"
            )
        if mass is not None and (isinstance(mass, bool) or not isinstance(mass, (int, float)) or not mass > 0):
            raise ConfigError(f"config key {key}.mass: {mass!r} must be a number of kg > 0")
        if wheel_collision not in WHEEL_COLLISIONS:
            raise ConfigError(
                f"config key {key}.wheel_collision: {wheel_collision!r} is not one of {', '.join(WHEEL_COLLISIONS)}"
            )
        if wheel_collision == "sphere" and not isinstance(controller, Wheels):
            raise ConfigError(f"config key {key}.wheel_collision: sphere needs a wheels controller")
        spheres = tuple(joint for joint, _ in controller.joints) if wheel_collision == "sphere" else ()
        body = UrdfBody(
            name,
            path,
            None if sensor is None else str(sensor),
            link_friction,
            sphere_wheels=spheres,
            mass=None if mass is None else float(mass),
        )
    return Robot(name, kind, body, controller, None if threshold is None else float(threshold))


def parse_robots(config: dict) -> dict[str, Robot]:
    """Every robot of the config (:func:`robots_config`), by name, in config order."""
    return {name: parse_robot(name, spec) for name, spec in robots_config(config).items()}


def default_threshold(robot: Robot, advancement: float, krock_threshold: float) -> float:
    """The label threshold of ``robot`` (metres): its own ``threshold`` when the config gives
    one; ``krock_threshold`` (``dataset.threshold``, the thesis's 0.20 m) for the Krock-like
    kind, as before; else the same share of its calibrated flat-ground ``advancement`` in dt
    that ``krock_threshold`` is of :data:`KROCK_ADVANCEMENT` (0.20 / 0.625 = 0.32)."""
    if robot.threshold is not None:
        return robot.threshold
    if robot.kind == "generated_legged":
        return float(krock_threshold)
    return float(krock_threshold) * float(advancement) / KROCK_ADVANCEMENT


def threshold_view(name: str, spec: dict, krock_threshold: float) -> dict:
    """What a rule needs to know of robot ``name``'s label threshold (:func:`label_threshold`
    adds the calibration): its kind, its own threshold (None) and ``dataset.threshold``."""
    return {"kind": spec.get("kind", "generated_legged"), "own": spec.get("threshold"), "dataset": krock_threshold}


def label_threshold(view: dict, calibration: dict) -> float:
    """The label threshold (metres) of a :func:`threshold_view` and the robot's calibration
    (its ``advancement_mean``): :func:`default_threshold`'s rule."""
    robot = Robot("", view["kind"], None, None, view["own"])
    return default_threshold(robot, calibration["advancement_mean"], view["dataset"])


def robot_view(name: str, spec: dict) -> dict:
    """Robot ``name``'s description as the simulating rules' params get it: the config's, with
    its name, less its label ``threshold`` (which reruns label onward only)."""
    return {"name": name, **{k: v for k, v in spec.items() if k != "threshold"}}


def robot_from_view(view: dict) -> Robot:
    """The :class:`Robot` of a :func:`robot_view` (the scripts' side of it)."""
    view = dict(view)
    return parse_robot(view.pop("name", "robot"), view)


def with_footprint(body, measured: Footprint):
    """``body`` with its measured footprint (a :class:`UrdfBody`; generated bodies keep theirs)."""
    return replace(body, footprint=measured) if isinstance(body, UrdfBody) else body
