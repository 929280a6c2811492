"""Which precision the network runs in when a ``Planner`` samples.

    "auto"  bf16 autocast where the hardware runs bf16 natively (a CPU with AMX or AVX512-BF16
            under oneDNN, a CUDA device with bf16), fp32 elsewhere;
    "bf16"  bf16 autocast (on request, also where it is emulated and slow);
    "32"    no autocast: the network runs in the planner's own dtype.

Autocast covers the network only: the frame maps and the local geometry run inside
``frames.base.full_precision``, the prior, the Euler update and the endpoint pins outside the
field call, so waypoints stay float32. A float64 planner is never autocast ("auto" resolves to
"64"; asking it for "bf16" is an error), so float64 tests see exactly float64 arithmetic.
"""
from __future__ import annotations

import contextlib
import functools
from pathlib import Path

import torch

PRECISIONS = ("auto", "32", "bf16")


def check_precision(precision) -> str:
    """The precision as one of ``PRECISIONS``; ValueError otherwise."""
    p = str(precision)
    if p not in PRECISIONS:
        raise ValueError(f"precision must be one of {', '.join(PRECISIONS)}, got {precision!r}")
    return p


def cpu_flags() -> frozenset:
    """The CPU's feature flags from /proc/cpuinfo (empty where there is none)."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return frozenset()
    for line in text.splitlines():
        if line.startswith("flags"):
            return frozenset(line.split(":", 1)[1].split())
    return frozenset()


@functools.lru_cache(maxsize=None)
def native_bf16(device_type: str, index: int | None = None) -> bool:
    """Whether ``device`` runs bf16 matmuls natively (the condition of the "auto" fast path)."""
    if device_type == "cpu":
        return torch.backends.mkldnn.is_available() and bool({"amx_bf16", "avx512_bf16"} & cpu_flags())
    if device_type == "cuda":
        return torch.cuda.is_available() and torch.cuda.is_bf16_supported()
    return False


def resolve_precision(precision: str, device: torch.device, dtype: torch.dtype) -> str:
    """What ``precision`` means for a planner on ``device`` with parameters of ``dtype``:
    "bf16", "32" or "64"."""
    p = check_precision(precision)
    if dtype == torch.float64:
        if p == "bf16":
            raise ValueError("precision 'bf16' needs a float32 planner; this one is float64 "
                             "(use precision '32' or 'auto', or planner.float())")
        return "64"
    if p == "auto":
        return "bf16" if native_bf16(device.type, device.index) else "32"
    return p


def network_autocast(resolved: str, device: torch.device):
    """The autocast context for a resolved precision (a no-op unless "bf16")."""
    if resolved == "bf16":
        return torch.autocast(device_type=device.type, dtype=torch.bfloat16)
    return contextlib.nullcontext()
