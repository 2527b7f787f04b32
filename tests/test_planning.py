"""Path planning over a traversability map: walls and gaps, heading awareness, unreachable
goals, exact costs, snapping, default endpoints and the figure.

No model is needed: each test builds a travmap result by hand, shaped as
:func:`traversability.travmap.traversability_map` returns it (probability[k, i, j] for the pose
at pixel (rows[i], cols[j]) facing yaw k * 2 pi / headings).
"""

import math

import numpy as np
import pytest
from matplotlib.figure import Figure

from traversability import frames
from traversability.planning import (
    cell_centres,
    default_endpoints,
    direction_probability,
    grid_extent,
    movement_graph,
    plan_path,
)
from traversability.plots import path_figure
from traversability.travmap import evaluation_grid, heading_yaws, orientation_free

RES = 0.02
STRIDE = 5
SPACING = RES * STRIDE  # metres between grid poses


def synthetic(n_rows: int, n_cols: int, headings: int = 4, fill: float = 0.9) -> tuple[dict, tuple[int, int]]:
    """A travmap result of uniform probability ``fill`` on a grid of n_rows x n_cols poses, and
    the heightmap shape it belongs to."""
    shape = (n_rows * STRIDE, n_cols * STRIDE)
    rows, cols = evaluation_grid(shape, STRIDE)
    probability = np.full((headings, len(rows), len(cols)), fill, dtype=np.float32)
    return {
        "probability": probability,
        "rows": rows,
        "cols": cols,
        "yaws": heading_yaws(headings),
        "resolution": np.float64(RES),
        "stride": np.int64(STRIDE),
    }, shape


def cell_xy(result: dict, shape, i: int, j: int) -> tuple[float, float]:
    x, y = frames.pixel_to_world(result["rows"][i], result["cols"][j], shape, RES)
    return float(x), float(y)


def steps_of(plan: dict) -> np.ndarray:
    return np.diff(plan["cells"], axis=0)


def assert_connected(plan: dict) -> None:
    steps = steps_of(plan)
    assert np.all(np.abs(steps).max(axis=1) == 1), "every step goes to one of the 8 neighbours"


def test_direction_probability_interpolates_circularly():
    values = np.array([0.0, 1.0, 0.5, 0.2])  # east, north, west, south
    yaws = heading_yaws(4)
    at = lambda theta: float(direction_probability(values, yaws, theta))  # noqa: E731
    assert at(0.0) == 0.0 and at(np.pi / 2) == 1.0 and at(np.pi) == 0.5
    assert at(np.pi / 4) == pytest.approx(0.5)  # NE: halfway between east and north
    assert at(3 * np.pi / 4) == pytest.approx(0.75)  # NW
    assert at(-np.pi / 4) == pytest.approx(0.1)  # SE wraps between south and east
    assert at(7 * np.pi / 4) == pytest.approx(0.1)
    # a direction along a heading reads that heading alone: a NaN neighbour does not leak in
    with_nan = np.array([0.7, np.nan, np.nan, np.nan])
    assert float(direction_probability(with_nan, yaws, np.arctan2(0.0, 1.0))) == pytest.approx(0.7)
    assert np.isnan(direction_probability(with_nan, yaws, np.pi / 4))
    # 8 headings: every grid move reads its own heading exactly
    eight = np.arange(8) / 10
    for k, (d_row, d_col) in enumerate([(0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1), (1, 0), (1, 1)]):
        assert float(direction_probability(eight, heading_yaws(8), np.arctan2(-d_row, d_col))) == eight[k]
    # one heading: the same value whatever the direction
    assert float(direction_probability(np.array([0.3]), heading_yaws(1), 2.0)) == pytest.approx(0.3)


