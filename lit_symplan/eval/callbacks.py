"""Lightning callbacks: the held-out protocol, the residual and epochs-to-level during training.

* ``HeldoutFreeRate(every_n_epochs, envs, pairs, samples, steps)``: the protocol of protocol.py on a
  small held-out subset at the end of every n-th validation epoch (EMA weights are swapped in
  then), logged as ``heldout/free``, ``heldout/best_of_k`` and the exact ``heldout/best_of_n_<N>``
  (N = 1, 2, 4, ..., samples; eval/best_of_n.py); the curve is kept in ``history``
  and written to the run's own ``heldout_curve.json`` (in lightning/run_record.run_dir; ``evaluate``
  copies it into metrics.json for Fig. 2b). Under a ``WandbLogger`` it also logs a 3D view of one
  query's samples (plotly, ``heldout/samples_3d``), of the first pair of each of the first
  ``views`` environments (``heldout/samples_3d_env<e>_pair<p>``: the same queries in every run) and the
  free-rate-per-epoch chart; under TensorBoard a matplotlib 3D figure; under CSV only the
  numbers. The default subset (10 envs x 2 pairs x 8 samples x 8 steps = 1,280 network rows) is a
  few batches' worth of forward passes, far below 10% of an epoch.
* ``ResidualCallback(every_n_epochs, K, action)``: r of residual.py on a fixed batch (fixed
  problems and prior noise; states on the current model's flow path), logged as
  ``residual/r_<action>_K<K>`` and ``residual/budget_<action>_K<K>``.
* ``EpochsToLevel(monitor, levels)``: the first epoch at which the monitored rate reaches each
  level (the paper: the SO(2) backbone reaches any level 2-3x sooner), logged as
  ``epochs_to/<level>`` and written to ``<log_dir>/epochs_to_level.json``.
Loggers are Lightning's; the CLI (``cli.train``) runs W&B offline unless WANDB_MODE says
otherwise (sync later with ``wandb sync``).
"""
from __future__ import annotations

import json
from pathlib import Path

import lightning.pytorch as pl
import torch


def _planner(pl_module):
    """A Planner sharing pl_module's weights (or pl_module itself if it samples batches)."""
    if hasattr(pl_module, "sample_batch"):
        return pl_module
    from ..planner import Planner
    return Planner.from_module(pl_module)


def _log_dir(trainer) -> Path | None:
    """This run's own directory (never the W&B save_dir that every run under a root shares)."""
    from ..lightning.run_record import run_dir
    return run_dir(trainer)


def _write_json(trainer, name: str, obj) -> None:
    d = _log_dir(trainer)
    if d is None or not trainer.is_global_zero:
        return
    from ..data.shards import atomic_write_json
    d.mkdir(parents=True, exist_ok=True)
    atomic_write_json(d / name, obj)


def _due(trainer, every: int) -> bool:
    return not trainer.sanity_checking and (trainer.current_epoch + 1) % every == 0


class _EveryNEpochs(pl.Callback):
    """Runs ``self._run`` every ``self.every_n_epochs`` epochs: at validation end, where the EMA
    weights are swapped in, or at train-epoch end when the run has no validation."""

    def on_validation_epoch_end(self, trainer, pl_module):
        if _due(trainer, self.every_n_epochs):
            self._run(trainer, pl_module)

    def on_train_epoch_end(self, trainer, pl_module):
        if not trainer.enable_validation and _due(trainer, self.every_n_epochs):
            self._run(trainer, pl_module)


