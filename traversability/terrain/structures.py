"""Built and man-made shapes: a wall, a step, corridors, flights of stairs, kerbs, ditches and a
quarry's terraces. Distances in metres from the map centre, headings in radians (0 = east,
counter-clockwise); a heading left as None is drawn from the seed."""

from __future__ import annotations

import numpy as np

from .noise import _line_distance, _normalise, along, random_angle, simplex, world_grid


def wall(shape, resolution, seed, height, distance=1.0, thickness=0.1, angle=0.0, length=None):
    """A straight wall ``height`` metres tall, its near face ``distance`` metres from the
    map centre along heading ``angle`` (radians, 0 = east), ``thickness`` metres thick and
    ``length`` metres long (default: across the whole map)."""
    x, y = world_grid(shape, resolution)
    forward = x * np.cos(angle) + y * np.sin(angle)
    across = -x * np.sin(angle) + y * np.cos(angle)
    mask = (forward >= distance) & (forward < distance + thickness)
    if length is not None:
        mask &= np.abs(across) <= length / 2
    return (mask * height).astype(np.float32)


def step(shape, resolution, seed, height, distance=1.0, angle=0.0):
    """A single step up of ``height`` metres, ``distance`` metres from the centre along ``angle``."""
    return wall(shape, resolution, seed, height, distance=distance, thickness=1e9, angle=angle)


def corridor(shape, resolution, seed, height, widths=(0.4, 0.6, 0.8, 1.0), wall_thickness=0.1):
    """Parallel pairs of north-south walls ``height`` metres tall forming passages of the
    given ``widths`` (metres), spread evenly from west to east."""
    rows, cols = shape
    heights = np.zeros(shape, dtype=np.float32)
    centres = np.linspace(0, cols, len(widths) + 2)[1:-1]
    for centre, width in zip(centres, widths):
        half = width / 2 / resolution
        thick = max(1, int(round(wall_thickness / resolution)))
        for edge in (int(round(centre - half)) - thick, int(round(centre + half))):
            heights[:, max(edge, 0) : max(edge + thick, 0)] = height
    return heights


def stairs(shape, resolution, seed, height, tread=0.3, steps=5, landing=1.0, directions=2, angle=None):
    """Flights of stairs: risers ``height`` metres tall, treads ``tread`` metres deep, ``steps``
    risers a flight, up to a landing ``landing`` metres long and down again to a ground landing,
    repeating along a heading (``angle``, else drawn from the seed). With ``directions`` > 1 the
    highest of that many such staircases, each of its own heading and phase: stairs that climb
    in several directions, every level still a whole number of risers."""
    rng = np.random.default_rng([seed, 1])
    directions = max(int(directions), 1)
    if angle is None:  # the first heading as every recipe draws it, the others at random
        headings = [random_angle(seed, None), *rng.uniform(0, 2 * np.pi, directions - 1)]
    else:  # evenly spread from the given one
        headings = [angle + k * np.pi / directions for k in range(directions)]
    half = landing + (steps - 1) * tread  # ground landing / 2, the flight, top landing / 2
    levels = np.zeros(shape, dtype=np.int32)
    for heading in headings:
        p = np.mod(along(shape, resolution, heading) + rng.uniform(0, 2 * half), 2 * half)
        q = np.where(p <= half, p, 2 * half - p)  # the period folded: up on one side, down on the other
        level = np.clip(np.floor((q - landing / 2) / tread) + 1, 0, steps).astype(np.int32)
        levels = np.maximum(levels, level)
    return (levels * np.float32(height)).astype(np.float32)


def kerbs(shape, resolution, seed, height, feature_size=3.0, straight=False, spacing=2.0, width=None, angle=None):
    """Flat ground with kerbs ``height`` metres tall, a road's edge: the ground steps up where a
    noise of ``feature_size`` metres is positive (curved kerbs) or, ``straight``, in bands
    ``spacing`` metres wide across a heading (``angle``, else drawn from the seed). With
    ``width`` (metres), kerbstones of that width along those edges instead of steps."""
    if straight:
        n = np.sin(np.pi * along(shape, resolution, random_angle(seed, angle)) / spacing).astype(np.float32)
    else:
        n = simplex(shape, resolution, feature_size, seed)
    raised = _line_distance(n, resolution) <= width / 2.0 if width is not None else n > 0
    return (raised * np.float32(height)).astype(np.float32)


def ditches(shape, resolution, seed, height, width=0.4, profile="V", feature_size=3.0, rolling=0.0, rolling_size=5.0):
    """Ground cut by ditches ``height`` metres deep and ``width`` metres wide along the
    zero-crossing lines of a noise of ``feature_size`` metres, of ``profile`` "V" (straight sides)
    or "U" (a half ellipse); the ground flat, or rolling over ``rolling`` metres in hills of
    ``rolling_size`` metres."""
    r = _line_distance(simplex(shape, resolution, feature_size, seed), resolution) / (width / 2.0)
    if profile == "V":
        cut = np.maximum(0.0, 1.0 - r)
    elif profile == "U":
        cut = np.sqrt(np.maximum(0.0, 1.0 - r**2))
    else:
        raise ValueError(f"ditches: profile must be 'V' or 'U', got {profile!r}")
    ground = _normalise(simplex(shape, resolution, rolling_size, seed + 1)) * rolling if rolling else 0.0
    return (ground - cut * height).astype(np.float32)


def terraces(
    shape,
    resolution,
    seed,
    height,
    bench=1.0,
    face_angle=1.2,
    angle=None,
    edge_noise=0.1,
    edge_size=1.5,
    roughness=0.0,
    roughness_size=0.3,
):
    """A quarry's benches: flat benches ``bench`` metres wide, each ``height`` metres above the
    one before, joined by faces as steep as ``face_angle`` (radians from horizontal), climbing
    towards a heading (``angle``, else drawn from the seed); the bench edges wander by up to
    ``edge_noise`` metres (a noise of ``edge_size`` metres) and ``roughness`` metres of noise of
    ``roughness_size`` metres lie on top. The lowest bench is at 0."""
    run = height / np.tan(face_angle)  # the face's horizontal extent
    period = bench + run
    u = along(shape, resolution, random_angle(seed, angle))
    if edge_noise:
        u = u + edge_noise * simplex(shape, resolution, edge_size, seed + 1)
    k = np.floor(u / period)
    heights = (k + np.clip((u - k * period - bench) / max(run, 1e-9), 0.0, 1.0)) * height
    heights = heights - heights.min()
    if roughness:
        heights = heights + roughness * simplex(shape, resolution, roughness_size, seed + 2)
    return heights.astype(np.float32)
