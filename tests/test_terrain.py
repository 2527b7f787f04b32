import cv2
import numpy as np
import pytest

from traversability import terrain
from traversability.errors import InputError

SPEC = {"size": 4.0, "resolution": 0.02, "params": {}}


@pytest.mark.parametrize(
    "kind",
    [
        "flat",
        "bumps",
        "bars",
        "rails",
        "steps",
        "slope",
        "ramp",
        "holes",
        "arc_rocks",
        "boulders",
        "wall",
        "step",
        "corridor",
        "dem",
    ],
)
def test_every_kind_is_deterministic_with_stated_size_and_height(kind):
    spec = {**SPEC, "kind": kind, "height": 0.2}
    first, res = terrain.generate_map(spec, seed=3)
    again, _ = terrain.generate_map(spec, seed=3)
    assert res == 0.02 and first.shape == (200, 200) and first.dtype == np.float32
    np.testing.assert_array_equal(first, again)
    if kind != "flat":
        span = float(first.max() - first.min())
        assert 0.15 <= span <= 0.2 + 0.06 + 1e-6, span  # arc_rocks adds rocks on top
    if kind in ("bumps", "bars", "steps"):
        other, _ = terrain.generate_map(spec, seed=4)
        assert not np.array_equal(first, other)


def test_holes_and_rails_go_down_bars_go_up():
    spec = {**SPEC, "height": 0.1}
    assert terrain.generate_map({**spec, "kind": "holes"}, 1)[0].max() == 0
    assert terrain.generate_map({**spec, "kind": "rails"}, 1)[0].min() == pytest.approx(-0.1)
    assert terrain.generate_map({**spec, "kind": "bars"}, 1)[0].min() == 0


def test_bar_width_is_what_params_say():
    # bars follow the zero-crossing lines of the noise; on a straight crossing the wall
    # is exactly as wide as asked
    field = np.tile(np.linspace(-1, 1, 201, dtype=np.float32), (50, 1))
    mask = terrain._line_mask(field, 0.02, width=0.2)
    assert mask[25].sum() * 0.02 == pytest.approx(0.2, abs=0.04)
    heights, _ = terrain.generate_map({**SPEC, "kind": "bars", "height": 0.2, "params": {"width": 0.2}}, 1)
    assert set(np.unique(heights)) == {0.0, np.float32(0.2)}


def test_corridor_widths_are_what_config_says():
    widths = (0.4, 0.8)
    heights = terrain.corridor((100, 300), 0.02, 0, height=0.3, widths=widths, wall_thickness=0.1)
    profile = heights[50] > 0
    edges = np.flatnonzero(np.diff(profile.astype(int)))
    # walls: [rise, fall] pairs; gaps between the 1st/2nd and 3rd/4th walls are the corridors
    falls, rises = edges[1::2], edges[2::2]
    gaps = [(rises[0] - falls[0]) * 0.02, (rises[2] - falls[2]) * 0.02]
    np.testing.assert_allclose(gaps, widths, atol=0.03)


def test_unknown_kind_and_params_fail_clearly():
    with pytest.raises(InputError, match="unknown map kind 'lava'"):
        terrain.generate_map({**SPEC, "kind": "lava", "height": 1}, 0, source="map x")
    with pytest.raises(InputError, match="unknown params \\['bogus'\\]"):
        terrain.generate_map({**SPEC, "kind": "bumps", "height": 1, "params": {"bogus": 1}}, 0)


@pytest.mark.parametrize(
    "suffix,dtype", [(".png", np.uint8), (".png", np.uint16), (".tif", np.uint16), (".npy", np.float32)]
)
def test_user_file_orientation_and_scale(tmp_path, suffix, dtype):
    image = np.zeros((60, 80), dtype=dtype)
    marker = np.iinfo(dtype).max if np.issubdtype(dtype, np.integer) else 0.5
    image[5, 70] = marker  # near the north-east corner
    path = tmp_path / f"map{suffix}"
    if suffix == ".npy":
        np.save(path, image)
    else:
        cv2.imwrite(str(path), image)
    heights = terrain.load_heightmap_file(path, height_scale=2.0)
    assert heights.shape == (60, 80)
    assert np.unravel_index(np.argmax(heights), heights.shape) == (5, 70)
    assert heights.max() == pytest.approx(0.5 if suffix == ".npy" else 2.0)


@pytest.mark.parametrize(
    "array,message",
    [
        (np.zeros((5, 5, 5)), "must be 2-D"),
        (np.full((50, 50), np.nan), "NaN"),
        (np.array([["a", "b"], ["c", "d"]]), "real numbers"),
    ],
)
def test_bad_heightmap_files_name_the_file(tmp_path, array, message):
    path = tmp_path / "bad.npy"
    np.save(path, array)
    with pytest.raises(InputError, match=message) as error:
        terrain.load_heightmap_file(path)
    assert str(path) in str(error.value)


def test_missing_and_small_heightmaps(tmp_path):
    with pytest.raises(InputError, match="not found"):
        terrain.load_heightmap_file(tmp_path / "nothing.png")
    with pytest.raises(InputError, match="smaller than one patch"):
        terrain.check_heightmap(np.zeros((10, 10)), "tiny.npy", min_pixels=78)