class HeldoutFreeRate(_EveryNEpochs):
    def __init__(self, every_n_epochs: int = 5, envs: str = "250-259", pairs: int = 2, samples: int = 8,
                 steps: int = 8, seed: int = 0, log_plots: bool = True, views: int = 4):
        from ..benchmark import parse_env_range
        if every_n_epochs < 1 or pairs < 1 or samples < 1 or steps < 1:
            raise ValueError(f"every_n_epochs, pairs, samples, steps must be >= 1, got "
                             f"{every_n_epochs}, {pairs}, {samples}, {steps}")
        self.every_n_epochs, self.pairs, self.samples, self.steps = every_n_epochs, pairs, samples, steps
        self.envs, self.seed, self.log_plots = parse_env_range(envs), seed, log_plots
        if views < 0:
            raise ValueError(f"views must be >= 0 queries, got {views}")
        self.views = int(views)
        self.history: list[dict] = []
        self._problems = None

    def _setup_problems(self, space=None):
        """The subset's problems in the model's state space (drawn once)."""
        if self._problems is None:
            from .protocol import problem_set, space_of
            self._problems, self._scenes = problem_set(self.envs, self.pairs, space=space_of(None, space))
        return self._problems, self._scenes

    @torch.no_grad()
    def measure(self, pl_module) -> dict:
        """Run the protocol on the subset now -> results mapping (also usable outside training)."""
        from .protocol import evaluate_sampler
        was_training = pl_module.training
        planner = _planner(pl_module)
        problems, scenes = self._setup_problems(getattr(planner, "space", None))
        try:
            d = evaluate_sampler(planner, problems, scenes, samples=self.samples, steps=self.steps,
                                 seed=self.seed, chunk=len(self.envs), progress=False, warmup=False)
        finally:
            pl_module.train(was_training)
        return d

    def _run(self, trainer, pl_module):
        import sys
        import time

        from .metrics import best_of_k, free_rate
        # the measurement can take most of a small epoch: say so instead of a bar sitting at 100%
        loud = trainer.is_global_zero and getattr(trainer, "enable_progress_bar", False)
        if loud:
            n = len(self._setup_problems()[0])
            print(f"epoch {trainer.current_epoch + 1}: held-out check, {n} queries x {self.samples} samples "
                  f"x {self.steps} steps ...", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        d = self.measure(pl_module)
        rec = {"epoch": trainer.current_epoch + 1, "step": int(trainer.global_step),
               "free": free_rate(d["free"]), "best_of_k": best_of_k(d["free"])}
        if loud:
            print(f"epoch {rec['epoch']}: held-out free {rec['free']:.2f}%, best-of-{self.samples} "
                  f"{rec['best_of_k']:.2f}% ({time.perf_counter() - t0:.1f} s)", file=sys.stderr, flush=True)
        self.history.append(rec)
        pl_module.log("heldout/free", rec["free"], sync_dist=False)
        pl_module.log("heldout/best_of_k", rec["best_of_k"], sync_dist=False)
        from .best_of_n import best_of_n
        curve = best_of_n(d["free"])
        for n in best_of_n_logged(self.samples):
            pl_module.log(f"heldout/best_of_n_{n}", float(curve[n - 1]), sync_dist=False)
        rec["best_of_n"] = [float(v) for v in curve]
        _write_json(trainer, "heldout_curve.json", self.history)
        if self.log_plots:
            log_media(trainer, d, self.history, views=view_queries(d, self.views))

    def state_dict(self):
        return {"history": list(self.history)}

    def load_state_dict(self, state):
        self.history = list(state.get("history", []))


def best_of_n_logged(samples: int) -> list[int]:
    """N = 1, 2, 4, ... below ``samples``, and ``samples`` itself."""
    ns, n = [], 1
    while n < samples:
        ns.append(n)
        n *= 2
    return ns + [samples]


def view_queries(d: dict, views: int) -> dict:
    """{"env<e>_pair<p>": query index} for the first pair of each of the first ``views`` environments."""
    out = {}
    qe, pairs = d["query_env"], d.get("pair_index")
    for i, e in enumerate(list(d["env_index"])[:views]):
        qs = [q for q in range(len(qe)) if qe[q] == i]
        if qs:
            q = qs[0]
            p = int(pairs[q]) if pairs is not None else 0
            out[f"env{int(e)}_pair{p}"] = q
    return out


def log_media(trainer, d: dict, history: list[dict], query: int = 0, views: dict | None = None) -> None:
    """Sample trajectories as 3D plots (``query``, and each of ``views``: {name: query}) and the
    free-rate chart, in each logger's own way."""
    from lightning.pytorch.loggers import TensorBoardLogger, WandbLogger
    for logger in trainer.loggers:
        if isinstance(logger, WandbLogger):
            import wandb

            from .show import query_figure
            fig = query_figure(d, query, max_paths=8)
            table = wandb.Table(data=[[h["epoch"], h["free"], h["best_of_k"]] for h in history],
                                columns=["epoch", "free", "best_of_k"])
            extra = {f"heldout/samples_3d_{name}": wandb.Plotly(query_figure(d, q, max_paths=8))
                     for name, q in (views or {}).items()}
            logger.experiment.log({"heldout/samples_3d": wandb.Plotly(fig), **extra,
                                   "heldout/free_chart": wandb.plot.line(table, "epoch", "free",
                                                                         title="held-out free (%) per epoch"),
                                   "trainer/global_step": trainer.global_step})
        elif isinstance(logger, TensorBoardLogger):
            logger.experiment.add_figure("heldout/samples_3d", _mpl_query(d, query), trainer.global_step)
        # CSV and other loggers: the numbers logged through pl_module.log are all they take


def _mpl_query(d: dict, q: int):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .results import results_space
    space = results_space(d)
    fig = plt.figure(figsize=(4, 4))
    ax = fig.add_subplot(projection="3d")
    for k in range(min(8, d["samples"].shape[1])):
        p = space.view_points(d["samples"][q, k])        # the arm's end effector, a pose's position
        ax.plot(p[:, 0], p[:, 1], p[:, 2], color="#2ca02c" if d["free"][q, k] else "#d62728", lw=1)
    ax.set_xlim(-1, 1)
    ax.set_ylim(-1, 1)
    ax.set_zlim(-1, 1)
    ax.set_title(f"query {q}: {int(d['free'][q].sum())}/{d['free'].shape[1]} free", fontsize=8)
    return fig


class ResidualCallback(_EveryNEpochs):
    def __init__(self, every_n_epochs: int = 5, K: int = 9, action: str = "so2", envs: str = "250-253",
                 pairs: int = 2, steps: int = 2, seed: int = 0):
        from ..benchmark import parse_env_range
        from .residual import ACTIONS
        if action not in ACTIONS:
            raise ValueError(f"action must be one of {ACTIONS}, got {action!r}")
        if every_n_epochs < 1 or K < 1 or steps < 1:
            raise ValueError(f"every_n_epochs, K, steps must be >= 1, got {every_n_epochs}, {K}, {steps}")
        self.every_n_epochs, self.K, self.action = every_n_epochs, K, action
        self.steps, self.seed = steps, seed
        self.envs, self.pairs = parse_env_range(envs), pairs
        self.history: list[dict] = []
        self._base = None

    @torch.no_grad()
    def measure(self, pl_module) -> dict:
        from .residual import flow_states, heldout_task, residual
        p = next(pl_module.parameters())
        if self._base is None:
            self._base = heldout_task(self.envs, self.pairs, dtype=torch.float32)
        base = {k: (v.to(p.device) if hasattr(v, "to") else v) for k, v in self._base.items()}
        was_training = pl_module.training
        pl_module.eval()
        try:
            field = pl_module.field
            gen = torch.Generator().manual_seed(self.seed)      # CPU, as objectives draw: the same noise
            states = flow_states(field, pl_module.objective.prior, base["scene"], base["start"], base["goal"],
                                 self.steps, gen)
            r = residual(field, states, K=self.K, action=self.action,
                         generator=torch.Generator().manual_seed(self.seed + 1))
        finally:
            pl_module.train(was_training)
        return r

    def _run(self, trainer, pl_module):
        r = self.measure(pl_module)
        tag = f"{self.action}_K{self.K}"
        pl_module.log(f"residual/r_{tag}", r["r"])
        pl_module.log(f"residual/budget_{tag}", r["budget_share"])
        self.history.append({"epoch": trainer.current_epoch + 1, **r})


class EpochsToLevel(pl.Callback):
    def __init__(self, monitor: str = "heldout/free", levels=(10, 20, 30, 40, 50)):
        self.monitor = monitor
        self.levels = sorted(float(x) for x in levels)
        self.reached: dict[str, int] = {}

    def on_train_epoch_end(self, trainer, pl_module):
        # runs after the epoch's validation, so the monitored value of this epoch is in place
        v = trainer.callback_metrics.get(self.monitor)
        if v is None:
            return
        v = float(v)
        new = False
        for lv in self.levels:
            key = f"{lv:g}"
            if key not in self.reached and v >= lv:
                self.reached[key] = trainer.current_epoch + 1
                new = True
        for key, ep in self.reached.items():
            pl_module.log(f"epochs_to/{key}", float(ep))
        if new:
            _write_json(trainer, "epochs_to_level.json", {"monitor": self.monitor, "reached": self.reached})

    def state_dict(self):
        return {"reached": dict(self.reached)}

    def load_state_dict(self, state):
        self.reached = dict(state.get("reached", {}))


def epochs_ratio(a: dict, b: dict) -> dict:
    """Per level reached by both: epochs(a) / epochs(b) (the paper: unconstrained / SO(2) = 2-3)."""
    return {k: a[k] / b[k] for k in a if k in b and b[k] > 0}


def _find_beside(ckpt_path, name: str, levels: int = 4) -> Path | None:
    p = Path(ckpt_path).resolve()
    for d in list(p.parents)[:levels]:
        if (d / name).exists():
            return d / name
    return None


def load_curve(ckpt_path) -> list[dict] | None:
    """The held-out curve a run wrote (heldout_curve.json up to four directories above the ckpt:
    W&B nests save_dir/project/run/checkpoints)."""
    f = _find_beside(ckpt_path, "heldout_curve.json")
    if f is None:
        return None
    try:
        h = json.loads(f.read_text())
    except json.JSONDecodeError:
        return None
    return h if isinstance(h, list) and all("epoch" in r and "free" in r for r in h) else None


def load_epochs_to_level(ckpt_path) -> dict | None:
    """{"monitor", "reached": {level: epoch}} written by EpochsToLevel beside the ckpt, if any."""
    f = _find_beside(ckpt_path, "epochs_to_level.json")
    if f is None:
        return None
    try:
        d = json.loads(f.read_text())
    except json.JSONDecodeError:
        return None
    return d if isinstance(d, dict) and isinstance(d.get("reached"), dict) else None


__all__ = ["HeldoutFreeRate", "ResidualCallback", "EpochsToLevel", "epochs_ratio", "load_curve",
           "load_epochs_to_level", "log_media", "best_of_n_logged", "view_queries"]
