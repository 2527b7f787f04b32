"""Traversability over a whole map: the model's probability at every strided position for
several headings (heading k is k * 360 / headings degrees counter-clockwise from east)."""

from __future__ import annotations

import numpy as np
import torch

from . import frames
from .io import atomic_path
from .patches import Cropper, PatchGeometry


def patch_fits(geometry: PatchGeometry, shape, rows, cols, yaw: float) -> np.ndarray:
    """True where the whole patch at heading ``yaw`` lies inside the map."""
    res = geometry.resolution
    along = np.array([-geometry.behind, -geometry.behind, geometry.ahead, geometry.ahead]) / res
    across = np.array([-1, 1, -1, 1]) * geometry.size / 2
    c, s = np.cos(yaw), np.sin(yaw)
    ok = np.ones(np.shape(rows), dtype=bool)
    for a, b in zip(along, across):
        col = cols + a * c - b * s
        row = rows - (a * s + b * c)
        ok &= (col >= -0.5) & (col <= shape[1] - 0.5) & (row >= -0.5) & (row <= shape[0] - 0.5)
    return ok


@torch.no_grad()
def traversability_map(model, meta: dict, heights: np.ndarray, resolution: float, headings: int = 4,
                       stride: int = 5, batch_size: int = 1024) -> dict:
    """Probabilities (headings, grid rows, grid cols); NaN where no patch fits.

    Returns a dict with ``probability``, the pixel ``rows`` and ``cols`` of the grid, the
    ``yaws`` and the ``resolution``.
    """
    patch = meta["patch"]
    geometry = PatchGeometry(patch["behind"], patch["ahead"], patch["resolution"])
    cropper = Cropper(heights, resolution, geometry)
    grid_rows = np.arange(stride // 2, heights.shape[0], stride)
    grid_cols = np.arange(stride // 2, heights.shape[1], stride)
    rr, cc = np.meshgrid(grid_rows, grid_cols, indexing="ij")
    yaws = np.arange(headings) * 2 * np.pi / headings
    probability = np.full((headings, len(grid_rows), len(grid_cols)), np.nan, dtype=np.float32)
    dev = next(model.parameters()).device
    model.eval()
    for k, yaw in enumerate(yaws):
        fits = patch_fits(geometry, heights.shape, rr, cc, yaw)
        where = np.argwhere(fits)
        for start in range(0, len(where), batch_size):
            chunk = where[start:start + batch_size]
            r, c = grid_rows[chunk[:, 0]], grid_cols[chunk[:, 1]]
            patches = cropper.crop_many(r, c, np.full(len(r), yaw), dtype=np.float32)
            logits = model(torch.from_numpy(patches).unsqueeze(1).to(dev))
            probability[k, chunk[:, 0], chunk[:, 1]] = torch.softmax(logits, 1)[:, 1].cpu().numpy()
    return {"probability": probability, "rows": grid_rows, "cols": grid_cols, "yaws": yaws,
            "resolution": np.float64(resolution)}


def save_travmap(path, result: dict) -> None:
    with atomic_path(path) as tmp:
        np.savez_compressed(tmp, **result)
