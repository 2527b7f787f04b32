"""The ``predict`` command end to end: its files, a trained model's answers on flat and
walled maps (.npy and 16-bit PNG), and one-line errors with exit status 2."""

import subprocess
import sys

import cv2
import numpy as np
import pytest
import torch
from conftest import SMALL_META

from traversability import frames, terrain
from traversability.cli import main
from traversability.inference import save_checkpoint
from traversability.models import build_model
from traversability.patches import Cropper, PatchGeometry
from traversability.precision import resolve as resolve_precision
from traversability.travmap import patch_fits

RES = 0.02
# smaller than the thesis's 78 px patch so that the test model trains in seconds: 15 px
# behind the pose sensor, 25 px ahead (40 px)
GEOMETRY = PatchGeometry.from_dict(SMALL_META["patch"])
META = SMALL_META
WALL_HEIGHT = 0.3
MAP_SHAPE = (150, 150)  # 3 x 3 m


def synthetic_patches(count: int, seed: int):
    """Patches cut by Cropper at random poses near the centre of bumpy maps: plain (label 1),
    with a 30 cm wall across the way 0.1 to 0.45 m ahead (label 0: the patch reaches 0.5 m),
    or with a wall alongside, 0.12 to 0.4 m to the left or right (label 1)."""
    rng = np.random.default_rng(seed)
    shape = (110, 110)
    bases = [terrain.bumps(shape, RES, s, height=h, feature_size=0.4) for s, h in enumerate((0.0, 0.02, 0.04, 0.05))]
    patches = np.empty((count, GEOMETRY.size, GEOMETRY.size), dtype=np.float32)
    labels = np.ones(count, dtype=np.int64)
    for i in range(count):
        heights = bases[rng.integers(len(bases))]
        x, y = rng.uniform(-0.25, 0.25, 2)
        yaw = rng.uniform(0, 2 * np.pi)
        kind = rng.choice(["plain", "ahead", "alongside"], p=[0.35, 0.4, 0.25])
        if kind != "plain":
            if kind == "ahead":
                angle, distance = yaw + rng.normal(0, 0.2), rng.uniform(0.1, 0.45)
                labels[i] = 0
            else:
                angle, distance = yaw + rng.choice([-1, 1]) * np.pi / 2 + rng.normal(0, 0.1), rng.uniform(0.12, 0.4)
            # wall() measures from the map centre: shift by the pose's own offset along the normal
            offset = x * np.cos(angle) + y * np.sin(angle)
            heights = heights + terrain.wall(
                shape, RES, 0, height=WALL_HEIGHT, distance=distance + offset, thickness=0.1, angle=angle
            )
        row, col = frames.world_to_pixel(x, y, shape, RES)
        patches[i] = Cropper(heights, RES, GEOMETRY).crop(row, col, yaw)
    return patches, labels


@pytest.fixture(scope="module")
def trained_model(tmp_path_factory):
    """A microresnet-7x7-se trained for 120 Adam steps on 2,000 synthetic patches (~10 s)."""
    patches, labels = synthetic_patches(2400, seed=0)
    x, y = torch.from_numpy(patches).unsqueeze(1), torch.from_numpy(labels)
    torch.manual_seed(0)
    model = build_model(META["architecture"], META["task"], GEOMETRY.size)
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)
    rng = np.random.default_rng(1)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # batches of 64 small patches: a second thread only waits, more so on a busy machine
    try:
        for _ in range(120):
            batch = torch.from_numpy(rng.integers(0, 2000, 64))
            loss = torch.nn.functional.cross_entropy(model(x[batch]), y[batch])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
    finally:
        torch.set_num_threads(threads)
    model.eval()
    with torch.no_grad():
        held_out = torch.softmax(model(x[2000:]), 1)[:, 1].numpy()
    accuracy = float(((held_out > 0.5) == labels[2000:]).mean())
    assert accuracy > 0.95, f"the test model did not learn (held-out accuracy {accuracy:.2f})"
    path = tmp_path_factory.mktemp("model") / "trained.pt"
    save_checkpoint(path, model, META)
    return path


