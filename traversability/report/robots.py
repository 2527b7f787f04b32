"""A card per robot and, with several, their comparison."""

from __future__ import annotations

import base64
import html

import numpy as np
import pandas as pd

from .. import plots
from ..io import read_json
from .html import _as_list, _img, _metres, _percent, _table
from .tables import repeat_summary


def robot_cards_section(card_files) -> list[str]:
    """One card per robot (rule card): its picture standing on a flat patch, its flat-ground
    speed and advancement, the highest step it climbs and the lowest wall that stops it, its
    footprint, patch and real-time factor."""
    cards = [read_json(f) for f in _as_list(card_files)]
    if not cards:
        return []
    out = [
        "<h2 id='robots'>Robots</h2>",
        "<p>Each robot of the config, pictured by pybullet's own renderer standing on a flat patch. "
        "Speed and advancement come from its flat-ground calibration; the climbing sweep drives it at "
        "heightfield steps and 0.2 m thick walls of rising height, from 0.3 m before them, for twice the "
        "time its flat speed needs (higher ones are not tried once one fails); the real-time factor is "
        "simulated seconds per CPU second of that sweep, on one core.</p>",
    ]
    for card in cards:
        rows = pd.DataFrame(
            [
                {"quantity": "kind", "value": card["kind"]},
                {"quantity": "flat-ground speed", "value": f"{card['speed']:.3f} m/s"},
                {"quantity": f"mean advancement in Δt = {card['dt']:g} s", "value": f"{card['advancement']:.3f} m"},
                {"quantity": "label threshold", "value": f"{card['threshold']:.3f} m"},
                {"quantity": "highest step climbed", "value": _metres(card["highest_step"])},
                {"quantity": "lowest wall that stops it", "value": _metres(card["lowest_wall"])},
                {
                    "quantity": "footprint (behind / ahead of the sensor, width)",
                    "value": "{behind:.2f} / {ahead:.2f} / {width:.2f} m".format(**card["footprint"]),
                },
                {
                    "quantity": "patch",
                    "value": f"{card['patch']['size']} px = {card['patch']['size'] * card['patch']['resolution']:.2f} m",
                },
                {"quantity": "real-time factor (one core)", "value": f"{card['real_time_factor']:.1f}"},
            ]
        )
        picture = _img(base64.b64decode(card["image"]), f"robot {card['name']}")
        out.append(f"<h3>{html.escape(card['name'])}</h3><div class='card'>{picture}{_table(rows)}</div>")
    return out


def robots_comparison_section(inputs: dict, params: dict, maps: dict) -> list[str]:
    """With more than one robot: per robot its patches, share traversable, the final model's
    validation and test ROC AUC and how repeatable its labels are (rule repeatability), and the
    same map's orientation-free traversability for each robot side by side, on one colour scale."""
    names = list(params.get("robots") or [])
    if len(names) < 2:
        return []
    by_name = lambda files: dict(zip(names, _as_list(files)))  # noqa: E731 - the inputs are in robot order
    cards = {n: read_json(f) for n, f in by_name(inputs["cards"]).items()}
    rows = []
    for name, summary_file in by_name(inputs["robot_summaries"]).items():
        summary, metrics = read_json(summary_file), read_json(by_name(inputs["robot_metrics"])[name])
        repeats = repeat_summary(by_name(inputs["robot_repeats"])[name], None, cards[name]["threshold"])
        val = next((r for r in (repeats or {}).get("splits", []) if r["split"] == "val"), {})
        patches = sum(summary[split]["patches"] for split in ("train", "val", "test", "evaluation"))
        shares = [summary[s]["traversable_share"] for s in ("train", "val") if summary[s]["patches"]]
        rows.append(
            {
                "robot": name,
                "threshold (m)": cards[name]["threshold"],
                "patches": patches,
                "% traversable (train + val)": _percent(np.mean(shares)) if shares else "—",
                "val ROC AUC": metrics["val"].get("roc_auc", float("nan")),
                "test ROC AUC": metrics["test"].get("roc_auc", float("nan")),
                "label repeated (val)": _percent(val.get("agreement", float("nan"))),
                "exact-state ROC AUC (val)": val.get("label_auc", float("nan")),
            }
        )
    out = [
        "<h2 id='robots-compared'>Robots compared</h2>",
        "<p>Every robot on the same maps and spawns, each with its own patch size and threshold; "
        "the final model of each (ROC AUC of its validation runs and of the test map) and how often "
        "a validation label repeats when the robot is walked again from the pose "
        "(<a href='#repeatability'>repeatability</a> walks).</p>",
        _table(pd.DataFrame(rows)),
    ]
    compare = params.get("compare_map")
    files = by_name(inputs.get("robot_travmaps", []))
    if compare and compare in maps and len(files) == len(names):
        results = {}
        for name, f in files.items():
            with np.load(f) as data:
                results[name] = {k: data[k] for k in data.files}
        heights, resolution = maps[compare]
        figure = plots.robots_travmap_figure(heights, resolution, results, compare)
        out.append(_img(plots.figure_bytes(figure), f"traversability of {compare} per robot"))
    return out
