"""Georeferenced rasters: the one place that reads a GeoTIFF DEM, owns its georeference and
resamples heights to the model's grid.

Georeference convention (:class:`Georeference`): an affine ``transform`` in rasterio's order
``(a, b, c, d, e, f)`` maps the *corner* of pixel (row, col) to the coordinates

    x = a * col + b * row + c,    y = d * col + e * row + f

in the file's CRS units, so that the centre of pixel (r, c) lies at ``(c + 0.5, r + 0.5)``
through it. A DEM is accepted north-up only (``b = d = 0``, ``a > 0``, ``e < 0``: row 0 is the
north edge, as :mod:`traversability.frames` wants) in a projected CRS whose unit is the metre.
A heightmap file without a georeference (PNG, ``.npy``, a plain TIFF) gets the *pixel*
georeference of its own grid: x = column, y = row of the file's pixel centres
(``transform = (1, 0, -0.5, 0, 1, -0.5)``, no CRS), so that points on it are given in file
pixels.

Heights are float32 metres with NaN for holes (the file's nodata value, its mask, NaN).
Resampling (:func:`resample_heights`) keeps holes holes: an output pixel any of whose source
pixels is a hole is a hole. rasterio (which bundles GDAL) is imported inside the functions
that need it, so that importing this module stays light.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np

from .errors import InputError
from .frames import pixel_to_world
from .workflow import reading

# resampling by more than this either way is refused: the model would see a terrain whose
# detail was invented (refining) or averaged away (coarsening) far past what it was trained on
MAX_RESAMPLING = 10.0
# relative difference below which two pixel sizes are the same (GDAL stores them as doubles
# computed from extents, e.g. 0.020000000000000018)
SAME_PIXEL = 1e-6
# a resampled pixel whose weight from hole pixels exceeds this is a hole (float round-off
# leaves weights of about 1e-8 on pixels that the stencil only grazes)
HOLE_WEIGHT = 1e-6
GEOTIFF_SUFFIXES = (".tif", ".tiff")


@dataclass(frozen=True)
class Georeference:
    """Where a raster's pixels lie: ``transform`` (a, b, c, d, e, f) to CRS units (see the
    module docstring), ``crs`` as WKT (None: no CRS), ``unit`` metres per CRS unit (1 for a
    metric CRS; the file's m/px for the pixel georeference of a file without one)."""

    transform: tuple[float, float, float, float, float, float]
    crs: str | None = None
    unit: float = 1.0

    @property
    def georeferenced(self) -> bool:
        """False for the pixel georeference of a file that has none."""
        return self.crs is not None or self.transform != PIXEL_TRANSFORM

    @property
    def pixel_size(self) -> tuple[float, float]:
        """(x, y) size of a pixel in CRS units (both positive)."""
        a, _, _, _, e, _ = self.transform
        return abs(a), abs(e)

    def pixel_to_crs(self, row, col):
        """CRS coordinates (x, y) of pixel (row, col)'s centre (fractional allowed)."""
        a, b, c, d, e, f = self.transform
        row, col = np.asarray(row, dtype=float) + 0.5, np.asarray(col, dtype=float) + 0.5
        return a * col + b * row + c, d * col + e * row + f

    def crs_to_pixel(self, x, y):
        """Fractional (row, col) of CRS point (x, y); integers are pixel centres. North-up
        transforms only (b = d = 0)."""
        a, _, c, _, e, f = self.transform
        return (np.asarray(y, dtype=float) - f) / e - 0.5, (np.asarray(x, dtype=float) - c) / a - 0.5

    def crs_to_world(self, x, y, shape: tuple[int, int], resolution: float):
        """World metres (x east, y north from the map's centre, :mod:`traversability.frames`)
        of CRS point (x, y) on a map of ``shape`` px of ``resolution`` m whose grid this is."""
        row, col = self.crs_to_pixel(x, y)
        return pixel_to_world(row, col, shape, resolution)

    def scaled(self, factor_x: float, factor_y: float) -> Georeference:
        """The georeference of the same area resampled to ``factor_x`` output pixels per input
        pixel along x (columns) and ``factor_y`` along y (rows), anchored at the top-left corner."""
        a, b, c, d, e, f = self.transform
        return replace(self, transform=(a / factor_x, b, c, d, e / factor_y, f))

    def lower_left(self, rows: int) -> tuple[float, float]:
        """CRS coordinates of the lower-left (south-west) corner of a north-up raster of
        ``rows`` rows: the origin of a ROS map."""
        a, _, c, _, e, f = self.transform
        return c, f + rows * e


PIXEL_TRANSFORM = (1.0, 0.0, -0.5, 0.0, 1.0, -0.5)


def load_georeference(path) -> Georeference | None:
    """The georeference of a map archive's grid (:func:`traversability.io.save_heightmap` of a
    ``file`` map read from a GeoTIFF), None when it has none."""
    with np.load(path, allow_pickle=False) as data:
        if "transform" not in data:
            return None
        return Georeference(tuple(float(v) for v in data["transform"]), str(data["crs"]) or None, 1.0)


def pixel_georeference(resolution: float) -> Georeference:
    """The georeference of a file without one: x = column, y = row of its pixel centres."""
    return Georeference(PIXEL_TRANSFORM, None, float(resolution))


def is_geotiff(path) -> bool:
    """True for a .tif/.tiff file that carries a georeference (a CRS or a transform)."""
    path = Path(path)
    if path.suffix.lower() not in GEOTIFF_SUFFIXES or not path.is_file():
        return False
    import rasterio
    from rasterio.errors import NotGeoreferencedWarning, RasterioIOError

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NotGeoreferencedWarning)
            with rasterio.open(reading(path)) as dataset:
                return dataset.crs is not None or not dataset.transform.is_identity
    except RasterioIOError:
        return False


