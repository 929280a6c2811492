"""Shipped checkpoints by name wherever a checkpoint path is accepted; compare's caution on few
environments; the repository's LICENSE and ignores."""
from __future__ import annotations

from pathlib import Path

import pytest

from lit_symplan.presets import CHECKPOINT_DIR, checkpoint_path

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("name", ["best_cpu", "best_cpu.ckpt", "checkpoints/best_cpu.ckpt"])
def test_a_shipped_checkpoint_by_name(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                       # an empty directory, as from an installed wheel
    assert checkpoint_path(name) == CHECKPOINT_DIR / "best_cpu.ckpt"


def test_a_file_of_that_name_here_wins_and_an_unknown_name_lists_the_shipped(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "best_cpu.ckpt").write_text("mine")
    assert checkpoint_path("best_cpu.ckpt") == Path("best_cpu.ckpt")
    with pytest.raises(FileNotFoundError, match=r"does not exist .*shipped: .*best_cpu") as e:
        checkpoint_path("no_such_ckpt")
    assert "\n" not in str(e.value)


def test_the_planner_and_the_checkpoint_reader_take_a_shipped_name(tmp_path, monkeypatch):
    from lit_symplan import Planner
    from lit_symplan.lightning.checkpoint import read_checkpoint
    monkeypatch.chdir(tmp_path)
    assert "state_dict" in read_checkpoint("best_cpu")
    assert Planner.from_checkpoint("checkpoints/best_cpu.ckpt").name


def test_compare_says_an_interval_over_few_environments_is_rough():
    from lit_symplan.cli.compare import FEW_UNITS, _fmt_pair
    r = {"ci95": (-1.0, 2.0), "metric": "free", "rate_a": 10.0, "rate_b": 9.0, "diff": 1.0, "se": 0.5,
         "se_unpaired": 0.7, "environments": 3, "n_boot": 100}
    assert f"only 3 environments, fewer than {FEW_UNITS}: the interval is rough" in _fmt_pair(r, "a", "b")
    assert "rough" not in _fmt_pair({**r, "environments": 50}, "a", "b")


def test_license_and_ignores():
    assert "MIT License" in (ROOT / "LICENSE").read_text()
    assert "/build/" in (ROOT / ".gitignore").read_text().splitlines()
