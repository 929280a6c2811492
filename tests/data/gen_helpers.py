"""Shared helpers for the generation tests: toy configs, shard comparison, interruptions."""
from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path
from unittest import mock

import numba
import numpy as np

from lit_symplan.class_paths import TRUST_ENV
from lit_symplan.data import backends
from lit_symplan.data.config import GenerateConfig

# Two CPU cores shared by several test processes: numba's parallel kernels on these tiny inputs
# only add thread wake-ups (15 ms per 2-point sdf call under load), so run them single-threaded.
numba.set_num_threads(1)

TOY = "toy_planners."
# The toy planners live outside lit_symplan: the tests trust them as a user would, explicitly.
os.environ[TRUST_ENV] = ",".join(filter(None, [os.environ.get(TRUST_ENV), TOY.rstrip(".")]))
TESTS_DATA = Path(__file__).resolve().parent


def toy_config(planner: str = "RandomDetour", init_args=None, **kw) -> GenerateConfig:
    """The tiny preset's shape (4 train + 2 val envs, 8 pairs, 2 runs) with a toy planner."""
    raw = {"seed": 0, "splits": {"train": "0-3", "val": "248-249"}, "pairs_per_env": 8,
           "runs_per_pair": 2, "chunk_pairs": 3, "workers": 1,
           "planner": {"class_path": TOY + planner, "init_args": init_args or {}}}
    raw.update(kw)
    return GenerateConfig.from_dict(raw)


def shard_files(root) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(Path(root).glob("env_*.npz"))}


def assert_same_arrays(a, b) -> None:
    """Every shard under a and b has the same keys and exactly equal arrays."""
    fa, fb = (sorted(p.name for p in Path(d).glob("env_*.npz")) for d in (a, b))
    assert fa == fb and fa
    for name in fa:
        with np.load(Path(a) / name) as x, np.load(Path(b) / name) as y:
            assert sorted(x.files) == sorted(y.files), name
            for k in x.files:
                assert np.array_equal(x[k], y[k]), (name, k)


@contextmanager
def interrupted_after(n: int):
    """Inside it, the backend raises KeyboardInterrupt after n finished chunks (a kill between chunks)."""
    real = backends.execute

    def execute(*a, **kw):
        for i, stats in enumerate(real(*a, **kw)):
            if i == n:
                raise KeyboardInterrupt
            yield stats
    with mock.patch("lit_symplan.data.generate.execute", execute):
        yield
