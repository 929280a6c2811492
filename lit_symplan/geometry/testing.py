"""Reusable checks of the query-frame properties, written once and run with negative controls.

A *frame rule* is any callable ``rule(start, goal) -> (R, m, l)`` on torch tensors
(start, goal (B, 3) -> R (B, 3, 3), m (B, 3), l (B,)) defining Phi_P(p) = R (p - m).
``query_frame`` is one; ``frame_without_midpoint``, ``frame_perturbed_axis`` and
``frame_axis_from_position`` below are deliberately broken (or differently built) rules that
serve as negative controls: a property test that does not fail on its control proves nothing.

Properties (paper, Sec. 3.2, Eqs. endpoints and residual, Proposition 1):
    endpoints   Phi_P(s) = (-l/2, 0, 0),  Phi_P(g) = (+l/2, 0, 0)
    rotation    R_P in SO(3):  R R^T = I, det R = +1
    residual    Q = Phi_{TP} o T o Phi_P^{-1} is R_1(theta) for some theta, for every T in SE(3)
Each ``*_error`` returns a nonnegative float (max over the batch); ``assert_property`` then
asserts ``err <= tol`` where the property is claimed and ``err > margin`` where it is not, e.g.

    @pytest.mark.parametrize("rule,holds", [(query_frame, True), (frame_without_midpoint, False)])
    @given(task=tasks(), T=rigid_motions())
    def test_residual(rule, holds, task, T):
        err, _ = residual_error(rule, *task, *T)
        assert_property(err, holds, tol=1e-9)

Hypothesis strategies (``tasks``, ``rigid_motions``) import hypothesis lazily, so the package
itself does not depend on it. Everything here is float64 unless a dtype is given.
"""
from __future__ import annotations

import numpy as np
import torch

from .frames import query_frame, roll

# ----------------------------------------------------------------------------- the checks


def assert_property(err: float, holds: bool, tol: float, margin: float = 1e-3, what: str = "property"):
    """Assert ``err <= tol`` if the property is claimed to hold, else ``err > margin``.

    The margin keeps a negative control honest: it must fail clearly, not by rounding.
    """
    err = float(err)
    if holds:
        assert err <= tol, f"{what} should hold but its error is {err:.3g} > tol {tol:.3g}"
    else:
        assert err > margin, (f"negative control: {what} should FAIL but its error is only "
                              f"{err:.3g} <= margin {margin:.3g}")


