"""Whole-map inference: the NaN border, the (heading, row, col) convention, stride filling,
and that threads, batches and the caller's model do not change the answer.

The convention tests use hand-written "models" whose answer is a known function of the
patch, so the expected map can be worked out from the geometry alone.
"""

import numpy as np
import pytest
import torch
from torch import nn

from traversability import frames, inference, terrain
from traversability.inference import compiled_model, predict_poses
from traversability.models import build_model
from traversability.patches import Cropper, PatchGeometry
from traversability.travmap import (
    fill_pixels,
    free_view,
    orientation_free,
    orientation_free_map,
    patch_fits,
    traversability_map,
)

RES = 0.02


def meta_for(behind: float, ahead: float) -> dict:
    geometry = PatchGeometry(behind, ahead, RES)
    return {"architecture": "microresnet-7x7-se", "task": "classification", "patch": geometry.to_dict()}


class MeanHeight(nn.Module):
    """P(traversable) = sigmoid(20 * mean relative height of the patch): smooth, varied."""

    def __init__(self):
        super().__init__()
        self.scale = nn.Parameter(torch.tensor(20.0))

    def forward(self, x):
        score = self.scale * x.float().mean(dim=(1, 2, 3))
        return torch.stack([torch.zeros_like(score), score], dim=1)


