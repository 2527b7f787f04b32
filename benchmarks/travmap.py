"""Full-map inference throughput, side by side in one run: our ``predict_poses`` (the engine
of ``traversability_map``: batch norms folded, channels-last, inference mode, cropping in
worker threads next to the model; eager, or compiled by torch.compile, where one worker runs
the model on every thread; the row "2 workers" shows the other way) against a reference
that crops patch by patch and predicts in batches of 32 (plain ``no_grad``; timed with torch's
default threads and with one thread, and the faster counts). Poses are drawn from the density
of Chavez-Garcia et al.: 32 headings every 10 cm, 3,200 patches per m^2, which they evaluate
in 350 ms per m^2 on an Intel i7.

Run: python benchmarks/travmap.py [--architecture NAME] [--size PX] [--patches N]
                                  [--reference-patches N] [--rounds R] [--skip-large]

Prints patches per second and ms per m^2 of each (best of R rounds taken in turns, so that a
burst of load from other processes hits all alike), the ratios and the agreement, then the
wall time of a whole ``traversability_map`` at that density and of a 10 x 10 m map
(500 x 500 px) at 4 headings every 4 cm, in float32 and bfloat16, eager and compiled (the
compilation, 5 to 40 s, is timed apart: it is paid once per process and model). The model
is an untrained network (``--architecture``, default microresnet-7x7-se) on the thesis's
78 px patch: its speed, not its answers, is measured.

``--engines`` instead times the two engines of ``traversability_map`` side by side on the same
map and model, a dense network (``--architecture``, default dense-microresnet, or a trained
``--model``): the dense engine (a heading's whole map in one pass, ``traversability.dense``)
against the per-patch one, in float32, on a 10 x 10 m map (``--engine-size`` px) at 4 headings
every 10 cm and for the orientation-free map over 32 headings every 20 cm (the travmap rule's
``free_stride``), with the ratios and the largest difference; then
``traversability.onboard.local_map`` on an 8 x 8 m local map (4 headings and the minimum) as
a robot would call it, best of ``--rounds``.

Two more rows bound what any exact per-pose engine can reach: the compiled bfloat16 network
alone on patches cropped beforehand (no engine that gives every pose its own patch runs the
network faster), and ``crop_many`` alone. Their ratio to the reference is printed as the
ceiling of ours.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import cv2
import numpy as np
import torch

from traversability import frames, terrain
from traversability.inference import compiled_model, predict_poses
from traversability.models import ARCHITECTURES, build_model
from traversability.patches import Cropper, PatchGeometry
from traversability.precision import PRECISIONS
from traversability.travmap import evaluation_grid, heading_yaws, patch_fits, traversability_map

RESOLUTION = 0.02
META = {
    "architecture": "microresnet-7x7-se",
    "task": "classification",
    "patch": {"behind": 0.71, "ahead": 0.84, "resolution": RESOLUTION, "size": 78, "threshold": 0.2},
}
PAPER_MS_PER_M2 = 350.0
PATCHES_PER_M2 = 3200  # 32 headings x 100 positions per m^2 (10 cm apart)


def fitting_poses(meta: dict, shape, headings: int, stride: int):
    """(rows, cols, yaws) of every pose whose patch fits, in traversability_map's order."""
    geometry = PatchGeometry.from_dict(meta["patch"])
    grid_rows, grid_cols = evaluation_grid(shape, stride)
    rr, cc = np.meshgrid(grid_rows, grid_cols, indexing="ij")
    poses = []
    for yaw in heading_yaws(headings):
        fits = patch_fits(geometry, shape, rr, cc, yaw)
        poses.append(np.stack([rr[fits], cc[fits], np.full(fits.sum(), yaw)], axis=1))
    return np.concatenate(poses).T


def reference_crop(cropper: Cropper, row: float, col: float, yaw: float) -> np.ndarray:
    """One patch the direct way: a cv2.warpAffine of the window around the pose (the
    project's crop before it was batched), relative to the ground under the pose."""
    g, half, size = cropper.geometry, cropper.half, cropper.geometry.size
    c, s = math.cos(yaw), math.sin(yaw)
    r0, c0 = int(math.floor(row)), int(math.floor(col))
    window = cropper.padded[r0 : r0 + 2 * half + 1, c0 : c0 + 2 * half + 1]
    rp, cp, b = row - r0 + half, col - c0 + half, g.behind / g.resolution
    m = np.array(
        [[c, s, cp + c * (0.5 - b) - s * (size / 2 - 0.5)], [-s, c, rp - s * (0.5 - b) - c * (size / 2 - 0.5)]]
    )
    patch = cv2.warpAffine(
        window, m, (size, size), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_REPLICATE
    )
    return patch - np.float32(frames.bilinear(cropper.heights, row, col))


