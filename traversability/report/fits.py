"""A section per fitted robot (rule fit_summary): recorded against simulated advancement per
map before and after the fit, the parameters found with their uncertainty, and the agreement
of the traversable shares on the maps of the fit and on the maps held out of it."""

from __future__ import annotations

import html
import math

import numpy as np
import pandas as pd

from ..io import read_json
from .html import _as_list, _img, _table


def advancement_figure(summary: dict) -> bytes:
    """Per map, the recorded advancement's histogram against the simulated one's before and
    after the fit (density), with the label threshold."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..plots.common import figure_bytes

    maps = list(summary["maps"])
    bins = np.asarray(summary["bins"])
    centres, width = (bins[:-1] + bins[1:]) / 2, np.diff(bins)
    fig, axes = plt.subplots(1, len(maps), figsize=(3.2 * len(maps), 2.8), sharey=True, squeeze=False)
    for ax, name in zip(axes[0], maps):
        entry = summary["maps"][name]
        for label, style in (
            ("recorded", dict(color="black", lw=2)),
            ("before", dict(color="tab:red", ls="--")),
            ("after", dict(color="tab:blue")),
        ):
            counts = np.asarray(entry[label]["histogram"], dtype=float)
            ax.step(centres, counts / max(counts.sum(), 1) / width, where="mid", label=label, **style)
        ax.axvline(summary.get("threshold", 0.10), color="grey", lw=0.8)
        ax.set_title(f"{name} ({'fit' if entry['fit'] else 'held out'})")
        ax.set_xlabel("advancement over the window (m)")
    axes[0][0].set_ylabel("density (1/m)")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(
        "Recorded and simulated advancement per map: the fitted robot's (blue) should follow the recorded (black)"
    )
    return figure_bytes(fig)


def _number(value: float, digits: int = 3) -> str:
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{digits}f}"


def fits_section(summary_files) -> list[str]:
    """The section of every fit of the config's reference_runs (none: nothing)."""
    files = _as_list(summary_files)
    if not files:
        return []
    out = [
        "<h2 id='fits'>Robots fitted to recorded runs</h2>",
        "<p>Each fit frees some physical parameters of a robot and searches them with CMA-ES for the values "
        "whose simulated runs, driven again from the recorded runs' own first poses and read at their own "
        "times, match the recorded ones on the fit maps: the advancement's distribution (Wasserstein distance) "
        "plus the traversable share and the stall and flip rates. Below, every recorded run driven again in "
        "full before and after the fit, on the fit maps and on the maps held out of it.</p>",
    ]
    for path in files:
        summary = read_json(path)
        out.append(f"<h3>{html.escape(summary['name'])}</h3>")
        rows = [
            {
                "parameter": p["name"],
                "range": f"[{p['low']:g}, {p['high']:g}]{' log' if p['log'] else ''}",
                "found": f"{summary['best']['values'][p['name']]:.4g}",
                "CMA-ES std": f"{summary['uncertainty'][p['name']]['cma_std']:.3g}",
                f"std of the best {summary['uncertainty'][p['name']]['top']}": f"{summary['uncertainty'][p['name']]['top_std']:.3g}",
            }
            for p in summary["parameters"]
        ]
        out.append(_table(pd.DataFrame(rows)))
        per_map = [
            {
                "map": name,
                "use": "fit" if entry["fit"] else "held out",
                "recorded share": _number(entry["recorded"]["share"]),
                "before": _number(entry["before"]["share"]),
                "after": _number(entry["after"]["share"]),
                "stall rate rec / before / after": " / ".join(
                    _number(entry[k]["stall_rate"], 2) for k in ("recorded", "before", "after")
                ),
                "flip rate rec / before / after": " / ".join(
                    _number(entry[k]["flip_rate"], 2) for k in ("recorded", "before", "after")
                ),
                "median turn over the window (°) rec / before / after": " / ".join(
                    _degrees(entry[k].get("heading_change_quartiles")) for k in ("recorded", "before", "after")
                ),
            }
            for name, entry in summary["maps"].items()
        ]
        out.append(_table(pd.DataFrame(per_map)))
        out.append(
            "<p class='note'>The median turn is how far the heading turned over the label's window: how "
            "much the terrain knocks the robot about, which none of the free parameters may reach (a "
            "recorded robot that turns far more than the simulated one on a map is one the simulator "
            "does not jostle as the record's world did).</p>"
        )
        agreement = [
            {
                "maps": group.replace("_", " "),
                "Spearman before": _number(summary["agreement"]["before"][group]["spearman"]),
                "Spearman after": _number(summary["agreement"]["after"][group]["spearman"]),
                "mean |share difference| before": _number(summary["agreement"]["before"][group]["mean_abs_difference"]),
                "after": _number(summary["agreement"]["after"][group]["mean_abs_difference"]),
            }
            for group in ("fit", "held_out", "all")
        ]
        out.append(
            "<p>Agreement of the traversable shares across maps (Spearman's rank correlation, undefined "
            "under two maps; the mean absolute difference of the shares):</p>"
        )
        out.append(_table(pd.DataFrame(agreement)))
        out.append(_img(advancement_figure(summary), f"advancement of {summary['name']}"))
    return out


def _degrees(quartiles) -> str:
    """The median of a map summary's heading-change quartiles (rad) in degrees; – without one
    (a summary written before the heading change was measured)."""
    if not quartiles or not np.isfinite(quartiles[1]):
        return "–"
    return f"{np.degrees(quartiles[1]):.1f}"
