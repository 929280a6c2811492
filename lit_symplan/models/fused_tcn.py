"""The plain trunk at a few rows as one numba call: ``DilatedTCN.forward`` fused.

At batch 1 the network is 64 waypoints x 64 channels, about 14 MFLOP, but the torch forward is
some 150 operator calls, each costing more in dispatch and Python than in arithmetic
(BENCHMARKS.md "One query at a time"). Here the same function of the same parameters (the
obstacle encoder and its masked max, the query embedding, FiLM's projection with each GroupNorm's
affine folded in, the local geometry's [d, grad d], the input projection, the dilated blocks and
the head) runs as two serial numba calls: the query-and-scene part (``fused_context``, the code
and FiLM's context, once per sampling call like the torch path's memo) and the steps' part. The
kernels are ``models.fused_kernels``, imported at the first fused call (importing the package
does not import numba).

- On the ``Reduced`` frame of the point mass the frame runs as kernels too (``fused_field``,
  called by ``VelocityField.forward``): R, m, l and the scene in the frame once per sampling call
  (``fused_frame_context``, the query checked as ``query_frame`` checks it), then one call a step
  that maps the waypoints in, runs the trunk and turns the velocities back; another frame maps
  in torch and calls ``fused_forward``.
- A ``Planner``'s whole sampling call on such a field runs as kernels too (``fused_sample``, called
  by ``Planner._sample_batch`` for ``FlowMatching``'s Euler sampler, ``Reflow``'s included): the
  prior's noise drawn from the generator in ``prior_noise``'s order, the prior, each step's update
  and the pinned ends in float32; guidance, bf16 and other objectives run the objective's code.
- ``Planner.sample`` of one query with numpy start, goal and scene runs these kernels with numpy
  glue only (``Planner._sample_one``: ``frame_context``'s one kernel call for the query frame, the
  scene in it, the encoder and FiLM's context, then ``sample_arrays``'s steps), the scene's rows
  made once per scene: the same numbers as ``fused_sample``.
- Products of 32 or more inputs are BLAS's sgemm (``np.dot``), about twice the hand loop's rate
  at these sizes; SiLU is evaluated in float32 (expf).
- The weights are copied out once per network as float32 arrays (``FusedWeights``) and copied
  again when any parameter has changed since (their version counters and storage are compared at
  every call, which an optimiser step or ``load_state_dict`` bumps).
- The time embedding's part of FiLM is the torch code's own, once per distinct flow time (a
  sampler's step schedule repeats the same few times), per copy of the weights.
- Every sum runs in float32 as torch's does, in another order, and each GroupNorm's statistics in
  float64 (the frame's norms too): the outputs equal the torch forward's to about 1e-6
  (tests/models/test_fused_tcn.py holds every shipped checkpoint to 1e-5, the field's frame
  included).

``fused_reason(net, x_f, t, cond)`` says why the fused path does not apply ('' when it does); then
``DilatedTCN.forward`` runs the torch code, the reference: gradients enabled (training), a device
other than the CPU, a dtype other than float32, autocast, ``torch.compile``, the attention or
line-offset probes, a query-conditioned encoder, a state space other than the point mass's, or
more than ``net.fused_rows`` rows (B x 64; 0 turns the fused path off). Above a few hundred rows
torch's kernels win (BENCHMARKS.md), so the default stops at 256 (4 samples of one query).
"""
from __future__ import annotations

import operator

import numpy as np
import torch

from ..geometry.scene import Scene
from ..geometry.spaces import Euclidean3
from .registrations import registrations

#: the most rows (samples x waypoints) the fused path takes by default
FUSED_ROWS = 256


def fused_reason(net, x_f: torch.Tensor, t: torch.Tensor, cond) -> str:
    """Why ``fused_forward`` does not apply to this call ('' when it does)."""
    if x_f.dim() != 3:
        return f"{x_f.dim()}-D waypoints"
    return _reason(net, x_f.shape[0] * x_f.shape[1], x_f.dtype, t.dtype, x_f.device, cond.obstacle_query)


