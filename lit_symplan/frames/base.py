"""What every frame shares: the conditioning record and the evaluate pipeline.

A frame is a parameter-free rigid map Phi(p) = R p + c of the workspace, chosen from the query.
A subclass says how it maps points and turns free vectors back:

    points_to_frame(p, scene, s, g) -> (p_f, scene_f, cond)      p (B, N, 3) positions
    vectors_from_frame(v_f, s, g)   -> R^T v_f                   v_f (B, N, 3)

and the frame acts on the states of its ``space`` (``lit_symplan.geometry.spaces``) through
them: ``to_frame`` maps positions as points and hands the network the space's frame features
(for a pose, R M as well: the frame turns orientations by R), adding the endpoints' own
features to the conditioning; ``from_frame`` turns each 3-vector of a velocity ((v, omega) for
a pose) back by R^T. ``evaluate`` is frame in, network, frame out (paper Sec. 3.2: "the field
is evaluated entirely inside the frame ... returned to the world by the rotation alone").
Velocities are free vectors: they never pick up the frame's translation.
"""
from __future__ import annotations

import contextlib
from typing import NamedTuple, Optional

import torch
from torch import nn

from ..geometry.scene import Scene
from ..geometry.spaces import Euclidean3, StateSpace, per_vector


class Conditioning(NamedTuple):
    """What a frame tells the network about the query, besides the frame itself.

    query: (B, cond_dim) numbers FiLM-ed into the trunk (world: (s, g), 6; translation:
        g - s, 3; reduced: l, 1).
    obstacle_query: (B, q) concatenated to every obstacle's features before the encoder's
        pool (query_conditioned only), or None.
    """
    query: torch.Tensor
    obstacle_query: Optional[torch.Tensor] = None


def full_precision(like: torch.Tensor):
    """A context in which autocast is off: frame maps stay in the inputs' float precision.

    Under bf16 autocast an einsum would round frame coordinates to about 3 significant digits
    (an error of 0.004 in [-1, 1], a seventh of the robot radius); the geometry must not."""
    if torch.is_autocast_enabled(like.device.type):
        return torch.autocast(device_type=like.device.type, enabled=False)
    return contextlib.nullcontext()


class Frame(nn.Module):
    """Base class: subclasses define the two point maps and ``cond_dim`` / ``obstacle_query_dim``.

    space: the state space the frame acts on (default ``Euclidean3``, the point mass).
    """

    #: number of query numbers in ``Conditioning.query`` (set on the class for positions; an
    #: instance adds its space's endpoint numbers)
    cond_dim: int = 0
    #: number of query numbers appended to each obstacle (0: none)
    obstacle_query_dim: int = 0

    def __init__(self, space: Optional[StateSpace] = None):
        super().__init__()
        if space is not None and not isinstance(space, StateSpace):
            raise ValueError(f"space must be a lit_symplan StateSpace, got {type(space).__name__}")
        self.space = Euclidean3() if space is None else space
        self.cond_dim = type(self).cond_dim + self.space.query_dim

    def points_to_frame(self, p: Optional[torch.Tensor], scene: Scene, start: torch.Tensor,
                        goal: torch.Tensor) -> tuple[Optional[torch.Tensor], Scene, Conditioning]:
        raise NotImplementedError

    def vectors_from_frame(self, v_f: torch.Tensor, start: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def rotation(self, start: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        """R (B, 3, 3) of Phi, read off ``vectors_from_frame``: row i of R is R^T e_i."""
        eye = torch.eye(3, dtype=start.dtype, device=start.device).expand(start.shape[0], 3, 3)
        return self.vectors_from_frame(eye, self.space.position(start), self.space.position(goal))

    def to_frame(self, x: Optional[torch.Tensor], scene: Scene, start: torch.Tensor,
                 goal: torch.Tensor) -> tuple[Optional[torch.Tensor], Scene, Conditioning]:
        """World states x (B, N, dim) or None -> (features (B, N, feature_dim) or None, scene_f, cond)."""
        sp = self.space
        p = None if x is None else sp.position(x)
        p_f, scene_f, cond = self.points_to_frame(p, scene, sp.position(start), sp.position(goal))
        if sp.query_dim == 0 and sp.feature_dim == 3:          # a point: its position is the state
            return p_f, scene_f, cond
        R = self.rotation(start, goal)
        feats = None if x is None else sp.frame_features(p_f, x, R)
        query = torch.cat([cond.query, sp.endpoint_features(start, goal, R)], -1)
        return feats, scene_f, Conditioning(query, cond.obstacle_query)

    def from_frame(self, v_f: torch.Tensor, start: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        """Frame velocities (B, N, tangent_dim) -> world, each 3-vector turned by R^T."""
        s, g = self.space.position(start), self.space.position(goal)
        return per_vector(lambda v: self.vectors_from_frame(v, s, g), v_f)

    def evaluate(self, network: nn.Module, x_t: torch.Tensor, t: torch.Tensor, scene: Scene,
                 start: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        """World field v(x_t, t | s, g, O) = from_frame(network(to_frame(x_t, ...)))."""
        with full_precision(x_t):
            x_f, scene_f, cond = self.to_frame(x_t, scene, start, goal)
        v_f = network(x_f, t, scene_f, cond)
        with full_precision(x_t):
            return self.from_frame(v_f.to(x_t.dtype), start, goal)

    def extra_repr(self) -> str:
        return f"space={self.space!r}, cond_dim={self.cond_dim}, obstacle_query_dim={self.obstacle_query_dim}"
