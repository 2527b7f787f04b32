"""The studies of the selected model: inside it (interpret) and against the simulator (robustness)."""

from __future__ import annotations

import html

from ..io import read_json
from .html import figures_section


def interpret_section(figures) -> list[str]:
    if not figures:
        return []
    return figures_section(
        figures,
        "Inside the estimator: feature space and Grad-CAM",
        "The 128-d features of the last convolutional layer, reduced to 2-D by a PCA fitted on a "
        "class-balanced training sample; the patches nearest the K-Means cluster centres drawn where "
        "they lie; and Grad-CAM maps (bright = the ground that raised the traversable logit) on the "
        "best, worst, false-positive and false-negative test predictions.",
    )


def robustness_section(figures, summary) -> list[str]:
    """The robustness rule's figures (``figures``) and accuracies (``summary``)."""
    if not figures:
        return []
    scores = read_json(summary)
    accuracy = ", ".join(f"{k.replace('_', ' ')} {100 * v:.0f} %" for k, v in scores["accuracy"].items())
    text = (
        "Crafted terrains (a wall at increasing distance, of increasing height, their grid, corridors "
        "of decreasing width, ramps) seen by the model as one patch and walked by the robot in pybullet "
        f"from the same pose (several runs, mean and spread). Accuracy of the model against the "
        f"simulator: {html.escape(accuracy)} (the thesis: 91 % on the grid, 40 % on corridors)."
    )
    if "decided_accuracy" in scores:  # summaries of earlier runs lack it
        on_decided = ", ".join(
            f"{k.replace('_', ' ')} {'–' if v != v else f'{100 * v:.0f} %'} ({scores['undecided'][k]} undecided)"
            for k, v in scores["decided_accuracy"].items()
        )
        text += (
            " Where the simulator's runs end on both sides of the threshold, its label is a coin they "
            "toss: on the terrains it decides (the runs' mean advancement more than two standard errors "
            f"from the threshold; grey rings in the figures mark the others): {html.escape(on_decided)}."
        )
    return figures_section(figures, "Robustness against the simulator", text)
