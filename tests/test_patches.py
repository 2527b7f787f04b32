import numpy as np
import pytest

from traversability import frames, terrain
from traversability.patches import Cropper, patch_geometry

RES = 0.02


@pytest.fixture
def geometry():
    return patch_geometry(0.71, 0.14, 0.70, RES)


def test_thesis_geometry_is_78_px(geometry):
    assert geometry.size == 78
    assert geometry.behind + geometry.ahead == pytest.approx(1.55)


def test_a_shifted_patch_keeps_its_size_and_sees_the_ground_further_ahead(geometry):
    shifted = patch_geometry(0.71, 0.14, 0.70, RES, shift=0.2)
    assert shifted.size == geometry.size
    assert (shifted.behind, shifted.ahead) == pytest.approx((0.51, 1.04))
    heights = terrain.wall((300, 300), RES, 0, height=0.3, distance=0.5, thickness=0.1, angle=0.3)
    row, col = frames.world_to_pixel(0.0, 0.0, heights.shape, RES)
    plain = Cropper(heights, RES, geometry).crop(row, col, 0.3)
    moved = Cropper(heights, RES, shifted).crop(row, col, 0.3)
    # the same ground, 10 px (0.2 m) further left: a column of the patch is a fixed distance along the heading
    np.testing.assert_array_equal(moved[:, : geometry.size - 10], plain[:, 10:])
    assert wall_columns(moved).min() == pytest.approx((0.51 + 0.5) / RES, abs=1)


def test_a_shift_that_leaves_the_sensor_outside_the_patch_is_refused():
    with pytest.raises(
        ValueError, match=r"shifted 0\.8 m forward leaves the pose sensor outside it .* between -0\.840 and 0\.710 m"
    ):
        patch_geometry(0.71, 0.14, 0.70, RES, shift=0.8)
    with pytest.raises(ValueError, match="outside it"):
        patch_geometry(0.71, 0.14, 0.70, RES, shift=-0.9)


def wall_columns(patch):
    return np.flatnonzero(patch.max(axis=0) > 0.1)


def wall_rows(patch):
    return np.flatnonzero(patch.max(axis=1) > 0.1)


def test_wall_east_of_robot_heading_east_is_ahead_at_the_right_distance(geometry):
    heights = terrain.wall((300, 300), RES, 0, height=0.3, distance=0.5, thickness=0.1, angle=0.0)
    row, col = frames.world_to_pixel(0.0, 0.0, heights.shape, RES)
    patch = Cropper(heights, RES, geometry).crop(row, col, 0.0)
    cols = wall_columns(patch)
    # wall face 0.5 m ahead of the sensor, which sits 0.71 m from the left edge
    assert cols.min() == pytest.approx((0.71 + 0.5) / RES, abs=1)
    assert len(cols) == pytest.approx(0.1 / RES, abs=1)
    assert len(wall_rows(patch)) == geometry.size  # spans the whole width


def test_heading_north_sees_the_north_wall_ahead_and_the_east_wall_on_its_right(geometry):
    north = terrain.wall((300, 300), RES, 0, height=0.3, distance=0.5, thickness=0.1, angle=np.pi / 2)
    east = terrain.wall((300, 300), RES, 0, height=0.3, distance=0.3, thickness=0.1, angle=0.0)
    row, col = frames.world_to_pixel(0.0, 0.0, north.shape, RES)
    patch = Cropper(north, RES, geometry).crop(row, col, np.pi / 2)
    assert wall_columns(patch).min() == pytest.approx((0.71 + 0.5) / RES, abs=1)
    side = Cropper(east, RES, geometry).crop(row, col, np.pi / 2)
    rows = wall_rows(side)
    assert rows.min() == pytest.approx(geometry.size / 2 + 0.3 / RES, abs=1)  # right = larger rows
    # the same wall behind: heading west puts the east wall behind the sensor
    behind = Cropper(east, RES, geometry).crop(row, col, np.pi)
    assert wall_columns(behind).max() < 0.71 / RES


def test_heights_are_relative_to_the_ground_under_the_robot(geometry):
    heights = np.full((200, 200), 2.5, dtype=np.float32)
    patches = Cropper(heights, RES, geometry).crop_many([100.0], [100.0], [0.3])
    assert patches.dtype == np.float16
    np.testing.assert_allclose(patches, 0.0)


def test_crop_many_matches_crop(geometry):
    heights = terrain.bumps((200, 200), RES, 1, height=0.2)
    cropper = Cropper(heights, RES, geometry)
    many = cropper.crop_many([90.0, 101.3], [95.0, 120.7], [0.0, 2.0], dtype=np.float32)
    np.testing.assert_allclose(many[1], cropper.crop(101.3, 120.7, 2.0), atol=1e-6)


def test_crop_run_writes_the_patch_of_every_parsed_pose(geometry, tmp_path):
    import pandas as pd

    from traversability.io import save_heightmap
    from traversability.patches import crop_run

    heights = terrain.bumps((200, 200), RES, 2, height=0.2)
    save_heightmap(tmp_path / "map.npz", heights, RES)
    poses = pd.DataFrame({"row": [90.0, 101.3, 60.5], "col": [95.0, 120.7, 70.2], "yaw": [0.0, 2.0, -1.0]})
    poses.to_parquet(tmp_path / "run.parquet")
    assert crop_run(tmp_path / "map.npz", tmp_path / "run.parquet", geometry, tmp_path / "run.npy") == 3
    written = np.load(tmp_path / "run.npy")
    assert written.dtype == np.float16 and written.shape == (3, geometry.size, geometry.size)
    expected = Cropper(heights, RES, geometry).crop(60.5, 70.2, -1.0)
    np.testing.assert_allclose(written[2], expected, atol=2e-3)


def test_a_map_smaller_than_a_patch_names_the_file(geometry):
    from traversability.errors import InputError

    with pytest.raises(InputError, match="maps/small.npz: heightmap of 50x60 px is smaller than one patch"):
        Cropper(np.zeros((50, 60), np.float32), RES, geometry, source="maps/small.npz")
