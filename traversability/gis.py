"""Real terrain in and out: a DEM file opened on the model's grid, and the files a GIS and a
planner read.

In: :func:`open_dem` opens a GeoTIFF (its pixel size, transform, CRS and nodata from the file,
see :mod:`traversability.raster`) or a PNG / TIFF / ``.npy`` heightmap with a given resolution,
and returns a *source* on the model's grid: ``shape``, ``resolution`` (the model's m/px),
``georeference`` (:class:`~traversability.raster.Georeference` of the model's grid), ``name``
and ``read(r0, r1, c0, c1)`` (float32 metres, NaN on holes), what
:func:`traversability.travmap.tiled_traversability` reads tile by tile. A GeoTIFF already at
the model's resolution is read window by window (memory does not grow with it); one that must
be resampled, and the other formats, are held in memory once, on the model's grid.

Out, written window by window as tiles arrive (:class:`MapOutputs`): a float32 GeoTIFF with one
band per heading plus the orientation-free minimum (nodata NaN, the DEM's CRS, the model
grid's transform, band descriptions naming the headings); a ROS map_server / nav2 costmap
(PGM + YAML); the ``.npy`` arrays; and previews for the PNG figures (at most
:data:`PREVIEW_PIXELS` on a side). :func:`write_path_geojson` writes a planned path.

All files are written atomically (:func:`traversability.io.atomic_path`).
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
from pathlib import Path

import numpy as np

from . import raster
from .errors import InputError
from .io import atomic_path

log = logging.getLogger(__name__)

# the figures' longest side: a 60 m map at 2 cm/px is drawn every 10 cm; the figure's axes are
# about 450 px, and drawing from 1,000 px took 0.1 s more per figure for nothing seen
PREVIEW_PIXELS = 700
# ROS map_server "scale" mode: occupancy = (255 - value) / 255 = 1 - probability; above
# OCCUPIED the cell is lethal, below FREE it is free, costs in between scale linearly
COSTMAP_OCCUPIED = 0.5  # probability below 0.5: the classifier says it fails, as planning's min_probability
COSTMAP_FREE = 0.1  # probability above 0.9: free
COSTMAP_UNKNOWN = 0  # PGM value of pixels without a probability (holes, map edge): lethal, nothing known
# GDAL's block cache while reading a DEM and writing the GeoTIFF: its default, 5 % of the RAM,
# would fill with the output's dirty blocks and grow with the map
GDAL_CACHE_MB = 64


def capped_gdal_cache():
    """A rasterio environment whose GDAL block cache holds :data:`GDAL_CACHE_MB`."""
    import rasterio

    # in bytes: rasterio hands an integer to GDALSetCacheMax64, so 64 would mean 64 bytes
    return rasterio.Env(GDAL_CACHEMAX=GDAL_CACHE_MB * 2**20)


# -- in ----------------------------------------------------------------------------------


class ArraySource:
    """A map held in memory on the model's grid (see the module docstring)."""

    def __init__(self, heights: np.ndarray, resolution: float, georeference: raster.Georeference, name: str):
        self.heights = np.asarray(heights, dtype=np.float32)
        self.shape = self.heights.shape
        self.resolution = float(resolution)
        self.georeference = georeference
        self.name = name

    def read(self, r0: int, r1: int, c0: int, c1: int) -> np.ndarray:
        return self.heights[r0:r1, c0:c1]

    def close(self) -> None:
        pass


class GeoTiffSource:
    """A GeoTIFF at the model's resolution, read window by window through rasterio. GDAL's
    block cache is capped (:func:`capped_gdal_cache`) so that it does not grow with the map."""

    def __init__(self, dataset, georeference: raster.Georeference, resolution: float, name: str):
        self._env = capped_gdal_cache()
        self._env.__enter__()
        self.dataset = dataset
        self.shape = (dataset.height, dataset.width)
        self.resolution = float(resolution)
        self.georeference = georeference
        self.name = name

    def read(self, r0: int, r1: int, c0: int, c1: int) -> np.ndarray:
        from rasterio.windows import Window

        return raster.read_band(self.dataset, Window(c0, r0, c1 - c0, r1 - r0))

    def close(self) -> None:
        self.dataset.close()
        self._env.__exit__(None, None, None)


