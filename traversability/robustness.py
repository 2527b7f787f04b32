"""Robustness against the simulator (the thesis's section 6.3): crafted terrains, the model's
output on the patch cut from each, and the ground truth from walking the robot on that very
terrain in pybullet.

A crafted *terrain* is a small heightmap (about 2.6 x 1.6 m at the patch resolution) with the
robot's pose sensor at a known pose facing east (+x); the crafted *patch* is cut from that same
terrain by :class:`~traversability.patches.Cropper` at that pose, so that the model and the
simulator see the same ground by construction. The terrain's pixel grid is laid so that the
patch's pixels coincide with the map's (the crop is an exact shift, no interpolation blur).

Distances are measured along the heading from the pose sensor (the origin of the robot frame,
see :mod:`traversability.krock`), widths across it, heights above the ground under the sensor;
all in metres. The ground truth of one terrain is the advancement (:func:`trajectory.advancement`)
from the pose the robot has ``drop_first`` seconds after the gait starts (the same spawn lag the
dataset drops) to ``dt`` seconds later, averaged over a few runs with a small random jitter of
the spawn pose; the label is ``mean > threshold`` as for the dataset. Every terrain of a study
is walked from the same jittered spawns (common random numbers): near the robot's limits a
run's outcome hangs on where its feet land, and with draws of their own, two neighbouring
terrains of a sweep would differ by the draw as much as by the terrain.

Sweeps (``SWEEPS``): a wall at increasing distance, a wall of increasing height, the grid of wall
heights x distances, corridors of decreasing width and ramps of increasing maximum height.
"""

from __future__ import annotations

import inspect
import json
import logging
import math
import time

import numpy as np
import pandas as pd

from . import frames
from .inference import predict_patches
from .io import atomic_path
from .krock import GaitSpec, RobotSpec
from .patches import Cropper, PatchGeometry
from .simulation import Physics, StartOffset, flat_start_offset, simulate_ground_truth
from .study import DEFAULT_STUDY, SWEEPS, accuracy, decided, study_config  # noqa: F401  (DEFAULT_STUDY: part of this module's API)
from .study import undecided as count_undecided

log = logging.getLogger(__name__)


_EPS = 1e-6  # metres: a pixel centre this close to a face counts as on its far side

SWEEP_COLUMNS = [
    "probability",
    "predicted_advancement",
    "advancement_mean",
    "advancement_std",
    "runs",
    "failed",
    "start_shift",
    "label",
    "predicted_label",
    "correct",
    "decided",
]


# -- crafted terrains --------------------------------------------------------------------
# Laid out around a patch's pose sensor (distances ahead of it, widths across it), unlike the
# map recipes of the terrain package (wall, corridor, ramp: distances from the map centre): hence
# crafted_wall, crafted_corridor and crafted_ramp.


def _canvas(geometry: PatchGeometry, behind: float, ahead: float, width: float):
    """Flat heightmap holding the patch and the room the robot walks in, and the pose.

    Returns (heights zeros (rows, cols) float32, along (rows, cols), across (rows, cols),
    pose (x, y, yaw=0)): ``along`` and ``across`` are the pixel centres' coordinates in metres
    forward (east) of and to the left (north) of the pose sensor. The sensor's pixel position
    has the same fractional part as in the patch, so cropping is a whole-pixel shift.
    """
    res = geometry.resolution
    size = geometry.size
    # whole pixels of extra map behind the patch's left edge and beside it
    extra_behind = max(1, int(math.ceil((behind - geometry.behind) / res - 1e-6)))
    extra_side = max(1, int(math.ceil((width - size * res) / (2 * res) - 1e-6)))
    col = geometry.sensor_col + extra_behind
    rows = size + 2 * extra_side
    row = rows / 2 - 0.5  # centred across: y = 0
    cols = int(math.ceil(col + 0.5 + max(ahead, geometry.ahead + res) / res - 1e-6))
    x, y = frames.pixel_to_world(row, col, (rows, cols), res)
    rr, cc = np.mgrid[0:rows, 0:cols]
    wx, wy = frames.pixel_to_world(rr, cc, (rows, cols), res)
    pose = (float(x), float(y), 0.0)
    return np.zeros((rows, cols), dtype=np.float32), wx - pose[0], wy - pose[1], pose


