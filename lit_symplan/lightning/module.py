"""One LightningModule for every learned-planner cell: field + objective (+ augmentation).

    training_step:   loss = objective.loss(field, augmentation(batch))
    validation_step: the same loss on un-augmented validation environments, with the RNG
                     fixed per batch, so val/loss is comparable across epochs and runs
    optimiser:       AdamW (no decay on biases / norms), linear warm-up then cosine decay
                     to ``min_lr_ratio * lr`` over ``trainer.estimated_stepping_batches``
    weights:         EMA (``lit_symplan.lightning.ema.EMA``) used for validation, checkpoints
                     and sampling; gradient clipping is a Trainer setting.
    precision:       ``precision="auto"`` autocasts the network to bf16 where the hardware runs
                     bf16 natively and keeps fp32 elsewhere, by the rule ``Planner`` samples with
                     (``lit_symplan.precision``); ``trainer.precision`` stays ``32-true``. Lightning's
                     ``bf16-mixed`` is the same autocast unconditionally: on a CPU without AMX /
                     AVX512-BF16 it is emulated and several times slower than fp32 (BENCHMARKS.md),
                     so fit warns when it is asked for there.

The frame, the network, the objective and the augmentation are constructor arguments chosen
by ``class_path`` in YAML (configs/cells/*.yaml); the module knows nothing of which cell it is
beyond its ``name``. Hyper-parameters are saved as plain dicts (the ``class_path`` /
``init_args`` config that built the module), never as pickled objects, so a checkpoint loads
with ``torch.load(weights_only=True)`` and ``Planner.from_checkpoint`` rebuilds the model.
"""
from __future__ import annotations

import math
import warnings
from typing import Any, Callable, Optional

import lightning.pytorch as pl
import torch
from lightning.pytorch.utilities import rank_zero_warn

from ..models import VelocityField
from ..objectives.base import Objective
from ..precision import check_precision, native_bf16, network_autocast, resolve_precision
from .planning_defaults import check_planning_hparams, planning_defaults

RNG_KEY = "symplan_rng_state"


def is_plain(value: Any) -> bool:
    """True for data that ``torch.load(weights_only=True)`` restores without allow-listing."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return True
    if isinstance(value, (list, tuple)):
        return all(is_plain(v) for v in value)
    if isinstance(value, dict):
        return all(isinstance(k, str) and is_plain(v) for k, v in value.items())
    return False


def load_field_weights(field: torch.nn.Module, path: str) -> None:
    """Copy a checkpoint's ``field.*`` weights into ``field`` (same architecture), one-line errors."""
    from .checkpoint_file import read_checkpoint
    state = read_checkpoint(path)["state_dict"]
    sub = {k[len("field."):]: v for k, v in state.items() if k.startswith("field.")}
    try:
        field.load_state_dict(sub, strict=True)
    except RuntimeError as exc:
        raise ValueError(f"init_from {path}: its weights do not fit this model "
                         f"({' '.join(str(exc).split())[:200]})") from None


class WarmupCosine:
    """lr multiplier: linear warm-up over ``warmup`` steps, then cosine to ``min_ratio``.

    f(n) = (n + 1) / warmup                                     for n < warmup
    f(n) = r + (1 - r) (1 + cos(pi * p)) / 2,  p = (n - warmup) / (total - warmup)  after
    (constant 1 after warm-up when ``total`` is unknown / infinite). A plain object, so the
    LambdaLR state in a checkpoint stays weights_only-loadable.
    """

    def __init__(self, warmup: int, total: float, min_ratio: float):
        self.warmup, self.min_ratio = int(warmup), float(min_ratio)
        self.total = float(total) if math.isfinite(total) else -1.0

    def __call__(self, n: int) -> float:
        if n < self.warmup:
            return (n + 1) / self.warmup
        if self.total <= self.warmup:
            return 1.0
        p = min(1.0, (n - self.warmup) / (self.total - self.warmup))
        return self.min_ratio + (1.0 - self.min_ratio) * 0.5 * (1.0 + math.cos(math.pi * p))