def open_dem(path, model_resolution: float, resolution: float | None = None, height_scale: float = 1.0):
    """The heightmap file ``path`` as a source on the model's grid (``model_resolution`` m/px).

    A GeoTIFF with a georeference: its pixel size, transform, CRS and nodata come from the
    file (``resolution`` and ``height_scale`` are not used: its values are metres). Any other
    file (PNG, TIFF without georeference, ``.npy``: see
    :func:`traversability.terrain.load_heightmap_file`) needs ``resolution`` (m/px) and gets
    the pixel georeference (x = column, y = row of the file's pixels). A pixel size other than
    the model's is resampled (:func:`traversability.raster.resample_heights`). InputErrors name
    the file."""
    path = Path(path)
    name = str(path)
    if raster.is_geotiff(path):
        dataset = raster.open_geotiff(path)
        try:
            georeference = raster.check_georeference(dataset, path)
            factors = raster.resampling_factors(georeference, model_resolution, path)
            if resolution is not None and abs(georeference.pixel_size[0] - resolution) > raster.SAME_PIXEL * resolution:
                log.warning(
                    "%s: --resolution %g ignored: the file's georeference gives %g x %g m pixels",
                    name,
                    resolution,
                    *georeference.pixel_size,
                )
            if factors == (1.0, 1.0):
                return GeoTiffSource(dataset, georeference, model_resolution, name)
            heights = raster.read_band(dataset)
        except BaseException:
            dataset.close()
            raise
        dataset.close()
    else:
        from .terrain import load_heightmap_file

        if resolution is None:
            raise InputError(
                f"{path}: no georeference (not a GeoTIFF with a CRS or transform); give --resolution in m/px"
            )
        heights = load_heightmap_file(path, height_scale)
        georeference = raster.pixel_georeference(resolution)
        factors = raster.resampling_factors(georeference, model_resolution, path)
    if factors != (1.0, 1.0):
        size_x, size_y = (s * georeference.unit for s in georeference.pixel_size)
        log.info(
            "%s: resampling %dx%d px of %g x %g m to the model's %g m/px (%s)",
            name,
            *heights.shape,
            size_x,
            size_y,
            model_resolution,
            "area-averaging" if max(factors) < 1 else "bilinear" if min(factors) > 1 else "mixed",
        )
        heights = raster.resample_heights(heights, *factors)
        georeference = georeference.scaled(*factors)
    return ArraySource(heights, model_resolution, georeference, name)


# -- out ---------------------------------------------------------------------------------


def heading_names(yaws) -> list[str]:
    """Band descriptions of the headings: ``heading 1: 90 deg counter-clockwise from east``."""
    return [f"heading {k}: {np.degrees(yaw):g} deg counter-clockwise from east" for k, yaw in enumerate(yaws)]


class _RawArray:
    """A C-order float32 ``.npy`` file of ``shape`` written block by block with positional
    writes (no memory map: its dirty pages would count in the resident memory until the end)."""

    def __init__(self, path: Path, shape, stack: contextlib.ExitStack):
        self.shape = tuple(int(n) for n in shape)
        tmp = stack.enter_context(atomic_path(path))
        self.stream = stack.enter_context(open(tmp, "wb"))
        np.lib.format.write_array_header_1_0(
            self.stream,
            {"descr": np.lib.format.dtype_to_descr(np.dtype("<f4")), "fortran_order": False, "shape": self.shape},
        )
        self.offset = self.stream.tell()
        self.stream.truncate(self.offset + 4 * math.prod(self.shape))

    def write(self, window, block: np.ndarray) -> None:
        """``block`` (..., r1 - r0, c1 - c0) into rows r0..r1 and columns c0..c1 of the last two axes."""
        r0, r1, c0, c1 = window
        rows, cols = self.shape[-2:]
        block = np.ascontiguousarray(block, dtype="<f4").reshape(-1, r1 - r0, c1 - c0)
        fd = self.stream.fileno()
        for k in range(block.shape[0]):
            for r in range(r1 - r0):
                os.pwrite(fd, block[k, r].tobytes(), self.offset + 4 * ((k * rows + r0 + r) * cols + c0))


class _Costmap:
    """The ROS map_server / nav2 map: a binary PGM (P5) written row by row, and its YAML."""

    def __init__(self, path: Path, shape, stack: contextlib.ExitStack):
        self.rows, self.cols = shape
        tmp = stack.enter_context(atomic_path(path))
        self.stream = stack.enter_context(open(tmp, "wb"))
        self.stream.write(f"P5\n{self.cols} {self.rows}\n255\n".encode())
        self.offset = self.stream.tell()
        self.stream.truncate(self.offset + self.rows * self.cols)

    def write(self, window, minimum: np.ndarray) -> None:
        r0, r1, c0, c1 = window
        value = np.where(np.isfinite(minimum), np.rint(255 * np.clip(minimum, 0, 1)), COSTMAP_UNKNOWN).astype(np.uint8)
        fd = self.stream.fileno()
        for r in range(r1 - r0):
            os.pwrite(fd, value[r].tobytes(), self.offset + (r0 + r) * self.cols + c0)


