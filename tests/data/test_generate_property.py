"""Property: any interruption point and any chunking, before and after a resume, give the same bytes."""
from __future__ import annotations

import hashlib
import json
import tempfile
from pathlib import Path

import pytest
from gen_helpers import interrupted_after, shard_files, toy_config
from hypothesis import given
from hypothesis import strategies as st

from lit_symplan.data.generate import generate

SMALL = {"splits": {"train": [1], "val": [248]}}


def digests(root) -> dict[str, str]:
    return {k: hashlib.sha256(v).hexdigest() for k, v in shard_files(root).items()}


def interrupted_then_resumed(planner: str, c1: int, c2: int, n: int, fresh_process=lambda: None) -> dict[str,
                                                                                                         str]:
    """Run with chunk_pairs=c1, killed after n finished chunks (if there are that many), then
    resume with chunk_pairs=c2 -> sha256 of every shard. fresh_process() runs before the resume."""
    out = Path(tempfile.mkdtemp(prefix="gen_prop_"))
    try:
        with interrupted_after(n):
            generate(toy_config(planner, chunk_pairs=c1, **SMALL), out=out, progress=False)
    except KeyboardInterrupt:
        assert not json.loads((out / "manifest.json").read_text())["complete"]
    fresh_process()
    generate(toy_config(planner, chunk_pairs=c2, **SMALL), out=out, progress=False)
    return digests(out)


@pytest.fixture(scope="module")
def small_reference():
    out = Path(tempfile.mkdtemp(prefix="gen_ref_"))
    generate(toy_config(**SMALL), out=out, progress=False)
    return digests(out)


@given(c1=st.integers(1, 8), c2=st.integers(1, 8), n=st.integers(0, 4))
def test_resume_is_invisible(small_reference, c1, c2, n):
    assert interrupted_then_resumed("RandomDetour", c1, c2, n) == small_reference


def test_negative_control_global_rng_planner_is_not_resumable():
    """A planner that ignores its per-pair generator gives other data after a resume."""
    import numpy as np

    np.random.seed(0)
    ref_out = Path(tempfile.mkdtemp(prefix="gen_ref_"))
    generate(toy_config("GlobalRngDetour", chunk_pairs=2, **SMALL), out=ref_out, progress=False)
    np.random.seed(0)
    # the resumed run starts from a fresh global state, as a new process would
    got = interrupted_then_resumed("GlobalRngDetour", 2, 2, 1, fresh_process=lambda: np.random.seed(0))
    assert got != digests(ref_out)
