"""Every path a sweep derives from its grid stays under the grid's ``out``: a grid name, a cell,
a varied value or an evaluation name that is ``..``, absolute or holds a separator is refused in
one line before any work, and so is a run directory that a symlink takes outside."""
from __future__ import annotations

import pytest
import yaml

from lit_symplan.cli.sweep import load_grid, main, plan_runs


def _grid(tmp_path, **kw):
    g = {"name": "t", "out": str(tmp_path / "a" / "b" / "out"), "cells": ["world"], "seeds": [0],
         "evaluate": {"envs": "250-251"}}
    g.update(kw)
    p = tmp_path / "grid.yaml"
    p.write_text(yaml.safe_dump(g))
    return p


@pytest.mark.parametrize("kw,what", [
    ({"name": "../../../../escaped"}, "name"),
    ({"name": "/tmp/escaped"}, "name"),
    ({"name": ".."}, "name"),
    ({"cells": ["../world"]}, "cell"),
    ({"cells": ["/abs/world"]}, "cell"),
    ({"vary": {"seed": {"arg": "--seed_everything", "values": ["../../../escape"]}}}, "vary.seed value"),
    ({"vary": {"seed": {"arg": "--seed_everything", "values": ["/tmp/escape"]}}}, "vary.seed value"),
    ({"vary": {"../x": {"arg": "--seed_everything", "values": [1]}}}, "vary axis name"),
    ({"extra_evaluations": {"/../../x": {"clutter": 8}}}, "extra_evaluations name"),
    ({"seeds": ["../x"]}, "seeds"),
])
def test_a_name_that_leaves_out_is_refused_before_any_work(tmp_path, kw, what):
    g = _grid(tmp_path, **kw)
    with pytest.raises(ValueError, match=what) as e:
        main(["--grid", str(g)])
    assert "\n" not in str(e.value)
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["grid.yaml"]    # nothing written anywhere


def test_a_symlinked_cell_folder_that_leaves_out_is_refused(tmp_path):
    g = _grid(tmp_path)
    out = tmp_path / "a" / "b" / "out"
    out.mkdir(parents=True)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (out / "world").symlink_to(elsewhere)
    with pytest.raises(ValueError, match="outside its output root"):
        plan_runs(load_grid(str(g)))
    (out / "world").unlink()                                  # control: a real folder is fine
    (out / "world").mkdir()
    assert plan_runs(load_grid(str(g)))[0].run_dir == out / "world" / "seed0"


def test_a_symlinked_summary_that_leaves_out_is_refused(tmp_path):
    from lit_symplan.cli.sweep import summary_path
    g = load_grid(str(_grid(tmp_path)))
    out = tmp_path / "a" / "b" / "out"
    out.mkdir(parents=True)
    (out / "sweep_t.json").symlink_to(tmp_path / "escaped.json")
    with pytest.raises(ValueError, match="outside its output root"):
        summary_path(g)


def test_controls_plain_names_plan_under_out(tmp_path):
    g = _grid(tmp_path, cells=["world", "rigid/world"],
              vary={"train_envs": {"arg": "--data.train_envs", "values": [20, 0.5]}},
              extra_evaluations={"clutter8": {"clutter": 8}})
    out = tmp_path / "a" / "b" / "out"
    runs = plan_runs(load_grid(str(g)))
    assert len(runs) == 4 and all(out in r.run_dir.parents for r in runs)


def test_evaluate_default_out_from_cell_stays_under_the_output_root(tmp_path, monkeypatch, capsys):
    from lit_symplan.cli.main import main as cli
    monkeypatch.chdir(tmp_path)
    assert cli(["evaluate", "--planner", "straight", "--cell", "../../x", "--envs", "250", "--pairs", "1",
                "--no-progress", "--no-floors"]) == 2
    assert "must be a plain name" in capsys.readouterr().err
    assert list(tmp_path.rglob("*")) == []
