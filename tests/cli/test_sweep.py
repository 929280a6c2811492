"""The sweep runner: grid validation, run planning (seed-matched, {run_dir}), resume by skipping."""
from pathlib import Path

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
        ev = r.evals["eval"]
        assert list(r.evals) == ["eval"] and ev[ev.index("--cell") + 1] == r.cell


def test_a_cell_of_another_state_space_is_evaluated_under_its_model_name(tmp_path):
    runs = plan_runs(load_grid(str(_grid(tmp_path, cells=["rigid/world", "arm/base_yaw_local"], seeds=[0]))))
    for r, name in zip(runs, ("rigid_world", "arm_base_yaw_local")):
        ev = r.evals["eval"]
        assert ev[ev.index("--cell") + 1] == name                  # what report and the paper table key on
        assert r.run_dir == tmp_path / "out" / r.cell / "seed0"    # the folder keeps the config's path
        assert r.fit_cmd[r.fit_cmd.index("--config") + 1] == f"configs/cells/{r.cell}.yaml"
        assert f"--run.group={name}" in r.fit_cmd


def test_finished_runs_are_skipped(tmp_path):
    runs = plan_runs(load_grid(str(_grid(tmp_path))))
    (runs[1].run_dir / "eval").mkdir(parents=True)
    (runs[1].run_dir / "eval" / "metrics.json").write_text("{}")
    assert [r.done for r in runs] == [False, True, False, False]


def test_vary_crosses_cells_and_extra_evaluations_each_get_a_folder(tmp_path):
    """The scaling grid: one run per (cell, value, seed), the varied argument last so it wins over
    fit_args, the value tagged on every evaluation; extra evaluations override `evaluate` keys."""
    g = _grid(tmp_path, seeds=[0], fit_args=["--data.train_envs=60"],
              evaluate={"envs": "250-251", "tag": "train_envs=60"},
              vary={"train_envs": {"arg": "--data.train_envs", "values": [20, 125]}},
              extra_evaluations={"clutter8": {"clutter": 8, "no-residual": True, "no-floors": False}})
    runs = plan_runs(load_grid(str(g)))
    assert [r.cell for r in runs] == ["world-train_envs20", "world-train_envs125",
                                      "reduced-train_envs20", "reduced-train_envs125"]
    r = runs[1]
    assert r.run_dir == tmp_path / "out" / "world-train_envs125" / "seed0"
    assert r.fit_cmd[-1] == "--data.train_envs=125" and "--data.train_envs=60" in r.fit_cmd
    assert list(r.evals) == ["eval", "eval_clutter8"]
    for name, cmd in r.evals.items():
        assert cmd[cmd.index("--out") + 1] == str(r.run_dir / name)
        assert cmd[cmd.index("--cell") + 1] == "world"                # the config cell, for report
        tags = [cmd[i + 1] for i, a in enumerate(cmd) if a == "--tag"]
        assert tags == ["train_envs=125"]                             # the axis replaced the fixed tag
    assert "--clutter" in r.evals["eval_clutter8"] and "--clutter" not in r.evals["eval"]
    c8 = r.evals["eval_clutter8"]
    assert c8[c8.index("--no-residual") + 1] == "--tag" and "--no-floors" not in c8   # flags are bare
    # done only once every evaluation exists: a new extra evaluation re-opens a finished run
    (r.run_dir / "eval").mkdir(parents=True)
    (r.run_dir / "eval" / "metrics.json").write_text("{}")
    assert not r.done and r.eval_done("eval")
    (r.run_dir / "eval_clutter8").mkdir()
    (r.run_dir / "eval_clutter8" / "metrics.json").write_text("{}")
    assert r.done


def test_cell_args_go_to_their_cell_only_and_after_fit_args(tmp_path):
    g = _grid(tmp_path, seeds=[0], fit_args=["--model.compile=true"],
              cell_args={"reduced": ["--model.compile=false"]})
    world, reduced = plan_runs(load_grid(str(g)))
    assert "--model.compile=false" not in world.fit_cmd
    assert reduced.fit_cmd.index("--model.compile=false") > reduced.fit_cmd.index("--model.compile=true")
    # the shipped grid that compiles every cell leaves the SO(2) trunk (which compile does not cover) eager
    so2 = [r for r in plan_runs(load_grid("configs/grids/recipe_cpu.yaml")) if r.cell == "reduced_so2"][0]
    assert so2.fit_cmd.index("--model.compile=false") > so2.fit_cmd.index("--model.compile=true")


