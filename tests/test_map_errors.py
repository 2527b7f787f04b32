import numpy as np
import pytest

from traversability import map_errors

RES = 0.02


def plane(rows=100, cols=120):
    yy, xx = np.mgrid[0:rows, 0:cols]
    return (0.01 * xx + 0.005 * yy).astype(np.float32)


def test_noise_has_its_spread_per_pixel_or_per_cell():
    heights = plane()
    white = map_errors.apply(heights, RES, "noise", 0.03, seed=1) - heights
    assert abs(float(white.std()) - 0.03) < 0.002
    blocks = map_errors.apply(heights, RES, "noise", 0.03, seed=1, cell=0.10) - heights
    assert np.allclose(blocks[:5, :5], blocks[0, 0]) and not np.allclose(blocks[:5, :10], blocks[0, 0])


def test_coarse_cells_and_blur_keep_a_plane_and_remove_what_is_finer():
    heights = plane()
    bumpy = heights + 0.02 * (np.indices(heights.shape).sum(axis=0) % 2)  # a 2 px checkerboard
    for error, amount in (("coarse", 0.10), ("blur", 0.04)):
        out = map_errors.apply(bumpy, RES, error, amount)
        inner = (slice(10, -10), slice(10, -10))
        assert np.abs(out - heights - 0.01)[inner].max() < 0.003, error


def test_registration_steps_offset_strips_by_piecewise_constant_heights():
    heights = plane()
    offset = map_errors.apply(heights, RES, "steps", 0.02, seed=3, spacing=1.0) - heights
    assert 2 <= len(np.unique(np.round(offset, 5))) <= 2**3  # about 2 lines on a 2.4 m map
    assert np.abs(offset).max() <= 0.02 * 3 + 1e-6


def test_gaps_cover_their_share_and_are_inpainted_from_the_ground_around():
    heights = plane()
    out = map_errors.apply(heights, RES, "gaps", 0.1, seed=2, size=0.1)
    changed = np.abs(out - heights) > 1e-4
    assert 0.02 < changed.mean() < 0.15
    assert np.abs(out - heights).max() < 0.05  # a plane's gaps are filled near the plane


def test_errors_are_deterministic_for_a_seed_and_zero_leaves_the_map():
    heights = plane()
    for error in map_errors.MAP_ERRORS:
        a = map_errors.apply(heights, RES, error, 0.05, seed=4)
        assert a.dtype == np.float32 and np.array_equal(a, map_errors.apply(heights, RES, error, 0.05, seed=4))
        assert np.array_equal(map_errors.apply(heights, RES, error, 0.0), heights)
    with pytest.raises(ValueError, match="unknown map error 'fog'"):
        map_errors.apply(heights, RES, "fog", 0.1)
