"""Repeatability of labels: sampling poses of the splits, walks again in pybullet (under way and fresh),
the summary."""

import numpy as np
import pandas as pd
import pytest

from traversability import repeat_walks, repeatability
from traversability.errors import InputError
from traversability.io import save_heightmap, write_parquet
from traversability.krock import GaitSpec, RobotSpec
from traversability.patches import PatchGeometry
from traversability.robustness import crafted_wall
from traversability.simulation import World, flat_start_offset, spawn_pose

nan = np.nan
THRESHOLD = 0.2


def maps(folder):
    """The heightmap files of ``folder``: the declared maps a rule would pass."""
    return sorted(folder.glob("*.npz"))


def _split(map_name, runs, label):
    return pd.DataFrame(
        {
            "map": map_name,
            "texture": "none",
            "spawn": "random",
            "run": runs,
            "t": 1.0,
            "advancement": np.where(label, 0.5, 0.0),
            "label": label,
        }
    )


def test_sample_poses_takes_at_most_n_per_split_and_map_with_their_positions(tmp_path):
    for name in ("a", "b"):
        parsed = pd.DataFrame(
            {"run": np.arange(10), "t": 1.0, "x": np.arange(10) * 0.1, "y": 0.5, "yaw": 0.25, "z": 0.0}
        )
        write_parquet(parsed, tmp_path / f"{name}-none-random.parquet")
    splits = {
        "val": pd.concat([_split("a", np.arange(10), np.arange(10) % 2), _split("b", np.arange(3), [1, 1, 0])]),
        "test": _split("b", np.arange(10), np.ones(10, int)),
    }
    parsed = sorted(tmp_path.glob("*.parquet"))
    poses = repeat_walks.sample_poses(splits, parsed, 4, seed=3)
    counts = poses.groupby(["split", "map"]).size().to_dict()
    assert counts == {("test", "b"): 4, ("val", "a"): 4, ("val", "b"): 3}
    assert np.allclose(poses["x"], poses["run"] * 0.1)  # joined on (run, t) to its own trajectory
    assert poses["seed"].nunique() == len(poses)
    again = repeat_walks.sample_poses(splits, parsed, 4, seed=3)
    pd.testing.assert_frame_equal(poses, again)  # the seed decides the sample
    per_split = repeat_walks.sample_poses(splits, parsed, {"val": 2, "test": 5}, seed=3)
    assert per_split.groupby(["split", "map"]).size().to_dict() == {("test", "b"): 5, ("val", "a"): 2, ("val", "b"): 2}


def test_a_job_walks_only_its_maps_and_the_gathered_table_keeps_the_jobs_order(tmp_path):
    # rule repeat_val keeps the train maps' validation runs: a val split of other maps gives
    # no pose to walk, and no row
    parsed = pd.DataFrame({"run": np.arange(4), "t": 1.0, "x": 0.0, "y": 0.0, "yaw": 0.0})
    write_parquet(parsed, tmp_path / "a-none-random.parquet")
    labels = _split("a", np.arange(4), [1, 0, 1, 0])
    kept = repeat_walks.walk_split(
        [labels], "val", [tmp_path / "a-none-random.parquet"], None, [], {"gait": {}}, {}, None,
        poses=3, seed=1, starts=["fresh"], keep_maps=["b"], dt=2.0, repeats=2,
    )  # fmt: skip
    assert kept.empty and {"split", "map", "repeats", "start"} <= set(kept.columns)
    first, second = (pd.DataFrame({"map": [m], "repeats": [[0.5, 0.4]]}) for m in ("a", "b"))
    gathered = repeatability.gather([kept, second, first])
    assert gathered["map"].tolist() == ["b", "a"]
    assert repeatability.gather([kept]).empty
    with pytest.raises(ValueError, match="at least one"):
        repeatability.gather([])


