import numpy as np
import pandas as pd
import pybullet

from traversability import terrain
from traversability.krock import GaitSpec, RobotSpec
from traversability.simulation import (
    FELL_THROUGH,
    FLIPPED,
    PYBULLET_ERROR,
    RETRY_JITTER_XY,
    RETRY_JITTER_YAW,
    THROWN_OFF,
    Physics,
    World,
    branch_walks,
    retry_spawn,
    simulate_runs,
)
from traversability.trajectory import parse_trajectories

SPAWNS = pd.DataFrame({"x": [0.0, -0.5], "y": [0.0, 0.5], "yaw": [0.0, 1.0]})


def test_same_inputs_give_identical_trajectories():
    heights = terrain.bumps((150, 150), 0.02, 1, height=0.08)
    first, _ = simulate_runs(heights, 0.02, RobotSpec(), GaitSpec(), SPAWNS, 3.0)
    again, _ = simulate_runs(heights, 0.02, RobotSpec(), GaitSpec(), SPAWNS, 3.0)
    pd.testing.assert_frame_equal(first, again)
    assert len(first) == 2 * (3 * 50 + 1)


def test_a_diverging_run_is_recorded_failed_with_its_reason_and_left_out(monkeypatch):
    heights = np.zeros((150, 150), dtype=np.float32)
    calls = {"n": 0}
    original = World.pose

    def broken_pose(self):
        calls["n"] += 1
        position, orientation = original(self)
        if 200 < calls["n"] < 400:  # the second run's poses, and its retry's, turn to NaN
            return (float("nan"), *position[1:]), orientation
        return position, orientation

    monkeypatch.setattr(World, "pose", broken_pose)
    poses, runs = simulate_runs(heights, 0.02, RobotSpec(), GaitSpec(), SPAWNS, 3.0)
    assert runs["status"].tolist() == ["ok", "failed"]
    assert "non-finite" in runs.loc[1, "reason"]
    assert runs["attempts"].tolist() == [1, 2]  # the retry diverged too
    assert "non-finite" in runs.loc[1, "first_reason"] and runs.loc[0, "first_reason"] == ""
    parsed = parse_trajectories(poses, runs, heights.shape, 0.02, 1.0, border=0.0)
    assert set(parsed["run"]) == {0}


def failing_once(monkeypatch, which: int, failure):
    """Make the ``which``-th call of World.run (0-based) end with ``failure()``; returns the
    number of Worlds built."""
    calls, worlds = {"run": 0}, {"n": 0}
    run, init = World.run, World.__init__

    def patched_run(self, *args, **kwargs):
        calls["run"] += 1
        if calls["run"] - 1 == which:
            return failure(self, run(self, *args, **kwargs))
        return run(self, *args, **kwargs)

    def counted_init(self, *args, **kwargs):
        worlds["n"] += 1
        init(self, *args, **kwargs)

    monkeypatch.setattr(World, "run", patched_run)
    monkeypatch.setattr(World, "__init__", counted_init)
    return worlds


def test_a_diverged_run_is_retried_once_from_a_seeded_jittered_spawn(monkeypatch):
    heights = np.zeros((150, 150), dtype=np.float32)
    failing_once(monkeypatch, 1, lambda world, result: (result[0][:10], "failed", THROWN_OFF))
    poses, runs = simulate_runs(heights, 0.02, RobotSpec(), GaitSpec(), SPAWNS, 1.0, seed=11)
    assert runs["status"].tolist() == ["ok", "ok"] and runs["attempts"].tolist() == [1, 2]
    assert runs.loc[1, "first_reason"] == THROWN_OFF and runs.loc[1, "reason"] == ""
    # the retry's spawn is the jittered one, and only its poses are kept
    expected = retry_spawn(SPAWNS.x[1], SPAWNS.y[1], SPAWNS.yaw[1], 11, 1)
    assert tuple(runs.loc[1, ["spawn_x", "spawn_y", "spawn_yaw"]]) == expected
    assert abs(expected[0] - SPAWNS.x[1]) <= RETRY_JITTER_XY and abs(expected[1] - SPAWNS.y[1]) <= RETRY_JITTER_XY
    assert 0 < abs(expected[2] - SPAWNS.yaw[1]) <= RETRY_JITTER_YAW
    assert (poses["run"] == 1).sum() == runs.loc[1, "samples"] == 51
    assert runs.loc[0, ["spawn_x", "spawn_y", "spawn_yaw"]].tolist() == [0.0, 0.0, 0.0]


