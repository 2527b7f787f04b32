"""The dense engine and the networks made for it (issue 23): a heading's whole map in one pass
gives the per-patch engine's answers."""

import math

import numpy as np
import pytest
import torch

from traversability.dense import dense_capable, dense_poses, quarter_turns
from traversability.inference import load_checkpoint, predict_poses, save_checkpoint
from traversability.models import build_model, count_parameters
from traversability.models.networks import DenseLogits, Ensemble
from traversability.patches import Cropper, PatchGeometry, hole_touched
from traversability.travmap import heading_yaws, patch_fits, pick_engine, tiled_traversability, traversability_map

GEOMETRY = PatchGeometry(0.71, 0.84, 0.02)  # Krock's: 78 px, sensor at row 38.5, column 35
SHIFTED = PatchGeometry(0.51, 1.04, 0.02)  # calibration.patch_shift 0.2: the same size, sensor at column 25
META = {"task": "classification", "patch": GEOMETRY.to_dict(), "architecture": "dense-microresnet"}


def spread_model(seed: int = 0):
    """An untrained dense network whose batch norms hold the statistics of rough ground and
    whose head is scaled so that its probabilities spread over (0, 1): a difference shows."""
    torch.manual_seed(seed)
    model = build_model("dense-microresnet")
    for module in model.modules():
        if isinstance(module, torch.nn.BatchNorm2d):
            module.momentum = None  # a plain average over the batches below
    patches = torch.from_numpy(np.stack([terrain(78, 78, seed=seed * 100 + k) for k in range(64)]))[:, None]
    with torch.no_grad():
        model.train()(patches)
        model.eval()
        logits = model(patches)
        model.fc.weight.mul_(2.0 / float((logits[:, 1] - logits[:, 0]).std()))
    return model


def terrain(rows: int, cols: int, seed: int = 0) -> np.ndarray:
    """Rough ground of a few decimetres, smooth at the patch's scale, on a 3 m offset."""
    import cv2

    rng = np.random.default_rng(seed)
    heights = cv2.GaussianBlur(rng.standard_normal((rows, cols)).astype(np.float32), (0, 0), 2.0)
    return (0.1 * heights / heights.std() + 3.0).astype(np.float32)


def fitting_poses(shape, yaw: float, count: int | None = None, seed: int = 0, geometry=GEOMETRY):
    """The poses whose patch fits at ``yaw`` (``count`` of them drawn, the map's corners among them)."""
    rr, cc = np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing="ij")
    inside = patch_fits(geometry, shape, rr, cc, yaw)
    rows, cols = rr[inside], cc[inside]
    if count is None or count >= len(rows):
        return rows, cols
    pick = np.random.default_rng(seed).choice(len(rows), count, replace=False)
    pick[:2] = [0, len(rows) - 1]  # the first and last fitting poses: the fit box's corners
    return rows[pick], cols[pick]


def test_the_network_ignores_a_constant_and_slides():
    model = spread_model()
    assert dense_capable(model) and not dense_capable(build_model("microresnet-7x7-se"))
    assert 0.6 < count_parameters(model) / count_parameters(build_model("microresnet-7x7-se")) < 1.1
    x = torch.from_numpy(terrain(78 + 5 * 6, 78 + 5 * 4))[None, None]
    with torch.no_grad():
        dense = DenseLogits(model, 78)(x)
        assert dense.shape == (1, 2, 7, 5)
        # every output is the patch forward of its window; a constant offset changes nothing
        for a, b in [(0, 0), (6, 4), (3, 1)]:
            patch = x[:, :, 5 * a : 5 * a + 78, 5 * b : 5 * b + 78]
            assert torch.allclose(model(patch)[0], dense[0, :, a, b], atol=1e-5)
            # (float32 rounds a height of 10 m to 1e-6 m, which the network amplifies: the
            # dense engine takes the median off a map)
            assert torch.allclose(model(patch - 3.0)[0], model(patch - 2.0)[0], atol=1e-4)


def test_the_first_layer_sums_to_zero_after_training():
    model = build_model("dense-microresnet").train()
    optimizer = torch.optim.AdamW(model.parameters(), lr=0.1)
    for _ in range(3):
        loss = model(torch.randn(8, 1, 78, 78)).logsumexp(1).mean()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    assert model.gate.weight.abs().sum() > 0.1
    assert model.gate.weight.sum(dim=(1, 2, 3)).abs().max() < 1e-6


def test_a_checkpoint_keeps_the_dense_network(tmp_path):
    model = spread_model()
    save_checkpoint(tmp_path / "dense.pt", model, META)
    loaded, _ = load_checkpoint(tmp_path / "dense.pt")
    x = torch.from_numpy(terrain(78, 78))[None, None]
    assert dense_capable(loaded) and torch.allclose(loaded(x), model(x))
    assert pick_engine(loaded) == "dense" and pick_engine(loaded, "patches") == "patches"
    assert pick_engine(build_model("microresnet-7x7")) == "patches"
    with pytest.raises(ValueError, match="no dense evaluation"):
        pick_engine(build_model("microresnet-7x7"), "dense")


