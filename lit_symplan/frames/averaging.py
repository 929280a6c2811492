"""Frame averaging over the K rolls theta_k = 2 pi k / K (paper Eq. frame-averaging):

    (A f)(x_f, O_f) = 1/K sum_k R_1(theta_k)^T f(R_1(theta_k) x_f, R_1(theta_k) O_f)

the orthogonal projection of f onto the fields equivariant to the cyclic group C_K of rolls
about the frame's first axis (Puny et al. 2022). In the reduced frame the query sits on that
axis, so the rolls fix it and the conditioning l passes through unchanged; frames whose
conditioning would turn with the roll are refused.

Used two ways: inside training (the averaged field is what is trained) or at inference only,
wrapping the frame of a model trained without it: ``VelocityField(FrameAveraging(field.frame),
field.network)`` shares the weights and is A f. On poses the rolls also turn the orientation
features of the waypoints and of the endpoints in the conditioning.
"""
from __future__ import annotations

import math

import torch

from ..geometry.frames import roll, transform_scene
from ..geometry.scene import SCENE_KEYS, Scene
from .base import Conditioning, Frame, full_precision
from .reduced import Reduced


def tile_scene(scene: Scene, k: int) -> Scene:
    """A batched scene (B, ...) -> (k*B, ...), copy j of row b at index j*B + b."""
    if not scene.is_batched:
        raise ValueError("tile_scene takes a scene batched over B")
    kw = {n: getattr(scene, n).repeat(k, *([1] * (getattr(scene, n).dim() - 1))) for n in SCENE_KEYS}
    for n in ("sphere_count", "box_count"):
        c = getattr(scene, n)
        kw[n] = None if c is None else torch.as_tensor(c).repeat(k)
    return Scene(**kw)


def roll_average(h, x_f: torch.Tensor, t: torch.Tensor, scene_f: Scene, cond: Conditioning,
                 k: int, offset: float = 0.0, turned_query: int = 0) -> torch.Tensor:
    """A h at the rolls offset + 2 pi j / k, j = 0..k-1, in one batched call of h.

    h(x_f, t, scene_f, cond) -> v_f: a frame-level field (a network); x_f (B, N, 3m), each
    3-vector (a position in the frame, or an orientation column of a pose) turned by the roll.
    Returns (B, N, 3n), each 3-vector turned back. The rolls act on waypoints and obstacles;
    cond.query is roll-invariant except its last ``turned_query`` numbers (free 3-vectors: a
    pose's endpoint orientations), which turn with the roll.
    """
    B, N = x_f.shape[:2]
    with full_precision(x_f):
        th = offset + 2 * math.pi * torch.arange(k, dtype=x_f.dtype, device=x_f.device) / k
        Q = roll(th)                                                     # (k, 3, 3)
        Qb = Q.repeat_interleave(B, 0)                                   # (k*B, 3, 3)
        vecs = x_f.reshape(B, -1, 3).expand(k, B, -1, 3)                 # the 3-vectors of each row
        x_k = torch.einsum("kij,kbnj->kbni", Q, vecs).reshape(k * B, *x_f.shape[1:])
        scene_k = transform_scene(tile_scene(scene_f, k), Qb, torch.zeros_like(Qb[..., 0]))
        query = cond.query.repeat(k, 1)
        if turned_query:
            n0 = query.shape[-1] - turned_query
            turned = torch.einsum("kij,kbnj->kbni", Q, query[:, n0:].reshape(k, B, -1, 3))
            query = torch.cat([query[:, :n0], turned.reshape(k * B, -1)], -1)
    cond_k = Conditioning(query, None if cond.obstacle_query is None else cond.obstacle_query.repeat(k, 1))
    v_k = h(x_k, t.repeat(k), scene_k, cond_k)
    with full_precision(x_f):
        v = torch.einsum("kji,kbnj->bni", Q, v_k.to(x_f.dtype).reshape(k, B, -1, 3)) / k   # mean of Q_k^T v_k
        return v.reshape(B, N, -1)


class FrameAveraging(Frame):
    """The averaged field A f over K rolls of ``frame`` (default: the reduced frame, K = 8),
    on whatever state space that frame acts on."""

    def __init__(self, frame: Frame | None = None, k: int = 8):
        frame = Reduced() if frame is None else frame
        if not isinstance(frame, Reduced):
            raise ValueError(f"FrameAveraging rolls about the start-goal axis and needs the Reduced "
                             f"frame (where the rolls fix the query); got {type(frame).__name__}")
        if int(k) < 1:
            raise ValueError(f"FrameAveraging needs k >= 1 rolls, got k={k}")
        super().__init__(frame.space)
        self.frame = frame
        self.k = int(k)
        self.cond_dim = frame.cond_dim
        self.obstacle_query_dim = frame.obstacle_query_dim

    def to_frame(self, x, scene, start, goal):
        return self.frame.to_frame(x, scene, start, goal)

    def from_frame(self, v_f, start, goal):
        return self.frame.from_frame(v_f, start, goal)

    def evaluate(self, network, x_t, t, scene, start, goal):
        with full_precision(x_t):
            x_f, scene_f, cond = self.frame.to_frame(x_t, scene, start, goal)
        v_f = roll_average(network, x_f, t, scene_f, cond, self.k, turned_query=self.space.query_dim)
        with full_precision(x_t):
            return self.frame.from_frame(v_f, start, goal)

    def extra_repr(self) -> str:
        return f"k={self.k}"
