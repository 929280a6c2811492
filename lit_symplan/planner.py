"""``Planner``: a trained (or freshly configured) learned planner, ready to sample.

    planner = Planner.from_checkpoint("checkpoints/reduced_cpu.ckpt")
    x = planner.sample(scene, start, goal, num_samples=20, steps=8, generator=g)   # (20, 64, 3)
    v = planner.velocity(x_t, t, scene, start, goal)                              # world field

One class for every state space: a waypoint has ``planner.space.dim`` numbers (3 for the point
mass, 7 for a pose of the rigid body, whose samples are (20, 64, 7) with unit quaternions).

A checkpoint is untrusted input. ``from_checkpoint`` loads it with
``torch.load(weights_only=True)`` (tensors and plain containers only: a pickled object is
refused before any of its code can run), then rebuilds the model from the plain
``class_path`` / ``init_args`` config stored as hyper-parameters, accepting only classes
inside ``lit_symplan`` (``lightning.config.ALLOWED_CLASS_PREFIXES``), and loads the weights
(the EMA weights when training used EMA: Lightning's weight-averaging callback writes them as
the checkpoint's ``state_dict``).

Sampling runs the network in ``planner.precision`` (``lit_symplan.precision``): "auto" (the
default) is bf16 autocast where the CPU (AMX / AVX512-BF16) or GPU runs bf16 natively and
fp32 elsewhere; "32" and "bf16" force one. ``sample_precision`` says which one a call uses.

``compile=True`` (or a mode, "default" / "max-autotune-no-cudagraphs" ...) runs the network's
trunk through ``torch.compile`` (``models.tcn.set_compile``): the first call of each batch
size compiles (seconds to tens of seconds), later calls are faster (BENCHMARKS.md). Off by default.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Optional, Union

import numpy as np
import torch
from torch import nn

from .constants import FRAME_MIN_LENGTH, MAX_SAMPLES, MAX_STEPS, N_WAYPOINTS, WORKSPACE_HIGH, WORKSPACE_LOW
from .geometry.scene import SCENE_KEYS, Scene
from .geometry.validate import WORKSPACE_TOL, check_bounded, check_count
from .lightning.checkpoint_file import read_checkpoint
from .models.fused_tcn import (
    frame_context,
    fused_sample,
    fused_sample_reason,
    fused_weights,
    sample_arrays,
    sample_reason,
    scene_rows32,
)
from .models.registrations import registrations
from .objectives.guidance import check_guidance
from .objectives.prior import check_temperature
from .precision import check_precision, network_autocast, resolve_precision
from .scene_memo import LastScene, memoized_scene_encoding


def _as_tensor(x, dtype, device) -> torch.Tensor:
    return torch.as_tensor(np.asarray(x) if not isinstance(x, torch.Tensor) else x).to(device=device,
                                                                                       dtype=dtype)


def _out_dtype(x) -> torch.dtype:
    """float64 inputs get float64 results (endpoints then equal the inputs exactly)."""
    if isinstance(x, torch.Tensor):
        return torch.float64 if x.dtype == torch.float64 else torch.float32
    return torch.float64 if np.asarray(x).dtype == np.float64 else torch.float32


def gather_scene(scene: Scene, index: torch.Tensor) -> Scene:
    """Rows ``index`` (B,) of a batched torch scene, counts included."""
    kw = {k: getattr(scene, k)[index] for k in SCENE_KEYS}
    if scene.sphere_count is not None:
        kw["sphere_count"], kw["box_count"] = scene.sphere_count[index], scene.box_count[index]
    return Scene(**kw)


_LO, _HI = WORKSPACE_LOW - WORKSPACE_TOL, WORKSPACE_HIGH + WORKSPACE_TOL     # check_in_workspace's


class _SceneForms:
    """A validated scene as ``Planner`` reads it: ``torch`` (the planner's dtype and device),
    ``batched`` (a batch of one), and the fused kernels' scene rows, made at their first use."""

    def __init__(self, torch_scene: Scene):
        self.torch = torch_scene
        self.batched = Scene(**{k: getattr(torch_scene, k)[None] for k in SCENE_KEYS})  # no padding
        self._rows: dict[int, tuple] = {}

    def rows(self, k: int) -> tuple:
        """``fused_tcn.scene_rows32`` of the scene repeated k times (one row per sample)."""
        if k not in self._rows:
            if len(self._rows) > 8:
                self._rows.clear()
            one = scene_rows32(self.batched, self.torch.sphere_centers)
            self._rows[k] = tuple(np.ascontiguousarray(np.repeat(a, k, 0)) for a in one)
        return self._rows[k]


class Planner(nn.Module):
    """A ``VelocityField`` and an objective, in eval mode, with world-frame I/O.

    Attributes: ``field`` (the VelocityField), ``objective`` (FlowMatching / DDPM), ``name``
    (the cell name, used in result tables), ``precision`` ("auto", "32" or "bf16": the
    network's precision while sampling; ``velocity`` always runs in the planner's dtype),
    ``planning_defaults`` (the settings a ``Hybrid`` on this planner takes unless told otherwise:
    the checkpoint's ``hybrid_samples`` / ``hybrid_steps`` / ``hybrid_temperature`` / ``hybrid_polish``
    as "samples", "steps", "temperature", "polish"; empty for a checkpoint that records none).
    """

    #: ``sample`` of one query takes its numpy route (``_sample_one``) where that applies; False:
    #: always the general route, the reference (the same numbers)
    one_query_route = True

    def __init__(self, field: nn.Module, objective, name: str = "planner", precision: str = "auto",
                 compile=None, planning_defaults: dict | None = None):
        super().__init__()
        self.field = field
        self.objective = objective
        self.name = str(name)
        # the checkpoint's planning defaults for a Hybrid on it: {"samples", "steps", "temperature", "polish"}
        self.planning_defaults = dict(planning_defaults or {})
        self.precision = precision
        self._last_scene = LastScene()
        if compile is not None:          # None: the network stays as it is (e.g. a compiled fit's)
            self.compile_mode = compile
        self.eval()

    @property
    def compile_mode(self):
        """None (eager) or the torch.compile mode of the network's trunk."""
        from .models.tcn import DilatedTCN
        return next((m.compile_mode for m in self.field.modules() if isinstance(m, DilatedTCN)), None)

    @compile_mode.setter
    def compile_mode(self, value) -> None:
        """True = "default", False / None = eager, or a mode of ``models.tcn.COMPILE_MODES``."""
        from .models.tcn import compile_networks
        mode = "default" if value is True else None if value in (False, None) else value
        compile_networks(self.field, mode)

    @property
    def precision(self) -> str:
        return self._precision

    @precision.setter
    def precision(self, value) -> None:
        self._precision = check_precision(value)

    @property
    def sample_precision(self) -> str:
        """The precision sampling uses here: "bf16", "32" or "64" (a float64 planner)."""
        return resolve_precision(self.precision, self.device, self.dtype)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_module(cls, module, precision: str = "auto", compile=None) -> "Planner":
        """The planner inside a ``PlannerModule`` (shares its weights; ``compile`` sets the shared
        network's trunk, so it also applies to the module)."""
        return cls(module.field, module.objective, module.name, precision=precision, compile=compile,
                   planning_defaults=module.planning_defaults)

    @classmethod
    def from_config(cls, *yaml_paths: Union[str, Path]) -> "Planner":
        """An untrained planner from config files (configs/base.yaml first, then these, in order).

        ``Planner.from_config("configs/cells/world.yaml", "configs/scale/cpu.yaml")`` builds
        exactly the model ``fit --config ... --config ...`` would train.
        """
        if not yaml_paths:
            raise ValueError("from_config needs at least one YAML path")
        from .lightning.config import build_module, model_config_from_files
        config = model_config_from_files(yaml_paths)
        return cls.from_module(build_module(config, origin=" + ".join(map(str, yaml_paths))))

    @classmethod
    def from_checkpoint(cls, path: Union[str, Path], map_location="cpu",
                        precision: str = "auto", compile=None) -> "Planner":
        """Rebuild from a Lightning checkpoint without unpickling any object (see module doc) and
        without importing Lightning (the field and objective are built from the stored config, not
        the LightningModule). Eager unless ``compile`` (a checkpoint trained with ``compile`` loads
        eager too)."""
        check_precision(precision)
        planner = load_checkpoint_planner(cls, path, map_location, precision)
        if compile is not None:          # after the weights: compiling wraps the trunk
            planner.compile_mode = compile
        return planner.to(map_location) if isinstance(map_location, (str, torch.device)) else planner

    # ------------------------------------------------------------------ properties
    @property
    def space(self):
        """The state space the planner plans in (``field.space``)."""
        return self.field.space

    @property
    def device(self) -> torch.device:
        return self._placement()[1]

    @property
    def dtype(self) -> torch.dtype:
        return self._placement()[0]

    def _placement(self) -> tuple[torch.dtype, torch.device]:
        """(dtype, device) of the network's weights (a sampling call asks a dozen times): its first
        parameter, found again only when a parameter or module was registered anywhere since
        (``models.registrations``), read at every call (``.to()`` moves it in place)."""
        first = self.__dict__.get("_first_parameter")
        if first is None or first[0] != registrations():
            first = (registrations(), next(self.field.parameters(), None))
            self.__dict__["_first_parameter"] = first
        p = first[1]
        return (p.dtype, p.device) if p is not None else (torch.float32, torch.device("cpu"))

    def _scene(self, scene: Scene) -> Scene:
        """The scene validated and on the planner's dtype and device (the last numpy scene's
        result again when this one is bit-identical: ``scene_memo.LastScene``)."""
        return self._scene_forms(scene).torch

    def _scene_forms(self, scene: Scene) -> "_SceneForms":
        if not isinstance(scene, Scene):
            raise ValueError(f"scene must be a lit_symplan Scene, got {type(scene).__name__}")
        dtype, device = self._placement()
        return self._last_scene.get(scene, (dtype, str(device)), lambda: _SceneForms(
            scene.validate().to_torch(dtype=dtype, device=device)))

    def _query(self, start, goal, batched: bool):
        dtype, device = self._placement()
        s = _as_tensor(start, dtype, device)
        g = _as_tensor(goal, dtype, device)
        D = self.space.dim
        shape = (s.shape[0], D) if batched and s.dim() == 2 else (D,)
        if s.shape != shape or g.shape != s.shape:
            want = f"(Q, {D})" if batched else f"({D},)"
            raise ValueError(f"start/goal must be {want}, got {tuple(s.shape)} / {tuple(g.shape)}")
        if not (torch.isfinite(s).all() and torch.isfinite(g).all()):
            raise ValueError("start/goal hold NaN or inf")
        self.space.check("start", start)
        self.space.check("goal", goal)
        return s, g

    # ------------------------------------------------------------------ sampling
    @torch.no_grad()
    def sample(self, scene: Scene, start, goal, num_samples: int = 20, steps: Optional[int] = 8,
               generator: Optional[torch.Generator] = None, check_endpoints: bool = True,
               precision: Optional[str] = None, guidance=None, temperature: float = 1.0) -> torch.Tensor:
        """num_samples trajectories for one query -> (num_samples, 64, dim) world waypoints.

        scene: unbatched (numpy or torch); start, goal: (dim,). x[:, 0] == start and
        x[:, -1] == goal exactly (in float64 when start/goal are float64, else float32).
        A start or goal in collision raises ValueError (no path can be free); pass
        ``check_endpoints=False`` to sample anyway (e.g. to study the field there).
        precision: this call's network precision ("auto", "32", "bf16"; default
        ``self.precision``).
        guidance: optional cost guidance (``lit_symplan.objectives.guidance``, e.g.
        ``CollisionGuidance(weight=1.0)``): the gradient of a cost at the current waypoints is
        added at every step. Off by default; the paper's cells are evaluated without it.
        temperature: the prior's std times this (default 1, the prior the model was trained
        on; < 1 starts the samples closer to the straight line: fewer, surer routes).
        """
        if scene.is_batched:
            raise ValueError("sample takes one unbatched scene; use sample_batch for many queries")
        if self.one_query_route:
            x = self._sample_one(scene, start, goal, num_samples, steps, generator, check_endpoints,
                                 precision, guidance, temperature)
            if x is not None:
                return x
        batched = self._scene_forms(scene).batched
        one = [np.asarray(p)[None] if not isinstance(p, torch.Tensor) else p[None] for p in (start, goal)]
        out = self._sample_batch(batched, *one, num_samples=num_samples, steps=steps, generator=generator,
                                 check_endpoints=check_endpoints, precision=precision, guidance=guidance,
                                 temperature=temperature)
        return out[0]

    def _sample_one(self, scene: Scene, start, goal, num_samples, steps, generator, check_endpoints: bool,
                    precision, guidance, temperature) -> torch.Tensor | None:
        """``sample`` of one query (numpy start and goal, a numpy scene) by the fused kernels
        (``fused_tcn.frame_context``, ``sample_arrays``) with numpy glue: the scene's kernel rows
        once per scene, the query checked and converted once. The same numbers as the general
        route (``_sample_batch``). None where the route does not apply, and for any input that the
        general route might refuse (it then runs and raises what it raises): the filter below is
        at least as strict as ``_query``'s and ``query_frame``'s checks."""
        if guidance is not None or scene.is_torch or isinstance(start, torch.Tensor) \
                or isinstance(goal, torch.Tensor) or type(num_samples) is not int \
                or not 1 <= num_samples <= MAX_SAMPLES \
                or not (steps is None or (type(steps) is int and 1 <= steps <= MAX_STEPS)):
            return None
        dtype, device = self._placement()
        resolved = resolve_precision(self.precision if precision is None else precision, device, dtype)
        if sample_reason(self, num_samples, dtype, device, False, resolved):
            return None
        start, goal = np.asarray(start), np.asarray(goal)
        if start.shape != (self.space.dim,) or goal.shape != start.shape or start.dtype.kind not in "fiu" \
                or goal.dtype.kind not in "fiu":
            return None
        ends = start.tolist() + goal.tolist()
        if not all(_LO <= v <= _HI for v in ends):                   # the workspace; NaN fails too
            return None
        # check_query's |g - s| is of the float32 ends: a margin of 1e-6 covers their rounding
        if math.dist(ends[:3], ends[3:]) < FRAME_MIN_LENGTH + 1e-6:
            return None
        forms = self._scene_forms(scene)
        s = np.array([ends[:3]] * num_samples, np.float32)           # one row per sample, float32 as _query's
        g = np.array([ends[3:]] * num_samples, np.float32)
        if check_endpoints:
            self._check_ends_free(forms.batched, torch.from_numpy(s[:1]), torch.from_numpy(g[:1]))
        context = frame_context(fused_weights(self.field.network), forms.rows(num_samples), s, g)
        x = sample_arrays(self, context, s, g, steps, generator, temperature)
        x = x.astype(np.float64 if start.dtype == np.float64 else np.float32)      # as _out_dtype
        x[:, 0], x[:, -1] = start, goal
        return self.space.projx(torch.from_numpy(x))

    def _check_ends_free(self, sc: Scene, s: torch.Tensor, g: torch.Tensor) -> None:
        """The geometry layer's check of starts and goals (Q, dim) in a scene batched over Q."""
        try:
            self.space.check_endpoints_free(sc, s, g)
        except ValueError as e:
            raise ValueError(f"{e}; index = query, no sample can be free "
                             "(check_endpoints=False samples anyway)") from None

    @torch.no_grad()
    def sample_batch(self, scenes: Scene, start, goal, num_samples: int = 20, steps: Optional[int] = 8,
                     generator: Optional[torch.Generator] = None, max_rows: int = 4096,
                     check_endpoints: bool = True, precision: Optional[str] = None,
                     guidance=None, temperature: float = 1.0) -> torch.Tensor:
        """Many queries at once -> (Q, num_samples, 64, dim).

        scenes: batched over Q (padded, with counts), numpy or torch; start, goal: (Q, dim).
        Rows (query, sample) are integrated together, ``max_rows`` at a time. A query whose
        start or goal is in collision raises ValueError naming it (see ``sample``).
        precision, guidance, temperature: as in ``sample``.
        """
        if not scenes.is_batched:
            raise ValueError("sample_batch takes a scene batched over queries (Scene.stack)")
        return self._sample_batch(self._scene(scenes), start, goal, num_samples, steps, generator, max_rows,
                                  check_endpoints, precision, guidance, temperature)

    def _sample_batch(self, sc: Scene, start, goal, num_samples: int = 20, steps: Optional[int] = 8,
                      generator: Optional[torch.Generator] = None, max_rows: int = 4096,
                      check_endpoints: bool = True, precision: Optional[str] = None,
                      guidance=None, temperature: float = 1.0) -> torch.Tensor:
        """``sample_batch`` on a scene already validated and on the planner's dtype and device."""
        num_samples = check_bounded("num_samples", num_samples, MAX_SAMPLES, "MAX_SAMPLES")
        max_rows = check_count("max_rows", max_rows)
        dtype, device = self._placement()
        resolved = resolve_precision(self.precision if precision is None else precision, device, dtype)
        if steps is not None:
            check_bounded("steps", steps, MAX_STEPS, "MAX_STEPS", minimum=0)
        out_dtype = _out_dtype(start)
        s, g = self._query(start, goal, batched=True)
        Q = s.shape[0]
        if sc.batch_shape != (Q,):
            raise ValueError(f"scenes are batched over {sc.batch_shape}, but there are {Q} queries")
        if check_endpoints:              # the geometry layer's check; a batched scene pairs with (Q, dim)
            self._check_ends_free(sc, s, g)
        rows = torch.arange(Q, device=device).repeat_interleave(num_samples)   # (Q*K,)
        extra = {} if guidance is None else {"guidance": check_guidance(guidance, self.space)}
        if temperature != 1.0:           # 1 passes nothing, so objectives without the option still work
            extra["temperature"] = check_temperature(temperature)

        def field(*args):                # autocast around the network call only (precision.py)
            with network_autocast(resolved, device):
                return self.field(*args)

        chunks = []
        with memoized_scene_encoding(self.field):     # the obstacle code once per chunk, not per step
            for lo in range(0, rows.numel(), max_rows):
                r = rows[lo:lo + max_rows]
                # one sample per query in one chunk: the rows are the scenes' own, in order
                rows_sc = sc if num_samples == 1 and r.numel() == Q else gather_scene(sc, r)
                if not fused_sample_reason(self, s, r.numel(), extra, resolved):   # all of it as kernels
                    chunks.append(fused_sample(self, rows_sc, s[r], g[r], steps, generator,
                                               extra.get("temperature", 1.0)))
                    continue
                chunks.append(self.objective.sample(field, rows_sc, s[r], g[r], steps=steps,
                                                    generator=generator, space=self.space, **extra))
        x = self.space.projx(torch.cat(chunks).reshape(Q, num_samples, N_WAYPOINTS, -1).to(out_dtype))
        s_out = _as_tensor(start, out_dtype, device)
        g_out = _as_tensor(goal, out_dtype, device)
        x[:, :, 0], x[:, :, -1] = s_out[:, None], g_out[:, None]
        return x

    # ------------------------------------------------------------------ the field
    def velocity(self, x_t, t, scene: Scene, start, goal) -> torch.Tensor:
        """World-frame velocity v(x_t, t | s, g, O): (B, 64, dim) or (64, dim) -> (B, 64, tangent_dim).

        t: scalar or (B,); start/goal: (dim,) or (B, dim); an unbatched scene is broadcast to B.
        Differentiable (no no_grad), so equivariance and Jacobian tests can use it; inputs are
        cast to the planner's dtype (``planner.double()`` for float64 tests).
        """
        x = _as_tensor(x_t, self.dtype, self.device)      # the field runs in its own dtype
        squeeze = x.dim() == 2
        if squeeze:
            x = x[None]
        D = self.space.dim
        if x.dim() != 3 or x.shape[-1] != D:
            raise ValueError(f"x_t must be (B, 64, {D}) or (64, {D}), got {tuple(x.shape)}")
        B = x.shape[0]
        dt = x.dtype
        t = torch.as_tensor(t, dtype=dt, device=x.device)
        t = t.expand(B) if t.dim() == 0 else t
        s = torch.as_tensor(start, dtype=dt, device=x.device)
        g = torch.as_tensor(goal, dtype=dt, device=x.device)
        s = s.expand(B, D) if s.dim() == 1 else s
        g = g.expand(B, D) if g.dim() == 1 else g
        sc = scene.to_torch(dtype=dt, device=x.device)
        if not sc.is_batched:
            sc = sc.repeat(B)
        v = self.field(x, t, sc, s, g)
        return v[0] if squeeze else v

    def forward(self, x_t, t, scene, start, goal):
        return self.velocity(x_t, t, scene, start, goal)

    def extra_repr(self) -> str:
        return (f"name={self.name!r}, objective={self.objective!r}, precision={self.precision!r}"
                + (f", compile={self.compile_mode!r}" if self.compile_mode else ""))


def check_device(device) -> None:
    """ValueError saying what is wrong with a device string / torch.device (dicts and callables,
    torch.load's other map_location forms, pass through)."""
    if not isinstance(device, (str, torch.device)):
        return
    try:
        dev = torch.device(device)
    except (RuntimeError, ValueError):
        raise ValueError(f"device {str(device)!r} is not a torch device (e.g. cpu, cuda, cuda:1)") from None
    if dev.type == "cuda":
        if not torch.cuda.is_available():
            raise ValueError(f"device {str(device)!r}: CUDA is not available on this machine")
        if dev.index is not None and dev.index >= torch.cuda.device_count():
            raise ValueError(f"device {str(device)!r}: this machine has {torch.cuda.device_count()} CUDA "
                             "device(s)")
    elif dev.type == "mps" and not torch.backends.mps.is_available():
        raise ValueError(f"device {str(device)!r}: MPS is not available on this machine")


def load_checkpoint_planner(cls, path: Union[str, Path], map_location, precision: str = "auto"):
    """Load a Lightning checkpoint with ``weights_only=True``, build a ``cls`` (a Planner) from the
    stored class_path config (``lightning.config.build_parts``) and load the weights into it (its
    state dict is the LightningModule's: ``field.*``); ValueError naming the file when it is
    unreadable, holds pickled objects, lacks a model config or does not match it."""
    from .lightning.config import build_parts
    path = Path(path)
    check_device(map_location)
    ckpt = read_checkpoint(path, map_location)
    hp = ckpt.get("hyper_parameters") or {}
    # init_from named the weights training started from; the checkpoint's own replace them
    config = {k: v for k, v in hp.items() if not k.startswith("_") and k != "init_from"}
    missing = [k for k in ("field", "objective") if k not in config]
    if missing:
        raise ValueError(f"checkpoint {path} stores no model config ({missing} missing from its "
                         f"hyper-parameters): train through the CLI or lightning.build_module")
    field, objective, defaults = build_parts(config, origin=f"checkpoint {path}")
    planner = cls(field, objective, str(config.get("name", "planner")), precision=precision,
                  planning_defaults=defaults)
    try:
        planner.load_state_dict(ckpt["state_dict"], strict=True)
    except RuntimeError as exc:
        raise ValueError(f"checkpoint {path}: weights do not match its config "
                         f"({' '.join(str(exc).split())[:300]})") from None
    return planner
