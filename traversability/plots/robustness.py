"""Figures of the robustness study (:mod:`traversability.robustness`): model against
simulator along each sweep of crafted terrains, the grid of wall heights x distances, and the
accuracy per sweep."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.colors import TwoSlopeNorm
from matplotlib.patches import Rectangle

from ..study import SWEEPS, accuracy, undecided
from .common import TRAVERSABILITY_CMAP, plt

_AXIS = {
    "distance": "wall distance ahead of the pose sensor (cm)",
    "height": "wall height (cm)",
    "width": "corridor width (cm)",
    "max_height": "ramp's maximum height (cm)",
}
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
        if sensor is not None:  # the pose sensor, heading to the right
            ax.annotate(
                "",
                xy=(sensor * 100 + 25, size / 2),
                xytext=(sensor * 100, size / 2),
                arrowprops=dict(arrowstyle="->", color="red", lw=1.5),
            )
        ax.set_title(label(values[k]), fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
    if image is not None:
        plt.colorbar(image, ax=fig.axes[-len(picks) :], label="height (cm)", shrink=0.8, pad=0.01)


def fixed_parameters(params: dict | None) -> str:
    """The parameters a sweep holds fixed, for a title: ``"height 25 cm, thickness 10 cm"``."""
    return ", ".join(
        f"{key.replace('_', ' ')} {float(value) * 100:.0f} cm"
        for key, value in (params or {}).items()
        if key not in ("values", "heights", "distances")
    )


def _runs_text(table: pd.DataFrame, unit: str, where: str) -> str:
    """``"5 runs per terrain, the same starts on each"``, and how many failed if any did."""
    runs = int(table["runs"].max()) if len(table) else 0
    failed = int(table["failed"].sum()) if len(table) else 0
    text = f"{runs} runs per {unit}, the same starts {where}"
    return text + (f"; {failed} of {runs * len(table)} failed" if failed else "")


def sweep_figure(
    kind: str,
    table: pd.DataFrame,
    threshold: float,
    patches=None,
    resolution: float = 0.02,
    sensor: float | None = None,
    params: dict | None = None,
):
    """Model vs simulator along one 1-D sweep: the simulated advancement (mean and spread of
    the runs, cm) with the threshold, the model's probability on a second axis, each point
    marked agree / disagree; above it, some of the crafted patches (heading to the right, the
    pose sensor ``sensor`` metres from their left edge). ``params``: the sweep's fixed
    parameters, named in the title."""
    (name,) = SWEEPS[kind]
    x = table[name].to_numpy() * 100
    fig = plt.figure(figsize=(9, 7.4 if patches is not None else 5.0))
    grid = fig.add_gridspec(2 if patches is not None else 1, 1, height_ratios=[1, 2.4] if patches is not None else [1])
    if patches is not None:
        _thumbnails(fig, grid[0], patches, table[name].to_numpy(), lambda v: f"{v * 100:.0f} cm", resolution, sensor)
    ax = fig.add_subplot(grid[-1])
    ax.errorbar(
        x,
        table["advancement_mean"] * 100,
        yerr=table["advancement_std"] * 100,
        marker="o",
        capsize=3,
        color="tab:blue",
        label="simulator: advancement (mean ± std of runs)",
    )
    ax.axhline(threshold * 100, color="tab:blue", ls="--", lw=1, label=f"threshold {threshold * 100:.0f} cm")
    ax.set_xlabel(_AXIS[name])
    ax.set_ylabel("advancement in Δt (cm)", color="tab:blue")
    right = ax.twinx()
    classifier = table["probability"].notna().any()
    score = table["probability"] if classifier else table["predicted_advancement"] * 100
    right.plot(
        x,
        score,
        marker="s",
        color="tab:orange",
        label="model: " + ("probability" if classifier else "predicted advancement (cm)"),
    )
    if classifier:
        right.axhline(0.5, color="tab:orange", ls=":", lw=1, label="probability 0.5")
        right.set_ylim(-0.05, 1.05)
        right.set_ylabel("probability of traversing", color="tab:orange")
    else:
        right.set_ylabel("predicted advancement (cm)", color="tab:orange")
    correct = table["correct"]
    decided = _decided(table)
    for value, ok, sure, y in zip(x, correct, decided, score):
        if pd.isna(ok):
            continue
        colour = ("tab:green" if ok else "tab:red") if sure else "tab:gray"
        right.plot(value, y, marker="o", ms=13, mfc="none", mec=colour, mew=2)
    right.plot([], [], marker="o", ls="", mfc="none", mec="tab:green", mew=2, label="agrees with the simulator")
    right.plot([], [], marker="o", ls="", mfc="none", mec="tab:red", mew=2, label="disagrees")
    if not decided.all():
        right.plot([], [], marker="o", ls="", mfc="none", mec="tab:gray", mew=2, label="simulator undecided")
    lines = ax.get_legend_handles_labels()
    more = right.get_legend_handles_labels()
    # below the axes: inside, it would hide points wherever they lie
    ax.legend(
        lines[0] + more[0],
        lines[1] + more[1],
        fontsize=8,
        loc="upper center",
        ncol=3,
        bbox_to_anchor=(0.5, -0.14),
        frameon=False,
    )
    fixed = fixed_parameters(params)
    fig.suptitle(
        f"{_TITLES[kind]}\nmodel agrees with the simulator on {accuracy(table):.0%} of the terrains"
        f"{_decided_text(table)} ({fixed + '; ' if fixed else ''}{_runs_text(table, 'terrain', 'on each')})"
    )
    return fig


def _decided(table: pd.DataFrame) -> np.ndarray:
    """The table's ``decided`` column (tables of earlier runs lack it: all decided)."""
    if "decided" not in table:
        return np.ones(len(table), dtype=bool)
    return table["decided"].to_numpy(dtype=bool)


