"""Robots as data (traversability/robots.py): every kind in pybullet on heightfield terrain."""

import copy
import xml.etree.ElementTree as ElementTree
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from traversability import frames, robots, terrain
from traversability.calibration import calibrate
from traversability.errors import ConfigError
from traversability.krock import GaitSpec, joint_targets
from traversability.simulation import FLIPPED, Physics, World, climb_sweep, measure_footprint, render_robot

RES = 0.02

ROOT = Path(__file__).resolve().parents[1]
# pybullet_data's Husky (wheels) and A1 (a trot), as the project's example file gives them
EXAMPLES = yaml.safe_load((ROOT / "configs" / "pybullet_data_robots.yaml").read_text())["robots"]


def a1_trot() -> dict:
    return copy.deepcopy(EXAMPLES["a1"])


def drive(robot, heights, x, seconds):
    with World(heights, RES, robot.body) as world:
        return world.run(x, 0.0, 0.0, seconds, robot.controller)


def flat(pixels=200):
    return np.zeros((pixels, pixels), dtype=np.float32)


def steady_speed(poses, after=1.0):
    t, x = poses[:, 0], poses[:, 1]
    keep = t >= after
    # speed over each second: steady means every one of them near the mean
    per_second = np.diff(x[keep][::50]) / 1.0
    return float((x[keep][-1] - x[keep][0]) / (t[keep][-1] - t[keep][0])), per_second


def test_krock_gait_is_an_instance_of_the_general_gait():
    gait = GaitSpec()
    general = robots.krock_gait(gait)
    for t in np.linspace(0.0, 3.0, 151):
        np.testing.assert_allclose(robots.gait_targets(t, general), joint_targets(t, gait), atol=1e-9)


def test_krock_parses_from_the_old_and_the_new_key():
    old = {"robot": {"name": "krock", "mass": 1.4, "gait": {"frequency": 1.0}}}
    (robot,) = robots.parse_robots(old).values()
    assert robot.name == "krock" and robot.kind == "generated_legged"
    assert robot.body.mass == 1.4 and robot.controller == GaitSpec(frequency=1.0)
    new = robots.parse_robots({"robots": {"krock": {"kind": "generated_legged", "mass": 1.4}}})
    assert new["krock"].body == robot.body


def test_generated_wheeled_drives_steadily_at_its_speed():
    robot = robots.parse_robot("pioneer", {"kind": "generated_wheeled"})
    poses, status, reason = drive(robot, flat(), -1.5, 4.0)
    assert status == "ok", reason
    speed, per_second = steady_speed(poses)
    assert speed == pytest.approx(0.15, abs=0.01)
    assert np.all(np.abs(per_second - 0.15) < 0.02)
    assert abs(poses[-1, 2]) < 0.02  # straight on
    # the chassis rides at its spec's height
    assert poses[-1, 3] == pytest.approx(robot.body.footprint.height, abs=0.01)


def test_generated_wheeled_climbs_5cm_and_is_stopped_by_15cm():
    robot = robots.parse_robot("pioneer", {"kind": "generated_wheeled"})
    step = terrain.step((150, 200), RES, 0, height=0.05, distance=0.0)
    poses, status, _ = drive(robot, step, -0.45, 7.0)
    assert status == "ok"
    assert poses[-1, 1] > 0.45  # all four wheels past the edge at x = 0
    assert poses[-1, 3] == pytest.approx(0.05 + robot.body.footprint.height, abs=0.01)
    wall = terrain.wall((150, 200), RES, 0, height=0.15, distance=0.0, thickness=0.2)
    poses, status, _ = drive(robot, wall, -0.45, 5.0)
    assert status == "ok"
    assert poses[-1, 1] < 0.0 - robot.body.length / 2 + 0.03  # its front at the wall
    assert poses[-1, 1] - poses[-101, 1] < 0.02  # stopped: no advancement in the last 2 s


