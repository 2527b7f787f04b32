import math

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from traversability import robustness, simulation, study
from traversability.krock import GaitSpec, RobotSpec
from traversability.models import build_model
from traversability.patches import PatchGeometry
from traversability.plots import robustness as robustness_plots
from traversability.simulation import Physics

RES = 0.02
THRESHOLD = 0.20
NOISE = 0.06  # m: spread of the advancement between runs against a tall wall (seeds 0-4: +-5 cm)
# the calibrated geometry of the default run (74 px), the thesis's (78 px) and an odd size
GEOMETRIES = [PatchGeometry(0.71, 0.765, RES), PatchGeometry(0.71, 0.84, RES), PatchGeometry(0.70, 0.84, RES)]


def column_centres(geometry):
    """Metres ahead of the pose sensor of each patch column's centre."""
    return (np.arange(geometry.size) + 0.5) * geometry.resolution - geometry.behind


def row_centres(geometry):
    """Metres left of the pose sensor of each patch row's centre (row 0 is the robot's left)."""
    return (geometry.size / 2 - np.arange(geometry.size) - 0.5) * geometry.resolution


@pytest.fixture(scope="module")
def offset():
    return simulation.flat_start_offset(RobotSpec(), GaitSpec(), Physics())


@pytest.fixture(scope="module")
def stub():
    """An untrained model: only its probabilities are used, never as ground truth."""
    geometry = GEOMETRIES[0]
    meta = {"task": "classification", "patch": {**geometry.to_dict(), "threshold": THRESHOLD}}
    return build_model("microresnet-7x7-se", "classification", geometry.size).eval(), meta


# -- crafted patches have the stated geometry ----------------------------------------------


@pytest.mark.parametrize("geometry", GEOMETRIES, ids=lambda g: f"{g.size}px")
@pytest.mark.parametrize("distance", [0.2, 0.33, 0.5])
def test_wall_lies_at_its_distance_and_height_in_the_patch(geometry, distance):
    heights, resolution, pose = robustness.crafted_wall(distance, 0.18, geometry, thickness=0.1)
    patch = robustness.crafted_patch(heights, resolution, pose, geometry)
    assert patch.shape == (geometry.size, geometry.size)
    columns = np.flatnonzero(patch.max(axis=0) > 0.09)
    first = column_centres(geometry)[columns[0]]
    # the near face is ``distance`` ahead of the sensor: the first wall pixel's centre lies
    # within one pixel past it, and the wall is 10 cm = 5 px thick, whole pixels (no blur)
    assert distance - 1e-6 <= first < distance + RES
    assert len(columns) == 5
    assert np.allclose(patch[:, columns], 0.18, atol=1e-5)
    assert np.allclose(np.delete(patch, columns, axis=1), 0.0, atol=1e-5)


@pytest.mark.parametrize("geometry", GEOMETRIES, ids=lambda g: f"{g.size}px")
@pytest.mark.parametrize("width", [0.3, 0.55, 0.8])
def test_corridor_walls_lie_at_the_rows_of_its_width(geometry, width):
    heights, resolution, pose = robustness.crafted_corridor(width, geometry, height=0.3, entrance=0.2)
    patch = robustness.crafted_patch(heights, resolution, pose, geometry)
    ahead, left = column_centres(geometry), row_centres(geometry)
    inside = patch[:, np.flatnonzero(ahead > 0.25)]
    walls = (inside > 0.15).all(axis=1)  # rows walled over the whole corridor
    free = np.flatnonzero(~walls & (np.abs(left) < width / 2 + 0.1))
    # the free rows between the walls span the width (within one pixel: a face on a pixel
    # centre makes that pixel wall), centred on the robot
    assert len(free) * RES == pytest.approx(width, abs=RES * 1.001)
    assert left[free].mean() == pytest.approx(0.0, abs=RES / 2)
    assert np.all(np.abs(left[walls]) >= width / 2 - 1e-6)
    assert np.all(np.abs(left[walls]) < width / 2 + 0.1)
    # open ground up to the entrance, walls of the stated height past it
    assert np.allclose(patch[:, ahead < 0.2], 0.0, atol=1e-5)
    assert inside.max() == pytest.approx(0.3, abs=1e-5)