def costmap_yaml(image: str, resolution: float, origin) -> dict:
    """The map_server YAML of a costmap image: ``origin`` (x, y) of its lower-left corner."""
    return {
        "image": image,
        "mode": "scale",
        "resolution": float(resolution),
        "origin": [float(origin[0]), float(origin[1]), 0.0],
        "negate": 0,
        "occupied_thresh": COSTMAP_OCCUPIED,
        "free_thresh": COSTMAP_FREE,
    }


def map_origin(source) -> tuple[float, float]:
    """The lower-left corner of ``source``'s grid in the map frame of its costmap: the CRS
    coordinates (metres) of a georeferenced DEM; for a file without a georeference the
    project's world frame (:mod:`traversability.frames`: origin at the map centre, x east, y north)."""
    rows, cols = source.shape
    if source.georeference.georeferenced:
        return source.georeference.lower_left(rows)
    return -cols * source.resolution / 2, -rows * source.resolution / 2


class MapOutputs:
    """The files of ``trav predict`` in ``out``, filled tile by tile through :meth:`write`
    (the ``on_tile`` of :func:`~traversability.travmap.tiled_traversability`); use in a
    ``with`` block: the files take their names when it ends without an error.

    * ``traversability.tif``: float32, band k+1 heading k, the last band the minimum; nodata NaN;
    * ``costmap.pgm`` + ``costmap.yaml``: ROS map_server / nav2, cost from the minimum;
    * ``probability.npy`` (headings, rows, cols) and ``minimum.npy`` (rows, cols);
    * previews (``preview_heights``, ``preview_probability``, ``preview_minimum``) one pixel in
      ``preview_step`` each way, for the figures, and ``grid_probability`` (headings, grid rows,
      grid cols) at the ``grid`` pixels given (the planner's graph), when asked for."""

    def __init__(self, out, source, yaws, free_headings: int | None = None, grid=None):
        self.out = Path(out)
        self.source = source
        self.yaws = np.asarray(yaws)
        rows, cols = source.shape
        self.shape = (rows, cols)
        self.paths = [self.out / n for n in ("traversability.tif", "costmap.pgm", "costmap.yaml")]
        self.paths += [self.out / "probability.npy", self.out / "minimum.npy"]
        free = free_headings or len(self.yaws)
        self.bands = heading_names(self.yaws) + [f"minimum over {free} headings (orientation-free)"]
        self.preview_step = max(1, math.ceil(max(rows, cols) / PREVIEW_PIXELS))
        preview = (math.ceil(rows / self.preview_step), math.ceil(cols / self.preview_step))
        self.preview_heights = np.full(preview, np.nan, np.float32)
        self.preview_probability = np.full((len(self.yaws), *preview), np.nan, np.float32)
        self.preview_minimum = np.full(preview, np.nan, np.float32)
        self.grid = grid
        if grid is not None:
            self.grid_probability = np.full((len(self.yaws), len(grid[0]), len(grid[1])), np.nan, np.float32)
        self._stack = contextlib.ExitStack()

    def __enter__(self):
        import rasterio

        self.out.mkdir(parents=True, exist_ok=True)
        stack = self._stack.__enter__()
        try:
            rows, cols = self.shape
            stack.enter_context(capped_gdal_cache())
            tmp = stack.enter_context(atomic_path(self.paths[0]))
            georeference = self.source.georeference
            self.geotiff = stack.enter_context(
                rasterio.open(
                    tmp,
                    "w",
                    driver="GTiff",
                    width=cols,
                    height=rows,
                    count=len(self.bands),
                    dtype="float32",
                    nodata=float("nan"),
                    crs=georeference.crs,
                    transform=rasterio.Affine(*georeference.transform),
                    tiled=True,
                    blockxsize=256,
                    blockysize=256,
                    compress="deflate",
                    BIGTIFF="IF_SAFER",
                )
            )
            for band, description in enumerate(self.bands, 1):
                self.geotiff.set_band_description(band, description)
            self.costmap = _Costmap(self.paths[1], self.shape, stack)
            self.probability = _RawArray(self.paths[3], (len(self.yaws), rows, cols), stack)
            self.minimum = _RawArray(self.paths[4], (rows, cols), stack)
        except BaseException:
            self._stack.__exit__(None, None, None)
            raise
        return self

    def write(self, window, probability: np.ndarray, minimum: np.ndarray, heights: np.ndarray) -> None:
        from rasterio.windows import Window

        r0, r1, c0, c1 = window
        where = Window(c0, r0, c1 - c0, r1 - r0)
        self.geotiff.write(probability, indexes=list(range(1, len(self.yaws) + 1)), window=where)
        self.geotiff.write(minimum, indexes=len(self.bands), window=where)
        self.costmap.write(window, minimum)
        self.probability.write(window, probability)
        self.minimum.write(window, minimum)
        step = self.preview_step
        first_r, first_c = -r0 % step, -c0 % step  # the tile's first rows / columns on the preview grid
        target = (slice((r0 + first_r) // step, None), slice((c0 + first_c) // step, None))
        pick = (slice(first_r, None, step), slice(first_c, None, step))
        part = heights[pick]
        target = (
            slice(target[0].start, target[0].start + part.shape[0]),
            slice(target[1].start, target[1].start + part.shape[1]),
        )
        self.preview_heights[target] = part
        self.preview_probability[(slice(None), *target)] = probability[(slice(None), *pick)]
        self.preview_minimum[target] = minimum[pick]
        if self.grid is not None:
            rows, cols = self.grid
            i = np.flatnonzero((rows >= r0) & (rows < r1))
            j = np.flatnonzero((cols >= c0) & (cols < c1))
            self.grid_probability[np.ix_(np.arange(len(self.yaws)), i, j)] = probability[
                np.ix_(np.arange(len(self.yaws)), rows[i] - r0, cols[j] - c0)
            ]

    def __exit__(self, *exc):
        if exc[0] is None:
            rows, _ = self.shape
            origin = map_origin(self.source)
            yaml_text = json.dumps(costmap_yaml(self.paths[1].name, self.source.resolution, origin), indent=2)
            # JSON is YAML: map_server's loader reads it, and no float is rounded by a YAML emitter
            with atomic_path(self.paths[2]) as tmp, open(tmp, "w") as stream:
                stream.write(yaml_text + "\n")
        return self._stack.__exit__(*exc)


def epsg_of(crs_wkt: str | None) -> int | None:
    """The EPSG code of a CRS given as WKT, None when it has none (or no CRS)."""
    if crs_wkt is None:
        return None
    from rasterio.crs import CRS

    return CRS.from_wkt(crs_wkt).to_epsg()


def figure_crs(georeference, shape) -> tuple | None:
    """(offset, name) for :func:`traversability.plots.crs_axes` of a map of ``shape`` px on a
    north-up metric ``georeference``: the CRS coordinates of its centre (the world frame's
    origin) and the CRS's name (``EPSG:32632``); None for a map without a georeference, whose
    figures keep the world frame (metres from the map centre)."""
    if georeference is None or not georeference.georeferenced:
        return None
    rows, cols = shape
    x, y = georeference.pixel_to_crs(rows / 2 - 0.5, cols / 2 - 0.5)
    epsg = epsg_of(georeference.crs)
    return (float(x), float(y)), f"EPSG:{epsg}" if epsg else "CRS"


def write_path_geojson(path, coordinates, properties: dict, georeference: raster.Georeference) -> None:
    """A GeoJSON FeatureCollection of one LineString of ``coordinates`` ((N, 2) in the DEM's
    CRS units, or file pixels x = column, y = row without a georeference) with ``properties``.
    The CRS is named by a ``crs`` member (GeoJSON 2008's, which GDAL and QGIS read; RFC 7946
    dropped it and assumes WGS 84) when it has an EPSG code, and described in ``crs_note``."""
    epsg = epsg_of(georeference.crs)
    if epsg is not None:
        note = f"coordinates in EPSG:{epsg} (metres), not WGS 84"
    elif georeference.georeferenced:
        note = "coordinates in the DEM's CRS (see the DEM's georeference), not WGS 84"
    else:
        note = "coordinates in pixels of the heightmap file: x = column, y = row of pixel centres"
    feature = {
        "type": "Feature",
        "geometry": {"type": "LineString", "coordinates": [[float(x), float(y)] for x, y in coordinates]},
        "properties": {**properties, "crs_note": note},
    }
    collection = {"type": "FeatureCollection", "features": [feature]}
    if epsg is not None:
        collection["crs"] = {"type": "name", "properties": {"name": f"urn:ogc:def:crs:EPSG::{epsg}"}}
    with atomic_path(path) as tmp, open(tmp, "w") as stream:
        json.dump(collection, stream, indent=2)
        stream.write("\n")