def test_wheels_that_slide_sideways_drift_down_a_cross_slope():
    # a 15° slope that falls to -y across the robot's way (+x): with the friction along the
    # axle a tenth of the rolling one (lateral_friction; tan 15° = 0.27 > 0.1), the tyres give
    # way sideways and the robot slides downhill; with isotropic friction it holds its line
    rows = np.arange(200, dtype=np.float32)[:, None] * np.ones((1, 200), dtype=np.float32)
    slope = (rows[::-1] * RES * np.tan(np.radians(15))).astype(np.float32)  # row 0 is +y: highest
    drift = {}
    for across in (1.0, 0.1):
        robot = robots.parse_robot("pioneer", {"kind": "generated_wheeled", "lateral_friction": across})
        poses, status, reason = drive(robot, slope, -1.0, 5.0)
        assert status == "ok", reason
        drift[across] = (poses[-1, 1] - poses[50, 1], poses[-1, 2] - poses[50, 2])
    ahead, down = drift[1.0]
    assert ahead > 0.5 and abs(down) < 0.03, drift  # 0.6 m in 4 s at 0.15 m/s, straight on
    assert drift[0.1][1] < -0.2, drift


def test_a_chassis_hard_to_turn_tips_slower_off_a_step():
    # driving off a 12 cm step (the ground drops at x = 0) the chassis tips nose-down as its
    # front wheels leave the edge; with thirty times a box's inertia (the fit's inertia_scale)
    # it tips at well under half the rate (measured 3.4 against 1.4 rad/s); zero is refused
    ledge = flat()[:150]
    ledge[:, :100] = 0.12
    rate = {}
    for scale in (1.0, 30.0):
        robot = robots.parse_robot("pioneer", {"kind": "generated_wheeled", "inertia_scale": scale})
        poses, status, reason = drive(robot, ledge, -0.8, 6.0)
        assert status == "ok" and poses[-1, 1] > 0.1, (reason, poses[-1, 1])  # it went over
        pitch = frames.quaternion_to_euler(*poses[:, 4:8].T)[1]
        rate[scale] = float(np.abs(np.diff(pitch)).max() * 50)  # rad/s at 50 Hz
    assert rate[30.0] < 0.6 * rate[1.0], rate
    with pytest.raises(ConfigError, match="inertia_scale: 0 must be > 0"):
        robots.parse_robot("pioneer", {"kind": "generated_wheeled", "inertia_scale": 0})


def test_uneven_grip_turns_a_robot_across_a_slope_the_same_way_each_time():
    # a 10° slope falling to -y across the robot's way, tyres that slide sideways (lateral
    # friction 0.2): with every wheel gripping alike it holds its heading (measured 0.002 rad
    # over 4 s); with each wheel's grip redrawn every 0.2 s (traction_noise 0.7) the wheels slip
    # unequally and it turns (0.028 rad) and falls behind, the same draws from the same spawn
    rows = np.arange(200, dtype=np.float32)[:, None] * np.ones((1, 200), dtype=np.float32)
    slope = (rows[::-1] * RES * np.tan(np.radians(10))).astype(np.float32)
    turned, ahead, runs = {}, {}, {}
    for noise in (0.0, 0.7, 0.7):
        robot = robots.parse_robot(
            "pioneer", {"kind": "generated_wheeled", "lateral_friction": 0.2, "traction_noise": noise}
        )
        poses, status, reason = drive(robot, slope, -1.0, 5.0)
        assert status == "ok", reason
        yaw = frames.quaternion_to_euler(*poses[:, 4:8].T)[2]
        turned[noise], ahead[noise] = float(np.ptp(yaw[50:])), poses[-1, 1] - poses[50, 1]
        runs.setdefault(noise, []).append(poses)
    assert turned[0.7] > 5 * turned[0.0] and turned[0.7] > 0.01, turned
    assert ahead[0.7] < ahead[0.0] - 0.03, ahead
    np.testing.assert_array_equal(*runs[0.7])
    with pytest.raises(ConfigError, match="traction_period: 0 must be > 0"):
        robots.parse_robot("pioneer", {"kind": "generated_wheeled", "traction_period": 0})


