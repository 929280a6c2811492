"""ArmJoints: the Panda as a state space (maps, the partial base-yaw action, the problems)."""
import pytest

pytest.importorskip("pytorch_kinematics")
pytest.importorskip("pybullet_data")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from lit_symplan.benchmark.problems import problems_hash  # noqa: E402
from lit_symplan.benchmark.streams import heldout_problems_for, problem_pairs, scene_for, training_pairs_for  # noqa: E402
from lit_symplan.benchmark.tabletop import TABLE_HALF, make_tabletop_scene  # noqa: E402
from lit_symplan.geometry.arm_collision import configuration_clearance  # noqa: E402
from lit_symplan.geometry.panda import panda  # noqa: E402
from lit_symplan.geometry.spaces import ArmJoints, space_named  # noqa: E402

ARM = ArmJoints()


def rz(theta):
    c, s = np.cos(theta), np.sin(theta)
    return torch.tensor([[[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]], dtype=torch.float64)


def test_registered():
    assert space_named("panda") is ARM or space_named("panda") == ARM
    assert (ARM.dim, ARM.tangent_dim) == (7, 7)


def test_maps_and_straight_floor():
    g = torch.Generator().manual_seed(0)
    x = ARM.random_states(g, torch.zeros(3, 5, 3, dtype=torch.float64))
    y = ARM.random_states(g, torch.zeros(3, 5, 3, dtype=torch.float64))
    ARM.check("x", x)
    assert torch.allclose(ARM.expmap(x, ARM.logmap(x, y)), y, atol=1e-12)
    geo = ARM.geodesic(x[:, 0], y[:, 0], 64)
    assert torch.equal(geo[:, 0], x[:, 0]) and torch.equal(geo[:, -1], y[:, 0])
    assert torch.allclose(geo[:, 1] - geo[:, 0], (y[:, 0] - x[:, 0]) / 63, atol=1e-12)


def test_base_yaw_turns_the_arm_with_the_world():
    """FK(act(Rz, q)) = Rz FK(q): turning q1 by theta turns every moving link by Rz(theta) about
    the base axis (the fixed base, never checked against the scene, stays); a turn about another
    axis is refused, and not turning q1 is a negative control."""
    q = torch.as_tensor(np.random.default_rng(0).uniform(panda().lower, panda().upper, size=(1, 7)) * 0.5)
    theta = 0.7
    Q, tau = rz(theta), torch.zeros(1, 3, dtype=torch.float64)
    T = panda().fk_torch(q)[0, 1:]                   # every frame but the fixed base
    Tq = panda().fk_torch(ARM.act(Q, tau, q))[0, 1:]
    assert torch.allclose(Tq[:, :3, :3], Q[0] @ T[:, :3, :3], atol=1e-9)
    assert torch.allclose(Tq[:, :3, 3], T[:, :3, 3] @ Q[0].T, atol=1e-9)
    assert not torch.allclose(T[:, :3, 3], T[:, :3, 3] @ Q[0].T, atol=1e-3)       # control
    with pytest.raises(ValueError, match="z axis"):
        ARM.act(torch.eye(3, dtype=torch.float64)[None].flip(-1), tau, q)
    with pytest.raises(ValueError, match="z axis"):
        ARM.act(Q, tau + 0.1, q)


def test_turned_scene_keeps_the_clearance():
    """clearance(act(Rz, q), Rz scene) = clearance(q, scene) (the scene's table is yaw-symmetric)."""
    scene = make_tabletop_scene(250)
    theta = 0.4
    R = rz(theta)[0].numpy()
    turned = scene.replace(sphere_centers=scene.sphere_centers @ R.T, box_centers=scene.box_centers @ R.T,
                           box_rotations=R @ scene.box_rotations)
    q = np.random.default_rng(5).uniform(panda().lower, panda().upper, size=(50, 7))
    q[:, 0] = np.clip(q[:, 0], panda().lower[0], panda().upper[0] - theta)
    q2 = ARM.act(rz(theta), torch.zeros(1, 3, dtype=torch.float64), torch.as_tensor(q)[None])[0].numpy()
    a, b = configuration_clearance(q, scene), configuration_clearance(q2, turned)
    assert np.allclose(a, b, atol=1e-9)
    assert not np.allclose(a, configuration_clearance(q, turned), atol=1e-6)      # control


def test_tabletop_scene_and_problems():
    scene = make_tabletop_scene(260)
    assert np.allclose(scene.box_half_extents[0], TABLE_HALF)
    assert np.allclose(scene.box_centers[0, 2] + scene.box_half_extents[0, 2], 0.0)
    probs = heldout_problems_for(ARM, [260, 261], 3, 0)
    again = heldout_problems_for(ARM, [260, 261], 3, 0)
    assert len(probs) == 6 and problems_hash(probs) == problems_hash(again)
    for p in probs:
        ARM.check("start", p.start)
        assert np.linalg.norm(p.goal - p.start) >= 1.0
        sc = scene_for(ARM, p.env_index)
        assert configuration_clearance(np.stack([p.start, p.goal]), sc).min() >= 0
    s, g = training_pairs_for(ARM, 260, 3, 0)
    assert s.shape == (3, 7) and not np.allclose(s, np.stack([p.start for p in probs[:3]]))
    pp = problem_pairs(ARM, 260, 3, "heldout", scene.n_spheres, scene.n_boxes)
    assert np.allclose(pp, np.stack([np.concatenate([p.start, p.goal]) for p in probs[:3]]))


def test_endpoints_in_collision_are_named():
    scene = make_tabletop_scene(250)
    bad = np.array([[0.0, 1.7, 0.0, -0.2, 0.0, 1.0, 0.0]])
    with pytest.raises(ValueError, match="start configuration 0 is in collision"):
        ARM.check_endpoints_free(scene, bad, bad)
    with pytest.raises(ValueError, match="joint 4"):
        ARM.check("q", np.array([0, 0, 0, 0.3, 0, 1, 0.0]))
