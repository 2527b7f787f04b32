"""Active rounds: spawns where the model is least certain, round rows in training only, and the
two arms of the comparison at the same simulated time."""

import numpy as np
import pandas as pd
import pytest

from traversability import frames
from traversability.active import draw_spawns, equal_time_arms, spawn_scores, uncertain_spawns, uncertainty
from traversability.config import round_spawn, simulation_tuples, spawn_round
from traversability.dataset import split_runs
from traversability.errors import InputError

RES = 0.02
STRIDE = 5


def test_uncertainty_is_one_at_a_coin_toss_and_zero_when_sure():
    assert uncertainty(np.array([0.5, 0.0, 1.0, 0.25])).tolist() == [1.0, 0.0, 0.0, 0.5]
    assert np.isnan(uncertainty(np.array([np.nan]))[0])


def test_round_names_read_back_and_config_spawns_are_round_zero():
    assert round_spawn(3) == "round3" and spawn_round("round3") == 3
    assert [spawn_round(s) for s in ("random", "flat", "edges", "roundx")] == [0, 0, 0, 0]


def test_rounds_add_a_row_per_train_map_and_texture_only():
    config = {
        "maps": {
            "a": {"role": "train", "textures": ["none", "rocks1"], "spawns": ["random", "flat"]},
            "q": {"role": "test", "textures": ["none"], "spawns": ["random"]},
        },
        "active": {"rounds": 2},
    }
    rows = simulation_tuples(config)
    assert [r for r in rows if spawn_round(r[2])] == [
        ("a", "none", "round1"),
        ("a", "none", "round2"),
        ("a", "rocks1", "round1"),
        ("a", "rocks1", "round2"),
    ]
    assert len(simulation_tuples({**config, "active": {"rounds": 0}})) == 5


def test_a_spawn_scores_the_uncertainty_of_the_poses_it_walks_first():
    # heading 0 faces east (+column), heading 1 north (-row); one uncertain pose at (10, 10)
    p = np.ones((2, 21, 21))
    p[:, 10, 10] = 0.5
    yaws = np.array([0.0, np.pi / 2])
    cell = RES * STRIDE  # 10 cm between grid poses
    scores = spawn_scores(p, yaws, RES, STRIDE, reach=4 * cell)  # the pose and 4 poses ahead, 1 cell apart
    assert scores[0, 10, 10] == pytest.approx(0.2)  # itself: 1 of 5
    assert scores[0, 10, 6] == pytest.approx(0.2)  # 4 cells west, facing east: it walks onto it
    assert scores[0, 10, 14] == 0.0  # east of it, facing east: walks away
    assert scores[1, 13, 10] == pytest.approx(0.2)  # south of it, facing north
    assert scores[1, 10, 6] == 0.0
    p[0, 0, 0] = np.nan
    assert np.isnan(spawn_scores(p, yaws, RES, STRIDE, 0.4)[0, 0, 0])


def grid(shape):
    return np.arange(0, shape[0], STRIDE), np.arange(0, shape[1], STRIDE)


def test_spawns_go_where_the_scores_are_spread_and_inside_the_margin():
    shape = (400, 400)
    rows, cols = grid(shape)
    yaws = np.array([0.0, np.pi / 2, np.pi, 3 * np.pi / 2])
    scores = np.zeros((4, len(rows), len(cols)))
    scores[:, :, cols < 150] = 1.0  # uncertain in the western 3 m only
    first = draw_spawns(scores, rows, cols, yaws, shape, RES, 12, 0.44, seed=3, spacing=0.5)
    again = draw_spawns(scores, rows, cols, yaws, shape, RES, 12, 0.44, seed=3, spacing=0.5)
    pd.testing.assert_frame_equal(first, again)
    row, col = frames.world_to_pixel(first["x"], first["y"], shape, RES)
    assert (col < 150 + STRIDE).all()  # sure poses weigh 1e-9
    margin = 0.44 / RES
    assert (row >= margin).all() and (row <= shape[0] - 1 - margin).all() and (col >= margin).all()
    gaps = np.hypot(row[:, None] - row[None, :], col[:, None] - col[None, :])[np.triu_indices(12, 1)]
    assert gaps.min() * RES > 0.5 - np.hypot(STRIDE, STRIDE) * RES  # spaced, up to the jitter in a cell
    assert ((first["yaw"] >= 0) & (first["yaw"] < 2 * np.pi)).all()


