"""The Ray backend on a local one-CPU Ray: same shards, byte for byte, as in-process generation."""
from __future__ import annotations

import os

import pytest
from gen_helpers import TESTS_DATA, shard_files, toy_config

from lit_symplan.data.generate import generate

ray = pytest.importorskip("ray")


@pytest.mark.slow
def test_ray_backend_matches_inline(tmp_path, monkeypatch):
    cfg = toy_config(chunk_pairs=4)
    generate(cfg, out=tmp_path / "inline", progress=False)
    # Ray's workers inherit the driver's environment: let them import the toy planners.
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(TESTS_DATA), os.environ.get("PYTHONPATH", "")]))
    ray.init(num_cpus=1, include_dashboard=False, logging_level="warning", log_to_driver=False)
    try:
        s = generate(cfg, out=tmp_path / "ray", backend="ray", progress=False)
    finally:
        ray.shutdown()
    assert s.manifest["complete"] and s.manifest["config"]["backend"] == "ray"
    assert shard_files(tmp_path / "ray") == shard_files(tmp_path / "inline")
