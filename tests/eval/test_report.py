"""The report renders from tiny results: paper numbers beside ours, "not run" where missing."""
import json

from eval_helpers import StraightPlanner

import lit_symplan.planners as planners_pkg
from lit_symplan.cli.main import main as cli
from lit_symplan.eval.report import render


def _fake(tmp_path, cell, free, **extra):
    d = tmp_path / cell / str(extra.get("seed", 0))
    d.mkdir(parents=True)
    m = {"cell": cell, "planner_name": cell, "kind": "learned", "free": free, "best_of_k": free + 30,
         "clearance": -0.01, "seconds_per_query": 0.05, "queries": 12, "samples_per_query": 4,
         "device": "CPU test", **extra}
    (d / "metrics.json").write_text(json.dumps(m))
    return str(d)


def test_report_end_to_end(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(planners_pkg, "PLANNERS", {"straight": StraightPlanner}, raising=False)
    real = tmp_path / "straight"
    assert cli(["evaluate", "--planner", "straight", "--out", str(real), "--envs", "250-251", "--pairs", "2",
                "--no-progress"]) == 0
    runs = [str(real),
            _fake(tmp_path, "world", 14.0, seed=0, tags={"train_envs": 20}),
            _fake(tmp_path, "world", 15.0, seed=1, tags={"train_envs": 20}),
            _fake(tmp_path, "reduced", 50.0, tags={"train_envs": 60},
                  history=[{"epoch": 0, "free": 10.0}, {"epoch": 1, "free": 20.0}],
                  residual=[{"action": "so2", "K": 9, "r": 0.0171, "budget_share": 2.9e-4}],
                  scene_code_std={"mean": 0.01, "max": 0.02, "dim": 128},
                  epochs_to_level={"10": 6, "20": 9}),
            _fake(tmp_path, "reduced_so2", 50.2, epochs_to_level={"10": 2, "20": 4}),
            _fake(tmp_path, "world", 10.0, seed=9, config={"clutter": 8}),
            _fake(tmp_path, "reduced", 40.0, seed=9, config={"clutter": 8}),
            _fake(tmp_path, "world", 99.0, seed=7, config={"envs": "0-49"}),     # seen scenes: listed only
            _fake(tmp_path, "world", 20.0, seed=5, tags={"train_envs": 60}),
            _fake(tmp_path, "reduced", 33.0, seed=5, tags={"train_envs": 20}),
            _fake(tmp_path, "world_local", 40.0, tags={"train_envs": 20}),
            _fake(tmp_path, "reduced_local", 50.0, tags={"train_envs": 20},
                  residual=[{"action": "so2", "K": 9, "r": 0.1429, "budget_share": 2e-2}])]
    assert cli(["report", *runs, "--out", str(tmp_path / "rep")]) == 0
    md = (tmp_path / "rep" / "report.md").read_text()
    for f in ("fig1_teaser.png", "fig2a_scaling.png", "fig2b_epochs.png"):
        assert (tmp_path / "rep" / f).stat().st_size > 1000
    assert "14.50 ± 0.50 (n=2)" in md                       # two seeds of world (20 envs): mean ± SE
    assert "99.00" not in md and "**other problems** (envs 0-49" in md    # never averaged into world
    assert "| flow, world frame | 20.00 | 14.60 |" in md     # main tables: 60 envs (or untagged) only
    assert "| 20 | 14.50 ± 0.50 (n=2) | 12.9 | 33.00 | 19.2 | +18.50 | +6.37 |" in md   # the scaling grid
    assert "| 60 | 20.00 | - | 50.00 | - | +30.00 | +20.87 |" in md
    assert "not run" in md and "79.37" in md and "50.52" in md
    assert "+30.00" in md                                   # the frame contributes: reduced - world
    assert "floor: best untrained prior" in md
    assert "| 8 | 10.00 | 40.00 | +30.00 | +29.4 |" in md       # clutter runs: only in the sweep table
    assert "| reduced | 0.0171 | not run | 0.017 |" in md
    # a 2x2 at 20 envs gets its own table, never the paper's 60-environment one
    assert "| world frame | 20.00 | 14.60 | not run | 54.54 | not run | +40.0 |" in md
    assert "## Table two-by-two at 20 training environments (the paper's is at 60, converged)" in md
    assert "| world frame | 14.50 ± 0.50 (n=2) | 14.60 | 40.00 | 54.54 | +25.50 | +40.0 |" in md
    assert "| *the frame contributes* | +18.50 | +36.5 | +10.00 | +24.8 |" in md
    assert "| reduced_local, 20 envs | 0.1429 |" in md
    assert "cell `reduced_local`, trained on 20 environments" in md
    assert "| *reduced / reduced_so2* | 3.0x | 2.2x |" in md


def test_report_rejects_non_runs(tmp_path):
    (tmp_path / "metrics.json").write_text("{}")
    assert cli(["report", str(tmp_path)]) == 2
    assert cli(["report", str(tmp_path / "missing")]) == 2


def test_render_with_nothing_run():
    md = render([])
    assert md.count("not run") > 10
