"""Command line: ``trav COMMAND ...`` (also ``python -m traversability COMMAND ...``).

Commands (one sub-parser each, added by an ``add_*`` function):

``predict MODEL HEIGHTMAP``
    Traversability of a heightmap of your own with a trained model file. Writes to ``--out``:
    ``probability.npy`` (float32, headings x rows x columns of the map's pixel grid: value
    ``[k, r, c]`` for the pose sensor at the centre of pixel (r, c), row 0 north, facing
    heading k, ``k * 360 / headings`` degrees counter-clockwise from east; NaN where no patch
    fits inside the map), ``minimum.npy`` (the minimum over headings: orientation-free; over
    ``--free-headings`` headings when given), and a figure of each: ``heading-KK.png`` and
    ``minimum.png``.

Errors the user can fix (a missing or unreadable file, a resolution that differs from the
model's, a map smaller than one patch) print one line naming the file and exit with status 2.
The package's progress lines (what is predicted where, compilation, the time taken) go to
standard output while a command runs, its warnings to standard error.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import sys
import time
from pathlib import Path

import numpy as np

from .errors import InputError

EXIT_USAGE = 2  # argparse's status for bad usage; bad input files get the same


class UsageError(Exception):
    """A bad option value found after parsing (e.g. a device this machine lacks)."""


def positive_float(text: str) -> float:
    value = float(text)
    if not value > 0 or not np.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return value


def positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text}")
    return value


def available_cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="trav", description="Ground traversability for a legged robot.")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    add_predict(commands)
    return parser


def add_predict(commands) -> None:
    predict = commands.add_parser(
        "predict",
        help="traversability of a heightmap with a trained model",
        description="Probability that the robot traverses from every pixel of HEIGHTMAP, facing each of "
        "--headings headings (heading k: k*360/headings degrees counter-clockwise from east), "
        "as .npy arrays and figures in --out.",
    )
    predict.add_argument("model", type=Path, metavar="MODEL", help="trained model file (.pt from the train rule)")
    predict.add_argument(
        "heightmap",
        type=Path,
        metavar="HEIGHTMAP",
        help="PNG (8/16-bit), TIFF or .npy; row 0 is the north edge; .npy holds metres",
    )
    predict.add_argument(
        "--resolution",
        type=positive_float,
        required=True,
        help="metres per pixel of the heightmap; must equal the model's",
    )
    predict.add_argument(
        "--height-scale",
        type=positive_float,
        default=1.0,
        help="metres of the brightest grey level of a PNG/TIFF (ignored for .npy; default 1)",
    )
    predict.add_argument("--headings", type=positive_int, default=4, help="number of headings (default 4)")
    predict.add_argument(
        "--free-headings",
        type=positive_int,
        default=None,
        help="headings of the orientation-free minimum.npy (e.g. 32, as Chavez-Garcia et al.; "
        "default: the minimum over --headings)",
    )
    predict.add_argument(
        "--stride",
        type=positive_int,
        default=1,
        help="evaluate every STRIDE-th pixel and fill the others from the nearest (default 1)",
    )
    predict.add_argument("--out", type=Path, required=True, help="folder for the outputs (created)")
    predict.add_argument("--device", default=None, help="torch device (default: cuda when available, else cpu)")
    predict.add_argument("--batch-size", type=positive_int, default=256, help="patches per batch (default 256)")
    predict.add_argument(
        "--threads", type=positive_int, default=None, help="CPU worker threads (default: the CPUs this process may use)"
    )
    predict.add_argument(
        "--precision",
        choices=("float32", "bfloat16", "auto"),
        default="auto",
        help="weights' precision; bfloat16 is about 1.4 times as fast on recent CPUs and moves "
        "probabilities by up to ~1e-2; auto (the default): bfloat16 where the CPU (AMX, "
        "AVX512-BF16) or GPU has it, else float32; float32 for the exact values",
    )
    predict.add_argument(
        "--compile",
        action="store_true",
        help="run the model compiled by torch.compile: 5-40 s to compile, then 1.5 to 1.7 times as "
        "fast on a 2-core CPU (worth it from a few hundred thousand patches); falls back to "
        "eager",
    )
    predict.set_defaults(run=run_predict)


def one_line(error: BaseException) -> str:
    """The message on one line: wrapped library messages (torch's) may span several."""
    return " ".join(str(error).split())


def load_classifier(path: Path):
    """(model, meta) of a classification checkpoint, with InputErrors naming ``path``."""
    from .inference import load_checkpoint

    model, meta = load_checkpoint(path)
    if meta.get("task") != "classification":
        raise InputError(
            f"{path}: a {meta.get('task')} model; predict needs a classification model (probability of traversing)"
        )
    return model, meta


def check_resolution(resolution: float, meta: dict, model_path: Path, heightmap_path: Path) -> None:
    trained = float(meta["patch"]["resolution"])
    if abs(resolution - trained) > 1e-9:
        raise InputError(
            f"{heightmap_path}: --resolution {resolution:g} m/px differs from the {trained:g} m/px "
            f"the model {model_path} was trained at; resample the heightmap to {trained:g} m/px"
        )


def write_outputs(
    out: Path,
    heights: np.ndarray,
    resolution: float,
    probability: np.ndarray,
    yaws: np.ndarray,
    name: str,
    minimum: np.ndarray | None = None,
    free_headings: int | None = None,
) -> list[Path]:
    """The arrays and figures of ``predict`` in ``out``; returns the paths written.
    ``minimum``: the orientation-free map over ``free_headings`` headings (default: the
    minimum of ``probability`` over its own headings)."""
    from .io import write_npy
    from .plots import heading_figure, save_figure
    from .travmap import orientation_free

    if minimum is None:
        minimum, free_headings = orientation_free(probability), len(yaws)
    paths = [out / "probability.npy", out / "minimum.npy"]
    write_npy(probability, paths[0])
    write_npy(minimum, paths[1])
    for k, yaw in enumerate(yaws):
        path = out / f"heading-{k:02d}.png"
        title = (
            f"{name}: probability of traversing when facing {np.degrees(yaw):.0f}° (arrow)\n"
            f"heading {k} of {len(yaws)}, counter-clockwise from east; green: traversable"
        )
        save_figure(heading_figure(heights, resolution, probability[k], title, yaw), path)
        paths.append(path)
    path = out / "minimum.png"
    title = (
        f"{name}: probability of traversing whatever the heading\n"
        f"(minimum over {free_headings} headings); green: traversable in every heading"
    )
    save_figure(heading_figure(heights, resolution, minimum, title), path)
    paths.append(path)
    return paths


def pixel_minimum(result: dict, geometry, shape) -> np.ndarray:
    """The minimum over the headings of ``result`` spread to every pixel (NaN where some
    heading's patch does not fit), one heading at a time so that memory stays at one map."""
    from .travmap import fill_pixels

    minimum = None
    for k in range(len(result["yaws"])):
        one = {**result, "probability": np.asarray(result["probability"])[k : k + 1], "yaws": result["yaws"][k : k + 1]}
        filled = fill_pixels(one, geometry, shape)[0]
        minimum = filled if minimum is None else np.minimum(minimum, filled)  # NaN wins: worst case unknown
    return minimum


def run_predict(args) -> int:
    from .inference import resolve_device
    from .patches import PatchGeometry
    from .precision import resolve
    from .terrain import load_heightmap_file
    from .travmap import fill_pixels, fits_somewhere, traversability_map

    try:
        device = resolve_device(args.device)
    except ValueError as error:
        raise UsageError(f"--device {error}") from None
    if args.out.exists() and not args.out.is_dir():
        raise UsageError(f"--out {args.out}: exists and is not a folder")
    model, meta = load_classifier(args.model)
    check_resolution(args.resolution, meta, args.model, args.heightmap)
    heights = load_heightmap_file(args.heightmap, args.height_scale)
    geometry = PatchGeometry.from_dict(meta["patch"])
    start = time.perf_counter()
    options = dict(
        stride=args.stride,
        batch_size=args.batch_size,
        device=device,
        workers=args.threads or (available_cpus() if device.type == "cpu" else None),
        precision=args.precision,
        compile=args.compile,
        source=str(args.heightmap),
    )
    result = traversability_map(model, meta, heights, args.resolution, headings=args.headings, **options)
    probability = fill_pixels(result, geometry, heights.shape)
    empty = [k for k in range(args.headings) if not np.isfinite(probability[k]).any()]
    where = f"the {heights.shape[0]}x{heights.shape[1]} px map"
    if len(empty) == args.headings:
        if args.stride > 1 and any(fits_somewhere(geometry, heights.shape, yaw) for yaw in result["yaws"]):
            raise UsageError(
                f"--stride {args.stride}: no evaluated pixel of {where} has a patch that fits inside it; "
                f"use a smaller stride"
            )
        # e.g. a map of exactly one patch: the pose sensor sits between pixel centres there
        raise InputError(
            f"{args.heightmap}: no patch of {geometry.size} px fits inside {where} at any pixel "
            f"and heading; use a larger map"
        )
    for k in empty:
        skipped = args.stride > 1 and fits_somewhere(geometry, heights.shape, result["yaws"][k])
        print(
            f"trav: warning: {args.heightmap}: no {'evaluated pixel' if skipped else 'pixel'} of {where} has a "
            f"patch of {geometry.size} px inside it facing {np.degrees(result['yaws'][k]):.0f}°"
            f"{f' at --stride {args.stride}' if skipped else ''}: all NaN",
            file=sys.stderr,
        )
    minimum = None
    if args.free_headings:
        free = traversability_map(model, meta, heights, args.resolution, headings=args.free_headings, **options)
        minimum = pixel_minimum(free, geometry, heights.shape)
    seconds = time.perf_counter() - start
    try:
        paths = write_outputs(
            args.out,
            heights,
            args.resolution,
            probability,
            result["yaws"],
            args.heightmap.name,
            minimum,
            args.free_headings,
        )
    except OSError as error:
        culprit = error.filename or args.out
        raise InputError(f"{culprit}: cannot write the outputs ({error.strerror or error})") from None
    patches = int(np.isfinite(result["probability"]).sum()) + (
        int(np.isfinite(free["probability"]).sum()) if args.free_headings else 0
    )
    print(
        f"{patches:,} patches on {device} in {resolve(args.precision, device)} in {seconds:.1f} s "
        f"({patches / max(seconds, 1e-9):,.0f} per s); map {heights.shape[0]}x{heights.shape[1]} px, {args.headings} headings, stride {args.stride} px"
    )
    for path in paths:
        print(f"wrote {path}")
    return 0


@contextlib.contextmanager
def progress_lines():
    """While inside: the package's INFO log lines on standard output as ``trav: ...``, its
    warnings on standard error as ``trav: warning: ...``. The handlers are bound to the
    streams of the moment and removed after, so that nothing outlives the command."""
    logger = logging.getLogger("traversability")
    out = logging.StreamHandler(sys.stdout)
    out.setLevel(logging.INFO)
    out.addFilter(lambda record: record.levelno < logging.WARNING)
    out.setFormatter(logging.Formatter("trav: %(message)s"))
    err = logging.StreamHandler(sys.stderr)
    err.setLevel(logging.WARNING)
    err.setFormatter(logging.Formatter("trav: warning: %(message)s"))
    level = logger.level
    logger.setLevel(logging.INFO)
    logger.addHandler(out)
    logger.addHandler(err)
    try:
        yield
    finally:
        logger.removeHandler(out)
        logger.removeHandler(err)
        logger.setLevel(level)


def main(argv=None) -> int:
    """Run the command line ``argv`` (default: sys.argv[1:]); returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with progress_lines():
            return args.run(args)
    except (InputError, UsageError) as error:
        print(f"trav: error: {one_line(error)}", file=sys.stderr)
        return EXIT_USAGE
