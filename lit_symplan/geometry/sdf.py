"""Exact signed distance to a union of spheres and oriented boxes, batched, in torch.

Per primitive the distance is exact (inside boxes included):
    sphere:  d(p) = |p - c| - r
    box:     q = |R^T (p - c)| - h,   d(p) = |max(q, 0)| + min(max_i q_i, 0)
The scene's field is the minimum over primitives: exact outside the union and correctly
signed inside it (where overlapping primitives make it a bound on depth). It is 1-Lipschitz,
which is what lets a 0.01-spaced check bound the continuous one (paper, Sec. 4.1).

``sdf`` is differentiable by autograd; ``sdf_and_grad`` returns the closed-form gradient of
the minimising primitive (unit norm away from medial sets), cheaper than autograd in training.
Numpy input gives numpy output (computed in float64). ``sdf_and_grad_values`` is the same two
values as plain inputs to a network (no autograd): on the CPU it runs the numba kernel of
``compiled.py`` (in float64, one pass per point instead of the (E, P, primitives, 3) tensors
here, about 35x faster at a training batch), elsewhere this module's torch code.
"""
from __future__ import annotations

import numpy as np
import torch

from ..constants import ROBOT_RADIUS
from .scene import Scene
from .validate import check_points, check_scene, to_numpy

_INF = float("inf")


def _as_torch_scene(points, scene: Scene):
    """Return (points_t, scene_t, was_numpy). Scene follows the points' dtype / device."""
    was_numpy = not isinstance(points, torch.Tensor)
    pts = torch.as_tensor(np.asarray(points, dtype=np.float64)) if was_numpy else points
    if not pts.is_floating_point():
        pts = pts.double()
    sc = scene if scene.is_torch else scene.to_torch(dtype=pts.dtype)
    if sc.sphere_centers.dtype != pts.dtype or sc.sphere_centers.device != pts.device:
        sc = sc.to(dtype=pts.dtype, device=pts.device)
    return pts, sc, was_numpy


def _flatten(points: torch.Tensor, scene: Scene):
    """points (..., 3) -> (E, P, 3) with E the scene batch size (1 if unbatched)."""
    if points.shape[-1] != 3:
        raise ValueError(f"points must have last dimension 3, got shape {tuple(points.shape)}")
    bs = scene.batch_shape
    if len(bs) > 1:
        raise ValueError(f"scenes may be batched over one leading dim, got batch shape {bs}")
    if bs:
        E = bs[0]
        if points.shape[0] != E:
            raise ValueError(f"batched scene of {E} environments needs points with leading dim {E}, "
                             f"got shape {tuple(points.shape)}")
        return points.reshape(E, -1, 3), points.shape[:-1]
    return points.reshape(1, -1, 3), points.shape[:-1]


def _scene_arrays(scene: Scene):
    def lead(x, k):
        return x if scene.is_batched else x.unsqueeze(0)
    return (lead(scene.sphere_centers, 2), lead(scene.sphere_radii, 1), lead(scene.box_centers, 2),
            lead(scene.box_half_extents, 2), lead(scene.box_rotations, 3),
            None if scene.sphere_mask is None else scene.sphere_mask,
            None if scene.box_mask is None else scene.box_mask)


def _safe_norm(v: torch.Tensor, dim: int = -1) -> torch.Tensor:
    """|v| with a finite (zero) gradient at v = 0."""
    sq = (v * v).sum(dim)
    nz = sq > 0
    return torch.where(nz, torch.sqrt(torch.where(nz, sq, torch.ones_like(sq))), torch.zeros_like(sq))


