"""Command line: ``trav COMMAND ...`` (also ``python -m traversability COMMAND ...``).

Commands (one sub-parser each, added by an ``add_*`` function):

``predict MODEL HEIGHTMAP``
    Traversability of a heightmap of your own with a trained model file: a GeoTIFF DEM (pixel
    size, CRS, transform and nodata from the file) or a PNG / TIFF / ``.npy`` with
    ``--resolution``, resampled to the model's resolution when it differs, predicted tile by
    tile (:func:`traversability.travmap.tiled_traversability`). Writes to ``--out``, on the
    model's grid (:class:`traversability.gis.MapOutputs`): ``traversability.tif`` (a band per
    heading plus the orientation-free minimum, the DEM's CRS), ``costmap.pgm`` +
    ``costmap.yaml`` (ROS map_server / nav2), ``probability.npy`` (float32, headings x rows x
    columns: value ``[k, r, c]`` for the pose sensor at the centre of pixel (r, c), row 0
    north, facing heading k, ``k * 360 / headings`` degrees counter-clockwise from east; NaN
    where no patch fits inside the map or the patch touches a hole), ``minimum.npy`` (the
    minimum over headings: orientation-free; over ``--free-headings`` headings when given),
    and a figure of each: ``heading-KK.png`` and ``minimum.png``.

``plan MODEL HEIGHTMAP --start X Y --goal X Y``
    The same outputs, and the least-risk path over the heading-aware map
    (:func:`traversability.planning.plan_path`) as ``path.geojson`` (a LineString in the DEM's
    CRS units, or file pixels without a georeference) and ``path.png``.

``export MODEL --out model.onnx``
    The dense network of a dense-capable classifier (``dense-microresnet``, or an ensemble of
    them) as ONNX (:func:`traversability.onboard.export_onnx`): input ``heights`` (N, 1, H, W)
    metres in the heading's frame, output ``probability`` on the network's 5 px grid; the
    layout is printed and stored in the file's metadata.

A progress bar (tqdm, on standard error) follows the tiles of ``predict`` and ``plan`` where
standard error is a terminal; the progress lines stay for logs.

Errors the user can fix (a missing or unreadable file, a geographic CRS, a rotated transform,
a pixel size more than 10 times the model's either way, a map smaller than one patch) print
one line naming the file and exit with status 2. The package's progress lines (what is
predicted where, tiles done and the time left, the time taken) go to standard output while a
command runs, its warnings to standard error.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import sys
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
    add_plan(commands)
    add_export(commands)
    return parser


def add_map_options(command, headings: int, stride: int) -> None:
    """The options ``predict`` and ``plan`` share: the model, the map and how to run it."""
    command.add_argument("model", type=Path, metavar="MODEL", help="trained model file (.pt from the train rule)")
    command.add_argument(
        "heightmap",
        type=Path,
        metavar="HEIGHTMAP",
        help="GeoTIFF DEM (projected CRS in metres, float metres, nodata = holes), or PNG (8/16-bit), "
        "TIFF or .npy; row 0 is the north edge; .npy holds metres",
    )
    command.add_argument(
        "--resolution",
        type=positive_float,
        default=None,
        help="metres per pixel of a heightmap without a georeference (PNG, .npy, plain TIFF); a GeoTIFF "
        "gives its own. Resampled to the model's resolution when it differs (at most 10x either way)",
    )
    command.add_argument(
        "--height-scale",
        type=positive_float,
        default=1.0,
        help="metres of the brightest grey level of a PNG/TIFF without a georeference (ignored for .npy "
        "and GeoTIFF; default 1)",
    )
    command.add_argument(
        "--headings", type=positive_int, default=headings, help=f"number of headings (default {headings})"
    )
    command.add_argument(
        "--free-headings",
        type=positive_int,
        default=None,
        help="headings of the orientation-free minimum (e.g. 32, as Chavez-Garcia et al.; "
        "default: the minimum over --headings)",
    )
    command.add_argument(
        "--stride",
        type=positive_int,
        default=stride,
        help=f"evaluate every STRIDE-th pixel and fill the others from the nearest (default {stride})",
    )
    command.add_argument("--out", type=Path, required=True, help="folder for the outputs (created)")
    command.add_argument("--device", default=None, help="torch device (default: cuda when available, else cpu)")
    command.add_argument("--batch-size", type=positive_int, default=256, help="patches per batch (default 256)")
    command.add_argument(
        "--threads", type=positive_int, default=None, help="CPU worker threads (default: the CPUs this process may use)"
    )
    command.add_argument(
        "--tile",
        type=positive_int,
        default=None,
        help="side of the tiles the map is predicted in, px (default 1024): memory stays bounded "
        "whatever the map's size",
    )
    command.add_argument(
        "--precision",
        choices=("float32", "bfloat16", "auto"),
        default="auto",
        help="weights' precision; bfloat16 is about 1.4 times as fast on recent CPUs and moves "
        "probabilities by up to ~1e-2; auto (the default): bfloat16 where the CPU (AMX, "
        "AVX512-BF16) or GPU has it, else float32; float32 for the exact values",
    )
    command.add_argument(
        "--engine",
        choices=("auto", "dense", "patches"),
        default="auto",
        help="auto (the default): a heading's whole map in one pass for a dense network "
        "(dense-microresnet), a patch per pose for the others; patches forces the per-patch engine",
    )
    command.add_argument(
        "--compile",
        action="store_true",
        help="run the model compiled by torch.compile: 5-40 s to compile, then 1.5 to 1.7 times as "
        "fast on a 2-core CPU (worth it from a few hundred thousand patches); falls back to "
        "eager",
    )


def add_predict(commands) -> None:
    predict = commands.add_parser(
        "predict",
        help="traversability of a heightmap with a trained model",
        description="Probability that the robot traverses from every pixel of HEIGHTMAP, facing each of "
        "--headings headings (heading k: k*360/headings degrees counter-clockwise from east), "
        "as a GeoTIFF, a ROS costmap, .npy arrays and figures in --out.",
    )
    add_map_options(predict, headings=4, stride=1)
    predict.set_defaults(run=run_predict)


def add_export(commands) -> None:
    export = commands.add_parser(
        "export",
        help="write a dense network as ONNX",
        description="Write the dense network of MODEL (a dense-microresnet classifier, or an ensemble "
        "of them) as ONNX for a runtime without Python: input heights (N, 1, H, W) float32 metres "
        "with the heading to +column, output the probability of traversable (N, 1, h, w) on the "
        "network's grid (see the README for the layout).",
    )
    export.add_argument("model", type=Path, metavar="MODEL", help="trained model file (.pt)")
    export.add_argument("--out", type=Path, required=True, help="the ONNX file to write")
    export.set_defaults(run=run_export)


def run_export(args) -> int:
    from .onboard import export_checkpoint

    layout = export_checkpoint(args.model, args.out)
    print(
        f"wrote {args.out}: input heights (N, 1, H, W) float32 m, heading to +column; output probability "
        f"(N, 1, h, w), (a, b) the pose at input pixel ({layout['stride']} a + {layout['row0']}, "
        f"{layout['stride']} b + {layout['col0']}); patch {layout['size']} px at {layout['resolution']:g} m/px"
    )
    return 0


def point(text: str) -> float:
    value = float(text)
    if not np.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text}")
    return value


def add_plan(commands) -> None:
    plan = commands.add_parser(
        "plan",
        help="least-risk path over a heightmap with a trained model",
        description="The least-risk path from --start to --goal over the heading-aware traversability of "
        "HEIGHTMAP (each move costs its length times 1 + risk weight x -log of the probability of "
        "traversing in its direction), as path.geojson and path.png in --out beside the outputs of "
        "predict. Points are in the DEM's CRS units (x east, y north), or in pixels of a file "
        "without a georeference (x = column, y = row).",
    )
    add_map_options(plan, headings=8, stride=5)
    plan.add_argument("--start", type=point, nargs=2, required=True, metavar=("X", "Y"), help="where the path starts")
    plan.add_argument("--goal", type=point, nargs=2, required=True, metavar=("X", "Y"), help="where it ends")
    plan.add_argument(
        "--risk-weight",
        type=float,
        default=None,
        help="metres a step of probability p costs on top of its length, per -log p (default 2)",
    )
    plan.add_argument(
        "--min-probability",
        type=float,
        default=None,
        help="moves less likely to succeed than this are not taken (default 0.5)",
    )
    plan.set_defaults(run=run_plan)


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


def check_fits(source, geometry, yaws, stride: int, path: Path) -> None:
    """Before any work: an InputError when no patch fits inside the map at any pixel and
    heading, a UsageError when some fits but no pixel of the strided grid has one; a warning
    for each heading that no evaluated pixel has a fitting patch for (it will be all NaN)."""
    from .travmap import evaluation_grid, fits_somewhere, patch_fits

    shape = source.shape
    where = f"the {shape[0]}x{shape[1]} px map"
    if min(shape) < geometry.size:
        raise InputError(
            f"{path}: heightmap of {shape[0]}x{shape[1]} px is smaller than one patch ({geometry.size} px)"
        )
    rows, cols = evaluation_grid(shape, stride)
    rr, cc = np.meshgrid(rows, cols, indexing="ij", sparse=True)
    evaluated = [bool(patch_fits(geometry, shape, rr, cc, yaw).any()) for yaw in yaws]
    anywhere = [fits_somewhere(geometry, shape, yaw) for yaw in yaws]
    if not any(evaluated):
        if stride > 1 and any(anywhere):
            raise UsageError(
                f"--stride {stride}: no evaluated pixel of {where} has a patch that fits inside it; use a smaller stride"
            )
        # e.g. a map of exactly one patch: the pose sensor sits between pixel centres there
        raise InputError(
            f"{path}: no patch of {geometry.size} px fits inside {where} at any pixel and heading; use a larger map"
        )
    for yaw, fits, somewhere in zip(yaws, evaluated, anywhere):
        if not fits:
            skipped = stride > 1 and somewhere
            print(
                f"trav: warning: {path}: no {'evaluated pixel' if skipped else 'pixel'} of {where} has a "
                f"patch of {geometry.size} px inside it facing {np.degrees(yaw):.0f}°"
                f"{f' at --stride {stride}' if skipped else ''}: all NaN",
                file=sys.stderr,
            )


def write_figures(outputs, source, name: str, free_headings: int | None) -> list[Path]:
    """``heading-KK.png`` and ``minimum.png`` from the previews of ``outputs`` (a MapOutputs)."""
    from .gis import figure_crs
    from .plots import heading_figure, save_figure, shaded

    resolution = source.resolution * outputs.preview_step
    crs = figure_crs(source.georeference, source.shape)
    relief = shaded(outputs.preview_heights, resolution)
    paths = []
    yaws = outputs.yaws
    for k, yaw in enumerate(yaws):
        path = outputs.out / f"heading-{k:02d}.png"
        title = (
            f"{name}: probability of traversing when facing {np.degrees(yaw):.0f}° (arrow)\n"
            f"heading {k} of {len(yaws)}, counter-clockwise from east; green: traversable"
        )
        figure = heading_figure(
            outputs.preview_heights, resolution, outputs.preview_probability[k], title, yaw, crs, relief=relief
        )
        save_figure(figure, path)
        paths.append(path)
    path = outputs.out / "minimum.png"
    title = (
        f"{name}: probability of traversing whatever the heading\n"
        f"(minimum over {free_headings or len(yaws)} headings); green: traversable in every heading"
    )
    figure = heading_figure(outputs.preview_heights, resolution, outputs.preview_minimum, title, crs=crs, relief=relief)
    save_figure(figure, path)
    paths.append(path)
    return paths


def predict_map(args, grid: bool = False):
    """Run the model of ``args`` over its heightmap tile by tile, writing the outputs of
    ``predict`` to ``args.out``. Returns (source, outputs (a closed MapOutputs, with its previews
    and, with ``grid``, the strided grid's probabilities), summary, paths written)."""
    from .gis import MapOutputs, open_dem
    from .inference import resolve_device
    from .patches import PatchGeometry
    from .precision import resolve
    from .travmap import DEFAULT_TILE, evaluation_grid, heading_yaws, pick_engine, tiled_traversability

    try:
        device = resolve_device(args.device)
    except ValueError as error:
        raise UsageError(f"--device {error}") from None
    if args.out.exists() and not args.out.is_dir():
        raise UsageError(f"--out {args.out}: exists and is not a folder")
    model, meta = load_classifier(args.model)
    try:
        pick_engine(model, args.engine)
    except ValueError as error:
        raise UsageError(f"--engine {args.engine}: {args.model}: {one_line(error)}") from None
    geometry = PatchGeometry.from_dict(meta["patch"])
    source = open_dem(args.heightmap, geometry.resolution, args.resolution, args.height_scale)
    with contextlib.closing(source):
        yaws = heading_yaws(args.headings)
        check_fits(source, geometry, yaws, args.stride, args.heightmap)
        if args.free_headings:
            check_fits(source, geometry, heading_yaws(args.free_headings), args.stride, args.heightmap)
        options = dict(
            stride=args.stride,
            free_headings=args.free_headings,
            tile=args.tile or DEFAULT_TILE,
            batch_size=args.batch_size,
            device=device,
            workers=args.threads or (available_cpus() if device.type == "cpu" else None),
            precision=args.precision,
            compile=args.compile,
            engine=args.engine,
        )
        try:
            the_grid = evaluation_grid(source.shape, args.stride) if grid else None
            with (
                MapOutputs(args.out, source, yaws, args.free_headings, grid=the_grid) as outputs,
                progress_bar(source.shape[0] * source.shape[1], args.heightmap.name) as bar,
            ):
                summary = tiled_traversability(
                    model, meta, source, args.headings, on_tile=outputs.write, progress=bar.update, **options
                )
            paths = outputs.paths + write_figures(outputs, source, args.heightmap.name, args.free_headings)
        except OSError as error:
            culprit = error.filename or args.out
            raise InputError(f"{culprit}: cannot write the outputs ({error.strerror or error})") from None
    rows, cols = source.shape
    seconds, patches = summary["seconds"], summary["patches"]
    print(
        f"{patches:,} patches on {device} in {resolve(args.precision, device)} in {seconds:.1f} s "
        f"({patches / max(seconds, 1e-9):,.0f} per s); map {rows}x{cols} px at {source.resolution:g} m/px, "
        f"{args.headings} headings, stride {args.stride} px, {summary['tiles']} tiles"
    )
    if summary["holes"]:
        print(
            f"holes: {summary['holes']:,} px ({100 * summary['holes'] / (rows * cols):.1f} % of the map); "
            f"{summary['hole_patches']:,} patches touching one left out (NaN)"
        )
    return source, outputs, summary, paths


def run_predict(args) -> int:
    _, _, _, paths = predict_map(args)
    for path in paths:
        print(f"wrote {path}")
    return 0


def run_plan(args) -> int:
    from . import planning
    from .gis import figure_crs, write_path_geojson
    from .plots import path_figure, save_figure

    options = {}
    if args.risk_weight is not None:
        options["risk_weight"] = args.risk_weight
    if args.min_probability is not None:
        options["min_probability"] = args.min_probability
    source, outputs, summary, paths = predict_map(args, grid=True)
    georeference, shape, resolution = source.georeference, source.shape, source.resolution
    rows, cols = outputs.grid
    result = {
        "probability": outputs.grid_probability,
        "rows": rows,
        "cols": cols,
        "yaws": outputs.yaws,
        "resolution": resolution,
        "stride": args.stride,
        "shape": np.asarray(shape),
    }

    def to_world(xy):
        return [float(v) for v in georeference.crs_to_world(*xy, shape, resolution)]

    try:
        plan = planning.plan_path(result, to_world(args.start), to_world(args.goal), shape=shape, **options)
    except ValueError as error:
        raise UsageError(one_line(error)) from None
    crs = figure_crs(georeference, shape)
    figure = path_figure(
        outputs.preview_heights, resolution * outputs.preview_step, result, plan, args.heightmap.name, crs
    )
    save_figure(figure, args.out / "path.png")
    paths.append(args.out / "path.png")
    for path in paths:
        print(f"wrote {path}")
    if not plan["reachable"]:
        print(f"trav: {plan['message']}", file=sys.stderr)
        return 1
    pixels = np.asarray(plan["pixels"], dtype=float)
    x, y = georeference.pixel_to_crs(pixels[:, 0], pixels[:, 1])
    coordinates = [tuple(args.start)] + list(zip(x.tolist(), y.tolist())) + [tuple(args.goal)]
    # the requested points join the snapped cells unless they are those cells already
    coordinates = [
        p for i, p in enumerate(coordinates) if i == 0 or not np.allclose(p, coordinates[i - 1], rtol=0, atol=1e-9)
    ]
    length = float(np.hypot(*np.diff(np.asarray(coordinates), axis=0).T).sum() * georeference.unit)
    properties = {
        "length_m": length,
        "planned_length_m": float(plan["length"]),
        "lowest_step_probability": float(plan["lowest_probability"]),
        "cost": float(plan["cost"]),
        "steps": len(plan["step_probability"]),
        "risk_weight": plan["risk_weight"],
        "min_probability": plan["min_probability"],
        "headings": args.headings,
        "stride_px": args.stride,
        "resolution_m": resolution,
        "snap_distance_m": [float(d) for d in plan["snap_distance"]],
        "heightmap": str(args.heightmap),
    }
    write_path_geojson(args.out / "path.geojson", coordinates, properties, georeference)
    print(f"wrote {args.out / 'path.geojson'}")
    print(plan["message"])
    return 0


@contextlib.contextmanager
def progress_bar(total: int, name: str):
    """A tqdm bar over ``total`` map pixels on standard error, shown only where standard error
    is a terminal (tqdm's ``disable=None``); the log lines are routed around it meanwhile."""
    from tqdm import tqdm
    from tqdm.contrib.logging import logging_redirect_tqdm

    with tqdm(total=total, desc=name, unit="px", unit_scale=True, disable=None, leave=False) as bar:
        if bar.disable:
            yield bar
            return
        with logging_redirect_tqdm([logging.getLogger("traversability")]):
            yield bar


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