def _reason(net, rows: int, dtype: torch.dtype, t_dtype: torch.dtype, device: torch.device,
            obstacle_query=None) -> str:
    """``fused_reason`` of a call of ``rows`` rows (B x 64) of this dtype on this device."""
    from .pointnet import PointNetEncoder
    if not net.fused_rows:
        return "off (fused_rows 0)"
    if torch.is_grad_enabled():
        return "gradients enabled"
    if device.type != "cpu" or dtype != torch.float32 or t_dtype != torch.float32:
        return f"inputs {dtype} on {device.type}, not float32 on the CPU"
    if torch.is_autocast_enabled("cpu"):
        return "autocast"
    if net.compile_mode is not None:
        return f"torch.compile mode {net.compile_mode!r}"
    if net.attention is not None or net.line_offset:
        return "an attention or line-offset probe"
    if type(net.encoder) is not PointNetEncoder or net.encoder.query_dim or obstacle_query is not None:
        return "not a plain PointNetEncoder"
    if type(net.space) is not Euclidean3 or net.state_features != 3 or net.velocity_dim != 3:
        return f"state space {net.space!r}, not the point mass"
    if rows > net.fused_rows:
        return f"{rows} rows > fused_rows {net.fused_rows}"
    return ""


def _f32(t: torch.Tensor) -> np.ndarray:
    return np.ascontiguousarray(t.detach().numpy(), dtype=np.float32)


class FusedWeights:
    """A network's parameters as the kernels read them: float32, matrices transposed to (in, out)."""

    def __init__(self, net):
        self.registrations, self.params = registrations(), list(net.parameters())
        self.key = weights_key(self.params)
        enc = [m for m in net.encoder.mlp if isinstance(m, torch.nn.Linear)]
        self.enc_w = tuple(_f32(m.weight.t()) for m in enc)
        self.enc_b = tuple(_f32(m.bias) for m in enc)
        q = [] if net.query is None else [m for m in net.query if isinstance(m, torch.nn.Linear)]
        self.query_w = tuple(_f32(m.weight.t()) for m in q) or (np.zeros((0, 0), np.float32),)
        self.query_b = tuple(_f32(m.bias) for m in q) or (np.zeros(0, np.float32),)
        self.has_query = net.query is not None
        td = net.time.embed.dim
        film_w = torch.cat([b.film.proj.weight for b in net.blocks])           # (n_blocks * 2C, z_dim)
        self.film_rest = _f32(film_w[:, td:].t())                               # (z_rest, n_blocks * 2C)
        self.film_bias = _f32(torch.cat([b.film.proj.bias for b in net.blocks]))
        self.w_time = film_w[:, :td].detach().clone()                           # the torch time part's
        C, nb_ = net.channels, len(net.blocks)
        norms = [b.norm for b in net.blocks]
        ones, zeros = torch.ones(nb_, C), torch.zeros(nb_, C)
        self.norm_w = _f32(torch.stack([n.weight for n in norms]) if norms[0].affine else ones)
        self.norm_b = _f32(torch.stack([n.bias for n in norms]) if norms[0].affine else zeros)
        self.groups, self.eps = norms[0].num_groups, float(norms[0].eps)
        self.inp_w, self.inp_b = _f32(net.inp.weight.squeeze(-1).t()), _f32(net.inp.bias)
        k = net.blocks[0].conv.kernel_size[0]
        # conv weight (O, C, k) -> rows [j * C + c] of (k C, O): the im2col layout of ``rows.im2col_rows``
        self.conv_w = np.stack([_f32(b.conv.weight.permute(2, 1, 0).reshape(k * C, C)) for b in net.blocks])
        self.conv_b = np.stack([_f32(b.conv.bias) for b in net.blocks])
        self.dilation = np.array([b.conv.dilation[0] for b in net.blocks], np.int64)
        self.kernel = int(k)
        self.out_w = np.stack([_f32(b.out.weight.squeeze(-1).t()) for b in net.blocks])
        self.out_b = np.stack([_f32(b.out.bias) for b in net.blocks])
        norm, _, head = net.head
        self.head_norm_w = _f32(norm.weight) if norm.affine else np.ones(C, np.float32)
        self.head_norm_b = _f32(norm.bias) if norm.affine else np.zeros(C, np.float32)
        self.head_groups, self.head_eps = norm.num_groups, float(norm.eps)
        self.head_w, self.head_b = _f32(head.weight.squeeze(-1).t()), _f32(head.bias)
        self.time_parts: dict[float, np.ndarray] = {}
        # the steps' weights in the order ``_trunk`` and ``_field`` take them
        self.trunk = (self.norm_w, self.norm_b, self.groups, self.eps, self.inp_w, self.inp_b, self.conv_w,
                      self.conv_b, self.dilation, self.kernel, self.out_w, self.out_b, self.head_norm_w,
                      self.head_norm_b, self.head_groups, self.head_eps, self.head_w, self.head_b)

    def time_part(self, net, t: torch.Tensor) -> np.ndarray:
        """FiLM's time part W_time SiLU(time(t)) (rows, n_blocks * 2C) by the torch code, once per time
        value when every row shares one; (1, .) then."""
        if t.dim() == 1 and t.shape[0] >= 1 and (t.stride(0) == 0 or bool((t == t[0]).all())):
            return self.shared_time_part(net, float(t[0]))
        return _f32(net.z_act(net.time(t)) @ self.w_time.t())

    def shared_time_part(self, net, value: float) -> np.ndarray:
        """``time_part`` (1, n_blocks * 2C) of one float32 flow time shared by every row."""
        out = self.time_parts.get(value)
        if out is None:
            if len(self.time_parts) > 64:        # a schedule repeats a few; anything else is bounded
                self.time_parts.clear()
            t = torch.full((1,), value, dtype=torch.float32)
            out = self.time_parts[value] = _f32(net.z_act(net.time(t)) @ self.w_time.t())
        return out


