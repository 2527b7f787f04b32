import re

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


def test_a_second_real_dem_gives_other_relief_and_its_crops_are_checked():
    spec = {**SPEC, "kind": "dem", "height": 0.5}
    jacksboro, _ = terrain.generate_map({**spec, "params": {"crop": [0, 40, 0, 40]}}, seed=1)
    strait, _ = terrain.generate_map({**spec, "params": {"source": "topobathy", "crop": [0, 40, 0, 40]}}, seed=1)
    assert terrain.sample_dem("topobathy").shape == (91, 120)
    assert jacksboro.min() == strait.min() == 0 and jacksboro.max() == pytest.approx(strait.max()) == pytest.approx(0.5)
    assert np.abs(jacksboro - strait).mean() > 0.05  # another DEM, not the same crop again
    for params, says in [
        ({"source": "etna"}, "maps.x: params.source: unknown DEM 'etna' (known: jacksboro, topobathy)"),
        ({"source": "topobathy", "crop": [0, 150, 0, 100]}, "row0 + 2 <= row1 <= 91"),
        ({"crop": [10, 11, 0, 100]}, "at least 2 a side"),
        ({"crop": [0, 50.5, 0, 100]}, "whole cells"),
        ({"feature_size": 2.0}, "kind 'dem' takes params source and crop, not feature_size"),
    ]:
        with pytest.raises(InputError, match=re.escape(says)):
            terrain.generate_map({**spec, "params": params}, seed=1, source="maps.x")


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


# the recipes past the thesis: small maps (2 m at 2 cm/px), each test well under 2 s
NEW = {
    "eroded": (0.3, {"feature_size": 1.0, "octaves": 4}),
    "drainage": (0.3, {"cell": 0.05}),
    "scree": (0.1, {}),
    "terraces": (0.1, {"bench": 0.4}),
    "ditches": (0.15, {"width": 0.3}),
    "kerbs": (0.05, {"feature_size": 0.8}),
    "stairs": (0.08, {"tread": 0.2, "steps": 3, "landing": 0.4}),
    "composite": (0.2, {"recipes": {"slope": {"height": [0.1, 0.3]}, "stairs": {"tread": [0.2, 0.3]}}, "cells": 2}),
}
SMALL = {"size": 2.0, "resolution": 0.02}


@pytest.mark.parametrize("kind", sorted(NEW))
def test_new_recipes_are_deterministic_finite_float32_of_the_shape(kind):
    height, params = NEW[kind]
    spec = {**SMALL, "kind": kind, "height": height, "params": params}
    first, _ = terrain.generate_map(spec, seed=3)
    again, _ = terrain.generate_map(spec, seed=3)
    other, _ = terrain.generate_map(spec, seed=4)
    assert first.shape == (100, 100) and first.dtype == np.float32 and np.isfinite(first).all()
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first, other)
    assert float(first.max() - first.min()) > 0.5 * height
    assert kind in terrain.KINDS


def test_terraces_have_flat_benches_and_faces_of_the_stated_height():
    heights = terrain.terraces((100, 200), 0.02, 0, height=0.1, bench=0.5, face_angle=1.5, angle=0.0, edge_noise=0)
    profile = heights[50]  # climbing east
    levels = np.unique(np.round(profile, 4))
    benches = [v for v in levels if (np.abs(profile - v) < 1e-4).sum() >= 20]  # >= 0.4 m wide
    assert len(benches) >= 4
    np.testing.assert_allclose(np.diff(benches), 0.1, atol=1e-4)
    assert (np.abs(np.diff(profile)) < 1e-6).mean() > 0.9  # flat but for the faces
    assert np.diff(profile).min() >= -1e-6  # climbing towards the heading


def test_stairs_risers_are_what_params_say():
    heights = terrain.stairs((100, 300), 0.02, 1, height=0.07, tread=0.3, steps=4, landing=0.6, directions=1, angle=0)
    levels = np.round(heights / 0.07, 4)
    assert set(np.unique(levels)) == {0, 1, 2, 3, 4}  # whole risers, up to ``steps``
    jumps = np.abs(np.diff(heights[50]))
    np.testing.assert_allclose(jumps[jumps > 0], 0.07, atol=1e-6)
    # a tread is 0.3 m deep: between two risers of a flight, 15 px of one level
    runs = np.diff(np.flatnonzero(jumps > 0))
    assert 15 in runs
    several = terrain.stairs((100, 100), 0.02, 1, height=0.07, directions=3)
    assert np.allclose(several / 0.07, np.round(several / 0.07), atol=1e-5)


