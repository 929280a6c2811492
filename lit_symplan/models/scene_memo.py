"""The obstacle encoding computed once per sampling call, not once per integration step.

While sampling, the scene, start and goal are fixed; only x_t and t change from one Euler step
to the next. The frame's scene_f (and its obstacle query) depend on scene, start and goal
alone, so the obstacle encoder sees bit-identical inputs at every step. Inside
``memoized_scene_encoding(module)`` every encoder method decorated with ``@scene_memoized``
keeps its last output and returns it again when called with bit-identical inputs (compared with
``torch.equal``, together with dtype, device and the autocast state), so the samples are exactly
those of the uncached field. Outside the context, and whenever gradients are enabled (training),
the method runs as written.
"""
from __future__ import annotations

import contextlib
import functools

import torch

from ..geometry.scene import SCENE_KEYS


def _scene_inputs(scene_f, obstacle_query) -> tuple:
    counts = tuple(None if c is None else torch.as_tensor(c) for c in (scene_f.sphere_count,
                                                                       scene_f.box_count))
    return tuple(getattr(scene_f, k) for k in SCENE_KEYS) + counts + (obstacle_query,)


def _same(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return (a.shape == b.shape and a.dtype == b.dtype and a.device == b.device
            and torch.equal(a, b))


class SceneMemo:
    """A one-entry memo: the last inputs and output of one encoder method; counts its hits."""

    def __init__(self):
        self.inputs, self.output, self.hits, self.misses = None, None, 0, 0

    def get(self, inputs: tuple, compute):
        if self.inputs is not None and len(inputs) == len(self.inputs) and all(
                _same(a, b) for a, b in zip(inputs, self.inputs)):
            self.hits += 1
            return self.output
        self.misses += 1
        self.output = compute()
        self.inputs = inputs
        return self.output


def _autocast_state(device: torch.device) -> tuple:
    on = torch.is_autocast_enabled(device.type)
    return on, torch.get_autocast_dtype(device.type) if on else None


def scene_memoized(method):
    """Decorate an encoder method ``(self, scene_f, obstacle_query=None) -> output``."""
    @functools.wraps(method)
    def wrapper(self, scene_f, obstacle_query=None):
        memos = getattr(self, "_scene_memos", None)
        if memos is None or torch.is_grad_enabled():
            return method(self, scene_f, obstacle_query)
        device = scene_f.sphere_centers.device
        memo = memos.setdefault((method.__name__, _autocast_state(device)), SceneMemo())
        return memo.get(_scene_inputs(scene_f, obstacle_query), lambda: method(self, scene_f, obstacle_query))
    wrapper._scene_memoized = True
    return wrapper


def _memoizing(module: torch.nn.Module) -> bool:
    return any(getattr(getattr(type(module), n, None), "_scene_memoized", False) for n in ("forward",
                                                                                           "tokens"))


@contextlib.contextmanager
def memoized_scene_encoding(module: torch.nn.Module):
    """Within the context, the scene-memoized encoders inside ``module`` reuse their output for
    bit-identical inputs; yields {encoder name: {(method, autocast): SceneMemo}} (for tests)."""
    encoders = {name: m for name, m in module.named_modules() if _memoizing(m)}
    saved = {name: getattr(m, "_scene_memos", None) for name, m in encoders.items()}
    for m in encoders.values():
        m._scene_memos = {}
    try:
        yield {name: m._scene_memos for name, m in encoders.items()}
    finally:
        for name, m in encoders.items():
            m._scene_memos = saved[name]