def primitive_distances(points, scene: Scene):
    """Per-primitive signed distances. points (..., 3) -> spheres (..., S), boxes (..., B).

    Padded primitives (beyond a batched scene's counts) get +inf.
    """
    pts, sc, was_numpy = _as_torch_scene(points, scene)
    p, lead = _flatten(pts, sc)
    c_s, r_s, c_b, h_b, R_b, m_s, m_b = _scene_arrays(sc)
    d_s = _safe_norm(p[:, :, None, :] - c_s[:, None, :, :]) - r_s[:, None, :]        # (E, P, S)
    local = torch.einsum("ebji,ebpj->epbi", R_b, p[:, None, :, :] - c_b[:, :, None, :])  # R^T (p - c)
    q = local.abs() - h_b[:, None, :, :]                                               # (E, P, B, 3)
    d_b = _safe_norm(q.clamp(min=0)) + q.amax(-1).clamp(max=0)                         # (E, P, B)
    if m_s is not None:
        d_s = torch.where(m_s.reshape(d_s.shape[0], 1, d_s.shape[-1]), d_s, torch.full_like(d_s, _INF))
        d_b = torch.where(m_b.reshape(d_b.shape[0], 1, d_b.shape[-1]), d_b, torch.full_like(d_b, _INF))
    d_s = d_s.reshape(*lead, d_s.shape[-1])
    d_b = d_b.reshape(*lead, d_b.shape[-1])
    if was_numpy:
        return d_s.numpy(), d_b.numpy()
    return d_s, d_b


def sdf(points, scene: Scene, validate: bool = True):
    """Signed distance from points (..., 3) to the scene -> (...). Exact, differentiable.

    A batched scene (E, ...) pairs with points (E, ..., 3). No obstacles gives +inf. The scene
    is validated first (finite, positive sizes, orthonormal rotations: ``Scene.validate``);
    ``validate=False`` is for callers that validated it already.
    """
    if validate:
        scene.validate()
    was_numpy = not isinstance(points, torch.Tensor)
    d_s, d_b = primitive_distances(points, scene)
    if was_numpy:
        d = np.concatenate([d_s, d_b], axis=-1)
        return d.min(-1) if d.shape[-1] else np.full(d.shape[:-1], np.inf)
    d = torch.cat([d_s, d_b], dim=-1)
    if d.shape[-1] == 0:
        return torch.full(d.shape[:-1], _INF, dtype=d.dtype, device=d.device)
    return d.amin(-1)


def sdf_and_grad(points, scene: Scene):
    """Closed-form (sdf, grad): points (..., 3) -> (...), (..., 3). Gradient of the nearest primitive.

    Inside a box the gradient is the outward axis of the nearest face; on a sphere centre or
    a medial set any unit vector is a valid subgradient and one is returned deterministically.
    """
    pts, sc, was_numpy = _as_torch_scene(points, scene)
    p, lead = _flatten(pts, sc)
    c_s, r_s, c_b, h_b, R_b, m_s, m_b = _scene_arrays(sc)
    E, P, _ = p.shape
    diff = p[:, :, None, :] - c_s[:, None, :, :]                                      # (E, P, S, 3)
    n_s = _safe_norm(diff)
    d_s = n_s - r_s[:, None, :]
    ex = torch.zeros_like(diff)
    ex[..., 0] = 1.0
    g_s = torch.where((n_s > 0)[..., None], diff / n_s.clamp(min=1e-300)[..., None], ex)
    local = torch.einsum("ebji,ebpj->epbi", R_b, p[:, None, :, :] - c_b[:, :, None, :])
    sgn = torch.where(local >= 0, torch.ones_like(local), -torch.ones_like(local))
    q = local.abs() - h_b[:, None, :, :]
    qp = q.clamp(min=0)
    n_q = _safe_norm(qp)
    outside = n_q > 0
    inner = q.amax(-1).clamp(max=0)
    d_b = n_q + inner
    face = torch.nn.functional.one_hot(q.argmax(-1), 3).to(p.dtype)                  # inside: nearest face
    g_local = torch.where(outside[..., None], qp / n_q.clamp(min=1e-300)[..., None], face) * sgn
    g_b = torch.einsum("ebij,epbj->epbi", R_b, g_local)                                # back to world
    if m_s is not None:
        d_s = torch.where(m_s.reshape(d_s.shape[0], 1, d_s.shape[-1]), d_s, torch.full_like(d_s, _INF))
        d_b = torch.where(m_b.reshape(d_b.shape[0], 1, d_b.shape[-1]), d_b, torch.full_like(d_b, _INF))
    d_all = torch.cat([d_s, d_b], -1)
    g_all = torch.cat([g_s, g_b], -2)
    if d_all.shape[-1] == 0:
        d = torch.full((E, P), _INF, dtype=p.dtype, device=p.device)
        g = torch.zeros_like(p)
    else:
        d, idx = d_all.min(-1)
        g = torch.gather(g_all, 2, idx[..., None, None].expand(E, P, 1, 3)).squeeze(2)
        g = torch.where(torch.isinf(d)[..., None], torch.zeros_like(g), g)  # a row of padding only
    d, g = d.reshape(lead), g.reshape(*lead, 3)
    if was_numpy:
        return d.numpy(), g.numpy()
    return d, g


