"""Training: the LightningModule shared by every cell, EMA, and config (re)building."""
from ..objectives.base import Objective
from .config import (
    ALLOWED_CLASS_PREFIXES,
    BASE_CONFIG,
    CONFIG_DIR,
    add_model_links,
    build_module,
    check_class_paths,
    model_config_from_files,
)
from .ema import EMA, EMAWarmupAverage
from .module import PlannerModule, WarmupCosine, is_plain

__all__ = ["PlannerModule", "WarmupCosine", "is_plain", "EMA", "EMAWarmupAverage", "Objective",
           "ALLOWED_CLASS_PREFIXES", "BASE_CONFIG", "CONFIG_DIR", "add_model_links", "build_module",
           "check_class_paths", "model_config_from_files"]
