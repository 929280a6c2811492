"""`python -m lit_symplan fit|validate|test --config configs/cells/<cell>.yaml [--config <scale>.yaml]`.

LightningCLI over ``PlannerModule`` and ``ExpertDataModule``. ``configs/base.yaml`` is read
first (a default config file), so a cell file holds only its difference from it; later
``--config`` files and ``--key value`` flags override earlier ones. Links (not YAML
interpolation) fill the values one part determines for another:

    model.field.init_args.frame        -> model.field.init_args.network.init_args.cond_dim
                                          (and state_features, velocity_dim: the frame's state space)
    seed_everything                    -> data.seed

A forced checkpoint callback (``--checkpoint.*``, ``lit_symplan.lightning.checkpoint``) keeps the
best validation model (``best-*.ckpt``) and the state at the end of every epoch (``last.ckpt``);
``fit --ckpt_path <last.ckpt>`` resumes the same run (optimizer, schedule, EMA, RNG), and
``--ckpt_path last`` the newest state (``last*.ckpt``, furthest trained) under
``trainer.default_root_dir`` (and ``--checkpoint.dirpath``) whose model config is this one, writing
on into that checkpoint's directory, always to ``last.ckpt``. A fit holds the lock of its
``trainer.default_root_dir`` (when given) while it trains: one fit per run directory. A ``fit``
whose config disagrees with the checkpoint it resumes is refused (one line naming the run and
the first differing key), never silently overridden by the checkpoint's.
The default logger is Weights & Biases in offline mode (``WANDB_MODE=offline`` unless set), under
``trainer.default_root_dir`` unless its ``save_dir`` is given, named ``<cell>-<scale>-s<seed>``,
grouped by cell and tagged with frame, mechanism, objective, scale and training environments, with
the held-out and residual callbacks on fixed queries added (lightning/wandb_run.py, ``--run.*``); pick
CSV / TensorBoard with ``--trainer.logger CSVLogger`` or in YAML. A bad config (unknown class,
wrong key, missing data directory) fails with one line before any training step.
"""
from __future__ import annotations

import argparse
import os
import sys
import warnings
from pathlib import Path
from typing import Any

SUBCOMMANDS = ("fit", "validate", "test")


def _seed_to_int(seed: Any) -> int:
    """seed_everything may be an int or a bool (True = random); the data seed must be an int."""
    return int(seed) if isinstance(seed, int) and not isinstance(seed, bool) else 0


DEFAULT_LOG_DIR = "runs"


