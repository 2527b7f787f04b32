"""Walks again from poses of the dataset's splits: the repeatability rule's simulation.

A pose's label comes from one walk. Walked again from that very pose, the robot does not
always do the same: on bumps and rocks an open-loop legged gait turns on centimetres and on
the gait's phase. This module samples poses of the dataset's splits and walks the robot again
from each several times, in one of two ways (``start``), each a walk of the simulation layer
(:mod:`traversability.simulation`):

* ``under_way``: the pose's own run is replayed in pybullet up to the pose
  (:meth:`traversability.simulation.World.branch`), which it reaches exactly, and from that
  state (joints, velocities, gait phase) the robot walks on once per repeat after a nudge of
  its base of up to ``jitter`` metres and ``yaw_jitter`` radians. These walks share
  everything the dataset's walk had at the pose but a centimetre: their spread is the
  simulator's own, and their mean label estimates, from a few walks, what a predictor that
  knew the robot's exact state as well as the terrain would say. A replay that does not end
  within REPLAY_TOLERANCE of the recorded pose gives no walks (its reason is recorded);
* ``fresh``: the robot is spawned behind the pose so that its flat-ground walk reaches it
  after ``drop_first`` seconds (:func:`traversability.simulation.simulate_ground_truth`),
  with as much spawn noise; these walks arrive with another gait phase and speed than the
  dataset's, so they measure how repeatable a label is for a robot that starts there.

:mod:`traversability.repeatability` scores the walks (light: no pybullet).
"""

from __future__ import annotations

import logging
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

from .config import texture_id, tuple_id, tuple_of_file
from .errors import InputError
from .io import load_heightmap, read_parquet
from .robots import robot_from_view
from .simulation import branch_walks, flat_start_offset, physics_spec, simulate_ground_truth

log = logging.getLogger(__name__)

# poses per process task: each loads its map and builds a World (1.4 s for a 500 x 500 px
# heightfield in pybullet); 25 rather than 10 took a held-out map's 100 poses 73 -> 66 s
CHUNK = 25
# how far (m) a replay may end from its recorded pose: it retraces the run bit for bit, so
# anything above float rounding means pybullet's history made it walk differently
REPLAY_TOLERANCE = 1e-6
SAMPLE_COLUMNS = ["split", "map", "texture", "spawn", "run", "t", "x", "y", "yaw", "advancement", "label"]
SPAWN_COLUMNS = ["spawn_x", "spawn_y", "spawn_yaw"]  # where the pose's run started (its last attempt)
STARTS = ("under_way", "fresh")


def _by_tuple(files) -> dict[tuple[str, str, str], str]:
    """{(map, texture, spawn): file} of per-tuple files (:func:`~traversability.config.tuple_of_file`)."""
    return {tuple_of_file(f): str(f) for f in files}


def sample_poses(
    splits: dict[str, pd.DataFrame],
    parsed,
    poses: int | dict[str, int],
    seed: int = 0,
    runs=None,
) -> pd.DataFrame:
    """Up to ``poses`` poses (a count, or a count per split name) of every (split, map,
    texture) of ``splits`` (name: the split's table of patches, with map, texture, spawn,
    run, t, advancement, label), drawn at random from ``seed``, with their position and
    heading (x, y, yaw) from the parsed trajectory of their tuple, one of the files
    ``parsed`` (``{map}-{texture}-{spawn}.parquet``) and, given ``runs`` (the run tables,
    ``{map}-{texture}-{spawn}.runs.parquet``), the spawn of their run (SPAWN_COLUMNS), which
    the ``under_way`` walks replay. Extra columns of the tables (a model's ``probability``)
    are kept. A tuple whose file is not among the lists is an InputError."""
    parsed_files, run_files = _by_tuple(parsed), None if runs is None else _by_tuple(runs)
    rng = np.random.default_rng(seed)
    picked = []
    for split, table in splits.items():
        count = poses[split] if isinstance(poses, dict) else poses
        for (map_name, texture), group in table.groupby(["map", "texture"], sort=True):
            group = group.iloc[rng.permutation(len(group))[:count]]
            for spawn, rows in group.groupby("spawn", sort=True):
                key = (map_name, texture, spawn)
                if key not in parsed_files:
                    raise InputError(
                        f"{tuple_id(*key)}.parquet: the parsed trajectories of a {split} pose are not among the inputs"
                    )
                parsed_table = _columns(parsed_files[key], ["run", "t", "x", "y", "yaw"])
                wanted = len(rows)
                rows = rows.merge(parsed_table, on=["run", "t"], how="inner")
                if run_files is not None:
                    if key not in run_files:
                        raise InputError(
                            f"{tuple_id(*key)}.runs.parquet: the run table of a {split} pose is not among the inputs"
                        )
                    rows = rows.merge(_columns(run_files[key], ["run", *SPAWN_COLUMNS]), on="run", how="inner")
                if len(rows) < wanted:
                    log.warning(
                        "%s: %d of %d sampled %s poses have no trajectory pose or run; left out",
                        tuple_id(*key),
                        wanted - len(rows),
                        wanted,
                        split,
                    )
                picked.append(rows.assign(split=split))
    if not picked:
        return pd.DataFrame(columns=SAMPLE_COLUMNS)
    out = pd.concat(picked, ignore_index=True)
    out["seed"] = rng.integers(0, 2**31, len(out))
    return out


