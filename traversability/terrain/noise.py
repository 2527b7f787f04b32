"""Noise and masks the recipes are made of: 2-D simplex noise (the ``noise`` package), its
fractal sum, scaling to [0, 1], the lines where a noise crosses zero, and the world grid."""

from __future__ import annotations

import cv2
import noise
import numpy as np


def simplex(
    shape, resolution: float, feature_size: float, seed: int, octaves: int = 1, persistence: float = 0.5
) -> np.ndarray:
    """Simplex noise in about [-1, 1] on the pixel grid; ``feature_size`` in metres.

    ``noise.snoise2`` is a scalar C function; evaluating it over a frompyfunc grid costs
    about a second per megapixel, cheap next to simulation, and keeps the well-known
    implementation rather than a hand-written vectorised one.
    """
    rows, cols = shape
    rng = np.random.default_rng(seed)
    ox, oy = rng.uniform(-5000.0, 5000.0, size=2)
    scale = resolution / feature_size
    ys = (np.arange(rows) * scale + oy)[:, None]
    xs = (np.arange(cols) * scale + ox)[None, :]
    f = np.frompyfunc(lambda x, y: noise.snoise2(x, y, octaves=octaves, persistence=persistence), 2, 1)
    return f(xs, ys).astype(np.float32)


def fractal(shape, resolution: float, feature_size: float, seed: int, octaves: int = 5, persistence: float = 0.5):
    """Fractal (multi-octave) simplex noise scaled to [0, 1]: ``octaves`` layers, each of half the
    feature size and ``persistence`` times the amplitude of the one before (fBm)."""
    return _normalise(simplex(shape, resolution, feature_size, seed, octaves, persistence))


def _normalise(n: np.ndarray) -> np.ndarray:
    """Scale to [0, 1] (a constant array maps to zeros)."""
    lo, hi = float(n.min()), float(n.max())
    return np.zeros_like(n) if hi - lo < 1e-12 else (n - lo) / (hi - lo)


def _line_distance(n: np.ndarray, resolution: float) -> np.ndarray:
    """Distance (metres) of every pixel to the zero-crossing lines of ``n``."""
    sign = n > 0
    crossing = np.zeros_like(sign)
    crossing[:, 1:] |= sign[:, 1:] != sign[:, :-1]
    crossing[1:, :] |= sign[1:, :] != sign[:-1, :]
    return cv2.distanceTransform((~crossing).astype(np.uint8), cv2.DIST_L2, 5) * resolution


def _line_mask(n: np.ndarray, resolution: float, width: float) -> np.ndarray:
    """Pixels within width/2 metres of the zero-crossing lines of ``n``."""
    return _line_distance(n, resolution) <= width / 2.0


def world_grid(shape, resolution: float) -> tuple[np.ndarray, np.ndarray]:
    """(x east, y north) metres of every pixel centre from the map centre (row 0 = north)."""
    rows, cols = shape
    yy, xx = np.mgrid[0:rows, 0:cols]
    return (xx + 0.5 - cols / 2) * resolution, (rows / 2 - yy - 0.5) * resolution


def along(shape, resolution: float, angle: float) -> np.ndarray:
    """Metres along heading ``angle`` (radians, 0 = east, counter-clockwise) from the map centre."""
    x, y = world_grid(shape, resolution)
    return x * np.cos(angle) + y * np.sin(angle)


def random_angle(seed: int, angle: float | None) -> float:
    """``angle`` itself, or a heading drawn from ``seed`` when it is None."""
    return float(np.random.default_rng([seed, 7]).uniform(0.0, 2 * np.pi)) if angle is None else float(angle)