class PlannerModule(pl.LightningModule):
    """Train a ``VelocityField`` with an objective (flow matching or DDPM).

    Args:
        field: the world-frame velocity field (frame + network), see ``lit_symplan.models``.
        objective: ``FlowMatching`` / ``DDPM`` (anything with ``loss`` and ``sample``).
        augmentation: optional callable batch -> batch applied to training batches only
            (``SE3Augmentation``, ``RollAugmentation``).
        name: the cell name used in result tables (``Planner.name``).
        lr, weight_decay, betas: AdamW.
        warmup_steps: linear warm-up length in optimizer steps.
        min_lr_ratio: final lr / lr of the cosine decay (1.0 = constant after warm-up).
        ema_decay: EMA decay of the weights, or None for no EMA.
        val_seed: seed of the fixed per-batch noise used by the validation loss.
        hybrid_samples: the samples a ``Hybrid`` built on this checkpoint draws per query unless
            told otherwise (a distilled few-step sampler plans with a handful); None: the
            hybrid's default, 20.
        hybrid_steps: that hybrid's integration steps (None: the objective's ``steps``).
        hybrid_temperature: the prior temperature of that hybrid's learned stage (None: 1).
        hybrid_polish: CHOMP iterations (``planners.hybrid.default_polish``) run on that hybrid's
            learned and repaired paths (None or 0: none; ``Hybrid(polish=...)``).
        compile: run the network's trunk through ``torch.compile`` while the Trainer runs
            (``configure_model``; ``fit --model.compile true``). Off by default. The weights and
            their names are unchanged, so the checkpoint loads into an eager ``Planner``
            (``Planner.from_checkpoint`` never compiles unless asked: ``compile=True``).
        precision: the network's precision in training, validation and test steps: "32" (the
            paper's cells), "bf16" (autocast) or "auto" (bf16 where native, else fp32).
        init_from: a checkpoint whose weights (its EMA weights when it has them) the field starts
            from, e.g. the teacher of a distilled sampler; the architecture must be the same.
            Recorded in the hyper-parameters; ``Planner.from_checkpoint`` ignores it (the
            checkpoint's own weights replace these).
    """

    def __init__(self, field: VelocityField, objective: Objective, augmentation: Optional[Callable] = None,
                 name: str = "planner", lr: float = 1e-3, weight_decay: float = 1e-4,
                 betas: tuple[float, float] = (0.9, 0.999), warmup_steps: int = 200,
                 min_lr_ratio: float = 0.05, ema_decay: Optional[float] = 0.999, val_seed: int = 0,
                 compile: bool = False, precision: str = "32", init_from: Optional[str] = None,
                 hybrid_samples: Optional[int] = None, hybrid_steps: Optional[int] = None,
                 hybrid_temperature: Optional[float] = None, hybrid_polish: Optional[int] = None):
        super().__init__()
        check_precision(precision)
        check_planning_hparams(hybrid_samples, hybrid_steps, hybrid_temperature, hybrid_polish)
        if lr <= 0:
            raise ValueError(f"lr must be > 0, got {lr}")
        if weight_decay < 0:
            raise ValueError(f"weight_decay must be >= 0, got {weight_decay}")
        if warmup_steps < 0:
            raise ValueError(f"warmup_steps must be >= 0, got {warmup_steps}")
        if not 0.0 <= min_lr_ratio <= 1.0:
            raise ValueError(f"min_lr_ratio must be in [0, 1], got {min_lr_ratio}")
        if not isinstance(compile, bool):
            raise ValueError(f"compile must be true or false, got {compile!r}")
        if ema_decay is not None and not 0.0 <= ema_decay < 1.0:
            raise ValueError(f"ema_decay must be in [0, 1) or null, got {ema_decay}")
        for part, value in (("objective", objective), ("augmentation", augmentation)):
            if value is not None and isinstance(value, (dict, str)):
                raise ValueError(f"{part} must be an instance (class_path in YAML), got {value!r}")
        self.field = field
        self.objective = objective
        self.augmentation = augmentation
        # Under LightningCLI (or lightning.build_module) this stores the plain config dict;
        # a module built from Python objects keeps only its plain arguments (see is_plain).
        with warnings.catch_warnings():   # we strip objects ourselves, below
            warnings.filterwarnings("ignore", message=".*is an instance of `nn.Module`.*")
            # logger=False: the loggers get the whole resolved config, in sections, from
            # lightning/run_record.py (a bare "name" here would read as anything's name)
            self.save_hyperparameters(logger=False)
        if init_from is not None:
            load_field_weights(self.field, init_from)
        objects = [k for k, v in self.hparams.items() if not is_plain(v)]
        if objects:
            self.remove_ignored_hparams(objects)
            self._rebuildable = False
        else:
            self._rebuildable = True

    # ------------------------------------------------------------------ construction
    @property
    def name(self) -> str:
        return str(self.hparams.get("name", "planner"))

    @property
    def planning_defaults(self) -> dict:
        """The hybrid settings this checkpoint records ({"samples", "steps", "temperature", "polish"},
        those set), for ``Planner.planning_defaults``."""
        return planning_defaults(self.hparams)

    # ------------------------------------------------------------------ steps
    def forward(self, x_t, t, scene, start, goal):
        return self.field(x_t, t, scene, start, goal)

    def network_precision(self) -> str:
        """``precision`` resolved for this module's device and dtype: "bf16", "32" or "64"."""
        return resolve_precision(self.hparams.get("precision", "32"), self.device,
                                 next(self.field.parameters()).dtype)

    def _loss(self, batch: dict) -> torch.Tensor:
        with network_autocast(self.network_precision(), self.device):
            return self.objective.loss(self.field, batch)

    def on_fit_start(self) -> None:
        if (self.device.type == "cpu" and str(self.trainer.precision) == "bf16-mixed"
                and not native_bf16("cpu")):
            rank_zero_warn("trainer.precision bf16-mixed on a CPU without native bf16 (no AMX or "
                           "AVX512-BF16): bf16 is emulated here and several times slower than fp32; "
                           "use --trainer.precision 32-true --model.precision auto")

    def training_step(self, batch: dict, batch_idx: int) -> torch.Tensor:
        if self.augmentation is not None:
            batch = self.augmentation(batch)
        loss = self._loss(batch)
        # sync_dist: under DDP the epoch mean is over every rank's batches (a no-op on one device)
        self.log("train/loss", loss, on_step=True, on_epoch=True, prog_bar=True, sync_dist=True,
                 batch_size=batch["paths"].shape[0])
        if self._trainer is not None and self.trainer.optimizers:
            self.log("train/lr", float(self.trainer.optimizers[0].param_groups[0]["lr"]), on_step=True)
        return loss

    def on_before_optimizer_step(self, optimizer) -> None:
        # the gradient's 2-norm before any clipping (Lightning clips after this hook): what
        # --trainer.gradient_clip_val acts on
        grads = [p.grad for p in self.field.parameters() if p.grad is not None]
        if grads:
            norm = torch.linalg.vector_norm(torch.stack([torch.linalg.vector_norm(g.float()) for g in grads]))
            self.log("train/grad_norm", norm, on_step=True)

    def _fixed_noise_loss(self, batch: dict, batch_idx: int, key: str) -> torch.Tensor:
        devices = [self.device] if self.device.type == "cuda" else []
        with torch.random.fork_rng(devices=devices):
            torch.manual_seed(self.hparams.val_seed * 1_000_003 + batch_idx)
            loss = self._loss(batch)
        self.log(key, loss, on_epoch=True, prog_bar=True, sync_dist=True, batch_size=batch["paths"].shape[0])
        return loss

    def validation_step(self, batch: dict, batch_idx: int) -> torch.Tensor:
        return self._fixed_noise_loss(batch, batch_idx, "val/loss")

    def test_step(self, batch: dict, batch_idx: int) -> torch.Tensor:
        """The objective's loss on held-out environments' expert paths (``data.test_envs``)."""
        return self._fixed_noise_loss(batch, batch_idx, "test/loss")

    def configure_model(self) -> None:
        """``compile=True``: the trunk through torch.compile (BENCHMARKS.md "torch.compile")."""
        if self.hparams.get("compile", False):
            from ..models.tcn import compile_networks
            compile_networks(self.field, "default")

    def setup(self, stage: str) -> None:
        # Lightning sets the data up first; its state space must be the model's
        dm = getattr(self._trainer, "datamodule", None)
        data_space = getattr(dm, "space_name", None)
        if hasattr(dm, "check_objective"):          # couplings: the model's prior must be the teacher's
            dm.check_objective(self.objective)
        if data_space is not None and data_space != self.field.space.name:
            raise ValueError(f"data root {str(getattr(dm, 'root', '?'))!r} holds {data_space} shards but the "
                             "model "
                             f"plans in {self.field.space!r} ({self.field.space.name})")

    @torch.no_grad()
    def sample(self, scene, start, goal, steps: Optional[int] = None, generator=None) -> torch.Tensor:
        """(B, 64, dim) world trajectories for a batched scene and start/goal (B, dim)."""
        return self.objective.sample(self.field, scene, start, goal, steps=steps, generator=generator)

    # ------------------------------------------------------------------ optimisation
    def configure_optimizers(self):
        hp = self.hparams
        decay = [p for p in self.field.parameters() if p.requires_grad and p.dim() >= 2]
        no_decay = [p for p in self.field.parameters() if p.requires_grad and p.dim() < 2]
        opt = torch.optim.AdamW([{"params": decay, "weight_decay": hp.weight_decay},
                                 {"params": no_decay, "weight_decay": 0.0}],
                                lr=hp.lr, betas=tuple(hp.betas))
        total = self.trainer.estimated_stepping_batches if self._trainer is not None else float("inf")
        sched = torch.optim.lr_scheduler.LambdaLR(opt, WarmupCosine(max(1, hp.warmup_steps), total,
                                                                    hp.min_lr_ratio))
        return {"optimizer": opt, "lr_scheduler": {"scheduler": sched, "interval": "step"}}

    def configure_callbacks(self):
        from .ema import EMA
        decay = self.hparams.get("ema_decay")
        return [EMA(decay)] if decay is not None else []

    # ------------------------------------------------------------------ checkpoints
    def on_save_checkpoint(self, checkpoint: dict) -> None:
        if not self._rebuildable:
            rank_zero_warn("PlannerModule was built from Python objects, so its checkpoint stores no model "
                           "config and Planner.from_checkpoint cannot rebuild it; build it with "
                           "lit_symplan.lightning.build_module(config) or the CLI.")
        hp = checkpoint.get("hyper_parameters", {})
        bad = [k for k, v in hp.items() if not is_plain(v)]
        for k in bad:   # never pickle objects into a checkpoint
            hp.pop(k)
        # Training noise (prior, t, augmentation) comes from the global torch RNG: store it so a
        # resumed run draws the same noise as an uninterrupted one.
        rng = {"cpu": torch.get_rng_state()}
        if torch.cuda.is_available() and torch.cuda.is_initialized():
            rng["cuda"] = torch.cuda.get_rng_state_all()
        checkpoint[RNG_KEY] = rng

    def on_load_checkpoint(self, checkpoint: dict) -> None:
        rng = checkpoint.get(RNG_KEY)
        if rng is None:
            return
        torch.set_rng_state(rng["cpu"])
        if "cuda" in rng and torch.cuda.is_available():
            torch.cuda.set_rng_state_all(rng["cuda"])
