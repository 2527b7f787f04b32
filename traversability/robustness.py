"""Robustness against the simulator (the thesis's section 6.3): crafted terrains, the model's
output on the patch cut from each, and the ground truth from walking the robot on that very
terrain in pybullet.

A crafted *terrain* is a small heightmap (about 2.6 x 1.6 m at the patch resolution) with the
robot's pose sensor at a known pose facing east (+x); the crafted *patch* is cut from that same
terrain by :class:`~traversability.patches.Cropper` at that pose, so that the model and the
simulator see the same ground by construction. The terrain's pixel grid is laid so that the
patch's pixels coincide with the map's (the crop is an exact shift, no interpolation blur).

Distances are measured along the heading from the pose sensor (the origin of the robot frame,
see :mod:`traversability.robot`), widths across it, heights above the ground under the sensor;
all in metres. The ground truth of one terrain is the advancement (:func:`trajectory.advancement`)
from the pose the robot has ``drop_first`` seconds after the gait starts (the same spawn lag the
dataset drops) to ``dt`` seconds later, averaged over a few runs with a small random jitter of
the spawn pose; the label is ``mean > threshold`` as for the dataset. Every terrain of a study
is walked from the same jittered spawns (common random numbers): near the robot's limits a
run's outcome hangs on where its feet land, and with draws of their own, two neighbouring
terrains of a sweep would differ by the draw as much as by the terrain.

Sweeps (``KINDS``): a wall at increasing distance, a wall of increasing height, the grid of wall
heights x distances, corridors of decreasing width and ramps of increasing maximum height.
"""

from __future__ import annotations

import inspect
import logging
import math
import time

import numpy as np
import pandas as pd
import torch
from matplotlib.colors import TwoSlopeNorm
from matplotlib.patches import Rectangle

from . import frames
from .inference import predict_patches
from .patches import Cropper, PatchGeometry
from .plots import TRAVERSABILITY_CMAP, plt  # plots selects the Agg backend before pyplot
from .robot import GaitSpec, RobotSpec
from .simulation import Physics, StartOffset, flat_start_offset, simulate_ground_truth
from .study import DEFAULT_STUDY, KINDS, study_config  # noqa: F401  (DEFAULT_STUDY: part of this module's API)

log = logging.getLogger(__name__)


_EPS = 1e-6  # metres: a pixel centre this close to a face counts as on its far side

TABLE_COLUMNS = ["probability", "predicted_advancement", "advancement_mean", "advancement_std", "runs", "failed",
                 "start_shift", "label", "predicted_label", "correct"]


# -- crafted terrains --------------------------------------------------------------------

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
    row = rows / 2 - 0.5                     # centred across: y = 0
    cols = int(math.ceil(col + 0.5 + max(ahead, geometry.ahead + res) / res - 1e-6))
    x, y = frames.pixel_to_world(row, col, (rows, cols), res)
    rr, cc = np.mgrid[0:rows, 0:cols]
    wx, wy = frames.pixel_to_world(rr, cc, (rows, cols), res)
    pose = (float(x), float(y), 0.0)
    return np.zeros((rows, cols), dtype=np.float32), wx - pose[0], wy - pose[1], pose


def wall_terrain(distance: float, height: float, geometry: PatchGeometry, thickness: float = 0.1,
                 behind: float = 1.4, ahead: float = 1.2, width: float = 1.6):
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


def corridor_terrain(width: float, geometry: PatchGeometry, height: float = 0.3, thickness: float = 0.1,
                     entrance: float = 0.2, behind: float = 1.4, ahead: float = 1.2, map_width: float = 1.6):
    """Two walls along the heading, their inner faces ``width / 2`` metres left and right of
    the pose sensor, ``height`` metres tall and ``thickness`` thick, from ``entrance`` metres
    ahead of the sensor to the end of the map.

    The robot cannot start inside a corridor narrower than its sprawling legs (about 55 cm
    from foot to foot): spawned behind, it is caught at the entrance before the measured window
    starts, 20 cm short of the patch's pose. The default entrance, just past the head and the
    front feet's reach, lets it reach the pose freely and meet the corridor within Δt, while
    the patch shows the corridor over most of the ground ahead.
    Returns (heights, resolution, pose) as :func:`wall_terrain`.
    """
    heights, along, across, pose = _canvas(geometry, behind, ahead, map_width)
    side = np.abs(across)
    heights[(along >= entrance - _EPS) & (side >= width / 2 - _EPS) & (side < width / 2 + thickness - _EPS)] = height
    return heights, geometry.resolution, pose


