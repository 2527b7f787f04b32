"""Terrain catalogue: one short recipe per kind, heights in metres.

Every recipe takes the map shape (rows, cols), the resolution (m/px), its parameters by name
(with units) and a seed, and returns a float32 heightmap in metres whose row 0 is the north
edge (see :mod:`traversability.frames`). Recipes are sums of 2-D simplex noise (the
``noise`` package) shaped as in Chavez-Garcia et al. (2018): bumps ``max(0, n)``, steps by
quantising ``n``, hills ``n``, bars and rails on the zero-crossing lines of ``n``.
"""

from __future__ import annotations

import inspect
from pathlib import Path

import cv2
import noise
import numpy as np

from .errors import InputError
from .workflow import reading

# Kinds read from files; the generated ones are the recipes' (RECIPES), and KINDS all of them.
FILE_KINDS = ("dem", "file")


def simplex(
    shape, resolution: float, feature_size: float, seed: int, octaves: int = 1, persistence: float = 0.5
) -> np.ndarray:
    """Simplex noise in about [-1, 1] on the pixel grid; ``feature_size`` in metres.

    ``noise.snoise2`` is a scalar C function; evaluating it over a frompyfunc grid costs
    about a second per megapixel, cheap next to simulation, and keeps the well-known
    implementation rather than a hand-written vectorised one.
    """
    rows, cols = shape
    rng = np.random.default_rng(seed)
    ox, oy = rng.uniform(-5000.0, 5000.0, size=2)
    scale = resolution / feature_size
    ys = (np.arange(rows) * scale + oy)[:, None]
    xs = (np.arange(cols) * scale + ox)[None, :]
    f = np.frompyfunc(lambda x, y: noise.snoise2(x, y, octaves=octaves, persistence=persistence), 2, 1)
    return f(xs, ys).astype(np.float32)


def _normalise(n: np.ndarray) -> np.ndarray:
    """Scale to [0, 1] (a constant array maps to zeros)."""
    lo, hi = float(n.min()), float(n.max())
    return np.zeros_like(n) if hi - lo < 1e-12 else (n - lo) / (hi - lo)


def _line_mask(n: np.ndarray, resolution: float, width: float) -> np.ndarray:
    """Pixels within width/2 metres of the zero-crossing lines of ``n``."""
    sign = n > 0
    crossing = np.zeros_like(sign)
    crossing[:, 1:] |= sign[:, 1:] != sign[:, :-1]
    crossing[1:, :] |= sign[1:, :] != sign[:-1, :]
    distance = cv2.distanceTransform((~crossing).astype(np.uint8), cv2.DIST_L2, 5) * resolution
    return distance <= width / 2.0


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
    rows, cols = shape
    yy, xx = np.mgrid[0:rows, 0:cols]
    x = (xx + 0.5 - cols / 2) * resolution
    y = (rows / 2 - yy - 0.5) * resolution
    along = x * np.cos(angle) + y * np.sin(angle)
    span = max(float(along.max() - along.min()), 1e-9)
    plane = (along - along.min()) / span * height
    if bumps:
        plane = plane + np.maximum(0.0, simplex(shape, resolution, feature_size, seed)) * bumps
    return plane.astype(np.float32)


def holes(shape, resolution, seed, height, feature_size=0.8, fill=0.25):
    """Holes ``height`` metres deep covering about ``fill`` of the map."""
    n = simplex(shape, resolution, feature_size, seed)
    cut = np.quantile(n, fill)
    return ((n < cut) * -height).astype(np.float32)


def arc_rocks(shape, resolution, seed, height, rock_height=0.06, rock_size=0.2):
    """A big rocky bump in the middle: a raised-cosine dome of ``height`` metres plus rocks."""
    rows, cols = shape
    yy, xx = np.mgrid[0:rows, 0:cols].astype(np.float32)
    radius = np.hypot((yy - rows / 2) / (rows / 2), (xx - cols / 2) / (cols / 2))
    dome = np.where(radius < 0.8, 0.5 * (1 + np.cos(np.pi * radius / 0.8)), 0.0) * height
    return (dome + rock_field(shape, resolution, seed + 1, rock_height, rock_size)).astype(np.float32)


def rock_field(shape, resolution, seed, height, rock_size=0.2):
    """Flat ground strewn with rocks: the positive half of a simplex noise of ``rock_size``
    metres, up to ``height`` metres tall (the rocks of arc_rocks)."""
    return (np.maximum(0.0, simplex(shape, resolution, rock_size, seed)) * height).astype(np.float32)