class ObstacleAhead(nn.Module):
    """Not traversable (P ~ 0) when anything 10 cm above the pose lies in the band ahead:
    rows centre +- 5 px (10 cm to either side), columns from the pose sensor forward; else
    P ~ 1."""

    def __init__(self, geometry: PatchGeometry):
        super().__init__()
        self.rows = slice(geometry.size // 2 - 5, geometry.size // 2 + 6)
        self.first_col = int(round(geometry.behind / geometry.resolution))
        self.unused = nn.Parameter(torch.zeros(1))  # gives the model a device and a dtype

    def forward(self, x):
        ahead = x[:, 0, self.rows, self.first_col :].float()
        blocked = ahead.amax(dim=(1, 2)) > 0.1
        score = torch.where(blocked, -10.0, 10.0)
        return torch.stack([torch.zeros_like(score), score], dim=1)


# 40 px patch: 10 px behind the pose, 30 px ahead, 20 px to each side
BORDER_META = meta_for(0.2, 0.6)
BORDER_SHAPE = (100, 120)  # not square: a swapped row and column would show


@pytest.fixture(scope="module")
def bumpy():
    return terrain.bumps(BORDER_SHAPE, RES, 3, height=0.15, feature_size=0.5)


@pytest.fixture(scope="module")
def every_pixel(bumpy):
    return traversability_map(MeanHeight(), BORDER_META, bumpy, RES, headings=4, stride=1)


def test_the_result_keeps_its_keys_and_grid(every_pixel, bumpy):
    result = traversability_map(MeanHeight(), BORDER_META, bumpy, RES, headings=4, stride=5)
    assert result["probability"].shape == (4, 20, 24) and result["probability"].dtype == np.float32
    np.testing.assert_array_equal(result["rows"], np.arange(2, 100, 5))
    np.testing.assert_array_equal(result["cols"], np.arange(2, 120, 5))
    np.testing.assert_allclose(result["yaws"], [0, np.pi / 2, np.pi, 3 * np.pi / 2])
    assert float(result["resolution"]) == RES and int(result["stride"]) == 5
    finite = every_pixel["probability"][np.isfinite(every_pixel["probability"])]
    assert finite.min() >= 0 and finite.max() <= 1 and finite.std() > 0.01


@pytest.mark.parametrize(
    "k, rows, cols",
    [
        (0, (20, 79), (10, 89)),  # east: 10 px behind to the west, 30 px ahead to the east
        (1, (30, 89), (20, 99)),  # north (towards row 0): 30 px ahead above, 10 px behind below
        (2, (20, 79), (30, 109)),  # west
        (3, (10, 69), (20, 99)),  # south
    ],
)
def test_nan_exactly_where_the_patch_leaves_the_map(every_pixel, k, rows, cols):
    probability = every_pixel["probability"][k]
    expected = np.zeros(BORDER_SHAPE, dtype=bool)
    expected[rows[0] : rows[1] + 1, cols[0] : cols[1] + 1] = True
    np.testing.assert_array_equal(np.isfinite(probability), expected)
    geometry = PatchGeometry.from_dict(BORDER_META["patch"])
    rr, cc = np.mgrid[0 : BORDER_SHAPE[0], 0 : BORDER_SHAPE[1]]
    np.testing.assert_array_equal(patch_fits(geometry, BORDER_SHAPE, rr, cc, every_pixel["yaws"][k]), expected)


def test_a_diagonal_heading_needs_the_rotated_square_inside():
    geometry = PatchGeometry(0.4, 0.4, RES)  # 40 px, pose at the centre: half diagonal 28.3 px
    rr, cc = np.mgrid[0:150, 0:150]
    fits = patch_fits(geometry, (150, 150), rr, cc, np.pi / 4)
    inside = np.flatnonzero(fits.any(axis=1))
    assert (inside.min(), inside.max()) == (28, 121)  # 20 * sqrt(2) - 0.5 <= r <= 149.5 - 20 * sqrt(2)


@pytest.mark.parametrize("stride", [3, 4])
def test_stride_fills_each_pixel_from_the_nearest_evaluated_pose(every_pixel, bumpy, stride):
    geometry = PatchGeometry.from_dict(BORDER_META["patch"])
    strided = traversability_map(MeanHeight(), BORDER_META, bumpy, RES, headings=4, stride=stride)
    filled = fill_pixels(strided, geometry, BORDER_SHAPE)
    full = fill_pixels(every_pixel, geometry, BORDER_SHAPE)
    assert filled.shape == (4, *BORDER_SHAPE)
    np.testing.assert_array_equal(np.isnan(filled), np.isnan(full))  # NaN stays NaN, and only there
    grid_r, grid_c = np.meshgrid(strided["rows"], strided["cols"], indexing="ij")
    for k in range(4):
        evaluated = np.isfinite(strided["probability"][k])
        # the evaluated poses give the values of the stride-1 map there
        np.testing.assert_allclose(
            strided["probability"][k][evaluated], full[k][grid_r[evaluated], grid_c[evaluated]], atol=1e-5
        )
        pose_r, pose_c, values = grid_r[evaluated], grid_c[evaluated], strided["probability"][k][evaluated]
        pixel_r, pixel_c = np.nonzero(np.isfinite(filled[k]))
        distance = np.hypot(pixel_r[:, None] - pose_r[None], pixel_c[:, None] - pose_c[None])
        nearest = distance <= distance.min(axis=1, keepdims=True) + 1e-9  # ties allowed
        matches = np.isclose(filled[k][pixel_r, pixel_c][:, None], values[None], atol=1e-7) & nearest
        assert matches.any(axis=1).all()
        # inside, within half a stride per axis; at the edges of the box up to stride - 1 px
        assert distance.min(axis=1).max() <= (stride - 1) * np.sqrt(2) + 1e-9


WALL = dict(distance=0.3, thickness=0.1)  # wall from 0.3 to 0.4 m along its normal from the map centre
MARGIN = 0.03  # metres of slack at the wall's edges (bilinear crops, pixel centres)
BAND = 5 * RES  # ObstacleAhead's half width


def expected_blocked(along: np.ndarray, relative_heading: float, geometry: PatchGeometry):
    """(must be blocked, must be free) for poses ``along`` metres along the wall's normal,
    facing ``relative_heading`` radians from it, as ObstacleAhead sees the wall. Poses on
    the wall are neither: heights are relative to the pose, the wall top is flat ground."""
    near, far = WALL["distance"], WALL["distance"] + WALL["thickness"]
    reach = geometry.size * geometry.resolution - geometry.behind - 0.01  # last sample ahead
    if np.isclose(np.cos(relative_heading), 1):  # facing the wall's normal: it is ahead
        lo, hi = along + 0.01, along + reach
    elif np.isclose(np.cos(relative_heading), -1):  # facing back
        lo, hi = along - reach, along - 0.01
    else:  # along the wall: seen within the band
        lo, hi = along - BAND, along + BAND
    off_wall = (along < near - MARGIN) | (along > far + MARGIN)
    blocked = (hi > near + MARGIN) & (lo < far - MARGIN) & off_wall
    free = ((hi < near - MARGIN) | (lo > far + MARGIN)) & off_wall
    return blocked, free


@pytest.mark.parametrize("wall_angle", [0.0, np.pi / 2], ids=["wall east", "wall north"])
def test_heading_k_at_row_r_col_c_sees_what_lies_ahead_of_that_pose(wall_angle):
    meta = meta_for(0.2, 0.5)  # 35 px: 10 px behind, 25 ahead; asymmetric, so back and front differ
    geometry = PatchGeometry.from_dict(meta["patch"])
    shape = (100, 100)
    heights = terrain.wall(shape, RES, 0, height=0.3, angle=wall_angle, **WALL)
    result = traversability_map(ObstacleAhead(geometry), meta, heights, RES, headings=4, stride=1)
    probability = fill_pixels(result, geometry, shape)
    rr, cc = np.mgrid[0 : shape[0], 0 : shape[1]]
    x, y = frames.pixel_to_world(rr, cc, shape, RES)
    along = x * np.cos(wall_angle) + y * np.sin(wall_angle)
    for k in range(4):
        yaw = k * np.pi / 2  # the stated convention: k * 360 / headings degrees counter-clockwise from east
        fits = np.isfinite(probability[k])
        blocked, free = expected_blocked(along, yaw - wall_angle, geometry)
        assert (blocked & fits).sum() > 50 and (free & fits).sum() > 100, k
        assert (probability[k][blocked & fits] < 0.01).all(), k
        assert (probability[k][free & fits] > 0.99).all(), k


def test_orientation_free_is_the_minimum_and_nan_where_any_heading_is():
    probability = np.array([[[0.2, np.nan]], [[0.7, 0.9]]], dtype=np.float32)
    minimum = orientation_free(probability)
    assert minimum.shape == (1, 2)
    assert minimum[0, 0] == pytest.approx(0.2) and np.isnan(minimum[0, 1])


def test_workers_batches_folding_and_precision_leave_the_answer_and_the_model_alone(bumpy):
    geometry = PatchGeometry.from_dict(BORDER_META["patch"])
    torch.manual_seed(0)
    model = build_model("microresnet-7x7-se", "classification", geometry.size).eval()
    for module in model.modules():  # trained-looking batch norms, so that folding them is tested
        if isinstance(module, nn.BatchNorm2d):
            module.running_mean.uniform_(-0.1, 0.1)
            module.running_var.uniform_(0.5, 2.0)
            module.weight.data.uniform_(0.5, 1.5)
            module.bias.data.uniform_(-0.1, 0.1)
    before = {k: v.clone() for k, v in model.state_dict().items()}
    cropper = Cropper(bumpy, RES, geometry)
    rng = np.random.default_rng(0)
    rows, cols, yaws = rng.uniform(40, 60, 300), rng.uniform(40, 80, 300), rng.uniform(0, 2 * np.pi, 300)
    one = predict_poses(model, cropper, rows, cols, yaws, batch_size=300, workers=1)
    many = predict_poses(model, cropper, rows, cols, yaws, batch_size=7, workers=3)
    np.testing.assert_allclose(many, one, atol=1e-5)
    with torch.no_grad():
        patches = torch.from_numpy(cropper.crop_many(rows, cols, yaws, dtype=np.float32)).unsqueeze(1)
        np.testing.assert_allclose(one, torch.softmax(model(patches), 1)[:, 1].numpy(), atol=1e-5)
    bf16 = predict_poses(model, cropper, rows, cols, yaws, batch_size=100, workers=2, precision="bfloat16")
    np.testing.assert_allclose(bf16, one, atol=2e-2)
    for key, value in model.state_dict().items():
        assert value.dtype == before[key].dtype and torch.equal(value, before[key]), key
    assert next(model.parameters()).is_contiguous()
    assert len(predict_poses(model, cropper, [], [], [])) == 0


def untrained_model_and_poses(heights, seed: int, count: int):
    """An untrained MicroResNet-7x7-SE, a cropper of ``heights`` and ``count`` random poses."""
    geometry = PatchGeometry.from_dict(BORDER_META["patch"])
    torch.manual_seed(0)
    model = build_model("microresnet-7x7-se", "classification", geometry.size).eval()
    rng = np.random.default_rng(seed)
    poses = rng.uniform(40, 60, count), rng.uniform(40, 80, count), rng.uniform(0, 2 * np.pi, count)
    return model, Cropper(heights, RES, geometry), poses


def test_eager_batches_come_in_few_shapes_and_padding_changes_no_answer(bumpy, monkeypatch):
    # every new batch shape makes oneDNN build and cache kernels: a map of many tiles (a ragged
    # batch each) grew the memory of trav predict with the map's size
    model, cropper, (rows, cols, yaws) = untrained_model_and_poses(bumpy, seed=2, count=300)
    alone = np.array(
        [predict_poses(model, cropper, rows[i : i + 1], cols[i : i + 1], yaws[i : i + 1])[0] for i in range(5)]
    )
    sizes = []
    run = inference._run
    monkeypatch.setattr(inference, "_run", lambda net, patches, *a: sizes.append(len(patches)) or run(net, patches, *a))
    for count in (1, 33, 70, 300):
        scores = predict_poses(model, cropper, rows[:count], cols[:count], yaws[:count], batch_size=256, workers=1)
        assert scores.shape == (count,) and np.isfinite(scores).all()
        np.testing.assert_allclose(scores[:5], alone[: min(count, 5)], atol=1e-5)
    assert sizes == [32, 64, 96, 256, 64]  # 300 = 256 + 44, padded to 64


def test_the_compiled_model_gives_the_eager_answer_on_a_partial_last_batch(bumpy):
    model, cropper, (rows, cols, yaws) = untrained_model_and_poses(bumpy, seed=1, count=70)
    eager = predict_poses(model, cropper, rows, cols, yaws, batch_size=32, workers=2)
    compiled = predict_poses(model, cropper, rows, cols, yaws, batch_size=32, workers=2, compile=True)
    assert np.isfinite(compiled).all()  # 70 = 32 + 32 + 6: the last batch was padded
    np.testing.assert_allclose(compiled, eager, atol=1e-4)
    size = cropper.geometry.size
    net = compiled_model(model, torch.device("cpu"), "float32", 32, size, 1)
    assert compiled_model(model, torch.device("cpu"), "float32", 32, size, 1) is net  # kept, not redone


def test_the_orientation_free_map_takes_the_worst_of_32_headings():
    # a diagonal wall: the headings that face it square on lie between the four cardinal ones
    meta = meta_for(0.2, 0.5)
    geometry = PatchGeometry.from_dict(meta["patch"])
    heights = terrain.wall((120, 120), RES, 0, height=0.3, angle=np.pi / 4, **WALL)
    model = ObstacleAhead(geometry)
    free = orientation_free_map(model, meta, heights, RES, headings=32, stride=3)
    four = traversability_map(model, meta, heights, RES, headings=4, stride=3)
    assert free["free_probability"].shape == four["probability"].shape[1:]
    assert int(free["free_headings"]) == 32 and int(free["free_stride"]) == 3
    np.testing.assert_array_equal(free["free_rows"], four["rows"])
    every = traversability_map(model, meta, heights, RES, headings=32, stride=3)["probability"]
    np.testing.assert_array_equal(free["free_probability"], orientation_free(every))
    both = np.isfinite(free["free_probability"]) & np.isfinite(orientation_free(four["probability"]))
    assert both.sum() > 20
    # 32 headings include the 4 cardinal ones: never more optimistic, and here stricter
    assert (free["free_probability"][both] <= orientation_free(four["probability"])[both]).all()
    assert (free["free_probability"][both] < orientation_free(four["probability"])[both] - 0.5).any()
    # the figures' view: the stored map when there is one, else the minimum of the result's headings
    view = free_view({**four, **free})
    assert view["headings"] == 32 and view["probability"].shape == (1, *free["free_probability"].shape)
    assert free_view(four)["headings"] == 4


def test_the_3d_render_has_a_panel_per_heading_and_one_for_the_worst():
    from traversability import plots

    meta = meta_for(0.2, 0.5)
    geometry = PatchGeometry.from_dict(meta["patch"])
    heights = terrain.wall((120, 120), RES, 0, height=0.3, angle=0.0, **WALL)
    model = ObstacleAhead(geometry)
    result = traversability_map(model, meta, heights, RES, headings=4, stride=4)
    fig = plots.travmap_render_3d(heights, RES, result, "wall")
    titles = [ax.get_title() for ax in fig.axes]
    assert titles == [
        "facing 0° (east)",
        "facing 90° (north)",
        "facing 180° (west)",
        "facing 270° (south)",
        "worst of 4 headings",
    ]
    assert all(ax.name == "3d" for ax in fig.axes)
    assert "heights drawn ×" in fig._suptitle.get_text()
    plots.plt.close(fig)
    many = traversability_map(model, meta, heights, RES, headings=12, stride=8)
    fig = plots.travmap_render_3d(heights, RES, many, "wall")  # too many headings: the worst only
    assert [ax.get_title() for ax in fig.axes] == ["worst of 12 headings"]
    plots.plt.close(fig)
    one = traversability_map(model, meta, heights, RES, headings=1, stride=8)
    fig = plots.travmap_render_3d(heights, RES, one, "wall")  # one heading: no separate worst panel
    assert [ax.get_title() for ax in fig.axes] == ["facing 0° (east)"]
    plots.plt.close(fig)
    flat = np.zeros_like(heights)
    fig = plots.travmap_render_3d(flat, RES, traversability_map(model, meta, flat, RES, headings=2, stride=8), "flat")
    assert "a flat map" in fig._suptitle.get_text()
    plots.plt.close(fig)
    assert plots.compass(np.pi / 4) == " (north-east)" and plots.compass(np.radians(30)) == ""


def test_colour_surface_draws_what_plot_surface_draws():
    """plots.colour_surface is plot_surface(facecolors=..., rstride=1, cstride=1, linewidth=0,
    shade=False) without its per-cell colour conversion: the same pixels, the same axis limits
    beside what the axes already hold; a cell with a NaN corner is left out."""
    import io

    import matplotlib.image as mpimg
    from matplotlib import colormaps

    from traversability import plots

    rng = np.random.default_rng(0)
    gx, gy = np.meshgrid(np.linspace(-1, 1, 30), np.linspace(1, -1, 25))
    z = 0.2 * np.sin(3 * gx) * np.cos(2 * gy)
    colours = colormaps[plots.TRAVERSABILITY_CMAP](rng.random(z.shape))

    def drawn(surface):
        fig = plots.plt.figure(figsize=(3, 3))
        ax = fig.add_subplot(projection="3d")
        surface(ax)
        return mpimg.imread(io.BytesIO(plots.figure_bytes(fig, dpi=60)))

    def library(ax):
        ax.plot_surface(gx, gy, z, facecolors=colours, linewidth=0, rstride=1, cstride=1, shade=False)

    ours = drawn(lambda ax: plots.colour_surface(ax, gx, gy, z, colours))
    np.testing.assert_array_equal(ours, drawn(library))

    def limits(surface):
        fig = plots.plt.figure()
        ax = fig.add_subplot(projection="3d")
        ax.scatter([3.0], [3.0], [2.0])  # something drawn before: the limits keep it
        surface(ax)
        out = (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())
        plots.plt.close(fig)
        return out

    assert limits(lambda ax: plots.colour_surface(ax, gx, gy, z, colours)) == limits(library)
    assert limits(library)[0][1] > 3.0
    holed = z.copy()
    holed[10, 10] = np.nan
    fig = plots.plt.figure()
    ax = fig.add_subplot(projection="3d")
    plots.colour_surface(ax, gx, gy, holed, colours)
    assert len(ax.collections[0].get_facecolor()) == 29 * 24 - 4  # less the four cells around the NaN corner
    plots.plt.close(fig)
