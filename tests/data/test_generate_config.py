"""Generation configs: the shipped presets, and bad configs failing by name before any work."""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from gen_helpers import TOY, toy_config

from lit_symplan.cli.main import main as cli
from lit_symplan.data.config import GenerateConfig, build_planner, load_config
from lit_symplan.data.generate import generate

PRESETS = Path(__file__).resolve().parents[2] / "configs" / "data"


@pytest.mark.parametrize("name,envs,pairs,paths_per_pair,runs", [
    ("tiny", 6, 8, 4, 96),
    ("quickstart", 24, 150, 8, 14_400),
    ("cpu", 70, 200, 10, 70_000),
    ("paper", 300, 600, 30, 2_700_000),        # docs/design.md: "about 2.7 million planner runs"
])
def test_presets(name, envs, pairs, paths_per_pair, runs):
    cfg = load_config(PRESETS / f"{name}.yaml")
    assert len(cfg.envs) == envs and cfg.pairs_per_env == pairs and cfg.paths_per_pair == paths_per_pair
    assert len(cfg.envs) * cfg.pairs_per_env * cfg.runs_per_pair == runs
    train = cfg.splits["train"]
    assert max(train) < 250 and all(e >= 240 for e in cfg.splits.get("val", [240]))
    assert type(build_planner(cfg.planner)).__name__ == "Expert"


def test_paper_preset_matches_the_paper():
    cfg = load_config(PRESETS / "paper.yaml")
    assert cfg.splits["train"] == list(range(250)) and cfg.splits["heldout"] == list(range(250, 300))
    assert cfg.runs_per_pair == 15 and cfg.reversals


BASE = {"splits": {"train": "0-1"}, "pairs_per_env": 2, "runs_per_pair": 1,
        "planner": {"class_path": TOY + "StraightLine"}}


@pytest.mark.parametrize("change,match", [
    ({"pairs_per_env": -3}, r"'pairs_per_env' must be >= 1, got -3"),
    ({"runs_per_pair": 0}, r"'runs_per_pair' must be >= 1, got 0"),
    ({"chunk_pairs": 2.5}, r"'chunk_pairs' must be an integer"),
    ({"workers": 0}, r"'workers' must be >= 1"),
    ({"seed": -1}, r"'seed' must be >= 0"),
    ({"min_valid_runs": 2}, r"'min_valid_runs' \(2\) exceeds 'runs_per_pair' \(1\)"),
    ({"reversals": "yes"}, r"'reversals' must be true or false"),
    ({"pairs": 3}, r"unknown key\(s\) \['pairs'\]"),
    ({"backend": "dask"}, r"'backend' must be one of"),
    ({"splits": {"train": "0-3", "val": "3-4"}}, r"env 3 is in both splits 'train' and 'val'"),
    ({"splits": {"train": "0-300"}}, r"env 300, outside 0..299"),
    ({"splits": {"train": "5-2"}}, r"bad env range '5-2'"),
    ({"splits": {"train": "0-1,250-251"}}, r"splits.train holds env 250, a held-out environment \(250-299\)"),
    ({"splits": {"val": [249, 260]}}, r"splits.val holds env 260, a held-out environment"),
    ({"splits": {"train": "0-1", "heldout": "249-250"}}, r"splits.heldout holds env 249, not a held-out"),
    ({"splits": {"train": "0-1", "val": "250,250"}}, r"env 250 is listed twice"),
    ({"splits": {}}, r"'splits' must map"),
    ({"scene": {"n_spheres": -1}}, r"'scene.n_spheres' must be >= 0"),
    ({"scene": {"radius": 1}}, r"unknown scene key\(s\) \['radius'\]"),
    ({"planner": {"class_pth": "x.Y"}}, r"'planner' must be a registry name or"),
    ({"planner": None}, r"'planner' must be a registry name"),
])
def test_bad_config_names_the_key(change, match):
    with pytest.raises(ValueError, match=match):
        GenerateConfig.from_dict({**BASE, **change})


def test_heldout_envs_only_in_the_heldout_split():
    """Control for the split rows above: the paper's layout (train + heldout) is accepted."""
    cfg = GenerateConfig.from_dict({**BASE, "splits": {"train": "0-1", "val": "249", "heldout": "250-251"}})
    assert cfg.splits["heldout"] == [250, 251]


@pytest.mark.parametrize("planner,match", [
    ({"class_path": "toy_planners.NoSuchPlanner"},
     r"class_path 'toy_planners.NoSuchPlanner'.*names nothing \(no such attribute\)"),
    ({"class_path": "no_such_module.Planner"}, r"class_path 'no_such_module.Planner'.*is not allowed"),
    ({"class_path": TOY + "RandomDetour", "init_args": {"speed": 1}}, r"bad init_args \{'speed': 1\}"),
    ("no_such_planner", r"unknown planner 'no_such_planner'; registered: \[.*'expert'"),
    ({"class_path": "lit_symplan.planners.Expert", "init_args": {"attempts": 0}},
     r"attempts must be an integer >= 1"),
])
def test_unknown_planner_fails_before_any_work(tmp_path, planner, match):
    out = tmp_path / "never"
    with pytest.raises(ValueError, match=match):       # at parse (class paths) or before any work
        generate(GenerateConfig.from_dict({**BASE, "planner": planner}), out=out, progress=False)
    assert not out.exists()


def test_registry_name_and_nested_class_path():
    cfg = GenerateConfig.from_dict({**BASE, "planner": "straight"})
    assert type(build_planner(cfg.planner)).__name__ == "StraightLine"
    p = build_planner(GenerateConfig.from_dict({**BASE, "planner": {
        "class_path": "lit_symplan.planners.Expert",
        "init_args": {"rrt": {"class_path": "lit_symplan.planners.RRTConnect",
                              "init_args": {"timeout": 0.5}}}}}).planner)
    assert p.rrt.timeout == 0.5


def test_execution_keys_do_not_change_the_hash():
    a = toy_config()
    assert a.config_hash() == toy_config(chunk_pairs=1, workers=3, backend="ray", out="x").config_hash()
    assert a.config_hash() != toy_config(seed=1).config_hash()
    assert a.config_hash() == a.override(workers=2).config_hash()


def test_cli_bad_config_is_one_line_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({**BASE, "runs_per_pair": -1}))
    assert cli(["generate", "--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and "'runs_per_pair' must be >= 1, got -1" in err and "\n" not in err
    assert not (tmp_path / "o").exists()
    bad.write_text("splits: [unclosed")
    assert cli(["generate", "--config", str(bad)]) == 2
    assert "not valid YAML" in capsys.readouterr().err
    assert cli(["generate", "--config", str(tmp_path / "none.yaml")]) == 2
    assert cli(["generate", "--verify", str(tmp_path / "none")]) == 2
    capsys.readouterr()
    assert cli(["generate"]) == 2                           # neither --config nor --verify: one line
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_cli_end_to_end(tmp_path, capsys):
    cfg = tmp_path / "toy.yaml"
    cfg.write_text(yaml.safe_dump({**toy_config().data_dict(), "chunk_pairs": 4}))
    assert cli(["generate", "--config", str(cfg), "--out", str(tmp_path / "o"), "--workers", "1",
                "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "dataset complete" in out and "failures by reason" in out and "runs/s" in out
    assert (tmp_path / "o" / "manifest.json").exists() and len(list((tmp_path / "o").glob("env_*.npz"))) == 6
    assert cli(["generate", "--verify", str(tmp_path / "o"), "--no-progress"]) == 0