def _build_cli_class():
    from lightning.pytorch.cli import LightningCLI

    from ..lightning.checkpoint import EpochCheckpoint, last_checkpoints
    from ..lightning.wandb_run import (
        add_dashboard_callbacks,
        add_run_arguments,
        apply_identity,
        save_dir_under_root,
    )

    class SymplanCLI(LightningCLI):
        """LightningCLI with the project's links, forced checkpointing and W&B-offline default."""

        def add_arguments_to_parser(self, parser) -> None:
            from ..lightning.config import add_model_links
            add_model_links(parser, "model")
            add_run_arguments(parser)              # --run.*: W&B name, group, tags, dashboard
            parser.link_arguments("seed_everything", "data.init_args.seed", compute_fn=_seed_to_int)
            parser.add_lightning_class_args(EpochCheckpoint, "checkpoint")
            parser.set_defaults({
                "checkpoint.monitor": "val/loss", "checkpoint.mode": "min", "checkpoint.save_last": True,
                "checkpoint.save_top_k": 1, "checkpoint.filename": "best-{epoch:03d}-{step}",
                "checkpoint.auto_insert_metric_name": False,
            })

        def _parse_ckpt_path(self) -> None:
            # LightningCLI re-parses a checkpoint's hyper-parameters into the config, which
            # imports every class_path it names: vet them first (weights_only load, allow-list).
            sub = self.config.get("subcommand")
            cfg = self.config[sub] if sub else None
            ckpt_path = cfg.get("ckpt_path") if sub else None
            if ckpt_path == "last":
                ckpt_dir = (cfg.get("checkpoint") or {}).get("dirpath")
                found = last_checkpoints([cfg.trainer.get("default_root_dir") or ".", ckpt_dir])
                if sub == "fit":       # only the run of this config goes on
                    ckpt_path = next((str(p) for p in found if not self._disagreement(sub, p)), None)
                    if ckpt_path is None:
                        raise ValueError(f"--ckpt_path last: the newest {found[0].name} is {found[0]}, a run "
                                         f"of another config ({self._disagreement(sub, found[0])}); resume "
                                         f"it with its own config or name a checkpoint file")
                else:
                    ckpt_path = str(found[0])
                cfg.ckpt_path = ckpt_path
                if sub == "fit" and cfg.get("checkpoint") is not None and not ckpt_dir:
                    cfg.checkpoint.dirpath = str(Path(ckpt_path).parent)   # the same run goes on
            if ckpt_path and Path(ckpt_path).is_file():
                why = self._disagreement(sub, ckpt_path)
                if why and sub == "fit":
                    raise ValueError(f"--ckpt_path {ckpt_path}: the checkpoint's model config differs from "
                                     f"this config ({why}); resume with the run's own config")
            super()._parse_ckpt_path()

        def _disagreement(self, sub: str, ckpt_path) -> str:
            """'' when resuming ``ckpt_path`` keeps this config's model as it is, else the first
            differing key (and how many more). Vets the checkpoint first (allow-list)."""
            import copy

            from ..lightning.checkpoint import read_checkpoint
            from ..lightning.config import check_model_config
            hp = dict(read_checkpoint(ckpt_path).get("hyper_parameters", {}))
            hp.pop("_instantiator", None)
            check_model_config({k: v for k, v in hp.items() if not k.startswith("_")},
                               f"checkpoint {ckpt_path}")
            if not hp:
                return ""
            mine = self.config[sub].model
            theirs = self.parser.parse_object({sub: {"model": hp}}, copy.deepcopy(self.config))[sub].model
            a, b = _flatten(mine), _flatten(theirs)
            keys = [k for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
            if not keys:
                return ""
            more = f", and {len(keys) - 1} more" if len(keys) > 1 else ""
            return f"model.{keys[0]}: checkpoint {b.get(keys[0])!r}, config {a.get(keys[0])!r}{more}"

        def _run_subcommand(self, subcommand: str) -> None:
            """A fit holds its run directory's lock (``trainer.default_root_dir`` when given) while
            it trains: one fit per run directory at a time."""
            from lightning.pytorch.utilities import rank_zero_only

            from ..lightning.checkpoint import run_directory_lock
            root = self.config[subcommand].trainer.get("default_root_dir") if subcommand == "fit" else None
            root = root if rank_zero_only.rank == 0 else None     # DDP: the launching process holds it
            with run_directory_lock(root):
                super()._run_subcommand(subcommand)

        def before_instantiate_classes(self) -> None:
            cfg = self.config[self.subcommand] if self.subcommand else self.config
            from ..lightning.config import check_model_config
            check_model_config(cfg.get("model"), "model config")
            if self.subcommand in (None, "fit"):
                check_epochs(cfg.trainer)
            # Without validation environments there is no val/loss to rank checkpoints by.
            val = data_args(cfg).get("val_envs")
            if val in (0, [], None) and cfg.get("checkpoint") is not None:
                cfg.checkpoint.monitor = None
            _default_logger_under_root(cfg.trainer)
            save_dir_under_root(cfg)               # also a WandbLogger named without its save_dir
            apply_identity(cfg, self.subcommand or "fit")   # W&B name, group, tags, job type
            if self.subcommand in (None, "fit"):   # None: make_cli(run=False), the fit parser
                add_dashboard_callbacks(cfg)       # held-out free / best-of-N / residual / 3D views

    return SymplanCLI


def _flatten(node, prefix: str = "") -> dict:
    """A nested config (Namespace / dict / list) -> {dotted key: leaf value}."""
    if hasattr(node, "as_dict"):
        node = node.as_dict()
    if isinstance(node, dict):
        items = node.items()
    elif isinstance(node, (list, tuple)):
        items = ((str(i), v) for i, v in enumerate(node))
    else:
        return {prefix: node}
    out = {}
    for k, v in items:
        out.update(_flatten(v, f"{prefix}.{k}" if prefix else str(k)))
    return out


def check_epochs(trainer_cfg) -> None:
    """``--trainer.max_epochs`` in 1..MAX_EPOCHS, or -1 only beside a positive ``max_steps``
    (Lightning reads -1 as "forever"); None keeps Lightning's default. ValueError naming the bound."""
    from ..constants import MAX_EPOCHS
    epochs, steps = trainer_cfg.get("max_epochs"), trainer_cfg.get("max_steps")
    bound = f"1..{MAX_EPOCHS} (MAX_EPOCHS in lit_symplan/constants.py)"
    if epochs is None:
        return
    if epochs == -1:
        if steps is None or steps < 1:
            raise ValueError(f"--trainer.max_epochs -1 trains forever: give --trainer.max_steps N >= 1, or "
                             f"max_epochs in {bound}")
        return
    if not 1 <= epochs <= MAX_EPOCHS:
        raise ValueError(f"--trainer.max_epochs must be in {bound}, got {epochs}")


def data_args(cfg) -> dict:
    """The data module's init_args of a parsed config (data is chosen by class_path: the expert
    shards' ``ExpertDataModule`` by default, ``CouplingDataModule`` for reflow)."""
    data = cfg.get("data")
    args = data.get("init_args") if hasattr(data, "get") else None
    return args if args is not None else {}


def trainer_defaults() -> dict:
    return {"logger": {"class_path": "lightning.pytorch.loggers.WandbLogger",
                       "init_args": {"project": "lit_symplan", "offline": True, "save_dir": DEFAULT_LOG_DIR}}}


def _default_logger_under_root(trainer_cfg) -> None:
    """The default logger (and so the checkpoints Lightning puts in its directory) writes under
    ``trainer.default_root_dir``, so each run's files sit below its root."""
    lg, root = trainer_cfg.get("logger"), trainer_cfg.get("default_root_dir")
    default = trainer_defaults()["logger"]
    if not root or not hasattr(lg, "get") or lg.get("class_path") != default["class_path"]:
        return
    args = lg.get("init_args")
    if args is not None and args.get("save_dir") == DEFAULT_LOG_DIR:
        args.save_dir = str(root)


PROG = "python -m lit_symplan"
DESCRIPTIONS = {            # one line each, the first of --help after the usage
    "fit": "Train a learned planner (LightningCLI: configs/base.yaml, then each --config).",
    "validate": "Validate a learned planner (LightningCLI: a config and --ckpt_path).",
    "test": "Test a learned planner (LightningCLI: a config and --ckpt_path).",
}


def headline(subcommand: str) -> dict:
    """The subcommand parser's usage line and one-line description: ``--help`` starts with
    ``usage: python -m lit_symplan fit ...``, not jsonargparse's full option list. (jsonargparse
    sets a subcommand's ``prog`` itself, to ``<prog> [options] fit``, so the usage is given.)"""
    return {"usage": f"{PROG} {subcommand} [-c CONFIG ...] [--KEY VALUE ...]",
            "description": DESCRIPTIONS[subcommand]}


FULL_HELP = "--help-full"
#: the options most runs set, as the short help lists them (each one is LightningCLI's: a test checks)
SHORT_OPTIONS = (
    ("-c, --config CONFIG", "a YAML file or a packaged preset name, read after configs/base.yaml; "
                            "repeat it, later files override earlier ones"),
    ("--print_config", "print the complete config these arguments give, and exit"),
    ("--seed_everything SEED", "the run's seed (also the data's)"),
    ("--ckpt_path PATH", "a checkpoint to resume (fit) or to evaluate (validate, test); "
                         "`last`: the newest last.ckpt under the run's root"),
    ("--trainer.max_epochs N", "Lightning's Trainer options, --trainer.KEY VALUE"),
    ("--trainer.default_root_dir DIR", "where the run's checkpoints and logs go (default runs/)"),
    ("--trainer.logger LOGGER", "W&B offline by default; CSVLogger or TensorBoardLogger"),
    ("--model.name NAME", "the cell name in result tables; --model.KEY VALUE sets the PlannerModule"),
    ("--model.lr LR", "AdamW's learning rate (also --model.warmup_steps, --model.ema_decay)"),
    ("--model.precision PRECISION", "the network's precision: 32, bf16 or auto (bf16 where native)"),
    ("--data.root DIR", "the expert shards (`generate` writes them); --data.KEY VALUE sets the data "
                        "module, --data.help CLASS lists its options"),
    ("--checkpoint.monitor KEY", "what ranks best-*.ckpt (val/loss); --checkpoint.KEY VALUE"),
    ("--run.name NAME", "the W&B run's name (default <cell>-<scale>-s<seed>); --run.KEY VALUE"),
)
EXAMPLE = "python -m lit_symplan fit -c configs/cells/reduced_local.yaml -c configs/scale/cpu.yaml"


def short_help(subcommand: str) -> str:
    """``fit --help`` (and validate's, test's): the headline, the options most runs set and the
    presets, without importing Lightning or building the CLI (``--help-full`` does: every option)."""
    import textwrap

    from ..presets import presets
    h = headline(subcommand)
    lines = [f"usage: {h['usage']}", "", h["description"], "",
             f"The options most runs set. `{PROG} {subcommand} {FULL_HELP}` lists every option",
             "(LightningCLI's listing, several hundred lines; it builds the whole CLI).", "", "options:"]
    for flag, text in (("-h, --help", "this short help"), (FULL_HELP, "every option, then exit"),
                       *SHORT_OPTIONS):
        lines += textwrap.wrap(text, width=96, initial_indent=f"  {flag:<31} ", subsequent_indent=" " * 34)
    groups: dict[str, list[str]] = {}
    for name in presets():
        folder, _, stem = name.rpartition("/")
        groups.setdefault(folder, []).append(stem.rsplit(".", 1)[0])
    lines += ["", f"presets (`{PROG} presets` lists their paths):"]
    for folder in sorted(g for g in groups if g.count("/") >= 1 and "grids" not in g):
        lines += textwrap.wrap(", ".join(groups[folder]), width=96, initial_indent=f"  {folder + '/':<21} ",
                               subsequent_indent=" " * 24)
    lines += ["", "example:", f"  {EXAMPLE}"]
    return "\n".join(lines)


def help_request(argv: list[str]) -> str:
    """"short" for -h / --help (the short help), "full" for --help-full, else ""."""
    if FULL_HELP in argv:
        return "full"
    return "short" if any(a in ("-h", "--help") for a in argv) else ""


def make_cli(args: list[str], run: bool = True):
    """Build (and with run=True execute) the CLI on ``args`` = [subcommand, options...].

    run=False builds model, data and trainer without running (the subcommand is dropped).
    """
    import lightning.pytorch as pl

    from ..lightning.config import BASE_CONFIG
    from ..lightning.module import PlannerModule
    os.environ.setdefault("WANDB_MODE", "offline")
    defaults = [str(BASE_CONFIG)] if BASE_CONFIG.is_file() else []
    kwargs = {"default_config_files": defaults, "exit_on_error": False}
    if run:
        parser_kwargs = {"exit_on_error": False, "prog": PROG,
                         **{c: {**kwargs, **headline(c)} for c in SUBCOMMANDS}}
    else:   # no subcommands: the parser is the fit parser itself
        parser_kwargs = {**kwargs, **headline("fit")}
        args = args[1:] if args and args[0] in SUBCOMMANDS else args
    cli_cls = _build_cli_class()
    from ..lightning.run_record import RunConfig
    _quiet_lightning_tips()
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*is an instance of `nn.Module`.*")
        # said on every fit and none of them ours to act on: the EMA is a WeightAveraging that never
        # shards; Lightning's own use of a deprecated torch pytree API
        warnings.filterwarnings("ignore", message=".*WeightAveraging doesn't support sharding.*")
        warnings.filterwarnings("ignore", message=".*isinstance\\(treespec, LeafSpec\\)` is deprecated.*")
        # the dispatcher hands us sys.argv[2:] as args on purpose
        warnings.filterwarnings("ignore", message=".*LightningCLI's args parameter is intended.*")
        return cli_cls(PlannerModule, pl.LightningDataModule, subclass_mode_model=False,
                       subclass_mode_data=True,
                       args=args, run=run, auto_configure_optimizers=False,
                       save_config_callback=RunConfig, trainer_defaults=trainer_defaults(),
                       parser_kwargs=parser_kwargs)


class _NoAdvert:
    """A logging filter that drops Lightning's advertisement for its cloud logger."""

    def filter(self, record) -> bool:
        return "litlogger" not in record.getMessage()


def _quiet_lightning_tips() -> None:
    import logging
    log = logging.getLogger("lightning.pytorch.utilities.rank_zero")
    if not any(isinstance(f, _NoAdvert) for f in log.filters):
        log.addFilter(_NoAdvert())


def _one_line(exc: BaseException) -> str:
    """The reason, on one line. jsonargparse reports a data module that failed to build as "Does
    not validate against any of the Union subtypes" with the module's own error in a list below:
    that error is the reason."""
    text = str(exc)
    if text.startswith("Does not validate against any of the Union subtypes"):
        reasons = [line.strip()[2:] for line in text.splitlines() if line.strip().startswith("- ")
                   and "Expected a <class 'NoneType'>" not in line]
        if reasons:
            text = reasons[0]
    msg = " ".join(text.split())
    return msg if msg else type(exc).__name__


def resolve_config_args(argv: list[str]) -> list[str]:
    """Each ``--config``/``-c`` file named as a preset (``configs/cells/world.yaml``) that is not a
    file here becomes the packaged preset's path, so a fit runs from any directory; a YAML path
    that is neither is refused in one line naming both places (presets.find_config)."""
    from ..presets import find_config
    out, i = [], 0
    while i < len(argv):
        a = argv[i]
        if a in ("--config", "-c") and i + 1 < len(argv):
            out += [a, _resolved(argv[i + 1], find_config)]
            i += 2
            continue
        if a.startswith("--config="):
            a = "--config=" + _resolved(a[len("--config="):], find_config)
        out.append(a)
        i += 1
    return out


def _resolved(value: str, find_config) -> str:
    return str(find_config(value)) if value.endswith((".yaml", ".yml")) else value


def check_fit_argv(argv: list[str]) -> None:
    """Every class a fit command line names, in its ``--config`` files or as a ``--key value``, is
    held to the allow-list (``lit_symplan.class_paths``) before jsonargparse imports anything."""
    from ..class_paths import check_argument_value, check_fit_config, check_yaml_file
    i = 0
    while i < len(argv):
        a = argv[i]
        key, value = (a.split("=", 1) + [None])[:2] if a.startswith("--") else (a, None)
        if value is None and a.startswith("-") and i + 1 < len(argv) and not argv[i + 1].startswith("-"):
            value, i = argv[i + 1], i + 1
        if key in ("--config", "-c") and value is not None:
            if Path(value).is_file():
                check_yaml_file(value)
            else:                                  # an inline config: a whole fit config
                import yaml
                try:
                    inline = yaml.safe_load(value)
                except yaml.YAMLError:
                    inline = None
                check_fit_config(inline, "--config")
        elif key.startswith("--") and value is not None:
            check_argument_value(key, value)
        i += 1


def main(argv: list[str], command: str = "fit") -> int:
    if command not in SUBCOMMANDS:
        raise ValueError(f"unknown training command {command!r} (one of {', '.join(SUBCOMMANDS)})")
    wants = help_request(argv)
    if wants == "short":
        print(short_help(command))
        return 0
    if wants == "full":                          # LightningCLI's own --help
        argv = ["--help" if a == FULL_HELP else a for a in argv]
    argv = resolve_config_args(list(argv))
    check_fit_argv(argv)
    from .parent_watch import watch_parent
    watch_parent()                               # a sweep's fit dies with its sweep
    try:
        from lightning.pytorch.utilities.exceptions import SIGTERMException
    except ImportError:                          # older Lightning: no such exception to tell apart
        SIGTERMException = ()
    try:
        cli = make_cli([command, *argv])
    except SIGTERMException:
        # Lightning stops a fit on SIGTERM (a preemption, a `kill`) by raising this SystemExit,
        # whose exit code is 0: the epochs it did not train would pass for a finished run
        # (``sweep`` would evaluate it). Say so and exit 128 + SIGTERM instead.
        print(f"error: {command} stopped by SIGTERM before its max_epochs: the last end-of-epoch state is "
              f"in last.ckpt; resume with --ckpt_path last", file=sys.stderr)
        return 143
    except argparse.ArgumentError as exc:       # jsonargparse: unknown class, wrong key, bad value
        raise ValueError(f"bad config: {_one_line(exc)}") from None
    except ValueError as exc:                   # a part refused its arguments (data root, val_envs)
        raise ValueError(_one_line(exc)) from None
    except SystemExit as exc:                   # --help / --print_config exit cleanly
        return int(exc.code or 0) if isinstance(exc.code, int) else 0
    if command == "fit":
        report_checkpoints(cli)
    finish_wandb_runs(cli)
    return 0


def finish_wandb_runs(cli) -> None:
    """End the W&B run this command's loggers started: W&B keeps one run a process, and a
    ``WandbLogger`` made while one is open logs into it, so a second fit in the same process (a
    notebook, a script calling ``main`` twice) would write into the first fit's run."""
    from lightning.pytorch.loggers import WandbLogger
    for logger in getattr(getattr(cli, "trainer", None), "loggers", None) or []:
        if isinstance(logger, WandbLogger) and getattr(logger, "_experiment", None) is not None:
            logger.experiment.finish()


def report_checkpoints(cli) -> None:
    """Say where fit left its checkpoints and how to evaluate them (stderr, after training)."""
    import sys
    ck = getattr(cli.trainer, "checkpoint_callback", None)
    best, last = (getattr(ck, k, "") or "" for k in ("best_model_path", "last_model_path"))
    if not (best or last):
        return
    name = getattr(cli.model, "name", "planner")
    if best:
        print(f"best checkpoint (validation loss): {best}", file=sys.stderr)
    if last:
        print(f"last checkpoint (end of the final epoch): {last}", file=sys.stderr)
    print(f"evaluate it on the 500 held-out problems: python -m lit_symplan evaluate --ckpt {last or best} "
          f"--out outputs/{name}", file=sys.stderr)