def predict(model, heightmap, out, *options):
    return main(["predict", str(model), str(heightmap), "--resolution", str(RES), "--out", str(out), *options])


def write_png16(path, heights: np.ndarray, height_scale: float) -> None:
    assert cv2.imwrite(str(path), np.round(heights / height_scale * 65535).astype(np.uint16))


def pixel_columns(x_min: float, x_max: float) -> np.ndarray:
    """Columns whose pixel centres lie between x_min and x_max metres east of the centre."""
    x, _ = frames.pixel_to_world(0, np.arange(MAP_SHAPE[1]), MAP_SHAPE, RES)
    return np.flatnonzero((x >= x_min) & (x <= x_max))


def test_python_m_predict_writes_every_file_in_the_pixel_grid(untrained_model, tmp_path):
    heights = terrain.bumps((100, 120), RES, 1, height=0.1)
    np.save(tmp_path / "map.npy", heights)
    out = tmp_path / "out"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "traversability",
            "predict",
            str(untrained_model),
            str(tmp_path / "map.npy"),
            "--resolution",
            "0.02",
            "--headings",
            "3",
            "--stride",
            "4",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    assert "probability.npy" in run.stdout
    probability = np.load(out / "probability.npy")
    assert probability.shape == (3, 100, 120) and probability.dtype == np.float32
    rr, cc = np.mgrid[0:100, 0:120]
    for k in range(3):
        fits = patch_fits(GEOMETRY, heights.shape, rr, cc, k * 2 * np.pi / 3)
        np.testing.assert_array_equal(np.isfinite(probability[k]), fits)
        assert ((probability[k][fits] >= 0) & (probability[k][fits] <= 1)).all()
    np.testing.assert_array_equal(np.load(out / "minimum.npy"), probability.min(axis=0))
    for name in ("heading-00.png", "heading-01.png", "heading-02.png", "minimum.png"):
        image = cv2.imread(str(out / name))
        assert image is not None and image.shape[0] > 300, name
    assert not (out / "heading-03.png").exists()
    # the default precision is auto, and the summary line says what it resolved to here
    assert f" in {resolve_precision('auto', 'cpu')} in " in run.stdout
    # progress while it runs: what is predicted where, the tiles done and the time left, then the time it took
    assert "trav: " in run.stdout and "3 headings, stride 4 px, on cpu" in run.stdout, run.stdout
    assert "tile 1/1 (100 %)" in run.stdout and " left" in run.stdout and "tile" not in run.stderr, run.stderr


def test_float32_gives_the_exact_values_that_the_default_auto_approximates(untrained_model, tmp_path):
    np.save(tmp_path / "map.npy", terrain.bumps((90, 90), RES, 2, height=0.1))
    assert predict(untrained_model, tmp_path / "map.npy", tmp_path / "auto", "--stride", "5") == 0
    assert (
        predict(untrained_model, tmp_path / "map.npy", tmp_path / "f32", "--stride", "5", "--precision", "float32") == 0
    )
    auto, exact = (np.load(tmp_path / name / "probability.npy") for name in ("auto", "f32"))
    np.testing.assert_array_equal(np.isfinite(auto), np.isfinite(exact))
    np.testing.assert_allclose(auto, exact, atol=2e-2)


def test_a_trained_model_finds_a_flat_map_traversable_in_every_heading(trained_model, tmp_path):
    np.save(tmp_path / "flat.npy", np.zeros(MAP_SHAPE, dtype=np.float32))
    assert predict(trained_model, tmp_path / "flat.npy", tmp_path / "out", "--stride", "3") == 0
    probability = np.load(tmp_path / "out" / "probability.npy")
    for k in range(4):
        values = probability[k][np.isfinite(probability[k])]
        assert len(values) > 1000 and values.min() > 0.9, k
    assert np.nanmin(np.load(tmp_path / "out" / "minimum.npy")) > 0.9


