"""A Krock-like legged robot: URDF generated from a spec, and its fixed open-loop gait.

Layout (robot frame: x forward, y left, z up; origin = the pose sensor, which sits at the
juncture of head and front legs as Krock's IMU does)::

    tail2 -- tail1 -- rear torso ==spine== front torso -- head
                       |    |                |    |
                    rear legs             front legs     (3 joints each)

Joints: spine (yaw), two tail joints (yaw), and per leg hip yaw (swings the leg forward and
back), hip roll (lifts it) and knee (tucks the foot). Crocodile-like, the upper legs sprawl
sideways and the shins point down, so the torso rides ``torso_height`` above flat ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from xml.sax.saxutils import quoteattr

import numpy as np

LEGS = ("left_front", "right_front", "left_rear", "right_rear")


@dataclass(frozen=True)
class RobotSpec:
    """Geometry and mass of the robot (metres, kilograms)."""

    name: str = "krock"
    body_length: float = 0.85  # head tip to tail tip
    sensor_to_head: float = 0.14  # pose sensor to head tip
    torso_height: float = 0.16  # pose sensor above flat ground in the normal gait
    body_width: float = 0.16
    body_thickness: float = 0.05
    upper_leg: float = 0.18  # sideways reach of the upper leg
    foot_radius: float = 0.02
    mass: float = 1.4
    motor_torque: float = 1.5  # N m, every joint
    motor_speed: float = 8.0  # rad/s
    foot_friction: float = 1.0

    @property
    def footprint_behind(self) -> float:
        """Length of the robot behind the pose sensor (metres)."""
        return self.body_length - self.sensor_to_head

    @property
    def lower_leg(self) -> float:
        return self.torso_height - self.foot_radius


@dataclass(frozen=True)
class GaitSpec:
    """The fixed forward gait: a lateral-sequence walk, one leg after the other."""

    frequency: float = 1.0  # steps of each leg per second (Hz)
    duty: float = 0.75  # share of the cycle a foot is on the ground
    hip_swing: float = 0.8  # hip yaw amplitude (rad), foot forward <-> back
    lift: float = 0.5  # hip roll during swing (rad)
    knee_tuck: float = 0.6  # knee flexion during swing (rad)
    spine_swing: float = 0.4  # spine yaw amplitude (rad), in phase with the legs
    tail_swing: float = 0.2  # tail yaw amplitude (rad)
    # order of the legs in the cycle (fraction of the period): LR, LF, RR, RF
    phases: dict = field(
        default_factory=lambda: {"left_rear": 0.0, "left_front": 0.25, "right_rear": 0.5, "right_front": 0.75}
    )


def robot_spec(config: dict) -> RobotSpec:
    fields = RobotSpec.__dataclass_fields__
    return RobotSpec(**{k: v for k, v in config.items() if k in fields})


def gait_spec(config: dict) -> GaitSpec:
    fields = GaitSpec.__dataclass_fields__
    return GaitSpec(**{k: v for k, v in (config or {}).items() if k in fields})


def _box_inertia(mass, sx, sy, sz):
    return (mass / 12 * (sy * sy + sz * sz), mass / 12 * (sx * sx + sz * sz), mass / 12 * (sx * sx + sy * sy))


def _link(
    name,
    mass,
    shape_xml,
    origin_xyz=(0, 0, 0),
    inertia=(1e-4, 1e-4, 1e-4),
    rpy=None,
    contact="",
    extra_collision="",
    collides=True,
):
    """A URDF link whose inertial, visual and collision share one origin (``rpy`` rotates it);
    ``contact`` and ``extra_collision`` are raw URDF elements added to it; ``collides`` false
    leaves the shape's collision out (drawn, never touched)."""
    ox, oy, oz = origin_xyz
    ixx, iyy, izz = inertia
    origin = f'<origin xyz="{ox} {oy} {oz}"' + (f' rpy="{rpy}"' if rpy else "") + "/>"
    return (
        f'<link name="{name}">{contact}'
        f'<inertial>{origin}<mass value="{mass:.5f}"/>'
        f'<inertia ixx="{ixx:.3e}" ixy="0" ixz="0" iyy="{iyy:.3e}" iyz="0" izz="{izz:.3e}"/></inertial>'
        f"<visual>{origin}<geometry>{shape_xml}</geometry></visual>"
        + (f"<collision>{origin}<geometry>{shape_xml}</geometry></collision>" if collides else "")
        + extra_collision
        + "</link>"
    )


