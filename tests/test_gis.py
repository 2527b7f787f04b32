"""Real terrain in and out: GeoTIFF DEMs written here with rasterio (a UTM CRS, a nodata hole, a
pixel size unlike the model's), their georeference carried to every output, holes, refusals,
tiled prediction equal to the untiled one, the ROS costmap and the planned path's GeoJSON."""

import json

import cv2
import numpy as np
import pandas as pd
import pytest
import rasterio
import torch
import yaml
from conftest import SMALL_META
from rasterio.transform import from_origin

from traversability import frames, raster, spawn, terrain
from traversability.cli import main
from traversability.errors import InputError
from traversability.gis import ArraySource, open_dem
from traversability.io import load_holes, save_heightmap
from traversability.krock import GaitSpec, RobotSpec
from traversability.models import build_model
from traversability.patches import PatchGeometry
from traversability.simulation import simulate_runs
from traversability.travmap import (
    fill_pixels,
    heading_yaws,
    patch_corners,
    tiled_traversability,
    traversability_map,
)

RES = 0.02
GEOMETRY = PatchGeometry.from_dict(SMALL_META["patch"])  # 40 px: the small model of conftest
META = SMALL_META
EPSG = 32632  # WGS 84 / UTM zone 32N
WEST, NORTH = 500_123.0, 5_200_456.0  # the DEMs' north-west corner in it
NODATA = -9999.0


@pytest.fixture(scope="module")
def model():
    torch.manual_seed(0)
    return build_model(META["architecture"], META["task"], GEOMETRY.size).eval()


def write_dem(path, heights, pixel, crs=f"EPSG:{EPSG}", transform=None, nodata=NODATA):
    """A float32 GeoTIFF of ``heights`` (NaN written as ``nodata``) with ``pixel`` m square pixels."""
    data = np.where(np.isfinite(heights), heights, nodata).astype(np.float32)
    transform = transform or from_origin(WEST, NORTH, pixel, pixel)
    profile = dict(driver="GTiff", width=data.shape[1], height=data.shape[0], count=1, dtype="float32")
    with rasterio.open(path, "w", **profile, crs=crs, transform=transform, nodata=nodata) as dataset:
        dataset.write(data, 1)
    return path


def usgs(shape) -> np.ndarray:
    """A piece of the matplotlib sample DEM scaled to 0.3 m of relief: real terrain, smooth at this size."""
    dem = terrain.usgs_dem()[100:160, 100:160]
    resized = cv2.resize(dem, (shape[1], shape[0]), interpolation=cv2.INTER_CUBIC)
    return ((resized - resized.min()) / (resized.max() - resized.min()) * 0.3).astype(np.float32)


def test_a_geotiff_at_another_pixel_size_is_resampled_with_its_georeference_and_holes(tmp_path):
    heights = usgs((60, 80))  # 5 cm pixels: 3 x 4 m
    heights[20:24, 30:33] = np.nan  # a hole of 4 x 3 pixels
    source = open_dem(write_dem(tmp_path / "dem.tif", heights, 0.05), RES)
    assert source.shape == (150, 200) and source.resolution == RES  # 2.5 output pixels per input pixel
    a, b, c, d, e, f = source.georeference.transform
    assert (a, b, c, d, e, f) == pytest.approx((RES, 0, WEST, 0, -RES, NORTH))
    assert rasterio.crs.CRS.from_wkt(source.georeference.crs).to_epsg() == EPSG
    resampled = source.read(0, 150, 0, 200)
    # holes stay holes and grow by at most the bilinear stencil: input rows 20..23 are y in
    # [1.0, 1.2) m from the north edge, i.e. output rows 50..59, plus one row either side at most
    hole_rows, hole_cols = np.nonzero(np.isnan(resampled))
    assert {50, 59} <= set(hole_rows) and hole_rows.min() >= 49 and hole_rows.max() <= 60
    assert {75, 82} <= set(hole_cols) and hole_cols.min() >= 74 and hole_cols.max() <= 83
    # elsewhere the heights are the bilinear interpolation of the input at the output centres
    x, y = source.georeference.pixel_to_crs(100, 30)  # a valid pixel away from the hole
    col, row = (x - WEST) / 0.05 - 0.5, (NORTH - y) / 0.05 - 0.5
    expected = cv2.getRectSubPix(np.nan_to_num(heights), (1, 1), (float(col), float(row)))[0, 0]
    assert resampled[100, 30] == pytest.approx(expected, abs=1e-4)