def test_a_wall_across_the_map_blocks_the_headings_facing_it_only(trained_model, tmp_path):
    # a north-south wall 30 cm tall from x = 0 to 0.1 m, in a 16-bit PNG of 0.5 m full scale
    heights = terrain.wall(MAP_SHAPE, RES, 0, height=WALL_HEIGHT, distance=0.0, thickness=0.1, angle=0.0)
    write_png16(tmp_path / "wall.png", heights, 0.5)
    assert (
        predict(trained_model, tmp_path / "wall.png", tmp_path / "png", "--height-scale", "0.5", "--stride", "3") == 0
    )
    probability = np.load(tmp_path / "png" / "probability.npy")

    def values(k, x_min, x_max):
        band = probability[k][:, pixel_columns(x_min, x_max)]
        band = band[np.isfinite(band)]
        assert len(band) > 100, (k, x_min, x_max)
        return band

    east, north, west, south = range(4)
    assert values(east, -0.35, -0.15).max() < 0.5  # west of the wall, facing it: 0.15 to 0.35 m ahead
    assert values(west, 0.25, 0.45).max() < 0.5  # east of the wall, facing it
    for k in (north, south):  # along the wall, 0.2 to 0.35 m beside it
        assert values(k, -0.35, -0.2).min() > 0.5 and values(k, 0.3, 0.45).min() > 0.5
    assert values(east, 0.45, 1.0).min() > 0.5  # the wall behind, out of the patch
    for k in range(4):  # far from the wall
        assert values(k, -1.2, -0.9).min() > 0.5
    minimum = np.load(tmp_path / "png" / "minimum.npy")
    assert np.nanmax(minimum[:, pixel_columns(-0.35, -0.15)]) < 0.5

    # the same map as .npy metres gives the same answer (the PNG quantises to 8 um)
    np.save(tmp_path / "wall.npy", heights)
    assert predict(trained_model, tmp_path / "wall.npy", tmp_path / "npy", "--stride", "3") == 0
    np.testing.assert_allclose(np.load(tmp_path / "npy" / "probability.npy"), probability, atol=1e-3)


def error_cases(tmp_path, model):
    """{case: (arguments after 'predict', the file the message must name)}."""
    np.save(tmp_path / "map.npy", np.zeros((60, 60), dtype=np.float32))
    np.save(tmp_path / "small.npy", np.zeros((30, 80), dtype=np.float32))
    np.save(tmp_path / "one_patch.npy", np.zeros((40, 40), dtype=np.float32))  # its only fit is between pixels
    (tmp_path / "garbage.pt").write_bytes(b"\x80\x04 this is not a checkpoint" * 10)
    (tmp_path / "garbage.png").write_bytes(b"not a png at all")
    (tmp_path / "garbage.npy").write_bytes(b"\x93NUMPY broken")
    return {
        "missing model": ([str(tmp_path / "nope.pt"), str(tmp_path / "map.npy")], tmp_path / "nope.pt"),
        "unreadable model": ([str(tmp_path / "garbage.pt"), str(tmp_path / "map.npy")], tmp_path / "garbage.pt"),
        "missing heightmap": ([str(model), str(tmp_path / "nope.png")], tmp_path / "nope.png"),
        "unreadable png": ([str(model), str(tmp_path / "garbage.png")], tmp_path / "garbage.png"),
        "unreadable npy": ([str(model), str(tmp_path / "garbage.npy")], tmp_path / "garbage.npy"),
        # 25 times the model's 0.02 m/px: past the 10x that is resampled
        "absurd resolution": ([str(model), str(tmp_path / "map.npy"), "--resolution", "0.5"], tmp_path / "map.npy"),
        "smaller than a patch": ([str(model), str(tmp_path / "small.npy")], tmp_path / "small.npy"),
        "no pose fits": ([str(model), str(tmp_path / "one_patch.npy")], tmp_path / "one_patch.npy"),
    }