def _chunks(poses: pd.DataFrame, start: str) -> list[tuple[tuple[str, str], list[int]]]:
    """The ((map, texture), pose indices) of each process task: chunks of about ``CHUNK``
    poses of one map (a fixed size, not one per process: a map of many poses keeps every
    process busy, and the split, like each pose's own seed, does not depend on the process
    count). Under way, a run's poses stay in one chunk, so that one replay serves them all
    (:meth:`~traversability.simulation.World.branch_poses`)."""
    chunks = []
    for name, index in poses.groupby(["map", "texture"], sort=True).groups.items():
        if start != "under_way":
            chunks.extend((name, list(index[first : first + CHUNK])) for first in range(0, len(index), CHUNK))
            continue
        current: list[int] = []
        for _, run in poses.loc[index].groupby(SPAWN_COLUMNS, sort=True).groups.items():
            current.extend(run)
            if len(current) >= CHUNK:
                chunks.append((name, current))
                current = []
        if current:
            chunks.append((name, current))
    return chunks


def _columns(path, columns) -> pd.DataFrame:
    """``columns`` of the table at ``path``; an InputError naming the file and what it lacks."""
    table = read_parquet(path)
    missing = [c for c in columns if c not in table]
    if missing:
        raise InputError(f"{path}: no column {', '.join(missing)}")
    return table[columns]


def _under_way(job: dict, heights, resolution, robot, gait, physics) -> list[dict]:
    """Walks from each pose of ``job`` after replaying its run (:func:`simulation.branch_walks`)."""
    branches = []
    for pose in job["poses"]:
        rng = np.random.default_rng(int(pose["seed"]))
        nudges = np.column_stack(
            [
                rng.uniform(-job["jitter"], job["jitter"], (job["repeats"], 2)),
                rng.uniform(-job["yaw_jitter"], job["yaw_jitter"], job["repeats"]),
            ]
        )
        branches.append(((pose["spawn_x"], pose["spawn_y"], pose["spawn_yaw"]), pose["t"], nudges))
    out = []
    for pose, walked in zip(
        job["poses"], branch_walks(heights, resolution, robot, gait, physics, branches, job["dt"], job["urdf"])
    ):
        advancements, reasons = walked["advancements"], walked["reasons"]
        if walked["pose"] is None:  # a pybullet error: its reason says so
            out.append({"repeats": advancements.tolist(), "reasons": list(reasons), "replay_error_m": np.nan})
            continue
        missed = float(np.hypot(walked["pose"][1] - pose["x"], walked["pose"][2] - pose["y"]))
        if not missed <= REPLAY_TOLERANCE:
            # the replay did not retrace the recorded run: its branches would not start at the pose
            advancements = np.full(job["repeats"], np.nan)
            reasons = [f"replay missed the pose by {missed * 1000:.3g} mm"] * job["repeats"]
        out.append({"repeats": advancements.tolist(), "reasons": list(reasons), "replay_error_m": missed})
    return out