def test_sample_poses_joins_the_spawn_of_each_poses_run_and_names_a_missing_run_table(tmp_path):
    parsed = pd.DataFrame({"run": np.arange(3), "t": 1.0, "x": 0.0, "y": 0.0, "yaw": 0.0})
    write_parquet(parsed, tmp_path / "a-none-random.parquet")
    split = {"val": _split("a", np.arange(3), [1, 0, 1])}
    parsed = [tmp_path / "a-none-random.parquet"]
    with pytest.raises(InputError, match="a-none-random.runs.parquet"):
        repeat_walks.sample_poses(split, parsed, 3, runs=[])
    runs = pd.DataFrame(
        {"run": np.arange(3), "spawn_x": [0.0, 1.0, 2.0], "spawn_y": -1.0, "spawn_yaw": 0.5, "status": "ok"}
    )
    write_parquet(runs, tmp_path / "a-none-random.runs.parquet")
    poses = repeat_walks.sample_poses(split, parsed, 3, runs=[tmp_path / "a-none-random.runs.parquet"])
    assert np.allclose(poses["spawn_x"], poses["run"].astype(float)) and (poses["spawn_yaw"] == 0.5).all()
    with pytest.raises(ValueError, match="spawn_x"):  # under way needs the spawns
        repeat_walks.walk_again(poses.drop(columns="spawn_x"), [], {}, {}, None, 2.0, repeats=2, start="under_way")


def test_sample_poses_names_a_trajectory_file_missing_from_its_inputs(tmp_path):
    other = pd.DataFrame({"run": [0], "t": 1.0, "x": 0.0, "y": 0.0, "yaw": 0.0})
    write_parquet(other, tmp_path / "b-none-random.parquet")  # another tuple's: not the one wanted
    with pytest.raises(InputError, match="a-none-random.parquet"):
        repeat_walks.sample_poses({"val": _split("a", [0], [1])}, [tmp_path / "b-none-random.parquet"], 4)


def test_walks_need_their_maps_among_the_inputs(tmp_path):
    poses = pd.DataFrame({"split": "val", "map": ["a"], "texture": "none", "x": 0.0, "y": 0.0, "yaw": 0.0, "seed": 1})
    with pytest.raises(InputError, match="a-none.npz: heightmap not among the inputs"):
        repeat_walks.walk_again(poses, [tmp_path / "b-none.npz"], {}, {}, None, 2.0, repeats=2)


def test_summary_scores_agreement_and_ceiling_per_split_and_map():
    table = pd.DataFrame(
        {
            "split": ["val"] * 4 + ["test"] * 2,
            "map": ["a", "a", "b", "b", "c", "c"],
            "texture": "none",
            "label": [1, 0, 1, 0, 1, 0],
            "probability": [0.9, 0.1, 0.2, 0.8, 0.6, 0.4],
            # val/a repeats perfectly; val/b flips a coin between walks; test/c loses a walk
            "repeats": [[0.5, 0.6], [0.0, 0.1], [0.5, 0.0], [0.1, 0.4], [0.5, nan], [0.0, 0.05]],
        }
    )
    summary = repeatability.summarize(table, THRESHOLD)
    maps = {(r["split"], r["map"]): r for r in summary["maps"]}
    assert maps["val", "a"]["agreement"] == 1.0 and maps["val", "a"]["ceiling_auc"] == 1.0
    assert maps["val", "b"]["agreement"] == 0.0
    assert maps["val", "a"]["model_auc"] == 1.0 and maps["val", "b"]["model_auc"] == 0.0
    assert maps["test", "c"]["walks"] == 3
    splits = {r["split"]: r for r in summary["splits"]}
    assert splits["val"]["agreement"] == 0.5 and splits["val"]["poses"] == 4
    assert splits["val"]["spread_m"] == pytest.approx(np.mean([0.05, 0.05, 0.25, 0.15]))


