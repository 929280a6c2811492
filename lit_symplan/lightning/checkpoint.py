"""The fit CLI's checkpointing: ``last.ckpt`` is the state at the end of every training epoch,
``best-*.ckpt`` the best validation model, each file records which it is (``saved_as``), and
``--ckpt_path last`` names the newest state under the run's root directory: of every
``last*.ckpt`` there (``last.ckpt``, and a ``last-vN.ckpt`` an older version left), the one
furthest trained. A fit always writes its state to ``last.ckpt`` (never ``last-vN``: it holds
its directory's lock, so the file is its own), and a resumed run copied to another directory
carries on its best / last bookkeeping there."""
from __future__ import annotations

import os
import re
from contextlib import contextmanager
from pathlib import Path

from lightning.pytorch.callbacks import ModelCheckpoint

from .checkpoint_file import read_checkpoint  # noqa: F401  (its home needs no Lightning)

LAST_NAME = ModelCheckpoint.CHECKPOINT_NAME_LAST + ModelCheckpoint.FILE_EXTENSION
LAST_GLOB = ModelCheckpoint.CHECKPOINT_NAME_LAST + "*" + ModelCheckpoint.FILE_EXTENSION
_LAST_VERSION = re.compile(re.escape(ModelCheckpoint.CHECKPOINT_NAME_LAST) + r"(-v\d+)?"
                           + re.escape(ModelCheckpoint.FILE_EXTENSION) + "$")


_RUN_DIRECTORIES: set[str] = set()     # run directories this process holds the lock of (fit)


@contextmanager
def run_directory_lock(root):
    """Hold ``root``'s output lock for one fit (``data.lock``): a second fit of one run directory
    (a rerun sweep beside its orphaned fit, two resumes of one run) is refused in one line naming
    the first. The checkpoint callback takes no second lock on the same directory."""
    if not root:
        yield None
        return
    from ..data.lock import output_lock
    real = os.path.realpath(root)
    with output_lock(root, "fit"):
        _RUN_DIRECTORIES.add(real)
        try:
            yield root
        finally:
            _RUN_DIRECTORIES.discard(real)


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
        if (stage == "fit" and trainer.is_global_zero and self.dirpath and self._lock is None
                and os.path.realpath(self.dirpath) not in _RUN_DIRECTORIES):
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
        ``last-v1.ckpt`` beside a stale ``last.ckpt``. Compare them as real paths instead; and a
        run whose directory was copied (``cp -a runs/a runs/b``) goes on in the copy: each saved
        path whose file the copy holds under the same name is read as that file."""
        state = dict(state_dict)
        for key in ("dirpath", "best_model_path", "kth_best_model_path", "last_model_path"):
            if state.get(key):
                state[key] = os.path.realpath(state[key])
        if state.get("best_k_models"):
            state["best_k_models"] = {os.path.realpath(k): v for k, v in state["best_k_models"].items()}
        here = os.path.realpath(self.dirpath) if self.dirpath else None
        if here and state.get("dirpath") and state["dirpath"] != here:
            moved = self._moved(state, here)
            if moved is not None:
                state = moved
        super().load_state_dict(state)

    @staticmethod
    def _moved(state: dict, here: str) -> dict | None:
        """The state with its directory read as ``here``, if every file it names is in ``here``
        under the same name (a copied run), else None (Lightning keeps only best_model_path)."""
        def mv(path):
            return os.path.join(here, os.path.basename(path)) if path else path
        paths = [state.get(k) for k in ("best_model_path", "kth_best_model_path")]
        paths += list(state.get("best_k_models") or {})
        if not all(os.path.isfile(mv(p)) for p in paths if p):
            return None
        out = dict(state, dirpath=here)
        for key in ("best_model_path", "kth_best_model_path", "last_model_path"):
            out[key] = mv(state.get(key))
        if state.get("best_k_models"):
            out["best_k_models"] = {mv(k): v for k, v in state["best_k_models"].items()}
        return out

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
        """Always ``last.ckpt``: this fit holds its directory's lock, so the file is its own to
        overwrite; Lightning would version it (``last-v1.ckpt``) whenever the name exists and is not
        the path it restored, and a later ``--ckpt_path last`` would then find two states."""
        if not self.save_last:
            return
        plain = self.format_checkpoint_name(monitor_candidates, self.CHECKPOINT_NAME_LAST)
        self.last_model_path = plain                    # Lightning's versioning loop stops at once
        super()._save_last_checkpoint(trainer, monitor_candidates)
        self._last_step = trainer.global_step
        if trainer.is_global_zero:                      # an older version's state is superseded now
            here = (trainer.global_step, trainer.current_epoch)
            for old in Path(plain).parent.glob(LAST_GLOB):
                if old.name != Path(plain).name and _LAST_VERSION.match(old.name) \
                        and training_progress(old) <= here:
                    self._remove_checkpoint(trainer, str(old))

    def on_save_checkpoint(self, trainer, pl_module, checkpoint: dict) -> None:
        if self._kind is not None:
            checkpoint["saved_as"] = self._kind

    def on_train_epoch_end(self, trainer, pl_module) -> None:
        super().on_train_epoch_end(trainer, pl_module)
        from lightning.pytorch.trainer.states import TrainerFn
        skip = bool(trainer.fast_dev_run) or trainer.sanity_checking or trainer.state.fn != TrainerFn.FITTING
        if self.save_last and not skip and self._last_step != trainer.global_step:
            self._save_last_checkpoint(trainer, self._monitor_candidates(trainer))


def is_last_name(name: str) -> bool:
    """Whether a file name is an end-of-epoch state's (last.ckpt, last-vN.ckpt)."""
    return bool(_LAST_VERSION.match(name))


def training_progress(path) -> tuple:
    """(global_step, epoch) a checkpoint was saved at, read without its tensors' data; a file
    that cannot be read ranks first (``inf``), so whoever resumes it says what is wrong with it."""
    import torch
    try:
        ck = torch.load(path, map_location="cpu", weights_only=True, mmap=True)
        return (int(ck.get("global_step", -1)), int(ck.get("epoch", -1)))
    except Exception:   # noqa: BLE001 - any unreadable file: surfaced by read_checkpoint later
        return (float("inf"), float("inf"))


def last_checkpoints(roots) -> list[Path]:
    """Every end-of-epoch state (``last.ckpt``, ``last-vN.ckpt``) under any of ``roots``
    (searched recursively), the newest state first: the furthest trained (global step, epoch),
    then the most recently written; FileNotFoundError naming the roots when there is none."""
    roots = [Path(r) for r in dict.fromkeys(str(r) for r in roots if r)]
    found = {p.resolve() for r in roots if r.is_dir() for p in r.rglob(LAST_GLOB)
             if p.is_file() and _LAST_VERSION.match(p.name)}
    if not found:
        where = " or ".join(str(r) for r in roots) or "the current directory"
        raise FileNotFoundError(f"--ckpt_path last: no {LAST_NAME} under {where}; nothing to resume "
                                f"(start without --ckpt_path, or give a checkpoint file)")
    return sorted(found, key=lambda p: (training_progress(p), p.stat().st_mtime_ns, str(p)), reverse=True)


def newest_last_checkpoint(roots) -> Path:
    """The newest end-of-epoch state under any of ``roots`` (``last_checkpoints``)."""
    return last_checkpoints(roots)[0]
