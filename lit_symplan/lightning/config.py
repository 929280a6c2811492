"""Model configs: the argument links shared by the CLI and ``Planner``, and safe rebuilding.

A cell config names its parts by ``class_path``. Values that one part
determines for another are *linked*, not repeated in YAML:

    model.field.init_args.frame --(its cond_dim)--> model.field.init_args.network.init_args.cond_dim

so switching ``frame`` in a cell file is enough: World supplies 6 query numbers, Translation
3, Reduced / FrameAveraging 1 (12 more on poses). The frame's state space likewise sets the
network's ``state_features`` and ``velocity_dim`` (3 and 3 for the point mass, 9 and 6 for poses)
and its ``space`` (as a class_path, so the stored config stays plain YAML): where the network's
local geometry is read.
(The encoder's ``query_dim`` is set explicitly by the one cell
that needs it, query_conditioned: the SO(2) encoder has no such argument to link to.)

A stored config (checkpoint hyper-parameters) is rebuilt only if every ``class_path`` in it
names a class defined inside ``lit_symplan`` (or a prefix the user trusts explicitly): a
checkpoint from someone else can name which of *our* classes to build, nothing else
(``lit_symplan.class_paths``, the one allow-list every YAML the package reads goes through).
"""
from __future__ import annotations

from typing import Any, Iterable, Optional, Union

import yaml
from jsonargparse import ArgumentParser, Namespace

from ..class_paths import PACKAGE_PREFIXES, check_class_paths, check_yaml_file
from ..constants import CONFIG_DIR
from ..frames.base import Frame

ALLOWED_CLASS_PREFIXES = PACKAGE_PREFIXES   # the classes a checkpoint may name (class_paths.py)
BASE_CONFIG = CONFIG_DIR / "base.yaml"
FRAME_KEY = "field.init_args.frame"
NETWORK_KEY = "field.init_args.network.init_args"


def check_model_config(config: Any, origin: str = "model config") -> None:
    """check_class_paths, plus: callable-typed parts (``augmentation``) only as class_path dicts.

    jsonargparse would also accept a dotted *function* path for a Callable argument, which the
    class_path allow-list cannot see; so a bare string there is refused.
    """
    check_class_paths(config, origin)
    if isinstance(config, Namespace):
        config = config.as_dict()
    aug = config.get("augmentation") if isinstance(config, dict) else None
    if aug is not None and not (isinstance(aug, dict) and "class_path" in aug):
        raise ValueError(f"{origin}: augmentation must be null or a class_path mapping, got {aug!r}")


def configured_frame(frame):
    """The frame a config names, instantiated (frames are tiny and parameter-free)."""
    if isinstance(frame, Frame):
        return frame
    if isinstance(frame, Namespace):
        frame = frame.as_dict()
    check_class_paths(frame, "frame")
    p = ArgumentParser(exit_on_error=False)
    p.add_argument("--frame", type=Frame)
    return p.instantiate(p.parse_object({"frame": frame})).frame


def frame_cond_dim(frame) -> int:
    """Number of query numbers the configured frame supplies."""
    return int(configured_frame(frame).cond_dim)


def space_config(frame) -> dict:
    """The configured frame's state space as a class_path mapping (it takes no arguments)."""
    space = configured_frame(frame).space
    return {"class_path": f"{type(space).__module__}.{type(space).__name__}"}


#: network argument <- what the frame (and its state space) determines
NETWORK_LINKS = {
    "cond_dim": frame_cond_dim,
    "state_features": lambda frame: configured_frame(frame).space.feature_dim,
    "velocity_dim": lambda frame: configured_frame(frame).space.tangent_dim,
    "space": space_config,
}


def add_model_links(parser: ArgumentParser, prefix: str = "model") -> None:
    """The parse-time links of a PlannerModule config (see module docstring)."""
    for arg, compute in NETWORK_LINKS.items():
        parser.link_arguments(f"{prefix}.{FRAME_KEY}", f"{prefix}.{NETWORK_KEY}.{arg}", compute_fn=compute)


def model_parser(links: bool = True) -> ArgumentParser:
    """A parser for a ``model:`` section (PlannerModule init args)."""
    from .module import PlannerModule  # Lightning: only when a LightningModule is built
    parser = ArgumentParser(exit_on_error=False)
    parser.add_class_arguments(PlannerModule, "model", fail_untyped=False)
    if links:
        add_model_links(parser)
    return parser


