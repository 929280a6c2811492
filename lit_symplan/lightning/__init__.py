"""Training: the LightningModule shared by every cell, EMA, and config (re)building.

The names load on first use (PEP 562): ``lightning.config`` and ``lightning.checkpoint_file``
need no Lightning, so ``Planner.from_checkpoint`` rebuilds a model without importing Lightning's
trainer stack; ``PlannerModule`` and ``EMA`` import it when they are asked for.
"""
import importlib

_WHERE = {
    "Objective": "..objectives.base",
    "ALLOWED_CLASS_PREFIXES": ".config", "BASE_CONFIG": ".config", "CONFIG_DIR": ".config",
    "add_model_links": ".config", "build_module": ".config", "check_class_paths": ".config",
    "model_config_from_files": ".config",
    "EMA": ".ema", "EMAWarmupAverage": ".ema",
    "PlannerModule": ".module", "WarmupCosine": ".module", "is_plain": ".module",
}


def __getattr__(name):
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(_WHERE[name], __name__), name)


__all__ = list(_WHERE)