def test_coarsening_averages_areas_and_keeps_holes_holes():
    heights = np.arange(36, dtype=np.float32).reshape(6, 6)
    heights[0, 0] = np.nan
    out = raster.resample_heights(heights, 0.5, 0.5)
    assert out.shape == (3, 3) and np.isnan(out[0, 0]) and np.isfinite(out).sum() == 8
    assert out[1, 2] == pytest.approx(heights[2:4, 4:6].mean())


def test_a_geographic_crs_is_refused_with_the_command_to_reproject(tmp_path):
    path = write_dem(
        tmp_path / "wgs84.tif", usgs((50, 50)), 1e-5, crs="EPSG:4326", transform=from_origin(9.0, 46.9, 1e-5, 1e-5)
    )
    with pytest.raises(InputError) as error:
        open_dem(path, RES)
    message = str(error.value)
    assert str(path) in message and "geographic CRS" in message and "\n" not in message
    assert "gdalwarp -t_srs EPSG:32632" in message  # 9 degrees east, 46.9 north: UTM zone 32N


def test_a_rotated_transform_is_refused(tmp_path):
    rotated = rasterio.Affine(RES * 0.8, RES * 0.6, WEST, RES * 0.6, -RES * 0.8, NORTH)
    path = write_dem(tmp_path / "rotated.tif", usgs((50, 50)), RES, transform=rotated)
    with pytest.raises(InputError, match="rotated, sheared or not north-up") as error:
        open_dem(path, RES)
    assert str(path) in str(error.value)


def test_a_pixel_size_more_than_ten_times_the_models_is_refused(tmp_path):
    with pytest.raises(InputError, match=r"at most 10x either way"):
        open_dem(write_dem(tmp_path / "coarse.tif", usgs((50, 50)), 0.25), RES)


def poses_near_hole(shape, hole, yaw, margin):
    """Grid-free, geometric truth: for every pixel, True when its patch square grown by
    ``margin`` px overlaps the hole's pixel squares (rows r0..r1, cols c0..c1 inclusive)."""
    d_row, d_col = patch_corners(GEOMETRY, yaw)
    r0, r1, c0, c1 = hole
    rr, cc = np.mgrid[0 : shape[0], 0 : shape[1]].astype(float)
    # separating axes of two convex polygons: the patch's two edge directions and the hole's axes
    corners = np.stack(
        [d_row, d_col], axis=1
    )  # (4, 2) offsets (row, col), order: back-right, back-left, front-right, front-left
    hole_corners = np.array([[r0 - 0.5, c0 - 0.5], [r0 - 0.5, c1 + 0.5], [r1 + 0.5, c0 - 0.5], [r1 + 0.5, c1 + 0.5]])
    axes = [np.array([1.0, 0.0]), np.array([0.0, 1.0]), corners[2] - corners[0], corners[1] - corners[0]]
    overlap = np.ones(shape, dtype=bool)
    for axis in axes:
        axis = axis / np.linalg.norm(axis)
        patch = (rr[..., None] + corners[:, 0]) * axis[0] + (cc[..., None] + corners[:, 1]) * axis[1]
        holes = hole_corners @ axis
        overlap &= (patch.min(-1) - margin <= holes.max()) & (patch.max(-1) + margin >= holes.min())
    return overlap


@pytest.mark.parametrize("tile", [37, 64])
def test_tiled_equals_untiled_exactly_on_odd_sizes_over_several_tiles(model, tile):
    shape = (131, 157)  # odd sizes, several tiles
    heights = usgs(shape)
    stride = 3
    untiled = traversability_map(model, META, heights, RES, headings=3, stride=stride)
    expected = fill_pixels(untiled, GEOMETRY, shape)
    got = np.full_like(expected, -1.0)
    minimum = np.full(shape, -1.0, dtype=np.float32)

    def keep(window, probability, low, _heights):
        r0, r1, c0, c1 = window
        got[:, r0:r1, c0:c1], minimum[r0:r1, c0:c1] = probability, low

    summary = tiled_traversability(
        model, META, ArraySource(heights, RES, None, "map"), 3, stride, tile=tile, on_tile=keep
    )
    assert summary["tiles"] > 4
    np.testing.assert_array_equal(got, expected)  # bit for bit, NaN where no patch fits
    np.testing.assert_array_equal(minimum, expected.min(axis=0))
    assert summary["patches"] == int(np.isfinite(untiled["probability"]).sum())