def ramp_terrain(max_height: float, geometry: PatchGeometry, start: float = 0.2, length: float = 0.5,
                 behind: float = 1.4, ahead: float = 1.2, width: float = 1.6):
    """A ramp across the whole map: flat up to ``start`` metres ahead of the sensor, rising
    linearly to ``max_height`` metres over ``length`` metres, then a plateau at that height
    (the defaults reach the top inside the patch of the thesis's geometry).
    Returns (heights, resolution, pose) as :func:`wall_terrain`.
    """
    heights, along, _, pose = _canvas(geometry, behind, ahead, width)
    heights[:] = np.clip((along - start) / length, 0.0, 1.0) * max_height
    return heights, geometry.resolution, pose


def _terrain_function(kind: str):
    functions = {"wall_distance": wall_terrain, "wall_height": wall_terrain, "grid": wall_terrain,
                 "corridor": corridor_terrain, "ramp": ramp_terrain}
    if kind not in functions:
        raise ValueError(f"unknown robustness sweep {kind!r} (known: {', '.join(KINDS)})")
    return functions[kind]


def check_params(kind: str, params: dict | None) -> None:
    """Refuse fixed parameters that sweep ``kind`` does not take (a typo would otherwise be a
    TypeError deep inside a sweep)."""
    known = set(inspect.signature(_terrain_function(kind)).parameters) - {"geometry", *KINDS[kind]}
    unknown = sorted(set(params or {}) - known)
    if unknown:
        raise ValueError(f"robustness sweep {kind!r}: unknown parameters {unknown} (known: {sorted(known)})")


def crafted_terrain(kind: str, value, geometry: PatchGeometry, params: dict | None = None):
    """(heights, resolution, pose) of one point of sweep ``kind`` (see ``KINDS``): ``value`` is a
    number, or a (height, distance) pair for ``grid``; ``params`` the fixed ones of the kind
    (e.g. ``height`` of the wall-distance sweep)."""
    check_params(kind, params)
    params = dict(params or {})
    if kind == "wall_distance":
        return wall_terrain(float(value), float(params.pop("height", 0.25)), geometry, **params)
    if kind == "wall_height":
        return wall_terrain(float(params.pop("distance", 0.25)), float(value), geometry, **params)
    if kind == "grid":
        height, distance = value
        return wall_terrain(float(distance), float(height), geometry, **params)
    if kind == "corridor":
        return corridor_terrain(float(value), geometry, **params)
    return ramp_terrain(float(value), geometry, **params)


def crafted_patch(heights: np.ndarray, resolution: float, pose, geometry: PatchGeometry) -> np.ndarray:
    """The patch (size, size) float32, metres relative to the ground under the sensor, that
    the Cropper cuts at ``pose`` (the dataset's own crop)."""
    row, col = frames.world_to_pixel(pose[0], pose[1], heights.shape, resolution)
    return Cropper(heights, resolution, geometry, source="crafted terrain").crop(float(row), float(col), pose[2])


# -- the model on crafted patches -------------------------------------------------------

def patch_geometry_of(meta: dict) -> PatchGeometry:
    patch = meta["patch"]
    return PatchGeometry(float(patch["behind"]), float(patch["ahead"]), float(patch["resolution"]))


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
    patches = np.stack([crafted_patch(h, r, p, geometry) for h, r, p in terrains]) if terrains else \
        np.empty((0, geometry.size, geometry.size), dtype=np.float32)
    return terrains, patches


