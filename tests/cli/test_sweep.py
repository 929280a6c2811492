"""The sweep runner: grid validation, run planning (seed-matched, {run_dir}), resume by skipping."""
import pytest
import yaml

from lit_symplan.cli.sweep import load_grid, plan_runs


def _grid(tmp_path, **kw):
    g = {"name": "t", "out": str(tmp_path / "out"), "cells": ["world", "reduced"], "seeds": [0, 1],
         "fit_args": ["--trainer.logger.save_dir={run_dir}"], "evaluate": {"envs": "250-251"}}
    g.update(kw)
    p = tmp_path / "grid.yaml"
    p.write_text(yaml.safe_dump(g))
    return p


def test_plan_is_seed_matched_and_substitutes_run_dir(tmp_path):
    runs = plan_runs(load_grid(str(_grid(tmp_path))))
    assert [(r.cell, r.seed) for r in runs] == [("world", 0), ("world", 1), ("reduced", 0), ("reduced", 1)]
    for r in runs:
        assert f"--seed_everything={r.seed}" in r.fit_cmd
        assert f"--trainer.logger.save_dir={r.run_dir}" in r.fit_cmd
        assert "--cell" in r.eval_cmd_base and r.cell in r.eval_cmd_base


def test_finished_runs_are_skipped(tmp_path):
    runs = plan_runs(load_grid(str(_grid(tmp_path))))
    (runs[1].run_dir / "eval").mkdir(parents=True)
    (runs[1].run_dir / "eval" / "metrics.json").write_text("{}")
    assert [r.done for r in runs] == [False, True, False, False]


@pytest.mark.parametrize("bad,msg", [({"cells": ["nope"]}, "cell 'nope'"), ({"colour": 1}, "unknown keys"),
                                     ({"scale": "configs/scale/none.yaml"}, "scale file")])
def test_bad_grids_fail_before_work(tmp_path, bad, msg):
    with pytest.raises(ValueError, match=msg):
        load_grid(str(_grid(tmp_path, **bad)))
    with pytest.raises(ValueError, match="--seeds"):
        load_grid(str(_grid(tmp_path)), seeds=0)
