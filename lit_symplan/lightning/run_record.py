"""What a run records about itself: its resolved config, in its own directory and in its checkpoint.

``run_dir(trainer)`` is the directory of *this* run: the logger's own version directory
(``<save_dir>/<project>/<id>/`` for W&B, ``<save_dir>/<name>/version_<n>/`` for CSV and TensorBoard),
the one Lightning puts ``checkpoints/`` in. Lightning's ``trainer.log_dir`` is the W&B logger's
``save_dir`` itself, shared by every run under one root, so a second ``fit`` or a ``validate`` there
overwrote the first's ``config.yaml`` and ``heldout_curve.json``.

``RunConfig`` (LightningCLI's ``save_config_callback``) writes the resolved config (every
``--config`` file and flag applied: model, data, trainer settings, ``seed_everything``) to
``run_dir/config.yaml``, stores it in every checkpoint under ``CONFIG_KEY``, and logs it to each
logger as nested sections (``model.name``, ``data.init_args.seed``, ``trainer.max_epochs``,
``seed_everything``, ``subcommand``), so no key is a bare ``name`` or ``seed``.
"""
from __future__ import annotations

from pathlib import Path

from lightning.pytorch.cli import SaveConfigCallback

CONFIG_KEY = "symplan_run_config"      # the checkpoint's copy of the run's resolved config


def run_dir(trainer) -> Path | None:
    """This run's own directory (see the module docstring); the root when there is no logger."""
    logger = trainer.loggers[0] if trainer.loggers else None
    if logger is None:
        root = trainer.default_root_dir
        return Path(root) if root else None
    from lightning.pytorch.loggers import CSVLogger, TensorBoardLogger
    if isinstance(logger, (CSVLogger, TensorBoardLogger)):
        return Path(logger.log_dir)
    save_dir, name, version = logger.save_dir, logger.name, logger.version
    if save_dir is None:
        return Path(trainer.default_root_dir)
    parts = [str(p) for p in (name, version if isinstance(version, str) else f"version_{version}")
             if p is not None]
    return Path(save_dir, *parts)


class RunConfig(SaveConfigCallback):
    """The resolved config into the run's own directory, its checkpoints and its loggers."""

    def __init__(self, *args, **kwargs):
        kwargs["save_to_log_dir"] = False          # never the shared trainer.log_dir
        kwargs.pop("overwrite", None)
        super().__init__(*args, overwrite=False, **kwargs)
        self._dump: str | None = None

    def resolved(self) -> dict:
        import yaml
        if self._dump is None:
            self._dump = self.parser.dump(self.config, skip_none=False)
        return yaml.safe_load(self._dump)

    def save_config(self, trainer, pl_module, stage: str) -> None:
        from ..data.shards import atomic_write_text
        d = run_dir(trainer)
        self.resolved()
        if d is not None:
            d.mkdir(parents=True, exist_ok=True)
            atomic_write_text(d / self.config_filename, self._dump)
        cfg = self.resolved()
        cfg.pop("config", None)                    # the --config paths: machine-specific, not settings
        logged = {k: cfg[k] for k in ("model", "data", "trainer", "seed_everything", "ckpt_path", "run")
                  if k in cfg}
        logged["subcommand"] = str(getattr(stage, "value", stage))    # TrainerFn.FITTING -> "fit"
        for logger in trainer.loggers:
            logger.log_hyperparams(logged)

    def on_save_checkpoint(self, trainer, pl_module, checkpoint: dict) -> None:
        checkpoint[CONFIG_KEY] = self.resolved()
