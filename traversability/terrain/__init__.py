"""Terrain catalogue: one short recipe per kind, heights in metres, by family of recipes.

Every recipe takes the map shape (rows, cols), the resolution (m/px), its parameters by name
(metres, radians) and a seed, and returns a float32 heightmap in metres whose row 0 is the
north edge (see :mod:`traversability.frames`), the same for the same seed. The families:

- :mod:`.noise`: simplex and fractal noise, scaling, zero-crossing lines, the world grid;
- :mod:`.classic`: the thesis's recipes (Chavez-Garcia et al. 2018): flat, bumps, bars, rails,
  steps, slope, ramp, holes;
- :mod:`.rocks`: rock fields, boulders, the rocky arc, scree, the rock texture;
- :mod:`.structures`: wall, step, corridor, stairs, kerbs, ditches, terraces;
- :mod:`.erosion`: eroded hills (hydraulic and thermal erosion of fractal noise) and drainage
  networks (landscape evolution: river incision against uplift);
- :mod:`.composite`: several recipes on one map, their parameters drawn from ranges;
- :mod:`.files`: maps read from files (heightmaps, the USGS DEM) and the holes of DEMs.

This module holds the registry (:data:`RECIPES`, which fills the config schema's enum of map
kinds), the check of a map's params against its recipe, and :func:`make_map`.
"""

from __future__ import annotations

import inspect

import numpy as np

from ..errors import InputError
from .classic import bars, bumps, flat, holes, rails, ramp, slope, steps
from .composite import compose, draw_composite, draw_value
from .erosion import drainage, eroded, hydraulic_erosion, landscape_evolution, thermal_erosion
from .files import (
    DEMS,
    HOLE_DEPTH,
    HOLE_REACH,
    REACHED_HOLE,
    check_heightmap,
    crop_dem,
    fill_holes,
    load_heightmap_file,
    read_file_map,
    resample,
    sample_dem,
    usgs_dem,
)
from .noise import _line_distance, _line_mask, _normalise, along, fractal, random_angle, simplex, world_grid
from .rocks import arc_rocks, boulders, rock_field, rocks, scree
from .structures import corridor, ditches, kerbs, stairs, step, terraces, wall

__all__ = [
    "FILE_KINDS",
    "GENERATED_KINDS",
    "HOLE_DEPTH",
    "HOLE_REACH",
    "KINDS",
    "REACHED_HOLE",
    "RECIPES",
    "along",
    "arc_rocks",
    "bars",
    "boulders",
    "bumps",
    "check_heightmap",
    "check_params",
    "compose",
    "composite",
    "corridor",
    "ditches",
    "draw_composite",
    "draw_value",
    "eroded",
    "drainage",
    "landscape_evolution",
    "fill_holes",
    "flat",
    "fractal",
    "generate_map",
    "holes",
    "hydraulic_erosion",
    "kerbs",
    "load_heightmap_file",
    "make_map",
    "ramp",
    "rails",
    "random_angle",
    "read_file_map",
    "resample",
    "rock_field",
    "rocks",
    "scree",
    "simplex",
    "slope",
    "stairs",
    "step",
    "steps",
    "terraces",
    "thermal_erosion",
    "usgs_dem",
    "sample_dem",
    "crop_dem",
    "DEMS",
    "wall",
    "world_grid",
    "_line_distance",
    "_line_mask",
    "_normalise",
]

# Kinds read from files; the generated ones are the recipes' (RECIPES), and KINDS all of them.
FILE_KINDS = ("dem", "file")
# the arguments every recipe takes, which a map's params do not set
COMMON = ("shape", "resolution", "seed", "height")


def composite(shape, resolution, seed, height, recipes, cells=2, blend=0.5, mode="cells"):
    """Several recipes on one map, each with parameters drawn from ranges (domain randomisation):
    ``recipes`` maps a kind to its params, each fixed or ``[lo, hi]`` (or ``{choice: [...]}``),
    ``height`` among them (default: the map's ``height``); ``mode`` "cells" tiles the map
    ``cells`` x ``cells``, one recipe a cell, their seams blended over ``blend`` metres;
    "layers" sums them all. What was drawn is :func:`draw_composite` of (recipes, seed, cells,
    mode), and the terrain job logs it."""
    return compose(shape, resolution, seed, height, RECIPES, recipes, cells, blend, mode)