def test_the_grip_factors_are_of_mean_one_and_of_the_spawn_and_period_alone():
    from traversability.simulation.body import Traction

    traction = Traction(None, 0, [1, 2, 3, 4], 0.8, 0.5, 0.2, (1.0, -2.0, 0.3))
    draws = np.array([traction.factors(k) for k in range(4000)])
    assert draws.shape == (4000, 4)
    assert draws.mean() == pytest.approx(1.0, abs=0.02)
    assert np.log(draws).std() == pytest.approx(0.5, abs=0.02)
    np.testing.assert_array_equal(
        traction.factors(7), Traction(None, 0, [1, 2, 3, 4], 0.8, 0.5, 0.2, (1.0, -2.0, 0.3)).factors(7)
    )
    other = Traction(None, 0, [1, 2, 3, 4], 0.8, 0.5, 0.2, (1.0, -2.0, 0.31))
    assert not np.array_equal(traction.factors(7), other.factors(7))


def test_generated_footprints_match_their_spec():
    pioneer = robots.parse_robot("pioneer", {"kind": "generated_wheeled", "length": 0.6, "width": 0.4})
    measured, spec = measure_footprint(pioneer.body), pioneer.body.footprint
    # pybullet's bounding boxes carry a contact margin of a few millimetres
    for name in ("behind", "ahead", "width", "height"):
        assert getattr(measured, name) == pytest.approx(getattr(spec, name), abs=0.01), name
    krock = robots.parse_robot("krock", {"kind": "generated_legged"})
    measured, spec = measure_footprint(krock.body), robots.footprint(krock.body)
    # the recorded pose is the base link's centre of mass, 3 cm behind the designed sensor:
    # the body's length is the spec's, split 0.68 / 0.17 instead of 0.71 / 0.14
    assert measured.behind + measured.ahead == pytest.approx(spec.behind + spec.ahead, abs=0.01)
    assert measured.ahead == pytest.approx(spec.ahead + 0.03, abs=0.01)
    assert measured.height == pytest.approx(spec.height, abs=0.01)


def test_a_chassis_may_overhang_its_wheels_or_the_wheels_stick_out():
    # their Gazebo Pioneer's 0.497 m chassis on axles 0.269 m apart, 0.281 m wide
    entry = {"kind": "generated_wheeled", "length": 0.497, "wheelbase": 0.269, "body_width": 0.281}
    overhang = robots.parse_robot("pioneer", entry)
    urdf = ElementTree.fromstring(robots.build_wheeled_urdf(overhang.body))
    axles = {j.get("name"): float(j.find("origin").get("xyz").split()[0]) for j in urdf.iter("joint")}
    assert axles["front_left_wheel"] == pytest.approx(0.1345) and axles["rear_right_wheel"] == pytest.approx(-0.1345)
    box = urdf.find("link[@name='chassis']/collision/geometry/box").get("size").split()
    assert float(box[0]) == pytest.approx(0.497) and float(box[1]) == pytest.approx(0.281)
    measured = measure_footprint(overhang.body)  # pybullet's bounding box: the chassis' ends
    assert measured.ahead == pytest.approx(0.497 / 2, abs=0.01)
    assert measured.behind == pytest.approx(0.497 / 2, abs=0.01)
    poses, status, _ = drive(overhang, flat(), -1.0, 4.0)
    assert status == "ok" and poses[-1, 1] - poses[0, 1] > 0.5  # it drives at its 0.15 m/s
    # wheels further out than the chassis' ends set the footprint
    long = robots.parse_robot("pioneer", {"kind": "generated_wheeled", "length": 0.3, "wheelbase": 0.4})
    reach = 0.2 + long.body.wheel_radius
    assert long.body.footprint.ahead == pytest.approx(reach)
    assert measure_footprint(long.body).ahead == pytest.approx(reach, abs=0.01)
    # without the keys the URDF is the one the wheels at the chassis' ends always gave
    plain = robots.parse_robot("pioneer", {"kind": "generated_wheeled"}).body
    assert plain.axle_x == plain.length / 2 - plain.wheel_radius
    assert plain.chassis_width == plain.width - 2 * plain.wheel_width
    with pytest.raises(ConfigError, match="wheelbase: 0 must be > 0"):
        robots.parse_robot("pioneer", {"kind": "generated_wheeled", "wheelbase": 0})