def _walk_group(job: dict) -> list[dict]:
    """Per pose of ``job["poses"]`` on one map: the advancements of ``job["repeats"]`` walks
    (``repeats``), why each NaN one has none (``reasons``), and under way how far the replay
    ended from the recorded pose (``replay_error_m``; NaN for fresh walks)."""
    heights, resolution = load_heightmap(job["heightmap"])
    described = robot_from_view(job["robot"])
    robot, gait, physics = described.body, described.controller, physics_spec(job["physics"])
    if job["start"] == "under_way":
        return _under_way(job, heights, resolution, robot, gait, physics)
    offset = flat_start_offset(robot, gait, physics, job["drop_first"], resolution, job["urdf"])
    out = []
    for pose in job["poses"]:
        truth = simulate_ground_truth(
            heights,
            resolution,
            (pose["x"], pose["y"], pose["yaw"]),
            robot,
            gait,
            physics,
            dt=job["dt"],
            runs=job["repeats"],
            seed=int(pose["seed"]),
            drop_first=job["drop_first"],
            offset=offset,
            position_jitter=job["jitter"],
            yaw_jitter=job["yaw_jitter"],
            urdf_path=job["urdf"],
        )
        reasons = [
            "" if np.isfinite(a) else (r or "ended before the window")
            for a, r in zip(truth["advancements"], truth["reason"])
        ]
        out.append({"repeats": truth["advancements"].tolist(), "reasons": reasons, "replay_error_m": np.nan})
    return out


def walk_again(
    poses: pd.DataFrame,
    maps,
    robot: dict,
    physics: dict,
    urdf: str,
    dt: float,
    drop_first: float = 1.0,
    repeats: int = 4,
    jitter: float = 0.01,
    yaw_jitter: float = 0.02,
    jobs: int = 1,
    start: str = "fresh",
) -> pd.DataFrame:
    """``poses`` (from :func:`sample_poses`) with a ``repeats`` column: the advancement (m) of
    each of ``repeats`` walks from the pose, NaN for a walk that failed, and a ``start``
    column.

    ``start``: ``"under_way"`` replays each pose's run to the pose and branches from there
    (``poses`` needs SPAWN_COLUMNS: :func:`sample_poses` with ``runs``), ``"fresh"``
    spawns the robot anew behind the pose (see the module's text). ``robot``: the robot's
    description with its name (``robots.robot_view``); ``physics``: its simulation section; ``maps``: the
    heightmap files, ``{map}-{texture}.npz``, of every map of ``poses``. ``jitter`` (m) and ``yaw_jitter`` (rad) bound the
    uniform noise: of the spawn, or of the nudge under way. The poses of a map run in chunks
    of ``CHUNK``, each in one process that loads the map (and measures the start offset of
    fresh walks) once, up to ``jobs`` chunks at a time; the result does not depend on ``jobs``.
    """
    poses = poses.reset_index(drop=True)
    if start not in STARTS:
        raise ValueError(f"repeatability start must be one of {', '.join(STARTS)}, got {start!r}")
    if repeats < 2:
        raise ValueError(f"repeatability needs at least 2 walks per pose, got repeats={repeats}")
    if len(poses) == 0:
        return poses.assign(
            repeats=pd.Series(dtype=object),
            reasons=pd.Series(dtype=object),
            replay_error_m=pd.Series(dtype=float),
            start=start,
        )
    columns = ["x", "y", "yaw", "seed"] + (["t", *SPAWN_COLUMNS] if start == "under_way" else [])
    missing = [c for c in columns if c not in poses]
    if missing:
        origin = "sample_poses with runs" if start == "under_way" else "sample_poses"
        raise ValueError(f"{start.replace('_', ' ')} walks need the poses' {', '.join(missing)} ({origin})")
    chunks = _chunks(poses, start)
    map_files = {Path(f).name.split(".")[0]: str(f) for f in maps}  # {map}-{texture}.npz
    missing = sorted({texture_id(m, t) for (m, t), _ in chunks} - set(map_files))
    if missing:
        raise InputError(f"{', '.join(name + '.npz' for name in missing)}: heightmap not among the inputs")
    work = [
        {
            "heightmap": map_files[texture_id(m, t)],
            "poses": poses.loc[index, columns].to_dict("records"),
            "start": start,
            "robot": robot,
            "physics": physics,
            "urdf": str(urdf) if urdf else None,
            "dt": float(dt),
            "drop_first": float(drop_first),
            "repeats": int(repeats),
            "jitter": float(jitter),
            "yaw_jitter": float(yaw_jitter),
        }
        for (m, t), index in chunks
    ]
    for job in work:
        if not Path(job["heightmap"]).exists():
            raise InputError(f"{job['heightmap']}: heightmap missing")
    began = time.perf_counter()
    log.info(
        "walking %d poses of %d maps %d times each (%d walks, %s) in %d processes",
        len(poses),
        len({name for name, _ in chunks}),
        repeats,
        len(poses) * repeats,
        start.replace("_", " "),
        jobs,
    )
    repeated = [None] * len(poses)

    def done(k, name, index, walks):
        for i, w in zip(index, walks):
            repeated[i] = w
        failed = sum(1 for w in walks for r in w["reasons"] if r)
        log.info(
            "chunk %d/%d (%s, %d poses) done, %.0f s%s",
            k + 1,
            len(work),
            texture_id(*name),
            len(index),
            time.perf_counter() - began,
            f"; {failed} walks without an advancement" if failed else "",
        )

    if jobs > 1 and len(work) > 1:
        # forked workers (not spawned: a Snakemake script has no __main__ guard to re-import
        # safely); they run pybullet and NumPy only, never an OpenMP region of torch's
        with ProcessPoolExecutor(min(jobs, len(work))) as pool:
            for k, ((name, index), walks) in enumerate(zip(chunks, pool.map(_walk_group, work))):
                done(k, name, index, walks)
    else:
        for k, ((name, index), job) in enumerate(zip(chunks, work)):
            done(k, name, index, _walk_group(job))
    out = poses.assign(
        repeats=[w["repeats"] for w in repeated],
        reasons=[w["reasons"] for w in repeated],
        replay_error_m=[w["replay_error_m"] for w in repeated],
        start=start,
    )
    failed = pd.Series([r for w in repeated for r in w["reasons"] if r], dtype=object)
    if len(failed):
        log.warning(
            "%d of %d walks have no advancement: %s",
            len(failed),
            len(poses) * repeats,
            "; ".join(f"{n} {reason}" for reason, n in failed.value_counts().items()),
        )
    return out