def crafted_wall(
    distance: float,
    height: float,
    geometry: PatchGeometry,
    thickness: float = 0.1,
    behind: float = 1.4,
    ahead: float = 1.2,
    width: float = 1.6,
):
    """A wall across the whole map ahead of the robot.

    The wall's near face is ``distance`` metres ahead of the pose sensor, it is ``height``
    metres tall and ``thickness`` metres thick (pixels whose centre lies in
    ``[distance, distance + thickness)`` ahead). ``behind``, ``ahead`` and ``width`` are the
    least extent of the map around the sensor (metres); the patch always fits.
    Returns (heights (rows, cols) float32 metres, resolution m/px, pose (x, y, yaw) in world
    metres and radians, facing east).
    """
    heights, along, _, pose = _canvas(geometry, behind, ahead, width)
    # sweep values often fall on pixel centres: the tolerance keeps a centre on the face inside
    heights[(along >= distance - _EPS) & (along < distance + thickness - _EPS)] = height
    return heights, geometry.resolution, pose


def crafted_corridor(
    width: float,
    geometry: PatchGeometry,
    height: float = 0.3,
    thickness: float = 0.1,
    entrance: float = 0.2,
    behind: float = 1.4,
    ahead: float = 1.2,
    map_width: float = 1.6,
):
    """Two walls along the heading, their inner faces ``width / 2`` metres left and right of
    the pose sensor, ``height`` metres tall and ``thickness`` thick, from ``entrance`` metres
    ahead of the sensor to the end of the map.

    The robot cannot start inside a corridor narrower than its sprawling legs (about 55 cm
    from foot to foot): spawned behind, it is caught at the entrance before the measured window
    starts, 20 cm short of the patch's pose. The default entrance, just past the head and the
    front feet's reach, lets it reach the pose freely and meet the corridor within Δt, while
    the patch shows the corridor over most of the ground ahead.
    Returns (heights, resolution, pose) as :func:`crafted_wall`.
    """
    heights, along, across, pose = _canvas(geometry, behind, ahead, map_width)
    side = np.abs(across)
    heights[(along >= entrance - _EPS) & (side >= width / 2 - _EPS) & (side < width / 2 + thickness - _EPS)] = height
    return heights, geometry.resolution, pose


def crafted_ramp(
    max_height: float,
    geometry: PatchGeometry,
    start: float = 0.2,
    length: float = 0.5,
    behind: float = 1.4,
    ahead: float = 1.2,
    width: float = 1.6,
):
    """A ramp across the whole map: flat up to ``start`` metres ahead of the sensor, rising
    linearly to ``max_height`` metres over ``length`` metres, then a plateau at that height
    (the defaults reach the top inside the patch of the thesis's geometry).
    Returns (heights, resolution, pose) as :func:`crafted_wall`.
    """
    heights, along, _, pose = _canvas(geometry, behind, ahead, width)
    heights[:] = np.clip((along - start) / length, 0.0, 1.0) * max_height
    return heights, geometry.resolution, pose


def _terrain_function(kind: str):
    functions = {
        "wall_distance": crafted_wall,
        "wall_height": crafted_wall,
        "grid": crafted_wall,
        "corridor": crafted_corridor,
        "ramp": crafted_ramp,
    }
    if kind not in functions:
        raise ValueError(f"unknown robustness sweep {kind!r} (known: {', '.join(SWEEPS)})")
    return functions[kind]


def check_params(kind: str, params: dict | None) -> None:
    """Refuse fixed parameters that sweep ``kind`` does not take (a typo would otherwise be a
    TypeError deep inside a sweep)."""
    known = set(inspect.signature(_terrain_function(kind)).parameters) - {"geometry", *SWEEPS[kind]}
    unknown = sorted(set(params or {}) - known)
    if unknown:
        raise ValueError(f"robustness sweep {kind!r}: unknown parameters {unknown} (known: {sorted(known)})")


def crafted_terrain(kind: str, value, geometry: PatchGeometry, params: dict | None = None):
    """(heights, resolution, pose) of one point of sweep ``kind`` (see ``SWEEPS``): ``value`` is a
    number, or a (height, distance) pair for ``grid``; ``params`` the fixed ones of the kind
    (e.g. ``height`` of the wall-distance sweep)."""
    check_params(kind, params)
    params = dict(params or {})
    if kind == "wall_distance":
        return crafted_wall(float(value), float(params.pop("height", 0.25)), geometry, **params)
    if kind == "wall_height":
        return crafted_wall(float(params.pop("distance", 0.25)), float(value), geometry, **params)
    if kind == "grid":
        height, distance = value
        return crafted_wall(float(distance), float(height), geometry, **params)
    if kind == "corridor":
        return crafted_corridor(float(value), geometry, **params)
    return crafted_ramp(float(value), geometry, **params)


