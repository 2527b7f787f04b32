import pytest
import torch

from traversability.models import build_model, count_parameters


@pytest.mark.parametrize("name,params", [("microresnet-7x7-se", 314_282), ("microresnet-7x7", 303_250),
                                         ("microresnet-3x3-se", 313_642), ("microresnet-3x3", 302_610)])
def test_parameter_counts_match_the_thesis(name, params):
    assert count_parameters(build_model(name)) == params


def test_the_baseline_cnn_has_the_thesis_count_at_78_px():
    assert count_parameters(build_model("original", input_size=78)) == 974_351
    assert count_parameters(build_model("original", input_size=74)) == 877_071    # our Krock's patch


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
