import numpy as np
import pandas as pd
import pybullet
import pytest

from traversability.trajectory import advancement, parse_trajectories


def test_advancement_forward_backward_and_sideways():
    t = np.arange(0, 5, 0.02)
    # moving east at 0.3 m/s while facing east: +0.6 m in 2 s
    np.testing.assert_allclose(advancement(t, 0.3 * t, 0 * t, 0 * t, 2.0)[:100], 0.6, atol=1e-9)
    # facing west while moving east: -0.6 m
    np.testing.assert_allclose(advancement(t, 0.3 * t, 0 * t, np.full_like(t, np.pi), 2.0)[:100], -0.6, atol=1e-9)
    # moving north while facing east: 0
    np.testing.assert_allclose(advancement(t, 0 * t, 0.3 * t, 0 * t, 2.0)[:100], 0.0, atol=1e-9)
    # facing 45 degrees, moving east: projected 0.6 cos 45
    np.testing.assert_allclose(
        advancement(t, 0.3 * t, 0 * t, np.full_like(t, np.pi / 4), 2.0)[:100], 0.6 * np.cos(np.pi / 4), atol=1e-9
    )


def test_advancement_uses_time_stamps_and_ends_with_nan():
    t = np.arange(0, 5, 0.02)
    keep = np.ones_like(t, dtype=bool)
    keep[30:60] = False  # dropped rows must not shift the window
    adv = advancement(t[keep], 0.3 * t[keep], 0 * t[keep], 0 * t[keep], 2.0)
    np.testing.assert_allclose(adv[np.isfinite(adv)], 0.6, atol=1e-9)
    assert np.isnan(adv[-1]) and np.isfinite(adv[0])
    assert np.isfinite(adv).sum() == (t[keep] <= t[-1] - 2.0 + 1e-9).sum()


def make_run(run, t, x, y, yaw, roll=None):
    roll = np.zeros_like(t) if roll is None else roll
    q = np.array([pybullet.getQuaternionFromEuler([r, 0, a]) for r, a in zip(roll, yaw)])
    return pd.DataFrame(
        {"run": run, "t": t, "x": x, "y": y, "z": 0.16, "qx": q[:, 0], "qy": q[:, 1], "qz": q[:, 2], "qw": q[:, 3]}
    )


def test_parse_drops_first_second_flips_failed_runs_and_cuts_at_border():
    t = np.arange(0, 10, 0.02)
    walking = make_run(0, t, -4 + 0.5 * t, 0 * t, 0 * t)  # reaches the east edge of a 10 m map
    flipped = make_run(1, t, 0 * t - 2, 0 * t + 2, 0 * t, roll=np.where(t > 6, 3.0, 0.0))
    failed = make_run(2, t, 0 * t, 0 * t - 2, 0 * t)
    poses = pd.concat([walking, flipped, failed])
    runs = pd.DataFrame({"run": [0, 1, 2], "status": ["ok", "ok", "failed"]})
    parsed = parse_trajectories(
        poses, runs, (500, 500), 0.02, 2.0, drop_first=1.0, border=0.44, footprint_behind=0.71, footprint_ahead=0.14
    )
    assert set(parsed["run"]) == {0, 1}  # failed run left out
    assert parsed["t"].min() >= 1.0
    assert (np.abs(parsed["roll"]) <= 2.0).all()
    first = parsed[parsed["run"] == 0]
    # head must stay 0.44 m inside the 5 m half extent, and advancement needs 2 s more
    assert first["x"].max() + 0.14 <= 5 - 0.44 + 1e-9
    np.testing.assert_allclose(first["advancement"], 1.0, atol=1e-6)
    np.testing.assert_allclose(parsed["sin_yaw"] ** 2 + parsed["cos_yaw"] ** 2, 1.0)
    # pixel coordinates follow frames.py: x = -4 + 0.5 t -> col = x / 0.02 + 249.5
    np.testing.assert_allclose(first["col"], first["x"] / 0.02 + 249.5)
    np.testing.assert_allclose(first["row"], 249.5)


def test_parse_names_the_file_on_missing_columns():
    from traversability.errors import InputError

    with pytest.raises(InputError, match="runs/x.parquet: missing columns"):
        parse_trajectories(
            pd.DataFrame({"run": [0]}),
            pd.DataFrame({"run": [0], "status": ["ok"]}),
            (10, 10),
            0.02,
            2.0,
            source="runs/x.parquet",
        )
