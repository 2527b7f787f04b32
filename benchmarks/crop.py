"""Crop throughput, side by side: our Cropper (cv2.warpAffine on a window around the robot)
against a reference crop done the thesis's way (scikit-image ``warp`` of the whole map per
patch). Run: python benchmarks/crop.py [--patches N]

Prints patches per second of each on one core (best of ``--rounds`` rounds taken in turns, so
that a burst of load from other processes hits both alike; the first round also pays the
page faults of a fresh output array, 0.5 to 1 GB here), and the ratio. Ours writes float16,
as the crop rule stores patches.
"""

from __future__ import annotations

import argparse
import math
import time

import cv2
import numpy as np
from skimage.transform import AffineTransform, warp

from traversability import terrain
from traversability.patches import Cropper, patch_geometry


def reference_crop(heights, row, col, yaw, geometry):
    """Patch by skimage.transform.warp of the whole map (the thesis's code path)."""
    size, b = geometry.size, geometry.behind / geometry.resolution
    c, s = math.cos(yaw), math.sin(yaw)
    matrix = np.array(
        [
            [c, s, col + c * (0.5 - b) - s * (size / 2 - 0.5)],
            [-s, c, row - s * (0.5 - b) - c * (size / 2 - 0.5)],
            [0, 0, 1],
        ]
    )
    return warp(
        heights, AffineTransform(matrix=matrix), output_shape=(size, size), order=1, mode="edge", preserve_range=True
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--patches", type=int, default=20000)
    parser.add_argument("--reference-patches", type=int, default=1000)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    cv2.setNumThreads(0)
    heights = terrain.bumps((500, 500), 0.02, 1, height=0.2)
    geometry = patch_geometry(0.71, 0.14, 0.70, 0.02)
    rng = np.random.default_rng(0)
    rows, cols = rng.uniform(60, 440, (2, args.patches))
    yaws = rng.uniform(0, 2 * np.pi, args.patches)
    cropper = Cropper(heights, 0.02, geometry)

    n = args.reference_patches
    ours_rate = reference_rate = first_rate = 0.0
    for _ in range(args.rounds):
        start = time.perf_counter()
        ours = cropper.crop_many(rows, cols, yaws, dtype=np.float16)
        rate = args.patches / (time.perf_counter() - start)
        first_rate = first_rate or rate
        ours_rate = max(ours_rate, rate)
        del ours
        start = time.perf_counter()
        reference = np.stack([reference_crop(heights, rows[k], cols[k], yaws[k], geometry) for k in range(n)])
        reference_rate = max(reference_rate, n / (time.perf_counter() - start))
    ours = cropper.crop_many(rows, cols, yaws, dtype=np.float16)
    # agreement on absolute heights: both crops must see the same ground
    absolute = np.stack([cropper.crop(rows[k], cols[k], yaws[k], relative=False) for k in range(n)])
    error = float(np.abs(absolute - reference).max())
    print(f"patch {geometry.size} x {geometry.size} px from a 500 x 500 px map, one core")
    print(f"ours (cv2.warpAffine on a window): {ours_rate:10,.0f} patches/s (first round {first_rate:,.0f}/s)")
    print(f"reference (skimage warp per patch): {reference_rate:10,.0f} patches/s")
    print(f"ratio: {ours_rate / reference_rate:.1f}x   max difference: {error:.2e} m")
    assert ours.shape == (args.patches, geometry.size, geometry.size)


if __name__ == "__main__":
    main()
