"""An installed wheel stands on its own: built from the package alone (no checkout beside it),
unpacked into a fresh directory and run from an empty working directory, it finds its presets
and shipped checkpoints through importlib.resources, imports without torch, trains with
``fit --config <a packaged preset>`` and runs the quickstart's first stage."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(site dir holding the unpacked wheel, an empty working directory)."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"                      # the sources a wheel is built from: nothing of the checkout else
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    shutil.copytree(ROOT / "lit_symplan", src / "lit_symplan",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    out = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                          str(src), "-w", str(tmp / "dist")], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    (wheel,) = (tmp / "dist").glob("lit_symplan-*.whl")
    site = tmp / "site"
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        assert "lit_symplan/configs/base.yaml" in names and "lit_symplan/checkpoints/best_cpu.ckpt" in names
        assert "lit_symplan/checkpoints/index.yaml" in names            # `checkpoints` lists their levels
        assert "lit_symplan/geometry/wrist_table.npz" in names          # the arm's link 5 / wrist table
        z.extractall(site)
    empty = tmp / "empty"
    empty.mkdir()
    return site, empty


def _run(installed, *args, code=None):
    site, empty = installed
    env = {**os.environ, "PYTHONPATH": str(site), "WANDB_MODE": "offline"}
    cmd = [sys.executable, "-c", code] if code else [sys.executable, "-m", "lit_symplan", *args]
    return subprocess.run(cmd, cwd=empty, env=env, capture_output=True, text=True, timeout=900)


def test_the_wheel_finds_its_files_and_imports_without_torch(installed):
    site, _ = installed
    out = _run(installed, code=(
        "import sys, lit_symplan\n"
        "from lit_symplan.presets import CONFIG_DIR\n"
        "print(lit_symplan.__file__)\nprint('torch' in sys.modules)\n"
        "print(lit_symplan.shipped_checkpoint('best_cpu'))\n"
        "print(lit_symplan.find_config('configs/cells/world.yaml'))\n"))
    assert out.returncode == 0, out.stderr[-2000:]
    file, torch_loaded, ckpt, cfg = out.stdout.split()
    for p in (file, ckpt, cfg):                      # every file from the wheel, none from the checkout
        assert Path(p).resolve().is_relative_to(site.resolve()), p
    assert torch_loaded == "False"                   # `import lit_symplan` is quick: no torch
    listed = _run(installed, "presets", "configs/cells")
    assert listed.returncode == 0 and "configs/cells/reduced.yaml" in listed.stdout.split()


def test_fit_on_a_packaged_preset_from_an_empty_directory(installed, tiny_shards):
    _, empty = installed
    common = ["--config", "configs/scale/tiny.yaml", "--data.root", str(tiny_shards),
              "--trainer.max_steps", "2", "--trainer.logger", "CSVLogger", "--trainer.logger.save_dir", "run",
              "--trainer.enable_progress_bar", "false", "--trainer.enable_model_summary", "false"]
    out = _run(installed, "fit", "--config", "configs/cells/reduced.yaml", *common)
    assert out.returncode == 0, out.stderr[-2000:]
    assert list((empty / "run").rglob("last.ckpt"))
    bad = _run(installed, "fit", "--config", "configs/cells/nope.yaml", *common)   # control: no such preset
    assert bad.returncode == 2
    assert bad.stderr.strip().count("\n") == 0 and "config configs/cells/nope.yaml not found" in bad.stderr


def test_the_quickstart_first_stage_runs_from_an_empty_directory(installed):
    out = _run(installed, "quickstart", "--skip-train", "--checkpoints", "no_checkpoints_here")
    assert out.returncode == 0, out.stderr[-2000:]
    assert "straight line free rate:" in out.stdout and "held-out problems: 500" in out.stdout