# The registry of generated map kinds, kind -> recipe: the one source of the map kinds, which
# the config schema's enum (config.py) and check_params read.
RECIPES = {
    # the thesis's
    "flat": flat,
    "bumps": bumps,
    "bars": bars,
    "rails": rails,
    "steps": steps,
    "slope": slope,
    "holes": holes,
    "ramp": ramp,
    "arc_rocks": arc_rocks,
    # past it
    "boulders": boulders,
    "scree": scree,
    "wall": wall,
    "step": step,
    "corridor": corridor,
    "stairs": stairs,
    "kerbs": kerbs,
    "ditches": ditches,
    "terraces": terraces,
    "eroded": eroded,
    "drainage": drainage,
    "composite": composite,
}
GENERATED_KINDS = tuple(RECIPES)
KINDS = GENERATED_KINDS + FILE_KINDS  # every map kind of the config


def _known_params(kind: str) -> set[str]:
    return set(inspect.signature(RECIPES[kind]).parameters) - set(COMMON)


def check_params(kind: str, params: dict, source: str = "map") -> None:
    """Raise one InputError naming ``source`` for a generated ``kind`` that is not a recipe, a
    param its recipe does not take, and for ``composite`` a recipe of ``params.recipes`` that is
    not one (nor composite itself) or a param that recipe does not take."""
    if kind not in RECIPES:
        raise InputError(f"{source}: unknown map kind {kind!r} (known: {', '.join(KINDS)})")
    known = _known_params(kind)
    unknown = sorted(set(params) - known)
    if unknown:
        raise InputError(f"{source}: unknown params {unknown} for kind {kind!r} (known: {sorted(known)})")
    if kind != "composite":
        return
    recipes = params.get("recipes")
    if not isinstance(recipes, dict) or not recipes:
        raise InputError(f"{source}: composite needs params.recipes, a mapping of kind -> params (ranges)")
    for name, ranges in recipes.items():
        if name not in RECIPES or name == "composite":
            others = ", ".join(k for k in RECIPES if k != "composite")
            raise InputError(f"{source}: composite: unknown recipe {name!r} (known: {others})")
        if ranges is not None and not isinstance(ranges, dict):
            raise InputError(f"{source}: composite recipe {name!r}: params must be a mapping, got {ranges!r}")
        allowed = _known_params(name) | {"height"}
        unknown = sorted(set(ranges or {}) - allowed)
        if unknown:
            raise InputError(
                f"{source}: composite recipe {name!r}: unknown params {unknown} (known: {sorted(allowed)})"
            )
    if params.get("mode", "cells") not in ("cells", "layers"):
        raise InputError(f"{source}: composite mode must be 'cells' or 'layers', got {params['mode']!r}")


def make_map(spec: dict, seed: int, source: str = "map"):
    """(heights, resolution, holes, georeference) of one map of the config: :func:`generate_map`'s
    heights and resolution, and for a ``file`` map its hole mask and georeference (None when it
    has none, and for every generated map)."""
    if spec["kind"] == "file":
        return read_file_map(spec, source)
    heights, resolution = generate_map(spec, seed, source)
    return heights, resolution, None, None


def generate_map(spec: dict, seed: int, source: str = "map") -> tuple[np.ndarray, float]:
    """Heightmap (metres) and resolution (m/px) of one map of the config.

    ``spec`` holds ``kind``, ``height`` (height scale, metres), ``size`` (metres, square),
    ``resolution`` (m/px) and the recipe's own ``params``; file kinds also ``path`` (see
    :func:`read_file_map`, which also gives a file map's holes and georeference).
    """
    kind, resolution = spec["kind"], float(spec["resolution"])
    params = dict(spec.get("params") or {})
    if kind == "file":
        heights, resolution, _, _ = read_file_map(spec, source)
        return heights, resolution
    pixels = int(round(float(spec["size"]) / resolution))
    shape = (pixels, pixels)
    if kind == "dem":
        dem = crop_dem(params, f"{source}: params")
        heights = _normalise(resample(dem, shape)) * float(spec["height"])
        return check_heightmap(heights, source), resolution
    check_params(kind, params, source)
    try:
        heights = RECIPES[kind](shape, resolution, seed, height=float(spec["height"]), **params)
    except (TypeError, ValueError) as error:  # a param of the wrong type or value
        raise InputError(f"{source}: kind {kind!r}: {str(error).splitlines()[0]}") from None
    return check_heightmap(heights, source), resolution
