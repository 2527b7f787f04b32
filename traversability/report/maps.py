"""The traversability maps and a least-risk path over each."""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np

from .. import planning, plots
from .html import _img


def travmaps_section(travmap_files, maps: dict, paths: dict | None, georeferences: dict | None = None) -> list[str]:
    """Each travmap in 2-D and 3-D and a least-risk path over it (between the configured
    ``paths`` of its map, else :func:`planning.default_endpoints`). ``georeferences``: map ->
    :class:`~traversability.raster.Georeference` of a map read from a GeoTIFF, whose figures
    then carry its CRS coordinates on their axes."""
    from ..gis import figure_crs

    out = [
        "<h2>Traversability maps</h2>",
        "<p>Probability that the robot advances more than the threshold from each position, facing "
        "each heading; the minimum over headings is the orientation-free map.</p>",
    ]
    for f in travmap_files:
        name = Path(f).stem
        with np.load(f) as data:
            result = {k: data[k] for k in data.files}
        heights, resolution = maps[name]
        crs = figure_crs((georeferences or {}).get(name), heights.shape)
        out.append(f"<h3>{html.escape(name)}</h3>")
        figure = plots.travmap_figure(heights, resolution, result, name, crs)
        out.append(_img(plots.figure_bytes(figure), f"travmap {name}"))
        out.append(
            _img(plots.figure_bytes(plots.travmap_render_3d(heights, resolution, result, name)), f"travmap 3-D {name}")
        )
        # past the thesis: the map's point is planning; a least-risk path between two far points
        chosen = (paths or {}).get(name)
        ends = (
            (tuple(chosen["start"]), tuple(chosen["goal"]))
            if chosen
            else planning.default_endpoints(result, shape=heights.shape)
        )
        if ends:
            plan = planning.plan_path(result, *ends, shape=heights.shape)
            out.append(
                _img(
                    plots.figure_bytes(plots.path_figure(heights, resolution, result, plan, name, crs)), f"path {name}"
                )
            )
            out.append(f"<p class='note'>{html.escape(plan['message'])}</p>")
    return out
