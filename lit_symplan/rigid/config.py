"""Configs of the rigid cells: the cond_dim link for pose frames and safe rebuilding.

    model.field.init_args.frame  --(PoseFrame(...).cond_dim)-->  model.field.init_args.network.init_args.cond_dim

(the point frame's query numbers plus the 12 of the endpoint orientations). Stored configs are
rebuilt only from classes inside ``lit_symplan`` (``lightning.config.check_class_paths``).
"""
from __future__ import annotations

from pathlib import Path
from typing import Iterable, Optional, Union

import yaml
from jsonargparse import ArgumentParser, Namespace

from ..lightning.config import CONFIG_DIR, _first_line, check_class_paths

RIGID_BASE = CONFIG_DIR / "cells" / "rigid" / "base.yaml"
FRAME_KEY = "field.init_args.frame"
COND_DIM_KEY = "field.init_args.network.init_args.cond_dim"


def pose_cond_dim(frame) -> int:
    from .frames import PoseFrame, PoseFrameAveraging
    if isinstance(frame, (PoseFrame, PoseFrameAveraging)):
        return int(frame.cond_dim)
    if isinstance(frame, Namespace):
        frame = frame.as_dict()
    check_class_paths(frame, "frame")
    p = ArgumentParser(exit_on_error=False)
    p.add_argument("--frame", type=Union[PoseFrame, PoseFrameAveraging])
    return int(p.instantiate(p.parse_object({"frame": frame})).frame.cond_dim)


def add_rigid_links(parser, prefix: str = "model") -> None:
    parser.link_arguments(f"{prefix}.{FRAME_KEY}", f"{prefix}.{COND_DIM_KEY}", compute_fn=pose_cond_dim)


def build_rigid_module(config: dict, origin: str = "model config"):
    """A RigidPlannerModule from a ``model:`` dict (links applied), keeping it as hparams."""
    from .module import RigidPlannerModule
    if not isinstance(config, dict):
        raise ValueError(f"{origin} must be a mapping, got {type(config).__name__}")
    check_class_paths(config, origin)
    parser = ArgumentParser(exit_on_error=False)
    parser.add_class_arguments(RigidPlannerModule, "model", fail_untyped=False)
    add_rigid_links(parser)
    try:
        cfg = parser.parse_object({"model": config})
        full = yaml.safe_load(parser.dump(cfg, skip_link_targets=False, skip_none=False))["model"]
        module = parser.instantiate(cfg).model
    except Exception as exc:
        raise ValueError(f"{origin} is invalid: {_first_line(exc)}") from None
    module.hparams.update(full)
    module._rebuildable = True
    return module


def rigid_model_config(paths: Iterable[str]) -> dict:
    """The complete ``model:`` dict of rigid base.yaml + these files, in order."""
    from .module import RigidPlannerModule
    paths = [str(p) for p in paths]
    for p in paths:
        if not Path(p).is_file():
            raise FileNotFoundError(f"config file {p} does not exist")
    parser = ArgumentParser(exit_on_error=False, default_config_files=[str(RIGID_BASE)])
    parser.add_argument("--config", action="config")
    parser.add_class_arguments(RigidPlannerModule, "model", fail_untyped=False)
    add_rigid_links(parser)
    for key in ("trainer", "data", "checkpoint"):
        parser.add_argument(f"--{key}", type=Optional[dict], default=None)
    parser.add_argument("--seed_everything", type=Union[bool, int], default=True)
    try:
        cfg = parser.parse_args([a for p in paths for a in ("--config", p)])
    except Exception as exc:
        raise ValueError(f"config {' + '.join(paths)} is invalid: {_first_line(exc)}") from None
    return yaml.safe_load(parser.dump(cfg, skip_link_targets=False, skip_none=False))["model"]
