"""Recorded runs of a real (or another simulator's) robot: read, checked, labelled.

A robot's reference runs are poses in a map's world frame (:mod:`traversability.frames`: x
east, y north, metres from the map's centre; yaw counter-clockwise from +x) or, on a map read
from a GeoTIFF, in a CRS (:func:`crs_to_world` converts them), one table of
:data:`COLUMNS` per map: ``run``, ``t`` (s), ``x``, ``y``, ``z`` (m), ``roll``, ``pitch``,
``yaw`` (rad), and the robot's own time of each row ``clock`` (s; :func:`with_clock`: the
logged ``t`` unless the log's stamps are another clock's). :func:`read_poses` reads them from CSV, Parquet, or a ROS 1 (``.bag``) or ROS 2
(a bag folder, ``.db3`` or ``.mcap``) bag's odometry or pose topic (``rosbags``, pure Python);
:func:`check_poses` rejects what no later stage can use with one line naming the file and
the row (unknown columns, missing values, times going back, poses off the map).

The label is Chavez-Garcia et al.'s (:class:`LabelRule`): for each row the displacement to
the row ``window_rows`` rows later (or ``window_seconds`` later), projected on the heading at
the row; rows with ``t`` in [t_min, t_max] and |roll|, |pitch| <= max_tilt are kept, and
traversable when the advancement exceeds ``threshold``. :func:`map_summary` gives a map's
traversable share and its failures: the share of runs that stall (move less than
``stall_distance`` over their last ``stall_window`` seconds) and that flip (tilt past
``flip_tilt``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import pandas as pd

from . import frames
from .errors import ConfigError, InputError

COLUMNS = ("run", "t", "x", "y", "z", "roll", "pitch", "yaw")
REQUIRED = ("t", "x", "y", "yaw")  # run (0), z (0), roll and pitch (0) may be left out
TABLES = (".csv", ".parquet")
BAGS = (".bag", ".db3", ".mcap")
# message types whose pose a bag's topic may hold (ROS 1 and ROS 2 names)
POSE_TYPES = {
    "nav_msgs/msg/Odometry": ("pose", "pose"),
    "geometry_msgs/msg/PoseStamped": ("pose",),
    "geometry_msgs/msg/PoseWithCovarianceStamped": ("pose", "pose"),
}


@dataclass(frozen=True)
class LabelRule:
    """Chavez-Garcia et al.'s label of a row (``dataset_generation_training.py``), and the
    failures of a run. ``window_seconds`` (when set) replaces ``window_rows``."""

    window_rows: int = 75
    window_seconds: float | None = None
    t_min: float = 2.0
    t_max: float = 18.0
    max_tilt: float = 2.0  # rad: rows tilted further are not labelled
    threshold: float = 0.10  # m of advancement over the window: traversable above it
    flip_tilt: float = 1.0  # rad: a run whose |roll| or |pitch| passes it flipped (or nearly)
    stall_window: float = 4.0  # s at the end of a run ...
    stall_distance: float = 0.05  # m ... over which a run that moves less stalled


def label_rule(spec: dict | None, key: str = "label") -> LabelRule:
    """The :class:`LabelRule` of a config mapping; one ConfigError naming the key at fault."""
    spec = dict(spec or {})
    known = {f.name for f in fields(LabelRule)}
    for name, value in spec.items():
        if name not in known:
            raise ConfigError(f"config key {key}.{name}: unknown (known: {', '.join(sorted(known))})")
        if value is None and name == "window_seconds":
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
            raise ConfigError(f"config key {key}.{name}: {value!r} must be a finite number >= 0")
    rule = LabelRule(**spec)
    if rule.window_seconds is None and (int(rule.window_rows) != rule.window_rows or rule.window_rows < 1):
        raise ConfigError(f"config key {key}.window_rows: {rule.window_rows!r} must be a whole number >= 1")
    return rule


# -- reading --------------------------------------------------------------------------------


def read_poses(path, topic: str | None = None) -> pd.DataFrame:
    """The poses of one file as a table of :data:`COLUMNS` (not yet checked against a map:
    :func:`check_poses`), in the file's row order. CSV and Parquet hold the columns by name
    (``run``, ``z``, ``roll``, ``pitch`` may be left out); a bag is one run (``run`` 0), its
    ``topic``'s poses (nav_msgs/Odometry, geometry_msgs/PoseStamped or
    PoseWithCovarianceStamped; the only such topic when None), ``t`` from the messages' header
    stamps, relative to the first. InputErrors name the file (and the row)."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: poses file not found")
    suffix = path.suffix.lower()
    if path.is_dir() or suffix in BAGS:
        return _read_bag(path, topic)
    if suffix not in TABLES:
        raise InputError(
            f"{path}: unsupported poses format {suffix!r} (use .csv, .parquet, a ROS 1 .bag or a ROS 2 bag)"
        )
    try:
        if suffix == ".csv":
            frame = pd.read_csv(path)
        else:
            with open(path, "rb") as handle:
                frame = pd.read_parquet(handle)
    except Exception as error:  # pandas and pyarrow raise several types for unreadable files
        raise InputError(f"{path}: not a readable {suffix[1:]} file ({type(error).__name__}: {error})") from None
    unknown = [c for c in frame.columns if c not in COLUMNS]
    if unknown:
        raise InputError(f"{path}: unknown column {unknown[0]!r} (known: {', '.join(COLUMNS)})")
    missing = [c for c in REQUIRED if c not in frame.columns]
    if missing:
        raise InputError(f"{path}: column {missing[0]!r} missing (required: {', '.join(REQUIRED)})")
    for column in ("run", "z", "roll", "pitch"):
        if column not in frame.columns:
            frame[column] = 0
    # a CSV's row i is on line i + 2 (after the header); a Parquet file's rows count from 0
    frame["row"] = np.arange(len(frame)) + (2 if suffix == ".csv" else 0)
    frame.attrs["row_name"] = "line" if suffix == ".csv" else "row"
    return _numeric(frame, path)


