"""How repeatable the labels are (the repeatability walks) and every map's score against its ceiling."""

from __future__ import annotations

import numpy as np

from .html import _table
from .tables import repeatability_table


def repeatability_section(summary: dict) -> list[str]:
    """How repeatable the labels are: walks again from the same poses, against each other and
    against the dataset's labels."""
    splits_present = list(dict.fromkeys(r["split"] for r in summary["splits"]))
    present = [{"val": "validation"}.get(s, s) for s in splits_present] or ["held-out"]
    which = " and ".join(filter(None, [", ".join(present[:-1]), present[-1]]))
    starts = {r.get("start", "fresh") for r in summary["splits"]}
    splits = repeatability_table(summary["splits"], ["start", "split"])
    maps = repeatability_table(summary["maps"], ["start", "split", "map", "texture"])
    jitter = f"{100 * summary.get('jitter', 0.01):g} cm and {summary.get('yaw_jitter', 0.02):g} rad"
    how = []
    errors = [r["replay_error_max_m"] for r in summary["splits"] if np.isfinite(r.get("replay_error_max_m", np.nan))]
    replayed = " exactly" if errors and max(errors) == 0 else f" within {max(errors) * 1e6:.2g} µm" if errors else ""
    if "under_way" in starts:
        how.append(
            "<b>Under way</b>: the pose's own run was replayed in the simulator up to the pose, which it "
            f"reaches{replayed}, and from there the robot walked on after a nudge of its body of up to "
            f"{jitter}, its joints, speed and gait phase kept. These walks share all the dataset's walk had at "
            "the pose but a centimetre, so their mean label estimates what a predictor that knew the robot's "
            "exact state and the terrain would say: a model that sees only the patch knows less, and its ROC "
            "AUC against the dataset's labels has that column, <b>dataset labels by the walks</b>, above it "
            "(up to the few walks' coarse mean: an estimate, not a bound)."
        )
    if "fresh" in starts:
        how.append(
            f"<b>Fresh</b>: the robot was spawned anew behind the pose, with up to {jitter} of spawn noise, so "
            "that its flat-ground walk reaches the pose; it arrives with another speed and gait phase than "
            "the dataset's walk, so these walks show how repeatable a label is for a robot starting there, "
            "and a model can beat their ceiling where a running start matters (steps, slopes)."
        )
    return [
        "<h2 id='repeatability'>How repeatable are the labels?</h2>",
        "<p>A label comes from one walk. Here the robot walked again, "
        f"{summary.get('repeats', 'several')} times, from sampled poses of the {which} "
        "runs, and each walk was labelled by the same threshold. <b>Walks agree</b>: the share of "
        "pairs of walks from one pose with the same label. "
        "<b>Ceiling ROC AUC</b>: that of predicting one walk's label by the others' mean. Where both are low, "
        "the simulator itself does not repeat. "
        + " ".join(how)
        + " The model's columns score it against the dataset's labels on the same "
        "few poses (a small sample, for comparison only) and on every patch of the split or map: the "
        "distance from the last column to the ceiling and to the exact-state estimate is how much better a model "
        "could do on these labels.</p>",
        _table(splits, "{:.3f}"),
        "<details><summary>Per map</summary>" + _table(maps, "{:.3f}") + "</details>",
    ]
