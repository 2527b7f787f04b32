"""Composite maps: several recipes on one map, each with parameters drawn from ranges
(domain randomisation, as legged_gym's terrain curriculum does), either in cells (the map
tiled ``cells`` x ``cells``, one recipe a cell, seams blended) or in layers summed over the
whole map. The draw is its own pure function (:func:`draw_composite`), so that what a map
holds can be derived from its seed (and it is logged)."""

from __future__ import annotations

import logging

import numpy as np

log = logging.getLogger(__name__)


def _is_range(value) -> bool:
    return (
        isinstance(value, (list, tuple))
        and len(value) == 2
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    )


def draw_value(value, rng: np.random.Generator):
    """One draw of a parameter's range: ``[lo, hi]`` uniform (integers when both are integers),
    ``{"choice": [a, b, ...]}`` one of them, anything else fixed (a list of other than two
    numbers too; a fixed pair is ``{"choice": [[a, b]]}``)."""
    if _is_range(value):
        lo, hi = value
        if isinstance(lo, int) and isinstance(hi, int):
            return int(rng.integers(lo, hi + 1))
        return float(rng.uniform(lo, hi))
    if isinstance(value, dict) and set(value) == {"choice"}:
        return value["choice"][int(rng.integers(len(value["choice"])))]
    return value


def draw_composite(recipes: dict, seed: int, cells: int = 2, mode: str = "cells") -> list[dict]:
    """What a composite map holds: one ``{"recipe", "seed", "params"}`` per cell (row by row from
    the north-west, ``cells`` x ``cells``) or per layer (``mode`` "layers": one per recipe, in
    the order given). Cells deal the recipes out in turns, shuffled, so that each appears
    about as often; every parameter of ``recipes[name]`` (``height`` too) is drawn by
    :func:`draw_value`. Pure: the same arguments give the same draw."""
    rng = np.random.default_rng([seed, 22])
    names = list(recipes)
    if mode == "layers":
        chosen = names
    else:
        count = cells * cells
        chosen = [names[i] for i in rng.permutation(np.resize(np.arange(len(names)), count))]
    draws = []
    for name in chosen:
        params = {key: draw_value(value, rng) for key, value in sorted((recipes[name] or {}).items())}
        draws.append({"recipe": name, "seed": int(rng.integers(2**31)), "params": params})
    return draws


def _window(n: int, start: int, stop: int, blend: int) -> np.ndarray:
    """Weights along an axis of ``n`` pixels: 1 inside [start, stop), falling to 0 over ``blend``
    pixels on either side (raised cosine), 0 further away."""
    i = np.arange(n) + 0.5
    outside = np.maximum(start - i, i - stop)  # > 0 outside the cell
    if blend <= 0:
        return (outside <= 0).astype(np.float64)
    return np.where(outside <= 0, 1.0, 0.5 * (1 + np.cos(np.pi * np.clip(outside / blend, 0, 1))))


def compose(shape, resolution, seed, height, registry, recipes, cells=2, blend=0.5, mode="cells"):
    """Heights (metres) of a composite map, its recipes taken from ``registry`` (kind -> recipe).
    In cells, each recipe is made on the whole map and its median set to 0, then the cells are
    blended over ``blend`` metres of their borders (weights that sum to 1); in layers, the
    recipes are summed. A recipe's ``height`` is drawn from its range, else the map's."""
    draws = draw_composite(recipes, seed, cells, mode)
    log.info("composite map (seed %d): %s", seed, draws)
    made = [
        registry[d["recipe"]](shape, resolution, d["seed"], **{"height": height, **d["params"]}).astype(np.float64)
        for d in draws
    ]
    if mode == "layers":
        heights = sum(made)
    else:
        width = blend / resolution / 2  # the seams blend from half the blend before them to half after

        def window(n, k):  # the k-th cell along an axis of n pixels: its core, then the fall to 0
            edges = np.linspace(0, n, cells + 1)
            start = edges[k] + width if k > 0 else -np.inf
            stop = edges[k + 1] - width if k < cells - 1 else np.inf
            return _window(n, start, stop, 2 * width)

        heights, total = np.zeros(shape), np.zeros(shape)
        for k, layer in enumerate(made):
            w = np.outer(window(shape[0], k // cells), window(shape[1], k % cells))
            heights += w * (layer - np.median(layer))
            total += w
        heights /= np.maximum(total, 1e-12)
    heights = heights - heights.min()
    return heights.astype(np.float32)
