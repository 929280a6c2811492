"""The Panda's kinematics: the compiled forward kinematics equals pytorch_kinematics on the URDF."""
import pytest

pytest.importorskip("pytorch_kinematics")
pytest.importorskip("pybullet_data")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from lit_symplan.geometry.panda import N_JOINTS, panda  # noqa: E402


def random_configurations(n, seed=0):
    m = panda()
    return np.random.default_rng(seed).uniform(m.lower, m.upper, size=(n, N_JOINTS))


def test_model_is_read_from_the_urdf():
    m = panda()
    assert m.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert np.all(m.lower < m.upper)
    assert m.frame_names[0] == "panda_link0" and "panda_hand" in m.frame_names
    assert sorted(set(m.qindex[m.qindex >= 0].tolist())) == list(range(N_JOINTS))


def test_compiled_fk_equals_pytorch_kinematics_on_1000_configurations():
    q = random_configurations(1000)
    ours = panda().fk(q)                                            # (1000, F, 4, 4)
    ref = panda().fk_torch(torch.as_tensor(q)).numpy()
    assert ours.shape == ref.shape == (1000, panda().n_frames, 4, 4)
    assert np.abs(ours[..., :3, 3] - ref[..., :3, 3]).max() < 1e-6      # metres
    assert np.abs(ours[..., :3, :3] - ref[..., :3, :3]).max() < 1e-6


def test_fk_torch_is_differentiable_and_batched():
    q = torch.as_tensor(random_configurations(6).reshape(2, 3, N_JOINTS), dtype=torch.float64)
    q.requires_grad_()
    T = panda().fk_torch(q)
    assert T.shape == (2, 3, panda().n_frames, 4, 4)
    T[..., panda().frame("panda_hand"), :3, 3].sum().backward()
    assert torch.isfinite(q.grad).all() and q.grad.abs().sum() > 0


def test_home_configuration_hand_height():
    # at q = 0 the arm stands straight up: the hand lies on the base axis, above the shoulder
    p = panda().fk(np.zeros(N_JOINTS))[panda().frame("panda_hand"), :3, 3]
    assert abs(p[1]) < 1e-9 and p[2] > 0.8


@pytest.mark.parametrize("bad,match", [(np.zeros(6), "shape"), (np.full(7, np.nan), "NaN"),
                                       (np.array([0, 0, 0, 0.5, 0, 1, 0.0]), "joint 4")])
def test_bad_configurations_are_named(bad, match):
    with pytest.raises(ValueError, match=match):
        panda().check("q", bad)