def test_a_chassis_that_does_not_collide_stands_on_its_wheels_over_a_ridge():
    # a ridge 15 cm high, 8 cm wide, under the chassis' middle and clear of the wheels: the
    # chassis rests on it (0.075 m above its top), or, without its collision shape, passes
    # through and the robot stands on its wheels at its footprint's height
    ridge = flat(150)
    ridge[73:77, 70:80] = 0.15
    heights = {}
    for collides in (True, False):
        robot = robots.parse_robot("pioneer", {"kind": "generated_wheeled", "width": 0.6, "chassis_collides": collides})
        with World(ridge, RES, robot.body) as world:
            poses, status, reason = world.run(0.0, 0.0, 0.0, 1.0, replace(robot.controller, speed=0.0))
        assert status == "ok", reason
        heights[collides] = poses[-1, 3]
    assert heights[True] == pytest.approx(0.15 + 0.075, abs=0.01)
    assert heights[False] == pytest.approx(robot.body.footprint.height, abs=0.01)
    with pytest.raises(ConfigError, match="chassis_collides: 'no' must be true or false"):
        robots.parse_robot("pioneer", {"kind": "generated_wheeled", "chassis_collides": "no"})


def test_generated_wheels_collide_as_spheres_or_as_their_cylinders():
    entry = {"kind": "generated_wheeled", "wheel_diameter": 0.17, "wheel_width": 0.05}
    shapes = {}
    for collision in ("sphere", "cylinder"):
        robot = robots.parse_robot("pioneer", {**entry, "wheel_collision": collision})
        urdf = ElementTree.fromstring(robots.build_wheeled_urdf(robot.body))
        wheels = [link for link in urdf.iter("link") if link.get("name").endswith("_wheel_link")]
        assert len(wheels) == 4
        shapes[collision] = {next(iter(w.find("collision/geometry"))).tag for w in wheels}
        if collision == "cylinder":  # the wheel's own shape, on its axle
            cylinder = wheels[0].find("collision/geometry/cylinder")
            assert float(cylinder.get("radius")) == pytest.approx(0.085) and float(cylinder.get("length")) == 0.05
            assert wheels[0].find("collision/origin").get("xyz") == "0 0 0"
        poses, status, reason = drive(robot, flat(), -1.0, 3.0)
        assert status == "ok", reason
        assert steady_speed(poses)[0] == pytest.approx(0.15, abs=0.02)
    assert shapes == {"sphere": {"sphere"}, "cylinder": {"cylinder"}}
    with pytest.raises(ConfigError, match="wheel_collision: 'box' is not one of sphere, cylinder"):
        robots.parse_robot("pioneer", {**entry, "wheel_collision": "box"})


def test_husky_with_wheels_loads_through_config_and_drives_forward():
    robot = robots.parse_robots({"robots": {"husky": copy.deepcopy(EXAMPLES["husky"])}})["husky"]
    assert robot.body.path.endswith("husky/husky.urdf")
    poses, status, reason = drive(robot, flat(), -1.5, 3.0)
    assert status == "ok", reason
    speed, _ = steady_speed(poses)
    # wheel radius measured from the wheels' collision cylinders (0.178 m)
    assert speed == pytest.approx(0.3, abs=0.03)


