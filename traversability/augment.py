"""Label-preserving augmentation of patch batches (no rotations and no flip along the heading:
a wall ahead must stay ahead). After the thesis: dropout flattens random pixels, coarse dropout
flattens small regions, and simplex-noise ground is added, gentler on traversable patches than
on the rest. Past the thesis, optionally: the left-right mirror about the heading axis (the
patch's rows reversed), which preserves the label of a left-right symmetric robot; and the
errors of the elevation maps that users run the estimator on (drone DEMs, a robot's local map),
which leave the ground the robot walks, and so the label, as it was:

* **map noise**: every cell off by Gaussian noise of a standard deviation drawn per patch,
  white or in blocks of a few pixels (a coarser sensor's cells), and the patch made relative
  to the *noisy* height under the pose sensor, as cropping a noisy map makes it (so the whole
  patch is offset by the noise there too);
* **registration steps**: one side of a random line raised or lowered by a few centimetres, as
  two scans stitched slightly out of register leave it;
* **filled gaps**: blobs of missing cells filled with the smoothed heights around them, as a
  map's inpainting fills the shadows behind obstacles.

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
    # the elevation map's own errors (0 by default: a spec without them augments as before)
    p_map_noise: float = 0.0  # share of patches given per-cell map noise
    map_noise: tuple = (0.0, 0.05)  # its standard deviation (m), drawn per patch
    map_noise_cell: tuple = (1, 3)  # side of the blocks of equal noise (px): 1 is white noise
    p_map_step: float = 0.0  # share of patches given a registration step
    map_step: tuple = (0.0, 0.03)  # its height (m), either sign
    p_map_gap: float = 0.0  # share of patches given filled gaps
    map_gap: tuple = (0.02, 0.15)  # share of the patch missing
    map_gap_cell: tuple = (3, 8)  # side of the missing blobs (px)
    map_gap_smoothing: int = 9  # side of the box filter whose heights fill a gap (px)

    @classmethod
    def from_config(cls, config: dict | None):
        if not config:
            return None
        fields = cls.__dataclass_fields__
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in config.items() if k in fields})


class Augmenter:
    """``sensor``: the (row, column) of the pose sensor in the patch, fractional
    (:class:`traversability.patches.PatchGeometry`'s ``sensor_row``, ``sensor_col``): the map
    errors are made relative to the height there, as the crop makes the map's heights. By
    default the left-middle of the patch."""

    def __init__(self, spec: AugmentSpec, size: int, resolution: float, seed: int = 0, device="cpu", sensor=None):
        self.spec = spec
        self.sensor = (size / 2 - 0.5, 0.0) if sensor is None else (float(sensor[0]), float(sensor[1]))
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
        # the map's errors come last: they are what the sensor adds to the ground as it is
        if spec.p_map_gap > 0:
            x = self._map_gaps(x)
        if spec.p_map_step > 0:
            x = self._map_steps(x)
        if spec.p_map_noise > 0:
            x = self._map_noise(x)
        return x

    def _picked(self, n: int, p: float, device) -> torch.Tensor:
        return (torch.rand(n, generator=self.generator) < p).to(device)

    def _relative(self, error: torch.Tensor) -> torch.Tensor:
        """``error`` (N, 1, H, W) less its bilinear value at the pose sensor: the crop makes
        every height relative to the (erroneous) map height under the sensor."""
        h, w = error.shape[-2:]
        row, col = self.sensor
        r0, c0 = min(max(int(row // 1), 0), h - 2), min(max(int(col // 1), 0), w - 2)
        fr, fc = min(max(row - r0, 0.0), 1.0), min(max(col - c0, 0.0), 1.0)
        window = error[..., r0 : r0 + 2, c0 : c0 + 2]
        weights = torch.tensor(
            [[(1 - fr) * (1 - fc), (1 - fr) * fc], [fr * (1 - fc), fr * fc]], dtype=error.dtype, device=error.device
        )
        return error - (window * weights).sum(dim=(-2, -1), keepdim=True)

    def _map_noise(self, x: torch.Tensor) -> torch.Tensor:
        spec, n, device = self.spec, x.shape[0], x.device
        h, w = x.shape[-2:]
        sigma = self._uniform(n, spec.map_noise, device) * self._picked(n, spec.p_map_noise, device)
        cell = int(torch.randint(spec.map_noise_cell[0], spec.map_noise_cell[1] + 1, (1,), generator=self.generator))
        # blocks of equal noise (the cells of a coarser map), laid at a random phase
        extra = int(cell > 1)
        noise = torch.randn((n, 1, -(-h // cell) + extra, -(-w // cell) + extra), generator=self.generator)
        top, left = (int(v) for v in torch.randint(cell, (2,), generator=self.generator))
        index = sigma.nonzero().squeeze(1)
        if len(index) == 0:
            return x
        noise = noise[index.cpu()].to(device)
        noise = F.interpolate(noise, scale_factor=cell, mode="nearest") if cell > 1 else noise
        noise = noise[..., top : top + h, left : left + w] * sigma[index][:, None, None, None]
        return _added(x, index, self._relative(noise))

    def _map_steps(self, x: torch.Tensor) -> torch.Tensor:
        spec, n, device = self.spec, x.shape[0], x.device
        h, w = x.shape[-2:]
        height = self._uniform(n, spec.map_step, device) * torch.where(
            torch.rand(n, generator=self.generator) < 0.5, -1.0, 1.0
        ).to(device)
        height = height * self._picked(n, spec.p_map_step, device)
        # a line at a random angle through a random point of the patch
        angle = (2 * torch.pi * torch.rand(n, generator=self.generator)).to(device)
        row0 = (h * torch.rand(n, generator=self.generator)).to(device)
        col0 = (w * torch.rand(n, generator=self.generator)).to(device)
        index = height.nonzero().squeeze(1)
        if len(index) == 0:
            return x
        height, angle, row0, col0 = height[index], angle[index], row0[index], col0[index]
        rows = torch.arange(h, device=device, dtype=x.dtype)[None, :, None]
        cols = torch.arange(w, device=device, dtype=x.dtype)[None, None, :]
        side = (cols - col0[:, None, None]) * torch.cos(angle)[:, None, None] + (
            rows - row0[:, None, None]
        ) * torch.sin(angle)[:, None, None]
        step = ((side > 0).to(x.dtype) * height[:, None, None])[:, None]
        return _added(x, index, self._relative(step))

    def _map_gaps(self, x: torch.Tensor) -> torch.Tensor:
        spec, n, device = self.spec, x.shape[0], x.device
        h, w = x.shape[-2:]
        rate = self._uniform(n, spec.map_gap, device)[:, None, None, None]
        cell = int(torch.randint(spec.map_gap_cell[0], spec.map_gap_cell[1] + 1, (1,), generator=self.generator))
        missing = torch.rand((n, 1, -(-h // cell), -(-w // cell)), generator=self.generator).to(device) < rate
        picked = self._picked(n, spec.p_map_gap, device)
        index = picked.nonzero().squeeze(1)
        if len(index) == 0:
            return x
        # the box filter only over the picked patches: over the whole batch it made one batch's
        # augmentation 157 ms instead of 58 (128 patches of 74 px, one thread)
        missing = F.interpolate(missing[index].float(), scale_factor=cell, mode="nearest")[..., :h, :w] > 0.5
        k, part = spec.map_gap_smoothing, x[index]
        smooth = _box_filter(part, k)
        error = torch.where(missing, smooth - part, torch.zeros_like(part))
        # where the sensor's own cell is filled, the patch is relative to the filled height
        return _added(x, index, self._relative(error))


def _box_filter(x: torch.Tensor, k: int) -> torch.Tensor:
    """The mean of each ``k`` x ``k`` window of ``x`` (N, 1, H, W), edges replicated: a box is
    separable, and each pass is a difference of running sums (in float64, so that they lose
    nothing), twice as fast as two passes of a 1-D convolution (oneDNN's kernels are slow on
    one channel) and 8 times as fast as avg_pool2d's k x k window, equal to them to float32
    rounding (1e-8 m)."""
    h, w = x.shape[-2:]
    padded = F.pad(x, (k // 2,) * 4, mode="replicate").double()
    sums = F.pad(padded.cumsum(-1), (1, 0))
    rows = sums[..., k:] - sums[..., :-k]
    sums = F.pad(rows.cumsum(-2), (0, 0, 1, 0))
    return ((sums[..., k:, :] - sums[..., :-k, :]) / (k * k)).to(x.dtype)[..., :h, :w]


def _added(x: torch.Tensor, index: torch.Tensor, error: torch.Tensor) -> torch.Tensor:
    """``x`` with ``error`` added to its patches ``index``: the map errors touch a share of a
    batch, and computing them over the picked patches only, not over zeros for the rest, made
    the steps 8 times and the gaps 2 times as fast; the same values either way."""
    out = x.clone()
    out[index] = x[index] + error
    return out