@pytest.mark.parametrize("geometry", GEOMETRIES, ids=lambda g: f"{g.size}px")
@pytest.mark.parametrize("max_height", [0.1, 0.3])
def test_ramp_rises_from_its_start_to_its_max_height(geometry, max_height):
    heights, resolution, pose = robustness.crafted_ramp(max_height, geometry, start=0.2, length=0.5)
    patch = robustness.crafted_patch(heights, resolution, pose, geometry)
    ahead = column_centres(geometry)
    profile = patch[geometry.size // 2]
    assert np.allclose(patch, profile[None, :], atol=1e-5)  # the same across the patch
    assert np.all(np.diff(profile) >= -1e-6)
    assert np.allclose(profile[ahead <= 0.2], 0.0, atol=1e-5)
    assert profile.max() == pytest.approx(max_height, abs=1e-5)  # top reached at 0.7 m, in the patch
    on_slope = (ahead > 0.25) & (ahead < 0.65)
    slope = np.diff(profile)[on_slope[:-1]] / RES
    assert np.allclose(slope, max_height / 0.5, rtol=1e-3)


def test_terrain_holds_the_patch_and_room_to_walk():
    geometry = GEOMETRIES[0]
    heights, resolution, (x, y, yaw) = robustness.crafted_wall(0.5, 0.2, geometry)
    rows, cols = heights.shape
    assert yaw == 0.0 and y == pytest.approx(0.0)
    west, east = -cols * resolution / 2, cols * resolution / 2
    assert x - west >= 1.4 - 1e-9 and east - x >= 1.2 - 1e-9  # room behind for the spawn, ahead for Δt
    assert rows * resolution >= geometry.size * resolution


def test_spawn_pose_composed_with_the_offset_gives_the_pose_back():
    offset = simulation.StartOffset(forward=0.27, left=-0.05, yaw=-0.03)
    pose = (0.4, -0.2, 0.7)
    x, y, yaw = simulation.spawn_pose(pose, offset)
    c, s = math.cos(yaw), math.sin(yaw)
    reached = (x + c * offset.forward - s * offset.left, y + s * offset.forward + c * offset.left, yaw + offset.yaw)
    assert reached == pytest.approx(pose)


# -- ground truth from the simulator -----------------------------------------------------


def test_advancement_grows_with_wall_distance(offset, stub):
    model, meta = stub
    distances = [0.2, 0.4, 0.6, 0.9]
    table = robustness.sweep(
        "wall_distance",
        distances,
        model,
        meta,
        RobotSpec(),
        GaitSpec(),
        Physics(),
        dt=2.0,
        runs=2,
        params={"height": 0.25},
        offset=offset,
    )
    assert table["distance"].tolist() == distances
    assert table["failed"].eq(0).all()
    mean = table["advancement_mean"].to_numpy()
    assert np.all(np.diff(mean) >= -NOISE), mean  # non-decreasing, within noise
    assert mean[0] < THRESHOLD < mean[-1]  # blocked near the wall, free past it
    assert np.all(np.abs(table["start_shift"]) < 0.05)  # the window starts at the patch's pose
    assert table["label"].tolist() == (mean > THRESHOLD).astype(int).tolist()
    assert table["probability"].between(0, 1).all()


def test_advancement_falls_with_wall_height(offset, stub):
    model, meta = stub
    heights = [0.02, 0.08, 0.2, 0.3]
    table = robustness.sweep(
        "wall_height",
        heights,
        model,
        meta,
        RobotSpec(),
        GaitSpec(),
        Physics(),
        dt=2.0,
        runs=2,
        params={"distance": 0.25},
        offset=offset,
    )
    mean = table["advancement_mean"].to_numpy()
    assert np.all(np.diff(mean) <= NOISE), mean  # non-increasing, within noise
    assert mean[0] > THRESHOLD > mean[-1]  # a 2 cm wall is climbed, a 30 cm one stops it
    assert (table["advancement_std"] >= 0).all()


def test_every_terrain_of_a_sweep_is_walked_from_the_same_starts(offset, stub):
    # the same terrain twice in one sweep gets the same runs (common random numbers), and a
    # different seed gives other starts
    model, meta = stub
    twice = robustness.sweep(
        "wall_height",
        [0.15, 0.15],
        model,
        meta,
        RobotSpec(),
        GaitSpec(),
        Physics(),
        dt=1.0,
        runs=2,
        params={"distance": 0.25},
        offset=offset,
    )
    assert twice["advancement_mean"].iloc[0] == twice["advancement_mean"].iloc[1]
    assert twice["start_shift"].iloc[0] == twice["start_shift"].iloc[1]
    other = robustness.sweep(
        "wall_height",
        [0.15],
        model,
        meta,
        RobotSpec(),
        GaitSpec(),
        Physics(),
        dt=1.0,
        runs=2,
        seed=1,
        params={"distance": 0.25},
        offset=offset,
    )
    assert other["start_shift"].iloc[0] != twice["start_shift"].iloc[0]


def test_study_runs_every_sweep_and_scores_it(stub):
    model, meta = stub
    config = {
        "runs": 1,
        "wall_distance": {"values": [0.5]},
        "wall_height": {"values": [0.3]},
        "grid": {"heights": [0.05], "distances": [0.3, 0.6]},
        "corridor": {"values": [0.8]},
        "ramp": {"values": [0.1]},
    }
    results = robustness.robustness_study(model, meta, RobotSpec(), GaitSpec(), Physics(), 2.0, config)
    assert set(results["tables"]) == set(robustness.SWEEPS)
    assert len(results["tables"]["grid"]) == 2
    assert results["patches"]["grid"].shape == (2, meta["patch"]["size"], meta["patch"]["size"])
    assert set(results["accuracy"]) == {*robustness.SWEEPS, "all"}
    assert all(0 <= v <= 1 for v in results["accuracy"].values())
    # one run a terrain decides none of them: no spread to tell a side of the threshold by
    labelled = sum(int(t["label"].notna().sum()) for t in results["tables"].values())
    assert labelled > 0 and results["undecided"]["all"] == labelled
    assert math.isnan(results["decided_accuracy"]["all"])
    figures = robustness_plots.robustness_figures(results)
    assert len(figures) == len(robustness.SWEEPS) + 1
    for figure in figures.values():
        plt.close(figure)


def test_walked_once_and_saved_the_study_scores_the_same(stub, tmp_path):
    model, meta = stub
    config = {"runs": 1, **{kind: None for kind in robustness.SWEEPS}, "wall_height": {"values": [0.04, 0.3]}}
    geometry = PatchGeometry.from_dict(meta["patch"])
    walks = robustness.robustness_walks(geometry, RobotSpec(), GaitSpec(), Physics(), 2.0, config)
    robustness.write_walks(walks, tmp_path / "walks.npz")
    saved = robustness.read_walks(tmp_path / "walks.npz")
    scored = robustness.robustness_study(model, meta, walks=saved)
    direct = robustness.robustness_study(model, meta, RobotSpec(), GaitSpec(), Physics(), 2.0, config)
    pd.testing.assert_frame_equal(scored["tables"]["wall_height"], direct["tables"]["wall_height"])
    assert scored["offset"] == direct["offset"] and scored["config"] == direct["config"]
    # a model of other patches refuses the walks instead of scoring crops it was not made for
    other = {**meta, "patch": {**PatchGeometry(0.70, 0.84, RES).to_dict(), "threshold": THRESHOLD}}
    with pytest.raises(ValueError, match="walked with patches"):
        robustness.robustness_study(model, other, walks=saved)


# -- scoring and figures -------------------------------------------------------------------


def hand_made_table():
    return pd.DataFrame(
        {
            "distance": [0.2, 0.3, 0.4, 0.5, 0.6],
            "probability": [0.1, 0.8, 0.7, 0.9, 0.3],
            "predicted_advancement": np.nan,
            "advancement_mean": [0.05, 0.1, 0.3, np.nan, 0.5],
            "advancement_std": [0.01, 0.02, 0.03, np.nan, 0.01],
            "runs": 3,
            "failed": [0, 0, 0, 3, 0],
            "start_shift": 0.0,
            "label": pd.array([0, 0, 1, pd.NA, 1], dtype="Int8"),
            "predicted_label": np.array([0, 1, 1, 1, 0], dtype=np.int8),
            "correct": pd.array([1, 0, 1, pd.NA, 0], dtype="Int8"),
            "decided": [True, False, True, False, True],
        }
    )


def test_accuracy_counts_only_the_labelled_rows():
    table = hand_made_table()
    # labelled rows 0, 1, 2, 4: right on 0 and 2
    assert study.accuracy(table) == pytest.approx(0.5)
    assert math.isnan(study.accuracy(table.assign(label=pd.array([pd.NA] * 5, dtype="Int8"))))


def test_accuracy_on_the_decided_terrains_leaves_out_the_simulators_coin_tosses():
    table = hand_made_table()
    # labelled and decided: rows 0, 2, 4, right on 0 and 2 (row 1, wrong, is undecided)
    assert study.accuracy(table, decided_only=True) == pytest.approx(2 / 3)
    assert math.isnan(study.accuracy(table.assign(decided=False), decided_only=True))


def test_the_simulator_decides_a_terrain_two_standard_errors_from_the_threshold():
    # five runs, std 0.02 (population): standard error 0.01, so 0.02 either side is the line
    decided = study.decided(
        mean=[0.25, 0.21, 0.17, 0.25, np.nan, 0.20],
        std=[0.02, 0.02, 0.02, 0.0, np.nan, 0.0],
        completed=[5, 5, 5, 1, 0, 5],
        threshold=0.2,
    )
    assert decided.tolist() == [True, False, True, False, False, False]
    # a run of runs that all agree exactly is decided however near the threshold
    assert study.decided(0.2001, 0.0, 5, 0.2).item()


def test_figures_of_hand_made_results():
    table = hand_made_table()
    grid = pd.DataFrame(
        {
            "height": [0.1, 0.1, 0.2, 0.2],
            "distance": [0.3, 0.6, 0.3, 0.6],
            **{k: table[k].iloc[:4].to_numpy() for k in robustness.SWEEP_COLUMNS},
        }
    )
    results = {
        "tables": {"wall_distance": table, "grid": grid},
        "threshold": THRESHOLD,
        "accuracy": {"wall_distance": 0.5, "grid": 2 / 3, "all": 4 / 7},
        "decided_accuracy": {"wall_distance": 2 / 3, "grid": 1.0, "all": 4 / 5},
        "patches": {"wall_distance": np.zeros((5, 74, 74), dtype=np.float32)},
    }
    figures = robustness_plots.robustness_figures(results)
    assert len(figures) == 3
    for title, figure in figures.items():
        assert title and figure.axes
        plt.close(figure)


def test_a_regression_model_predicts_advancement_not_probability():
    geometry = GEOMETRIES[0]
    model = build_model("microresnet-7x7", "regression", geometry.size).eval()
    _, patches = robustness.sweep_terrains("ramp", [0.1, 0.2], geometry)
    probability, predicted = robustness.model_outputs(model, {"task": "regression"}, patches)
    assert np.isnan(probability).all() and np.isfinite(predicted).all()


def test_study_config_overrides_one_sweep_key_and_keeps_the_rest():
    config = robustness.study_config({"runs": 1, "grid": {"heights": [0.1]}, "ramp": None})
    assert config["runs"] == 1 and config["grid"]["heights"] == [0.1]
    assert config["grid"]["distances"] == robustness.DEFAULT_STUDY["grid"]["distances"]
    assert config["ramp"] is None
    assert robustness.DEFAULT_STUDY["grid"]["heights"] != [0.1]  # the default is untouched


def test_unknown_sweep_or_parameter_is_refused_before_simulating(stub):
    model, meta = stub
    with pytest.raises(ValueError, match="unknown robustness sweep"):
        robustness.sweep("stairs", [0.1], model, meta, RobotSpec(), GaitSpec())
    with pytest.raises(ValueError, match=r"unknown parameters \['hieght'\]"):
        robustness.sweep("wall_distance", [0.1], model, meta, RobotSpec(), GaitSpec(), params={"hieght": 0.2})


def test_fixed_parameters_name_what_a_sweep_holds_fixed():
    assert (
        robustness_plots.fixed_parameters({"values": [0.1], "height": 0.25, "thickness": 0.1})
        == "height 25 cm, thickness 10 cm"
    )
    assert robustness_plots.fixed_parameters({"heights": [0.1], "distances": [0.2]}) == ""
    assert robustness_plots.fixed_parameters(None) == ""