@pytest.fixture(scope="module")
def walked(tmp_path_factory):
    """Two fresh walks from each of two poses on flat ground and on a map with a tall wall
    just ahead: the simulator must let the robot go on one and stop it on the other."""
    folder = tmp_path_factory.mktemp("maps")
    geometry = PatchGeometry(0.71, 0.765, 0.02)
    wall, resolution, (x, y, yaw) = crafted_wall(0.2, 0.3, geometry, ahead=1.6)
    save_heightmap(folder / "wall-none.npz", wall, resolution)
    save_heightmap(folder / "flat-none.npz", np.zeros_like(wall), resolution)
    poses = pd.DataFrame(
        {
            "split": "val",
            "map": ["flat", "flat", "wall", "wall"],
            "texture": "none",
            "x": x,
            "y": [y, y + 0.1] * 2,
            "yaw": yaw,
            "label": [1, 1, 0, 0],
            "probability": [0.8, 0.7, 0.3, 0.4],
            "seed": [1, 2, 3, 4],
        }
    )
    robot = {"gait": {}}
    one = repeat_walks.walk_again(poses, maps(folder), robot, {}, None, dt=2.0, repeats=2, jobs=1)
    two = repeat_walks.walk_again(poses, maps(folder), robot, {}, None, dt=2.0, repeats=2, jobs=2)
    return one, two


def test_fresh_walks_go_on_flat_ground_and_stop_at_a_wall(walked):
    one, _ = walked
    advancements = np.array(one["repeats"].tolist())
    assert advancements.shape == (4, 2) and np.isfinite(advancements).all()
    assert (advancements[:2] > 0.4).all()  # about 0.6 m in 2 s on flat ground
    assert (advancements[2:] < THRESHOLD).all()  # a 30 cm wall 20 cm ahead stops the robot
    summary = repeatability.summarize(one, THRESHOLD)["splits"][0]
    assert summary["agreement"] == 1.0 and summary["ceiling_auc"] == 1.0 and summary["model_auc"] == 1.0


def test_fresh_walks_do_not_depend_on_the_process_count(walked):
    one, two = walked
    assert np.array_equal(np.array(one["repeats"].tolist()), np.array(two["repeats"].tolist()))


def test_one_walk_per_pose_is_refused():
    with pytest.raises(ValueError, match="at least 2 walks"):
        repeat_walks.walk_again(pd.DataFrame(columns=["map", "texture"]), [], {}, {}, None, 2.0, repeats=1)


def test_the_report_section_shows_each_split_and_a_dash_where_a_score_is_undefined(walked):
    from traversability.report import repeatability_section

    one, _ = walked
    summary = repeatability.summarize(one.assign(jitter=0.01, yaw_jitter=0.02), THRESHOLD)
    assert summary["repeats"] == 2 and summary["jitter"] == 0.01
    html = "\n".join(repeatability_section(summary))
    assert "2 times" in html and "up to 1 cm and 0.02 rad" in html
    # walks, split, poses, traversable, agree, ceiling, its interval, dataset labels by the walks, model
    assert (
        "<td>fresh</td><td>validation</td><td>4</td><td>50</td><td>100</td><td>1.000</td><td>1.000–1.000</td>"
        "<td>1.000</td><td>1.000</td>"
    ) in html
    assert "<td>flat</td><td>none</td><td>2</td><td>100</td><td>100</td><td>–</td>" in html  # one class: no AUC
    assert "Fresh" in html and "Under way" not in html  # only the starts that ran are explained


def test_a_models_predictions_join_the_walks_by_pose():
    walked = pd.DataFrame(
        {
            "split": "val",
            "map": "a",
            "texture": "none",
            "spawn": "random",
            "run": [0, 1, 2],
            "t": [1.0, 1.0, 2.0],
            "probability": 0.0,
        }
    )
    predictions = pd.DataFrame(
        {
            "split": ["val", "val", "test"],
            "map": "a",
            "texture": "none",
            "spawn": "random",
            "run": [1, 2, 0],
            "t": [1.0, 2.0, 1.0],
            "probability": [0.3, 0.7, 0.9],
        }
    )
    joined = repeatability.with_predictions(walked, predictions)
    assert joined["run"].tolist() == [0, 1, 2]
    assert np.isnan(joined["probability"][0]) and joined["probability"][1:].tolist() == [0.3, 0.7]