def boulders(shape, resolution, seed, height, rock_size=0.2):
    """A field of rocks up to ``height`` metres on flat ground (arc_rocks without its dome):
    the training counterpart of arc_rocks' rocks, which no other map has (past the thesis)."""
    return rock_field(shape, resolution, seed, height, rock_size)


def wall(shape, resolution, seed, height, distance=1.0, thickness=0.1, angle=0.0, length=None):
    """A straight wall ``height`` metres tall, its near face ``distance`` metres from the
    map centre along heading ``angle`` (radians, 0 = east), ``thickness`` metres thick and
    ``length`` metres long (default: across the whole map)."""
    rows, cols = shape
    yy, xx = np.mgrid[0:rows, 0:cols]
    x = (xx + 0.5 - cols / 2) * resolution
    y = (rows / 2 - yy - 0.5) * resolution
    along = x * np.cos(angle) + y * np.sin(angle)
    across = -x * np.sin(angle) + y * np.cos(angle)
    mask = (along >= distance) & (along < distance + thickness)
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


# The registry of generated map kinds, kind -> recipe: the one source of the map kinds, which
# the config schema's enum (config.py) and generate_map's check read.
RECIPES = {
    "flat": flat,
    "bumps": bumps,
    "bars": bars,
    "rails": rails,
    "steps": steps,
    "slope": slope,
    "holes": holes,
    "ramp": ramp,
    "arc_rocks": arc_rocks,
    "boulders": boulders,
    "wall": wall,
    "step": step,
    "corridor": corridor,
}
GENERATED_KINDS = tuple(RECIPES)
KINDS = GENERATED_KINDS + FILE_KINDS  # every map kind of the config


def rocks(shape, resolution, seed, height, feature_sizes=(0.1, 0.2, 0.5)) -> np.ndarray:
    """Rock texture: sum of simplex noises of the given feature sizes (metres), ``height``
    metres peak to peak; added on top of a map."""
    n = sum(simplex(shape, resolution, f, seed + i) for i, f in enumerate(feature_sizes))
    return ((_normalise(n) - 0.5) * height).astype(np.float32)


def check_heightmap(heights: np.ndarray, source: str, min_pixels: int = 2) -> np.ndarray:
    """Reject what no later stage can use, naming ``source``."""
    heights = np.asarray(heights)
    if heights.ndim != 2:
        raise InputError(f"{source}: heightmap must be 2-D, got shape {heights.shape}")
    if not np.issubdtype(heights.dtype, np.number) or np.issubdtype(heights.dtype, np.complexfloating):
        raise InputError(f"{source}: heightmap must hold real numbers, got dtype {heights.dtype}")
    if not np.all(np.isfinite(heights)):
        raise InputError(f"{source}: heightmap holds {int((~np.isfinite(heights)).sum())} NaN or infinite values")
    if min(heights.shape) < min_pixels:
        raise InputError(
            f"{source}: heightmap of {heights.shape[0]}x{heights.shape[1]} px is smaller "
            f"than one patch ({min_pixels} px)"
        )
    return heights.astype(np.float32)


def load_heightmap_file(path, height_scale: float = 1.0) -> np.ndarray:
    """Read a user heightmap: ``.npy`` in metres (``height_scale`` ignored); PNG (8/16-bit) or
    TIFF grey levels divided by the format's maximum and multiplied by ``height_scale`` metres
    (floating-point TIFFs are multiplied as they are). Row 0 of the image is the north edge."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: heightmap file not found")
    suffix = path.suffix.lower()
    if suffix == ".npy":
        try:
            heights = np.load(path, allow_pickle=False)
        except (ValueError, OSError) as error:
            raise InputError(f"{path}: not a readable .npy array ({error})") from None
        return check_heightmap(heights, str(path))
    if suffix not in (".png", ".tif", ".tiff"):
        raise InputError(f"{path}: unsupported heightmap format {suffix!r} (use .png, .tif, .tiff or .npy)")
    image = cv2.imread(str(reading(path)), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise InputError(f"{path}: not a readable image")
    if image.ndim == 3:
        image = image[..., 0] if image.shape[2] == 1 else cv2.cvtColor(image[..., :3], cv2.COLOR_BGR2GRAY)
    if np.issubdtype(image.dtype, np.integer):
        heights = image.astype(np.float32) / float(np.iinfo(image.dtype).max) * height_scale
    else:
        heights = image.astype(np.float32) * height_scale
    return check_heightmap(heights, str(path))


def usgs_dem() -> np.ndarray:
    """The USGS 10 m DEM of the Jacksboro fault shipped in matplotlib's sample data (metres)."""
    from matplotlib import cbook

    with cbook.get_sample_data("jacksboro_fault_dem.npz") as data:
        return np.asarray(data["elevation"], dtype=np.float32)


