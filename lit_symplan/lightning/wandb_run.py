"""What a W&B run is called, how it is grouped and tagged, and what its dashboard shows.

``fit`` (cli/train.py) fills these into a ``WandbLogger`` from the run's own config, unless the
logger's ``name`` / ``group`` were given (``tags`` given there are kept and extended):

    name    <cell>-<scale>-s<seed>            e.g. reduced_local-cpu-s0
    group   <cell>                            the seeds of one cell aggregate in the W&B UI
    tags    frame:<Frame>, mechanism:<...> (none | RollAugmentation | SE3Augmentation |
            FrameAveraging | SO2EquivariantTCN), objective:<FlowMatching | DDPM>, scale:<scale>,
            train_envs:<n>, and local_geometry when the network reads it

A WandbLogger at its own default ``save_dir`` (the working directory) is moved under
``trainer.default_root_dir`` (``save_dir_under_root``), as the default logger is.

``cell`` is ``model.name``; ``scale`` is ``--run.scale`` or else the stem of the last ``--config``
file in a ``scale/`` folder (configs/scale/cpu.yaml -> cpu; "base" when there is none); ``seed``
is ``seed_everything``. ``--run.name`` / ``--run.group`` / ``--run.tags`` override (``sweep``
passes its own names and groups this way, so they do not depend on the logger).

The dashboard: with a W&B logger, ``fit`` adds ``HeldoutFreeRate`` and ``ResidualCallback``
(eval/callbacks.py) every ``--run.dashboard_every`` epochs unless the config already has them
(``--run.dashboard false`` adds nothing). Both measure fixed problems (held-out environments
250-259 x 2 pairs; residual on 250-253 x 2 pairs with fixed noise), so every run of a sweep is
compared on the same queries: ``heldout/free``, ``heldout/best_of_k``, ``heldout/best_of_n_<N>``,
``residual/r_<so2|se3>_K<9|32>``, ``residual/budget_<so2|se3>_K<9|32>`` and the 3D views
``heldout/samples_3d`` and ``heldout/samples_3d_env<e>_pair<p>``. Every logger also gets
``train/lr`` and ``train/grad_norm`` (the module), and the resolved config as nested sections
(``model.*``, ``data.*``, ``trainer.*``, ``seed_everything``; lightning/run_record.py). The W&B job
type is the command (fit, validate, test).
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

WANDB_LOGGER = "lightning.pytorch.loggers.WandbLogger"
HELDOUT_CALLBACK = "lit_symplan.eval.callbacks.HeldoutFreeRate"
RESIDUAL_CALLBACK = "lit_symplan.eval.callbacks.ResidualCallback"


def _get(node: Any, *keys, default=None):
    for k in keys:
        if node is None:
            return default
        node = node.get(k) if hasattr(node, "get") else getattr(node, k, None)
    return default if node is None else node


def _class_name(node) -> str | None:
    cp = _get(node, "class_path")
    return str(cp).rsplit(".", 1)[-1] if cp else None


def scale_from_configs(config_paths) -> str:
    """The stem of the last config file inside a folder named ``scale`` ("base" if none)."""
    name = "base"
    for p in config_paths or []:
        p = Path(str(getattr(p, "relative", None) or getattr(p, "absolute", None) or p))
        if p.parent.name == "scale":
            name = p.stem
    return name


def _seed(value) -> str:
    return str(value) if isinstance(value, int) and not isinstance(value, bool) else "random"


def _data_arg(cfg, key: str):
    """A data module argument of a parsed config (init_args of its class_path, or a plain dict)."""
    return _get(cfg, "data", "init_args", key, default=_get(cfg, "data", key))


def _train_envs(value) -> str:
    if isinstance(value, (list, tuple)):
        return str(len(value))
    return str(value)


def run_tags(cfg, scale: str) -> list[str]:
    """frame / mechanism / objective / scale / train_envs tags of a fit config."""
    model = _get(cfg, "model")
    field_args = _get(model, "field", "init_args")
    frame = _get(field_args, "frame")
    network = _get(field_args, "network")
    mechanisms = []
    frame_name = _class_name(frame) or "?"
    if frame_name == "FrameAveraging":
        mechanisms.append("FrameAveraging")
        frame_name = _class_name(_get(frame, "init_args", "frame")) or "Reduced"
    aug = _class_name(_get(model, "augmentation"))
    if aug:
        mechanisms.append(aug)
    if _class_name(network) == "SO2EquivariantTCN":
        mechanisms.append("SO2EquivariantTCN")
    tags = [f"frame:{frame_name}"] + [f"mechanism:{m}" for m in mechanisms or ["none"]]
    tags += [f"objective:{_class_name(_get(model, 'objective')) or '?'}", f"scale:{scale}",
             f"train_envs:{_train_envs(_data_arg(cfg, 'train_envs'))}"]
    if _get(network, "init_args", "local_geometry"):
        tags.append("local_geometry")
    return tags


def run_identity(cfg) -> dict:
    """{"name", "group", "tags"} of a fit config (see the module docstring)."""
    run = _get(cfg, "run") or {}
    scale = _get(run, "scale") or scale_from_configs(_get(cfg, "config"))
    cell = str(_get(cfg, "model", "name") or "planner")
    tags = run_tags(cfg, scale) + [str(t) for t in (_get(run, "tags") or [])]
    return {"name": _get(run, "name") or f"{cell}-{scale}-s{_seed(_get(cfg, 'seed_everything'))}",
            "group": _get(run, "group") or cell, "tags": list(dict.fromkeys(tags))}


def is_wandb(logger_cfg) -> bool:
    cp = _get(logger_cfg, "class_path")
    return bool(cp) and str(cp).rsplit(".", 1)[-1] == "WandbLogger"


def apply_identity(cfg, job_type: str | None = None) -> dict | None:
    """Fill name / group / tags and the job type (the command: fit, validate, test) into the
    config's WandbLogger (given values win; tags merge); a validate or test run is named
    ``<name>-<command>``, so it is never a second run of the fit's name. Returns the identity, or
    None when the logger is not W&B."""
    logger = _get(cfg, "trainer", "logger")
    if not is_wandb(logger):
        return None
    ident = run_identity(cfg)
    if job_type not in (None, "fit"):
        ident["name"] = f"{ident['name']}-{job_type}"
    args = logger.get("init_args")
    if job_type is not None and _get(args, "job_type") is None:
        args["job_type"] = job_type
    if _get(args, "name") is None:
        args["name"] = ident["name"]
    if _get(args, "group") is None:
        args["group"] = ident["group"]
    given = list(_get(args, "tags") or [])
    args["tags"] = list(dict.fromkeys(given + ident["tags"]))
    return ident


def save_dir_under_root(cfg) -> None:
    """A WandbLogger left at its own default ``save_dir`` (".", the working directory) writes under
    ``trainer.default_root_dir`` instead, as the project's default logger does: every run's W&B
    files (``<root>/wandb/offline-run-*``) and checkpoints sit below its root."""
    trainer = _get(cfg, "trainer")
    logger, root = _get(trainer, "logger"), _get(trainer, "default_root_dir")
    if not root or not is_wandb(logger):
        return
    args = logger.get("init_args")
    if args is not None and _get(args, "save_dir") in (None, ".", "./") and _get(args, "dir") is None:
        args["save_dir"] = str(root)


RESIDUALS = [(K, action) for action in ("so2", "se3") for K in (9, 32)]   # the dashboard's residuals


def add_dashboard_callbacks(cfg) -> list[str]:
    """With a W&B logger and ``run.dashboard``, append HeldoutFreeRate and a ResidualCallback per
    (K, action) of RESIDUALS every ``run.dashboard_every`` epochs unless the config has them
    (a ResidualCallback of its own keeps the defaults out; the arm: HeldoutFreeRate only, the
    rigid body: neither). Returns the class paths added."""
    from jsonargparse import Namespace
    trainer = _get(cfg, "trainer")
    run = _get(cfg, "run") or {}
    if not is_wandb(_get(trainer, "logger")) or not _get(run, "dashboard", default=True):
        return []
    frame = _get(cfg, "model", "field", "init_args", "frame")
    space = _class_name(_get(frame, "init_args", "space"))
    if space == "SE3Poses":
        return []                          # the held-out callbacks measure point-mass problems only
    # the arm: its held-out free rate and 3D views (the end effector's path); the residual bound is
    # the point mass's (its flow states step x + v on positions), as in evaluate
    wanted = (HELDOUT_CALLBACK,) if space == "ArmJoints" else (HELDOUT_CALLBACK, RESIDUAL_CALLBACK)
    every = int(_get(run, "dashboard_every", default=1))
    if every < 1:
        raise ValueError(f"run.dashboard_every must be >= 1 epochs, got {every}")
    callbacks = trainer.get("callbacks")
    if callbacks is None:
        callbacks = []
    callbacks = list(callbacks) if isinstance(callbacks, (list, tuple)) else [callbacks]
    present = {str(_get(c, "class_path") or f"{type(c).__module__}.{type(c).__name__}") for c in callbacks}
    added = []
    if HELDOUT_CALLBACK not in present:
        callbacks.append(Namespace(class_path=HELDOUT_CALLBACK, init_args=Namespace(every_n_epochs=every)))
        added.append(HELDOUT_CALLBACK)
    if RESIDUAL_CALLBACK in wanted and RESIDUAL_CALLBACK not in present:
        for K, action in RESIDUALS:
            callbacks.append(Namespace(class_path=RESIDUAL_CALLBACK,
                                       init_args=Namespace(every_n_epochs=every, K=K, action=action)))
            added.append(RESIDUAL_CALLBACK)
    trainer["callbacks"] = callbacks
    return added


def add_run_arguments(parser) -> None:
    """``--run.scale / name / group / tags / dashboard / dashboard_every`` on the fit parser."""
    from typing import Optional
    parser.add_argument("--run.scale", type=Optional[str], default=None,
                        help="scale name in the run's W&B name and tags (default: the scale config's stem)")
    parser.add_argument("--run.name", type=Optional[str], default=None,
                        help="W&B run name (default <cell>-<scale>-s<seed>)")
    parser.add_argument("--run.group", type=Optional[str], default=None, help="W&B group (default: the cell)")
    parser.add_argument("--run.tags", type=list[str], default=[], help="extra W&B tags")
    parser.add_argument("--run.dashboard", type=bool, default=True,
                        help="with a W&B logger, add the held-out and residual callbacks on fixed queries")
    parser.add_argument("--run.dashboard_every", type=int, default=1,
                        help="epochs between dashboard measurements")
