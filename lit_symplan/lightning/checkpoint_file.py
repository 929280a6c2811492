"""Reading a checkpoint file safely (``torch.load(weights_only=True)``, one-line errors), with no
Lightning import: ``Planner.from_checkpoint`` reads checkpoints without the trainer stack."""
from __future__ import annotations

import pickle
import re
import zipfile
from pathlib import Path
from typing import Union


def read_checkpoint(path: Union[str, Path], map_location="cpu") -> dict:
    """``torch.load(path, weights_only=True)`` of a Lightning checkpoint, with one-line errors:
    FileNotFoundError when it is missing, ValueError naming the file when it is not a torch
    archive (torch.save writes a zip; a text file or a truncated download is not one), when it
    holds pickled objects beyond tensors and plain data (refused before any of them runs: the
    offending global is named), or when it is not a dict with a ``state_dict``."""
    import torch

    from ..presets import checkpoint_path
    path = checkpoint_path(path)              # a shipped checkpoint by name (best_cpu) too
    if path.is_dir():
        inside = sorted(path.rglob("*.ckpt"))[:1]
        hint = f", e.g. {inside[0]}" if inside else ""
        raise ValueError(f"checkpoint {path} is a directory, not a checkpoint file: name a .ckpt file{hint}")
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
