"""The errors of the elevation maps that users run the estimator on, applied to a whole map.

A drone survey's DEM or a robot's local elevation map is the ground plus what its sensor and
its mapping add: per-cell noise, cells coarser than the model's, blur, steps where two scans
were stitched out of register, and gaps (shadows behind obstacles, water, nodata) that the
map's pipeline fills by inpainting. Each model here takes a heightmap (metres, row 0 north)
and returns the map a user would have, deterministic for a seed; ``benchmarks/map_errors.py``
measures the estimator on them, and :mod:`traversability.augment` models the same errors on
training patches.
"""

from __future__ import annotations

import cv2
import numpy as np


def noise(heights: np.ndarray, resolution: float, amount: float, seed: int = 0, cell: float = 0.0) -> np.ndarray:
    """Gaussian noise of ``amount`` metres standard deviation, one value per cell of ``cell``
    metres (per pixel when ``cell`` is at most the resolution)."""
    rng = np.random.default_rng(seed)
    rows, cols = heights.shape
    side = max(1, int(round(cell / resolution)))
    draw = rng.normal(0.0, amount, size=(-(-rows // side), -(-cols // side))).astype(np.float32)
    return heights + np.kron(draw, np.ones((side, side), np.float32))[:rows, :cols]


def blur(heights: np.ndarray, resolution: float, amount: float, seed: int = 0) -> np.ndarray:
    """A Gaussian blur of ``amount`` metres standard deviation (a smoothing sensor or filter)."""
    sigma = amount / resolution
    return cv2.GaussianBlur(heights, (0, 0), sigmaX=sigma, borderType=cv2.BORDER_REPLICATE)


def coarse(heights: np.ndarray, resolution: float, amount: float, seed: int = 0) -> np.ndarray:
    """Cells of ``amount`` metres: the map averaged over them and resampled bilinearly back to
    the model's grid, as a coarser DEM resampled to the model's resolution is."""
    factor = max(1, int(round(amount / resolution)))
    rows, cols = heights.shape
    small = cv2.resize(heights, (-(-cols // factor), -(-rows // factor)), interpolation=cv2.INTER_AREA)
    return cv2.resize(small, (cols, rows), interpolation=cv2.INTER_LINEAR)


def steps(heights: np.ndarray, resolution: float, amount: float, seed: int = 0, spacing: float = 2.0) -> np.ndarray:
    """Registration steps: the map cut by random straight lines about ``spacing`` metres apart,
    each strip between them offset by up to ``amount`` metres (uniform, either sign), as a
    map stitched from scans slightly out of register is."""
    rng = np.random.default_rng(seed)
    rows, cols = heights.shape
    yy, xx = np.mgrid[0:rows, 0:cols].astype(np.float32) * resolution
    out = heights.copy()
    lines = max(1, int(round(max(rows, cols) * resolution / spacing)))
    for _ in range(lines):
        angle = rng.uniform(0.0, np.pi)
        through = rng.uniform(0.0, [rows * resolution, cols * resolution])
        side = (xx - through[1]) * np.cos(angle) + (yy - through[0]) * np.sin(angle) > 0
        out += np.float32(rng.uniform(-amount, amount)) * side
    return out


def gaps(heights: np.ndarray, resolution: float, amount: float, seed: int = 0, size: float = 0.15) -> np.ndarray:
    """A share ``amount`` of the map missing in blobs of about ``size`` metres, filled by
    OpenCV's inpainting (the Navier-Stokes method), as a map's pipeline fills its nodata."""
    rng = np.random.default_rng(seed)
    rows, cols = heights.shape
    side = max(1, int(round(size / resolution)))
    coarse_mask = rng.random((-(-rows // side), -(-cols // side))) < amount
    mask = np.kron(coarse_mask, np.ones((side, side), bool))[:rows, :cols]
    if not mask.any():
        return heights.copy()
    # float32 heights, a 2 px radius; Telea's method filled gaps of a plane metres off in float32
    return cv2.inpaint(heights.astype(np.float32), mask.astype(np.uint8), 2, cv2.INPAINT_NS)


# The error models by name: name -> function(heights, resolution, amount, seed) -> heights.
MAP_ERRORS = {"noise": noise, "blur": blur, "coarse": coarse, "steps": steps, "gaps": gaps}


def apply(heights: np.ndarray, resolution: float, error: str, amount: float, seed: int = 0, **options) -> np.ndarray:
    """``heights`` with one of :data:`MAP_ERRORS` of size ``amount`` (its unit is the
    model's: metres, or a share of the map for gaps); float32."""
    if error not in MAP_ERRORS:
        raise ValueError(f"unknown map error {error!r} (known: {', '.join(MAP_ERRORS)})")
    heights = np.asarray(heights, dtype=np.float32)
    if amount == 0:
        return heights.copy()
    return MAP_ERRORS[error](heights, resolution, amount, seed, **options).astype(np.float32)