def test_walks_survive_a_parquet_round_trip(walked, tmp_path):
    from traversability.io import read_parquet

    one, _ = walked
    failed = one.copy()
    failed.at[0, "repeats"] = [0.5, nan]  # a failed walk is stored as null, read as NaN
    write_parquet(failed, tmp_path / "repeats.parquet")
    back = read_parquet(tmp_path / "repeats.parquet")
    after, before = (repeatability.summarize(t, THRESHOLD) for t in (back, failed))
    for key in ("splits", "maps"):  # frames: NaN equals NaN there
        pd.testing.assert_frame_equal(pd.DataFrame(after[key]), pd.DataFrame(before[key]))
    assert after["splits"][0]["walks"] == 7


@pytest.fixture(scope="module")
def under_way(tmp_path_factory):
    """Runs that reach a pose 1 s after the gait starts, on flat ground and 20 cm before a
    30 cm wall, and two under-way walks from each pose, with one process and with two."""
    folder = tmp_path_factory.mktemp("maps")
    geometry = PatchGeometry(0.71, 0.765, 0.02)
    wall, resolution, pose = crafted_wall(0.2, 0.3, geometry, ahead=1.6)
    robot, gait = RobotSpec(), GaitSpec()
    spawn = spawn_pose(pose, flat_start_offset(robot, gait, drop_first=1.0, resolution=resolution))
    rows, recorded = [], {}
    for name, heights in (("flat", np.zeros_like(wall)), ("wall", wall)):
        save_heightmap(folder / f"{name}-none.npz", heights, resolution)
        with World(heights, resolution, robot) as world:
            recorded[name], status, _ = world.run(*spawn, 3.5, gait)
        assert status == "ok"
        for t in (1.0, 1.5):
            i = int(round(t * 50))
            rows.append(
                {
                    "split": "val",
                    "map": name,
                    "texture": "none",
                    "spawn": "random",
                    "run": 0,
                    "t": t,
                    "x": recorded[name][i, 1],
                    "y": recorded[name][i, 2],
                    "yaw": pose[2],
                    "label": int(name == "flat"),
                    "seed": len(rows) + 1,
                    "spawn_x": spawn[0],
                    "spawn_y": spawn[1],
                    "spawn_yaw": spawn[2],
                }
            )
    poses = pd.DataFrame(rows)
    # one process whose World walks both poses of a map, against two processes and a new
    # World per pose: pybullet's history must not matter
    one = repeat_walks.walk_again(
        poses, maps(folder), {"gait": {}}, {}, None, dt=2.0, repeats=2, jobs=1, start="under_way"
    )
    chunk, repeat_walks.CHUNK = repeat_walks.CHUNK, 1
    try:
        two = repeat_walks.walk_again(
            poses, maps(folder), {"gait": {}}, {}, None, dt=2.0, repeats=2, jobs=2, start="under_way"
        )
    finally:
        repeat_walks.CHUNK = chunk
    return one, two, recorded, folder, spawn, pose[2]


def test_a_branch_replays_its_run_exactly_to_the_pose(under_way):
    from traversability.io import load_heightmap

    *_, recorded, folder, spawn, yaw = under_way
    heights, resolution = load_heightmap(folder / "flat-none.npz")
    run = recorded["flat"]  # 50 Hz: row 75 is t = 1.5 s, row 175 t = 3.5 s
    with World(heights, resolution, RobotSpec()) as world:
        branch = world.branch(*spawn, GaitSpec(), at=1.5, dt=2.0, nudges=[(0, 0, 0), (0.01, -0.01, 0.02)])
    assert np.array_equal(branch["pose"], run[75])  # the replay is the run, step for step
    assert np.all(branch["advancements"] > 0.4)  # flat ground: about 0.6 m in 2 s
    recorded_advancement = (run[175, 1] - run[75, 1]) * np.cos(yaw) + (run[175, 2] - run[75, 2]) * np.sin(yaw)
    # restoring a saved state is not bit-exact in pybullet (contact caches), so the un-nudged
    # branch only comes close to the recorded walk
    assert branch["advancements"][0] == pytest.approx(recorded_advancement, abs=0.01)
    assert branch["reasons"] == ["", ""]


