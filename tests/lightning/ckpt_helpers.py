"""A callback for the checkpoint tests: a validation metric that gets worse every epoch."""
import lightning.pytorch as pl


class WorseningMetric(pl.Callback):
    """Logs ``val/worse`` = the epoch number, so epoch 0 stays the best under mode=min."""

    def on_validation_epoch_end(self, trainer, pl_module):
        if not trainer.sanity_checking:
            pl_module.log("val/worse", float(trainer.current_epoch))


class KillAtStep(pl.Callback):
    """SIGKILL this process once training reaches ``step`` (a kill at a known point, not a time)."""

    def __init__(self, step: int):
        self.step = step

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx):
        if trainer.global_step == self.step:
            import os
            import signal
            os.kill(os.getpid(), signal.SIGKILL)


class TermAtStep(pl.Callback):
    """SIGTERM this process once training reaches ``step`` (a scheduler's preemption at a known
    point); Lightning's handler stops the fit gracefully."""

    def __init__(self, step: int):
        self.step = step

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx):
        if trainer.global_step == self.step:
            import os
            import signal
            os.kill(os.getpid(), signal.SIGTERM)