def utm_epsg(longitude: float, latitude: float) -> int:
    """EPSG code of the WGS 84 UTM zone of a point: 326NN north of the equator, 327NN south."""
    zone = int(math.floor((longitude + 180.0) / 6.0)) % 60 + 1
    return (32600 if latitude >= 0 else 32700) + zone


def check_georeference(dataset, path) -> Georeference:
    """The :class:`Georeference` of an open rasterio ``dataset``, or an InputError naming
    ``path`` for what this tool does not take: a geographic CRS (degrees), a CRS in units other
    than metres, a rotated, sheared or not north-up transform."""
    t = dataset.transform
    name = Path(path).name
    crs = dataset.crs
    if crs is not None and crs.is_geographic:
        west, south, east, north = dataset.bounds
        epsg = utm_epsg((west + east) / 2, (south + north) / 2)
        raise InputError(
            f"{path}: geographic CRS {crs.to_string()} (degrees); reproject it to metres first, e.g. to its "
            f"UTM zone: gdalwarp -t_srs EPSG:{epsg} -r bilinear {name} {Path(name).stem}-utm.tif"
        )
    if crs is not None:
        unit, factor = crs.linear_units_factor
        if abs(factor - 1.0) > 1e-9:
            raise InputError(
                f"{path}: CRS {crs.to_string()} is in {unit} ({factor:g} m); reproject it to a CRS in metres "
                f"first (e.g. its UTM zone with gdalwarp -t_srs EPSG:326NN)"
            )
    if t.b != 0 or t.d != 0 or t.a <= 0 or t.e >= 0:
        raise InputError(
            f"{path}: rotated, sheared or not north-up transform ({t.a:g}, {t.b:g}, {t.c:g}, {t.d:g}, {t.e:g}, "
            f"{t.f:g}); warp it north-up first: gdalwarp -r bilinear {name} {Path(name).stem}-north-up.tif"
        )
    return Georeference((t.a, t.b, t.c, t.d, t.e, t.f), crs.to_wkt() if crs is not None else None, 1.0)


def read_band(dataset, window=None) -> np.ndarray:
    """Band 1 of ``dataset`` in ``window`` (rasterio Window; None: all) as float32 metres
    (the band's scale and offset applied), NaN where GDAL's mask says nodata or the value is
    not finite."""
    data = dataset.read(1, window=window, out_dtype="float32")
    holes = dataset.read_masks(1, window=window) == 0
    holes |= ~np.isfinite(data)
    scale, offset = dataset.scales[0], dataset.offsets[0]
    if scale != 1 or offset != 0:
        data = data * np.float32(scale) + np.float32(offset)
    data[holes] = np.nan
    return data


