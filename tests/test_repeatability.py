"""Repeatability of labels: sampling poses of the splits, fresh walks in pybullet, the summary."""

import numpy as np
import pandas as pd
import pytest

from traversability import repeatability
from traversability.errors import InputError
from traversability.io import save_heightmap, write_parquet
from traversability.patches import PatchGeometry
from traversability.robustness import wall_terrain

nan = np.nan
THRESHOLD = 0.2


def _split(map_name, runs, label):
    return pd.DataFrame({"map": map_name, "texture": "none", "spawn": "random", "run": runs, "t": 1.0,
                         "advancement": np.where(label, 0.5, 0.0), "label": label})


def test_sample_poses_takes_at_most_n_per_split_and_map_with_their_positions(tmp_path):
    for name in ("a", "b"):
        parsed = pd.DataFrame({"run": np.arange(10), "t": 1.0, "x": np.arange(10) * 0.1, "y": 0.5, "yaw": 0.25,
                               "z": 0.0})
        write_parquet(parsed, tmp_path / f"{name}-none-random.parquet")
    splits = {"val": pd.concat([_split("a", np.arange(10), np.arange(10) % 2), _split("b", np.arange(3), [1, 1, 0])]),
              "test": _split("b", np.arange(10), np.ones(10, int))}
    poses = repeatability.sample_poses(splits, tmp_path, 4, seed=3)
    counts = poses.groupby(["split", "map"]).size().to_dict()
    assert counts == {("test", "b"): 4, ("val", "a"): 4, ("val", "b"): 3}
    assert np.allclose(poses["x"], poses["run"] * 0.1)          # joined on (run, t) to its own trajectory
    assert poses["seed"].nunique() == len(poses)
    again = repeatability.sample_poses(splits, tmp_path, 4, seed=3)
    pd.testing.assert_frame_equal(poses, again)                  # the seed decides the sample
    per_split = repeatability.sample_poses(splits, tmp_path, {"val": 2, "test": 5}, seed=3)
    assert per_split.groupby(["split", "map"]).size().to_dict() == {("test", "b"): 5, ("val", "a"): 2, ("val", "b"): 2}


def test_sample_poses_names_a_missing_trajectory_file(tmp_path):
    with pytest.raises(InputError, match="a-none-random.parquet"):
        repeatability.sample_poses({"val": _split("a", [0], [1])}, tmp_path, 4)


def test_summary_scores_agreement_and_ceiling_per_split_and_map():
    table = pd.DataFrame({
        "split": ["val"] * 4 + ["test"] * 2, "map": ["a", "a", "b", "b", "c", "c"], "texture": "none",
        "label": [1, 0, 1, 0, 1, 0], "probability": [0.9, 0.1, 0.2, 0.8, 0.6, 0.4],
        # val/a repeats perfectly; val/b flips a coin between walks; test/c loses a walk
        "repeats": [[0.5, 0.6], [0.0, 0.1], [0.5, 0.0], [0.1, 0.4], [0.5, nan], [0.0, 0.05]]})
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
    wall, resolution, (x, y, yaw) = wall_terrain(0.2, 0.3, geometry, ahead=1.6)
    save_heightmap(folder / "wall-none.npz", wall, resolution)
    save_heightmap(folder / "flat-none.npz", np.zeros_like(wall), resolution)
    poses = pd.DataFrame({"split": "val", "map": ["flat", "flat", "wall", "wall"], "texture": "none",
                          "x": x, "y": [y, y + 0.1] * 2, "yaw": yaw, "label": [1, 1, 0, 0],
                          "probability": [0.8, 0.7, 0.3, 0.4], "seed": [1, 2, 3, 4]})
    robot = {"gait": {}}
    one = repeatability.walk_again(poses, folder, robot, {}, None, dt=2.0, repeats=2, jobs=1)
    two = repeatability.walk_again(poses, folder, robot, {}, None, dt=2.0, repeats=2, jobs=2)
    return one, two


def test_fresh_walks_go_on_flat_ground_and_stop_at_a_wall(walked):
    one, _ = walked
    advancements = np.array(one["repeats"].tolist())
    assert advancements.shape == (4, 2) and np.isfinite(advancements).all()
    assert (advancements[:2] > 0.4).all()        # about 0.6 m in 2 s on flat ground
    assert (advancements[2:] < THRESHOLD).all()  # a 30 cm wall 20 cm ahead stops the robot
    summary = repeatability.summarize(one, THRESHOLD)["splits"][0]
    assert summary["agreement"] == 1.0 and summary["ceiling_auc"] == 1.0 and summary["model_auc"] == 1.0


def test_fresh_walks_do_not_depend_on_the_process_count(walked):
    one, two = walked
    assert np.array_equal(np.array(one["repeats"].tolist()), np.array(two["repeats"].tolist()))


def test_one_walk_per_pose_is_refused():
    with pytest.raises(ValueError, match="at least 2 walks"):
        repeatability.walk_again(pd.DataFrame(columns=["map", "texture"]), ".", {}, {}, None, 2.0, repeats=1)


def test_the_report_section_shows_each_split_and_a_dash_where_a_score_is_undefined(walked):
    from traversability.report import repeatability_section

    one, _ = walked
    summary = repeatability.summarize(one.assign(jitter=0.01, yaw_jitter=0.02), THRESHOLD)
    assert summary["repeats"] == 2 and summary["jitter"] == 0.01
    html = "\n".join(repeatability_section(summary))
    assert "2 times" in html and "up to 1 cm and 0.02 rad" in html
    assert "<td>validation</td><td>4</td><td>50</td><td>100</td><td>1.000</td><td>1.000</td>" in html
    assert "<td>flat</td><td>none</td><td>2</td><td>100</td><td>100</td><td>–</td>" in html  # one class: no AUC


def test_a_models_predictions_join_the_walks_by_pose():
    walked = pd.DataFrame({"split": "val", "map": "a", "texture": "none", "spawn": "random", "run": [0, 1, 2],
                           "t": [1.0, 1.0, 2.0], "probability": 0.0})
    predictions = pd.DataFrame({"split": ["val", "val", "test"], "map": "a", "texture": "none", "spawn": "random",
                                "run": [1, 2, 0], "t": [1.0, 2.0, 1.0], "probability": [0.3, 0.7, 0.9]})
    joined = repeatability.with_predictions(walked, predictions)
    assert joined["run"].tolist() == [0, 1, 2]
    assert np.isnan(joined["probability"][0]) and joined["probability"][1:].tolist() == [0.3, 0.7]


def test_walks_survive_a_parquet_round_trip(walked, tmp_path):
    from traversability.io import read_parquet

    one, _ = walked
    failed = one.copy()
    failed.at[0, "repeats"] = [0.5, nan]                    # a failed walk is stored as null, read as NaN
    write_parquet(failed, tmp_path / "repeats.parquet")
    back = read_parquet(tmp_path / "repeats.parquet")
    after, before = (repeatability.summarize(t, THRESHOLD) for t in (back, failed))
    for key in ("splits", "maps"):                         # frames: NaN equals NaN there
        pd.testing.assert_frame_equal(pd.DataFrame(after[key]), pd.DataFrame(before[key]))
    assert after["splits"][0]["walks"] == 7