def crafted_patch(heights: np.ndarray, resolution: float, pose, geometry: PatchGeometry) -> np.ndarray:
    """The patch (size, size) float32, metres relative to the ground under the sensor, that
    the Cropper cuts at ``pose`` (the dataset's own crop)."""
    row, col = frames.world_to_pixel(pose[0], pose[1], heights.shape, resolution)
    return Cropper(heights, resolution, geometry, source="crafted terrain").crop(float(row), float(col), pose[2])


# -- the model on crafted patches -------------------------------------------------------


def model_outputs(model, meta: dict, patches: np.ndarray):
    """(probability, predicted advancement) float64 for patches (N, size, size) in metres: a
    classification model gives the probability of traversable (NaN advancement), a
    regression model the advancement in metres (NaN probability); see
    :func:`traversability.inference.predict_patches`."""
    score = predict_patches(model, patches).astype(np.float64)
    nan = np.full(len(score), np.nan)
    if meta.get("task", "classification") == "classification":
        return score, nan
    return nan, score


# -- sweeps -----------------------------------------------------------------------------


def sweep_terrains(kind: str, values, geometry: PatchGeometry, params: dict | None = None):
    """(terrains [(heights, resolution, pose)], patches (N, size, size) float32) of a sweep."""
    terrains = [crafted_terrain(kind, value, geometry, params) for value in values]
    patches = (
        np.stack([crafted_patch(h, r, p, geometry) for h, r, p in terrains])
        if terrains
        else np.empty((0, geometry.size, geometry.size), dtype=np.float32)
    )
    return terrains, patches


# the simulator's columns of a sweep's table: what walking the crafted terrains gives, before any model
WALK_COLUMNS = SWEEP_COLUMNS[2:7]


def walk_sweep(
    kind: str,
    values,
    geometry: PatchGeometry,
    robot: RobotSpec,
    gait: GaitSpec,
    physics: Physics = Physics(),
    dt: float = 2.0,
    runs: int = 3,
    seed: int = 0,
    params: dict | None = None,
    drop_first: float = 1.0,
    offset: StartOffset | None = None,
    position_jitter: float = 0.02,
    yaw_jitter: float = 0.05,
    urdf_path: str | None = None,
):
    """The simulator on every crafted terrain of sweep ``kind``: (table, patches), the table
    one row per value with the kind's parameter columns (``SWEEPS[kind]``) then
    ``WALK_COLUMNS``, the patches (N, size, size) float32 that the dataset's crop cuts from
    each terrain. No model: a sweep is walked once and scored by any model
    (:func:`score_sweep`)."""
    check_params(kind, params)
    values = [tuple(v) for v in values] if kind == "grid" else [float(v) for v in values]
    if offset is None:
        offset = flat_start_offset(robot, gait, physics, drop_first, geometry.resolution, urdf_path)
    terrains, patches = sweep_terrains(kind, values, geometry, params)
    rows = []
    for (heights, resolution, pose), value in zip(terrains, values):
        truth = simulate_ground_truth(
            heights,
            resolution,
            pose,
            robot,
            gait,
            physics,
            dt,
            runs,
            seed,
            drop_first,
            offset,
            position_jitter,
            yaw_jitter,
            urdf_path,
        )
        shifts = truth["start_shift"][np.isfinite(truth["start_shift"])]
        rows.append(
            {
                **dict(zip(SWEEPS[kind], value if kind == "grid" else (value,))),
                "advancement_mean": truth["mean"],
                "advancement_std": truth["std"],
                "runs": runs,
                "failed": truth["failed"],
                "start_shift": float(shifts.mean()) if len(shifts) else float("nan"),
            }
        )
        log.info(
            "%s %s: advancement %.3f +- %.3f m (%d failed)", kind, value, truth["mean"], truth["std"], truth["failed"]
        )
    return pd.DataFrame(rows, columns=[*SWEEPS[kind], *WALK_COLUMNS]), patches


def score_sweep(walks: pd.DataFrame, kind: str, patches: np.ndarray, model, meta: dict, threshold: float | None = None):
    """A walked sweep (:func:`walk_sweep`'s table and patches) scored by ``model``: the table
    of :func:`sweep`. ``threshold`` (metres) defaults to the model's
    ``meta["patch"]["threshold"]``."""
    if threshold is None:
        threshold = float(meta["patch"]["threshold"])
    probability, predicted = model_outputs(model, meta, patches)
    table = walks.reset_index(drop=True).copy()
    table.insert(len(SWEEPS[kind]), "probability", probability)
    table.insert(len(SWEEPS[kind]) + 1, "predicted_advancement", predicted)
    mean = table["advancement_mean"]
    table["label"] = (mean > threshold).astype("Int8").mask(mean.isna())
    is_classifier = meta.get("task", "classification") == "classification"
    table["predicted_label"] = ((probability > 0.5) if is_classifier else (predicted > threshold)).astype(np.int8)
    table["correct"] = (table["label"] == table["predicted_label"]).astype("Int8")
    completed = table["runs"].to_numpy(dtype=float) - table["failed"].to_numpy(dtype=float)
    table["decided"] = decided(mean.to_numpy(dtype=float), table["advancement_std"], completed, threshold)
    return table[[*SWEEPS[kind], *SWEEP_COLUMNS]]


