"""Label-preserving augmentation of patch batches (no rotations and no flip along the heading:
a wall ahead must stay ahead). After the thesis: dropout flattens random pixels, coarse dropout
flattens small regions, and simplex-noise ground is added, gentler on traversable patches than
on the rest. Past the thesis, optionally: the left-right mirror about the heading axis (the
patch's rows reversed), which preserves the label of a left-right symmetric robot.

Everything works on whole batches of tensors on the batch's device, so it costs little next
to the model on the CPU and on a GPU.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F

from .terrain import simplex


@dataclass(frozen=True)
class AugmentSpec:
    p_dropout: float = 0.8  # share of patches given dropout + coarse dropout
    dropout: tuple = (0.05, 0.1)  # share of pixels flattened
    coarse_dropout: tuple = (0.02, 0.1)  # share of coarse cells flattened
    coarse_cell: tuple = (2, 4)  # coarse cell side (px)
    p_noise: float = 0.7  # share of patches given simplex-noise ground
    noise_traversable: tuple = (0.005, 0.02)  # noise amplitude (m) on traversable patches
    noise_blocked: tuple = (0.01, 0.05)  # noise amplitude (m) on the others
    noise_images: int = 200
    noise_feature_sizes: tuple = (0.1, 0.3)  # metres
    p_mirror: float = 0.0  # share of patches mirrored left-right (rows reversed: the lateral axis)

    @classmethod
    def from_config(cls, config: dict | None):
        if not config:
            return None
        fields = cls.__dataclass_fields__
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in config.items() if k in fields})


class Augmenter:
    def __init__(self, spec: AugmentSpec, size: int, resolution: float, seed: int = 0, device="cpu"):
        self.spec = spec
        self.generator = torch.Generator(device="cpu").manual_seed(seed)
        rng = np.random.default_rng(seed)
        # a cache of unit-amplitude noise images: simplex noise is too slow to draw per batch
        images = []
        for _ in range(spec.noise_images):
            feature = rng.uniform(*spec.noise_feature_sizes)
            n = simplex((size, size), resolution, feature, int(rng.integers(1 << 30)))
            images.append(n / max(float(np.abs(n).max()), 1e-6))
        self.noise = torch.from_numpy(np.stack(images)).float().to(device)

    def _uniform(self, n: int, bounds, device) -> torch.Tensor:
        lo, hi = bounds
        return (lo + (hi - lo) * torch.rand(n, generator=self.generator)).to(device)

    def __call__(self, x: torch.Tensor, labels: torch.Tensor) -> torch.Tensor:
        """Augmented copy of ``x`` (N, 1, H, W) in metres relative to the robot."""
        spec, n, device = self.spec, x.shape[0], x.device
        h, w = x.shape[-2:]
        x = x.clone()
        pick = (torch.rand(n, generator=self.generator) < spec.p_dropout).to(device)
        if pick.any():
            rate = self._uniform(n, spec.dropout, device)[:, None, None, None]
            keep = torch.rand(x.shape, generator=self.generator).to(device) >= rate
            cell = int(torch.randint(spec.coarse_cell[0], spec.coarse_cell[1] + 1, (1,), generator=self.generator))
            coarse_rate = self._uniform(n, spec.coarse_dropout, device)[:, None, None, None]
            coarse = (
                torch.rand((n, 1, -(-h // cell), -(-w // cell)), generator=self.generator).to(device) >= coarse_rate
            )
            coarse = F.interpolate(coarse.float(), scale_factor=cell, mode="nearest")[..., :h, :w] > 0.5
            mask = keep & coarse | ~pick[:, None, None, None]
            x = torch.where(mask, x, torch.zeros_like(x))
        pick = (torch.rand(n, generator=self.generator) < spec.p_noise).to(device)
        if pick.any():
            index = torch.randint(len(self.noise), (n,), generator=self.generator).to(device)
            amplitude = torch.where(
                labels.to(device) == 1,
                self._uniform(n, spec.noise_traversable, device),
                self._uniform(n, spec.noise_blocked, device),
            )
            x = x + (self.noise[index] * (amplitude * pick)[:, None, None])[:, None]
        if spec.p_mirror > 0:  # (no draw otherwise: a spec without the mirror augments as before)
            pick = (torch.rand(n, generator=self.generator) < spec.p_mirror).to(device)
            x = torch.where(pick[:, None, None, None], x.flip(-2), x)
        return x
