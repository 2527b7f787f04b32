"""Recorded runs in: CSV, Parquet, ROS 1 and ROS 2 bags read to the same poses; bad logs end
with one line naming the file and the row; Chavez-Garcia et al.'s label and the failures."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from traversability import reference_runs as rr
from traversability.errors import ConfigError, InputError

REFERENCE = Path(__file__).resolve().parents[2] / "shared" / "reference-runs" / "chavez-garcia-pioneer"
EXTENT = (-5.0, 5.0, -5.0, 5.0)


def straight_run(rows=200, rate=50.0, speed=0.08, yaw=0.3, run=0):
    """A run driving straight at ``speed`` m/s along ``yaw``, poses at ``rate`` Hz."""
    t = np.arange(rows) / rate
    return pd.DataFrame(
        {
            "run": run,
            "t": t,
            "x": -1.0 + speed * t * np.cos(yaw),
            "y": 0.5 + speed * t * np.sin(yaw),
            "z": 0.1,
            "roll": 0.0,
            "pitch": 0.05,
            "yaw": yaw,
        }
    )


def write_bag(path, frame, version, msgtype="nav_msgs/msg/Odometry", topic="/odom"):
    """``frame``'s poses as a ROS 1 (version 1) or ROS 2 (version 2) bag on ``topic``."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC if version == 1 else Stores.ROS2_HUMBLE)
    types = store.types
    Time, Header = types["builtin_interfaces/msg/Time"], types["std_msgs/msg/Header"]
    Point, Quaternion, Pose = (
        types["geometry_msgs/msg/Point"],
        types["geometry_msgs/msg/Quaternion"],
        types["geometry_msgs/msg/Pose"],
    )
    if version == 1:
        from rosbags.rosbag1 import Writer

        writer, serialize = Writer(path), store.serialize_ros1
    else:
        from rosbags.rosbag2 import Writer

        writer, serialize = Writer(path, version=8), store.serialize_cdr
    with writer:
        connection = writer.add_connection(topic, msgtype, typestore=store)
        for row in frame.itertuples():
            stamp = 1_700_000_000.0 + row.t
            cy, sy = np.cos(row.yaw / 2), np.sin(row.yaw / 2)
            pose = Pose(Point(row.x, row.y, row.z), Quaternion(0.0, 0.0, sy, cy))
            header_args = (Time(int(stamp), int(round((stamp % 1) * 1e9))), "map")
            header = Header(0, *header_args) if version == 1 else Header(*header_args)
            if msgtype == "nav_msgs/msg/Odometry":
                covariance = types["geometry_msgs/msg/PoseWithCovariance"](pose, np.zeros(36))
                twist = types["geometry_msgs/msg/TwistWithCovariance"](
                    types["geometry_msgs/msg/Twist"](
                        types["geometry_msgs/msg/Vector3"](0.0, 0.0, 0.0),
                        types["geometry_msgs/msg/Vector3"](0.0, 0.0, 0.0),
                    ),
                    np.zeros(36),
                )
                message = types[msgtype](header, "base_link", covariance, twist)
            else:
                message = types[msgtype](header, pose)
            writer.write(connection, int(stamp * 1e9), serialize(message, msgtype))


def test_csv_parquet_and_bags_read_to_the_same_poses(tmp_path):
    run = straight_run(rows=60).assign(pitch=0.0)
    run[list(rr.COLUMNS)].to_csv(tmp_path / "run.csv", index=False)
    run.to_parquet(tmp_path / "run.parquet")
    write_bag(tmp_path / "run.bag", run, 1)
    write_bag(tmp_path / "run2", run, 2, msgtype="geometry_msgs/msg/PoseStamped", topic="/pose")
    for name in ("run.csv", "run.parquet", "run.bag", "run2"):
        poses = rr.read_runs(tmp_path / name, EXTENT)
        assert list(poses.columns) == list(rr.COLUMNS)
        np.testing.assert_allclose(poses[["t", "x", "y", "z", "yaw"]], run[["t", "x", "y", "z", "yaw"]], atol=1e-6)
        np.testing.assert_allclose(poses[["roll", "pitch"]], 0.0, atol=1e-9)


