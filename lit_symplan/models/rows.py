"""The plain trunk's layout: features as rows, (B, N, C) with the channel contiguous.

A waypoint's C features sit side by side in memory, so each 1x1 convolution is one matrix
product over all B * N rows (``linear_rows``) and the dilated convolution runs as oneDNN's
channels-last (NHWC) kernel on a (B, C, 1, N) view of the same memory (``conv_rows``), which on
the CPUs we measured beats its NCW kernel, while no copy or layout change happens between the
layers (BENCHMARKS.md "The trunk in rows"). The modules keep their ``nn.Conv1d`` /
``nn.GroupNorm`` parameters, names and shapes, so every checkpoint loads unchanged: only the
way their weights are applied changes.
"""
from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn


def channels_last(h: torch.Tensor) -> torch.Tensor:
    """(B, N, C) rows -> (B, C, 1, N), a view in channels-last strides (no copy)."""
    return h.transpose(1, 2).unsqueeze(2)


def rows(y: torch.Tensor) -> torch.Tensor:
    """(B, C, 1, N) -> (B, N, C) rows; a view when y is channels-last, else a copy."""
    B, C, _, N = y.shape
    return y.permute(0, 2, 3, 1).reshape(B, N, C)


#: at most this many rows (B * N), ``conv_rows`` runs as one matrix product of the k shifted copies
#: of the rows (im2col): oneDNN's convolution costs more per call than the work of a batch-1 query
#: (one 64 x 64 block: 410 against 190 us of CPU on the AMD EPYC, BENCHMARKS.md), and more rows
#: amortise it (its kernel wins at batch 50)
IM2COL_ROWS = 1024


def conv_rows(conv: nn.Conv1d, h: torch.Tensor) -> torch.Tensor:
    """``conv`` (a same-length dilated Conv1d) on rows h (B, N, C_in) -> (B, C_out, 1, N),
    channels-last: the Conv1d's own weight as a 1 x k two-dimensional kernel, or for a few rows
    the same sums as one matrix product (``IM2COL_ROWS``)."""
    if conv.groups != 1 or conv.stride != (1,) or conv.padding_mode != "zeros":
        raise ValueError(f"conv_rows takes a plain stride-1 zero-padded Conv1d, got {conv}")
    if h.shape[0] * h.shape[1] <= IM2COL_ROWS:
        return channels_last(im2col_rows(conv, h))
    return F.conv2d(channels_last(h), conv.weight.unsqueeze(2), conv.bias, padding=(0, conv.padding[0]),
                    dilation=(1, conv.dilation[0]))


def im2col_rows(conv: nn.Conv1d, h: torch.Tensor) -> torch.Tensor:
    """``conv`` on rows h (B, N, C_in) -> rows (B, N_out, C_out): the k dilated shifts of the
    zero-padded rows side by side (B, N_out, k C_in), times the weight laid out to match."""
    (k,), (d,), (p,) = conv.kernel_size, conv.dilation, conv.padding
    n_out = h.shape[1] + 2 * p - d * (k - 1)
    padded = F.pad(h, (0, 0, p, p))
    shifted = torch.cat([padded[:, j * d:j * d + n_out] for j in range(k)], -1)
    return F.linear(shifted, conv.weight.permute(0, 2, 1).reshape(conv.out_channels, -1), conv.bias)


def group_norm_rows(norm: nn.GroupNorm, h: torch.Tensor) -> torch.Tensor:
    """``norm`` over the channels of rows h (B, N, C) -> (B, N, C)."""
    return rows(F.group_norm(channels_last(h), norm.num_groups, norm.weight, norm.bias, norm.eps))


def linear_rows(pointwise: nn.Conv1d, h: torch.Tensor) -> torch.Tensor:
    """A kernel-1 Conv1d (weight (O, C, 1)) on rows h (B, N, C) -> (B, N, O): one matrix product."""
    if pointwise.kernel_size != (1,):
        raise ValueError(f"linear_rows takes a kernel-1 Conv1d, got kernel {pointwise.kernel_size}")
    w = pointwise.weight.squeeze(-1)
    if w.shape[1] != h.shape[-1]:
        raise ValueError(f"linear_rows: weight takes {w.shape[1]} channels, the rows have {h.shape[-1]}")
    return F.linear(h, w, pointwise.bias)
