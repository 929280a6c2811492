"""What depends on the scene and the query alone, computed once per sampling call, not per step.

While sampling, the scene, start and goal are fixed; only x_t and t change from one Euler step
to the next. The frame's query transform and scene_f, the obstacle encoder's code and tokens, and
the query-and-scene part of the trunk's FiLM projections depend on scene, start and goal alone,
so they see bit-identical inputs at every step. Inside ``memoized_scene_encoding(module)`` every
method of a submodule decorated with ``@scene_memoized`` keeps its last output and returns it
again when called with bit-identical inputs (tensors and scenes compared with ``torch.equal``,
together with dtype, device, the keyword arguments and the autocast state), so the samples are
exactly those of the uncached field. The memoised methods read the module's parameters, which
must not change inside the context (``Planner`` holds it for one no-grad sampling call). Outside
the context, and whenever gradients are enabled (training), the method runs as written.
"""
from __future__ import annotations

import contextlib
import functools
import weakref

import numpy as np
import torch

from .geometry.scene import SCENE_KEYS, Scene


def _flat_inputs(args) -> tuple:
    """A method's positional inputs as a flat tuple of tensors / None (a Scene as its arrays)."""
    out: list = []
    for a in args:
        if isinstance(a, Scene):
            out += [getattr(a, k) for k in SCENE_KEYS]
            out += [None if c is None else torch.as_tensor(c) for c in (a.sphere_count, a.box_count)]
        elif a is None or isinstance(a, torch.Tensor):
            out.append(a)
        else:
            raise TypeError(f"scene_memoized: inputs must be tensors, scenes or None, got {type(a).__name__}")
    return tuple(out)


def _same(a, b) -> bool:
    if a is b:          # the same tensor again (what the frame's memo hands on): as torch.equal says
        return True
    if a is None or b is None:
        return False
    return (a.shape == b.shape and a.dtype == b.dtype and a.device == b.device
            and torch.equal(a, b))


class SceneMemo:
    """A one-entry memo: the last inputs and output of one memoised method; counts its hits."""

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
    """Decorate a method ``(self, *inputs, **options) -> output`` whose inputs are tensors, scenes
    or None and whose options are hashable constants."""
    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        memos = getattr(self, "_scene_memos", None)
        if memos is None or torch.is_grad_enabled():
            return method(self, *args, **kwargs)
        inputs = _flat_inputs(args)
        device = next(a.device for a in inputs if a is not None)
        key = (method.__name__, _autocast_state(device)) + tuple(sorted(kwargs.items()))
        memo = memos.setdefault(key, SceneMemo())
        return memo.get(inputs, lambda: method(self, *args, **kwargs))
    wrapper._scene_memoized = True
    return wrapper


@functools.lru_cache(maxsize=None)
def _class_memoizes(klass: type) -> bool:
    """Whether the class has a scene-memoized method (scanned once per class: it is asked at every
    sampling call for every submodule)."""
    return any(getattr(v, "_scene_memoized", False) for k in klass.__mro__ for v in vars(k).values())


def _memoizing(module: torch.nn.Module) -> bool:
    return _class_memoizes(type(module))


_HOLDERS: "weakref.WeakKeyDictionary[torch.nn.Module, dict]" = weakref.WeakKeyDictionary()


def _holders(module: torch.nn.Module) -> dict:
    """{name: submodule} of the submodules with a memoised method, found once per module (the
    walk over every submodule cost more than a batch-1 network call's small ops). A submodule
    swapped in later is not memoised, so it runs as written: slower, never different."""
    found = _HOLDERS.get(module)
    if found is None:
        found = _HOLDERS[module] = {name: m for name, m in module.named_modules() if _memoizing(m)}
    return found


@contextlib.contextmanager
def memoized_scene_encoding(module: torch.nn.Module):
    """Within the context, the scene-memoized methods of the submodules of ``module`` reuse their
    output for bit-identical inputs; yields {submodule name: {(method, autocast, *options): SceneMemo}}
    (for tests)."""
    holders = _holders(module)
    saved = {name: getattr(m, "_scene_memos", None) for name, m in holders.items()}
    for m in holders.values():
        m._scene_memos = {}
    try:
        yield {name: m._scene_memos for name, m in holders.items()}
    finally:
        for name, m in holders.items():
            m._scene_memos = saved[name]


def _fingerprint(a):
    """What ``LastScene`` compares of one field: None, or its shape, dtype and bytes (a copy: an
    array edited in place afterwards no longer matches; a -0.0 for a 0.0 is a miss, never a hit)."""
    if a is None:
        return None
    a = np.asarray(a)
    return a.shape, a.dtype.str, a.tobytes()


class LastScene:
    """What was last computed from a scene (a planner's validated torch copy, a hybrid's stacked
    scene), reused while the next call's scene is bit-identical: queries planned one after another
    in one scene validate and convert it once. Only numpy scenes are kept: their arrays are
    snapshot (their bytes copied), so a scene edited in place after a call is a different scene at
    the next."""

    def __init__(self):
        self.snapshot, self.key, self.value, self.hits = None, None, None, 0

    def get(self, scene: Scene, key, compute):
        """``compute()`` of ``scene``, or its last result for a bit-identical scene and an equal
        ``key`` (what else the result depends on, e.g. the dtype and device)."""
        if scene.is_torch:
            return compute()
        prints = [_fingerprint(getattr(scene, k)) for k in (*SCENE_KEYS, "sphere_count", "box_count")]
        if self.snapshot is not None and self.key == key and prints == self.snapshot:
            self.hits += 1
            return self.value
        value = compute()
        self.snapshot, self.key, self.value = prints, key, value
        return value
