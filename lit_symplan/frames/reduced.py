"""The (s, g) reduction of paper Sec. 3.2 (Eqs. second-axis, reduction, endpoints).

    m = (s + g)/2, l = |g - s|, u = (g - s)/l, k = argmin |u_i|, n = u x e_k / |u x e_k|,
    R^T = [u n u x n],   Phi(p) = R (p - m),   Phi(s) = (-l/2, 0, 0), Phi(g) = (l/2, 0, 0).

Waypoints and obstacle centres go in as points, box axes by R alone, sizes unchanged; the
query enters as the single scalar l; velocities return to the world by R^T alone. It fixes
five of the six degrees of freedom; the residual is R_1(theta) (Proposition 1).
"""
from __future__ import annotations

from ..geometry.frames import from_frame_vectors, query_frame, scene_to_frame, to_frame_points
from ..scene_memo import scene_memoized
from .base import Conditioning, Frame


class Reduced(Frame):
    cond_dim = 1

    @scene_memoized
    def query_transform(self, start, goal):
        """R (B, 3, 3), m (B, 3), l (B,) of the query, validated; once per sampling call (``scene_memo``)."""
        return query_frame(start, goal)

    @scene_memoized
    def scene_in_frame(self, scene, R, m):
        """The scene as the network sees it; once per sampling call."""
        return scene_to_frame(scene, R, m)

    def points_to_frame(self, x, scene, start, goal):
        R, m, l = self.query_transform(start, goal)                      # (B,3,3), (B,3), (B,)
        scene_f = self.scene_in_frame(scene, R, m)
        x_f = None if x is None else to_frame_points(x, R, m)
        return x_f, scene_f, Conditioning(l[:, None])

    def vectors_from_frame(self, v_f, start, goal):
        # the same call as points_to_frame's, so that while sampling the memo hands its R back
        # (a query_frame a step); outside the memo the query is validated once more
        R, _, _ = self.query_transform(start, goal)
        return from_frame_vectors(v_f, R)