@pytest.mark.parametrize("bad,msg", [({"cells": ["nope"]}, "cell 'nope'"), ({"colour": 1}, "unknown keys"),
                                     ({"cell_args": {"translation": ["--x=1"]}}, "not one of its cells"),
                                     ({"cell_args": {"world": "--x=1"}}, "cell_args.world must be"),
                                     ({"scale": "configs/scale/none.yaml"}, "scale file"),
                                     ({"vary": {"train_envs": [20, 60]}}, "vary.train_envs must be"),
                                     ({"vary": {"e": {"arg": "data.train_envs", "values": [2]}}},
                                      "command-line"),
                                     ({"extra_evaluations": {"c8": 8}}, "extra_evaluations.c8"),
                                     ({"checkpoint": "latest"}, "checkpoint must be")])
def test_bad_grids_fail_before_work(tmp_path, bad, msg):
    with pytest.raises(ValueError, match=msg):
        load_grid(str(_grid(tmp_path, **bad)))
    with pytest.raises(ValueError, match="--seeds"):
        load_grid(str(_grid(tmp_path)), seeds=0)


GRIDS = sorted(Path("configs/grids").glob("*.yaml"))


@pytest.mark.parametrize("grid", GRIDS, ids=[g.stem for g in GRIDS])
def test_every_shipped_grid_loads_and_plans(grid):
    """Each grid names existing cells and scale, and plans one run per cell x variant x seed,
    its main evaluation on the 500 held-out problems (extra ones may use other envs), unless
    the grid is a diagnostic on training scenes and says so with seen-envs."""
    g = load_grid(str(grid))
    runs = plan_runs(g)
    n_var = 1
    for axis in (g.get("vary") or {}).values():
        n_var *= len(axis["values"])
    assert len(runs) == len(g["cells"]) * n_var * len(g["seeds"])
    assert len({r.run_dir for r in runs}) == len(runs)
    for r in runs:
        cmd = r.evals["eval"]
        if "--seen-envs" in cmd:
            assert int(cmd[cmd.index("--envs") + 1].split("-")[-1]) < 250
            continue
        assert cmd[cmd.index("--envs") + 1] == "250-299" and cmd[cmd.index("--pairs") + 1] == "10"


