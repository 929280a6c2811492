"""A preset name finds the file here first, then the packaged preset; --config arguments of fit
are rewritten the same way; anything else is one clear error."""
import pytest

from lit_symplan.cli.train import resolve_config_args
from lit_symplan.presets import CONFIG_DIR, find_config, presets


def test_a_local_file_wins_over_the_packaged_preset(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert find_config("configs/cells/world.yaml") == CONFIG_DIR / "cells" / "world.yaml"
    (tmp_path / "configs" / "cells").mkdir(parents=True)
    (tmp_path / "configs" / "cells" / "world.yaml").write_text("model: {}\n")
    assert find_config("configs/cells/world.yaml").resolve() == (tmp_path / "configs/cells/world.yaml")


def test_fit_config_arguments_resolve_in_both_spellings(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    got = resolve_config_args(["--config", "configs/cells/reduced.yaml", "--config=configs/scale/tiny.yaml",
                               "-c", "configs/recipe/cpu.yaml", "--data.root", "x.yaml"])
    assert got == ["--config", str(CONFIG_DIR / "cells/reduced.yaml"),
                   f"--config={CONFIG_DIR / 'scale/tiny.yaml'}", "-c", str(CONFIG_DIR / "recipe/cpu.yaml"),
                   "--data.root", "x.yaml"]                      # only config values are touched
    with pytest.raises(FileNotFoundError, match="config configs/cells/nope.yaml not found"):
        resolve_config_args(["--config", "configs/cells/nope.yaml"])


def test_presets_lists_every_packaged_yaml(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                  # nothing of that name here: the packaged files answer
    names = presets()
    assert "configs/base.yaml" in names and "configs/grids/recipe_cpu.yaml" in names
    assert all(find_config(n) == CONFIG_DIR / n.removeprefix("configs/") for n in names)
    assert len(names) == len(list(CONFIG_DIR.rglob("*.yaml")))
