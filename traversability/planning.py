"""Least-cost paths over a heading-aware traversability map (:mod:`traversability.travmap`).

The graph: one node per pose of the strided grid of a :func:`~traversability.travmap.traversability_map`
result (grid cell ``(i, j)`` is the pose at map pixel ``(rows[i], cols[j])``, node ``i * len(cols) + j``),
and a directed edge to each of the 8 neighbours. A move from cell a to its neighbour b in world
direction theta (radians, 0 = east, counter-clockwise, see :mod:`traversability.frames`) costs

    length (m) * (1 + risk_weight * -log p)

where ``p`` is the probability of traversing from the pose at a facing theta
(:func:`direction_probability`). The cost is that of a move, not of a cell: the same two cells
cost differently one way and the other (uphill and downhill, towards a step or away from it),
which is the point of a heading-aware map. ``-log p`` summed along a path is ``-log`` of the
product of the step probabilities, so ``risk_weight`` prices risk in metres: with risk weight w,
each metre walked at probability p costs as much as ``w * -log p`` extra metres walked at p = 1.
Moves with p below ``min_probability``, or p unknown (NaN: the patch does not fit in the map),
are not edges at all.

Shortest paths come from :func:`scipy.sparse.csgraph.dijkstra`. Nothing here needs a model: the
input is the result dict of ``traversability_map`` (or one built by hand, as the tests do).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from . import frames

DEFAULT_RISK_WEIGHT = 2.0
# the classification threshold: a move the model predicts to fail is not taken at all
DEFAULT_MIN_PROBABILITY = 0.5
# (d_row, d_col) in grid cells of the 8 moves, counter-clockwise from east
MOVES = ((0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1), (1, 0), (1, 1))
# an interpolation weight this close to 0 or 1 is a direction that *is* a heading: take that
# heading alone, so that float error in atan2 cannot mix in a NaN neighbour
WEIGHT_TOLERANCE = 1e-9


# ----------------------------------------------------------------------------------- geometry


def _grid(result: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """(probability float64 (K, G, C), yaws (K,), rows (G,), cols (C,) in map pixels,
    resolution m/px) of a travmap result, checked for consistent shapes."""
    probability = np.asarray(result["probability"], dtype=float)
    yaws = np.asarray(result["yaws"], dtype=float).reshape(-1)
    rows = np.asarray(result["rows"], dtype=float).reshape(-1)
    cols = np.asarray(result["cols"], dtype=float).reshape(-1)
    resolution = float(result["resolution"])
    if probability.ndim != 3 or probability.shape != (len(yaws), len(rows), len(cols)):
        raise ValueError(
            f"travmap probability has shape {probability.shape}; expected (headings, rows, cols) = "
            f"({len(yaws)}, {len(rows)}, {len(cols)}) from its yaws, rows and cols"
        )
    if not resolution > 0:
        raise ValueError(f"travmap resolution must be positive, got {resolution}")
    return probability, yaws, rows, cols, resolution


def _map_shape(result: dict, shape) -> tuple[int, int]:
    """The heightmap's (rows, cols) in pixels: ``shape`` if given, else ``result["shape"]``.
    Needed to place the grid in world coordinates (the world origin is the map centre)."""
    if shape is None:
        shape = result.get("shape")
    if shape is None:
        raise ValueError(
            "plan needs the heightmap's shape (rows, cols) in pixels to convert between world "
            "metres and the travmap grid: pass shape=heights.shape (the travmap result holds "
            "no 'shape')"
        )
    shape = tuple(int(v) for v in np.asarray(shape).reshape(-1))
    if len(shape) != 2:
        raise ValueError(f"shape must be (rows, cols), got {shape}")
    return shape


def cell_centres(result: dict, shape) -> tuple[np.ndarray, np.ndarray]:
    """World coordinates (metres) of the grid cells' poses: ``x`` (len(cols),) east and
    ``y`` (len(rows),) north, for a heightmap of ``shape`` (rows, cols) px."""
    _, _, rows, cols, resolution = _grid(result)
    x, _ = frames.pixel_to_world(np.zeros_like(cols), cols, shape, resolution)
    _, y = frames.pixel_to_world(rows, np.zeros_like(rows), shape, resolution)
    return x, y


def _spacing(centres: np.ndarray, fallback: float) -> float:
    return float(centres[1] - centres[0]) if len(centres) > 1 else float(fallback)


def grid_extent(result: dict, shape) -> tuple[float, float, float, float]:
    """(west, east, south, north) world edges (m) of the grid drawn as an image whose cells are
    centred on their poses, each one grid spacing wide (``imshow(extent=...)``)."""
    _, _, rows, cols, resolution = _grid(result)
    stride = float(result.get("stride", 1))
    half_r, half_c = _spacing(rows, stride) / 2, _spacing(cols, stride) / 2
    west, north = frames.pixel_to_world(rows[0] - half_r, cols[0] - half_c, shape, resolution)
    east, south = frames.pixel_to_world(rows[-1] + half_r, cols[-1] + half_c, shape, resolution)
    return float(west), float(east), float(south), float(north)


# ----------------------------------------------------------------------------------- the graph


def direction_probability(probability, yaws, theta) -> np.ndarray:
    """Probability of traversing towards world direction ``theta`` (radians, 0 = east,
    counter-clockwise), float64 of shape ``probability.shape[1:]``.

    ``probability``: (K, ...) per heading, heading k facing ``yaws[k]``; ``theta`` broadcasts
    to ``probability.shape[1:]``. Linear interpolation, circular in angle, between the two
    headings that bracket theta; a theta along a heading takes that heading's value alone (so
    with 8 headings, or any multiple of 8, the 8 grid moves each read one heading exactly; with
    4 headings a diagonal move reads the mean of its two neighbours). NaN where a heading with
    non-zero weight is NaN. One heading: its value for every direction.
    """
    probability = np.asarray(probability, dtype=float)
    yaws = np.mod(np.asarray(yaws, dtype=float).reshape(-1), 2 * np.pi)
    headings = len(yaws)
    if headings < 1 or probability.shape[0] != headings:
        raise ValueError(f"probability has {probability.shape[0]} headings but yaws has {headings}")
    theta = np.broadcast_to(np.mod(np.asarray(theta, dtype=float), 2 * np.pi), probability.shape[1:])
    order = np.argsort(yaws, kind="stable")
    ordered, values = yaws[order], probability[order]
    # the first heading strictly counter-clockwise of theta, and the one before it (both wrap)
    upper = np.searchsorted(ordered, theta, side="right") % headings
    lower = (upper - 1) % headings
    gap = np.mod(ordered[upper] - ordered[lower], 2 * np.pi)
    gap = np.where(gap > 0, gap, 2 * np.pi)  # one heading (or duplicates): a full turn
    weight = np.mod(theta - ordered[lower], 2 * np.pi) / gap
    low = np.take_along_axis(values, lower[None], axis=0)[0]
    high = np.take_along_axis(values, upper[None], axis=0)[0]
    mixed = (1 - weight) * low + weight * high
    return np.where(weight <= WEIGHT_TOLERANCE, low, np.where(weight >= 1 - WEIGHT_TOLERANCE, high, mixed))


def _check_weights(risk_weight: float, min_probability: float) -> None:
    if not (np.isfinite(risk_weight) and risk_weight >= 0):
        raise ValueError(f"risk_weight must be a finite number >= 0, got {risk_weight}")
    if not 0 <= min_probability <= 1:
        raise ValueError(f"min_probability must lie in [0, 1], got {min_probability}")


def movement_graph(
    result: dict, risk_weight: float = DEFAULT_RISK_WEIGHT, min_probability: float = DEFAULT_MIN_PROBABILITY
) -> csr_matrix:
    """The directed 8-connected move graph of a travmap result: a (G*C, G*C) CSR matrix whose
    entry [a, b] is the cost of the move from node a to node b (node = i * C + j for grid cell
    (i, j)), see the module docstring. Only allowed moves are stored (p finite, p > 0 and
    p >= ``min_probability``); every stored cost is > 0 (at least the move's length in metres)."""
    _check_weights(risk_weight, min_probability)
    probability, yaws, rows, cols, resolution = _grid(result)
    _, n_rows, n_cols = probability.shape
    node = np.arange(n_rows * n_cols).reshape(n_rows, n_cols)
    sources, targets, costs = [], [], []
    for d_i, d_j in MOVES:
        # the source cells whose neighbour (i + d_i, j + d_j) lies on the grid
        i0, i1 = max(0, -d_i), n_rows - max(0, d_i)
        j0, j1 = max(0, -d_j), n_cols - max(0, d_j)
        if i0 >= i1 or j0 >= j1:
            continue
        # offsets in pixels from the actual grid coordinates, so that any spacing is honoured
        d_row = rows[i0 + d_i : i1 + d_i] - rows[i0:i1]
        d_col = cols[j0 + d_j : j1 + d_j] - cols[j0:j1]
        d_row, d_col = np.meshgrid(d_row, d_col, indexing="ij")
        theta = np.arctan2(-d_row, d_col)  # world y grows northwards, i.e. towards row 0
        p = direction_probability(probability[:, i0:i1, j0:j1], yaws, theta)
        allowed = np.isfinite(p) & (p > 0) & (p >= min_probability)
        length = np.hypot(d_row, d_col)[allowed] * resolution
        sources.append(node[i0:i1, j0:j1][allowed])
        targets.append(node[i0 + d_i : i1 + d_i, j0 + d_j : j1 + d_j][allowed])
        costs.append(length * (1 + risk_weight * -np.log(p[allowed])))
    count = n_rows * n_cols
    if not sources:
        return csr_matrix((count, count))
    # each (source, target) pair occurs once (one move per offset), so nothing is summed here
    return csr_matrix((np.concatenate(costs), (np.concatenate(sources), np.concatenate(targets))), shape=(count, count))


# ----------------------------------------------------------------------------------- planning


def _point(xy, name: str) -> np.ndarray:
    point = np.asarray(xy, dtype=float).reshape(-1)
    if point.shape != (2,) or not np.all(np.isfinite(point)):
        raise ValueError(f"{name} must be a finite world point (x east, y north) in metres, got {xy!r}")
    return point


def format_point(xy) -> str:
    """A world point (x, y) in metres as a reader sees it: ``(1.20, -0.35) m``."""
    return f"({xy[0]:.2f}, {xy[1]:.2f}) m"


def _snap(point: np.ndarray, valid: np.ndarray, xx: np.ndarray, yy: np.ndarray) -> tuple[int, float]:
    """Node of the valid cell nearest ``point`` (ties: the first in row-major order) and its
    distance in metres; (-1, inf) when no cell is valid."""
    if not valid.any():
        return -1, math.inf
    distance = np.hypot(xx.ravel() - point[0], yy.ravel() - point[1])
    distance = np.where(valid, distance, np.inf)
    best = int(np.argmin(distance))
    return best, float(distance[best])


def _snap_note(name: str, requested, cell, distance: float, kind: str) -> str:
    if distance < 1e-9:
        return f"{name} on the grid cell at {format_point(cell)}"
    return (
        f"{name} {format_point(requested)} moved {distance:.2f} m to the nearest grid cell {kind}, {format_point(cell)}"
    )


def plan_path(
    result: dict,
    start_xy,
    goal_xy,
    *,
    shape=None,
    risk_weight: float = DEFAULT_RISK_WEIGHT,
    min_probability: float = DEFAULT_MIN_PROBABILITY,
) -> dict:
    """Least-cost path from ``start_xy`` to ``goal_xy`` over the heading-aware travmap ``result``.

    ``start_xy``, ``goal_xy``: world points (x east, y north) in metres. ``shape``: the heightmap's
    (rows, cols) in pixels, which places the grid in the world (default ``result["shape"]``).
    The start snaps to the nearest grid cell with an allowed move out of it, the goal to the
    nearest with an allowed move into it; ``message`` says where each landed and how far away.

    Returns a dict:

    * ``reachable``: bool; ``message``: one line for a reader, also when nothing is reachable;
    * ``requested_start``, ``requested_goal``: the points asked for, (2,) m;
      ``start``, ``goal``: the snapped cells' poses, (2,) m (None if no cell is valid);
      ``snap_distance``: (start, goal) m moved by the snapping;
    * ``xy``: (N, 2) world metres of the path's poses, start to goal; ``pixels``: (N, 2) int
      (row, col) heightmap pixels; ``cells``: (N, 2) int (i, j) grid indices;
    * ``step_probability``: (N - 1,) probability of traversing of each step (the p its cost
      used); ``lowest_probability``: their minimum (NaN for a path of one cell);
    * ``cost``: total cost (from Dijkstra, in "risk-weighted metres"); ``length``: metres walked;
    * ``risk_weight``, ``min_probability``: as given.

    When the goal is unreachable ``reachable`` is False, ``cost`` is inf, ``length`` and
    ``lowest_probability`` NaN and the path entries None; nothing is raised. Raises ValueError
    only for malformed input (points, weights, a result without a consistent shape).
    """
    start, goal = _point(start_xy, "start_xy"), _point(goal_xy, "goal_xy")
    shape = _map_shape(result, shape)
    probability, yaws, rows, cols, resolution = _grid(result)
    graph = movement_graph(result, risk_weight, min_probability)
    x, y = cell_centres(result, shape)
    xx, yy = np.meshgrid(x, y)  # (G, C), as the nodes
    n_cols = len(cols)
    plan = {
        "reachable": False,
        "requested_start": start,
        "requested_goal": goal,
        "start": None,
        "goal": None,
        "snap_distance": (math.inf, math.inf),
        "xy": None,
        "pixels": None,
        "cells": None,
        "step_probability": None,
        "lowest_probability": math.nan,
        "cost": math.inf,
        "length": math.nan,
        "risk_weight": float(risk_weight),
        "min_probability": float(min_probability),
    }

    leaves = np.diff(graph.indptr) > 0  # an allowed move out
    entered = np.bincount(graph.indices, minlength=graph.shape[0]) > 0  # an allowed move in
    s, s_distance = _snap(start, leaves, xx, yy)
    g, g_distance = _snap(goal, entered, xx, yy)
    if s < 0:
        plan["message"] = (
            f"No path: no move on the map has a probability of traversing of at least "
            f"min_probability={min_probability:g}, so the robot cannot leave any cell."
        )
        return plan
    if np.array_equal(start, goal):
        g, g_distance = s, s_distance  # no move needed: the start's cell is the goal, entered or not
    start_cell = np.array([xx.flat[s], yy.flat[s]])
    goal_cell = np.array([xx.flat[g], yy.flat[g]]) if g >= 0 else None
    plan.update(start=start_cell, goal=goal_cell, snap_distance=(s_distance, g_distance))
    snapped = _snap_note("start", start, start_cell, s_distance, "it can leave")
    if goal_cell is not None:
        snapped += "; " + _snap_note("goal", goal, goal_cell, g_distance, "that can be entered")

    distance, predecessors = dijkstra(graph, directed=True, indices=s, return_predecessors=True)
    if g < 0 or not np.isfinite(distance[g]):
        reached = int(np.isfinite(distance).sum())
        plan["message"] = (
            f"No path from {format_point(start)} to {format_point(goal)}: every route needs a move "
            f"with a probability of traversing below min_probability={min_probability:g} or unknown; "
            f"the start reaches {reached} of {graph.shape[0]} grid cells ({snapped})."
        )
        return plan

    nodes = [g]
    while nodes[-1] != s:  # predecessors lead back from the goal to the start
        nodes.append(int(predecessors[nodes[-1]]))
    nodes = np.array(nodes[::-1])
    cells = np.stack([nodes // n_cols, nodes % n_cols], axis=1)
    pixels = np.stack([rows[cells[:, 0]], cols[cells[:, 1]]], axis=1)
    xy = np.stack([xx.flat[nodes], yy.flat[nodes]], axis=1)
    d_row, d_col = np.diff(pixels[:, 0]), np.diff(pixels[:, 1])
    # the p each step's cost used: the source cell's probability towards the step's direction
    steps = direction_probability(probability[:, cells[:-1, 0], cells[:-1, 1]], yaws, np.arctan2(-d_row, d_col))
    length = float(np.hypot(d_row, d_col).sum() * resolution)
    lowest = float(steps.min()) if len(steps) else math.nan
    plan.update(
        reachable=True,
        xy=xy,
        pixels=np.rint(pixels).astype(int),
        cells=cells,
        step_probability=steps,
        lowest_probability=lowest,
        cost=float(distance[g]),
        length=length,
    )
    plan["message"] = (
        f"Path from {format_point(start_cell)} to {format_point(goal_cell)}: {length:.2f} m in "
        f"{len(steps)} steps, cost {plan['cost']:.2f}, lowest step probability {lowest:.2f} "
        f"({snapped})."
    )
    return plan


def default_endpoints(result: dict, *, shape=None, min_probability: float = DEFAULT_MIN_PROBABILITY):
    """A start and a goal for a map whose config names none: ((x, y), (x, y)) world metres, or
    None when no two grid cells can reach each other.

    Both lie in the largest set of cells that can all reach one another (the largest strongly
    connected component of :func:`movement_graph` at ``min_probability``), so a path exists
    both ways; the start is its cell farthest south-west along the map diagonal (least x + y),
    the goal its cell farthest north-east (largest x + y). Ties go to the first cell in
    row-major order (north first, then west), so the answer is deterministic.
    """
    shape = _map_shape(result, shape)
    graph = movement_graph(result, 0.0, min_probability)  # connectivity only: the costs do not matter
    count, labels = connected_components(graph, directed=True, connection="strong")
    sizes = np.bincount(labels, minlength=count)
    largest = int(np.argmax(sizes))
    if sizes[largest] < 2:
        return None
    x, y = cell_centres(result, shape)
    xx, yy = np.meshgrid(x, y)
    along = np.where(labels == largest, (xx + yy).ravel(), np.nan)
    s, g = int(np.nanargmin(along)), int(np.nanargmax(along))
    return (float(xx.flat[s]), float(yy.flat[s])), (float(xx.flat[g]), float(yy.flat[g]))