def sweep(kind: str, values, model, meta: dict, robot: RobotSpec, gait: GaitSpec, physics: Physics = Physics(),
          dt: float = 2.0, runs: int = 3, seed: int = 0, params: dict | None = None, drop_first: float = 1.0,
          offset: StartOffset | None = None, position_jitter: float = 0.02, yaw_jitter: float = 0.05,
          threshold: float | None = None, urdf_path: str | None = None, return_patches: bool = False):
    """Model and simulator on every crafted terrain of sweep ``kind`` (see ``KINDS``).

    ``values`` are numbers (metres), or (height, distance) pairs for ``grid``; ``params`` the
    kind's fixed parameters (see ``DEFAULT_STUDY``). ``threshold`` (metres) defaults to the
    model's ``meta["patch"]["threshold"]``. Every terrain is simulated with ``seed``: the same
    jittered spawns on each (see the module docstring).

    Returns a DataFrame, one row per value: the kind's parameter columns (``KINDS[kind]``),
    then ``TABLE_COLUMNS``: probability (classification models) or predicted_advancement
    (regression, metres), advancement_mean and advancement_std (metres, over completed runs),
    runs, failed, start_shift (mean metres the actual start lay ahead of the patch's pose),
    label (simulator: mean advancement > threshold; <NA> if no run completed),
    predicted_label (probability > 0.5, or predicted advancement > threshold) and correct
    (<NA> without a label). With ``return_patches`` also the patches (N, size, size).
    """
    check_params(kind, params)
    values = [tuple(v) for v in values] if kind == "grid" else [float(v) for v in values]
    geometry = patch_geometry_of(meta)
    if threshold is None:
        threshold = float(meta["patch"]["threshold"])
    if offset is None:
        offset = flat_start_offset(robot, gait, physics, drop_first, geometry.resolution, urdf_path)
    terrains, patches = sweep_terrains(kind, values, geometry, params)
    probability, predicted = model_outputs(model, meta, patches)
    rows = []
    for (heights, resolution, pose), value in zip(terrains, values):
        truth = simulate_ground_truth(heights, resolution, pose, robot, gait, physics, dt, runs, seed, drop_first,
                                      offset, position_jitter, yaw_jitter, urdf_path)
        shifts = truth["start_shift"][np.isfinite(truth["start_shift"])]
        rows.append({**dict(zip(KINDS[kind], value if kind == "grid" else (value,))),
                     "advancement_mean": truth["mean"], "advancement_std": truth["std"], "runs": runs,
                     "failed": truth["failed"], "start_shift": float(shifts.mean()) if len(shifts) else float("nan")})
        log.info("%s %s: advancement %.3f +- %.3f m (%d failed)", kind, value, truth["mean"], truth["std"],
                 truth["failed"])
    table = pd.DataFrame(rows, columns=[*KINDS[kind], *TABLE_COLUMNS[2:7]])
    table.insert(len(KINDS[kind]), "probability", probability)
    table.insert(len(KINDS[kind]) + 1, "predicted_advancement", predicted)
    mean = table["advancement_mean"]
    table["label"] = (mean > threshold).astype("Int8").mask(mean.isna())
    is_classifier = meta.get("task", "classification") == "classification"
    table["predicted_label"] = ((probability > 0.5) if is_classifier else (predicted > threshold)).astype(np.int8)
    table["correct"] = (table["label"] == table["predicted_label"]).astype("Int8")
    table = table[[*KINDS[kind], *TABLE_COLUMNS]]
    return (table, patches) if return_patches else table


def accuracy(table: pd.DataFrame) -> float:
    """Share of rows whose predicted label equals the simulator's label, over the rows that
    have a label (NaN when none has)."""
    known = table["label"].notna().to_numpy()
    if not known.any():
        return float("nan")
    labels = table["label"].to_numpy()[known].astype(int)
    predicted = table["predicted_label"].to_numpy()[known].astype(int)
    return float((labels == predicted).mean())


