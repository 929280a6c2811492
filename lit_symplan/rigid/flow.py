"""Flow matching on R^3 x SO(3) for pose trajectories (Riemannian FM, Chen & Lipman 2024).

Prior (equivariant under SE(3) acting on poses, identical in every frame):
    p0_i = geodesic position + prior_std * eps_i,        eps_i ~ N(0, I_3)
    q0_i = exp(prior_rot_std * xi_i) q_geo,i,            xi_i ~ N(0, I_3) (spatial, isotropic)
with the endpoints pinned (i = 0, N-1 are start and goal exactly).
Conditional path (geodesic in each factor) and its tangent target:
    p_t = (1 - t) p0 + t p1,                 u_v     = p1 - p0
    q_t = exp(t w) q0,  w = log(q1 q0^-1),   u_omega = w      (spatial angular velocity)
    loss = E [ |v - u_v|^2 + rot_weight |omega - u_omega|^2 ]  over interior waypoints / 6
Sampling (Euler on the manifold, exactly unit quaternions after every step):
    p <- p + dt v,   q <- normalise(exp(dt omega) q),   endpoints re-pinned.
``field`` is a ``PoseVelocityField`` (world poses in, world (v, omega) out).
"""
from __future__ import annotations

import torch

from ..constants import N_WAYPOINTS
from ..objectives.prior import check_prior_std, check_steps, interior_mask
from .so3 import quat_conj, quat_exp, quat_log, quat_mul, quat_normalize, slerp

DEFAULT_PRIOR_STD = 0.2
DEFAULT_PRIOR_ROT_STD = 0.5


def geodesic_poses(start: torch.Tensor, goal: torch.Tensor, n: int = N_WAYPOINTS) -> torch.Tensor:
    """start, goal (B, 7) -> (B, n, 7) on the geodesic, endpoints exact."""
    tau = torch.linspace(0, 1, n, dtype=start.dtype, device=start.device)
    B = start.shape[0]
    p = (1 - tau)[None, :, None] * start[:, None, :3] + tau[None, :, None] * goal[:, None, :3]
    q = slerp(start[:, None, 3:].expand(B, n, 4), goal[:, None, 3:].expand(B, n, 4), tau.expand(B, n))
    x = torch.cat([p, q], -1)
    return pin_poses(x, start, goal)


def pin_poses(x: torch.Tensor, start: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
    x = x.clone()
    x[:, 0], x[:, -1] = start, goal
    return x


class PoseFlowMatching:
    def __init__(self, steps: int = 8, prior_std: float = DEFAULT_PRIOR_STD,
                 prior_rot_std: float = DEFAULT_PRIOR_ROT_STD, rot_weight: float = 1.0):
        self.steps = check_steps(steps)
        self.prior_std = check_prior_std(prior_std)
        self.prior_rot_std = check_prior_std(prior_rot_std)
        if not rot_weight > 0:
            raise ValueError(f"rot_weight must be > 0, got {rot_weight}")
        self.rot_weight = float(rot_weight)

    def __repr__(self) -> str:
        return (f"PoseFlowMatching(steps={self.steps}, prior_std={self.prior_std}, "
                f"prior_rot_std={self.prior_rot_std}, rot_weight={self.rot_weight})")

    def prior(self, start, goal, generator: torch.Generator | None = None) -> torch.Tensor:
        """x0 (B, 64, 7): noisy geodesic, endpoints pinned, unit quaternions."""
        x = geodesic_poses(start, goal)
        eps = torch.randn(*x.shape[:-1], 6, generator=generator, dtype=x.dtype, device="cpu").to(x.device)
        w = interior_mask(x.shape[1], x.dtype, x.device)
        p = x[..., :3] + self.prior_std * eps[..., :3] * w
        q = quat_normalize(quat_mul(quat_exp(self.prior_rot_std * eps[..., 3:] * w), x[..., 3:]))
        return pin_poses(torch.cat([p, q], -1), start, goal)

    @staticmethod
    def sample_path(x0: torch.Tensor, x1: torch.Tensor, t: torch.Tensor):
        """x0, x1 (B, N, 7), t (B,) -> (x_t (B, N, 7), target (B, N, 6) = (p1 - p0, log(q1 q0^-1)))."""
        tb = t[:, None, None]
        dp = x1[..., :3] - x0[..., :3]
        w = quat_log(quat_mul(x1[..., 3:], quat_conj(x0[..., 3:])))
        q_t = quat_normalize(quat_mul(quat_exp(tb * w), x0[..., 3:]))
        return torch.cat([x0[..., :3] + tb * dp, q_t], -1), torch.cat([dp, w], -1)

    def loss(self, field, batch: dict, generator: torch.Generator | None = None) -> torch.Tensor:
        """batch: paths (B,64,7) world poses, start/goal (B,7), scene batched over B."""
        x1, s, g = batch["paths"], batch["start"], batch["goal"]
        x0 = self.prior(s, g, generator)
        t = torch.rand(x1.shape[0], generator=generator, dtype=x1.dtype, device="cpu").to(x1.device)
        x_t, target = self.sample_path(x0, x1, t)
        v = field(x_t, t, batch["scene"], s, g)
        wt = torch.ones(6, dtype=x1.dtype, device=x1.device)
        wt[3:] = self.rot_weight
        m = interior_mask(x1.shape[1], x1.dtype, x1.device)
        return ((v - target) ** 2 * wt * m).sum() / (m.sum() * x1.shape[0] * 6)

    @staticmethod
    def euler_step(x: torch.Tensor, vel: torch.Tensor, dt: float) -> torch.Tensor:
        """One manifold Euler step: p + dt v, normalise(exp(dt omega) q)."""
        q = quat_normalize(quat_mul(quat_exp(dt * vel[..., 3:]), x[..., 3:]))
        return torch.cat([x[..., :3] + dt * vel[..., :3], q], -1)

    @torch.no_grad()
    def sample(self, field, scene, start, goal, steps: int | None = None,
               generator: torch.Generator | None = None) -> torch.Tensor:
        """(B, 64, 7) world pose trajectories, endpoints exact, unit quaternions."""
        steps = self.steps if steps is None else check_steps(steps)
        x = self.prior(start, goal, generator)
        dt = 1.0 / steps
        for k in range(steps):
            t = torch.full((x.shape[0],), k * dt, dtype=x.dtype, device=x.device)
            x = pin_poses(self.euler_step(x, field(x, t, scene, start, goal), dt), start, goal)
        return x