def test_husky_wheels_as_spheres_drive_as_its_cylinders_do():
    # pybullet's cylinder-heightfield contact is slow: wheel_collision sphere keeps the rolling
    spec = {**copy.deepcopy(EXAMPLES["husky"]), "wheel_collision": "sphere"}
    robot = robots.parse_robot("husky", spec)
    root = ElementTree.fromstring(robots.robot_urdf(robot.body))
    wheels = [link for link in root.iter("link") if link.get("name").endswith("_wheel_link")]
    assert len(wheels) == 4
    for link in wheels:
        (geometry,) = link.find("collision").iter("geometry")
        assert [g.tag for g in geometry] == ["sphere"] and float(geometry[0].get("radius")) == 0.17775
    assert root.find("link[@name='base_link']/collision/geometry/box") is not None  # the rest as it was
    poses, status, reason = drive(robot, flat(), -1.5, 3.0)
    assert status == "ok", reason
    speed, _ = steady_speed(poses)
    assert speed == pytest.approx(0.3, abs=0.03)
    assert poses[-1, 3] == pytest.approx(0.24, abs=0.01)  # the base's height on cylinders


def test_a1_trots_forward_through_config():
    robot = robots.parse_robot("a1", a1_trot())
    poses, status, reason = drive(robot, flat(), -1.5, 3.0)
    assert status == "ok", reason
    speed, per_second = steady_speed(poses)
    assert speed > 0.3
    assert np.all(per_second > 0.15)  # every second it moves on
    assert poses[-1, 3] > 0.15  # standing, not lying
    assert FLIPPED not in reason


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"kind": "hovercraft"}, "config key robots.r.kind: 'hovercraft' is not one of"),
        ({"kind": "generated_wheeled", "wheel_diameter": -1}, "config key robots.r.wheel_diameter: -1 must be"),
        ({"kind": "generated_wheeled", "wheels": 6}, "config key robots.r.wheels: unknown"),
        ({"kind": "generated_legged", "gait": {"hop": 1}}, "config key robots.r.gait.hop: unknown"),
        ({"kind": "urdf", "controller": {"type": "wheels"}}, "config key robots.r.urdf: required"),
        ({"kind": "urdf", "urdf": "nowhere.urdf", "controller": {}}, "config key robots.r.urdf: URDF 'nowhere.urdf'"),
        ({"kind": "urdf", "urdf": "a1/a1.urdf", "controller": {"type": "fly"}}, "robots.r.controller.type: one of"),
        (
            {"kind": "urdf", "urdf": "a1/a1.urdf", "controller": {"type": "wheels", "joints": {"a": 2}}},
            "robots.r.controller.joints.a: the sign must be 1 or -1",
        ),
        (
            {"kind": "urdf", "urdf": "a1/a1.urdf", "controller": {"type": "gait", "joints": {"a": {"shape": "saw"}}}},
            "robots.r.controller.joints.a.shape: 'saw' is not one of",
        ),
        ({"kind": "generated_legged", "threshold": 0}, "config key robots.r.threshold: 0 must be a number > 0"),
        (
            {**EXAMPLES["husky"], "wheel_collision": "box"},
            "config key robots.r.wheel_collision: 'box' is not one of file, sphere",
        ),
        ({**EXAMPLES["a1"], "wheel_collision": "sphere"}, "robots.r.wheel_collision: sphere needs a wheels controller"),
    ],
)
def test_bad_robot_configs_give_one_line(spec, message):
    with pytest.raises(ConfigError) as error:
        robots.parse_robot("r", spec)
    assert message in str(error.value)
    assert "\n" not in str(error.value)


def test_missing_sensor_link_or_joint_names_the_robot():
    spec = a1_trot()
    robot = robots.parse_robot("a1", {**spec, "sensor_link": "head"})
    with pytest.raises(ConfigError, match=r"^robot a1: no sensor link 'head' in .*a1.urdf \(links: trunk, "):
        World(flat(50), RES, robot.body)
    wheels = {"type": "wheels", "joints": {"FR_wheel": 1}}
    robot = robots.parse_robot("a1", {**spec, "controller": wheels})
    with World(flat(50), RES, robot.body) as world, pytest.raises(ConfigError, match="^robot a1: no wheel joint 'FR"):
        world.run(0.0, 0.0, 0.0, 0.1, robot.controller)


