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

# torch is imported where a function needs it, and PRECISIONS (the torch dtypes) on first use
# (``__getattr__``): the Snakefile asks :func:`cpu_trains_in` how many threads a training
# takes, and every job parses the Snakefile, so that must not load torch
CHOICES = ("auto", "float32", "bfloat16")
CPU_BF16_FLAGS = ("amx_bf16", "avx512_bf16")


@functools.cache
def _dtypes() -> dict:
    import torch

    return {"float32": torch.float32, "bfloat16": torch.bfloat16}


def __getattr__(name):
    if name == "PRECISIONS":  # precision name -> torch dtype
        return _dtypes()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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


def cpu_native_bfloat16() -> bool:
    """True when this machine's CPU computes bfloat16 natively (AMX or AVX512-BF16)."""
    return any(flag in _cpu_flags() for flag in CPU_BF16_FLAGS)


def cpu_trains_in(precision: str) -> str:
    """``float32`` or ``bfloat16``: what ``precision`` (one of :data:`CHOICES`) resolves to on
    this machine's CPU, without torch."""
    if precision not in CHOICES:
        raise ValueError(f"unknown precision {precision!r} (known: {', '.join(CHOICES)})")
    if precision == "auto":
        return "bfloat16" if cpu_native_bfloat16() else "float32"
    return precision


def native_bfloat16(device) -> bool:
    """True when ``device`` computes bfloat16 natively (see the module docstring)."""
    import torch

    device = torch.device(device)
    if device.type == "cuda":
        return torch.cuda.is_available() and torch.cuda.is_bf16_supported()
    if device.type == "cpu":
        return cpu_native_bfloat16()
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
    import torch

    return torch.autocast(torch.device(device).type, dtype=_dtypes()[precision])