def test_nan_exactly_where_patches_touch_a_hole(model):
    """At every evaluated pose (stride 2: the pixels of the grid hold their own pose's value),
    NaN when its patch overlaps the hole, and the value without the hole when its patch stays
    clear of it. The patch is read bilinearly at its pixel centres, half a pixel inside its
    square, each sample weighing the 4 pixels around it: a patch whose square merely grazes the
    hole may read none of it, one a pixel clear of it reads none; the geometric truth has that
    band of a pixel and a half."""
    shape, stride, tile = (131, 157), 2, 40
    heights = usgs(shape)
    holed = heights.copy()
    hole = (60, 66, 70, 74)  # rows 60..66, columns 70..74
    holed[hole[0] : hole[1] + 1, hole[2] : hole[3] + 1] = np.nan
    answers = {}
    for name, values in (("holed", holed), ("clean", heights)):
        answer = answers[name] = np.full((3, *shape), -1.0, dtype=np.float32)

        def keep(window, probability, low, _heights, answer=answer):
            r0, r1, c0, c1 = window
            answer[:, r0:r1, c0:c1] = probability

        summary = tiled_traversability(
            model, META, ArraySource(values, RES, None, name), 3, stride, tile=tile, on_tile=keep
        )
        if name == "holed":
            assert summary["holes"] == 7 * 5 and summary["hole_patches"] > 0
    grid = (slice(stride // 2, None, stride), slice(stride // 2, None, stride))
    for k, yaw in enumerate(heading_yaws(3)):
        surely = poses_near_hole(shape, hole, yaw, margin=-1.5)[grid]
        never = ~poses_near_hole(shape, hole, yaw, margin=1.01)[grid]
        holed_k, clean_k = answers["holed"][k][grid], answers["clean"][k][grid]
        fits = np.isfinite(clean_k)
        assert (surely & fits).sum() > 50 and (never & fits).sum() > 50, k
        assert np.isnan(holed_k[surely]).all()
        np.testing.assert_array_equal(holed_k[never & fits], clean_k[never & fits])


def test_predict_on_a_geotiff_writes_a_georeferenced_geotiff_a_costmap_and_the_arrays(untrained_model, tmp_path):
    heights = usgs((60, 64))  # 5 cm pixels -> 150 x 160 at the model's 2 cm
    heights[30:33, 10:12] = np.nan
    dem = write_dem(tmp_path / "dem.tif", heights, 0.05)
    out = tmp_path / "out"
    assert (
        main(
            [
                "predict",
                str(untrained_model),
                str(dem),
                "--stride",
                "2",
                "--headings",
                "4",
                "--tile",
                "64",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    probability = np.load(out / "probability.npy")
    assert probability.shape == (4, 150, 160)
    with rasterio.open(out / "traversability.tif") as geotiff:
        assert geotiff.count == 5 and geotiff.dtypes[0] == "float32" and np.isnan(geotiff.nodata)
        assert geotiff.crs.to_epsg() == EPSG
        assert tuple(geotiff.transform)[:6] == pytest.approx((RES, 0, WEST, 0, -RES, NORTH))
        assert geotiff.descriptions[1].startswith("heading 1: 90 deg") and "minimum" in geotiff.descriptions[4]
        bands = geotiff.read()
    np.testing.assert_array_equal(bands[:4], probability)
    np.testing.assert_array_equal(bands[4], np.load(out / "minimum.npy"))
    assert np.isnan(bands[4][75, 27])  # on the hole (input rows 30..32 -> 75..82, cols 10..11 -> 25..29)

    meta = yaml.safe_load((out / "costmap.yaml").read_text())
    assert meta["resolution"] == pytest.approx(RES) and meta["mode"] == "scale" and meta["negate"] == 0
    assert meta["origin"] == pytest.approx([WEST, NORTH - 150 * RES, 0.0])  # the lower-left corner
    image = cv2.imread(str(out / meta["image"]), cv2.IMREAD_UNCHANGED)
    assert image.shape == (150, 160) and image.dtype == np.uint8
    minimum = np.load(out / "minimum.npy")
    finite = np.isfinite(minimum)
    np.testing.assert_array_equal(image[finite], np.rint(255 * minimum[finite]).astype(np.uint8))
    assert (image[~finite] == 0).all()  # nothing known: lethal


def test_plan_writes_a_geojson_path_from_start_to_goal_in_crs_units(untrained_model, tmp_path):
    dem = write_dem(tmp_path / "flat.tif", np.zeros((150, 150), np.float32), RES)
    start, goal = (WEST + 0.9, NORTH - 1.0), (WEST + 2.1, NORTH - 2.0)
    out = tmp_path / "plan"
    arguments = ["plan", str(untrained_model), str(dem), "--start", *map(str, start), "--goal", *map(str, goal)]
    status = main([*arguments, "--min-probability", "0", "--stride", "5", "--out", str(out)])
    assert status == 0
    collection = json.loads((out / "path.geojson").read_text())
    assert collection["crs"]["properties"]["name"] == f"urn:ogc:def:crs:EPSG::{EPSG}"
    feature = collection["features"][0]
    coordinates = np.array(feature["geometry"]["coordinates"])
    assert feature["geometry"]["type"] == "LineString" and len(coordinates) >= 3
    np.testing.assert_allclose(coordinates[0], start)
    np.testing.assert_allclose(coordinates[-1], goal)
    # every vertex lies on the map, and the length is the polyline's
    assert (coordinates[:, 0] >= WEST).all() and (coordinates[:, 0] <= WEST + 3).all()
    assert (coordinates[:, 1] <= NORTH).all() and (coordinates[:, 1] >= NORTH - 3).all()
    length = np.hypot(*np.diff(coordinates, axis=0).T).sum()
    assert feature["properties"]["length_m"] == pytest.approx(length)
    assert length >= np.hypot(1.2, 1.0) - 1e-9
    assert 0 <= feature["properties"]["lowest_step_probability"] <= 1
    assert cv2.imread(str(out / "path.png")) is not None


# -- a GeoTIFF as a training map: holes filled low, no spawn near one, runs end at one --------


def test_a_file_map_from_a_geotiff_keeps_its_georeference_and_fills_its_holes_low(tmp_path):
    heights = usgs((60, 60))  # 5 cm pixels: a 3 x 3 m map
    heights[10:14, 40:44] = np.nan
    spec = {"kind": "file", "path": str(write_dem(tmp_path / "dem.tif", heights, 0.05)), "height": 1.0}
    filled, resolution, holes, georeference = terrain.make_map({**spec, "resolution": RES}, 0)
    assert filled.shape == (150, 150) and resolution == RES and np.isfinite(filled).all()
    assert georeference.transform == pytest.approx((RES, 0, WEST, 0, -RES, NORTH))
    assert holes[25:35, 100:110].all() and not holes[:20].any() and 100 <= holes.sum() <= 14 * 14
    assert filled[holes].max() == pytest.approx(filled[~holes].min() - terrain.HOLE_DEPTH)
    assert terrain.generate_map({**spec, "resolution": RES}, 0)[0] == pytest.approx(filled)
    # the map archive keeps both for the stages after it (spawns, simulate, texture, report)
    save_heightmap(tmp_path / "map.npz", filled, resolution, holes, georeference)
    np.testing.assert_array_equal(load_holes(tmp_path / "map.npz"), holes)
    assert raster.load_georeference(tmp_path / "map.npz") == georeference
    save_heightmap(tmp_path / "plain.npz", filled, resolution)
    assert load_holes(tmp_path / "plain.npz") is None and raster.load_georeference(tmp_path / "plain.npz") is None


def test_no_spawn_lands_near_a_hole_and_a_map_without_holes_spawns_as_before():
    shape = (250, 250)  # 5 x 5 m
    holes = np.zeros(shape, dtype=bool)
    holes[100:150, :125] = True  # the west half of a 1 m strip across the middle
    before = spawn.random_spawns(shape, RES, 40, 0.3, seed=3)
    assert before.equals(spawn.random_spawns(shape, RES, 40, 0.3, seed=3, holes=np.zeros(shape, bool)))
    for strategy in ("random", "flat"):
        poses = spawn.make_spawns(strategy, np.zeros(shape, np.float32), RES, 40, 0.3, seed=3, holes=holes)
        assert len(poses) == 40, strategy
        hole_rows, hole_cols = np.nonzero(holes)
        hx, hy = frames.pixel_to_world(hole_rows, hole_cols, shape, RES)
        distance = np.hypot(poses["x"].to_numpy()[:, None] - hx, poses["y"].to_numpy()[:, None] - hy).min(axis=1)
        assert distance.min() > spawn.HOLE_CLEARANCE - RES, strategy


def test_a_run_that_reaches_a_hole_ends_there_with_its_reason():
    shape = (150, 200)  # 3 x 4 m, flat
    holes = np.zeros(shape, dtype=bool)
    x, _ = frames.pixel_to_world(0, np.arange(shape[1]), shape, RES)
    holes[:, (x >= 0.3) & (x <= 0.9)] = True  # a trench 0.6 m wide across the way, 0.6 m ahead
    heights = terrain.fill_holes(np.zeros(shape, np.float32), holes)
    spawns = pd.DataFrame({"x": [-0.3], "y": [0.0], "yaw": [0.0]})
    poses, runs = simulate_runs(heights, RES, RobotSpec(), GaitSpec(), spawns, 6.0, holes=holes)
    assert runs["status"].tolist() == ["ok"] and runs["reason"].tolist() == [terrain.REACHED_HOLE]
    assert runs["duration"].iloc[0] < 6.0
    last = poses.iloc[-1]
    assert 0.3 - terrain.HOLE_REACH - 2 * RES <= last["x"] <= 0.3  # stopped at the edge, not in the trench
    _, free = simulate_runs(heights, RES, RobotSpec(), GaitSpec(), spawns, 6.0)  # the same walk, holes unknown
    assert free["reason"].iloc[0] != terrain.REACHED_HOLE


def test_the_figures_of_a_georeferenced_map_carry_its_crs_coordinates():
    from traversability import plots
    from traversability.gis import figure_crs

    shape = (150, 200)
    georeference = raster.Georeference((RES, 0.0, WEST, 0.0, -RES, NORTH), rasterio.crs.CRS.from_epsg(EPSG).to_wkt())
    offset, name = figure_crs(georeference, shape)
    assert name == f"EPSG:{EPSG}" and offset == pytest.approx((WEST + 2.0, NORTH - 1.5))  # the map centre
    assert figure_crs(raster.pixel_georeference(RES), shape) is None
    rows, cols = np.arange(2, 150, 5), np.arange(2, 200, 5)
    result = {
        "probability": np.full((4, len(rows), len(cols)), 0.7, np.float32),
        "rows": rows,
        "cols": cols,
        "yaws": heading_yaws(4),
        "resolution": RES,
        "stride": 5,
    }
    figure = plots.travmap_figure(np.zeros(shape, np.float32), RES, result, "dem", (offset, name))
    ax = figure.axes[0]
    assert ax.get_xlabel() == f"easting (m, EPSG:{EPSG})" and ax.get_ylabel() == f"northing (m, EPSG:{EPSG})"
    figure.canvas.draw()
    eastings = [float(t.get_text()) for t in ax.get_xticklabels() if t.get_text()]
    # ticks on round CRS values inside the map's 4 m of easting, at the world positions they name
    assert len(eastings) >= 3 and all(WEST <= e <= WEST + 4 for e in eastings)
    np.testing.assert_allclose(ax.get_xticks(), np.array(eastings) - offset[0])
    plots.plt.close(figure)

    # trav plan draws over a preview of a large map (every n-th pixel): the grid stays where it is
    from traversability.planning import grid_extent, plan_path

    result["shape"] = np.asarray(shape)
    plan = plan_path(result, (-1.0, -0.5), (1.0, 0.5), shape=shape)
    figure = plots.path_figure(np.zeros((75, 100), np.float32), 2 * RES, result, plan, "dem", (offset, name))
    probability_image = figure.axes[0].get_images()[1]
    assert probability_image.get_extent() == pytest.approx(grid_extent(result, shape))
    plots.plt.close(figure)


def test_a_geotiff_at_the_models_pixel_size_is_read_window_by_window_with_its_holes(tmp_path):
    heights = usgs((90, 120))
    heights[30:35, 50:52] = np.nan
    source = open_dem(write_dem(tmp_path / "dem.tif", heights, RES), RES, resolution=0.05)  # --resolution ignored
    try:
        assert type(source).__name__ == "GeoTiffSource" and source.shape == (90, 120)
        window = source.read(25, 40, 45, 60)
        assert window.shape == (15, 15) and window.dtype == np.float32
        np.testing.assert_array_equal(np.isnan(window), np.isnan(heights[25:40, 45:60]))
        np.testing.assert_array_equal(window[~np.isnan(window)], heights[25:40, 45:60][~np.isnan(window)])
    finally:
        source.close()