def robustness_study(model, meta: dict, robot: RobotSpec, gait: GaitSpec, physics: Physics = Physics(),
                     dt: float = 2.0, config: dict | None = None, urdf_path: str | None = None) -> dict:
    """Every sweep of the study, from ``config`` (see :func:`study_config`, ``DEFAULT_STUDY``).

    Returns a dict: ``tables`` {kind: DataFrame of :func:`sweep`}, ``patches`` {kind: (N, size,
    size) float32 metres}, ``accuracy`` {kind: float, "all": over every row}, ``threshold``,
    ``dt``, ``resolution`` (m/px of the patches), ``sensor`` (metres from a patch's left edge to
    the pose sensor), ``offset`` (the measured :class:`StartOffset` as a dict), ``config`` (the merged
    config) and ``seconds`` (wall time per sweep).
    """
    config = study_config(config)
    geometry = patch_geometry_of(meta)
    threshold = float(meta["patch"]["threshold"])
    drop_first = float(config["drop_first"])
    jitter = config.get("jitter") or {}
    offset = flat_start_offset(robot, gait, physics, drop_first, geometry.resolution, urdf_path)
    tables, patches, seconds = {}, {}, {}
    for kind in KINDS:
        spec = config.get(kind)
        if not spec:
            continue
        spec = dict(spec)
        values = spec.pop("values", None)
        if kind == "grid":
            heights, distances = spec.pop("heights", ()), spec.pop("distances", ())
            if values is None:
                values = [(h, d) for h in heights for d in distances]
        started = time.perf_counter()
        tables[kind], patches[kind] = sweep(
            kind, values, model, meta, robot, gait, physics, dt, int(config["runs"]),
            seed=int(config["seed"]), params=spec, drop_first=drop_first, offset=offset,
            position_jitter=float(jitter.get("position", 0.02)), yaw_jitter=float(jitter.get("yaw", 0.05)),
            threshold=threshold, urdf_path=urdf_path, return_patches=True)
        seconds[kind] = time.perf_counter() - started
        log.info("sweep %s: %d terrains in %.1f s, accuracy %.2f", kind, len(values), seconds[kind],
                 accuracy(tables[kind]))
    scores = {kind: accuracy(table) for kind, table in tables.items()}
    scores["all"] = accuracy(pd.concat(tables.values(), ignore_index=True)) if tables else float("nan")
    return {"tables": tables, "patches": patches, "accuracy": scores, "threshold": threshold, "dt": dt,
            "resolution": geometry.resolution, "sensor": geometry.behind,
            "offset": {"forward": offset.forward, "left": offset.left, "yaw": offset.yaw}, "config": config,
            "seconds": seconds}


# -- figures ----------------------------------------------------------------------------

_AXIS = {"distance": "wall distance ahead of the pose sensor (cm)", "height": "wall height (cm)",
         "width": "corridor width (cm)", "max_height": "ramp's maximum height (cm)"}
_TITLES = {
    "wall_distance": "Wall at increasing distance: the robot advances until its head meets the wall",
    "wall_height": "Wall of increasing height: low walls are climbed, tall ones stop the robot",
    "corridor": "Corridors of decreasing width: narrow ones catch the sprawling legs",
    "ramp": "Ramps of increasing maximum height: steep ones stop the robot",
}


