"""Traversability estimators: MicroResNet variants (the thesis) and the CNN of
Chavez-Garcia et al. (2018), and the dense family (``dense-...``, networks whose patch answers
also come out of one pass over a whole map), built by name with :func:`build_model` from the registry
:data:`ARCHITECTURES` (name -> builder).

MicroResNet: a gate convolution (7x7 stride 2, or 3x3 stride 1) to 16 channels, then one
pre-activated basic block per stage (16->32, 32->64, 64->128, each halving the resolution),
optionally with squeeze-excitation (ratio 4), LeakyReLU 0.1, 1x1 conv + BN shortcuts,
adaptive average pooling and a linear head: 2 logits for classification, 1 value for
regression. Input: (N, 1, H, W) patches in metres relative to the robot.

The registry is light on purpose: it imports no torch (each builder imports the networks of
:mod:`.networks` when it runs), so that the Snakefile, which validates the config's
architecture names against it at every DAG build, does not pay torch's second of import.
"""

from __future__ import annotations

TASK_OUTPUTS = {"classification": 2, "regression": 1}


# -- the architectures by name: a generic builder per family, one public builder per name
# (the way torchvision's models/resnet.py writes its variants), each (task, input_size) -> model


def _outputs(task: str) -> int:
    if task not in TASK_OUTPUTS:
        raise ValueError(f"unknown task {task!r} (known: {', '.join(TASK_OUTPUTS)})")
    return TASK_OUTPUTS[task]


def _microresnet(gate: int, se: bool, task: str, width: int = 16):
    from .networks import MicroResNet

    # the input size does not matter: adaptive pooling before the head
    channels = (width, 2 * width, 4 * width, 8 * width)
    return MicroResNet(gate=gate, se=se, outputs=_outputs(task), channels=channels)


def microresnet_7x7_se(task: str = "classification", input_size: int = 78):
    """MicroResNet with a 7x7 stride-2 gate and squeeze-excitation (the thesis's best)."""
    return _microresnet(7, True, task)


def microresnet_7x7(task: str = "classification", input_size: int = 78):
    """MicroResNet with a 7x7 stride-2 gate, no squeeze-excitation."""
    return _microresnet(7, False, task)


def microresnet_3x3_se(task: str = "classification", input_size: int = 78):
    """MicroResNet with a 3x3 stride-1 gate and squeeze-excitation."""
    return _microresnet(3, True, task)


def microresnet_3x3(task: str = "classification", input_size: int = 78):
    """MicroResNet with a 3x3 stride-1 gate, no squeeze-excitation."""
    return _microresnet(3, False, task)


def microresnet_7x7_se_w12(task: str = "classification", input_size: int = 78):
    """microresnet-7x7-se at three quarters of the width (12-24-48-96 channels): 1.6 times as
    many samples a second in float32 on a CPU."""
    return _microresnet(7, True, task, width=12)


def microresnet_7x7_se_w8(task: str = "classification", input_size: int = 78):
    """microresnet-7x7-se at half the width (8-16-32-64 channels): a quarter of the parameters,
    three times as many samples a second in float32 on a CPU."""
    return _microresnet(7, True, task, width=8)


def original(task: str = "classification", input_size: int = 78):
    """The CNN of Chavez-Garcia et al. (2018), its first fully connected layer sized for
    patches of ``input_size`` px."""
    from .networks import OriginalCNN

    return OriginalCNN(input_size, _outputs(task))


def _dense_microresnet(task: str, input_size: int, **widths):
    from .networks import DenseMicroResNet

    return DenseMicroResNet(outputs=_outputs(task), size=input_size, **widths)


def dense_microresnet(task: str = "classification", input_size: int = 78):
    """A MicroResNet for dense evaluation (issue 23): valid convolutions, a zero-sum first
    layer (blind to a constant height offset), one stride of 5 px; slid over a whole map it
    gives every pose of a 5 px grid its patch answer in one pass (:mod:`traversability.dense`).
    238,482 parameters at 78 px (MicroResNet-7x7-SE: 314,282)."""
    return _dense_microresnet(task, input_size)


def dense_microresnet_w8(task: str = "classification", input_size: int = 78):
    """dense-microresnet at half its width (stem 8 -> 24, blocks 24-32-40 channels): 59,978
    parameters at 78 px, a third of the dense evaluation's cost and three times as many
    training samples a second on a CPU."""
    return _dense_microresnet(task, input_size, stem=(8, 24), channels=(24, 32, 40))


ARCHITECTURES = {
    "microresnet-7x7-se": microresnet_7x7_se,
    "microresnet-7x7": microresnet_7x7,
    "microresnet-3x3-se": microresnet_3x3_se,
    "microresnet-3x3": microresnet_3x3,
    "microresnet-7x7-se-w12": microresnet_7x7_se_w12,
    "microresnet-7x7-se-w8": microresnet_7x7_se_w8,
    "original": original,
    "dense-microresnet": dense_microresnet,
    "dense-microresnet-w8": dense_microresnet_w8,
}


def build_model(name: str, task: str = "classification", input_size: int = 78):
    """The architecture ``name`` (a key of ARCHITECTURES) with the head of ``task``, for
    patches of ``input_size`` px."""
    if name not in ARCHITECTURES:
        raise ValueError(f"unknown architecture {name!r} (known: {', '.join(ARCHITECTURES)})")
    return ARCHITECTURES[name](task, input_size)


def count_parameters(model) -> int:
    return sum(p.numel() for p in model.parameters())