def test_path_goes_through_the_gap_in_a_wall():
    result, shape = synthetic(20, 30)
    wall, gap = 15, (3, 4)
    result["probability"][:, :, wall] = 0.0
    result["probability"][:, gap[0] : gap[1] + 1, wall] = 0.9
    plan = plan_path(result, cell_xy(result, shape, 15, 5), cell_xy(result, shape, 15, 25), shape=shape)
    assert plan["reachable"], plan["message"]
    assert_connected(plan)
    in_wall = plan["cells"][plan["cells"][:, 1] == wall]
    assert len(in_wall) >= 1 and np.all((in_wall[:, 0] >= gap[0]) & (in_wall[:, 0] <= gap[1]))
    # the detour is real: longer than the straight line, every step allowed
    assert plan["length"] > 20 * SPACING
    assert np.all(plan["step_probability"] >= plan["min_probability"])
    assert plan["lowest_probability"] == pytest.approx(0.9)


@pytest.mark.parametrize(
    "heading, direction", [(0, (0, 1)), (1, (-1, 0)), (2, (0, -1)), (3, (1, 0))], ids=["east", "north", "west", "south"]
)
def test_a_blocked_heading_forces_diagonal_steps(heading, direction):
    """Facing one heading is never traversable, the others always are: the planner goes that
    way by diagonal zig-zags (4 headings: a diagonal reads the mean of its two neighbouring
    headings, 0.45) and never takes a straight step that way. An orientation-free planner
    sees a wall-to-wall zero and finds nothing; walking back is a straight, cheaper line.
    Each of the four headings, so that a swapped row sign or a turned yaw would show."""
    result, shape = synthetic(20, 20)
    result["probability"][heading] = 0.0
    d = np.array(direction)
    centre = np.array([10, 10])
    # 16 cells apart: an even count, so that the zig-zag comes back to its line
    a, b = cell_xy(result, shape, *(centre - 8 * d)), cell_xy(result, shape, *(centre + 8 * d))
    plan = plan_path(result, a, b, shape=shape, min_probability=0.3)
    assert plan["reachable"], plan["message"]
    assert_connected(plan)
    steps = steps_of(plan)
    assert not np.any(np.all(steps == d, axis=1)), "no straight step along the blocked heading"
    assert np.all(steps @ d == 1), "every step is a diagonal that makes progress"
    assert np.allclose(plan["step_probability"], 0.45)
    assert plan["length"] == pytest.approx(16 * math.sqrt(2) * SPACING)

    # the same map without heading: min over headings is 0 everywhere, so nothing moves
    free = dict(result, probability=orientation_free(result["probability"])[None], yaws=heading_yaws(1))
    assert not plan_path(free, a, b, shape=shape, min_probability=0.3)["reachable"]

    # moves are directed: back the other way is a straight line of 16 steps at p = 0.9, and cheaper
    back = plan_path(result, b, a, shape=shape, min_probability=0.3)
    assert back["reachable"] and np.all(steps_of(back) == -d)
    assert 0 < back["cost"] < plan["cost"]
    assert back["length"] == pytest.approx(16 * SPACING)


def test_cost_is_exact_and_the_path_optimal_on_uniform_ground():
    """With the same p in every direction (8 headings) the least cost is the octile distance
    times (1 + w * -log p) per metre."""
    p, w = 0.8, 3.0
    result, shape = synthetic(12, 15, headings=8, fill=p)
    plan = plan_path(
        result,
        cell_xy(result, shape, 1, 2),
        cell_xy(result, shape, 9, 13),
        shape=shape,
        risk_weight=w,
        min_probability=0.5,
    )
    octile = (8 * math.sqrt(2) + 3) * SPACING  # 8 diagonal then 3 straight steps
    assert plan["length"] == pytest.approx(octile)
    assert plan["cost"] == pytest.approx(octile * (1 - w * math.log(p)))
    assert_connected(plan)


