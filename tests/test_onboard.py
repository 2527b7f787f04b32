"""The estimator on the robot (issue 23): the local map, and the dense network as ONNX."""

import numpy as np
import pytest
from test_dense import GEOMETRY, META, spread_model, terrain

from traversability import cli
from traversability.dense import dense_poses
from traversability.errors import InputError
from traversability.inference import save_checkpoint
from traversability.models import build_model
from traversability.models.networks import Ensemble
from traversability.onboard import export_onnx, local_map


def test_the_local_map_gives_every_heading_and_the_minimum():
    model = spread_model()
    heights = terrain(160, 150, seed=5)
    heights[150:, :10] = np.nan  # a corner the robot's sensors did not see
    result = local_map(model, META, heights, 0.02, headings=4)
    probability, minimum = result["probability"], result["minimum"]
    assert probability.shape == (4, len(result["rows"]), len(result["cols"])) and result["stride"] == 5
    np.testing.assert_array_equal(minimum, probability.min(axis=0))
    assert np.isfinite(minimum).sum() > 20 and np.nanstd(probability) > 0.05
    # the same poses through the engine directly; the hole's poses are NaN
    rows, cols = np.meshgrid(result["rows"], result["cols"], indexing="ij")
    fits = np.isfinite(probability[2])
    want = dense_poses(model, GEOMETRY, heights, rows[fits], cols[fits], np.pi)
    np.testing.assert_allclose(probability[2][fits], want, atol=1e-6)
    with pytest.raises(InputError, match="local map: resolution 0.05"):
        local_map(model, META, heights, 0.05)


def test_the_onnx_file_gives_the_torch_answers(tmp_path):
    ort = pytest.importorskip("onnxruntime")
    model = Ensemble([spread_model()], 2, mirror=True).eval()
    meta = {**META, "architecture": "ensemble"}
    layout = export_onnx(model, meta, tmp_path / "model.onnx")
    assert layout == {"size": 78, "stride": 5, "row0": 39, "col0": 35, "resolution": 0.02}
    assert session_metadata(tmp_path / "model.onnx")["row0"] == "39"
    session = ort.InferenceSession(str(tmp_path / "model.onnx"), providers=["CPUExecutionProvider"])
    for shape in [(131, 118), (150, 140)]:  # N, H and W are dynamic
        heights = np.stack([terrain(*shape, seed=s) for s in range(2)])[:, None]
        (probability,) = session.run(None, {"heights": heights})
        assert probability.shape == (2, 1, (shape[0] - 79) // 5 + 1, (shape[1] - 78) // 5 + 1)
        # the README's layout: output (a, b) is the pose at input pixel (5 a + 39, 5 b + 35), heading +column
        a, b = np.meshgrid(np.arange(probability.shape[2]), np.arange(probability.shape[3]), indexing="ij")
        want = dense_poses(model, GEOMETRY, heights[1, 0], 5 * a.ravel() + 39, 5 * b.ravel() + 35, 0.0)
        np.testing.assert_allclose(probability[1, 0].ravel(), want, atol=1e-4, rtol=0)
        assert probability.std() > 0.05


def test_trav_export_writes_a_dense_model_and_refuses_others(tmp_path, capsys):
    pytest.importorskip("onnx")
    save_checkpoint(tmp_path / "dense.pt", spread_model(), META)
    assert cli.main(["export", str(tmp_path / "dense.pt"), "--out", str(tmp_path / "dense.onnx")]) == 0
    assert (tmp_path / "dense.onnx").stat().st_size > 100_000
    assert "(5 a + 39, 5 b + 35)" in capsys.readouterr().out
    save_checkpoint(
        tmp_path / "patches.pt", build_model("microresnet-7x7"), {**META, "architecture": "microresnet-7x7"}
    )
    assert cli.main(["export", str(tmp_path / "patches.pt"), "--out", str(tmp_path / "no.onnx")]) == cli.EXIT_USAGE
    error = capsys.readouterr().err
    assert "patches.pt: a microresnet-7x7 model has no dense evaluation" in error and "\n" == error[-1]
    assert not (tmp_path / "no.onnx").exists()


def session_metadata(path) -> dict:
    import onnxruntime as ort

    return dict(ort.InferenceSession(str(path), providers=["CPUExecutionProvider"]).get_modelmeta().custom_metadata_map)