def _numeric(frame: pd.DataFrame, path) -> pd.DataFrame:
    """``frame``'s columns as numbers: an InputError naming the first row that holds none."""
    row_name = frame.attrs.get("row_name", "row")
    for column in COLUMNS:
        values = pd.to_numeric(frame[column], errors="coerce")
        bad = ~np.isfinite(values.to_numpy(dtype=float))
        if bad.any():
            i = int(np.argmax(bad))
            raise InputError(
                f"{path}: {row_name} {int(frame['row'].iloc[i])}: {column} = {frame[column].iloc[i]!r} is not a finite number"
            )
        frame[column] = values.astype(float)
    if (frame["run"] != frame["run"].round()).any():
        i = int(np.argmax((frame["run"] != frame["run"].round()).to_numpy()))
        raise InputError(
            f"{path}: {row_name} {int(frame['row'].iloc[i])}: run = {frame['run'].iloc[i]} is not a whole number"
        )
    frame["run"] = frame["run"].astype(int)
    checked = frame[[*COLUMNS, "row"]].reset_index(drop=True)
    checked.attrs.update(frame.attrs)
    return checked


def _read_bag(path: Path, topic: str | None) -> pd.DataFrame:
    from rosbags.highlevel import AnyReader

    try:
        reader = AnyReader([path])
        reader.open()
    except Exception as error:  # rosbags raises its own types per format
        raise InputError(f"{path}: not a readable ROS bag ({type(error).__name__}: {error})") from None
    try:
        poses = {c.topic: c.msgtype for c in reader.connections if c.msgtype in POSE_TYPES}
        if topic is None:
            if len(poses) != 1:
                raise InputError(
                    f"{path}: {len(poses)} pose topics ({', '.join(sorted(poses)) or 'none'}): name one with topic"
                )
            topic = next(iter(poses))
        if topic not in poses:
            known = {c.topic: c.msgtype for c in reader.connections}
            what = f"of type {known[topic]}, not a pose" if topic in known else "not in the bag"
            raise InputError(f"{path}: topic {topic!r} {what} (pose topics: {', '.join(sorted(poses)) or 'none'})")
        rows = []
        connections = [c for c in reader.connections if c.topic == topic]
        for connection, _, raw in reader.messages(connections=connections):
            message = reader.deserialize(raw, connection.msgtype)
            pose = message
            for attribute in POSE_TYPES[connection.msgtype]:
                pose = getattr(pose, attribute)
            stamp = message.header.stamp
            p, q = pose.position, pose.orientation
            rows.append((stamp.sec + stamp.nanosec * 1e-9, p.x, p.y, p.z, q.x, q.y, q.z, q.w))
    finally:
        reader.close()
    if not rows:
        raise InputError(f"{path}: topic {topic!r} holds no message")
    values = np.asarray(rows, dtype=float)
    roll, pitch, yaw = frames.quaternion_to_euler(*values[:, 4:8].T)
    frame = pd.DataFrame(
        {
            "run": 0,
            "t": values[:, 0] - values[0, 0],
            "x": values[:, 1],
            "y": values[:, 2],
            "z": values[:, 3],
            "roll": roll,
            "pitch": pitch,
            "yaw": yaw,
            "row": np.arange(len(values)),
        }
    )
    frame.attrs["row_name"] = f"message of {topic}"
    return _numeric(frame, path)


