"""Figures of the threshold calibration (:mod:`traversability.threshold`)."""

from __future__ import annotations

import numpy as np

from .common import plt


def threshold_figures(result: dict, threshold: float, obstacle_name: str, slope_name: str) -> dict:
    """Figures 4.19 and 4.20: advancement over time against the obstacle and up the slope."""
    figures = {}
    for key, name, what in (
        ("obstacle", obstacle_name, "walking into the highest bump"),
        ("slope", slope_name, "walking up the steepest slope"),
    ):
        series = result[key]
        fig, ax = plt.subplots(figsize=(7, 3.4))
        ax.plot(series["t"], np.asarray(series["advancement"]) * 100, color="tab:blue", label="advancement in Δt")
        ax.axhline(threshold * 100, color="black", ls="--", lw=1, label=f"label threshold {threshold * 100:.0f} cm")
        ax.axhline(
            series["bound"] * 100,
            color="tab:orange",
            ls=":",
            lw=1.5,
            label=f"{int(series['quantile'] * 100)}th percentile {series['bound'] * 100:.0f} cm",
        )
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"advancement in {result['dt']:g} s (cm)")
        extra = f", {series['steepest_degrees']:.0f}° at its steepest" if key == "slope" else ""
        ax.set_title(f"{name}: {what}{extra}")
        ax.legend(fontsize=8, loc="best")
        figures[f"Advancement over time on {name} ({what})"] = fig
    return figures
