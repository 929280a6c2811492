"""A resumed sweep's summary (<out>/sweep_<name>.json) names every run of its grid: the runs it
skipped as done keep what the previous summary recorded, instead of dropping out of the file."""
import json

import yaml

from lit_symplan.cli.sweep import load_grid, main, plan_runs


def _grid(tmp_path):
    g = {"name": "t", "out": str(tmp_path / "out"), "cells": ["world", "reduced"], "seeds": [0],
         "evaluate": {"envs": "250-251"}}
    p = tmp_path / "grid.yaml"
    p.write_text(yaml.safe_dump(g))
    return p


def test_runs_done_before_stay_in_the_summary(tmp_path):
    g = _grid(tmp_path)
    runs = plan_runs(load_grid(str(g)))
    for r in runs:                                          # every run done: nothing runs
        (r.run_dir / "eval").mkdir(parents=True)
        (r.run_dir / "eval" / "metrics.json").write_text("{}")
    summary = tmp_path / "out" / "sweep_t.json"
    summary.write_text(json.dumps({"results": [{"cell": "world", "seed": 0, "status": "ok", "seconds": 12.5},
                                               {"cell": "gone", "seed": 3, "status": "ok"}]}))
    assert main(["--grid", str(g), "--no-progress"]) == 0
    got = json.loads(summary.read_text())["results"]
    assert got == [{"cell": "world", "seed": 0, "status": "ok", "seconds": 12.5},       # kept as recorded
                   {"cell": "reduced", "seed": 0, "status": "done earlier"}]            # named, not dropped
    summary.write_text("not json")                          # an unreadable summary: still every run
    assert main(["--grid", str(g), "--no-progress"]) == 0
    assert [e["cell"] for e in json.loads(summary.read_text())["results"]] == ["world", "reduced"]