@pytest.mark.parametrize("profile", ["V", "U"])
def test_ditches_have_the_given_depth_and_width(profile):
    heights = terrain.ditches((150, 150), 0.02, 2, height=0.12, width=0.4, profile=profile)
    assert heights.max() == 0 and heights.min() == pytest.approx(-0.12, abs=1e-3)
    # nothing below the ground further than width/2 from a ditch's line
    line = terrain._line_distance(terrain.simplex((150, 150), 0.02, 3.0, 2), 0.02)
    assert (heights[line > 0.2 + 1e-6] == 0).all()
    with pytest.raises(InputError, match="profile must be 'V' or 'U'"):
        terrain.generate_map({**SMALL, "kind": "ditches", "height": 0.1, "params": {"profile": "W"}}, 0)


def test_kerbs_are_steps_of_the_stated_height():
    for params in ({}, {"straight": True, "spacing": 0.5}, {"width": 0.1}):
        heights = terrain.kerbs((100, 100), 0.02, 5, height=0.05, feature_size=0.8, **params)
        assert set(np.unique(heights)) == {0.0, np.float32(0.05)}, params


def test_scree_has_rocks_of_every_scale_on_rolling_ground():
    sizes, rock_heights = [0.05, 0.15, 0.4], [0.02, 0.05, 0.12]
    heights = terrain.scree((100, 100), 0.02, 1, height=0.0, sizes=sizes, rock_heights=rock_heights)
    assert 0.5 * sum(rock_heights) < heights.max() <= sum(rock_heights) + 1e-6 and heights.min() == 0
    with pytest.raises(InputError, match="2 sizes but 3 rock_heights"):
        terrain.generate_map({**SMALL, "kind": "scree", "height": 0.1, "params": {"sizes": [0.1, 0.2]}}, 0)


def test_thermal_erosion_lowers_slopes_steeper_than_talus_and_conserves_material():
    heights = np.zeros((60, 60), dtype=np.float32)
    heights[20:40, 20:40] = 0.5  # a 0.5 m block: cliffs of 87 degrees at 2 cm/px
    talus = np.radians(35)
    after = terrain.thermal_erosion(heights, 0.02, talus, iterations=300)

    def steep(h):
        gy, gx = np.gradient(h, 0.02)
        return np.hypot(gx, gy) > np.tan(talus) * 1.3

    assert steep(after).sum() < 0.1 * steep(heights).sum()
    assert after.max() < 0.5 and after.sum() == pytest.approx(heights.sum(), rel=1e-5)
    gentle = terrain.slope((60, 60), 0.02, 0, height=0.2)  # at most about 15 degrees: untouched
    np.testing.assert_allclose(terrain.thermal_erosion(gentle, 0.02, talus, iterations=5), gentle, atol=1e-6)


def test_hydraulic_erosion_carves_and_lays_about_as_much_as_it_moves():
    heights = terrain.fractal((80, 80), 0.02, 0.8, 0, octaves=4) * 0.4
    after = terrain.hydraulic_erosion(heights, 0.4, seed=1, droplets=3000)
    moved = np.abs(after - heights).sum()
    assert moved > 0 and abs(float(after.sum() - heights.sum())) < 0.2 * moved
    eroded = terrain.eroded((80, 80), 0.02, 0, height=0.4, feature_size=0.8, octaves=4)
    assert eroded.min() == 0 and eroded.max() <= 0.4 + 1e-6


def pits(heights):
    """The share of interior cells with no lower of their 8 neighbours: where water stands."""
    h = np.pad(heights, 1, constant_values=np.inf)
    rows, cols = heights.shape
    lowest = np.minimum.reduce(
        [h[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols] for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc]
    )
    return float((lowest >= heights)[1:-1, 1:-1].mean())


