"""Sections on the data: terrains, the simulation jobs per map, what the dataset looks like,
the label threshold and the robot's calibration."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .. import plots
from ..config import tuple_of_file
from ..io import load_heightmap, read_json, read_parquet
from .html import _as_list, _figure_img, _img, _table, figures_section


def dataset_section(inputs: dict, all_labels: pd.DataFrame, patch: dict, threshold: float) -> list[str]:
    """The thesis's dataset figures: a run with its patches (3.3), spawns (4.12), a patch in
    2-D and 3-D (4.14), forty patches ordered by advancement (4.17)."""
    from ..dataset import PatchStore
    from ..patches import PatchGeometry

    if not inputs.get("example_parsed"):
        return []
    geometry = PatchGeometry.from_dict(patch)
    heights, resolution = load_heightmap(inputs["example_map"])
    parsed = read_parquet(inputs["example_parsed"])
    labels = read_parquet(inputs["example_labels"])
    name = Path(inputs["example_parsed"]).stem
    map_name, _, spawn = tuple_of_file(inputs["example_parsed"])
    out = ["<h2>What the dataset looks like</h2>"]
    if len(parsed):
        table = parsed.assign(label=labels["label"].to_numpy())
        # the run with the most mixed labels shows both outcomes
        run = table.groupby("run")["label"].agg(lambda v: min(v.mean(), 1 - v.mean()) * len(v)).idxmax()
        out.append(
            _img(
                plots.figure_bytes(
                    plots.trajectory_figure(
                        heights,
                        resolution,
                        table[table["run"] == run],
                        geometry,
                        title=f"{name}, run {run}: patches every 0.5 s, green traversable, red not",
                    )
                ),
                "trajectory",
            )
        )
    spawns = read_parquet(inputs["example_spawns"])
    out.append(
        _img(
            plots.figure_bytes(
                plots.spawns_figure(heights, resolution, spawns, f"Spawn poses on {map_name} ({spawn} strategy)")
            ),
            "spawns",
        )
    )
    if len(all_labels):
        store = PatchStore(_as_list(inputs["patches"]))
        quantiles = np.linspace(0, 1, 40)
        ordered = all_labels.sort_values("advancement").reset_index(drop=True)
        chosen = ordered.iloc[np.unique((quantiles * (len(ordered) - 1)).round().astype(int))]
        patches = store.gather(chosen["patch_file"].to_numpy(), chosen["patch_index"].to_numpy())
        middle = len(chosen) // 3
        out.append(
            _img(
                plots.figure_bytes(
                    plots.patch_2d_3d(patches[middle], geometry, float(chosen["advancement"].iloc[middle]))
                ),
                "patch",
            )
        )
        out.append(
            _img(
                plots.figure_bytes(plots.patches_by_advancement(patches, chosen["advancement"].to_numpy(), threshold)),
                "patches by advancement",
            )
        )
    return out


def terrains_section(path) -> list[str]:
    """The terrains' figures that rule gallery drew (``path``: its JSON of titled PNGs)."""
    return ["<h2>Terrains</h2>"] + [_figure_img(item) for item in read_json(path)]


def per_map_section(per_map: pd.DataFrame, summary: dict, all_labels: pd.DataFrame, threshold: float) -> list[str]:
    """The simulation jobs' table, the splits' table (``summary``: the merge rule's) and the
    advancement per map."""
    split_rows = pd.DataFrame(
        [
            {
                "split": k,
                "patches": v["patches"],
                "runs": v["runs"],
                "traversable (%)": 100 * v["traversable_share"] if v["traversable_share"] is not None else float("nan"),
                "maps": ", ".join(v["maps"]),
            }
            for k, v in summary.items()
        ]
    )
    return [
        "<h2>Simulation and dataset per map</h2>",
        "<p>One row per (map, texture, spawn strategy) simulation job. Failed runs are kept out of the "
        "dataset and counted here with their reasons.</p>",
        _table(per_map, "{:.1f}"),
        _table(split_rows, "{:.1f}"),
        _img(plots.figure_bytes(plots.advancement_per_map(all_labels, threshold)), "advancement per map"),
    ]


def threshold_section(figures, result, threshold: float) -> list[str]:
    """The threshold rule's figures (``figures``) and bounds (``result``); nothing without them."""
    if not figures:
        return []
    t = read_json(result)
    verdict = (
        f"a threshold between them, e.g. {t['suggested_threshold'] * 100:.0f} cm, separates the two"
        if t["separated"]
        else "the two overlap: no threshold separates them on these maps"
    )
    return figures_section(
        figures,
        "Choosing the label threshold",
        f"After §4.5 of the thesis: against the highest bump the robot's advancement stays below "
        f"{t['obstacle']['bound'] * 100:.0f} cm ({int(t['obstacle']['quantile'] * 100)}th percentile); up the "
        f"steepest slope ({t['slope']['steepest_degrees']:.0f}°) it stays above {t['slope']['bound'] * 100:.0f} cm "
        f"({int(t['slope']['quantile'] * 100)}th percentile); {verdict}. The labels use "
        f"<code>dataset.threshold</code> = {threshold * 100:.0f} cm.",
    )


def calibration_section(calibration: dict, threshold: float) -> list[str]:
    patch = calibration["patch"]
    mean, std = calibration["advancement_mean"], calibration["advancement_std"]
    return [
        "<h2>Robot calibration and patch geometry</h2>",
        _table(
            pd.DataFrame(
                [
                    {"quantity": "flat-ground speed", "value": f"{calibration['speed']:.3f} m/s"},
                    {
                        "quantity": f"mean advancement in Δt = {calibration['dt']:g} s",
                        "value": f"{mean * 100:.1f} cm (σ {std * 100:.1f} cm)",
                    },
                    {"quantity": "advancement / threshold", "value": f"{mean / threshold:.2f}"},
                    {"quantity": "patch: behind the pose sensor", "value": f"{patch['behind'] * 100:.1f} cm"},
                    {"quantity": "patch: ahead of the pose sensor", "value": f"{patch['ahead'] * 100:.1f} cm"},
                    {
                        "quantity": "patch size",
                        "value": f"{patch['size']} × {patch['size']} px at {patch['resolution'] * 100:g} cm/px",
                    },
                ]
            )
        ),
    ]
