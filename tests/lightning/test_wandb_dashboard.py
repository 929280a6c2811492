"""W&B runs a user can slice: name <cell>-<scale>-s<seed>, group by cell, tags, files under the run's
default_root_dir, and the dashboard keys on fixed queries; checked in the offline run's own files."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from lit_symplan.cli.sweep import load_grid, plan_runs
from lit_symplan.cli.train import make_cli
from lit_symplan.lightning.wandb_run import run_identity, scale_from_configs

CONFIGS = Path(__file__).resolve().parents[2] / "configs"

DASHBOARD_KEYS = {"heldout/free", "heldout/best_of_k", "heldout/best_of_n_1", "heldout/best_of_n_2",
                  "heldout/best_of_n_4", "heldout/best_of_n_8", "residual/r_so2_K9", "residual/budget_so2_K9",
                  "residual/r_so2_K32", "residual/r_se3_K9", "residual/r_se3_K32", "train/lr",
                  "train/grad_norm",
                  "heldout/samples_3d", "heldout/samples_3d_env250_pair0", "heldout/samples_3d_env253_pair0"}


_BLOCK, _HEADER = 32768, 7                 # the log is LevelDB's: 32 KiB blocks, 7-byte record headers
_FULL, _FIRST, _MIDDLE, _LAST = 1, 2, 3, 4


def offline_records(path: Path):
    """The protobuf payloads of a .wandb transaction log, read from its documented LevelDB log layout
    (wandb 0.31 removed the Python reader this test used, so the test reads the file itself)."""
    raw = path.read_bytes()
    assert raw[:4] == b":W&B" and int.from_bytes(raw[4:6], "little") == 0xBEE1, f"{path} is not a W&B log"
    pos, parts = 7, []
    while pos + _HEADER <= len(raw):
        room = _BLOCK - pos % _BLOCK
        if room < _HEADER:                        # a block's tail too short for a header is padding
            pos += room
            continue
        crc, length, kind = raw[pos:pos + 4], int.from_bytes(raw[pos + 4:pos + 6], "little"), raw[pos + 6]
        if kind == 0 and length == 0 and crc == bytes(4):
            pos += room                           # zero padding to the block's end
            continue
        data = raw[pos + _HEADER:pos + _HEADER + length]
        pos += _HEADER + length
        if kind == _FULL:
            yield data
        elif kind == _FIRST:
            parts = [data]
        elif kind == _MIDDLE:
            parts.append(data)
        elif kind == _LAST:
            yield b"".join(parts + [data])
        else:
            raise AssertionError(f"{path}: unknown record type {kind} at byte {pos}")


def _write_log(path: Path, payloads) -> None:
    """A log in the same layout (crc left zero: the reader does not check it), records split across blocks."""
    out = bytearray(b":W&B" + (0xBEE1).to_bytes(2, "little") + b"\0")
    for data in payloads:
        first = True
        while True:
            room = _BLOCK - len(out) % _BLOCK
            if room < _HEADER:
                out += bytes(room)
                continue
            chunk, data = data[:room - _HEADER], data[room - _HEADER:]
            kind = (_FULL if not data else _FIRST) if first else (_LAST if not data else _MIDDLE)
            out += b"\1\1\1\1" + len(chunk).to_bytes(2, "little") + bytes([kind]) + chunk
            first = False
            if not data:
                break
    path.write_bytes(bytes(out))


def test_log_reader_reassembles_records_across_blocks(tmp_path):
    payloads = [b"a" * 10, bytes(range(256)) * 300, b"b" * (_BLOCK - 40), b"c" * 5]   # 76 KiB spans 3 blocks
    _write_log(tmp_path / "run-x.wandb", payloads)
    assert list(offline_records(tmp_path / "run-x.wandb")) == payloads
    (tmp_path / "bad.wandb").write_bytes(b"LevelDB" + bytes(20))
    with pytest.raises(AssertionError, match="not a W&B log"):
        list(offline_records(tmp_path / "bad.wandb"))


def read_offline_run(run_dir: Path) -> dict:
    """The run record (name, group, tags) and every logged history key of an offline .wandb file."""
    from wandb.proto import wandb_internal_pb2
    (path,) = run_dir.glob("run-*.wandb")
    out = {"keys": set()}
    for data in offline_records(path):
        rec = wandb_internal_pb2.Record()
        rec.ParseFromString(data)
        kind = rec.WhichOneof("record_type")
        if kind == "run":
            out.update(name=rec.run.display_name, group=rec.run.run_group, tags=list(rec.run.tags),
                       project=rec.run.project, job_type=rec.run.job_type)
            kind, rec = "config", rec.run                     # the run record carries the first config
        if kind == "config":
            for item in rec.config.update:
                key = item.key or ".".join(item.nested_key)
                out.setdefault("config", {})[key] = json.loads(item.value_json)
        elif kind == "history":
            out["keys"] |= {item.key or item.nested_key[0] for item in rec.history.item}   # media: nested
    return out


def fit_cmd(shards, root, cell="reduced", *extra):
    return ["fit", "--config", str(CONFIGS / "cells" / f"{cell}.yaml"),
            "--config", str(CONFIGS / "scale" / "tiny.yaml"),
            "--data.root", str(shards), "--trainer.default_root_dir", str(root),
            "--trainer.enable_progress_bar", "false", "--trainer.enable_model_summary", "false", *extra]


@pytest.mark.slow
def test_offline_run_files_carry_name_group_tags_and_dashboard_keys(tiny_shards, tmp_path, monkeypatch):
    monkeypatch.setenv("WANDB_MODE", "offline")
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)                          # nothing may land in ./runs or ./wandb
    root = tmp_path / "root"
    # its own process with its own W&B service (not this one's, named by WANDB_SERVICE if another test
    # started it), which has written the whole offline file once the process has ended
    env = {k: v for k, v in os.environ.items() if k != "WANDB_SERVICE"}
    cmd = fit_cmd(tiny_shards, root, "reduced_local", "--trainer.max_epochs", "1", "--seed_everything", "3",
                  "--run.tags", "[probe]")
    r = subprocess.run([sys.executable, "-m", "lit_symplan", *cmd], capture_output=True, text=True,
                       timeout=600,
                       env={**env, "WANDB_MODE": "offline", "OMP_NUM_THREADS": "1"})
    assert r.returncode == 0, r.stderr[-3000:]
    for noise in ("litlogger", "WeightAveraging", "LeafSpec"):      # fit says only what is ours to act on
        assert noise not in r.stderr, noise
    (run_dir,) = (root / "wandb").glob("offline-run-*")
    run = read_offline_run(run_dir)
    assert run["name"] == "reduced_local-tiny-s3" and run["group"] == "reduced_local"
    assert run["project"] == "lit_symplan"
    assert set(run["tags"]) == {"frame:Reduced", "mechanism:none", "objective:FlowMatching", "scale:tiny",
                                "train_envs:4", "local_geometry", "probe"}
    missing = DASHBOARD_KEYS - run["keys"]
    assert not missing, f"not logged: {sorted(missing)}"
    assert len(list(run_dir.rglob("*.plotly.json"))) >= 5          # query 0 + 4 fixed environment views
    assert list(cwd.iterdir()) == []
    assert list(root.rglob("last.ckpt"))                           # checkpoints below the root too
    # the config: in sections, nothing bare; the trainer settings and the seed are in it
    config = run["config"]
    assert run["job_type"] == "fit" and config["subcommand"] == "fit"
    assert not {"name", "seed", "lr"} & set(config), sorted(config)
    assert config["model"]["name"] == "reduced_local" and config["seed_everything"] == 3
    assert config["trainer"]["max_epochs"] == 1 and config["trainer"]["default_root_dir"] == str(root)
    # a validate in the same root is a run of its own, with its own job type and files
    (ckpt,) = root.rglob("last.ckpt")
    fit_dir = ckpt.parent.parent
    assert (fit_dir / "config.yaml").is_file() and (fit_dir / "heldout_curve.json").is_file()
    fit_files = {f: (fit_dir / f).read_bytes() for f in ("config.yaml", "heldout_curve.json")}
    cmd = ["validate", *fit_cmd(tiny_shards, root, "reduced_local", "--seed_everything", "3")[1:],
           "--ckpt_path", str(ckpt)]
    r = subprocess.run([sys.executable, "-m", "lit_symplan", *cmd], capture_output=True, text=True,
                       timeout=600, env={**env, "WANDB_MODE": "offline", "OMP_NUM_THREADS": "1"})
    assert r.returncode == 0, r.stderr[-3000:]
    (val_dir,) = [d for d in (root / "wandb").glob("offline-run-*") if d != run_dir]
    val = read_offline_run(val_dir)
    assert val["job_type"] == "validate" and val["name"] == "reduced_local-tiny-s3-validate"
    assert {f: (fit_dir / f).read_bytes() for f in fit_files} == fit_files      # the fit's files kept
    assert not (root / "config.yaml").exists() and not (root / "heldout_curve.json").exists()
    assert len(list(root.rglob("config.yaml"))) == 2                          # one per run
    from lit_symplan.lightning.checkpoint import read_checkpoint
    from lit_symplan.lightning.run_record import CONFIG_KEY
    stored = read_checkpoint(ckpt)[CONFIG_KEY]                                   # and in the checkpoint
    assert stored["trainer"]["max_epochs"] == 1 and stored["seed_everything"] == 3


def test_dashboard_can_be_turned_off_and_other_loggers_are_left_alone(tiny_shards, tmp_path, monkeypatch):
    monkeypatch.setenv("WANDB_MODE", "offline")
    names = lambda cli: [type(c).__name__ for c in cli.trainer.callbacks]   # noqa: E731
    cli = make_cli(fit_cmd(tiny_shards, tmp_path / "a", "reduced", "--run.dashboard", "false"), run=False)
    assert "HeldoutFreeRate" not in names(cli)
    cli = make_cli(fit_cmd(tiny_shards, tmp_path / "b", "reduced", "--run.dashboard_every", "2"), run=False)
    held = [c for c in cli.trainer.callbacks if type(c).__name__ == "HeldoutFreeRate"]
    assert len(held) == 1 and held[0].every_n_epochs == 2 and "ResidualCallback" in names(cli)
    cli = make_cli(fit_cmd(tiny_shards, tmp_path / "c", "reduced", "--trainer.logger", "CSVLogger",
                           "--trainer.logger.save_dir", str(tmp_path / "c")), run=False)
    assert "HeldoutFreeRate" not in names(cli)
    cli = make_cli(fit_cmd(tiny_shards, tmp_path / "d", "reduced", "--trainer.logger.init_args.name", "mine",
                           "--trainer.logger.init_args.tags", "[x]"), run=False)
    assert cli.trainer.logger._wandb_init["name"] == "mine" and "x" in cli.trainer.logger._wandb_init["tags"]
    assert "scale:tiny" in cli.trainer.logger._wandb_init["tags"]
    assert Path(cli.trainer.logger.save_dir) == tmp_path / "d"
    cli = make_cli(fit_cmd(tiny_shards, tmp_path / "e", "reduced", "--trainer.logger", "WandbLogger"),
                   run=False)
    assert Path(cli.trainer.logger.save_dir) == tmp_path / "e"        # not the working directory
    assert cli.trainer.logger._wandb_init["group"] == "reduced"


def test_sweep_passes_the_names_and_groups_fit_gives_itself(tiny_shards, tmp_path, monkeypatch):
    monkeypatch.setenv("WANDB_MODE", "offline")
    grid = tmp_path / "g.yaml"
    grid.write_text(json.dumps({"name": "g", "out": str(tmp_path / "runs"), "cells": ["world", "reduced_fa"],
                                "scale": "configs/scale/tiny.yaml", "seeds": [1],
                                "vary": {"train_envs": {"arg": "--data.train_envs", "values": [3]}}}))
    runs = plan_runs(load_grid(str(grid)))
    assert sorted(r.cell for r in runs) == ["reduced_fa-train_envs3", "world-train_envs3"]
    for r in runs:
        args = r.fit_cmd[r.fit_cmd.index("fit"):] + ["--data.root", str(tiny_shards)]
        init = make_cli(args, run=False).trainer.logger._wandb_init
        assert init["name"] == f"{r.cell}-tiny-s1" and init["group"] == r.cell
        assert "train_envs:3" in init["tags"] and "scale:tiny" in init["tags"]
        bare = [a for a in args if not a.startswith("--run.")]          # fit's own naming agrees
        own = make_cli(bare, run=False).trainer.logger._wandb_init
        assert own["name"] == init["name"].replace("-train_envs3", "") and own["tags"] == init["tags"]
    fa = next(r for r in runs if r.cell.startswith("reduced_fa"))
    init = make_cli(fa.fit_cmd[fa.fit_cmd.index("fit"):] + ["--data.root", str(tiny_shards)],
                    run=False).trainer.logger._wandb_init
    assert "mechanism:FrameAveraging" in init["tags"] and "frame:Reduced" in init["tags"]


def test_identity_of_configs():
    cfg = {"seed_everything": 2, "config": ["configs/cells/world.yaml", "configs/scale/paper.yaml"],
           "data": {"train_envs": [0, 1, 2]},
           "model": {"name": "world_se3_aug",
                     "augmentation": {"class_path": "lit_symplan.frames.SE3Augmentation"},
                     "objective": {"class_path": "lit_symplan.objectives.DDPM"},
                     "field": {"init_args": {
                         "frame": {"class_path": "lit_symplan.frames.World"},
                         "network": {"class_path": "lit_symplan.models.SO2EquivariantTCN"}}}}}
    ident = run_identity(cfg)
    assert ident["name"] == "world_se3_aug-paper-s2" and ident["group"] == "world_se3_aug"
    assert ident["tags"] == ["frame:World", "mechanism:SE3Augmentation", "mechanism:SO2EquivariantTCN",
                             "objective:DDPM", "scale:paper", "train_envs:3"]
    assert scale_from_configs(["configs/cells/reduced.yaml"]) == "base"
    cfg["run"] = {"name": "n", "group": "g", "scale": "s", "tags": ["t"]}
    tags = ident["tags"][:-2] + ["scale:s", "train_envs:3", "t"]
    assert run_identity(cfg) == {"name": "n", "group": "g", "tags": tags}


def test_dashboard_callbacks_only_for_point_mass_cells():
    """The held-out callbacks measure point-mass problems: a pose cell (frame on SE3Poses) gets
    none under a W&B logger, a point-mass cell gets both."""
    from lit_symplan.lightning.wandb_run import add_dashboard_callbacks

    def cfg(space):
        frame = {"class_path": "lit_symplan.frames.Reduced",
                 "init_args": {} if space is None else {"space": {"class_path": space}}}
        return {"trainer": {"logger": {"class_path": "lightning.pytorch.loggers.WandbLogger"}},
                "model": {"field": {"init_args": {"frame": frame}}}}
    assert len(add_dashboard_callbacks(cfg(None))) == 5               # held-out + 4 residuals
    assert len(add_dashboard_callbacks(cfg("lit_symplan.geometry.Euclidean3"))) == 5
    assert add_dashboard_callbacks(cfg("lit_symplan.geometry.SE3Poses")) == []