def _joint(name, kind, parent, child, xyz, axis, spec: RobotSpec, limit=1.2):
    x, y, z = xyz
    ax, ay, az = axis
    limit_xml = (
        f'<limit lower="{-limit}" upper="{limit}" effort="{spec.motor_torque}" velocity="{spec.motor_speed}"/>'
        if kind == "revolute"
        else ""
    )
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{x} {y} {z}"/><axis xyz="{ax} {ay} {az}"/>{limit_xml}</joint>'
    )


def build_urdf(spec: RobotSpec) -> str:
    """URDF text of the robot. Masses are shares of ``spec.mass``."""
    t, w = spec.body_thickness, spec.body_width
    head_length = 0.08
    front_length = 0.18  # front torso, ends at the head
    behind = spec.footprint_behind
    rear_length = 0.22
    tail_length = (behind - (front_length - (spec.sensor_to_head - head_length)) - rear_length) / 2
    front_start = spec.sensor_to_head - head_length - front_length  # x of the spine joint
    shares = {"front": 0.25, "head": 0.07, "rear": 0.22, "tail1": 0.06, "tail2": 0.04}
    leg_share = (1.0 - sum(shares.values())) / 4
    m = {k: v * spec.mass for k, v in shares.items()}

    def box(sx, sy, sz):
        return f'<box size="{sx:.4f} {sy:.4f} {sz:.4f}"/>'

    parts = [f"<robot name={quoteattr(spec.name)}>"]
    front_centre = front_start + front_length / 2
    parts.append(
        _link(
            "front_torso",
            m["front"],
            box(front_length, w, t),
            (front_centre, 0, 0),
            _box_inertia(m["front"], front_length, w, t),
        )
    )
    parts.append(
        _link(
            "head",
            m["head"],
            box(head_length, w * 0.8, t * 0.9),
            (head_length / 2, 0, 0),
            _box_inertia(m["head"], head_length, w * 0.8, t * 0.9),
        )
    )
    parts.append(_joint("neck", "fixed", "front_torso", "head", (front_start + front_length, 0, 0), (0, 0, 1), spec))
    parts.append(
        _link(
            "rear_torso",
            m["rear"],
            box(rear_length, w, t),
            (-rear_length / 2, 0, 0),
            _box_inertia(m["rear"], rear_length, w, t),
        )
    )
    parts.append(_joint("spine", "revolute", "front_torso", "rear_torso", (front_start, 0, 0), (0, 0, 1), spec, 0.6))
    parts.append(
        _link(
            "tail1",
            m["tail1"],
            box(tail_length, w * 0.6, t * 0.7),
            (-tail_length / 2, 0, 0),
            _box_inertia(m["tail1"], tail_length, w * 0.6, t * 0.7),
        )
    )
    parts.append(_joint("tail1_joint", "revolute", "rear_torso", "tail1", (-rear_length, 0, 0), (0, 0, 1), spec, 0.6))
    parts.append(
        _link(
            "tail2",
            m["tail2"],
            box(tail_length, w * 0.35, t * 0.5),
            (-tail_length / 2, 0, 0),
            _box_inertia(m["tail2"], tail_length, w * 0.35, t * 0.5),
        )
    )
    parts.append(_joint("tail2_joint", "revolute", "tail1", "tail2", (-tail_length, 0, 0), (0, 0, 1), spec, 0.6))

    leg_mass = leg_share * spec.mass
    for leg in LEGS:
        side = 1.0 if leg.startswith("left") else -1.0
        parent = "front_torso" if leg.endswith("front") else "rear_torso"
        hip_x = -0.02 if leg.endswith("front") else -rear_length + 0.04
        hip = (hip_x, side * w / 2, 0.0)
        upper, lower = spec.upper_leg, spec.lower_leg
        parts.append(_link(f"{leg}_hip", 0.1 * leg_mass, '<sphere radius="0.012"/>'))
        parts.append(_joint(f"{leg}_hip_yaw", "revolute", parent, f"{leg}_hip", hip, (0, 0, 1), spec))
        # a cylinder's axis is z; lay it along y with a rotated origin
        parts.append(
            _link(
                f"{leg}_upper",
                0.5 * leg_mass,
                f'<cylinder radius="0.012" length="{upper:.4f}"/>',
                (0, side * upper / 2, 0),
                (1e-4, 1e-5, 1e-4),
                rpy="1.5708 0 0",
            )
        )
        parts.append(_joint(f"{leg}_hip_roll", "revolute", f"{leg}_hip", f"{leg}_upper", (0, 0, 0), (1, 0, 0), spec))
        shin = f'<cylinder radius="0.01" length="{lower:.4f}"/>'
        # the foot: a sphere at the end of the shin, where the ground is touched
        foot = (
            f'<collision><origin xyz="0 0 {-lower:.4f}"/><geometry><sphere radius="{spec.foot_radius}"/>'
            f"</geometry></collision>"
        )
        contact = (
            f'<contact><lateral_friction value="{spec.foot_friction}"/><rolling_friction value="0.001"/></contact>'
        )
        parts.append(
            _link(
                f"{leg}_lower",
                0.4 * leg_mass,
                shin,
                (0, 0, -lower / 2),
                (1e-4, 1e-4, 1e-5),
                contact=contact,
                extra_collision=foot,
            )
        )
        parts.append(
            _joint(f"{leg}_knee", "revolute", f"{leg}_upper", f"{leg}_lower", (0, side * upper, 0), (1, 0, 0), spec)
        )
    parts.append("</robot>")
    return "\n".join(parts)


