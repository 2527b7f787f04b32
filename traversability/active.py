"""Rounds of informative spawns: the next round simulates where the model is least certain.

Most poses of a random spawn are easy: flat ground the model already knows, or walls it
already fears. Round ``r`` (config ``active``; its rows are the spawn ``round{r}`` of every
train map and texture, :func:`traversability.config.round_spawn`) trains a small model on the
labels of the rounds before it (round 0: the config's own spawns), runs it over each train map
at ``headings`` headings (the whole-map engine, :func:`traversability.travmap.traversability_map`)
and draws the round's spawns where its answers are least certain, so that the simulation is
spent where the labels teach (issue 22, part 3; uncertainty sampling, as active learning).

A spawn's score is the mean uncertainty ``1 - |2p - 1|`` (1 at p = 0.5, 0 at a sure answer) of
the poses its run walks first: the pose itself and the poses up to ``reach`` metres ahead on
its heading. Spawns are drawn one at a time with probability proportional to that score raised to
``focus`` (1: in proportion; 4: a pose twice as uncertain 16 times as likely), each
clearing the candidates within ``spacing`` metres of it (any heading), so that a round spreads
over the map's uncertain places instead of piling on the most uncertain one; each lands at a
uniform offset inside its grid cell and heading sector. The draw is seeded: the same model and
seed give the same spawns.

Round rows go to training only (:func:`traversability.dataset.split_runs`): a validation of
poses picked for being hard would not estimate the error on the terrain a robot meets.
"""

from __future__ import annotations

import logging

import numpy as np
import pandas as pd

from . import frames
from .errors import InputError
from .spawn import clear_of_holes

log = logging.getLogger(__name__)

# where a spawn's run is scored: the pose and this many evenly spaced poses ahead, to ``reach``
AHEAD_SAMPLES = 4


def uncertainty(probability: np.ndarray) -> np.ndarray:
    """``1 - |2p - 1|``: 1 where the model says 0.5, 0 where it is sure; NaN stays NaN."""
    return 1.0 - np.abs(2.0 * np.asarray(probability, dtype=np.float64) - 1.0)


def spawn_scores(probability: np.ndarray, yaws: np.ndarray, resolution: float, stride: int, reach: float) -> np.ndarray:
    """(headings, rows, cols) score of a spawn at every pose of a whole-map grid
    (:func:`traversability.travmap.traversability_map`'s ``probability``, strided ``stride`` px):
    the mean :func:`uncertainty` of the pose and of the poses up to ``reach`` metres ahead on its
    heading (nearest grid pose; those off the grid or NaN left out). NaN where the pose itself is
    NaN (its patch does not fit the map or reads a hole)."""
    u = uncertainty(probability)
    headings, rows, cols = u.shape
    total = np.nan_to_num(u, nan=0.0)
    count = np.isfinite(u).astype(np.float64)
    cell = resolution * stride
    for distance in np.linspace(0.0, reach, AHEAD_SAMPLES + 1)[1:]:
        for k, yaw in enumerate(yaws):
            # yaw 0 faces east (+column) and north is -row (traversability.frames)
            dr = int(round(-distance * np.sin(yaw) / cell))
            dc = int(round(distance * np.cos(yaw) / cell))
            ahead = np.full((rows, cols), np.nan)
            source = u[k, max(dr, 0) : rows + min(dr, 0), max(dc, 0) : cols + min(dc, 0)]
            ahead[max(-dr, 0) : rows + min(-dr, 0), max(-dc, 0) : cols + min(-dc, 0)] = source
            finite = np.isfinite(ahead)
            total[k] += np.where(finite, ahead, 0.0)
            count[k] += finite
    scores = total / np.maximum(count, 1.0)
    scores[~np.isfinite(u)] = np.nan
    return scores


