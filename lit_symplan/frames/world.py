"""The world frame (the paper's baseline): raw coordinates, the query (s, g) as conditioning.

The obstacle encoder sees obstacles only, so its code is constant across the queries of one
environment (paper Sec. 5.2: within-environment std 0.000000).
"""
from __future__ import annotations

import torch

from .base import Conditioning, Frame


class World(Frame):
    cond_dim = 6

    def points_to_frame(self, x, scene, start, goal):
        return x, scene, Conditioning(torch.cat([start, goal], -1))

    def vectors_from_frame(self, v_f, start, goal):
        return v_f


class QueryConditioned(World):
    """World frame with the raw query (s, g) concatenated to every obstacle before the pool.

    The control of paper Sec. 5.2: the scene code depends on the query, with no change of
    frame anywhere. Its cost is ``obstacle_query_dim`` extra inputs to the encoder's first
    layer (paper: +0.07% parameters); ``PointNetEncoder.query_overhead`` reports it.
    """
    obstacle_query_dim = 6

    def points_to_frame(self, x, scene, start, goal):
        q = torch.cat([start, goal], -1)
        return x, scene, Conditioning(q, q)