def sweep(
    kind: str,
    values,
    model,
    meta: dict,
    robot: RobotSpec,
    gait: GaitSpec,
    physics: Physics = Physics(),
    dt: float = 2.0,
    runs: int = 3,
    seed: int = 0,
    params: dict | None = None,
    drop_first: float = 1.0,
    offset: StartOffset | None = None,
    position_jitter: float = 0.02,
    yaw_jitter: float = 0.05,
    threshold: float | None = None,
    urdf_path: str | None = None,
    return_patches: bool = False,
):
    """Model and simulator on every crafted terrain of sweep ``kind`` (see ``SWEEPS``):
    :func:`walk_sweep` then :func:`score_sweep`.

    ``values`` are numbers (metres), or (height, distance) pairs for ``grid``; ``params`` the
    kind's fixed parameters (see ``DEFAULT_STUDY``). ``threshold`` (metres) defaults to the
    model's ``meta["patch"]["threshold"]``. Every terrain is simulated with ``seed``: the same
    jittered spawns on each (see the module docstring).

    Returns a DataFrame, one row per value: the kind's parameter columns (``SWEEPS[kind]``),
    then ``SWEEP_COLUMNS``: probability (classification models) or predicted_advancement
    (regression, metres), advancement_mean and advancement_std (metres, over completed runs),
    runs, failed, start_shift (mean metres the actual start lay ahead of the patch's pose),
    label (simulator: mean advancement > threshold; <NA> if no run completed),
    predicted_label (probability > 0.5, or predicted advancement > threshold), correct
    (<NA> without a label) and decided (the runs' mean lies more than two standard errors from
    the threshold: :func:`study.decided`). With ``return_patches`` also the patches (N, size, size).
    """
    geometry = PatchGeometry.from_dict(meta["patch"])
    walks, patches = walk_sweep(
        kind,
        values,
        geometry,
        robot,
        gait,
        physics,
        dt,
        runs,
        seed,
        params,
        drop_first,
        offset,
        position_jitter,
        yaw_jitter,
        urdf_path,
    )
    table = score_sweep(walks, kind, patches, model, meta, threshold)
    return (table, patches) if return_patches else table


def _sweep_values(kind: str, spec: dict):
    """(values, fixed params) of one sweep's config entry."""
    spec = dict(spec)
    values = spec.pop("values", None)
    if kind == "grid":
        heights, distances = spec.pop("heights", ()), spec.pop("distances", ())
        if values is None:
            values = [(h, d) for h in heights for d in distances]
    return values, spec


def robustness_walks(
    geometry: PatchGeometry,
    robot: RobotSpec,
    gait: GaitSpec,
    physics: Physics = Physics(),
    dt: float = 2.0,
    config: dict | None = None,
    urdf_path: str | None = None,
) -> dict:
    """Every sweep of the study (``config``, see :func:`study_config`) walked in the
    simulator, no model: ``tables`` {kind: :func:`walk_sweep` table}, ``patches`` {kind:
    (N, size, size) float32}, ``offset`` (the measured :class:`StartOffset` as a dict),
    ``seconds`` (wall time per sweep), ``geometry`` (the patches' ``PatchGeometry.to_dict``),
    ``dt`` and ``config`` (the merged config). :func:`robustness_study` scores it; saved by
    :func:`write_walks`, so that a new model does not walk the study again."""
    config = study_config(config)
    drop_first = float(config["drop_first"])
    jitter = config.get("jitter") or {}
    offset = flat_start_offset(robot, gait, physics, drop_first, geometry.resolution, urdf_path)
    tables, patches, seconds = {}, {}, {}
    for kind in SWEEPS:
        if not config.get(kind):
            continue
        values, params = _sweep_values(kind, config[kind])
        started = time.perf_counter()
        tables[kind], patches[kind] = walk_sweep(
            kind,
            values,
            geometry,
            robot,
            gait,
            physics,
            dt,
            int(config["runs"]),
            seed=int(config["seed"]),
            params=params,
            drop_first=drop_first,
            offset=offset,
            position_jitter=float(jitter.get("position", 0.02)),
            yaw_jitter=float(jitter.get("yaw", 0.05)),
            urdf_path=urdf_path,
        )
        seconds[kind] = time.perf_counter() - started
        log.info("sweep %s: %d terrains walked in %.1f s", kind, len(values), seconds[kind])
    return {
        "tables": tables,
        "patches": patches,
        "offset": {"forward": offset.forward, "left": offset.left, "yaw": offset.yaw},
        "seconds": seconds,
        "geometry": geometry.to_dict(),
        "dt": dt,
        "config": config,
    }