_VERSION, _DATA_PTR = operator.attrgetter("_version"), torch.Tensor.data_ptr


def weights_key(params) -> tuple:
    """What says the parameters are unchanged: each one's storage and version counter (which every
    in-place write bumps: an optimiser step, ``load_state_dict``; ``.to()`` moves the storage).
    (``map`` over C getters: it is read at every sampling call.)"""
    return tuple(map(_DATA_PTR, params)), tuple(map(_VERSION, params))


def fused_weights(net) -> FusedWeights:
    """The network's ``FusedWeights``, copied again when a parameter changed since the last copy.
    The network's parameters are listed once while no parameter or submodule has been registered
    anywhere since (``registrations``: a module assigned a new parameter is listed again)."""
    w = getattr(net, "_fused_weights", None)
    if w is None or w.registrations != registrations() or w.key != weights_key(w.params):
        w = FusedWeights(net)
        object.__setattr__(net, "_fused_weights", w)     # a plain attribute, not a module or state
    return w


def _kernel_scene(values, counts) -> tuple:
    """The five arrays of ``sdf._stacked`` (centres, radii, box centres, half extents, rotations) as
    float64 and its two counts as int64: what ``_sdf_grad_row`` and ``_context`` read."""
    f64 = tuple(np.ascontiguousarray(a.detach().numpy() if torch.is_tensor(a) else a, dtype=np.float64)
                for a in values)
    return f64 + tuple(np.ascontiguousarray(a.numpy(), dtype=np.int64) for a in counts)


def scene_rows(scene_f: Scene) -> tuple:
    """A torch scene batched over B -> the float64 arrays and counts ``_sdf_grad_row`` reads (the
    values of the torch path's ``sdf._stacked``, which the encoder reads in float32 too)."""
    from ..geometry.sdf import _stacked
    arrs = _stacked(scene_f, scene_f.sphere_centers)
    return _kernel_scene(arrs[:5], arrs[5:])


def _film_context(w: FusedWeights, arrs: tuple, q) -> np.ndarray:
    """FiLM's query-and-scene part (B, n_blocks * 2C) with its bias, by ``_context``; q the query
    features (B, query_dim) float32, ignored without a query embedding."""
    if not w.has_query:
        q = np.zeros((arrs[1].shape[0], 0), np.float32)
    return _k()._context(*arrs, q, w.has_query, w.enc_w, w.enc_b, w.query_w, w.query_b, w.film_rest,
                         w.film_bias)


def fused_context(net, scene_f: Scene, query: torch.Tensor):
    """(the weights, the scene arrays, FiLM's query-and-scene part (B, n_blocks * 2C) with its bias)
    for one sampling call; ``DilatedTCN.fused_context`` memoises it per call (the weights do not
    change inside it: ``scene_memo``)."""
    w = fused_weights(net)
    arrs = scene_rows(scene_f)
    return w, arrs, _film_context(w, arrs, _f32(query) if w.has_query else None)


