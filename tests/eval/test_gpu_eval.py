"""``evaluate`` on a CUDA device in bf16 (``-m gpu``; skipped without one)."""
import json

import pytest
import torch

from lit_symplan.cli.main import main as cli

pytestmark = [pytest.mark.gpu,
              pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")]


def test_evaluate_on_cuda_bf16(tiny_ckpt, tmp_path):
    out = tmp_path / "cuda"
    assert cli(["evaluate", "--ckpt", str(tiny_ckpt), "--envs", "250-251", "--pairs", "2", "--samples", "3",
                "--steps", "2", "--device", "cuda", "--precision", "bf16", "--out", str(out), "--no-progress",
                "--no-floors"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["config"]["precision"] == "bf16" and m["device"].startswith("GPU ") and m["queries"] == 4
    assert cli(["evaluate", "--recheck", str(out)]) == 0