CASES = [
    "missing model",
    "unreadable model",
    "missing heightmap",
    "unreadable png",
    "unreadable npy",
    "absurd resolution",
    "smaller than a patch",
    "no pose fits",
]


@pytest.mark.parametrize("case", CASES)
def test_each_bad_input_is_one_line_naming_the_file_with_status_2(case, untrained_model, tmp_path, capsys):
    arguments, culprit = error_cases(tmp_path, untrained_model)[case]
    if "--resolution" not in arguments:
        arguments += ["--resolution", str(RES)]
    status = main(["predict", *arguments, "--out", str(tmp_path / "out")])
    captured = capsys.readouterr()
    assert status == 2
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("trav: error: "), captured.err
    assert str(culprit) in lines[0]
    assert not (tmp_path / "out" / "probability.npy").exists()


def test_the_module_exits_with_status_2_and_nothing_but_the_message(tmp_path):
    (tmp_path / "garbage.pt").write_bytes(b"\x80\x04 this is not a checkpoint" * 10)
    np.save(tmp_path / "map.npy", np.zeros((60, 60), dtype=np.float32))
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "traversability",
            "predict",
            str(tmp_path / "garbage.pt"),
            str(tmp_path / "map.npy"),
            "--resolution",
            "0.02",
            "--out",
            str(tmp_path / "out"),
        ],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 2
    assert run.stderr.strip() == (
        f"trav: error: {tmp_path / 'garbage.pt'}: not a readable model file (not a checkpoint written by this tool)"
    )


def test_bad_options_are_usage_errors(untrained_model, tmp_path, capsys):
    np.save(tmp_path / "map.npy", np.zeros((60, 60), dtype=np.float32))
    for options in (["--stride", "0"], ["--headings", "-1"], ["--resolution", "nan"]):
        with pytest.raises(SystemExit) as exit_info:
            predict(untrained_model, tmp_path / "map.npy", tmp_path / "out", *options)
        assert exit_info.value.code == 2, options
    with pytest.raises(SystemExit) as exit_info:
        main([])
    assert exit_info.value.code == 2
    capsys.readouterr()


def test_a_stride_that_skips_every_fitting_pixel_asks_for_a_smaller_stride(untrained_model, tmp_path, capsys):
    np.save(tmp_path / "map.npy", np.zeros((100, 100), dtype=np.float32))
    assert predict(untrained_model, tmp_path / "map.npy", tmp_path / "out", "--stride", "250") == 2
    error = capsys.readouterr().err.strip()
    assert error.startswith("trav: error: --stride 250: no evaluated pixel") and "smaller stride" in error, error


def test_free_headings_gives_the_minimum_over_that_many_headings(untrained_model, tmp_path):
    heights = terrain.bumps((100, 120), RES, 2, height=0.1)
    np.save(tmp_path / "map.npy", heights)
    assert (
        predict(
            untrained_model,
            tmp_path / "map.npy",
            tmp_path / "eight",
            "--headings",
            "4",
            "--free-headings",
            "8",
            "--stride",
            "4",
        )
        == 0
    )
    assert predict(untrained_model, tmp_path / "map.npy", tmp_path / "all", "--headings", "8", "--stride", "4") == 0
    minimum = np.load(tmp_path / "eight" / "minimum.npy")
    assert np.load(tmp_path / "eight" / "probability.npy").shape == (4, 100, 120)
    # the same eight headings evaluated as headings: their minimum, NaN where any one's patch leaves the map
    np.testing.assert_allclose(minimum, np.load(tmp_path / "all" / "probability.npy").min(axis=0), atol=1e-6)
    assert np.isfinite(minimum).sum() > 100
