"""Figures of the study, by stage. Axes carry units; titles say what the reader should see.

:mod:`.common` selects matplotlib's Agg backend before pyplot is imported and holds what all
figures share (``plt``, ``TRAVERSABILITY_CMAP``, ``figure_bytes``, ``save_figure``,
``write_figures``); the stages' figures are in :mod:`.maps`, :mod:`.dataset`, :mod:`.models`,
:mod:`.travmap`, :mod:`.robots`, :mod:`.threshold`, :mod:`.robustness`, :mod:`.interpret` and
:mod:`.errors` (the error analysis). This package
re-exports the shared names and every stage's figures. All of it is light: it imports
matplotlib, numpy and pandas, but neither torch nor pybullet (:mod:`.robustness` scores the
sweep tables with :func:`traversability.study.accuracy`, not the study's simulation; the
computations of :mod:`.interpret` are in :mod:`traversability.interpret`, which imports it).
"""

from .common import (
    TRAVERSABILITY_CMAP,
    colour_surface,
    crs_axes,
    draw_heightmap,
    figure_bytes,
    plt,
    save_figure,
    shaded,
    write_figures,
)
from .costs import timeline_figure
from .dataset import (
    advancement_per_map,
    patch_2d_3d,
    patch_outline,
    patches_by_advancement,
    spawns_figure,
    trajectory_figure,
)
from .errors import error_bins_figure, error_figures, error_scatter_figure, walks_figure
from .interpret import exemplar_figure, feature_density, feature_scatter, grad_cam_figure
from .maps import gallery_figures, map_gallery, map_gallery_3d, map_render_3d, save_heightmap_preview
from .models import regression_figure, regression_scatter, reliability_diagram, roc_curves, training_curves
from .robots import robots_travmap_figure
from .robustness import accuracy_figure, grid_figure, robustness_figures, sweep_figure
from .threshold import threshold_figures
from .travmap import compass, heading_figure, path_figure, save_travmap_figure, travmap_figure, travmap_render_3d

__all__ = [
    "TRAVERSABILITY_CMAP",
    "accuracy_figure",
    "advancement_per_map",
    "colour_surface",
    "compass",
    "crs_axes",
    "draw_heightmap",
    "error_bins_figure",
    "error_figures",
    "error_scatter_figure",
    "exemplar_figure",
    "feature_density",
    "feature_scatter",
    "figure_bytes",
    "grad_cam_figure",
    "grid_figure",
    "heading_figure",
    "gallery_figures",
    "map_gallery",
    "map_gallery_3d",
    "map_render_3d",
    "patch_2d_3d",
    "patch_outline",
    "patches_by_advancement",
    "path_figure",
    "plt",
    "regression_figure",
    "regression_scatter",
    "reliability_diagram",
    "robots_travmap_figure",
    "robustness_figures",
    "roc_curves",
    "save_figure",
    "save_heightmap_preview",
    "save_travmap_figure",
    "shaded",
    "spawns_figure",
    "sweep_figure",
    "threshold_figures",
    "timeline_figure",
    "training_curves",
    "trajectory_figure",
    "travmap_figure",
    "travmap_render_3d",
    "walks_figure",
    "write_figures",
]