def test_random_map_path_is_connected_and_its_cost_adds_up():
    rng = np.random.default_rng(7)
    result, shape = synthetic(15, 18)
    result["probability"][:] = rng.uniform(0.2, 1.0, result["probability"].shape)
    result["probability"][:, :2, :] = np.nan  # a border where no patch fits
    w = 1.5
    start, goal = cell_xy(result, shape, 13, 1), cell_xy(result, shape, 3, 16)
    plan = plan_path(result, start, goal, shape=shape, risk_weight=w, min_probability=0.3)
    assert plan["reachable"], plan["message"]
    assert_connected(plan)
    assert np.allclose(plan["xy"][0], start) and np.allclose(plan["xy"][-1], goal)
    # world, pixel and grid coordinates agree with each other (frames' convention)
    x, y = frames.pixel_to_world(plan["pixels"][:, 0], plan["pixels"][:, 1], shape, RES)
    assert np.allclose(plan["xy"], np.stack([x, y], axis=1))
    assert np.array_equal(plan["pixels"][:, 0], result["rows"][plan["cells"][:, 0]])
    # Dijkstra's total equals the sum of the documented step costs, from the reported p
    lengths = np.hypot(*np.diff(plan["xy"], axis=0).T)
    assert np.all(plan["step_probability"] >= 0.3)
    assert plan["cost"] == pytest.approx(np.sum(lengths * (1 - w * np.log(plan["step_probability"]))))
    assert plan["length"] == pytest.approx(lengths.sum())
    assert plan["cost"] >= plan["length"] >= math.dist(start, goal) - 1e-9
    assert np.all(plan["cells"][:, 0] >= 2), "never through the unknown border"
    # every stored edge costs at least its length, so no cost is negative or zero
    graph = movement_graph(result, w, 0.3)
    assert graph.nnz > 0 and graph.data.min() >= SPACING - 1e-12


def test_unreachable_goal_gives_a_flag_and_a_message():
    result, shape = synthetic(10, 20)
    result["probability"][:, :, 10] = 0.0  # a wall with no gap
    plan = plan_path(result, cell_xy(result, shape, 5, 2), cell_xy(result, shape, 5, 17), shape=shape)
    assert plan["reachable"] is False
    assert plan["xy"] is None and plan["cells"] is None and plan["step_probability"] is None
    assert plan["cost"] == math.inf and math.isnan(plan["length"])
    assert "No path" in plan["message"] and "min_probability=0.5" in plan["message"]
    # the 10 x 10 cells west of the wall, and the wall's cells, entered but never left
    assert "reaches 110 of 200" in plan["message"]

    # nothing traversable at all: still a flag and a message, not an exception
    result["probability"][:] = 0.1
    nothing = plan_path(result, (0.0, 0.0), (0.3, 0.0), shape=shape)
    assert nothing["reachable"] is False and nothing["start"] is None
    assert "cannot leave any cell" in nothing["message"]


def test_start_and_goal_snap_to_the_nearest_valid_cell():
    result, shape = synthetic(10, 10)
    x, y = cell_centres(result, shape)
    # between four cell centres but nearer cell (2, 3), and off the map beyond cell (9, 9)
    start = (x[3] - 0.3 * SPACING, y[2] + 0.1 * SPACING)
    goal = (x[9] + 1.0, y[9] - 1.0)
    plan = plan_path(result, start, goal, shape=shape)
    assert plan["reachable"]
    assert tuple(plan["cells"][0]) == (2, 3) and tuple(plan["cells"][-1]) == (9, 9)
    assert plan["snap_distance"][0] == pytest.approx(math.hypot(0.3, 0.1) * SPACING)
    assert plan["snap_distance"][1] == pytest.approx(math.sqrt(2))
    assert "moved" in plan["message"] and "start" in plan["message"] and "goal" in plan["message"]
    assert np.array_equal(plan["requested_start"], start)

    # a start inside a block no move leaves snaps out of it; a goal inside it stays
    # where it can be entered (the block's edge, moved into from outside)
    result["probability"][:, 3:8, 3:8] = 0.0
    inside = cell_xy(result, shape, 5, 5)
    out = plan_path(result, inside, cell_xy(result, shape, 0, 0), shape=shape)
    assert out["reachable"]
    i, j = out["cells"][0]
    assert not (3 <= i < 8 and 3 <= j < 8) and out["snap_distance"][0] == pytest.approx(3 * SPACING)
    into = plan_path(result, cell_xy(result, shape, 0, 0), inside, shape=shape)
    assert into["reachable"] and into["snap_distance"][1] == pytest.approx(2 * SPACING)

    # an exact cell centre is not moved, and start == goal is a path of one cell
    same = plan_path(result, cell_xy(result, shape, 1, 1), cell_xy(result, shape, 1, 1), shape=shape)
    assert same["reachable"] and same["snap_distance"] == (0.0, 0.0)
    assert len(same["xy"]) == 1 and same["cost"] == 0 and same["length"] == 0