@torch.no_grad()
def reference_predict(model, cropper: Cropper, rows, cols, yaws, batch_size: int = 32) -> np.ndarray:
    """The straightforward way: crop one patch at a time, predict in small batches."""
    model.eval()
    out = []
    for start in range(0, len(rows), batch_size):
        stop = min(start + batch_size, len(rows))
        patches = np.stack([reference_crop(cropper, rows[k], cols[k], yaws[k]) for k in range(start, stop)])
        logits = model(torch.from_numpy(patches).unsqueeze(1))
        out.append(torch.softmax(logits, 1)[:, 1].numpy())
    return np.concatenate(out)


def network_alone(model, patches: np.ndarray, batch_size: int = 256):
    """The compiled bfloat16 network on patches cropped beforehand, in the batches and memory
    layout predict_poses uses, with nothing else: what ours would reach if cropping were free."""
    batch_size = min(batch_size, len(patches))
    net = compiled_model(model, torch.device("cpu"), "bfloat16", batch_size, patches.shape[-1])
    x = torch.from_numpy(patches[: len(patches) // batch_size * batch_size]).unsqueeze(1)
    x = x.to(PRECISIONS["bfloat16"]).contiguous(memory_format=torch.channels_last)

    def run():
        with torch.inference_mode():
            for start in range(0, len(x), batch_size):
                net(x[start : start + batch_size])

    return run, len(x)


def timed(function, *args, **kwargs):
    start = time.perf_counter()
    value = function(*args, **kwargs)
    return value, time.perf_counter() - start


def describe(label: str, rate: float, detail: str = "") -> None:
    print(f"{label:44s} {rate:8,.0f} patches/s  {1000 * PATCHES_PER_M2 / rate:7,.0f} ms per m^2  {detail}")


def best_rates(methods: dict, rounds: int) -> dict:
    """Patches per second of each method (name: (callable, patch count)), best of ``rounds``
    rounds that take turns, so that a burst of load from other processes hits all alike."""
    best = dict.fromkeys(methods, 0.0)
    for _ in range(rounds):
        for name, (run, count) in methods.items():
            _, seconds = timed(run)
            best[name] = max(best[name], count / seconds)
    return best


def with_threads(count: int, run):
    def wrapped():
        before = torch.get_num_threads()
        torch.set_num_threads(count)
        try:
            return run()
        finally:
            torch.set_num_threads(before)

    return wrapped


def engines_side_by_side(args) -> None:
    from traversability.inference import load_checkpoint
    from traversability.onboard import local_map

    if args.model:
        model, meta = load_checkpoint(args.model)
    else:
        torch.manual_seed(0)
        architecture = args.architecture or "dense-microresnet"
        model = build_model(architecture, "classification", 78).eval()
        meta = {**META, "architecture": architecture}
    size = args.engine_size
    # real relief: the USGS DEM resampled to the map, 1 m from its lowest point to its highest
    heights = cv2.resize(terrain.usgs_dem(), (size, size), interpolation=cv2.INTER_CUBIC)
    heights = ((heights - heights.min()) / (heights.max() - heights.min())).astype(np.float32)
    print(
        f"engines side by side: {meta['architecture']}, {size} x {size} px, float32, {torch.get_num_threads()} threads"
    )
    for headings, stride, label in ((4, 5, "4 headings every 10 cm"), (32, 10, "32 headings every 20 cm")):
        times, maps = {}, {}
        for engine in ("dense", "patches"):
            best = math.inf
            for _ in range(args.rounds if engine == "dense" else 1):
                start = time.perf_counter()
                maps[engine] = traversability_map(
                    model, meta, heights, RESOLUTION, headings=headings, stride=stride, engine=engine
                )["probability"]
                best = min(best, time.perf_counter() - start)
            times[engine] = best
        poses = int(np.isfinite(maps["patches"]).sum())
        right = [k for k in range(headings) if (4 * k) % headings == 0]
        oblique = [k for k in range(headings) if k not in right]
        exact = np.nanmax(np.abs(maps["dense"][right] - maps["patches"][right]))
        print(
            f"  {label}: {poses:,} poses; per-patch {times['patches']:.2f} s ({poses / times['patches']:,.0f}/s), "
            f"dense {times['dense']:.3f} s ({poses / times['dense']:,.0f}/s): {times['patches'] / times['dense']:.1f}x; "
            f"right-angle headings differ by at most {exact:.1e}"
        )
        if oblique:
            diff = np.abs(maps["dense"][oblique] - maps["patches"][oblique])
            free = np.abs(maps["dense"].min(axis=0) - maps["patches"].min(axis=0))
            print(
                f"    other headings: mean |difference| {np.nanmean(diff):.4f}, 99th percentile "
                f"{np.nanpercentile(diff, 99):.3f}; orientation-free minimum: mean {np.nanmean(free):.4f}, "
                f"99th percentile {np.nanpercentile(free, 99):.3f}"
            )
    local = heights[:400, :400].copy()
    local[:20, :] = np.nan  # a strip the sensors did not see
    best = math.inf
    for _ in range(max(args.rounds, 3)):
        start = time.perf_counter()
        result = local_map(model, meta, local, RESOLUTION, headings=4)
        best = min(best, time.perf_counter() - start)
    print(
        f"  local_map, 8 x 8 m at 2 cm, 4 headings + minimum: {1000 * best:.0f} ms "
        f"({np.isfinite(result['probability']).sum():,} poses)"
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--size", type=int, default=250, help="side of the density map, px at 2 cm (default 250)")
    parser.add_argument("--patches", type=int, default=4096, help="poses our code evaluates per round (default 4096)")
    parser.add_argument(
        "--reference-patches",
        type=int,
        default=1024,
        help="poses the reference evaluates per round, a subset of ours (default 1024)",
    )
    parser.add_argument("--rounds", type=int, default=3, help="rounds, best of which counts (default 3)")
    parser.add_argument("--skip-large", action="store_true", help="skip the 10 x 10 m map")
    parser.add_argument(
        "--engines", action="store_true", help="only the dense engine against the per-patch one (see above)"
    )
    parser.add_argument("--model", default=None, help="with --engines: a trained dense checkpoint")
    parser.add_argument("--engine-size", type=int, default=500, help="with --engines: map side, px (default 500)")
    parser.add_argument(
        "--architecture",
        default=None,
        choices=sorted(ARCHITECTURES),
        help=f"network to time (default {META['architecture']}; with --engines dense-microresnet)",
    )
    args = parser.parse_args()
    if args.engines:
        engines_side_by_side(args)
        return
    args.architecture = args.architecture or META["architecture"]
    META["architecture"] = args.architecture

    torch.manual_seed(0)
    model = build_model(META["architecture"], META["task"], META["patch"]["size"]).eval()
    heights = terrain.bumps((args.size, args.size), RESOLUTION, 1, height=0.2)
    geometry = PatchGeometry.from_dict(META["patch"])
    cropper = Cropper(heights, RESOLUTION, geometry)
    rows, cols, yaws = fitting_poses(META, heights.shape, 32, 5)
    pick = np.random.default_rng(0).permutation(len(rows))[: args.patches]
    ours_poses = rows[pick], cols[pick], yaws[pick]
    reference_poses = tuple(v[: args.reference_patches] for v in ours_poses)
    threads = torch.get_num_threads()
    print(f"CPU: {os.cpu_count()} cores, torch {threads} threads; load average before: {os.getloadavg()[0]:.1f}")
    print(
        f"{args.architecture}, patch {geometry.size} x {geometry.size} px from a {args.size} x {args.size} px map at 2 cm; poses drawn "
        f"from 32 headings every 10 cm; best of {args.rounds} rounds\n"
    )

    methods = {
        "ours, float32": (lambda: predict_poses(model, cropper, *ours_poses), len(pick)),
        "ours, float32, 1 thread": (
            with_threads(1, lambda: predict_poses(model, cropper, *ours_poses, workers=1)),
            len(pick),
        ),
        "ours, bfloat16 weights": (lambda: predict_poses(model, cropper, *ours_poses, precision="bfloat16"), len(pick)),
        "ours, bfloat16, 1 thread": (
            with_threads(1, lambda: predict_poses(model, cropper, *ours_poses, workers=1, precision="bfloat16")),
            len(pick),
        ),
        "ours, bfloat16, compiled": (
            lambda: predict_poses(model, cropper, *ours_poses, precision="bfloat16", compile=True),
            len(pick),
        ),
        "ours, bfloat16, compiled, 2 workers": (
            lambda: predict_poses(model, cropper, *ours_poses, precision="bfloat16", compile=True, workers=2),
            len(pick),
        ),
        "ours, bfloat16, compiled, 1 thread": (
            with_threads(
                1, lambda: predict_poses(model, cropper, *ours_poses, workers=1, precision="bfloat16", compile=True)
            ),
            len(pick),
        ),
        f"reference (by patch, batch 32, {threads} threads)": (
            lambda: reference_predict(model, cropper, *reference_poses),
            len(reference_poses[0]),
        ),
        "reference, 1 thread": (
            with_threads(1, lambda: reference_predict(model, cropper, *reference_poses)),
            len(reference_poses[0]),
        ),
        "bound: crop_many alone (1 thread)": (lambda: cropper.crop_many(*ours_poses, dtype=np.float32), len(pick)),
    }
    # warm-up: oneDNN picks its kernels on the first call of each shape
    predict_poses(model, cropper, *(v[:64] for v in ours_poses))
    predict_poses(model, cropper, *(v[:64] for v in ours_poses), precision="bfloat16")
    reference_predict(model, cropper, *(v[:32] for v in reference_poses))
    _, seconds = timed(predict_poses, model, cropper, *(v[:64] for v in ours_poses), precision="bfloat16", compile=True)
    print(f"compiling the bfloat16 model (once per process): {seconds:.1f} s\n")
    methods["bound: bfloat16 compiled network alone"] = network_alone(
        model, cropper.crop_many(*ours_poses, dtype=np.float32)
    )
    rates = best_rates(methods, args.rounds)
    for name, rate in rates.items():
        describe(name, rate)
    # the reference's best thread setting counts, so the ratio credits the code, not the setting
    reference = max(rate for name, rate in rates.items() if name.startswith("reference"))
    expected = reference_predict(model, cropper, *reference_poses)
    got = predict_poses(model, cropper, *reference_poses)
    got_bf16 = predict_poses(model, cropper, *reference_poses, precision="bfloat16")
    got_compiled = predict_poses(model, cropper, *reference_poses, precision="bfloat16", compile=True)
    print(
        f"ratio ours / faster reference: float32 {rates['ours, float32'] / reference:.2f}x, bfloat16 "
        f"{rates['ours, bfloat16 weights'] / reference:.2f}x, bfloat16 compiled "
        f"{rates['ours, bfloat16, compiled'] / reference:.2f}x (goal 5x); one core each: "
        f"float32 {rates['ours, float32, 1 thread'] / rates['reference, 1 thread']:.2f}x, bfloat16 "
        f"{rates['ours, bfloat16, 1 thread'] / rates['reference, 1 thread']:.2f}x, bfloat16 compiled "
        f"{rates['ours, bfloat16, compiled, 1 thread'] / rates['reference, 1 thread']:.2f}x"
    )
    print(
        f"ceiling: the network alone is {rates['bound: bfloat16 compiled network alone'] / reference:.2f}x the "
        f"reference; ours reaches {rates['ours, bfloat16, compiled'] / rates['bound: bfloat16 compiled network alone']:.0%} "
        f"of the network alone"
    )
    print(
        f"max |difference| from the reference: float32 {np.abs(got - expected).max():.1e}, "
        f"bfloat16 {np.abs(got_bf16 - expected).max():.1e}, compiled {np.abs(got_compiled - expected).max():.1e} "
        f"(untrained model)"
    )
    print(
        f"paper: {PAPER_MS_PER_M2:.0f} ms per m^2 ({1000 * PATCHES_PER_M2 / PAPER_MS_PER_M2:,.0f} patches/s) "
        f"on an i7, with its much smaller CNN"
    )

    result, seconds = timed(traversability_map, model, META, heights, RESOLUTION, headings=32, stride=5)
    count = int(np.isfinite(result["probability"]).sum())
    print(f"\nwhole traversability_map of that map, float32: {count:,} patches in {seconds:.1f} s")
    describe("", count / seconds)
    if not args.skip_large:
        large = terrain.bumps((500, 500), RESOLUTION, 2, height=0.2)
        print("\n10 x 10 m map (500 x 500 px), 4 headings every 4 cm (stride 2 px), goal < 60 s:")
        for precision, compile in (("float32", False), ("bfloat16", False), ("bfloat16", True)):
            result, seconds = timed(
                traversability_map,
                model,
                META,
                large,
                RESOLUTION,
                headings=4,
                stride=2,
                precision=precision,
                compile=compile,
            )
            count = int(np.isfinite(result["probability"]).sum())
            label = f"{precision}{', compiled' if compile else ''}"
            describe(f"  {label}: {seconds:.1f} s", count / seconds, f"({count:,} patches)")
    print(f"\nload average after: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