def test_default_threshold_is_krocks_share_of_the_advancement():
    krock = robots.parse_robot("krock", {"kind": "generated_legged"})
    pioneer = robots.parse_robot("pioneer", {"kind": "generated_wheeled"})
    assert robots.default_threshold(krock, 0.9, 0.20) == 0.20
    assert robots.default_threshold(pioneer, 0.30, 0.20) == pytest.approx(0.20 * 0.30 / 0.625)
    own = robots.parse_robot("pioneer", {"kind": "generated_wheeled", "threshold": 0.1})
    assert robots.default_threshold(own, 0.30, 0.20) == 0.1


def test_calibration_of_the_wheeled_robot_sets_its_patch_and_threshold():
    robot = robots.parse_robot("pioneer", {"kind": "generated_wheeled"})
    result = calibrate(robot.body, robot.controller, Physics(), 2, 3.5, 2.0, RES, 6.0)
    assert result["robot"] == "pioneer" and result["failed_runs"] == 0
    assert result["speed"] == pytest.approx(0.15, abs=0.01)
    assert result["advancement_mean"] == pytest.approx(0.30, abs=0.02)
    assert result["advancement_std"] < 0.01  # a wheeled robot advances evenly
    assert result["footprint"] == pytest.approx(robot.body.footprint.to_dict())
    assert result["patch"]["behind"] == pytest.approx(0.254)
    assert result["patch"]["ahead"] == pytest.approx(0.254 + result["advancement_mean"])
    assert robots.default_threshold(robot, result["advancement_mean"], 0.20) == pytest.approx(0.096, abs=0.005)


def test_a_patch_shift_past_the_footprint_fails_calibration_in_one_line_naming_the_key():
    robot = robots.parse_robot("pioneer", {"kind": "generated_wheeled"})
    with pytest.raises(ConfigError, match=r"^calibration\.patch_shift, robot pioneer: a patch shifted 0\.3 m forward"):
        calibrate(robot.body, robot.controller, Physics(), 1, 3.5, 2.0, RES, 4.0, patch_shift=0.3)


def test_a_robot_that_does_not_move_fails_calibration_in_one_line():
    robot = robots.parse_robot("stuck", {"kind": "generated_wheeled", "speed": 0.0})
    with pytest.raises(ConfigError, match=r"^robot stuck: does not move forward on flat ground in calibration \("):
        calibrate(robot.body, robot.controller, Physics(), 1, 3.5, 2.0, RES, 4.0)


def test_config_validation_reads_both_keys_and_names_a_bad_robot():
    from pathlib import Path

    from traversability.config import load_yaml, validate_config

    root = Path(__file__).resolve().parents[1]
    schema = root / "schemas" / "config.schema.yaml"
    tiny = load_yaml(root / "configs" / "tiny.yaml")  # the old single robot: key
    assert list(validate_config(tiny, schema)["robots"]) == ["krock"]
    default = validate_config(load_yaml(root / "config.yaml"), schema)
    assert default["robots"]["krock"]["kind"] == "generated_legged"
    two = {**load_yaml(root / "configs" / "tiny.yaml"), "robots": {"krock": {}, "p3at": {"kind": "generated_wheeled"}}}
    del two["robot"]
    assert list(validate_config(two, schema)["robots"]) == ["krock", "p3at"]
    bad = {**two, "robots": {"p3at": {"kind": "generated_wheeled", "wheel_diameter": "big"}}}
    with pytest.raises(ConfigError, match=r"^config key robots.p3at.wheel_diameter: 'big' is not a number$"):
        validate_config(bad, schema)
    bad = {**two, "robots": {"p3at": {"kind": "tank"}}}
    with pytest.raises(ConfigError, match=r"^config key robots.p3at.kind: 'tank' is not one of"):
        validate_config(bad, schema)


