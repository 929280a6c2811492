"""Interactive 3D view (plotly) of a scene, its obstacles and sampled trajectories.

Free paths are drawn green, colliding ones red, and on every colliding path the segments whose
dense resampling (spacing 0.01, the evaluation's own check) comes closer than rho to an obstacle
are overdrawn thick in orange with a marker at the deepest point, so a collision between two
free waypoints is visible. Start is a black diamond, goal a black cross. Every state space is
drawn by its view points (``StateSpace.view_points``: the position, a pose's reference point,
the arm's end effector), with the body's sphere centres at the start and the goal (the pose's
five, the arm's moving spheres), and judged by its own dense check (``StateSpace.clearance``
per segment: for poses the swept five-sphere body, for the arm its sphere cover).
"""
from __future__ import annotations

import numpy as np

from ..constants import ROBOT_RADIUS, SPACING
from ..geometry.scene import Scene
from ..geometry.spaces import Euclidean3, StateSpace

FREE_COLOR, COLLIDE_COLOR, MARK_COLOR = "#2ca02c", "#d62728", "#ff7f0e"


def _sphere_mesh(c, r, n=12):
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n), np.linspace(0, np.pi, n // 2 + 1))
    x, y, z = c[0] + r * np.cos(u) * np.sin(v), c[1] + r * np.sin(u) * np.sin(v), c[2] + r * np.cos(v)
    pts = np.stack([x.ravel(), y.ravel(), z.ravel()], -1)
    I, J, K = [], [], []
    cols = n
    for a in range(v.shape[0] - 1):
        for b in range(cols - 1):
            p = a * cols + b
            I += [p, p + 1]
            J += [p + cols, p + cols]
            K += [p + 1, p + cols + 1]
    return pts, (I, J, K)


_BOX_TRIS = ([0, 0, 4, 4, 0, 0, 2, 2, 0, 0, 1, 1], [1, 3, 5, 7, 1, 5, 3, 7, 2, 6, 3, 7],
             [3, 2, 7, 6, 5, 4, 7, 6, 6, 4, 7, 5])


def _box_mesh(c, h, R):
    signs = np.array([[sx, sy, sz] for sz in (-1, 1) for sy in (-1, 1) for sx in (-1, 1)], float)
    return c + (signs * h) @ R.T, _BOX_TRIS


def segment_clearance(path, scene: Scene, spacing: float = SPACING, rho: float = ROBOT_RADIUS,
                      space: StateSpace = Euclidean3()) -> np.ndarray:
    """(N-1,) clearance of each segment of one path (N, D) in an unbatched scene, on the
    evaluation's own check (each segment as a two-waypoint path of ``space.clearance``)."""
    path = np.asarray(path, np.float64)
    segments = np.stack([path[:-1], path[1:]], 1)                        # (N-1, 2, D)
    return space.clearance(segments, np.zeros(len(segments), np.int64), Scene.stack([scene.to_numpy()]),
                           spacing=spacing, rho=rho)


def scene_figure(scene: Scene, paths=None, start=None, goal=None, title: str = "", max_paths: int = 20,
                 obstacle_opacity: float = 0.35, space: StateSpace = Euclidean3()):
    """plotly Figure of an unbatched scene with optional paths (K, 64, D) of ``space`` coloured by
    free/colliding, drawn by their positions."""
    import plotly.graph_objects as go
    s = scene.to_numpy()
    if s.is_batched:
        raise ValueError("scene_figure takes an unbatched scene (index a batch with scene[e])")
    fig = go.Figure()
    for i in range(s.n_spheres):
        pts, (I, J, K) = _sphere_mesh(s.sphere_centers[i], s.sphere_radii[i])
        fig.add_trace(go.Mesh3d(x=pts[:, 0], y=pts[:, 1], z=pts[:, 2], i=I, j=J, k=K, color="#7f7f7f",
                                opacity=obstacle_opacity, hoverinfo="skip", showlegend=False))
    for i in range(s.n_boxes):
        pts, (I, J, K) = _box_mesh(s.box_centers[i], s.box_half_extents[i], s.box_rotations[i])
        fig.add_trace(go.Mesh3d(x=pts[:, 0], y=pts[:, 1], z=pts[:, 2], i=I, j=J, k=K, color="#1f77b4",
                                opacity=obstacle_opacity, hoverinfo="skip", showlegend=False))
    n_free = n_coll = 0
    if paths is not None:
        X = np.asarray(paths, np.float64)
        X = X[None] if X.ndim == 2 else X
        for k, x in enumerate(X[:max_paths]):
            seg = segment_clearance(x, s, space=space)
            p = space.view_points(x)
            free = bool(seg.min() >= 0)
            n_free += free
            n_coll += not free
            fig.add_trace(go.Scatter3d(x=p[:, 0], y=p[:, 1], z=p[:, 2], mode="lines",
                                       line=dict(color=FREE_COLOR if free else COLLIDE_COLOR, width=4),
                                       name=f"sample {k} ("
                                            + ("free)" if free else f"collides, {seg.min():+.3f})")))
            for i in np.flatnonzero(seg < 0):
                fig.add_trace(go.Scatter3d(x=p[i:i + 2, 0], y=p[i:i + 2, 1], z=p[i:i + 2, 2], mode="lines",
                                           line=dict(color=MARK_COLOR, width=12), showlegend=False,
                                           hovertext=f"sample {k}, segment {i}: clearance {seg[i]:+.3f}"))
            if not free:
                i = int(np.argmin(seg))
                mid = 0.5 * (p[i] + p[i + 1])
                fig.add_trace(go.Scatter3d(x=[mid[0]], y=[mid[1]], z=[mid[2]], mode="markers",
                                           marker=dict(color=MARK_COLOR, size=5,
                                                       symbol="x"), showlegend=False,
                                           hovertext=f"sample {k}: deepest segment {i}"))
    for pt, sym, nm in ((start, "diamond", "start"), (goal, "cross", "goal")):
        if pt is not None:
            x = np.asarray(pt, float)
            p = space.view_points(x)
            fig.add_trace(go.Scatter3d(x=[p[0]], y=[p[1]], z=[p[2]], mode="markers", name=nm,
                                       marker=dict(color="black", size=6, symbol=sym)))
            body = space.body_points(x)
            if len(body) > 1:                 # a body, not a point: its sphere centres at the end
                fig.add_trace(go.Scatter3d(x=body[:, 0], y=body[:, 1], z=body[:, 2], mode="markers",
                                           name=f"{nm} body",
                                           marker=dict(color="black", size=3, opacity=0.5)))
    if paths is not None:
        title = f"{title}  ({n_free} free / {n_coll} colliding)".strip()
    fig.update_layout(title=title, scene=dict(aspectmode="cube", xaxis=dict(range=[-1, 1]),
                                              yaxis=dict(range=[-1, 1]), zaxis=dict(range=[-1, 1])),
                      margin=dict(l=0, r=0, t=40, b=0))
    return fig


def query_figure(d, q: int, max_paths: int = 20):
    """The figure of query q of a results mapping (results.load_results)."""
    from .results import results_scene, results_space
    Q = len(d["query_env"])
    if not 0 <= q < Q:
        raise ValueError(f"query {q} is out of range: the results hold queries 0..{Q - 1}")
    e = int(d["query_env"][q])
    scene = results_scene(d)[e]
    title = (f"{d.get('planner_name', '')}: query {q}, env {int(d['env_index'][e])}, "
             f"pair {int(d['pair_index'][q])}")
    return scene_figure(scene, d["samples"][q], d["start"][q], d["goal"][q], title=title, max_paths=max_paths,
                        space=results_space(d))


def save_html(fig, path, offline: bool = True) -> None:
    """Write HTML; offline=True embeds plotly.js so the file opens with no network."""
    from ..data.shards import atomic_write_text
    atomic_write_text(path, fig.to_html(include_plotlyjs=True if offline else "cdn"))