def joint_names() -> list[str]:
    """Actuated joints in the order of :func:`joint_targets`."""
    names = ["spine", "tail1_joint", "tail2_joint"]
    for leg in LEGS:
        names += [f"{leg}_hip_yaw", f"{leg}_hip_roll", f"{leg}_knee"]
    return names


def joint_targets(t: float, gait: GaitSpec) -> np.ndarray:
    """Target angle of every actuated joint at time ``t`` (seconds), open loop.

    Each foot is on the ground for ``duty`` of the cycle and sweeps from front to back
    (pushing the body forward), then lifts and swings forward; legs follow each other by a
    quarter period. The spine bends so that the shoulder of the stepping side moves forward.
    """
    targets = []
    cycle = t * gait.frequency
    spine = gait.spine_swing * math.sin(2 * math.pi * cycle)
    targets += [
        spine,
        -gait.tail_swing * math.sin(2 * math.pi * cycle),
        -gait.tail_swing * math.sin(2 * math.pi * cycle - 1.0),
    ]
    for leg in LEGS:
        side = 1.0 if leg.startswith("left") else -1.0
        phase = (cycle - gait.phases[leg]) % 1.0
        if phase < gait.duty:  # stance: front (+1) to back (-1)
            sweep = 1.0 - 2.0 * phase / gait.duty
            lift = 0.0
        else:  # swing: back to front, foot raised
            s = (phase - gait.duty) / (1.0 - gait.duty)
            sweep = -math.cos(math.pi * s)
            lift = math.sin(math.pi * s)
        # hip yaw: for a left leg (pointing +y) a negative yaw moves the foot forward
        yaw = -side * gait.hip_swing * sweep
        roll = side * gait.lift * lift
        knee = -side * gait.knee_tuck * lift
        targets += [yaw, roll, knee]
    return np.asarray(targets)