def test_a_drainage_landscape_drains_every_cell_to_the_edge_through_branching_valleys():
    noise = np.random.default_rng(0).uniform(0, 1, (60, 60))
    evolved = terrain.landscape_evolution(60, seed=0)
    assert pits(noise) > 0.05 and pits(evolved) == 0.0  # rivers: every cell has a way down
    # the edges stay at their start (under 1 m), the base level that the uplifted interior drains to
    assert (evolved[[0, -1], :] < 1).all() and np.median(evolved[1:-1, 1:-1]) > 10
    # valleys: from the highest cells the heights fall most across the flow, a ridge-and-gully relief
    heights = terrain.drainage((150, 150), 0.02, 1, height=0.4, cell=0.05)
    assert heights.min() == 0 and heights.max() == pytest.approx(0.4)
    gy, gx = np.gradient(heights, 0.02)
    assert np.degrees(np.arctan(np.hypot(gx, gy))).mean() > 5  # hills, not a plain


COMPOSITE = {
    "slope": {"height": [0.3, 1.2], "feature_size": [3, 6]},
    "scree": {"height": [0.05, 0.2], "rock_heights": {"choice": [[0.02, 0.05, 0.1], [0.01, 0.03, 0.06]]}},
    "terraces": {"height": [0.05, 0.12], "bench": [0.6, 1.2], "face_angle": 1.3},
}


def test_composite_draws_its_params_within_the_ranges():
    draws = terrain.draw_composite(COMPOSITE, seed=9, cells=3)
    assert draws == terrain.draw_composite(COMPOSITE, seed=9, cells=3)  # pure
    assert draws != terrain.draw_composite(COMPOSITE, seed=10, cells=3)
    assert len(draws) == 9 and {d["recipe"] for d in draws} == set(COMPOSITE)
    for d in draws:
        for key, value in d["params"].items():
            spec = COMPOSITE[d["recipe"]][key]
            if isinstance(spec, list):
                assert spec[0] <= value <= spec[1]
                assert isinstance(value, int) == isinstance(spec[0], int)  # [3, 6]: whole metres
            elif isinstance(spec, dict):
                assert value in spec["choice"]
            else:
                assert value == spec
    layers = terrain.draw_composite(COMPOSITE, seed=9, mode="layers")
    assert [d["recipe"] for d in layers] == list(COMPOSITE)


def test_composite_cells_hold_their_recipes_with_blended_seams():
    recipes = {"flat": {}, "stairs": {"height": 0.1, "directions": 1}}
    heights = terrain.composite((100, 100), 0.02, 0, height=0.1, recipes=recipes, cells=2, blend=0.2)
    draws = terrain.draw_composite(recipes, 0, cells=2)
    for k, d in enumerate(draws):
        r, c = divmod(k, 2)
        core = heights[r * 50 + 10 : r * 50 + 40, c * 50 + 10 : c * 50 + 40]
        assert (np.ptp(core) == 0) == (d["recipe"] == "flat")
    layers = terrain.composite((50, 50), 0.02, 0, height=0.1, recipes=recipes, mode="layers")
    assert layers.dtype == np.float32 and np.isfinite(layers).all()


@pytest.mark.parametrize(
    "params,message",
    [
        ({"recipes": {"lava": {}}}, "composite: unknown recipe 'lava'"),
        ({"recipes": {"composite": {}}}, "composite: unknown recipe 'composite'"),
        ({"recipes": {"slope": {"bogus": [1, 2]}}}, "composite recipe 'slope': unknown params \\['bogus'\\]"),
        ({"recipes": {"slope": {}}, "mode": "pile"}, "mode must be 'cells' or 'layers'"),
        ({}, "composite needs params.recipes"),
        ({"recipes": {"slope": {}}, "bogus": 1}, "unknown params \\['bogus'\\] for kind 'composite'"),
        ({"recipes": {"ditches": {"profile": "W"}}}, "kind 'composite': ditches: profile must be"),
    ],
)
def test_composite_errors_are_one_line_naming_the_map(params, message):
    with pytest.raises(InputError, match=message) as error:
        terrain.generate_map({**SMALL, "kind": "composite", "height": 0.1, "params": params}, 0, source="map mix")
    assert str(error.value).startswith("map mix: ") and "\n" not in str(error.value)


@pytest.mark.parametrize("kind", sorted(NEW))
def test_unknown_params_of_new_recipes_fail_in_one_line(kind):
    with pytest.raises(InputError, match=f"unknown params \\['bogus'\\] for kind '{kind}'") as error:
        terrain.generate_map({**SMALL, "kind": kind, "height": 0.1, "params": {"bogus": 1}}, 0, source="map z")
    assert "\n" not in str(error.value)
