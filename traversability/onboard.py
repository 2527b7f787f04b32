"""The estimator on the robot: a robot-centred local height map in, per-heading and
orientation-free probabilities out (:func:`local_map`), and the dense network as an ONNX file
for a runtime without Python (:func:`export_onnx`).

A ROS 2 node (or an elevation_mapping_cupy plugin) calls :func:`local_map` on every new local
map; the README shows the loop. The map is the robot's: row 0 is the +y edge (north in the
world frame, the map's "up"), column 0 the −x edge, at the model's resolution, NaN where the
map has no height. Heading k faces ``k * 2 pi / headings`` counter-clockwise from the map's +x
axis, as everywhere in the package (:mod:`traversability.travmap`).
"""

from __future__ import annotations

import copy
import warnings
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from .dense import dense_capable, dense_grid
from .errors import InputError
from .inference import baked
from .io import atomic_path
from .models.networks import DenseLogits
from .patches import PatchGeometry
from .travmap import orientation_free, traversability_map


def local_map(
    model,
    meta: dict,
    heights: np.ndarray,
    resolution: float,
    headings: int = 4,
    stride: int | None = None,
    device=None,
    precision: str = "float32",
    source: str = "local map",
) -> dict:
    """Traversability of a robot-centred local map, for every heading and whatever the heading.

    ``heights``: (rows, cols) metres at ``resolution`` m/px (the model's: InputError naming
    ``source`` otherwise), NaN on holes (cells without a height). Returns
    :func:`traversability.travmap.traversability_map`'s dict (``probability`` float32
    (headings, len(rows), len(cols)) on the grid ``rows``, ``cols`` of ``stride`` px, NaN where
    the patch leaves the map or reads a hole; ``yaws``) plus ``minimum`` (len(rows), len(cols)),
    the orientation-free minimum over the headings (NaN where any is). ``stride``: default the
    dense network's own (5 px, 10 cm at 2 cm/px: one pass per heading). Runs the dense engine
    for a dense network, the per-patch engine otherwise (much slower)."""
    if stride is None:
        stride = dense_grid(model)[0] if dense_capable(model) else 5
    result = traversability_map(
        model,
        meta,
        np.asarray(heights, dtype=np.float32),
        resolution,
        headings=headings,
        stride=stride,
        device=device,
        precision=precision,
        source=source,
    )
    result["minimum"] = orientation_free(result["probability"])
    return result


class OnnxDense(nn.Module):
    """The exported function: heights (N, 1, H, W) metres, the heading to +column, any offset
    -> probability of traversable (N, 1, h, w) on the network's grid. It first shifts the map
    by the pose sensor's fraction of a pixel (bilinearly: for Krock the mean of each pair of
    rows), as the crops do, so that the output at (a, b) is the pose at input pixel
    (stride a + row0, stride b + col0) (see :func:`onnx_layout`)."""

    def __init__(self, model: nn.Module, geometry: PatchGeometry):
        super().__init__()
        self.dense = DenseLogits(model, geometry.size)
        phi_row, phi_col = (-geometry.sensor_row) % 1.0, (-geometry.sensor_col) % 1.0
        # warpAffine's weights are in 1/32 px; so are these
        phi_row, phi_col = round(phi_row * 32) / 32, round(phi_col * 32) / 32
        rows = [1 - phi_row, phi_row] if phi_row else [1.0]
        cols = [1 - phi_col, phi_col] if phi_col else [1.0]
        self.register_buffer("shift", torch.tensor(rows)[:, None] * torch.tensor(cols)[None, :])
        self.shifted = bool(phi_row or phi_col)
        self.classifier = int(getattr(model, "outputs", 0) or model.fc.out_features) == 2

    def forward(self, heights):
        x = heights - heights.mean(dim=(2, 3), keepdim=True)  # the network ignores a constant
        if self.shifted:
            x = F.conv2d(x, self.shift[None, None])
        logits = self.dense(x)
        return torch.softmax(logits, 1)[:, 1:2] if self.classifier else logits[:, :1]


def onnx_layout(model, meta: dict) -> dict:
    """The exported network's layout: the patch ``size``, its ``stride`` and, for output
    (a, b), the input pixel of its pose: (stride a + ``row0``, stride b + ``col0``)."""
    geometry = PatchGeometry.from_dict(meta["patch"])
    stride, _ = dense_grid(model)
    phi_row, phi_col = (-geometry.sensor_row) % 1.0, (-geometry.sensor_col) % 1.0
    return {
        "size": geometry.size,
        "stride": stride,
        "row0": int(round(geometry.sensor_row + phi_row)),
        "col0": int(round(geometry.sensor_col + phi_col)),
        "resolution": geometry.resolution,
    }


def export_onnx(model, meta: dict, path, opset: int = 18, source: str = "model") -> dict:
    """Write the dense network of ``model`` (a :func:`dense_capable` classifier) to ``path``
    as ONNX: input ``heights`` float32 (N, 1, H, W), output ``probability`` float32 (N, 1,
    (H - 1 - size) // stride + 1, (W - size) // stride + 1) for Krock's geometry (the row shift
    takes one row); N, H and W dynamic. Returns :func:`onnx_layout`, also stored in the file's
    metadata. InputError naming ``source`` for a model without a dense evaluation."""
    if not dense_capable(model):
        raise InputError(
            f"{source}: a {meta.get('architecture')} model has no dense evaluation; "
            "export needs a dense network (e.g. training.architecture: dense-microresnet)"
        )
    geometry = PatchGeometry.from_dict(meta["patch"])
    net = OnnxDense(baked(copy.deepcopy(model)).eval(), geometry).eval()
    layout = onnx_layout(model, meta)
    size = geometry.size
    example = torch.zeros(1, 1, size + 1 + 2 * layout["stride"], size + 3 * layout["stride"])
    with atomic_path(path) as tmp, warnings.catch_warnings():
        # the TorchScript exporter (dynamo=False) takes dynamic H and W from dynamic_axes as they
        # are; torch marks it deprecated in favour of the dynamo exporter
        warnings.simplefilter("ignore", DeprecationWarning)
        torch.onnx.export(
            net,
            (example,),
            str(tmp),
            input_names=["heights"],
            output_names=["probability"],
            dynamic_axes={"heights": {0: "batch", 2: "rows", 3: "cols"}, "probability": {0: "batch", 2: "h", 3: "w"}},
            opset_version=opset,
            dynamo=False,
        )
        import onnx

        proto = onnx.load(str(tmp))
        for key, value in {**layout, "architecture": meta.get("architecture", "")}.items():
            entry = proto.metadata_props.add()
            entry.key, entry.value = key, str(value)
        onnx.save(proto, str(tmp))
    return layout


def export_checkpoint(model_path, out) -> dict:
    """:func:`export_onnx` of the classifier checkpoint at ``model_path`` to ``out``."""
    from .inference import load_checkpoint

    model, meta = load_checkpoint(model_path)
    if meta.get("task") != "classification":
        raise InputError(f"{model_path}: a {meta.get('task')} model; export needs a classification model")
    return export_onnx(model, meta, Path(out), source=str(model_path))