def _decided_text(table: pd.DataFrame) -> str:
    """``", 100 % of the 5 it decides"`` where the simulator leaves some terrains undecided."""
    if "decided" not in table or not undecided(table):
        return ""
    known = int(table["label"].notna().sum()) - undecided(table)
    if not known:
        return ", none of which the simulator decides"
    return f", {accuracy(table, decided_only=True):.0%} of the {known} it decides"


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
    undecided = cells("decided") == 0 if "decided" in table else np.zeros_like(correct, dtype=bool)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    top = max(float(np.nanmax(simulator)) if np.isfinite(simulator).any() else 1.0, threshold * 100 + 1)
    low = min(float(np.nanmin(simulator)) if np.isfinite(simulator).any() else 0.0, threshold * 100 - 1)
    panels = [
        (
            model,
            "model: probability of traversing" if classifier else "model: predicted advancement (cm)",
            dict(vmin=0, vmax=1) if classifier else dict(norm=TwoSlopeNorm(threshold * 100, low, top)),
            "{:.2f}",
        ),
        (simulator, "simulator: advancement in Δt (cm)", dict(norm=TwoSlopeNorm(threshold * 100, low, top)), "{:.0f}"),
    ]
    for ax, (values, title, scale, fmt) in zip(axes, panels):
        image = ax.imshow(values, cmap=TRAVERSABILITY_CMAP, origin="lower", aspect="auto", **scale)
        plt.colorbar(image, ax=ax, label=title.split(": ")[1])
        for i in range(len(heights)):
            for j in range(len(distances)):
                if np.isfinite(values[i, j]):
                    ax.text(j, i, fmt.format(values[i, j]), ha="center", va="center", fontsize=7)
                if undecided[i, j]:
                    ax.add_patch(Rectangle((j - 0.47, i - 0.47), 0.94, 0.94, fill=False, ec="gray", lw=1.5, ls=":"))
                elif correct[i, j] == 0:
                    ax.add_patch(Rectangle((j - 0.47, i - 0.47), 0.94, 0.94, fill=False, ec="black", lw=2.5))
        ax.set_xticks(range(len(distances)), [f"{d * 100:.0f}" for d in distances])
        ax.set_yticks(range(len(heights)), [f"{h * 100:.0f}" for h in heights])
        ax.set_xlabel(_AXIS["distance"])
        ax.set_ylabel(_AXIS["height"])
        ax.set_title(title)
    fixed = fixed_parameters(params)
    fig.suptitle(
        f"Walls of every height and distance: model and simulator agree on {accuracy(table):.0%} "
        f"of the cells{_decided_text(table)}\n(framed: they disagree; dotted: the simulator's runs leave "
        f"the cell undecided) threshold {threshold * 100:.0f} cm; "
        f"{fixed + '; ' if fixed else ''}{_runs_text(table, 'cell', 'in each')}"
    )
    fig.tight_layout()
    return fig


def accuracy_figure(scores: dict, decided: dict | None = None):
    """Accuracy of the model against the simulator per sweep; ``decided``: the same over the
    terrains the simulator decides (:func:`study.decided`), drawn as diamonds."""
    names = [k for k in scores if k != "all"]
    fig, ax = plt.subplots(figsize=(6, 3.4))
    values = [scores[k] * 100 for k in names]
    ax.bar(
        [k.replace("_", " ") for k in names],
        values,
        color=["tab:green" if v >= 75 else "tab:orange" if v >= 50 else "tab:red" for v in values],
    )
    for k, v in enumerate(values):
        ax.text(k, v + 1, f"{v:.0f} %", ha="center", fontsize=9)
    ax.axhline(
        scores.get("all", np.nan) * 100,
        color="black",
        ls="--",
        lw=1,
        label=f"all crafted terrains: {scores.get('all', np.nan):.0%}",
    )
    if decided:
        ax.plot(
            range(len(names)),
            [decided.get(k, np.nan) * 100 for k in names],
            "D",
            color="black",
            ls="",
            label="on the terrains the simulator decides",
        )
    ax.set_ylim(0, 110)
    ax.set_ylabel("accuracy against the simulator (%)")
    ax.set_xlabel("sweep of crafted terrains")
    ax.set_title(
        "Where the model agrees with the simulator on crafted terrains\n"
        "(green: 75 % or more, orange: 50 to 75 %, red: below 50 %)",
        fontsize=10,
    )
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
                table, threshold, config.get(kind)
            )
        else:
            figures[f"{kind.replace('_', ' ').capitalize()}: model vs simulator"] = sweep_figure(
                kind, table, threshold, patches.get(kind), resolution, sensor, config.get(kind)
            )
    if tables:
        figures["Accuracy against the simulator per sweep"] = accuracy_figure(
            results["accuracy"], results.get("decided_accuracy")
        )
    return figures
