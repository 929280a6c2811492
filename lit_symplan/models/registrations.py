"""How many parameters and submodules have been registered on any module since the import.

A module's parameter list, walked once and kept (the fused network's weights, a planner's
placement), stays that module's list while this count has not moved: assigning a new parameter
or submodule anywhere registers it (torch's global registration hooks) and bumps the count, so
the next call walks the module again. Writing into a parameter in place does not register
anything; that shows in the parameter's own version counter instead.
"""
from __future__ import annotations

import torch

_COUNT = [0]


def _registered(*_args) -> None:
    _COUNT[0] += 1


torch.nn.modules.module.register_module_parameter_registration_hook(_registered)
torch.nn.modules.module.register_module_module_registration_hook(_registered)


def registrations() -> int:
    """The count (it only grows)."""
    return _COUNT[0]