def test_several_files_of_a_map_number_their_runs_in_order(tmp_path):
    pd.concat([straight_run(run=7), straight_run(run=3)]).to_csv(tmp_path / "a.csv", index=False)
    straight_run(run=7).to_parquet(tmp_path / "b.parquet")
    poses = rr.read_runs([tmp_path / "a.csv", tmp_path / "b.parquet"], EXTENT)
    assert list(dict.fromkeys(poses["run"])) == [0, 1, 2]


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda f: f.rename(columns={"pitch": "pich"}), r"a\.csv: unknown column 'pich'"),
        (lambda f: f.drop(columns="yaw"), r"a\.csv: column 'yaw' missing"),
        (lambda f: f.assign(t=np.where(f.index == 40, 0.1, f.t)), r"a\.csv: line 42: t = 0\.1 s goes back in time"),
        (lambda f: f.assign(x=np.where(f.index == 9, 6.0, f.x)), r"a\.csv: line 11: pose \(6, .*\) m is off the map"),
        (lambda f: f.assign(z=np.where(f.index == 5, "high", f.z)), r"a\.csv: line 7: z = 'high' is not a finite"),
    ],
)
def test_a_bad_log_ends_with_one_line_naming_the_file_and_row(tmp_path, edit, message):
    edit(straight_run()).to_csv(tmp_path / "a.csv", index=False)
    with pytest.raises(InputError, match=message) as error:
        rr.read_runs(tmp_path / "a.csv", EXTENT)
    assert "\n" not in str(error.value)


def test_a_bag_without_the_topic_names_the_bag_and_its_pose_topics(tmp_path):
    write_bag(tmp_path / "run.bag", straight_run(rows=5), 1)
    with pytest.raises(InputError, match=r"run\.bag: topic '/gps' not in the bag \(pose topics: /odom\)"):
        rr.read_poses(tmp_path / "run.bag", topic="/gps")
    frame = straight_run(rows=30).assign(x=lambda f: np.where(f.index == 20, 9.0, f.x))
    write_bag(tmp_path / "off", frame, 2)
    with pytest.raises(InputError, match=r"off: message of /odom 20: pose \(9, .*\) m is off the map"):
        rr.read_runs(tmp_path / "off", EXTENT)


def test_the_label_is_the_advancement_over_75_rows_on_the_heading():
    # 0.08 m/s at 50 Hz: 75 rows are 1.5 s, 0.12 m ahead; a run at 100 Hz covers half of it
    fast = straight_run(rows=1000, rate=50.0)
    slow = straight_run(rows=2000, rate=100.0, run=1)
    labelled = rr.advancements(pd.concat([fast, slow]), rr.LabelRule())
    by_run = labelled.groupby("run")["advancement"]
    np.testing.assert_allclose(by_run.median(), [0.12, 0.06], rtol=1e-6)
    assert labelled["t"].between(2.0, 18.0).all()
    assert labelled.groupby("run")["traversable"].mean().tolist() == [1.0, 0.0]
    # in seconds, both runs advance the same
    seconds = rr.advancements(pd.concat([fast, slow]), rr.LabelRule(window_seconds=1.5))
    np.testing.assert_allclose(seconds.groupby("run")["advancement"].median(), [0.12, 0.12], atol=1e-3)
    # tilted rows are not labelled; moving backwards is negative advancement
    tilted = fast.assign(roll=np.where(fast.t > 10, 2.5, 0.0))
    assert rr.advancements(tilted)["t"].max() <= 10.0
    backwards = fast.assign(yaw=fast.yaw + np.pi)
    assert (rr.advancements(backwards)["advancement"] < 0).all()
    # the heading's turn over the window: none when straight, 75 rows of 0.002 rad when turning,
    # wrapped (a turn through +-pi is a small one)
    assert labelled["heading_change"].max() == 0.0
    turning = fast.assign(yaw=np.pi - 0.05 + 0.002 * np.arange(len(fast)))
    np.testing.assert_allclose(rr.advancements(turning)["heading_change"], 0.15, atol=1e-9)
    assert rr.map_summary(turning)["heading_change_quartiles"] == pytest.approx([0.15] * 3)


