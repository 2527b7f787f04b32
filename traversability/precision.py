"""Numeric precision of training and inference: the one place that decides when bfloat16 runs.

``auto`` means bfloat16 where the hardware computes it natively, float32 elsewhere:

* CUDA: GPUs that support bfloat16 (``torch.cuda.is_bf16_supported``, Ampere and later);
* CPU: x86 CPUs with AMX or AVX512-BF16 (Sapphire Rapids and later, Zen 4 and later), read
  from ``/proc/cpuinfo``. Elsewhere oneDNN would emulate bfloat16 and run slower than float32.

Training uses automatic mixed precision (``torch.autocast``: convolutions and matrix products
in bfloat16, weights, losses and optimiser state in float32, no loss scaling needed for
bfloat16); inference may cast the weights themselves.
"""

from __future__ import annotations

import contextlib
import functools
from pathlib import Path

import torch

PRECISIONS = {"float32": torch.float32, "bfloat16": torch.bfloat16}
CHOICES = ("auto", *PRECISIONS)
CPU_BF16_FLAGS = ("amx_bf16", "avx512_bf16")


@functools.cache
def _cpu_flags() -> frozenset[str]:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:  # not Linux
        return frozenset()
    for line in text.splitlines():
        if line.startswith("flags"):
            return frozenset(line.partition(":")[2].split())
    return frozenset()


def native_bfloat16(device) -> bool:
    """True when ``device`` computes bfloat16 natively (see the module docstring)."""
    device = torch.device(device)
    if device.type == "cuda":
        return torch.cuda.is_available() and torch.cuda.is_bf16_supported()
    if device.type == "cpu":
        return any(flag in _cpu_flags() for flag in CPU_BF16_FLAGS)
    return False


def resolve(precision: str, device) -> str:
    """``float32`` or ``bfloat16`` for ``precision`` (one of :data:`CHOICES`) on ``device``."""
    if precision not in CHOICES:
        raise ValueError(f"unknown precision {precision!r} (known: {', '.join(CHOICES)})")
    if precision == "auto":
        return "bfloat16" if native_bfloat16(device) else "float32"
    return precision


def autocast(device, precision: str):
    """Mixed-precision context for a forward pass in ``precision`` (resolved) on ``device``;
    a no-op for float32."""
    if precision == "float32":
        return contextlib.nullcontext()
    return torch.autocast(torch.device(device).type, dtype=PRECISIONS[precision])