def test_the_wheeled_robots_card_sweep_and_picture():
    robot = robots.parse_robot("pioneer", {"kind": "generated_wheeled"})
    sweep = climb_sweep(robot.body, robot.controller, [0.05, 0.15], 0.15)
    assert sweep["highest_step"] == 0.05 and sweep["lowest_wall"] == 0.15
    assert [row["climbed"] for row in sweep["steps"]] == [True, False]
    # the real-time factor is measured (benchmarks/robots.py), not asserted: it fell to 6.9 here under load
    assert sweep["sim_seconds"] > 0 and sweep["cpu_seconds"] > 0
    picture = render_robot(robot.body, robot.controller, size=96)
    assert picture.shape == (96, 96, 3) and picture.dtype == np.uint8
    # the robot stands in the middle of the picture: its centre differs from the sky in a corner
    assert np.abs(picture[48, 48].astype(int) - picture[2, 2].astype(int)).sum() > 30


def test_a_urdf_robots_mass_scales_every_link_and_keeps_its_balance():
    import pybullet

    spec = {**copy.deepcopy(EXAMPLES["husky"]), "mass": 100.0}
    robot = robots.parse_robot("husky", spec)
    original = robots.urdf_mass(robots.robot_urdf(robots.parse_robot("husky", copy.deepcopy(EXAMPLES["husky"])).body))
    assert 40 < original < 60  # pybullet_data's Husky: 50 kg, links without an inertial at 1 kg each
    text = robots.robot_urdf(robot.body)
    assert robots.urdf_mass(text) == pytest.approx(100.0)
    with World(flat(), RES, robot.body) as world:
        world.reset_robot(0.0, 0.0, 0.0)
        links = range(-1, pybullet.getNumJoints(world.body, physicsClientId=world.client))
        infos = [pybullet.getDynamicsInfo(world.body, j, physicsClientId=world.client) for j in links]
    assert sum(info[0] for info in infos) == pytest.approx(100.0, rel=1e-6)
    root = ElementTree.fromstring(robots.robot_urdf(robots.parse_robot("husky", copy.deepcopy(EXAMPLES["husky"])).body))
    base = root.find("link[@name='base_link']/inertial")
    scaled = ElementTree.fromstring(text).find("link[@name='base_link']/inertial")
    factor = 100.0 / original
    assert float(scaled.find("mass").get("value")) == pytest.approx(float(base.find("mass").get("value")) * factor)
    assert float(scaled.find("inertia").get("izz")) == pytest.approx(float(base.find("inertia").get("izz")) * factor)
    assert scaled.find("origin").get("xyz") == base.find("origin").get("xyz")  # the centre of mass stays
    with pytest.raises(ConfigError, match=r"config key robots\.husky\.mass: -1 must be a number of kg > 0"):
        robots.parse_robot("husky", {**copy.deepcopy(EXAMPLES["husky"]), "mass": -1})


def test_generated_wheels_soft_contact_is_a_spring_the_robot_sinks_into():
    # Gazebo's <kp>/<kd> as pybullet's contactStiffness/contactDamping: at rest on four points,
    # each wheel's spring carries a quarter of the weight, and the robot sits mg / 4k lower
    entry = {"kind": "generated_wheeled", "mass": 12.0, "speed": 0.0}
    heights = {}
    for name, soft in (("rigid", {}), ("soft", {"contact_stiffness": 1.0e4, "contact_damping": 400.0})):
        robot = robots.parse_robot("pioneer", {**entry, **soft})
        contacts = ElementTree.fromstring(robots.build_wheeled_urdf(robot.body)).findall("link/contact")
        assert len(contacts) == 4 and {c.find("stiffness") is not None for c in contacts} == {bool(soft)}
        poses, status, reason = drive(robot, flat(), 0.0, 2.0)
        assert status == "ok", reason
        heights[name] = float(np.median(poses[poses[:, 0] > 1.0, 3]))
    sink = heights["rigid"] - heights["soft"]
    assert sink == pytest.approx(12.0 * 9.81 / 4 / 1.0e4, rel=0.3), heights
    with pytest.raises(ConfigError, match="contact_damping: required with contact_stiffness"):
        robots.parse_robot("pioneer", {**entry, "contact_stiffness": 1.0e6})
    with pytest.raises(ConfigError, match="contact_stiffness: 0.0 must be > 0"):
        robots.parse_robot("pioneer", {**entry, "contact_stiffness": 0.0, "contact_damping": 1.0})
