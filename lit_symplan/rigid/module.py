"""The Lightning module for the rigid body: ``PlannerModule`` with a pose field and objective.

Training, validation, AdamW + warm-up/cosine, EMA, plain-config hyper-parameters and RNG
state in checkpoints are all the point-mass module's; only the parts' types differ, so that
LightningCLI resolves ``PoseVelocityField`` / ``PoseFlowMatching`` from ``class_path``.
"""
from __future__ import annotations

from typing import Callable, Optional

from ..lightning.module import PlannerModule
from .field import PoseVelocityField
from .flow import PoseFlowMatching


class RigidPlannerModule(PlannerModule):
    def __init__(self, field: PoseVelocityField, objective: PoseFlowMatching,
                 augmentation: Optional[Callable] = None, name: str = "rigid_reduced", lr: float = 1e-3,
                 weight_decay: float = 1e-4, betas: tuple[float, float] = (0.9, 0.999),
                 warmup_steps: int = 200, min_lr_ratio: float = 0.05, ema_decay: Optional[float] = 0.999,
                 val_seed: int = 0):
        super().__init__(field, objective, augmentation, name, lr, weight_decay, betas, warmup_steps,
                         min_lr_ratio, ema_decay, val_seed)
