"""Shared test set-up: fixed seeds, hypothesis profiles, dtype tolerances."""
import os
import random
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
from hypothesis import HealthCheck, settings

os.environ.setdefault("WANDB_MODE", "offline")
os.environ.setdefault("WANDB_SILENT", "true")
torch.set_num_threads(1)

settings.register_profile("ci", max_examples=15, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
settings.register_profile("dev", max_examples=50, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))



@pytest.fixture(scope="session")
def built_once(tmp_path_factory):
    """``built_once(name, build) -> dir``: a directory that ``build(dir)`` fills once per test
    session, shared by the xdist workers (the first to ask builds it under a file lock, the others
    wait and read it), for an expensive input several test files read and none writes."""
    def get(name: str, build) -> Path:
        if not os.environ.get("PYTEST_XDIST_WORKER"):
            out = tmp_path_factory.mktemp(name)
            build(out)
            return out
        from filelock import FileLock
        root = tmp_path_factory.getbasetemp().parent           # this session's, above every worker's
        out, done = root / name, root / f"{name}.done"
        with FileLock(str(root / f"{name}.lock")):
            if not done.exists():
                shutil.rmtree(out, ignore_errors=True)         # what a failed build left
                out.mkdir()
                build(out)
                done.touch()
        return out
    return get


@pytest.fixture(scope="session")
def tol():
    """Tolerance for "equal up to float rounding", tied to dtype (as in e3nn's helpers)."""
    return {torch.float32: 1e-4, torch.float64: 1e-9}


@pytest.fixture(autouse=True)
def _fixed_seeds():
    random.seed(0)
    np.random.seed(0)
    torch.manual_seed(0)
    yield