def draw_spawns(
    scores: np.ndarray,
    grid_rows: np.ndarray,
    grid_cols: np.ndarray,
    yaws: np.ndarray,
    shape,
    resolution: float,
    runs: int,
    margin: float,
    seed: int,
    holes=None,
    spacing: float = 0.5,
    focus: float = 4.0,
) -> pd.DataFrame:
    """``runs`` spawns (x, y, yaw) drawn one at a time with probability proportional to
    ``scores`` ** ``focus`` (see :func:`spawn_scores`) among the grid poses inside the ``margin`` and clear
    of ``holes``; each draw removes the candidates within ``spacing`` metres of it. A pose lands
    uniformly inside its grid cell and heading sector. When the spaced candidates run out, the
    rest are drawn again without spacing; a map without ``runs`` candidates is an InputError."""
    rng = np.random.default_rng(seed)
    rows, cols = shape
    m = margin / resolution
    stride = float(grid_rows[1] - grid_rows[0]) if len(grid_rows) > 1 else 1.0
    k, i, j = np.nonzero(np.isfinite(scores))
    row, col = grid_rows[i].astype(float), grid_cols[j].astype(float)
    keep = (row >= m + stride / 2) & (row <= rows - 1 - m - stride / 2)
    keep &= (col >= m + stride / 2) & (col <= cols - 1 - m - stride / 2)
    if holes is not None and np.any(holes):
        keep &= clear_of_holes(holes, resolution)[grid_rows[i], grid_cols[j]]
    k, row, col = k[keep], row[keep], col[keep]
    score = np.maximum(scores[k, i[keep], j[keep]], 0.0)
    weight = score**focus + 1e-12  # every candidate can be drawn
    if len(weight) < runs:
        raise InputError(f"only {len(weight)} candidate poses inside the margin and clear of holes for {runs} runs")
    chosen, open_ = [], np.ones(len(weight), dtype=bool)
    reach = (spacing / resolution) ** 2
    for _ in range(runs):
        if not open_.any():  # the map is covered at this spacing: draw among the others again
            open_ = np.ones(len(weight), dtype=bool)
            open_[chosen] = False
        p = np.where(open_, weight, 0.0)
        pick = int(rng.choice(len(weight), p=p / p.sum()))
        chosen.append(pick)
        open_ &= (row - row[pick]) ** 2 + (col - col[pick]) ** 2 > reach
        open_[pick] = False
    chosen = np.asarray(chosen)
    sector = 2 * np.pi / len(yaws)
    yaw = (yaws[k[chosen]] + rng.uniform(-sector / 2, sector / 2, runs)) % (2 * np.pi)
    row_c = row[chosen] + rng.uniform(-stride / 2, stride / 2, runs)
    col_c = col[chosen] + rng.uniform(-stride / 2, stride / 2, runs)
    x, y = frames.pixel_to_world(row_c, col_c, shape, resolution)
    log.info(
        "uncertain spawns: %d of %d candidate poses, mean score %.3f (all candidates %.3f)",
        runs,
        len(weight),
        float(score[chosen].mean()),
        float(score.mean()),
    )
    return pd.DataFrame({"x": x, "y": y, "yaw": yaw})


def uncertain_spawns(
    model,
    meta: dict,
    heights: np.ndarray,
    resolution: float,
    runs: int,
    margin: float,
    seed: int,
    holes=None,
    headings: int = 8,
    stride: int = 5,
    reach: float = 1.0,
    spacing: float = 0.5,
    focus: float = 4.0,
    source: str = "heightmap",
    precision: str = "float32",
) -> pd.DataFrame:
    """``runs`` spawns where ``model`` is least certain on this map (see the module's text):
    its whole-map probabilities at ``headings`` headings every ``stride`` px, scored by
    :func:`spawn_scores` and drawn by :func:`draw_spawns` (``spacing``, ``focus``). Errors name ``source``."""
    from .travmap import traversability_map

    result = traversability_map(model, meta, heights, resolution, headings, stride, source=source, precision=precision)
    scores = spawn_scores(result["probability"], result["yaws"], resolution, stride, reach)
    try:
        return draw_spawns(
            scores,
            result["rows"],
            result["cols"],
            result["yaws"],
            heights.shape,
            resolution,
            runs,
            margin,
            seed,
            holes=holes,
            spacing=spacing,
            focus=focus,
        )
    except InputError as error:
        raise InputError(f"{source}: {error}") from None


def equal_time_arms(train: pd.DataFrame, runs: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """Two training tables at the same simulated time, for the side-by-side comparison of
    rounds against the config's own spawns (``benchmarks/active.py``). ``train``: a merge's train
    table that holds round rows; ``runs``: the runs tables of its rows, with columns map,
    texture, spawn, run and duration (simulated seconds).

    * ``random``: ``train`` without its round rows: the config's spawns only.
    * ``rounds``: ``train`` with its round rows, less the runs of the config's spawns of the same
      map and texture that took as long: the highest run numbers first, until at least the
      round rows' seconds are given up. It never holds more simulated time than ``random``.

    Returns {"random": ..., "rounds": ...}; each table's ``.attrs["seconds"]`` holds both arms'
    simulated seconds."""
    from .config import spawn_round

    key = ["map", "texture", "spawn", "run"]
    used = train[key].drop_duplicates().merge(runs[key + ["duration"]], on=key, how="left")
    if used["duration"].isna().any():
        missing = used[used["duration"].isna()].iloc[0]
        raise InputError(f"no run record for {tuple(missing[key])} in the runs tables")
    is_round = used["spawn"].map(spawn_round) > 0
    dropped = []
    for (map_name, texture), group in used[is_round].groupby(["map", "texture"]):
        owed = float(group["duration"].sum())
        base = used[(~is_round) & (used["map"] == map_name) & (used["texture"] == texture)]
        for _, run in base.sort_values(["run", "spawn"], ascending=False).iterrows():
            if owed <= 0:
                break
            dropped.append(tuple(run[key]))
            owed -= float(run["duration"])
    drop = pd.DataFrame(dropped, columns=key).assign(_drop=True)
    tagged = train.merge(drop, on=key, how="left")["_drop"].fillna(False).to_numpy(bool)
    arms = {
        "random": train[~(train["spawn"].map(spawn_round) > 0).to_numpy()].reset_index(drop=True),
        "rounds": train[~tagged].reset_index(drop=True),
    }
    seconds = {}
    for name, table in arms.items():
        seconds[name] = float(table[key].drop_duplicates().merge(runs, on=key)["duration"].sum())
    for table in arms.values():
        table.attrs["seconds"] = seconds
    return arms
