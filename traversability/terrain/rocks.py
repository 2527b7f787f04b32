"""Rocks: a rock field (the positive half of a simplex noise), boulders, the thesis's rocky arc,
the rock texture added on top of a map, and scree (rocks of several sizes on rolling ground)."""

from __future__ import annotations

import numpy as np

from .noise import _normalise, simplex


def rock_field(shape, resolution, seed, height, rock_size=0.2):
    """Flat ground strewn with rocks: the positive half of a simplex noise of ``rock_size``
    metres, up to ``height`` metres tall (the rocks of arc_rocks)."""
    return (np.maximum(0.0, simplex(shape, resolution, rock_size, seed)) * height).astype(np.float32)


def boulders(shape, resolution, seed, height, rock_size=0.2):
    """A field of rocks up to ``height`` metres on flat ground (arc_rocks without its dome):
    the training counterpart of arc_rocks' rocks, which no other map has (past the thesis)."""
    return rock_field(shape, resolution, seed, height, rock_size)


def arc_rocks(shape, resolution, seed, height, rock_height=0.06, rock_size=0.2):
    """A big rocky bump in the middle: a raised-cosine dome of ``height`` metres plus rocks."""
    rows, cols = shape
    yy, xx = np.mgrid[0:rows, 0:cols].astype(np.float32)
    radius = np.hypot((yy - rows / 2) / (rows / 2), (xx - cols / 2) / (cols / 2))
    dome = np.where(radius < 0.8, 0.5 * (1 + np.cos(np.pi * radius / 0.8)), 0.0) * height
    return (dome + rock_field(shape, resolution, seed + 1, rock_height, rock_size)).astype(np.float32)


def scree(shape, resolution, seed, height, sizes=(0.05, 0.15, 0.4), rock_heights=(0.02, 0.05, 0.12), feature_size=4.0):
    """Rolling ground of ``height`` metres (hills of ``feature_size`` metres) strewn with rocks
    at several scales, pebbles to boulders: a rock field of each of ``sizes`` (metres) up to
    the matching ``rock_heights`` (metres), stacked."""
    if len(sizes) != len(rock_heights):
        raise ValueError(f"scree: {len(sizes)} sizes but {len(rock_heights)} rock_heights")
    ground = _normalise(simplex(shape, resolution, feature_size, seed)) * height
    rocks = sum(
        rock_field(shape, resolution, seed + 1 + i, h, size) for i, (size, h) in enumerate(zip(sizes, rock_heights))
    )
    return (ground + rocks).astype(np.float32)


def rocks(shape, resolution, seed, height, feature_sizes=(0.1, 0.2, 0.5)) -> np.ndarray:
    """Rock texture: sum of simplex noises of the given feature sizes (metres), ``height``
    metres peak to peak; added on top of a map."""
    n = sum(simplex(shape, resolution, f, seed + i) for i, f in enumerate(feature_sizes))
    return ((_normalise(n) - 0.5) * height).astype(np.float32)
