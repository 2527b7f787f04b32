import numpy as np
import pandas as pd

from traversability import terrain
from traversability.robot import GaitSpec, RobotSpec
from traversability.simulation import World, simulate_runs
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
        if 200 < calls["n"] < 400:       # the second run's poses turn to NaN
            return (float("nan"), *position[1:]), orientation
        return position, orientation

    monkeypatch.setattr(World, "pose", broken_pose)
    poses, runs = simulate_runs(heights, 0.02, RobotSpec(), GaitSpec(), SPAWNS, 3.0)
    assert runs["status"].tolist() == ["ok", "failed"]
    assert "non-finite" in runs.loc[1, "reason"]
    parsed = parse_trajectories(poses, runs, heights.shape, 0.02, 1.0, border=0.0)
    assert set(parsed["run"]) == {0}