def test_retries_are_deterministic_and_follow_the_seed(monkeypatch):
    heights = np.zeros((150, 150), dtype=np.float32)
    results = []
    for seed in (11, 11, 12):
        failing_once(monkeypatch, 0, lambda world, result: (result[0][:5], "failed", FELL_THROUGH))
        results.append(simulate_runs(heights, 0.02, RobotSpec(), GaitSpec(), SPAWNS, 1.0, seed=seed))
    for first, again in zip(results[0], results[1]):
        pd.testing.assert_frame_equal(first, again)
    assert results[0][1].loc[0, "spawn_x"] != results[2][1].loc[0, "spawn_x"]
    assert retry_spawn(0.0, 0.0, 0.0, 11, 0) != retry_spawn(0.0, 0.0, 0.0, 11, 1)


def test_a_pybullet_error_rebuilds_the_world_and_retries(monkeypatch):
    heights = np.zeros((150, 150), dtype=np.float32)

    def crash(world, result):
        raise pybullet.error("Not connected to physics server.")

    worlds = failing_once(monkeypatch, 0, crash)
    _, runs = simulate_runs(heights, 0.02, RobotSpec(), GaitSpec(), SPAWNS, 1.0, seed=5)
    assert worlds["n"] == 2
    assert runs["status"].tolist() == ["ok", "ok"] and runs["attempts"].tolist() == [2, 1]
    assert runs.loc[0, "first_reason"].startswith(PYBULLET_ERROR) and "Not connected" in runs.loc[0, "first_reason"]


def test_a_flip_is_an_outcome_and_not_retried(monkeypatch):
    heights = np.zeros((150, 150), dtype=np.float32)
    failing_once(monkeypatch, 0, lambda world, result: (result[0], "failed", FLIPPED))
    _, runs = simulate_runs(heights, 0.02, RobotSpec(), GaitSpec(), SPAWNS, 1.0)
    assert runs["attempts"].tolist() == [1, 1]
    assert runs.loc[0, "status"] == "failed" and runs.loc[0, "reason"] == FLIPPED


def test_a_pybullet_error_in_a_branch_names_it_and_the_next_branch_gets_a_new_world(monkeypatch):
    heights = np.zeros((150, 150), dtype=np.float32)
    branch, init = World.branch_poses, World.__init__
    calls, worlds = {"n": 0}, {"n": 0}

    def crashing_branch(self, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 1:
            raise pybullet.error("Not connected to physics server.")
        return branch(self, *args, **kwargs)

    def counted_init(self, *args, **kwargs):
        worlds["n"] += 1
        init(self, *args, **kwargs)

    monkeypatch.setattr(World, "branch_poses", crashing_branch)
    monkeypatch.setattr(World, "__init__", counted_init)
    nudges = np.zeros((2, 3))
    walked = branch_walks(
        heights,
        0.02,
        RobotSpec(),
        GaitSpec(),
        Physics(),
        [((0.0, 0.0, 0.0), 0.2, nudges), ((0.1, 0.0, 0.0), 0.2, nudges)],
        dt=0.2,
    )
    assert worlds["n"] == 2
    assert walked[0]["pose"] is None and np.isnan(walked[0]["advancements"]).all()
    assert all(r.startswith(PYBULLET_ERROR) and "Not connected" in r for r in walked[0]["reasons"])
    assert walked[1]["reasons"] == ["", ""] and np.isfinite(walked[1]["advancements"]).all()
