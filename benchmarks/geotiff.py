"""``trav predict`` on GeoTIFF DEMs of any size: wall time, patches per second and peak memory,
and the tiled engine's throughput side by side with today's full-map engine.

Run: python benchmarks/geotiff.py [--sizes 3000 6000] [--headings 4] [--stride 5] [--crop 1000]
                                  [--rounds 2] [--compile] [--skip-ab] [--keep DIR]
                                  [--architecture NAME] [--engine auto|dense|patches]

With a dense network (``--architecture dense-microresnet``) the side-by-side part also times
the tiled engine's dense engine against its per-patch one on the same crop and model (their
ratio), and ``trav predict`` runs with ``--engine`` (default auto: dense for it).

1. Side by side in this process, on a --crop x --crop px piece of the DEM held in memory: the
   full-map engine of ``benchmarks/travmap.py`` (``traversability_map`` + ``fill_pixels``) and
   the tiled engine (``tiled_traversability``, tiles of 1024 px, its outputs dropped), best of
   --rounds rounds taken in turns so that a burst of load from other processes hits both alike.
2. For each of --sizes: a float32 GeoTIFF of that many pixels a side at 2 cm/px (EPSG:32632,
   the USGS DEM of matplotlib's sample data resampled to 1 m of relief, a 1 x 1 m nodata
   hole), and ``trav predict`` on it in a child process, writing every output: its wall time,
   its patches per second (its summary line) and its peak resident memory (``os.wait4``'s
   ``ru_maxrss`` of that child alone).

The model is an untrained MicroResNet-7x7-SE on the thesis's 78 px patch: its speed, not its
answers, is measured. Both engines run in the precision ``auto`` picks (bfloat16 on CPUs with
AMX or AVX512-BF16), eager unless --compile.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import rasterio
import torch
from rasterio.transform import from_origin

from traversability import terrain
from traversability.gis import ArraySource
from traversability.inference import save_checkpoint
from traversability.models import build_model
from traversability.patches import PatchGeometry
from traversability.travmap import fill_pixels, tiled_traversability, traversability_map

RESOLUTION = 0.02
META = {
    "architecture": "microresnet-7x7-se",
    "task": "classification",
    "patch": {"behind": 0.71, "ahead": 0.84, "resolution": RESOLUTION, "size": 78, "threshold": 0.2},
}


def dem(size: int) -> np.ndarray:
    """size x size px of real terrain: the USGS DEM resampled (bicubic), 1 m of relief."""
    source = terrain.usgs_dem()
    heights = cv2.resize(source, (size, size), interpolation=cv2.INTER_CUBIC)
    return ((heights - heights.min()) / (heights.max() - heights.min())).astype(np.float32)


def write_dem(path: Path, size: int) -> None:
    heights = dem(size)
    hole = slice(size // 3, size // 3 + int(1.0 / RESOLUTION))
    heights[hole, hole] = -9999.0
    profile = dict(driver="GTiff", width=size, height=size, count=1, dtype="float32", tiled=True)
    transform = from_origin(500_000.0, 5_200_000.0, RESOLUTION, RESOLUTION)
    with rasterio.open(path, "w", **profile, crs="EPSG:32632", transform=transform, nodata=-9999.0) as dataset:
        dataset.write(heights, 1)


def side_by_side(model, size: int, headings: int, stride: int, rounds: int, compile: bool) -> None:
    from traversability.dense import dense_capable

    if dense_capable(model):
        engines_side_by_side(model, size, headings, stride, rounds)
        return
    heights = dem(size)
    geometry = PatchGeometry.from_dict(META["patch"])
    options = dict(precision="auto", compile=compile)

    def full_map():
        result = traversability_map(model, META, heights, RESOLUTION, headings=headings, stride=stride, **options)
        fill_pixels(result, geometry, heights.shape)
        return int(np.isfinite(result["probability"]).sum())

    def tiled():
        source = ArraySource(heights, RESOLUTION, None, "crop")
        return tiled_traversability(model, META, source, headings, stride, **options)["patches"]

    if compile:
        tiled()  # compiles once for the process: neither engine pays for it below
    best = {"full-map engine (traversability_map)": 0.0, "tiled engine (tiled_traversability)": 0.0}
    for _ in range(rounds):
        for name, run in zip(best, (full_map, tiled)):
            start = time.perf_counter()
            patches = run()
            best[name] = max(best[name], patches / (time.perf_counter() - start))
    print(f"\nside by side on {size} x {size} px, {headings} headings, stride {stride} px, best of {rounds}:")
    for name, rate in best.items():
        print(f"  {name:40s} {rate:8,.0f} patches/s")
    full_rate, tiled_rate = best.values()
    print(f"  tiled / full-map: {tiled_rate / full_rate:.3f}")


def engines_side_by_side(model, size: int, headings: int, stride: int, rounds: int) -> None:
    """The tiled engine (tiles of 1024 px) with the dense engine and with the per-patch one, on
    the same crop and dense model, float32, best of ``rounds`` taken in turns."""
    heights = dem(size)
    best = {"dense": 0.0, "patches": 0.0}
    for _ in range(rounds):
        for engine in best:
            source = ArraySource(heights, RESOLUTION, None, "crop")
            start = time.perf_counter()
            patches = tiled_traversability(model, META, source, headings, stride, precision="float32", engine=engine)[
                "patches"
            ]
            best[engine] = max(best[engine], patches / (time.perf_counter() - start))
    print(f"\nengines side by side on {size} x {size} px, {headings} headings, stride {stride} px, best of {rounds}:")
    for name, rate in best.items():
        print(f"  {name:10s} {rate:10,.0f} patches/s")
    print(f"  dense / per-patch: {best['dense'] / best['patches']:.1f}")


def predict(
    model_path: Path, dem_path: Path, out: Path, headings: int, stride: int, compile: bool, engine: str = "auto"
) -> None:
    command = [sys.executable, "-m", "traversability", "predict", str(model_path), str(dem_path)]
    command += ["--headings", str(headings), "--stride", str(stride), "--out", str(out), "--engine", engine]
    command += ["--compile"] if compile else []
    start = time.perf_counter()
    child = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    output = child.stdout.read()
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - start
    child.returncode = os.waitstatus_to_exitcode(status)
    if child.returncode != 0:
        raise SystemExit(f"trav predict failed:\n{output}")
    summary = next(line for line in output.splitlines() if " patches on " in line)
    rate = re.search(r"\(([\d,]+) per s\)", summary).group(1)
    peak = usage.ru_maxrss / 1024**2  # KiB on Linux
    print(f"  {dem_path.name}: wall {wall:.1f} s, {rate} patches/s, peak RSS {peak:.2f} GiB")
    print(f"    {summary}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[3000, 6000])
    parser.add_argument("--headings", type=int, default=4)
    parser.add_argument("--stride", type=int, default=5)
    parser.add_argument("--crop", type=int, default=1000)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--compile", action="store_true")
    parser.add_argument("--skip-ab", action="store_true", help="only the trav predict runs")
    parser.add_argument("--keep", type=Path, default=None, help="keep the DEMs and outputs in this folder")
    parser.add_argument("--architecture", default=META["architecture"], help="network to time")
    parser.add_argument("--engine", default="auto", choices=("auto", "dense", "patches"), help="trav predict's")
    args = parser.parse_args()
    META["architecture"] = args.architecture
    torch.manual_seed(0)
    model = build_model(META["architecture"], META["task"], META["patch"]["size"]).eval()
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, {os.cpu_count()} CPUs")
    folder = args.keep or Path(tempfile.mkdtemp(prefix="geotiff-benchmark-"))
    folder.mkdir(parents=True, exist_ok=True)
    model_path = folder / "model.pt"
    save_checkpoint(model_path, model, META)
    if not args.skip_ab:
        side_by_side(model, args.crop, args.headings, args.stride, args.rounds, args.compile)
    print(f"\ntrav predict, {args.headings} headings, stride {args.stride} px, every output written:")
    for size in args.sizes:
        path = folder / f"dem-{size}.tif"
        write_dem(path, size)
        predict(model_path, path, folder / f"out-{size}", args.headings, args.stride, args.compile, args.engine)


if __name__ == "__main__":
    main()