def fused_field_reason(frame, net, x_t: torch.Tensor, t: torch.Tensor) -> str:
    """Why ``fused_field`` does not apply to this field call ('' when it does): the frame must be
    ``Reduced`` on the point mass and the network a ``DilatedTCN`` that ``fused_reason`` takes."""
    if x_t.dim() != 3:
        return f"{x_t.dim()}-D waypoints"
    return _field_reason(frame, net, x_t.shape[0] * x_t.shape[1], x_t.dtype, t.dtype, x_t.device)


def _field_reason(frame, net, rows: int, dtype, t_dtype, device) -> str:
    from ..frames.reduced import Reduced
    if type(frame) is not Reduced or type(frame.space) is not Euclidean3:
        return f"frame {type(frame).__name__} on {frame.space!r}, not Reduced on the point mass"
    if not callable(getattr(net, "fused_frame_context", None)):           # DilatedTCN's
        return f"network {type(net).__name__} has no fused path"
    return _reason(net, rows, dtype, t_dtype, device)


def fused_frame_context(net, scene: Scene, start: torch.Tensor, goal: torch.Tensor):
    """(weights, the frame scene's arrays, FiLM's context, R, m) of one sampling call on the
    ``Reduced`` frame: the query checked as ``query_frame`` checks it, then ``frame_context``;
    ``DilatedTCN.fused_frame_context`` memoises it per call."""
    from ..geometry.validate import check_query
    check_query(start, goal)
    return frame_context(fused_weights(net), scene_rows32(scene, start), _f32(start), _f32(goal))


def scene_rows32(scene: Scene, like: torch.Tensor) -> tuple:
    """A scene batched over B -> ``sdf._stacked``'s arrays as float32 numpy and its counts as int64:
    the scene rows ``frame_context`` takes."""
    from ..geometry.sdf import _stacked
    sc, sr, bc, bh, br, ns, nbx = _stacked(scene, like)
    return tuple(_f32(a) for a in (sc, sr, bc, bh, br)) + tuple(
        np.ascontiguousarray(a.numpy(), dtype=np.int64) for a in (ns, nbx))


def frame_context(w: FusedWeights, rows: tuple, s: np.ndarray, g: np.ndarray) -> tuple:
    """``fused_frame_context`` of checked queries s, g (B, 3) float32 in scene rows (the float32
    arrays and int64 counts of ``sdf._stacked``): R, m, l, the scene in each query's frame and the
    encoder and FiLM on it, in one kernel call (float32, as the torch frame computes them)."""
    R, m, arrs, ctx = _k()._frame_context(s, g, *rows, w.has_query, w.enc_w, w.enc_b, w.query_w, w.query_b,
                                          w.film_rest, w.film_bias)
    return w, arrs + rows[5:], ctx, R, m


def fused_field(net, x_t: torch.Tensor, t: torch.Tensor, scene: Scene, start: torch.Tensor,
                goal: torch.Tensor) -> torch.Tensor:
    """``VelocityField.forward`` on the ``Reduced`` frame (world x_t (B, N, 3) -> world velocities)
    by the kernels: the frame's context once per sampling call, then one call a step that maps the
    waypoints into the frame, runs ``_trunk`` and turns the velocities back by R^T."""
    return torch.from_numpy(_velocity(net, net.fused_frame_context(scene, start, goal), _f32(x_t), t))


def _velocity(net, context, x: np.ndarray, t: torch.Tensor) -> np.ndarray:
    """One step's world velocities (B, N, 3) of world waypoints x by ``_field``."""
    return _field_at(net, context, x, context[0].time_part(net, t))


def _field_at(net, context, x: np.ndarray, time_part: np.ndarray) -> np.ndarray:
    w, arrs, ctx, R, m = context
    return _k()._field(x, R, m, waypoint_tau(x.shape[1]), time_part, ctx, *arrs, net.local_geometry, *w.trunk)


def fused_sample_reason(planner, start: torch.Tensor, rows: int, extra: dict, resolved: str) -> str:
    """Why ``fused_sample`` does not run a ``Planner``'s sampling call of ``rows`` rows ('' when it
    does): the objective must sample by ``FlowMatching.sample`` (Euler steps from the prior;
    ``Reflow``'s too), without guidance or bf16 autocast, on a field ``fused_field`` takes."""
    return sample_reason(planner, rows, start.dtype, start.device, "guidance" in extra, resolved)


