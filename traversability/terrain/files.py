"""Maps read from files: the checks every heightmap passes, PNG / TIFF / .npy heightmaps, the
USGS DEM of matplotlib's sample data, resampling, and the holes (nodata) of a DEM."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from ..errors import InputError
from ..workflow import reading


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


# The real elevation shipped in matplotlib's sample data, name -> (file, array): the USGS 10 m
# DEM of the Jacksboro fault, Tennessee (344 x 403 cells: dendritic ridges, a fault valley),
# and the topography and bathymetry around the Strait of Georgia, British Columbia (91 x 120
# cells of about 2.4 km: mountains, fjords and sea floor), an independent second relief
DEMS = {"jacksboro": ("jacksboro_fault_dem.npz", "elevation"), "topobathy": ("topobathy.npz", "topo")}


def sample_dem(name: str = "jacksboro") -> np.ndarray:
    """One of the :data:`DEMS` (metres), read from matplotlib's sample data."""
    from matplotlib import cbook

    if name not in DEMS:
        raise InputError(f"unknown DEM {name!r} (known: {', '.join(DEMS)})")
    file, array = DEMS[name]
    with cbook.get_sample_data(file) as data:
        return np.asarray(data[array], dtype=np.float32)


def usgs_dem() -> np.ndarray:
    """The USGS 10 m DEM of the Jacksboro fault shipped in matplotlib's sample data (metres)."""
    return sample_dem("jacksboro")


def crop_dem(params: dict, source: str) -> np.ndarray:
    """The heights (metres) a ``dem`` map's ``params`` name: ``source`` one of :data:`DEMS`
    (``jacksboro`` when absent), ``crop`` = [row0, row1, col0, col1] of it (the whole DEM when
    absent); anything else is refused in one line naming ``source`` (the config key)."""
    unknown = sorted(set(params) - {"source", "crop"})
    if unknown:
        raise InputError(f"{source}: kind 'dem' takes params source and crop, not {', '.join(unknown)}")
    try:
        dem = sample_dem(params.get("source", "jacksboro"))
    except InputError as error:
        raise InputError(f"{source}.source: {error}") from None
    crop = params.get("crop")
    if crop is None:
        return dem
    rows, cols = dem.shape
    whole = len(crop) == 4 and all(isinstance(c, int) and not isinstance(c, bool) for c in crop)
    if not whole or not (
        0 <= crop[0] and crop[0] + 2 <= crop[1] <= rows and 0 <= crop[2] and crop[2] + 2 <= crop[3] <= cols
    ):
        raise InputError(
            f"{source}.crop must be [row0, row1, col0, col1], whole cells of the {rows} x {cols} "
            f"DEM, at least 2 a side (row0 + 2 <= row1 <= {rows}, col0 + 2 <= col1 <= {cols}), got {crop!r}"
        )
    return dem[crop[0] : crop[1], crop[2] : crop[3]]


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
    from .. import raster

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