def resample(heights: np.ndarray, shape) -> np.ndarray:
    rows, cols = shape
    return cv2.resize(
        heights, (cols, rows), interpolation=cv2.INTER_CUBIC if heights.shape[0] < rows else cv2.INTER_AREA
    )


# A hole of a DEM (nodata) becomes a pit this deep below the lowest valid height, so that the
# physics heightfield (which takes finite heights only) holds it; runs end on reaching one
# (simulation.REACHED_HOLE), no spawn lands near one (spawn.clear_of_holes).
HOLE_DEPTH = 0.5  # m
# the reason of a run that ends at a hole (status ok, as leaving the map: the poses before it
# are real), when its pose sensor comes within HOLE_REACH metres (the head offset) of one
REACHED_HOLE = "reached a hole"
HOLE_REACH = 0.14  # m


def fill_holes(heights: np.ndarray, holes: np.ndarray | None) -> np.ndarray:
    """``heights`` with the ``holes`` pixels (bool mask; NaN pixels too) set HOLE_DEPTH metres
    below the lowest valid height: finite everywhere, as pybullet's heightfield needs."""
    heights = np.asarray(heights, dtype=np.float32)
    holes = ~np.isfinite(heights) if holes is None else np.asarray(holes, dtype=bool) | ~np.isfinite(heights)
    if not holes.any():
        return heights
    if holes.all():
        raise InputError("heightmap holds no valid height (every pixel is a hole)")
    lowest = float(heights[~holes].min())
    return np.where(holes, np.float32(lowest - HOLE_DEPTH), heights).astype(np.float32)


def read_file_map(spec: dict, source: str = "map"):
    """(heights m, resolution m/px, holes bool mask or None, georeference or None) of a ``file``
    map: a GeoTIFF DEM (pixel size, transform, CRS and nodata from the file; ``height`` and
    ``file_resolution`` unused: its values are metres) or a PNG / TIFF / .npy scaled by
    ``height`` at ``file_resolution`` m/px; resampled to ``resolution`` m/px, holes filled low."""
    from . import raster

    resolution = float(spec["resolution"])
    path = spec["path"]
    if raster.is_geotiff(path):
        heights, georeference = raster.read_geotiff(path)
    else:
        heights = load_heightmap_file(path, float(spec["height"]))
        georeference = raster.pixel_georeference(float(spec.get("file_resolution", resolution)))
    factors = raster.resampling_factors(georeference, resolution, path)
    if factors != (1.0, 1.0):
        heights = raster.resample_heights(heights, *factors)
        georeference = georeference.scaled(*factors)
    holes = ~np.isfinite(heights)
    try:
        heights = fill_holes(heights, holes)
    except InputError as error:
        raise InputError(f"{path}: {error}") from None
    return check_heightmap(heights, source), resolution, (holes if holes.any() else None), georeference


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
        dem = usgs_dem()
        crop = params.get("crop")  # [row0, row1, col0, col1] of the DEM, else the whole DEM
        if crop:
            dem = dem[crop[0] : crop[1], crop[2] : crop[3]]
        heights = _normalise(resample(dem, shape)) * float(spec["height"])
        return check_heightmap(heights, source), resolution
    if kind not in RECIPES:
        raise InputError(f"{source}: unknown map kind {kind!r} (known: {', '.join(KINDS)})")
    recipe = RECIPES[kind]
    known = set(inspect.signature(recipe).parameters) - {"shape", "resolution", "seed", "height"}
    unknown = sorted(set(params) - known)
    if unknown:
        raise InputError(f"{source}: unknown params {unknown} for kind {kind!r} (known: {sorted(known)})")
    heights = recipe(shape, resolution, seed, height=float(spec["height"]), **params)
    return check_heightmap(heights, source), resolution