def test_spawns_keep_clear_of_holes_and_fail_without_room():
    shape = (200, 200)
    rows, cols = grid(shape)
    yaws = np.array([0.0])
    scores = np.ones((1, len(rows), len(cols)))
    holes = np.zeros(shape, bool)
    holes[:, :100] = True
    spawns = draw_spawns(scores, rows, cols, yaws, shape, RES, 5, 0.2, seed=0, holes=holes)
    _, col = frames.world_to_pixel(spawns["x"], spawns["y"], shape, RES)
    assert (col > 100 + 0.75 / RES - STRIDE).all()
    with pytest.raises(InputError, match="candidate poses"):
        draw_spawns(scores, rows, cols, yaws, shape, RES, 10_000, 0.2, seed=0)


def test_a_model_draws_the_same_spawns_twice_on_a_map(untrained_model):
    from traversability.inference import load_checkpoint

    model, meta = load_checkpoint(untrained_model)
    heights = np.random.default_rng(0).normal(0, 0.03, (150, 150)).astype(np.float32)
    first = uncertain_spawns(model, meta, heights, RES, 4, 0.2, seed=1, headings=4)
    again = uncertain_spawns(model, meta, heights, RES, 4, 0.2, seed=1, headings=4)
    pd.testing.assert_frame_equal(first, again)
    assert len(first) == 4 and np.isfinite(first.to_numpy()).all()


def labels(spawn, runs, poses=3):
    return pd.DataFrame(
        {
            "map": "a",
            "texture": "none",
            "spawn": spawn,
            "run": np.repeat(np.arange(runs), poses),
            "t": np.tile(np.arange(poses, dtype=float), runs),
            "advancement": 0.3,
            "label": 1,
            "patch_file": f"a-none-{spawn}.npy",
            "patch_index": np.arange(runs * poses),
        }
    ).astype({"run": "int32", "label": "int8"})


def test_round_rows_go_to_training_only_and_leave_validation_as_it_was():
    roles = {"a": "train"}
    without = split_runs([labels("random", 20)], roles, 0.25, seed=5)
    with_round = split_runs([labels("random", 20), labels("round1", 8)], roles, 0.25, seed=5)
    pd.testing.assert_frame_equal(with_round["val"], without["val"])
    assert (with_round["train"]["spawn"] == "round1").sum() == 8 * 3
    assert len(with_round["train"]) == len(without["train"]) + 8 * 3


def test_the_rounds_arm_gives_up_config_runs_worth_the_rounds_time():
    train = pd.concat([labels("random", 10), labels("round1", 2)], ignore_index=True)
    runs = pd.DataFrame(
        {
            "map": "a",
            "texture": "none",
            "spawn": ["random"] * 10 + ["round1"] * 2,
            "run": [*range(10), 0, 1],
            "duration": [10.0] * 10 + [10.0, 5.0],
        }
    )
    arms = equal_time_arms(train, runs)
    assert set(arms["random"]["spawn"]) == {"random"} and arms["random"]["run"].nunique() == 10
    kept = arms["rounds"]
    assert sorted(kept[kept["spawn"] == "random"]["run"].unique()) == list(range(8))  # runs 9 and 8 given up
    assert arms["rounds"].attrs["seconds"] == {"random": 100.0, "rounds": 95.0}
    with pytest.raises(InputError, match="no run record"):
        equal_time_arms(train, runs.iloc[:-1])


def test_focus_sends_more_spawns_to_the_more_uncertain_half():
    shape = (400, 400)
    rows, cols = grid(shape)
    yaws = np.array([0.0])
    scores = np.full((1, len(rows), len(cols)), 0.4)
    scores[:, :, cols < 200] = 0.8  # the western half twice as uncertain

    def west(focus):
        spawns = draw_spawns(scores, rows, cols, yaws, shape, RES, 40, 0.2, seed=2, spacing=0.0, focus=focus)
        return float((frames.world_to_pixel(spawns["x"], spawns["y"], shape, RES)[1] < 200).mean())

    assert 0.35 < west(0.0) < 0.65 and west(4.0) > 0.85  # uniform; 16 to 1
