"""The networks of :mod:`traversability.models`: MicroResNet's blocks and the CNN of
Chavez-Garcia et al. (2018), as torch modules (built by name through the registry in
:mod:`traversability.models`)."""

from __future__ import annotations

import torch
from torch import nn
from torch.nn.utils import parametrize


class SqueezeExcitation(nn.Module):
    def __init__(self, channels: int, ratio: int = 4):
        super().__init__()
        self.fc = nn.Sequential(
            nn.Linear(channels, channels // ratio),
            nn.ReLU(inplace=True),
            nn.Linear(channels // ratio, channels),
            nn.Sigmoid(),
        )

    def forward(self, x):
        weights = self.fc(x.mean(dim=(2, 3)))
        return x * weights[:, :, None, None]


class PreActBlock(nn.Module):
    """BN - LeakyReLU - conv3x3(stride) - BN - LeakyReLU - conv3x3 (+ SE), plus a shortcut."""

    def __init__(self, in_channels: int, out_channels: int, stride: int = 2, se: bool = False):
        super().__init__()
        self.bn1 = nn.BatchNorm2d(in_channels)
        self.conv1 = nn.Conv2d(in_channels, out_channels, 3, stride, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(out_channels)
        self.conv2 = nn.Conv2d(out_channels, out_channels, 3, 1, 1, bias=False)
        self.act = nn.LeakyReLU(0.1, inplace=True)
        self.se = SqueezeExcitation(out_channels) if se else nn.Identity()
        self.shortcut = nn.Sequential(
            nn.Conv2d(in_channels, out_channels, 1, stride, bias=False), nn.BatchNorm2d(out_channels)
        )

    def forward(self, x):
        out = self.act(self.bn1(x))
        out = self.conv1(out)
        out = self.conv2(self.act(self.bn2(out)))
        return self.se(out) + self.shortcut(x)


class MicroResNet(nn.Module):
    # trains faster in channels-last memory in float32 (see
    # traversability.training.memory_format): 600-800 samples/s against 520-555 contiguous
    channels_last_training = True

    def __init__(self, gate: int = 7, se: bool = True, outputs: int = 2, channels: tuple[int, ...] = (16, 32, 64, 128)):
        super().__init__()
        stride = 2 if gate == 7 else 1
        self.gate = nn.Conv2d(1, channels[0], gate, stride, gate // 2, bias=False)
        self.gate_bn = nn.BatchNorm2d(channels[0])
        self.layers = nn.Sequential(*[PreActBlock(a, b, 2, se) for a, b in zip(channels[:-1], channels[1:])])
        self.act = nn.LeakyReLU(0.1, inplace=True)
        self.pool = nn.AdaptiveAvgPool2d(1)
        self.fc = nn.Linear(channels[-1], outputs)

    def features(self, x):
        """Last convolutional feature maps (N, 128, h, w) (Grad-CAM hooks here)."""
        return self.layers(self.gate_bn(self.gate(x)))

    def embed(self, x):
        """The 128-d pooled features fed to the head."""
        return torch.flatten(self.pool(self.act(self.features(x))), 1)

    def forward(self, x):
        return self.fc(self.embed(x))


class OriginalCNN(nn.Module):
    """Chavez-Garcia et al.: conv3x3(1->5), conv3x3(5->5), max-pool 2, conv3x3(5->5), each
    BN + ReLU, FC 128, dropout, FC out. Its size depends on the input size.

    The convolutions keep the resolution (padding 1) and have no bias (the batch norm after
    each has one): exactly the 974,351 parameters the thesis gives at 78 x 78 (495 in the
    convolutions, 30 in the batch norms, 5 x 39 x 39 x 128 + 128 in FC 128, 258 in the head).
    """

    # its backward pass is slower in channels-last memory in float32 (see
    # traversability.training.memory_format): 571 samples/s contiguous, 331 channels-last
    channels_last_training = False

    def __init__(self, input_size: int = 78, outputs: int = 2):
        super().__init__()

        def conv(a, b):
            return [nn.Conv2d(a, b, 3, padding=1, bias=False), nn.BatchNorm2d(b), nn.ReLU(inplace=True)]

        self.conv = nn.Sequential(*conv(1, 5), *conv(5, 5), nn.MaxPool2d(2), *conv(5, 5))
        side = input_size // 2
        self.head = nn.Sequential(nn.Flatten(), nn.Linear(5 * side * side, 128), nn.ReLU(inplace=True), nn.Dropout(0.5))
        self.fc = nn.Linear(128, outputs)

    def features(self, x):
        return self.conv(x)

    def embed(self, x):
        return self.head(self.conv(x))

    def forward(self, x):
        return self.fc(self.embed(x))


class Ensemble(nn.Module):
    """The average of several trained models of one task, optionally over each patch and its
    left-right mirror too (test-time augmentation).

    Classification: the members' softmax probabilities are averaged and returned as their
    logarithm, so that softmax of the output gives the mean probability exactly (log-softmax
    rows sum to one in probability); regression: the mean of the members' outputs. The mirror
    reverses a patch's rows, the lateral axis (as :mod:`traversability.augment` does): for a
    left-right symmetric robot it sees the same terrain, so averaging it costs no accuracy and
    halves the variance of what a model learned about one side.

    An average of several models has no one feature space: interpretation (Grad-CAM, the
    feature-space PCA) reads its first member (:func:`traversability.inference.interpretable`).
    """

    def __init__(self, members: list[nn.Module], outputs: int, mirror: bool = False):
        super().__init__()
        if not members:
            raise ValueError("an ensemble needs at least one member")
        self.members = nn.ModuleList(members)
        self.outputs = outputs
        self.mirror = mirror

    def forward(self, x):
        views = [x, x.flip(-2)] if self.mirror else [x]
        outs = [member(view) for member in self.members for view in views]
        if self.outputs == 2:
            probability = torch.stack([out.softmax(1) for out in outs]).mean(0)
            return probability.clamp_min(1e-12).log()
        return torch.stack(outs).mean(0)


# -- networks made for dense evaluation: one pass over a whole map gives every pose's answer


class ZeroSum(nn.Module):
    """A parametrization (``torch.nn.utils.parametrize``) that makes every output channel's
    kernel sum to zero: the convolution then ignores a constant added to its input, exactly
    (up to float rounding), however it was trained."""

    def forward(self, weight):
        return weight - weight.mean(dim=(1, 2, 3), keepdim=True)


class ValidBlock(nn.Module):
    """BN - LeakyReLU - conv3x3 - BN - LeakyReLU - conv3x3, both without padding, plus the
    input cropped by 2 px a side (through a 1x1 conv + BN where the channels change): a
    pre-activated basic block whose every output depends on its 5x5 input window only, so
    that it slides over a map as it runs on a patch."""

    def __init__(self, in_channels: int, out_channels: int):
        super().__init__()
        self.bn1 = nn.BatchNorm2d(in_channels)
        self.conv1 = nn.Conv2d(in_channels, out_channels, 3, bias=False)
        self.bn2 = nn.BatchNorm2d(out_channels)
        self.conv2 = nn.Conv2d(out_channels, out_channels, 3, bias=False)
        self.act = nn.LeakyReLU(0.1, inplace=True)
        if in_channels == out_channels:
            self.shortcut = nn.Identity()
        else:
            self.shortcut = nn.Sequential(
                nn.Conv2d(in_channels, out_channels, 1, bias=False), nn.BatchNorm2d(out_channels)
            )

    def forward(self, x):
        out = self.conv1(self.act(self.bn1(x)))
        out = self.conv2(self.act(self.bn2(out)))
        return out + self.shortcut(x[:, :, 2:-2, 2:-2])


class DenseMicroResNet(nn.Module):
    """A MicroResNet made for dense evaluation (issue 23): its answer for a patch is a
    function of the patch alone that also slides over a whole map.

    * no zero padding anywhere (valid convolutions), so an output reads nothing outside its
      window;
    * the first convolution's kernels sum to zero (:class:`ZeroSum`), so the network ignores a
      constant height offset: heights relative to the robot's ground need no per-pose
      subtraction;
    * one stride, 5 px, in the second layer (10 cm at 2 cm/px): slid over a map, it gives one
      output every 5 px in rows and columns, the poses of a 10 cm grid;
    * the head is an average pool (stride 1) and a linear layer applied per position (1x1).

    Layers: conv3x3 (1 -> stem[0], zero-sum) - BN - LeakyReLU - conv5x5 stride 5 (-> stem[1]) -
    BN, then one :class:`ValidBlock` per entry of ``channels`` (each -4 cells of the 5 px grid),
    LeakyReLU, average pool over the cells left, linear. For patches of ``size`` px the network
    reads their first :attr:`window` rows and columns, ``2 + 5 * ((size - 2) // 5)`` px (77 of
    the 78 px patch: 15 -> 11 -> 7 -> 3 cells, pooled to 1).

    ``dense(x)``: (N, 1, H, W) heights -> (N, outputs, (H - window) // 5 + 1, (W - window) // 5 + 1),
    the output at (a, b) the network's answer for the window ``x[..., 5a : 5a + window, 5b :
    5b + window]``; ``forward(x)`` on (N, 1, size, size) patches is the same computation on
    their one window.
    """

    stride = 5
    # trains at about half the speed in channels-last memory in float32 (see
    # traversability.training.memory_format): 1,100-1,350 samples/s contiguous, 650 channels-last
    channels_last_training = False

    def __init__(
        self,
        outputs: int = 2,
        size: int = 78,
        stem: tuple[int, int] = (16, 48),
        channels: tuple[int, ...] = (48, 64, 80),
    ):
        super().__init__()
        cells = (size - 2) // self.stride
        self.pool_cells = cells - 4 * len(channels)
        if self.pool_cells < 1:
            raise ValueError(
                f"a DenseMicroResNet of {len(channels)} blocks needs patches of at least "
                f"{2 + self.stride * (4 * len(channels) + 1)} px, not {size}"
            )
        self.window = 2 + self.stride * cells
        self.gate = nn.Conv2d(1, stem[0], 3, bias=False)
        parametrize.register_parametrization(self.gate, "weight", ZeroSum())
        self.gate_bn = nn.BatchNorm2d(stem[0])
        self.act = nn.LeakyReLU(0.1, inplace=True)
        self.stem = nn.Conv2d(stem[0], stem[1], self.stride, self.stride, bias=False)
        self.stem_bn = nn.BatchNorm2d(stem[1])
        widths = (stem[1], *channels)
        self.layers = nn.Sequential(*[ValidBlock(a, b) for a, b in zip(widths[:-1], widths[1:])])
        self.pool = nn.AvgPool2d(self.pool_cells, stride=1)
        self.fc = nn.Linear(widths[-1], outputs)

    def features(self, x):
        """Last convolutional feature maps (N, channels[-1], cells, cells) of patches (N, 1, size,
        size) (Grad-CAM hooks here)."""
        x = x[:, :, : self.window, : self.window]
        return self.layers(self.stem_bn(self.stem(self.act(self.gate_bn(self.gate(x))))))

    def dense(self, x):
        """The logits of every window of ``x`` at a step of 5 px (see the class)."""
        maps = self.layers(self.stem_bn(self.stem(self.act(self.gate_bn(self.gate(x))))))
        pooled = self.pool(self.act(maps))
        return self.fc(pooled.permute(0, 2, 3, 1)).permute(0, 3, 1, 2)

    def embed(self, x):
        """The pooled features fed to the head."""
        return torch.flatten(self.pool(self.act(self.features(x))), 1)

    def forward(self, x):
        return self.fc(self.embed(x))


class DenseLogits(nn.Module):
    """A dense-capable network (or an :class:`Ensemble` of them) as a module whose forward is
    its dense evaluation: (N, 1, H, W) heights -> (N, outputs, (H - size) // stride + 1,
    (W - size) // stride + 1), the output at (a, b) the answer for the patch of ``size`` px
    whose top-left pixel is (stride a, stride b) (the rows and columns past the last whole
    patch are not read).

    An ensemble's output is, as its forward's, the log of the mean probability over its
    members (and, with ``mirror``, over the patches mirrored left-right: the map's rows
    reversed, which lines up with the patches because the input is cut to whole patches)."""

    def __init__(self, model: nn.Module, size: int):
        super().__init__()
        self.model = model
        self.size = int(size)
        self.stride, self.window = dense_grid(model)

    def forward(self, x):
        model, size, stride = self.model, self.size, self.stride
        rows = size + stride * ((x.shape[-2] - size) // stride)
        cols = size + stride * ((x.shape[-1] - size) // stride)
        x = x[:, :, :rows, :cols]
        if not isinstance(model, Ensemble):
            return model.dense(x)
        outs = []
        for member in model.members:
            outs.append(member.dense(x))
            if model.mirror:
                # the mirrored patch reads the last window rows of its patch, which the
                # reversed map's windows are, at the same step (size - window < stride)
                outs.append(member.dense(x.flip(-2)).flip(-2))
        if model.outputs == 2:
            probability = torch.stack([out.softmax(1) for out in outs]).mean(0)
            return probability.clamp_min(1e-12).log()
        return torch.stack(outs).mean(0)


def dense_capable(model: nn.Module) -> bool:
    """True for a network with a dense evaluation (``dense``, ``stride``, ``window``), and for
    an :class:`Ensemble` whose members all have one, with one stride and window."""
    if isinstance(model, Ensemble):
        members = list(model.members)
        return all(dense_capable(m) for m in members) and len({(m.stride, m.window) for m in members}) == 1
    return callable(getattr(model, "dense", None)) and hasattr(model, "stride") and hasattr(model, "window")


def dense_grid(model: nn.Module) -> tuple[int, int]:
    """(stride, window) in px of a :func:`dense_capable` model."""
    net = model.members[0] if isinstance(model, Ensemble) else model
    return int(net.stride), int(net.window)