def test_plan_needs_the_map_shape_and_sane_arguments():
    result, shape = synthetic(4, 4)
    with pytest.raises(ValueError, match="shape"):
        plan_path(result, (0, 0), (0.1, 0.1))
    assert plan_path(dict(result, shape=np.array(shape)), (0, 0), (0.1, 0.1))["reachable"]
    with pytest.raises(ValueError, match="risk_weight"):
        plan_path(result, (0, 0), (0.1, 0.1), shape=shape, risk_weight=-1)
    with pytest.raises(ValueError, match="start_xy"):
        plan_path(result, (np.nan, 0), (0.1, 0.1), shape=shape)
    with pytest.raises(ValueError, match="headings"):
        plan_path(dict(result, yaws=heading_yaws(2)), (0, 0), (0.1, 0.1), shape=shape)


def test_default_endpoints_are_far_apart_mutually_reachable_and_deterministic():
    result, shape = synthetic(16, 20)
    # a pocket in the south-west corner, walled off: the nearest-to-corner cell must not be in it
    result["probability"][:, 13, :4] = 0.0
    result["probability"][:, 13:, 3] = 0.0
    ends = default_endpoints(result, shape=shape)
    assert ends == default_endpoints(result, shape=shape)
    (sx, sy), (gx, gy) = ends
    assert sx + sy < gx + gy
    assert (sx, sy) != cell_xy(result, shape, 15, 0)
    assert (gx, gy) == cell_xy(result, shape, 0, 19)  # the NE corner is in the big region
    for a, b in ((ends[0], ends[1]), (ends[1], ends[0])):
        assert plan_path(result, a, b, shape=shape)["reachable"]
    result["probability"][:] = 0.0
    assert default_endpoints(result, shape=shape) is None


def test_path_figure_has_units_and_a_telling_title():
    result, shape = synthetic(20, 30)
    result["probability"][:, :, 15] = 0.0
    result["probability"][:, 3:5, 15] = 0.9
    heights = np.random.default_rng(0).normal(0, 0.01, shape)
    plan = plan_path(result, cell_xy(result, shape, 15, 5), cell_xy(result, shape, 15, 25), shape=shape)
    fig = path_figure(heights, RES, result, plan, "gap")
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert "(m)" in ax.get_xlabel() and "(m)" in ax.get_ylabel()
    assert ax.get_title().startswith("gap: Least-risk path from")
    assert f"{plan['length']:.1f} m" in ax.get_title() and "lowest step probability 0.90" in ax.get_title()
    assert ax.get_xlim() == pytest.approx(frames.map_extent(shape, RES)[:2])
    # the grid image covers exactly the evaluated cells, one spacing each
    assert grid_extent(result, shape) == pytest.approx(frames.map_extent(shape, RES))

    result["probability"][:, 3:5, 15] = 0.0
    blocked = plan_path(result, cell_xy(result, shape, 15, 5), cell_xy(result, shape, 15, 25), shape=shape)
    fig = path_figure(heights, RES, result, blocked, "")
    assert fig.axes[0].get_title().startswith("No path from")


def test_planning_is_pure_computation_and_the_report_pulls_no_simulator():
    # planning draws nothing (its figure is plots.path_figure), and the report scores the
    # repeatability walks without importing pybullet
    import subprocess
    import sys

    code = (
        "import sys, traversability.planning as p; assert 'matplotlib' not in sys.modules, 'planning'; "
        "import traversability.report; assert 'pybullet' not in sys.modules, 'report'"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