def test_failures_stall_and_flip_rates():
    moving = straight_run(rows=1000)
    stuck = straight_run(rows=1000, run=1).assign(x=lambda f: np.minimum(f.x, -0.5), y=0.5)
    flipped = straight_run(rows=1000, run=2).assign(roll=lambda f: np.where(f.t > 5, 1.4, 0.0))
    summary = rr.map_summary(pd.concat([moving, stuck, flipped]))
    assert summary["runs"] == 3
    assert summary["stall_rate"] == pytest.approx(1 / 3)
    assert summary["flip_rate"] == pytest.approx(1 / 3)


def test_label_rule_config_errors_name_the_key():
    assert rr.label_rule({"threshold": 0.12}).threshold == 0.12
    with pytest.raises(ConfigError, match="config key label.thresold: unknown"):
        rr.label_rule({"thresold": 0.1})
    with pytest.raises(ConfigError, match="config key label.window_rows: 7.5 must be a whole number"):
        rr.label_rule({"window_rows": 7.5})


@pytest.mark.skipif(not REFERENCE.is_dir(), reason="the reference runs of ../shared are not here")
def test_the_reference_shares_of_chavez_garcia_et_al():
    shares = {"bumps1": 0.56, "holes2": 0.71, "rails2": 0.54, "slope_rocks2": 0.55, "steps2": 0.64}
    for name, share in shares.items():
        poses = rr.read_runs(REFERENCE / "runs" / f"{name}.parquet", EXTENT)
        assert rr.map_summary(poses)["share"] == pytest.approx(share, abs=0.005)


def test_a_log_whose_rows_follow_another_clock_is_pointed_at_row_period():
    rows = 600
    steady = pd.DataFrame({"run": 0, "t": np.arange(rows) * 0.02, "x": 0.003 * np.arange(rows), "y": 0.0})
    assert rr.clock_hint(steady) is None
    # stamps 0.01 to 0.04 s apart, at random, while the robot moves 0.0015 m a row
    gaps = np.random.default_rng(0).choice([0.01, 0.02, 0.03, 0.04], rows)
    stamped = steady.assign(t=np.cumsum(gaps), x=0.0015 * np.arange(rows))
    assert "row_period" in rr.clock_hint(stamped)
    # a log stamped by the robot's clock, however irregular: steps follow the stamps
    irregular = stamped.assign(x=0.075 * stamped["t"])
    assert rr.clock_hint(irregular) is None


def test_the_clock_of_a_log_is_its_stamps_or_its_rows():
    frame = pd.DataFrame({"run": [0, 0, 0, 1, 1], "t": [5.0, 5.03, 5.04, 1.0, 1.02]})
    np.testing.assert_allclose(rr.with_clock(frame, None)["clock"], [0, 0.03, 0.04, 0, 0.02])
    np.testing.assert_allclose(rr.with_clock(frame, 0.01)["clock"], [0, 0.01, 0.02, 0, 0.01])


@pytest.mark.skipif(not REFERENCE.is_dir(), reason="the reference runs of ../shared are not here")
def test_chavez_garcia_et_al_log_a_row_every_hundredth_of_their_robots_second():
    """Why configs/pioneer_fit*.yaml give row_period 0.01: their robot, commanded 0.15 m/s,
    moves 0.0015 m a row on open ground however far apart the rows' stamps are (0 to 0.05 s):
    the rows are regular in the simulation's time, the stamps are another clock's."""
    poses = rr.read_runs(REFERENCE / "runs" / "steps2.parquet", EXTENT)
    step = np.hypot(poses.groupby("run")["x"].diff(), poses.groupby("run")["y"].diff())
    dt = poses.groupby("run")["t"].diff()
    moving = step.between(0.0005, 0.003)  # open ground: no drop, no stall
    by_gap = step[moving].groupby(dt[moving].round(2)).median()
    gaps = by_gap[[0.0, 0.01, 0.02, 0.03, 0.04]]
    np.testing.assert_allclose(gaps, 0.0015, atol=0.0001)


# -- poses in a CRS, on a map read from a GeoTIFF -----------------------------------------------

UTM = "EPSG:32632"  # 47 deg N, 2.7 deg east of zone 32's central meridian: 2 deg of grid convergence
WEST, NORTH, RES = 700_000.0, 5_210_000.0, 0.02