def write_walks(walks: dict, path) -> None:
    """:func:`robustness_walks`' result as one ``.npz`` (atomically): each sweep's table as
    columns, its patches, and the rest as JSON."""
    arrays = {}
    for kind, table in walks["tables"].items():
        for column in table.columns:
            arrays[f"{kind}/{column}"] = table[column].to_numpy()
        arrays[f"{kind}/patches"] = walks["patches"][kind]
    rest = {key: walks[key] for key in ("offset", "seconds", "geometry", "dt", "config")}
    rest["sweeps"] = {kind: list(table.columns) for kind, table in walks["tables"].items()}
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as handle:
            np.savez(handle, meta=np.array(json.dumps(rest)), **arrays)


def read_walks(path) -> dict:
    """The walks :func:`write_walks` saved at ``path``."""
    with np.load(path, allow_pickle=False) as data:
        walks = json.loads(str(data["meta"]))
        walks["tables"] = {
            kind: pd.DataFrame({column: data[f"{kind}/{column}"] for column in columns})
            for kind, columns in walks.pop("sweeps").items()
        }
        walks["patches"] = {kind: data[f"{kind}/patches"] for kind in walks["tables"]}
    return walks


def robustness_study(
    model,
    meta: dict,
    robot: RobotSpec | None = None,
    gait: GaitSpec | None = None,
    physics: Physics = Physics(),
    dt: float = 2.0,
    config: dict | None = None,
    urdf_path: str | None = None,
    walks: dict | None = None,
) -> dict:
    """Every sweep of the study scored by ``model``: the ``walks`` of
    :func:`robustness_walks` (walked here from ``config`` with ``robot`` and ``gait`` when
    None), each scored by :func:`score_sweep`.

    Returns a dict: ``tables`` {kind: DataFrame of :func:`sweep`}, ``patches`` {kind: (N, size,
    size) float32 metres}, ``accuracy`` {kind: float, "all": over every row},
    ``decided_accuracy`` (the same over the terrains the simulator decides, :func:`study.decided`)
    and ``undecided`` {kind: how many labelled terrains it leaves undecided}, ``threshold``,
    ``dt``, ``resolution`` (m/px of the patches), ``sensor`` (metres from a patch's left edge to
    the pose sensor), ``offset`` (the measured :class:`StartOffset` as a dict), ``config`` (the merged
    config) and ``seconds`` (wall time of walking each sweep).
    """
    geometry = PatchGeometry.from_dict(meta["patch"])
    if walks is None:
        if robot is None or gait is None:
            raise ValueError("robustness_study needs the study's walks, or a robot and a gait to walk it")
        walks = robustness_walks(geometry, robot, gait, physics, dt, config, urdf_path)
    elif PatchGeometry.from_dict(walks["geometry"]) != geometry:
        raise ValueError(
            f"the study was walked with patches of {walks['geometry']}, the model takes {geometry.to_dict()}"
        )
    threshold = float(meta["patch"]["threshold"])
    tables = {
        kind: score_sweep(table, kind, walks["patches"][kind], model, meta, threshold)
        for kind, table in walks["tables"].items()
    }
    for kind, table in tables.items():
        log.info("sweep %s: accuracy %.2f", kind, accuracy(table))
    scores = {kind: accuracy(table) for kind, table in tables.items()}
    everything = pd.concat(tables.values(), ignore_index=True) if tables else None
    scores["all"] = accuracy(everything) if tables else float("nan")
    on_decided = {kind: accuracy(table, decided_only=True) for kind, table in tables.items()}
    on_decided["all"] = accuracy(everything, decided_only=True) if tables else float("nan")
    undecided = {kind: count_undecided(table) for kind, table in tables.items()}
    undecided["all"] = sum(undecided.values())
    return {
        "tables": tables,
        "patches": walks["patches"],
        "accuracy": scores,
        "decided_accuracy": on_decided,
        "undecided": undecided,
        "threshold": threshold,
        "dt": walks["dt"],
        "resolution": geometry.resolution,
        "sensor": geometry.behind,
        "offset": walks["offset"],
        "config": walks["config"],
        "seconds": walks["seconds"],
    }