def test_a_replay_is_exact_for_a_run_recorded_after_others_and_after_other_branches():
    from traversability.simulation import simulate_runs

    heights = np.zeros((300, 300))
    spawns = pd.DataFrame({"x": [-1.0, -0.5], "y": [0.3, -0.4], "yaw": [0.2, -0.3]})
    poses, runs = simulate_runs(heights, 0.02, RobotSpec(), GaitSpec(), spawns, max_time=1.5)
    assert (runs["status"] == "ok").all()
    second = poses[poses["run"] == 1].to_numpy()[:, 1:]  # recorded after run 0 in the same World
    with World(heights, 0.02, RobotSpec()) as world:
        world.branch(
            *runs.loc[0, ["spawn_x", "spawn_y", "spawn_yaw"]], GaitSpec(), at=0.5, dt=0.5, nudges=[(0.01, 0, 0)]
        )
        branch = world.branch(
            *runs.loc[1, ["spawn_x", "spawn_y", "spawn_yaw"]], GaitSpec(), at=1.2, dt=0.2, nudges=[(0, 0, 0)]
        )
    assert np.array_equal(branch["pose"], second[60])


def test_one_replay_serves_every_pose_of_a_run_and_branches_as_a_replay_to_each_would():
    from traversability import terrain
    from traversability.simulation import simulate_runs

    heights = terrain.bumps((250, 250), 0.02, 3, height=0.2, feature_size=0.8)
    spawns = pd.DataFrame({"x": [-0.8], "y": [0.2], "yaw": [0.3]})
    poses, runs = simulate_runs(heights, 0.02, RobotSpec(), GaitSpec(), spawns, max_time=3.5)
    recorded = poses.to_numpy()[:, 1:]
    spawn = runs.loc[0, ["spawn_x", "spawn_y", "spawn_yaw"]]
    ats = [2.5, 1.0, 2.0]  # out of order: the replay goes to the latest and saves on the way
    rng = np.random.default_rng(0)
    nudges = [np.column_stack([rng.uniform(-0.01, 0.01, (2, 2)), rng.uniform(-0.02, 0.02, 2)]) for _ in ats]
    with World(heights, 0.02, RobotSpec()) as world:
        shared = world.branch_poses(*spawn, GaitSpec(), ats, 1.0, nudges)
        alone = [world.branch(*spawn, GaitSpec(), at, 1.0, n) for at, n in zip(ats, nudges)]
    for at, one, other in zip(ats, shared, alone):
        assert np.array_equal(one["pose"], recorded[int(round(at * 50))])  # each pose bit for bit
        # a state restored after the replay went on branches as one restored at once
        np.testing.assert_array_equal(one["advancements"], other["advancements"])
        assert one["reasons"] == other["reasons"]
    assert len({float(a) for one in shared for a in one["advancements"]}) == 6


def test_the_poses_of_a_run_walk_in_one_chunk_under_way():
    poses = pd.DataFrame(
        {
            "map": ["m"] * 7 + ["n"],
            "texture": ["none"] * 8,
            "spawn_x": [0.0, 1.0, 0.0, 2.0, 1.0, 0.0, 2.0, 0.0],
            "spawn_y": 0.0,
            "spawn_yaw": 0.0,
        }
    )
    chunk, repeat_walks.CHUNK = repeat_walks.CHUNK, 2
    try:
        under_way = repeat_walks._chunks(poses, "under_way")
        fresh = repeat_walks._chunks(poses, "fresh")
    finally:
        repeat_walks.CHUNK = chunk
    # runs of 3, 2 and 2 poses on map m: each run whole, whatever the chunk size
    assert [sorted(index) for _, index in under_way] == [[0, 2, 5], [1, 4], [3, 6], [7]]
    assert [index for _, index in fresh] == [[0, 1], [2, 3], [4, 5], [6], [7]]