def _thumbnails(fig, grid_row, patches, values, label, resolution, sensor=None, limit=8):
    """A row of crafted patches (at most ``limit``, evenly picked), heading to the right; an
    arrow at the pose sensor, ``sensor`` metres from the left edge."""
    n = len(patches)
    picks = np.unique(np.linspace(0, n - 1, min(n, limit)).round().astype(int)) if n else []
    vmin = min(0.0, float(np.min(patches))) * 100 if n else 0
    vmax = max(0.05, float(np.max(patches))) * 100 if n else 1
    sub = grid_row.subgridspec(1, max(len(picks), 1), wspace=0.05)
    image = None
    for slot, k in enumerate(picks):
        ax = fig.add_subplot(sub[0, slot])
        size = patches[k].shape[0] * resolution * 100
        image = ax.imshow(patches[k] * 100, cmap="terrain", vmin=vmin, vmax=vmax, extent=(0, size, size, 0))
        if sensor is not None:   # the pose sensor, heading to the right
            ax.annotate("", xy=(sensor * 100 + 25, size / 2), xytext=(sensor * 100, size / 2),
                        arrowprops=dict(arrowstyle="->", color="red", lw=1.5))
        ax.set_title(label(values[k]), fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
    if image is not None:
        plt.colorbar(image, ax=fig.axes[-len(picks):], label="height (cm)", shrink=0.8, pad=0.01)


def fixed_parameters(params: dict | None) -> str:
    """The parameters a sweep holds fixed, for a title: ``"height 25 cm, thickness 10 cm"``."""
    return ", ".join(f"{key.replace('_', ' ')} {float(value) * 100:.0f} cm" for key, value in (params or {}).items()
                     if key not in ("values", "heights", "distances"))


def _runs_text(table: pd.DataFrame, unit: str, where: str) -> str:
    """``"5 runs per terrain, the same starts on each"``, and how many failed if any did."""
    runs = int(table["runs"].max()) if len(table) else 0
    failed = int(table["failed"].sum()) if len(table) else 0
    text = f"{runs} runs per {unit}, the same starts {where}"
    return text + (f"; {failed} of {runs * len(table)} failed" if failed else "")


def sweep_figure(kind: str, table: pd.DataFrame, threshold: float, patches=None, resolution: float = 0.02,
                 sensor: float | None = None, params: dict | None = None):
    """Model vs simulator along one 1-D sweep: the simulated advancement (mean and spread of
    the runs, cm) with the threshold, the model's probability on a second axis, each point
    marked agree / disagree; above it, some of the crafted patches (heading to the right, the
    pose sensor ``sensor`` metres from their left edge). ``params``: the sweep's fixed
    parameters, named in the title."""
    (name,) = KINDS[kind]
    x = table[name].to_numpy() * 100
    fig = plt.figure(figsize=(9, 7.4 if patches is not None else 5.0))
    grid = fig.add_gridspec(2 if patches is not None else 1, 1, height_ratios=[1, 2.4] if patches is not None else [1])
    if patches is not None:
        _thumbnails(fig, grid[0], patches, table[name].to_numpy(), lambda v: f"{v * 100:.0f} cm", resolution,
                    sensor)
    ax = fig.add_subplot(grid[-1])
    ax.errorbar(x, table["advancement_mean"] * 100, yerr=table["advancement_std"] * 100, marker="o", capsize=3,
                color="tab:blue", label="simulator: advancement (mean ± std of runs)")
    ax.axhline(threshold * 100, color="tab:blue", ls="--", lw=1, label=f"threshold {threshold * 100:.0f} cm")
    ax.set_xlabel(_AXIS[name])
    ax.set_ylabel("advancement in Δt (cm)", color="tab:blue")
    right = ax.twinx()
    classifier = table["probability"].notna().any()
    score = table["probability"] if classifier else table["predicted_advancement"] * 100
    right.plot(x, score, marker="s", color="tab:orange", label="model: " + ("probability" if classifier else
                                                                            "predicted advancement (cm)"))
    if classifier:
        right.axhline(0.5, color="tab:orange", ls=":", lw=1, label="probability 0.5")
        right.set_ylim(-0.05, 1.05)
        right.set_ylabel("probability of traversing", color="tab:orange")
    else:
        right.set_ylabel("predicted advancement (cm)", color="tab:orange")
    correct = table["correct"]
    for value, ok, y in zip(x, correct, score):
        if pd.isna(ok):
            continue
        right.plot(value, y, marker="o", ms=13, mfc="none", mec="tab:green" if ok else "tab:red", mew=2)
    right.plot([], [], marker="o", ls="", mfc="none", mec="tab:green", mew=2, label="agrees with the simulator")
    right.plot([], [], marker="o", ls="", mfc="none", mec="tab:red", mew=2, label="disagrees")
    lines = ax.get_legend_handles_labels()
    more = right.get_legend_handles_labels()
    # below the axes: inside, it would hide points wherever they lie
    ax.legend(lines[0] + more[0], lines[1] + more[1], fontsize=8, loc="upper center", ncol=3,
              bbox_to_anchor=(0.5, -0.14), frameon=False)
    fixed = fixed_parameters(params)
    fig.suptitle(f"{_TITLES[kind]}\nmodel agrees with the simulator on {accuracy(table):.0%} of the terrains"
                 f" ({fixed + '; ' if fixed else ''}{_runs_text(table, 'terrain', 'on each')})")
    return fig


def grid_figure(table: pd.DataFrame, threshold: float, params: dict | None = None):
    """The grid of wall heights x distances: the model's probability (left) and the simulated
    advancement (right, coloured around the threshold), disagreeing cells framed in black."""
    heights = np.sort(table["height"].unique())
    distances = np.sort(table["distance"].unique())
    indexed = table.set_index(["height", "distance"])

    def cells(column):
        out = np.full((len(heights), len(distances)), np.nan)
        for i, h in enumerate(heights):
            for j, d in enumerate(distances):
                if (h, d) in indexed.index:
                    value = indexed.loc[(h, d), column]
                    out[i, j] = np.nan if pd.isna(value) else float(value)
        return out

    classifier = table["probability"].notna().any()
    model = cells("probability") if classifier else cells("predicted_advancement") * 100
    simulator = cells("advancement_mean") * 100
    correct = cells("correct")
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    top = max(float(np.nanmax(simulator)) if np.isfinite(simulator).any() else 1.0, threshold * 100 + 1)
    low = min(float(np.nanmin(simulator)) if np.isfinite(simulator).any() else 0.0, threshold * 100 - 1)
    panels = [(model, "model: probability of traversing" if classifier else "model: predicted advancement (cm)",
               dict(vmin=0, vmax=1) if classifier else dict(norm=TwoSlopeNorm(threshold * 100, low, top)), "{:.2f}"),
              (simulator, "simulator: advancement in Δt (cm)", dict(norm=TwoSlopeNorm(threshold * 100, low, top)),
               "{:.0f}")]
    for ax, (values, title, scale, fmt) in zip(axes, panels):
        image = ax.imshow(values, cmap=TRAVERSABILITY_CMAP, origin="lower", aspect="auto", **scale)
        plt.colorbar(image, ax=ax, label=title.split(": ")[1])
        for i in range(len(heights)):
            for j in range(len(distances)):
                if np.isfinite(values[i, j]):
                    ax.text(j, i, fmt.format(values[i, j]), ha="center", va="center", fontsize=7)
                if correct[i, j] == 0:
                    ax.add_patch(Rectangle((j - 0.47, i - 0.47), 0.94, 0.94, fill=False, ec="black", lw=2.5))
        ax.set_xticks(range(len(distances)), [f"{d * 100:.0f}" for d in distances])
        ax.set_yticks(range(len(heights)), [f"{h * 100:.0f}" for h in heights])
        ax.set_xlabel(_AXIS["distance"])
        ax.set_ylabel(_AXIS["height"])
        ax.set_title(title)
    fixed = fixed_parameters(params)
    fig.suptitle(f"Walls of every height and distance: model and simulator agree on {accuracy(table):.0%} "
                 f"of the cells (framed: they disagree)\nthreshold {threshold * 100:.0f} cm; "
                 f"{fixed + '; ' if fixed else ''}{_runs_text(table, 'cell', 'in each')}")
    fig.tight_layout()
    return fig


def accuracy_figure(scores: dict):
    """Accuracy of the model against the simulator per sweep."""
    names = [k for k in scores if k != "all"]
    fig, ax = plt.subplots(figsize=(6, 3.4))
    values = [scores[k] * 100 for k in names]
    ax.bar([k.replace("_", " ") for k in names], values,
           color=["tab:green" if v >= 75 else "tab:orange" if v >= 50 else "tab:red" for v in values])
    for k, v in enumerate(values):
        ax.text(k, v + 1, f"{v:.0f} %", ha="center", fontsize=9)
    ax.axhline(scores.get("all", np.nan) * 100, color="black", ls="--", lw=1,
               label=f"all crafted terrains: {scores.get('all', np.nan):.0%}")
    ax.set_ylim(0, 110)
    ax.set_ylabel("accuracy against the simulator (%)")
    ax.set_xlabel("sweep of crafted terrains")
    ax.set_title("Where the model agrees with the simulator on crafted terrains\n"
                 "(green: 75 % or more, orange: 50 to 75 %, red: below 50 %)", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    return fig


def robustness_figures(results: dict) -> dict:
    """{title: Figure} of a :func:`robustness_study` result (``patches`` optional): one figure
    per 1-D sweep, the grid heatmap and the accuracy per sweep. Save each with
    ``plots.figure_bytes`` or ``plots.save_figure`` (which close it)."""
    tables = results["tables"]
    threshold = float(results["threshold"])
    patches = results.get("patches") or {}
    resolution = float(results.get("resolution", 0.02))
    sensor = results.get("sensor")
    config = results.get("config") or {}
    figures = {}
    for kind, table in tables.items():
        if kind == "grid":
            figures["Walls: grid of heights and distances, model vs simulator"] = grid_figure(
                table, threshold, config.get(kind))
        else:
            figures[f"{kind.replace('_', ' ').capitalize()}: model vs simulator"] = sweep_figure(
                kind, table, threshold, patches.get(kind), resolution, sensor, config.get(kind))
    if tables:
        figures["Accuracy against the simulator per sweep"] = accuracy_figure(results["accuracy"])
    return figures
