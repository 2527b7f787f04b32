import hashlib

import pytest
import torch

from traversability import models
from traversability.models import ARCHITECTURES, build_model, count_parameters


@pytest.mark.parametrize(
    "name,params",
    [
        ("microresnet-7x7-se", 314_282),
        ("microresnet-7x7", 303_250),
        ("microresnet-3x3-se", 313_642),
        ("microresnet-3x3", 302_610),
    ],
)
def test_parameter_counts_match_the_thesis(name, params):
    assert count_parameters(build_model(name)) == params


def test_the_baseline_cnn_has_the_thesis_count_at_78_px():
    assert count_parameters(build_model("original", input_size=78)) == 974_351
    assert count_parameters(build_model("original", input_size=74)) == 877_071  # our Krock's patch


@pytest.mark.parametrize("size", [78, 73])
def test_output_shapes(size):
    x = torch.randn(3, 1, size, size)
    assert build_model("microresnet-7x7-se")(x).shape == (3, 2)
    assert build_model("microresnet-7x7-se", "regression")(x).shape == (3, 1)
    assert build_model("original", input_size=size)(x).shape == (3, 2)
    assert build_model("microresnet-7x7-se").embed(x).shape == (3, 128)


def test_unknown_names_fail():
    with pytest.raises(ValueError, match="unknown architecture"):
        build_model("resnet50")


# sha256 of the (key, shape) list of each architecture's state_dict at 78 px: checkpoints of
# earlier versions must keep loading
STATE_DICT_LAYOUT = {
    "microresnet-7x7-se": "11f14014be0e967a",
    "microresnet-7x7": "24f11fc67d421803",
    "microresnet-3x3-se": "91ef47f1a282ab0b",
    "microresnet-3x3": "fc187a833943a916",
    "microresnet-7x7-se-w12": "b45ae5c0131a4d6d",
    "microresnet-7x7-se-w8": "c7311faedd2946e4",
    "original": "03969673d800c198",
    "dense-microresnet": "6be398b885e02bdb",
    "dense-microresnet-w8": "4d63a446aa7e1acb",
}


@pytest.mark.parametrize("name", sorted(ARCHITECTURES))
def test_the_registry_builds_each_name_with_the_layout_checkpoints_have(name):
    layout = [(key, tuple(value.shape)) for key, value in build_model(name).state_dict().items()]
    assert hashlib.sha256(repr(layout).encode()).hexdigest()[:16] == STATE_DICT_LAYOUT[name]
    builder = getattr(models, name.replace("-", "_"))
    assert ARCHITECTURES[name] is builder
    torch.manual_seed(0)
    direct = builder("regression", 74)
    torch.manual_seed(0)
    by_name = build_model(name, "regression", 74)
    assert all(torch.equal(a, b) for a, b in zip(direct.state_dict().values(), by_name.state_dict().values()))


def test_unknown_tasks_fail_in_every_builder():
    for builder in ARCHITECTURES.values():
        with pytest.raises(ValueError, match="unknown task"):
            builder("segmentation", 78)