def crs_to_world(frame: pd.DataFrame, path, crs: str, georeference, shape, resolution: float) -> pd.DataFrame:
    """``frame`` of :func:`read_poses` whose x, y are coordinates of a CRS, in the world frame of
    the map of ``shape`` px and ``resolution`` m whose grid ``georeference`` (a
    :class:`traversability.raster.Georeference`) places: ``crs`` ``"map"`` is the map's own CRS
    (a GeoTIFF's: easting and northing in metres); any other is a CRS that rasterio reads
    (``EPSG:4326`` for longitude and latitude, ``EPSG:326NN``, WKT, a PROJ string), from which
    GDAL / PROJ transform the points to the map's CRS. A yaw counts counter-clockwise from the
    pose CRS's east (ROS's ENU convention); it is turned by the angle that east makes in the
    map's CRS at the pose (the grid convergence between two projections). z, roll and pitch
    are kept. The CRS coordinates stay as ``x_crs`` and ``y_crs`` for the error messages of
    :func:`check_poses`."""
    if georeference is None:
        raise InputError(
            f"{path}: poses in a CRS ({crs}) on a map without a georeference: only a file map read from a GeoTIFF has one"
        )
    x, y, yaw = (frame[c].to_numpy(dtype=float) for c in ("x", "y", "yaw"))
    if crs != "map":
        import rasterio.warp
        from rasterio.crs import CRS
        from rasterio.errors import CRSError

        try:
            source = CRS.from_user_input(crs)
        except CRSError as error:
            raise InputError(f"{path}: crs {crs!r} is not a CRS that GDAL reads ({error})") from None
        target = CRS.from_wkt(georeference.crs)
        # a step of a thousandth of a unit east of every pose gives east's direction in the map's CRS
        step = 1e-3 * (1e-3 if source.is_geographic else 1.0)
        xs, ys = rasterio.warp.transform(source, target, np.r_[x, x + step], np.r_[y, y])
        xs, ys = np.asarray(xs), np.asarray(ys)
        n = len(x)
        yaw = yaw + np.arctan2(ys[n:] - ys[:n], xs[n:] - xs[:n])
        x, y = xs[:n], ys[:n]
    world_x, world_y = georeference.crs_to_world(x, y, shape, resolution)
    converted = frame.assign(x=world_x, y=world_y, yaw=np.angle(np.exp(1j * yaw)), x_crs=frame["x"], y_crs=frame["y"])
    converted.attrs.update(frame.attrs)
    converted.attrs["crs"] = crs
    return converted