def sample_reason(planner, rows: int, dtype: torch.dtype, device: torch.device, guided: bool,
                  resolved: str) -> str:
    """``fused_sample_reason`` of queries of this dtype on this device."""
    from ..objectives.flow_matching import FlowMatching
    obj, field = planner.objective, planner.field
    if not isinstance(obj, FlowMatching) or type(obj).sample is not FlowMatching.sample:
        return f"objective {type(obj).__name__}, not FlowMatching's Euler sampler"
    if guided or resolved == "bf16":
        return "guidance" if guided else "bf16 autocast"
    frame, net = getattr(field, "frame", None), getattr(field, "network", None)
    if frame is None or net is None:
        return f"field {type(field).__name__}, not a VelocityField"
    return _field_reason(frame, net, rows * 64, dtype, dtype, device)


def fused_sample(planner, scene: Scene, start: torch.Tensor, goal: torch.Tensor, steps: int | None,
                 generator: torch.Generator | None, temperature: float = 1.0) -> torch.Tensor:
    """``FlowMatching.sample`` (the prior, then Euler steps of the field, the ends pinned) on the
    point mass by the kernels: the same noise drawn from ``generator`` in the same order, the prior
    and each step's update in float32 as the torch code computes them (``_prior``, ``_euler``), the
    field by ``_field``. start, goal (B, 3) float32 -> (B, 64, 3)."""
    context = planner.field.network.fused_frame_context(scene, start, goal)
    return torch.from_numpy(sample_arrays(planner, context, _f32(start), _f32(goal), steps, generator,
                                          temperature))


def sample_arrays(planner, context: tuple, s: np.ndarray, g: np.ndarray, steps: int | None,
                  generator: torch.Generator | None, temperature: float = 1.0) -> np.ndarray:
    """``fused_sample``'s steps on numpy: s, g (B, 3) float32 and their ``frame_context`` (B rows)
    -> samples (B, 64, 3) float32."""
    from ..constants import N_WAYPOINTS
    from ..objectives.prior import check_steps, check_temperature, prior_draws
    obj, net = planner.objective, planner.field.network
    steps = obj.steps if steps is None else check_steps(steps)
    std = obj.prior_std * check_temperature(temperature)
    B, modes = s.shape[0], obj.prior_modes
    noise = prior_draws(B, N_WAYPOINTS, modes, torch.float32, generator).numpy()    # prior_noise's draws
    tau = waypoint_tau(N_WAYPOINTS)
    x = _k()._prior(s, g, noise, _basis32(N_WAYPOINTS, modes), np.float32(std), tau)
    dt = 1.0 / steps
    w = context[0]
    for k in range(steps):
        # the flow time one_time(k dt) gives every row: the float32 value of k dt
        v = _field_at(net, context, x, w.shared_time_part(net, float(np.float32(k * dt))))
        x = _k()._euler(x, v, np.float32(dt), s, g)
    return x


_BASIS: dict[tuple, np.ndarray] = {}


def _basis32(n: int, modes: int | None) -> np.ndarray:
    """``prior.bridge_basis(n, modes)`` in float32 ((0, 0) for white noise), once per (n, modes)."""
    if (n, modes) not in _BASIS:
        from ..objectives.prior import bridge_basis
        _BASIS[n, modes] = (np.zeros((0, 0), np.float32) if modes is None else
                            _f32(bridge_basis(n, modes, torch.float32)))
    return _BASIS[n, modes]


_TAU: dict[int, np.ndarray] = {}


def waypoint_tau(n: int) -> np.ndarray:
    """``tcn.waypoint_index``'s float32 values i / (n - 1), by torch's linspace, once per n."""
    if n not in _TAU:
        _TAU[n] = _f32(torch.linspace(0, 1, n, dtype=torch.float32))
    return _TAU[n]


def fused_forward(net, x_f: torch.Tensor, t: torch.Tensor, scene_f: Scene, cond) -> torch.Tensor:
    """``DilatedTCN.forward`` (no grad, float32, CPU, at most ``fused_rows`` rows) by the kernels."""
    w, arrs, ctx = net.fused_context(scene_f, cond.query)
    out = _k()._trunk(_f32(x_f), waypoint_tau(x_f.shape[1]), w.time_part(net, t), ctx, *arrs,
                      net.local_geometry, *w.trunk)
    return torch.from_numpy(out)


def _k():
    """The kernels' module, imported (and numba with it) at the first fused call."""
    from . import fused_kernels
    return fused_kernels
