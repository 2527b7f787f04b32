"""The thesis's recipes (Chavez-Garcia et al. 2018): sums of 2-D simplex noise shaped as bumps
``max(0, n)``, steps by quantising ``n``, hills ``n``, bars and rails on the zero-crossing lines
of ``n``; and a plane (ramp). Heights in metres, row 0 north."""

from __future__ import annotations

import numpy as np

from .noise import _line_mask, _normalise, along, simplex


def flat(shape, resolution, seed, height=0.0):
    return np.zeros(shape, dtype=np.float32)


def bumps(shape, resolution, seed, height, feature_size=1.0, octaves=2):
    """Rounded bumps up to ``height`` metres: max(0, n), n of ``feature_size`` metres."""
    n = np.maximum(0.0, simplex(shape, resolution, feature_size, seed, octaves))
    return (n / max(float(n.max()), 1e-9) * height).astype(np.float32)


def bars(shape, resolution, seed, height, feature_size=2.0, width=0.1):
    """Walls ``width`` metres thick and ``height`` metres tall along noise zero-crossings."""
    mask = _line_mask(simplex(shape, resolution, feature_size, seed), resolution, width)
    return (mask * height).astype(np.float32)


def rails(shape, resolution, seed, height, feature_size=3.0, width=0.08):
    """Flat ground cut by slots (trenches) ``width`` metres wide and ``height`` metres deep."""
    mask = _line_mask(simplex(shape, resolution, feature_size, seed), resolution, width)
    return (mask * -height).astype(np.float32)


def steps(shape, resolution, seed, height, feature_size=2.0, levels=4):
    """Terraces: smooth noise quantised to ``levels`` flat levels spanning ``height`` metres."""
    n = _normalise(simplex(shape, resolution, feature_size, seed))
    return (np.minimum(np.floor(n * levels), levels - 1) / max(levels - 1, 1) * height).astype(np.float32)


def slope(shape, resolution, seed, height, feature_size=5.0, octaves=1):
    """Rolling hills and ramps: ``height`` metres between the lowest and highest point."""
    return (_normalise(simplex(shape, resolution, feature_size, seed, octaves)) * height).astype(np.float32)


def ramp(shape, resolution, seed, height, angle=0.0, bumps=0.0, feature_size=0.5):
    """A plane rising by ``height`` metres across the map towards heading ``angle`` (rad,
    0 = east), plus ``bumps`` metres of simplex unevenness of ``feature_size`` metres."""
    distance = along(shape, resolution, angle)
    span = max(float(distance.max() - distance.min()), 1e-9)
    plane = (distance - distance.min()) / span * height
    if bumps:
        plane = plane + np.maximum(0.0, simplex(shape, resolution, feature_size, seed)) * bumps
    return plane.astype(np.float32)


def holes(shape, resolution, seed, height, feature_size=0.8, fill=0.25):
    """Holes ``height`` metres deep covering about ``fill`` of the map."""
    n = simplex(shape, resolution, feature_size, seed)
    cut = np.quantile(n, fill)
    return ((n < cut) * -height).astype(np.float32)