@pytest.mark.parametrize("mirror, geometry", [(False, GEOMETRY), (True, GEOMETRY), (False, SHIFTED)])
def test_dense_equals_per_patch_at_right_angles(mirror, geometry):
    """Odd map sizes, blocks of 8 outputs (the engine's tiles: 2 a side here), 300 poses of every
    residue; the thesis's patch and one moved forward (the sensor's column is the geometry's)."""
    model = spread_model()
    if mirror:
        model = Ensemble([model, spread_model(1)], 2, mirror=True).eval()
    heights = terrain(131, 117)
    cropper = Cropper(heights, 0.02, geometry)
    for k in range(4):
        yaw = k * math.pi / 2
        assert quarter_turns(yaw) == k
        rows, cols = fitting_poses(heights.shape, yaw, count=300, seed=k, geometry=geometry)
        assert len(set(zip(rows % 5, cols % 5))) == 25
        want = predict_poses(model, cropper, rows, cols, np.full(len(rows), yaw))
        got = dense_poses(model, geometry, heights, rows, cols, np.full(len(rows), yaw), block=8)
        assert want.std() > 0.05  # the answers differ from pose to pose
        np.testing.assert_allclose(got, want, atol=1e-4, rtol=0)


def test_dense_maps_with_holes_and_tiles_equal_per_patch():
    """travmap's tiled engine, stride 3 (9 passes a heading), tiles of 50 px, holes."""
    model = spread_model()
    heights = terrain(141, 131, seed=2)
    heights[4:7, 120:122] = np.nan  # near two corners: the poses far from both still fit
    heights[136, 3] = np.nan

    class Source:
        shape, resolution, name = heights.shape, 0.02, "test"

        def read(self, r0, r1, c0, c1):
            return heights[r0:r1, c0:c1]

    maps = {}
    for engine in ("dense", "patches"):
        tiles = {}
        summary = tiled_traversability(
            model,
            META,
            Source(),
            headings=4,
            stride=3,
            tile=50,
            engine=engine,
            on_tile=lambda window, probability, minimum, _, tiles=tiles: tiles.setdefault(window, probability),
        )
        whole = np.full((4, *heights.shape), np.nan, dtype=np.float32)
        for (r0, r1, c0, c1), probability in tiles.items():
            whole[:, r0:r1, c0:c1] = probability
        maps[engine] = (whole, summary)
    (dense, dense_summary), (patches, patch_summary) = maps["dense"], maps["patches"]
    assert dense_summary["hole_patches"] == patch_summary["hole_patches"] > 0
    assert dense_summary["patches"] == patch_summary["patches"]
    np.testing.assert_array_equal(np.isnan(dense), np.isnan(patches))
    assert np.isfinite(dense).sum() > 2_000
    np.testing.assert_allclose(dense, patches, atol=1e-4, rtol=0, equal_nan=True)


def test_traversability_map_picks_the_dense_engine():
    model = spread_model()
    heights = terrain(101, 96, seed=3)
    dense = traversability_map(model, META, heights, 0.02, headings=4, stride=5)
    patches = traversability_map(model, META, heights, 0.02, headings=4, stride=5, engine="patches")
    np.testing.assert_array_equal(np.isnan(dense["probability"]), np.isnan(patches["probability"]))
    np.testing.assert_allclose(dense["probability"], patches["probability"], atol=1e-4, equal_nan=True)


# Other headings: the turned map's lattice misses the map's pixels, and a pose's answer is
# interpolated between the four lattice poses around it. This untrained model's answers change
# fast from pixel to pixel (they decorrelate within 10 cm, a trained one's do not), so on a
# 5 px lattice they agree only on average; on a 1 px lattice (25 passes) closely. Measured here:
# mean absolute difference 0.009-0.020 (1 px), 0.036-0.074 (5 px).
OBLIQUE_TOLERANCE = {1: (0.03, 0.9), 5: (0.1, 0.2)}  # (mean absolute difference, correlation) per lattice step


@pytest.mark.parametrize("step", [5, 1])
def test_dense_at_other_headings_within_the_stated_tolerance(step):
    model = spread_model()
    heights = terrain(121, 119, seed=4)
    cropper = Cropper(heights, 0.02, GEOMETRY)
    for yaw in heading_yaws(32)[[1, 5, 11]]:
        rows, cols = fitting_poses(heights.shape, yaw)
        want = predict_poses(model, cropper, rows, cols, np.full(len(rows), yaw))
        got = dense_poses(model, GEOMETRY, heights, rows, cols, np.full(len(rows), yaw), oblique_step=step)
        assert np.isfinite(got).all() and want.std() > 0.05
        assert np.abs(got - want).mean() < OBLIQUE_TOLERANCE[step][0]
        assert np.corrcoef(got, want)[0, 1] > OBLIQUE_TOLERANCE[step][1]


def test_at_other_headings_a_pose_is_nan_exactly_where_its_patch_reads_a_hole():
    """Near a hole the lattice poses around a pose may read it while the pose's own patch does
    not: the pose is then interpolated from those that do not, as the per-patch engine
    evaluates it."""
    model = spread_model()
    heights = terrain(141, 139, seed=5)
    heights[40:43, 44:46] = np.nan
    holes = np.isnan(heights)
    yaw = float(heading_yaws(32)[3])
    rows, cols = fitting_poses(heights.shape, yaw)
    touched = hole_touched(Cropper(holes.astype(np.float32), 0.02, GEOMETRY), rows, cols, np.full(len(rows), yaw))
    assert 0 < touched.sum() < len(rows)
    got = dense_poses(model, GEOMETRY, heights, rows, cols, np.full(len(rows), yaw))
    np.testing.assert_array_equal(np.isnan(got), touched)
    want = predict_poses(
        model,
        Cropper(np.where(holes, 0, heights), 0.02, GEOMETRY),
        rows[~touched],
        cols[~touched],
        np.full(int((~touched).sum()), yaw),
    )
    assert np.abs(got[~touched] - want).mean() < OBLIQUE_TOLERANCE[5][0]