def open_geotiff(path):
    """An open rasterio dataset of ``path`` (close it, or use it in ``with``), InputError
    naming the file when it is missing or not a raster GDAL reads."""
    import rasterio
    from rasterio.errors import RasterioIOError

    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: heightmap file not found")
    try:
        return rasterio.open(reading(path))
    except RasterioIOError as error:
        raise InputError(f"{path}: not a readable GeoTIFF ({' '.join(str(error).split())})") from None


def read_geotiff(path) -> tuple[np.ndarray, Georeference]:
    """(heights float32 metres with NaN holes, georeference) of band 1 of a GeoTIFF DEM; the
    refusals of :func:`check_georeference`."""
    with open_geotiff(path) as dataset:
        georeference = check_georeference(dataset, path)
        return read_band(dataset), georeference


def resampling_factors(georeference: Georeference, resolution: float, source) -> tuple[float, float]:
    """(x, y) output pixels per input pixel that bring a raster of ``georeference`` to
    ``resolution`` m/px (1.0 for an axis already there), or an InputError naming ``source``
    beyond :data:`MAX_RESAMPLING` either way."""
    factors = []
    for size in georeference.pixel_size:
        metres = size * georeference.unit
        factor = metres / resolution
        if abs(factor - 1.0) <= SAME_PIXEL:
            factor = 1.0
        if not 1 / MAX_RESAMPLING <= factor <= MAX_RESAMPLING:
            raise InputError(
                f"{source}: pixel size {metres:g} m is {max(factor, 1 / factor):.1f} times "
                f"{'the model' if factor > 1 else 'finer than the model'}'s {resolution:g} m/px (at most "
                f"{MAX_RESAMPLING:g}x either way); resample it nearer first, e.g. gdalwarp -tr {resolution:g} "
                f"{resolution:g} -r {'bilinear' if factor > 1 else 'average'}"
            )
        factors.append(factor)
    return factors[0], factors[1]


def _resize(image: np.ndarray, factor_x: float, factor_y: float) -> np.ndarray:
    """``image`` resized by OpenCV by exactly these factors (fx, fy given, no dsize: OpenCV then
    maps output pixel centres at exactly (i + 0.5) / factor - 0.5), area-averaging along an axis
    that coarsens and bilinear along one that refines (one pass per axis when they differ)."""
    if factor_x == factor_y == 1.0:
        return image
    if (factor_x <= 1.0) == (factor_y <= 1.0):
        method = cv2.INTER_AREA if factor_x <= 1.0 else cv2.INTER_LINEAR
        return cv2.resize(image, None, fx=factor_x, fy=factor_y, interpolation=method)
    return _resize(_resize(image, factor_x, 1.0), 1.0, factor_y)


def resample_heights(heights: np.ndarray, factor_x: float, factor_y: float) -> np.ndarray:
    """``heights`` (NaN holes) resampled by ``factor_x`` output pixels per input pixel along
    columns and ``factor_y`` along rows: area-averaging when coarsening, bilinear when
    refining. The output covers the input from its top-left corner, floor(n * factor) pixels
    per axis (no pixel reaches past the input). Holes stay holes: the hole mask is resampled
    alike, and an output pixel that any hole pixel weighs into is NaN."""
    heights = np.asarray(heights, dtype=np.float32)
    rows = int(math.floor(heights.shape[0] * factor_y + 1e-9))
    cols = int(math.floor(heights.shape[1] * factor_x + 1e-9))
    holes = ~np.isfinite(heights)
    out = _resize(np.where(holes, np.float32(0), heights), factor_x, factor_y)[:rows, :cols]
    if holes.any():
        weight = _resize(holes.astype(np.float32), factor_x, factor_y)[:rows, :cols]
        out[weight > HOLE_WEIGHT] = np.nan
    return np.ascontiguousarray(out)