def test_several_grids_share_one_pool_but_never_one_run_dir(tmp_path, capsys):
    from lit_symplan.cli.sweep import main
    a = _grid(tmp_path, seeds=[0])
    b_dir = tmp_path / "b"
    b_dir.mkdir()
    b = _grid(b_dir, seeds=[3], cells=["reduced"])
    assert main(["--grid", str(a), "--grid", str(b), "--dry-run"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 3 and "--seed_everything=3" in lines[-1]
    with pytest.raises(ValueError, match="same run directory"):
        main(["--grid", str(a), "--grid", str(a), "--dry-run"])


def test_execute_fits_once_evaluates_what_is_missing_and_reports_failures(tmp_path):
    """The run loop on stand-in commands: the fit leaves a checkpoint, each evaluation writes its
    metrics.json (and its log inside its own folder); a rerun redoes nothing; a failing
    evaluation is reported by name, not raised."""
    import sys

    from lit_symplan.cli.sweep import Run, execute
    run_dir = tmp_path / "world" / "seed0"
    fit = [sys.executable, "-c", f"import pathlib; p = pathlib.Path({str(run_dir)!r}) / 'v' / 'best.ckpt'; "
           "p.parent.mkdir(parents=True); p.write_text('x'); print('fitted')"]

    def ev(name, ok=True):
        out = run_dir / name
        return [sys.executable, "-c", f"import pathlib, sys; assert {ok}, 'bad options'; "
                f"(pathlib.Path({str(out)!r}) / 'metrics.json').write_text('{{}}'); print(sys.argv[1:])"]

    run = Run("world", 0, run_dir, fit, {"eval": ev("eval"), "eval_c8": ev("eval_c8")})
    assert execute(run)["status"] == "ok" and run.done
    assert "--ckpt" in (run_dir / "eval_c8" / "evaluate.log").read_text()
    assert sorted(p.name for p in run_dir.glob("eval*")) == ["eval", "eval_c8"]     # no stray .log
    assert execute(run)["status"] == "skipped"
    bad = Run("world", 0, run_dir, fit, {**run.evals, "eval_c16": ev("eval_c16", ok=False)})
    res = execute(bad)
    assert res["status"].startswith("evaluate failed") and "eval_c16" in res["status"]
    assert (run_dir / "fit.log").read_text().count("fitted") == 1                     # fitted once only


def test_a_fit_stopped_part_way_resumes_from_last_ckpt(tmp_path):
    """A fit that died after writing last.ckpt (no fit.done) is rerun with --ckpt_path last and
    its log appended to; a fresh run directory gets no --ckpt_path."""
    import sys

    from lit_symplan.cli.sweep import Run, execute
    run_dir = tmp_path / "world" / "seed0"
    # stand-in fit: the first call writes last.ckpt and dies; later calls succeed
    fit = [sys.executable, "-c", "import pathlib, sys; "
           f"d = pathlib.Path({str(run_dir)!r}) / 'v'; d.mkdir(parents=True, exist_ok=True); "
           "first = not (d / 'last.ckpt').exists(); (d / 'last.ckpt').write_text('x'); "
           "print('args', sys.argv[1:]); sys.exit(3 if first else 0)"]
    ev = [sys.executable, "-c", f"import pathlib; (pathlib.Path({str(run_dir / 'eval')!r}) / 'metrics.json')"
          ".write_text('{}')"]
    run = Run("world", 0, run_dir, fit, {"eval": ev})
    assert execute(run)["status"].startswith("fit failed")
    assert execute(run)["status"] == "ok"
    log = (run_dir / "fit.log").read_text()
    assert "args []" in log and "args ['--ckpt_path', 'last']" in log


def test_find_checkpoint_best_or_last(tmp_path):
    """best: the newest non-last file (the best-validation one); last: the newest last.ckpt,
    the final state, even when a best file was written after it."""
    import os

    from lit_symplan.cli.sweep import find_checkpoint
    run = tmp_path / "run" / "version_0" / "checkpoints"
    run.mkdir(parents=True)
    for i, name in enumerate(["last.ckpt", "best-003-40.ckpt"]):
        (run / name).write_text(name)
        os.utime(run / name, (1000 + i, 1000 + i))
    assert find_checkpoint(tmp_path / "run").name == "best-003-40.ckpt"
    assert find_checkpoint(tmp_path / "run", "last").name == "last.ckpt"
    with pytest.raises(ValueError, match="checkpoint must be"):
        find_checkpoint(tmp_path / "run", "newest")
    (run / "last.ckpt").unlink()
    with pytest.raises(FileNotFoundError, match="no last.ckpt"):
        find_checkpoint(tmp_path / "run", "last")


def test_a_second_sweep_on_one_out_is_refused_before_any_run(tmp_path):
    from lit_symplan.cli.sweep import main
    from lit_symplan.data.lock import OutputLocked, output_lock, read_holder
    g = _grid(tmp_path, seeds=[0])
    for r in plan_runs(load_grid(str(g))):                  # every run done: the control runs nothing
        (r.run_dir / "eval").mkdir(parents=True)
        (r.run_dir / "eval" / "metrics.json").write_text("{}")
    out = tmp_path / "out"
    with output_lock(out, "sweep"):
        with pytest.raises(OutputLocked, match=r"is being written by `sweep` \(pid"):
            main(["--grid", str(g)])
        assert not (out / "sweep_t.json").exists()            # refused before it wrote anything
        assert main(["--grid", str(g), "--dry-run"]) == 0      # a dry run writes nothing, needs no lock
    assert main(["--grid", str(g)]) == 0                        # control: free again, so it runs
    assert (out / "sweep_t.json").exists() and read_holder(out) == {}