def walk_from_each_start(
    poses: pd.DataFrame,
    maps,
    robot: dict,
    physics: dict,
    urdf: str,
    dt: float,
    starts=STARTS,
    jitter: float = 0.01,
    yaw_jitter: float = 0.02,
    **options,
) -> pd.DataFrame:
    """:func:`walk_again` from each of ``starts`` in turn, in one table (the repeatability
    rule's output): the rows of every start, with the ``jitter`` (m) and ``yaw_jitter`` (rad)
    they were walked with. ``options``: walk_again's drop_first, repeats and jobs."""
    walked = [
        walk_again(poses, maps, robot, physics, urdf, dt, jitter=jitter, yaw_jitter=yaw_jitter, start=start, **options)
        for start in starts
    ]
    return pd.concat(walked, ignore_index=True).assign(jitter=jitter, yaw_jitter=yaw_jitter)


def walk_split(
    labels: list[pd.DataFrame],
    split: str,
    parsed,
    runs,
    maps,
    robot: dict,
    physics: dict,
    urdf: str,
    *,
    poses: int,
    seed: int,
    dt: float,
    starts=STARTS,
    keep_maps=None,
    jobs: int = 1,
    **options,
) -> pd.DataFrame:
    """One job of the repeatability walks: up to ``poses`` poses of every map and texture of
    the tables ``labels`` (rows of the ``split`` split: a held-out map's label tables, or the
    val split; only the maps of ``keep_maps`` where given) drawn from ``seed``
    (:func:`sample_poses`), walked for ``dt`` seconds from each of ``starts``
    (:func:`walk_from_each_start`; ``options``: its drop_first, repeats, jitter and yaw_jitter)."""
    labels = pd.concat(labels, ignore_index=True)
    if keep_maps is not None:
        labels = labels[labels["map"].isin(list(keep_maps))]
    sampled = sample_poses({split: labels}, parsed, poses, seed=seed, runs=runs)
    return walk_from_each_start(sampled, maps, robot, physics, urdf, dt, starts=starts, jobs=jobs, **options)