def test_a_nudge_moves_and_turns_the_base_and_keeps_its_velocity():
    heights = np.zeros((200, 200))
    with World(heights, 0.02, RobotSpec()) as world:
        world.reset_robot(0.0, 0.0, 0.0)
        import pybullet

        pybullet.resetBaseVelocity(world.body, [0.3, 0.0, 0.05], [0.0, 0.0, 0.2], physicsClientId=world.client)
        (x, y, z), _ = world.pose()
        world.nudge(0.01, -0.02, np.pi / 2)
        (x2, y2, z2), orientation = world.pose()
        linear, angular = pybullet.getBaseVelocity(world.body, physicsClientId=world.client)
    assert (x2 - x, y2 - y, z2 - z) == pytest.approx((0.01, -0.02, 0.0), abs=1e-9)
    assert pybullet.getEulerFromQuaternion(orientation)[2] == pytest.approx(np.pi / 2)
    assert linear == pytest.approx((0.0, 0.3, 0.05), abs=1e-9)  # turned by 90 degrees with the base
    assert angular == pytest.approx((0.0, 0.0, 0.2), abs=1e-9)


def test_a_replay_that_misses_its_pose_gives_no_walks_and_says_why(under_way):
    one, _, _, folder, *_ = under_way
    shifted = (
        one.drop(columns=["repeats", "reasons", "replay_error_m", "start"]).iloc[:1].assign(x=lambda t: t["x"] + 0.01)
    )  # a pose 1 cm off its run
    walked = repeat_walks.walk_again(
        shifted, maps(folder), {"gait": {}}, {}, None, dt=2.0, repeats=2, start="under_way"
    )
    assert np.isnan(walked["repeats"].iloc[0]).all()
    assert walked["reasons"].iloc[0] == ["replay missed the pose by 10 mm"] * 2
    assert walked["replay_error_m"].iloc[0] == pytest.approx(0.01)


def test_under_way_walks_go_on_flat_ground_and_stop_at_a_wall(under_way):
    one, two, *_ = under_way
    advancements = np.array(one["repeats"].tolist())
    assert (one["start"] == "under_way").all()
    assert advancements.shape == (4, 2) and np.isfinite(advancements).all()
    assert (advancements[:2] > 0.4).all()
    assert (advancements[2:] < THRESHOLD).all()
    assert np.array_equal(advancements, np.array(two["repeats"].tolist()))  # whatever the processes and Worlds
    assert (one["replay_error_m"] == 0).all() and (two["replay_error_m"] == 0).all()
    assert all(reasons == ["", ""] for reasons in one["reasons"])
    summary = repeatability.summarize(one, THRESHOLD)["splits"][0]
    assert summary["start"] == "under_way" and summary["agreement"] == 1.0 and summary["label_auc"] == 1.0


def test_the_summary_keeps_starts_apart_and_the_report_explains_both(walked, under_way):
    from traversability.report import repeatability_section

    both = pd.concat([under_way[0], walked[0]], ignore_index=True)
    summary = repeatability.summarize(both, THRESHOLD)
    assert [(r["start"], r["split"], r["poses"]) for r in summary["splits"]] == [
        ("under_way", "val", 4),
        ("fresh", "val", 4),
    ]
    html = "\n".join(repeatability_section(summary))
    assert "Under way" in html and "Fresh" in html and "<td>under way</td><td>validation</td>" in html


def test_the_model_is_also_scored_on_every_patch_of_each_split_and_map():
    walked = pd.DataFrame(
        {"split": "val", "map": ["a", "a"], "texture": "none", "label": [1, 0], "repeats": [[0.5, 0.6], [0.0, 0.1]]}
    )
    summary = repeatability.summarize(walked, THRESHOLD)
    predictions = pd.DataFrame(
        {
            "split": ["val"] * 4 + ["test"] * 2,
            "map": ["a", "a", "b", "b", "c", "c"],
            "texture": "none",
            "label": [1, 0, 1, 0, 1, 0],
            "probability": [0.9, 0.1, 0.2, 0.8, 0.6, 0.4],
        }
    )
    scored = repeatability.with_model_scores(summary, predictions)
    assert scored["splits"][0]["model_auc_all"] == 0.75  # val: 3 of the 4 (positive, negative) pairs in order
    assert scored["maps"][0]["model_auc_all"] == 1.0  # val, a
    assert scored["splits"][0]["agreement"] == summary["splits"][0]["agreement"]  # the walks' scores kept