def exact_cdist(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Pairwise distances computed directly: torch's default matmul shortcut loses ~1e-8, more
    than the tolerances the geometry is checked to."""
    return torch.cdist(a, b, compute_mode="donot_use_mm_for_euclid_dist")


def _batch(start, goal, dtype=torch.float64):
    s = torch.as_tensor(start, dtype=dtype)
    g = torch.as_tensor(goal, dtype=dtype)
    return s.reshape(-1, 3), g.reshape(-1, 3)


def endpoint_error(rule, start, goal, dtype=torch.float64) -> float:
    """max_b max(|Phi(s) - (-l/2,0,0)|, |Phi(g) - (+l/2,0,0)|) over a batch of queries (B, 3)."""
    s, g = _batch(start, goal, dtype)
    R, m, l = rule(s, g)
    phi_s = torch.einsum("bij,bj->bi", R, s - m)
    phi_g = torch.einsum("bij,bj->bi", R, g - m)
    e1 = torch.zeros_like(s)
    e1[:, 0] = 1.0
    half = 0.5 * torch.linalg.norm(g - s, dim=-1)[:, None]          # l/2 measured, not the rule's l
    err = torch.maximum((phi_s + half * e1).abs().amax(-1), (phi_g - half * e1).abs().amax(-1))
    err = torch.maximum(err, (l - 2 * half[:, 0]).abs())
    return float(err.max())


def rotation_error(R) -> float:
    """max over the batch of max(|R R^T - I|_max, |det R - 1|). R (..., 3, 3)."""
    R = torch.as_tensor(R)
    eye = torch.eye(3, dtype=R.dtype, device=R.device)
    orth = (R @ R.transpose(-1, -2) - eye).abs().amax((-1, -2))
    det = (torch.linalg.det(R) - 1).abs()
    return float(torch.maximum(orth, det).max())


def residual(rule, start, goal, R_T, t_T, dtype=torch.float64):
    """Q = Phi_{TP} o T o Phi_P^{-1} as an affine map q -> A q + b, for T p = R_T p + t_T.

    start, goal (B, 3); R_T (B, 3, 3) or (3, 3); t_T (B, 3) or (3,). TP = (T s, T g).
    With Phi(p) = R (p - m):  A = R_TP R_T R_P^{-1},  b = R_TP (R_T m_P + t_T - m_TP).
    Returns A (B, 3, 3), b (B, 3), theta (B,) = atan2(A_21, A_11), the would-be roll angle.
    """
    s, g = _batch(start, goal, dtype)
    B = s.shape[0]
    R_T = torch.as_tensor(R_T, dtype=dtype).expand(B, 3, 3)
    t_T = torch.as_tensor(t_T, dtype=dtype).expand(B, 3)
    Ts = torch.einsum("bij,bj->bi", R_T, s) + t_T
    Tg = torch.einsum("bij,bj->bi", R_T, g) + t_T
    R_P, m_P, _ = rule(s, g)
    R_TP, m_TP, _ = rule(Ts, Tg)
    A = R_TP @ R_T @ torch.linalg.inv(R_P)
    b = torch.einsum("bij,bj->bi", R_TP, torch.einsum("bij,bj->bi", R_T, m_P) + t_T - m_TP)
    theta = torch.atan2(A[:, 2, 1], A[:, 1, 1])
    return A, b, theta


def residual_error(rule, start, goal, R_T, t_T, dtype=torch.float64):
    """(err, theta): err = max_b max(|b|, |A - R_1(theta)|); zero iff Q is a roll about axis 1."""
    A, b, theta = residual(rule, start, goal, R_T, t_T, dtype)
    err = torch.maximum(b.abs().amax(-1), (A - roll(theta)).abs().amax((-1, -2)))
    return float(err.max()), theta


def denominator(u, rule: str = "argmin"):
    """|u x e_k|^2 = 1 - u_k^2 for unit directions u (..., 3), with k = argmin |u_i| (the paper's
    rule) or, as controls, k = argmax |u_i| or a fixed k = 2 (rule='fixed')."""
    u = torch.as_tensor(u)
    if rule == "argmin":
        k = u.abs().argmin(-1)
    elif rule == "argmax":
        k = u.abs().argmax(-1)
    elif rule == "fixed":
        k = torch.full(u.shape[:-1], 2, dtype=torch.long)
    else:
        raise ValueError(f"unknown second-axis rule {rule!r}: use 'argmin', 'argmax' or 'fixed'")
    e_k = torch.nn.functional.one_hot(k, 3).to(u.dtype)
    return (torch.linalg.cross(u, e_k) ** 2).sum(-1)


# ----------------------------------------------------------------------------- control rules


def frame_without_midpoint(start, goal):
    """Control: the paper's rotation but no centring, Phi(p) = R p (m := 0). Fails endpoints and
    Proposition 1 under any translation."""
    R, m, l = query_frame(start, goal)
    return R, torch.zeros_like(m), l


def frame_origin_at_start(start, goal):
    """A differently centred frame, Phi(p) = R (p - s). It breaks the endpoint property but still
    satisfies Proposition 1 (the proof only needs an equivariant origin on the s-g line)."""
    R, m, l = query_frame(start, goal)
    return R, torch.as_tensor(start, dtype=R.dtype), l


def frame_perturbed_axis(start, goal, eps: float = 0.05):
    """Control: first axis tilted towards a fixed world direction, u' ~ u + eps a. Not equivariant
    (a does not turn with the world), so it fails the endpoint property and Proposition 1."""
    s, g = torch.as_tensor(start), torch.as_tensor(goal)
    a = torch.tensor([1.0, 2.0, 3.0], dtype=s.dtype) / np.sqrt(14.0)
    g_tilted = g + eps * torch.linalg.norm(g - s, dim=-1, keepdim=True) * a
    R, _, l = query_frame(s, g_tilted)
    return R, 0.5 * (s + g), l


def frame_axis_from_position(start, goal):
    """A rule whose second axis reads the midpoint's world position: n ~ u x (m + c). It still
    satisfies Proposition 1 (any rule does) but a pure translation rolls it, theta != 0."""
    s, g = torch.as_tensor(start), torch.as_tensor(goal)
    m = 0.5 * (s + g)
    l = torch.linalg.norm(g - s, dim=-1)
    u = (g - s) / l[..., None]
    ref = m + torch.tensor([0.3, -0.7, 0.5], dtype=s.dtype)       # offset keeps ref off the origin
    n = torch.linalg.cross(u, ref)
    n = n / torch.linalg.norm(n, dim=-1, keepdim=True)
    R = torch.stack([u, n, torch.linalg.cross(u, n)], dim=-2)
    return R, m, l


# ----------------------------------------------------------------------------- strategies

_SPECIAL_DIRECTIONS = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, 0, 0], [0, 0, -1],
                                [1, 1, 0], [0, -1, 1], [1, 1, 1], [-1, 1, -1], [1, 1e-9, 0]], float)


def tasks(batch: int = 8, min_length: float = 1e-3, max_length: float = 3.0):
    """Hypothesis strategy: (start (B,3), goal (B,3)) float64 numpy, l in [min_length, max_length].

    Row 0 is chosen by hypothesis (including axis-aligned, diagonal and argmin-tie directions);
    the other rows come from a hypothesis-chosen seed, so every example is a varied batch.
    """
    from hypothesis import strategies as st

    coord = st.floats(-1.5, 1.5, allow_nan=False, allow_infinity=False)

    @st.composite
    def _tasks(draw):
        s0 = np.array(draw(st.tuples(coord, coord, coord)))
        if draw(st.booleans()):
            d = _SPECIAL_DIRECTIONS[draw(st.integers(0, len(_SPECIAL_DIRECTIONS) - 1))]
            d = d * np.array(draw(st.sampled_from([(1, 1, 1), (-1, 1, 1), (1, -1, -1)])))
        else:
            d = np.array(draw(st.tuples(coord, coord, coord)))
            if np.linalg.norm(d) < 1e-3:
                d = np.array([0.0, 0.0, 1.0])
        length = draw(st.floats(min_length, max_length))
        g0 = s0 + length * d / np.linalg.norm(d)
        rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
        s = rng.uniform(-1, 1, size=(batch - 1, 3))
        dirs = rng.normal(size=(batch - 1, 3))
        dirs /= np.linalg.norm(dirs, axis=-1, keepdims=True)
        g = s + rng.uniform(min_length, max_length, size=(batch - 1, 1)) * dirs
        return np.vstack([s0, s]), np.vstack([g0, g])

    return _tasks()


def rigid_motions(batch: int = 8, max_translation: float = 3.0):
    """Hypothesis strategy: T = (R (B,3,3), t (B,3)) float64 torch, row 0 from a hypothesis-chosen
    quaternion (so identity and axis rotations occur), the rest Haar-uniform from a seed."""
    from hypothesis import strategies as st

    from .se3 import quat_to_matrix, random_rigid_motion

    comp = st.floats(-1, 1, allow_nan=False, allow_infinity=False)
    trans = st.floats(-max_translation, max_translation, allow_nan=False, allow_infinity=False)

    @st.composite
    def _motions(draw):
        q = torch.tensor(draw(st.tuples(comp, comp, comp, comp)), dtype=torch.float64)
        if torch.linalg.norm(q) < 1e-3:
            q = torch.tensor([1.0, 0.0, 0.0, 0.0], dtype=torch.float64)
        R0 = quat_to_matrix(q / torch.linalg.norm(q))
        t0 = torch.tensor(draw(st.tuples(trans, trans, trans)), dtype=torch.float64)
        gen = torch.Generator().manual_seed(draw(st.integers(0, 2 ** 62)))
        R, t = random_rigid_motion(gen, (batch - 1,), translation_scale=max_translation / 2)
        return torch.cat([R0[None], R]), torch.cat([t0[None], t])

    return _motions()
