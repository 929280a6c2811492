"""The fit CLI's checkpointing: ``last.ckpt`` is the state at the end of every training epoch,
``best-*.ckpt`` the best validation model, each file records which it is (``saved_as``), and
``--ckpt_path last`` names the newest ``last.ckpt`` under the run's root directory."""
from __future__ import annotations

import os
import pickle
import re
import zipfile
from pathlib import Path
from typing import Union

from lightning.pytorch.callbacks import ModelCheckpoint

LAST_NAME = ModelCheckpoint.CHECKPOINT_NAME_LAST + ModelCheckpoint.FILE_EXTENSION


def read_checkpoint(path: Union[str, Path], map_location="cpu") -> dict:
    """``torch.load(path, weights_only=True)`` of a Lightning checkpoint, with one-line errors:
    FileNotFoundError when it is missing, ValueError naming the file when it is not a torch
    archive (torch.save writes a zip; a text file or a truncated download is not one), when it
    holds pickled objects beyond tensors and plain data (refused before any of them runs: the
    offending global is named), or when it is not a dict with a ``state_dict``."""
    import torch

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"checkpoint {path} does not exist")
    if not zipfile.is_zipfile(path):
        raise ValueError(f"checkpoint {path} is not a torch checkpoint: torch.save writes a zip "
                         f"archive and this file is not one (truncated, or another kind of file)")
    try:
        ckpt = torch.load(path, map_location=map_location, weights_only=True)
    except pickle.UnpicklingError as exc:
        found = re.search(r"Unsupported global: (.*?) was not an allowed global", str(exc))
        what = f" ({found.group(1)})" if found else ""
        raise ValueError(f"checkpoint {path} refused: it holds pickled objects beyond tensors and "
                         f"plain data{what}, which weights_only loading does not execute") from None
    except Exception as exc:   # a damaged archive: zip, struct, EOF or runtime errors
        raise ValueError(f"checkpoint {path} is not a readable torch checkpoint "
                         f"({type(exc).__name__}: {' '.join(str(exc).split())[:200]})") from None
    if not isinstance(ckpt, dict) or "state_dict" not in ckpt:
        raise ValueError(f"checkpoint {path} has no state_dict (not a Lightning checkpoint)")
    return ckpt


class EpochCheckpoint(ModelCheckpoint):
    """A ModelCheckpoint whose last checkpoint does not depend on the monitored metric.

    Lightning writes ``last.ckpt`` only when a top-k checkpoint is written in the same step, so a
    run whose validation loss stopped improving keeps an old "last". Here ``last.ckpt`` is
    (re)written at the end of every training epoch, after that epoch's validation. Its state key
    is ModelCheckpoint's, so checkpoints of either class resume with the other.
    """

    _kind: str | None = None
    _last_step: int | None = None
    _lock = None

    def setup(self, trainer, pl_module, stage: str) -> None:
        """Resolve the directory, then (fit, rank zero) hold its output lock until the run ends:
        two fits writing one checkpoint directory (two ``--ckpt_path last`` resumes of one run,
        or two runs given one ``dirpath``) would overwrite each other's ``last.ckpt``; the
        second is refused in one line naming the first."""
        super().setup(trainer, pl_module, stage)
        if stage == "fit" and trainer.is_global_zero and self.dirpath and self._lock is None:
            from ..data.lock import output_lock
            lock = output_lock(self.dirpath, "fit")
            lock.__enter__()
            self._lock = lock

    def _release(self) -> None:
        lock, self._lock = self._lock, None
        if lock is not None:
            lock.__exit__(None, None, None)

    def teardown(self, trainer, pl_module, stage: str) -> None:
        self._release()
        super().teardown(trainer, pl_module, stage)

    def on_exception(self, trainer, pl_module, exception: BaseException) -> None:
        self._release()                 # a failed fit frees its directory (teardown may not run)

    @property
    def state_key(self) -> str:
        return super().state_key.replace(type(self).__qualname__, ModelCheckpoint.__qualname__, 1)

    def load_state_dict(self, state_dict: dict) -> None:
        """Lightning keeps a resumed run's best / last paths only if its directory equals the
        saved one as a string; a run started under a relative root saved relative paths, and the
        resumed callback holds the real path, so the state was dropped and the next epoch wrote
        ``last-v1.ckpt`` beside a stale ``last.ckpt``. Compare them as real paths instead."""
        state = dict(state_dict)
        for key in ("dirpath", "best_model_path", "kth_best_model_path", "last_model_path"):
            if state.get(key):
                state[key] = os.path.realpath(state[key])
        if state.get("best_k_models"):
            state["best_k_models"] = {os.path.realpath(k): v for k, v in state["best_k_models"].items()}
        super().load_state_dict(state)

    def _save_checkpoint(self, trainer, filepath: str) -> None:
        if filepath == self.last_model_path:
            self._kind = "last"
        elif filepath == self.best_model_path or filepath in self.best_k_models:
            self._kind = "best" if self.monitor is not None else "latest"
        else:
            self._kind = "other"
        try:
            super()._save_checkpoint(trainer, filepath)
        finally:
            self._kind = None

    def _save_last_checkpoint(self, trainer, monitor_candidates) -> None:
        super()._save_last_checkpoint(trainer, monitor_candidates)
        if self.save_last:
            self._last_step = trainer.global_step

    def on_save_checkpoint(self, trainer, pl_module, checkpoint: dict) -> None:
        if self._kind is not None:
            checkpoint["saved_as"] = self._kind

    def on_train_epoch_end(self, trainer, pl_module) -> None:
        super().on_train_epoch_end(trainer, pl_module)
        from lightning.pytorch.trainer.states import TrainerFn
        skip = bool(trainer.fast_dev_run) or trainer.sanity_checking or trainer.state.fn != TrainerFn.FITTING
        if self.save_last and not skip and self._last_step != trainer.global_step:
            self._save_last_checkpoint(trainer, self._monitor_candidates(trainer))


def last_checkpoints(roots) -> list[Path]:
    """Every ``last.ckpt`` under any of ``roots`` (searched recursively), the newest first;
    FileNotFoundError naming the roots when there is none."""
    roots = [Path(r) for r in dict.fromkeys(str(r) for r in roots if r)]
    found = {p.resolve() for r in roots if r.is_dir() for p in r.rglob(LAST_NAME) if p.is_file()}
    if not found:
        where = " or ".join(str(r) for r in roots) or "the current directory"
        raise FileNotFoundError(f"--ckpt_path last: no {LAST_NAME} under {where}; nothing to resume "
                                f"(start without --ckpt_path, or give a checkpoint file)")
    return sorted(found, key=lambda p: (p.stat().st_mtime_ns, str(p)), reverse=True)


def newest_last_checkpoint(roots) -> Path:
    """The most recently written ``last.ckpt`` under any of ``roots`` (searched recursively)."""
    return last_checkpoints(roots)[0]