def georeferenced_map(path, shape=(250, 250)):
    """A 5 x 5 m map archive at 2 cm whose grid lies in UTM zone 32 (as a GeoTIFF file map's)."""
    from rasterio.crs import CRS

    from traversability.io import save_heightmap
    from traversability.raster import Georeference

    georeference = Georeference((RES, 0.0, WEST, 0.0, -RES, NORTH), CRS.from_user_input(UTM).to_wkt())
    save_heightmap(path, np.zeros(shape, np.float32), RES, georeference=georeference)
    return path


def test_poses_in_the_maps_crs_or_in_longitude_and_latitude_reach_the_world_frame(tmp_path):
    import rasterio.warp

    from traversability.fit import reference_job

    heightmap = georeferenced_map(tmp_path / "map.npz")
    world = straight_run(rows=120, yaw=0.7)
    centre_x, centre_y = WEST + 2.5, NORTH - 2.5  # the map's centre in UTM
    utm = world.assign(x=world.x + centre_x, y=world.y + centre_y)
    utm.to_csv(tmp_path / "utm.csv", index=False)
    # the same run logged by a GNSS receiver: longitude, latitude and an ENU yaw (from true east)
    lon, lat = (np.asarray(v) for v in rasterio.warp.transform(UTM, "EPSG:4326", utm.x, utm.y))
    east = np.diff(lon) * np.cos(np.radians(lat[:-1])) * 6_371_000 * np.pi / 180
    north = np.diff(lat) * 6_371_000 * np.pi / 180
    enu_yaw = float(np.median(np.arctan2(north, east)))
    assert 0.02 < world.yaw.iloc[0] - enu_yaw < 0.05  # the grid convergence the conversion must undo
    utm.assign(x=lon, y=lat, yaw=enu_yaw).to_csv(tmp_path / "gnss.csv", index=False)
    for name, crs in (("utm.csv", "map"), ("gnss.csv", "EPSG:4326")):
        reference_job([tmp_path / name], None, heightmap, tmp_path / f"{name}.parquet", crs)
        poses = pd.read_parquet(tmp_path / f"{name}.parquet")
        np.testing.assert_allclose(poses[["x", "y"]], world[["x", "y"]], atol=2e-3)
        np.testing.assert_allclose(poses["yaw"], world["yaw"], atol=2e-3)
        np.testing.assert_allclose(poses[["t", "z", "pitch"]], world[["t", "z", "pitch"]])
    # a pose off the map names the file, the line and the pose as the log holds it
    utm.assign(x=np.where(utm.index == 30, centre_x + 3.0, utm.x)).to_csv(tmp_path / "off.csv", index=False)
    with pytest.raises(
        InputError,
        match=r"off\.csv: line 32: pose \(700005\.5, 5209998\.\d+\) in the map's CRS, pose \(3, .*\) m on the map, is off the map",
    ):
        reference_job([tmp_path / "off.csv"], None, heightmap, tmp_path / "off.parquet", "map")
    with pytest.raises(InputError, match=r"utm\.csv: crs 'EPSG:99999' is not a CRS"):
        reference_job([tmp_path / "utm.csv"], None, heightmap, tmp_path / "bad.parquet", "EPSG:99999")


def test_poses_in_a_crs_need_a_georeferenced_file_map(tmp_path):
    from traversability.fit import check_reference_runs, reference_job
    from traversability.io import save_heightmap

    save_heightmap(tmp_path / "plain.npz", np.zeros((250, 250), np.float32), RES)
    straight_run().to_csv(tmp_path / "a.csv", index=False)
    with pytest.raises(InputError, match=r"a\.csv: poses in a CRS \(map\) on a map without a georeference"):
        reference_job([tmp_path / "a.csv"], None, tmp_path / "plain.npz", tmp_path / "a.parquet", "map")
    config = {
        "robots": {"pioneer": {"kind": "generated_wheeled"}},
        "maps": {"bumps1": {"kind": "bumps"}},
        "reference_runs": {
            "pioneer": {
                "runs": {"bumps1": {"poses": "a.csv", "crs": "map"}},
                "fit": {"maps": ["bumps1"], "parameters": {"speed": {"range": [0.05, 0.2]}}},
            }
        },
    }
    with pytest.raises(ConfigError, match="reference_runs.pioneer.runs.bumps1.crs: map bumps1 is of kind 'bumps'"):
        check_reference_runs(config)