def check_poses(frame: pd.DataFrame, path, extent: tuple[float, float, float, float] | None) -> pd.DataFrame:
    """``frame`` of :func:`read_poses` checked: times that go back within a run (equal times,
    as a logger stamps them, pass), and poses off the map of ``extent`` (west, east, south,
    north, metres; None: not checked). One InputError naming the file and the row."""
    row_name = frame.attrs.get("row_name", "row")
    if frame.empty:
        raise InputError(f"{path}: no poses")
    back = frame.groupby("run", sort=False)["t"].diff() < 0
    if back.any():
        i = int(np.argmax(back.to_numpy()))
        raise InputError(
            f"{path}: {row_name} {int(frame['row'].iloc[i])}: t = {frame['t'].iloc[i]:g} s goes back in time "
            f"(run {int(frame['run'].iloc[i])}; times must not decrease within a run)"
        )
    if extent is not None:
        west, east, south, north = extent
        off = ~(frame["x"].between(west, east) & frame["y"].between(south, north))
        if off.any():
            i = int(np.argmax(off.to_numpy()))
            where = f"pose ({frame['x'].iloc[i]:g}, {frame['y'].iloc[i]:g}) m"
            if "x_crs" in frame:
                crs = "the map's CRS" if frame.attrs["crs"] == "map" else frame.attrs["crs"]
                where = (
                    f"pose ({frame['x_crs'].iloc[i]:.10g}, {frame['y_crs'].iloc[i]:.10g}) in {crs}, {where} on the map,"
                )
            raise InputError(
                f"{path}: {row_name} {int(frame['row'].iloc[i])}: {where} "
                f"is off the map (x in [{west:g}, {east:g}], y in [{south:g}, {north:g}])"
            )
    return frame


def with_clock(frame: pd.DataFrame, row_period: float | None) -> pd.DataFrame:
    """``frame`` with a ``clock`` column: the robot's own time of each row (s from its run's
    first row), ``row_period`` seconds a row when given, else the logged ``t``.

    A log stamped by another clock than the robot's needs it: a simulator that ran slower
    than real time under a wall-clock logger (Chavez-Garcia et al.'s Gazebo logs: a row every
    0.01 s of the simulation, stamped about 0.02 s apart, irregularly; their robot moves
    0.0015 m a row at 0.15 m/s whatever the stamps say). The runs are driven again by this
    clock; the label keeps reading ``t``, as the log's own rule does."""
    if row_period is None:
        clock = frame["t"] - frame.groupby("run", sort=False)["t"].transform("first")
    else:
        clock = frame.groupby("run", sort=False).cumcount() * float(row_period)
    return frame.assign(clock=clock.to_numpy(dtype=float))


def clock_hint(frame: pd.DataFrame) -> str | None:
    """A sentence when ``frame``'s rows look regular in another clock than its stamps': the
    robot's step a row spreads less than half as much as its speed by the stamps (interquartile
    range over the median, moving rows). A log stamped by the robot's clock gives both the same
    spread; Chavez-Garcia et al.'s Gazebo logs 0.13-0.50 against 0.96-1.36. None otherwise."""
    runs = frame.groupby("run", sort=False)
    step = np.hypot(runs["x"].diff(), runs["y"].diff())
    gap = runs["t"].diff()
    moving = (gap > 0) & (step > 0)
    if moving.sum() < 100:
        return None

    def spread(values):
        low, middle, high = np.quantile(values, [0.25, 0.5, 0.75])
        return (high - low) / middle

    by_row, by_stamp = spread(step[moving]), spread((step / gap)[moving])
    if by_stamp <= 2 * by_row + 0.05:  # + 0.05: float rounding of a steady log's stamps
        return None
    return (
        f"the robot's step a row spreads {by_row:.2f} (interquartile range over the median) against "
        f"{by_stamp:.2f} for its speed by the stamps: its rows look regular in another clock than "
        f"the stamps' (median gap {float(np.median(gap[moving])):g} s); if so, give the robot's "
        "seconds a row as row_period"
    )


def read_runs(paths, extent, topic: str | None = None, to_world=None) -> pd.DataFrame:
    """The checked poses of one map's files (``paths``, one or several), as one table of
    :data:`COLUMNS` whose runs are numbered 0, 1, ... in file order, then run order;
    ``to_world(frame, path)`` (e.g. :func:`crs_to_world` with its map bound) converts each
    file's poses to the world frame first (None: they are in it)."""
    frames, offset = [], 0
    for path in [paths] if isinstance(paths, (str, Path)) else paths:
        poses = read_poses(path, topic)
        frame = check_poses(poses if to_world is None else to_world(poses, path), path, extent)
        runs = {run: offset + i for i, run in enumerate(dict.fromkeys(frame["run"]))}
        offset += len(runs)
        frames.append(frame.assign(run=frame["run"].map(runs))[list(COLUMNS)])
    return pd.concat(frames, ignore_index=True)


