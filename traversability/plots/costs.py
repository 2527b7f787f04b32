"""Figures of what the run cost: its jobs in time."""

from __future__ import annotations

import pandas as pd
from matplotlib.patches import Patch

from .common import plt


def timeline_figure(frame: pd.DataFrame, named: int = 9):
    """The jobs of ``frame`` (:func:`traversability.report.tables.job_timeline`: ``rule``,
    ``start``, ``end`` in minutes, ``slot``) as bars in time, one row per slot: the ``named``
    rules of the most job-minutes each in a colour of their own, the others grey."""
    minutes = (frame["end"] - frame["start"]).groupby(frame["rule"]).sum().sort_values(ascending=False)
    top = list(minutes.index[:named])
    # tab10 less its grey (index 7), which is the other rules' colour
    palette = [plt.get_cmap("tab10")(k) for k in (0, 1, 2, 3, 4, 5, 6, 8, 9)]
    colours = {rule: palette[k % len(palette)] for k, rule in enumerate(top)}
    slots = int(frame["slot"].max()) + 1
    span = float(frame["end"].max())
    busy = float(minutes.sum()) / (slots * span) if span > 0 else 1.0
    entries = len(top) + (len(minutes) > len(top))  # the legend's lines, beside the slots
    fig, ax = plt.subplots(figsize=(12, max(0.45 * slots + 1.6, 0.22 * entries + 1.2)))
    for (rule, slot), group in frame.groupby(["rule", "slot"]):
        ax.broken_barh(
            list(zip(group["start"], group["end"] - group["start"])),
            (slot - 0.4, 0.8),
            facecolors=colours.get(rule, (0.7, 0.7, 0.7, 1.0)),
            edgecolors="white",
            linewidth=0.3,
        )
    handles = [Patch(color=colours[rule], label=f"{rule} ({minutes[rule]:.0f} job-min)") for rule in top]
    if len(minutes) > len(top):
        handles.append(Patch(color=(0.7, 0.7, 0.7, 1.0), label=f"{len(minutes) - len(top)} other rules"))
    ax.legend(handles=handles, loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8, frameon=False)
    ax.set_yticks(range(slots))
    ax.set_ylim(-0.6, slots - 0.4)
    ax.invert_yaxis()
    ax.set_xlim(0, span)
    ax.set_xlabel("minutes since the first job began")
    ax.set_ylabel("job slot")
    ax.set_title(
        f"The run's {len(frame)} jobs in time: {span:.1f} minutes, the {slots} slots busy {busy:.0%} of it\n"
        "(a gap in a row is time that slot ran nothing; a job of two threads holds one slot)"
    )
    fig.tight_layout()
    return fig