def _stacked(scene: Scene, like: torch.Tensor):
    """A torch scene batched over E -> the tensors the row kernel takes (counts filled in)."""
    sc = scene if scene.is_torch else scene.to_torch(dtype=like.dtype)
    E = sc.sphere_radii.shape[0]
    ns = sc.sphere_count if sc.sphere_count is not None else torch.full((E,), sc.n_spheres)
    nb = sc.box_count if sc.box_count is not None else torch.full((E,), sc.n_boxes)
    return (sc.sphere_centers, sc.sphere_radii, sc.box_centers, sc.box_half_extents, sc.box_rotations,
            torch.as_tensor(ns, dtype=torch.int64), torch.as_tensor(nb, dtype=torch.int64))


@torch.library.custom_op("lit_symplan::sdf_grad_rows", mutates_args=(), device_types="cpu")
def _sdf_grad_rows(points: torch.Tensor, sc: torch.Tensor, sr: torch.Tensor, bc: torch.Tensor,
                   bh: torch.Tensor, br: torch.Tensor, ns: torch.Tensor,
                   nb: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """points (E, M, 3) in scene rows (E, ...) -> sdf (E, M), grad (E, M, 3) by the numba kernel.

    An opaque op, so ``torch.compile`` of a network that reads it calls the kernel as is."""
    from .compiled import sdf_grad_rows

    def f64(a):
        return np.ascontiguousarray(a.detach().numpy(), dtype=np.float64)

    d, g = sdf_grad_rows(f64(points), f64(sc), f64(sr), f64(bc), f64(bh), f64(br),
                         np.ascontiguousarray(ns.numpy(), dtype=np.int64),
                         np.ascontiguousarray(nb.numpy(), dtype=np.int64))
    return torch.from_numpy(d).to(points.dtype), torch.from_numpy(g).to(points.dtype)


@_sdf_grad_rows.register_fake
def _(points, sc, sr, bc, bh, br, ns, nb):
    return points.new_empty(points.shape[:-1]), points.new_empty(points.shape)


def sdf_and_grad_values(points: torch.Tensor, scene: Scene) -> tuple[torch.Tensor, torch.Tensor]:
    """``sdf_and_grad``'s (sdf, grad) as detached values, for a batched torch scene and points
    (E, ..., 3). CPU: the numba kernel (float64 inside, returned in the points' dtype); other
    devices: the torch code. No obstacle in a row: sdf +inf and gradient 0, as in ``sdf_and_grad``."""
    if points.device.type != "cpu":
        with torch.no_grad():
            return sdf_and_grad(points, scene)
    if not scene.is_batched or points.shape[0] != scene.batch_shape[0] or points.shape[-1] != 3:
        raise ValueError(f"sdf_and_grad_values takes points (E, ..., 3) and a scene batched over E, got "
                         f"points {tuple(points.shape)} and scene batch {scene.batch_shape}")
    flat = points.detach().reshape(points.shape[0], -1, 3)
    d, g = _sdf_grad_rows(flat, *_stacked(scene, points))
    return d.reshape(points.shape[:-1]), g.reshape(points.shape)


def check_endpoints_free(scene, start, goal, rho: float | None = None) -> None:
    """Raise ValueError if start or goal (..., 3) is in collision, i.e. sdf(p) - rho < 0.

    A planner cannot connect a point the robot cannot occupy; saying so beats a silent failure.
    """
    rho = ROBOT_RADIUS if rho is None else rho
    check_scene(scene)
    for name, p in (("start", start), ("goal", goal)):
        check_points(name, p)
        c = np.asarray(to_numpy(sdf(np.asarray(to_numpy(p), dtype=np.float64), scene, validate=False))) - rho
        if np.any(c < 0):
            i = np.unravel_index(int(np.argmin(c)), c.shape) if c.ndim else ()
            where = f" at index {[int(j) for j in i]}" if c.ndim else ""
            raise ValueError(f"{name} is in collision{where}: sdf - rho = {float(c.min()):.3g} < 0 "
                             f"(robot radius {rho:g})")