# -- labels -----------------------------------------------------------------------------------


def advancements(frame: pd.DataFrame, rule: LabelRule = LabelRule()) -> pd.DataFrame:
    """The labelled rows of ``frame`` (poses of :data:`COLUMNS`): columns run, t, advancement
    (m), traversable (bool), by :class:`LabelRule` ``rule``, and heading_change (rad: how far
    the heading turned over the same window, wrapped to [0, pi])."""
    parts = []
    for run, poses in frame.groupby("run", sort=False):
        t = poses["t"].to_numpy()
        x, y, yaw = (poses[c].to_numpy() for c in ("x", "y", "yaw"))
        tilt = np.maximum(np.abs(poses["roll"].to_numpy()), np.abs(poses["pitch"].to_numpy()))
        if rule.window_seconds is None:
            later = np.arange(len(t)) + int(rule.window_rows)
        else:
            later = np.searchsorted(t, t + rule.window_seconds, side="left")
        valid = later < len(t)
        i, j = np.nonzero(valid)[0], later[valid]
        advancement = (x[j] - x[i]) * np.cos(yaw[i]) + (y[j] - y[i]) * np.sin(yaw[i])
        keep = (t[i] >= rule.t_min) & (t[i] <= rule.t_max) & (tilt[i] <= rule.max_tilt)
        turned = np.abs(np.angle(np.exp(1j * (yaw[j] - yaw[i]))))
        parts.append(
            pd.DataFrame(
                {"run": run, "t": t[i][keep], "advancement": advancement[keep], "heading_change": turned[keep]}
            )
        )
    labelled = (
        pd.concat(parts, ignore_index=True)
        if parts
        else pd.DataFrame(columns=["run", "t", "advancement", "heading_change"])
    )
    labelled["traversable"] = labelled["advancement"] > rule.threshold
    return labelled


def run_failures(frame: pd.DataFrame, rule: LabelRule = LabelRule()) -> pd.DataFrame:
    """Per run of ``frame``: whether it ``stalled`` (moved less than ``stall_distance`` over
    its last ``stall_window`` seconds) and ``flipped`` (tilted past ``flip_tilt``)."""
    rows = []
    for run, poses in frame.groupby("run", sort=False):
        t = poses["t"].to_numpy()
        end = poses[t >= t[-1] - rule.stall_window]
        moved = math.hypot(end["x"].iloc[-1] - end["x"].iloc[0], end["y"].iloc[-1] - end["y"].iloc[0])
        tilt = np.maximum(np.abs(poses["roll"].to_numpy()), np.abs(poses["pitch"].to_numpy())).max()
        rows.append({"run": run, "stalled": moved < rule.stall_distance, "flipped": bool(tilt > rule.flip_tilt)})
    return pd.DataFrame(rows, columns=["run", "stalled", "flipped"])


def map_summary(frame: pd.DataFrame, rule: LabelRule = LabelRule()) -> dict:
    """A map's runs in numbers: runs, labelled rows, traversable share, stall and flip rates,
    and the quartiles of the advancement (m) and of the heading's change over the window (rad:
    how much the terrain knocks the robot about)."""
    labelled = advancements(frame, rule)
    failures = run_failures(frame, rule)

    def quartiles_of(column):
        return np.quantile(labelled[column], [0.25, 0.5, 0.75]) if len(labelled) else [math.nan] * 3

    quartiles = quartiles_of("advancement")
    return {
        "runs": int(frame["run"].nunique()),
        "rows": int(len(labelled)),
        "share": float(labelled["traversable"].mean()) if len(labelled) else math.nan,
        "stall_rate": float(failures["stalled"].mean()),
        "flip_rate": float(failures["flipped"].mean()),
        "advancement_quartiles": [float(q) for q in quartiles],
        "heading_change_quartiles": [float(q) for q in quartiles_of("heading_change")],
    }