def resolve_model_config(config: dict, links: bool = True,
                         origin: str = "model config") -> tuple[dict, Namespace, ArgumentParser]:
    """Validate and complete a ``model:`` dict -> (plain full dict, parsed namespace, parser)."""
    if not isinstance(config, dict):
        raise ValueError(f"{origin} must be a mapping of PlannerModule arguments, got "
                         f"{type(config).__name__}")
    check_model_config(config, origin)
    parser = model_parser(links=links)
    try:
        cfg = parser.parse_object({"model": config})
    except Exception as exc:   # jsonargparse reports argparse.ArgumentError / ValueError
        raise ValueError(f"{origin} is invalid: {_first_line(exc)}") from None
    full = yaml.safe_load(parser.dump(cfg, skip_link_targets=False, skip_none=False))["model"]
    return full, cfg, parser


def build_module(config: dict, links: bool = True, origin: str = "model config"):
    """Instantiate a PlannerModule from a ``model:`` dict and keep that dict as its hparams."""
    full, cfg, parser = resolve_model_config(config, links=links, origin=origin)
    try:
        module = parser.instantiate(cfg).model
    except Exception as exc:
        raise ValueError(f"{origin} could not be built: {_first_line(exc)}") from None
    module.hparams.update(full)
    module._rebuildable = True
    return module


def build_parts(config: dict, origin: str = "model config") -> tuple:
    """The field, objective and planning defaults of a ``model:`` dict (a checkpoint's stored
    config), built without the LightningModule, so without importing Lightning: the same
    allow-list (``check_model_config``), the same links and the same classes as ``build_module``
    (whose module holds just these: the objective and augmentation have no weights), one-line
    ValueErrors naming ``origin``. The other training arguments are not needed to sample."""
    if not isinstance(config, dict):
        raise ValueError(f"{origin} must be a mapping of PlannerModule arguments, got "
                         f"{type(config).__name__}")
    check_model_config(config, origin)
    from ..models.field import VelocityField
    from ..objectives.base import Objective
    from .planning_defaults import planning_defaults
    parser = ArgumentParser(exit_on_error=False)
    parser.add_argument("--model.field", type=VelocityField)
    parser.add_argument("--model.objective", type=Objective)
    add_model_links(parser)
    try:
        cfg = parser.parse_object({"model": {k: config.get(k) for k in ("field", "objective")}})
    except Exception as exc:   # jsonargparse reports argparse.ArgumentError / ValueError
        raise ValueError(f"{origin} is invalid: {_first_line(exc)}") from None
    try:
        built = parser.instantiate(cfg).model
        defaults = planning_defaults(config)
    except Exception as exc:
        raise ValueError(f"{origin} could not be built: {_first_line(exc)}") from None
    return built.field, built.objective, defaults


def config_parser() -> ArgumentParser:
    """The model view of a ``fit`` config file: base.yaml + ``--config`` files, links applied.

    Accepts the same YAML as the CLI (``trainer`` / ``data`` sections are carried as plain
    dicts and ignored), so ``Planner.from_config`` builds exactly the model ``fit`` would.
    """
    from .module import PlannerModule
    defaults = [str(BASE_CONFIG)] if BASE_CONFIG.is_file() else []
    parser = ArgumentParser(exit_on_error=False, default_config_files=defaults)
    parser.add_argument("--config", action="config")
    parser.add_class_arguments(PlannerModule, "model", fail_untyped=False)
    add_model_links(parser)
    for key in ("trainer", "data"):
        parser.add_argument(f"--{key}", type=Optional[dict], default=None)
    parser.add_argument("--seed_everything", type=Union[bool, int], default=True)
    parser.add_argument("--ckpt_path", type=Optional[str], default=None)
    return parser


def model_config_from_files(paths: Iterable[str]) -> dict:
    """The complete ``model:`` dict that base.yaml + these files (in order) define."""
    from ..presets import find_config
    paths = [str(find_config(p)) for p in paths]      # a preset name finds the packaged file
    for p in paths:                                   # vetted before jsonargparse imports a class
        check_yaml_file(p)
    parser = config_parser()
    args = [a for p in paths for a in ("--config", p)]
    try:
        cfg = parser.parse_args(args)
    except Exception as exc:
        raise ValueError(f"config {' + '.join(paths)} is invalid: {_first_line(exc)}") from None
    check_model_config(cfg.model, " + ".join(paths))
    return yaml.safe_load(parser.dump(cfg, skip_link_targets=False, skip_none=False))["model"]


def _first_line(exc: BaseException) -> str:
    msg = " ".join(str(exc).split())
    return msg[:500] if msg else type(exc).__name__
