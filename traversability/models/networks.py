"""The networks of :mod:`traversability.models`: MicroResNet's blocks and the CNN of
Chavez-Garcia et al. (2018), as torch modules (built by name through the registry in
:mod:`traversability.models`)."""

from __future__ import annotations

import torch
from torch import nn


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
