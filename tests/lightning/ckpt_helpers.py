"""A callback for the checkpoint tests: a validation metric that gets worse every epoch."""
import lightning.pytorch as pl


class WorseningMetric(pl.Callback):
    """Logs ``val/worse`` = the epoch number, so epoch 0 stays the best under mode=min."""

    def on_validation_epoch_end(self, trainer, pl_module):
        if not trainer.sanity_checking:
            pl_module.log("val/worse", float(trainer.current_epoch))
