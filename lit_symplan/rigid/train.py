"""``python -m lit_symplan.rigid.train fit --config configs/cells/rigid/<cell>.yaml [--config configs/cells/rigid/scale_<s>.yaml]``

LightningCLI over ``RigidPlannerModule`` and ``RigidDataModule``, with
``configs/cells/rigid/base.yaml`` read first (cell files hold only their difference), the
pose-frame cond_dim link, forced best/last checkpointing on val/loss, Lightning's default
logger under ``trainer.default_root_dir``.
Exits 2 with a one-line reason on a bad config.
"""
from __future__ import annotations

import argparse
import sys
import warnings

from .config import RIGID_BASE, add_rigid_links

SUBCOMMANDS = ("fit", "validate", "test")


def make_cli(args: list[str], run: bool = True):
    from lightning.pytorch.callbacks import ModelCheckpoint
    from lightning.pytorch.cli import LightningCLI

    from .datamodule import RigidDataModule
    from .module import RigidPlannerModule

    class RigidCLI(LightningCLI):
        def add_arguments_to_parser(self, parser) -> None:
            add_rigid_links(parser, "model")
            parser.link_arguments("seed_everything", "data.seed",
                                  compute_fn=lambda s: int(s) if isinstance(s, int) and not isinstance(s, bool) else 0)
            parser.add_lightning_class_args(ModelCheckpoint, "checkpoint")
            parser.set_defaults({"checkpoint.monitor": "val/loss", "checkpoint.mode": "min",
                                 "checkpoint.save_last": True, "checkpoint.save_top_k": 1,
                                 "checkpoint.filename": "best-{epoch:03d}-{step}",
                                 "checkpoint.auto_insert_metric_name": False})

    kw = {"default_config_files": [str(RIGID_BASE)], "exit_on_error": False}
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*is an instance of `nn.Module`.*")
        warnings.filterwarnings("ignore", message=".*LightningCLI's args parameter is intended.*")
        return RigidCLI(RigidPlannerModule, RigidDataModule, subclass_mode_model=False, subclass_mode_data=False,
                        args=args, run=run, auto_configure_optimizers=False,
                        save_config_kwargs={"overwrite": True},
                        parser_kwargs={"exit_on_error": False, **{c: dict(kw) for c in SUBCOMMANDS}})


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] not in SUBCOMMANDS:
        print(f"usage: python -m lit_symplan.rigid.train {{{','.join(SUBCOMMANDS)}}} --config ...", file=sys.stderr)
        return 2
    try:
        make_cli(argv)
    except (argparse.ArgumentError, ValueError, FileNotFoundError) as exc:
        print(f"error: {' '.join(str(exc).split())[:500]}", file=sys.stderr)
        return 2
    except SystemExit as exc:
        return int(exc.code or 0) if isinstance(exc.code, int) else 0
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
