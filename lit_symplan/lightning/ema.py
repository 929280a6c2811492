"""Exponential moving average of the weights, through Lightning's ``WeightAveraging`` callback.

    theta_ema <- beta_n theta_ema + (1 - beta_n) theta,   beta_n = min(decay, (1 + n) / (10 + n))

after every optimizer step n (the warm-up term keeps early averages from being dominated by
the random initialisation, as in common diffusion/flow training recipes). Lightning's callback
keeps the average in a ``torch.optim.swa_utils.AveragedModel``, swaps it in for validation,
writes it as the checkpoint's ``state_dict`` (the raw weights go to ``current_model_state``,
so resuming restores both) and copies it into the model when training ends. So everything
downstream of a checkpoint (``Planner.from_checkpoint``, ``test``) sees the EMA weights.
"""
from __future__ import annotations

import torch
from lightning.pytorch.callbacks import WeightAveraging


class EMAWarmupAverage:
    """multi_avg_fn for ``AveragedModel``: updates a group of averaged tensors in place.

    One host sync per step (n_averaged -> beta), then a fused ``lerp`` over the float tensors;
    integer buffers (step counters) are copied, not averaged.
    """

    def __init__(self, decay: float):
        if not 0.0 <= decay < 1.0:
            raise ValueError(f"ema decay must be in [0, 1), got {decay}")
        self.decay = float(decay)

    def beta(self, n: int) -> float:
        return min(self.decay, (1.0 + n) / (10.0 + n))

    def __call__(self, averaged: list[torch.Tensor], current: list[torch.Tensor], n_averaged) -> None:
        b = self.beta(int(n_averaged))
        fa = [a for a in averaged if a.is_floating_point()]
        fc = [c for a, c in zip(averaged, current) if a.is_floating_point()]
        if fa:
            torch._foreach_lerp_(fa, fc, 1.0 - b)
        for a, c in zip(averaged, current):
            if not a.is_floating_point():
                a.copy_(c)


class EMA(WeightAveraging):
    """EMA of all parameters and buffers, updated after every optimizer step."""

    def __init__(self, decay: float = 0.999):
        super().__init__(use_buffers=True, multi_avg_fn=EMAWarmupAverage(decay))
        self.decay = float(decay)

    def should_update(self, step_idx=None, epoch_idx=None) -> bool:
        return step_idx is not None
