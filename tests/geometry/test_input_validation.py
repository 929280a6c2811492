"""Bad input raises ValueError naming the problem; nothing silently becomes NaN."""
import numpy as np
import pytest
import torch

from lit_symplan.benchmark import make_scene, make_scenes
from lit_symplan.geometry import (
    QueryFrame,
    Scene,
    check_endpoints_free,
    check_query,
    check_scene,
    check_trajectory,
    query_frame,
)


def test_degenerate_query_has_no_frame():
    s = np.array([0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="degenerate query.*coincide"):
        query_frame(s, s)
    with pytest.raises(ValueError, match="degenerate query"):
        query_frame(torch.tensor(s), torch.tensor(s + 1e-9))
    with pytest.raises(ValueError, match="degenerate query"):        # one bad row in a batch
        QueryFrame(np.zeros((3, 3)), np.array([[1.0, 0, 0], [0, 0, 0], [0, 1.0, 0]]))
    R, m, l = query_frame(s, s + 1e-5)                                   # short but valid: finite
    assert np.all(np.isfinite(R)) and l > 0


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("which", ["start", "goal"])
def test_non_finite_query(bad, which):
    s, g = np.zeros(3), np.ones(3)
    (s if which == "start" else g)[1] = bad
    with pytest.raises(ValueError, match=f"{which} contains NaN or inf"):
        query_frame(s, g)


def test_query_shape():
    with pytest.raises(ValueError, match="start must have last dimension 3"):
        check_query(np.zeros(2), np.ones(3))


def test_endpoints_in_collision():
    scene = make_scene(0)
    inside = scene.sphere_centers[0]
    grid = np.stack(np.meshgrid(*[np.linspace(-0.95, 0.95, 9)] * 3), -1).reshape(-1, 3)
    from lit_symplan.geometry import sdf
    free = grid[np.argmax(sdf(grid, scene))]
    with pytest.raises(ValueError, match="start is in collision"):
        check_endpoints_free(scene, inside, free)
    with pytest.raises(ValueError, match=r"goal is in collision at index \[1\]"):
        check_endpoints_free(scene, np.stack([free, free]), np.stack([free, inside]))
    near = scene.sphere_centers[0] + np.array([scene.sphere_radii[0] + 0.01, 0, 0])   # free of the
    assert 0 < sdf(near, scene) < 0.03                                                 # obstacle, not of rho
    with pytest.raises(ValueError, match="start is in collision"):
        check_endpoints_free(scene, near, free)
    check_endpoints_free(scene, free, free)                              # free ends pass silently
    check_endpoints_free(scene.to_torch(), torch.tensor(free), torch.tensor(free))


@pytest.mark.parametrize("shape", [(63, 3), (64, 2), (64,), (5, 64, 4)])
def test_trajectory_wrong_shape(shape):
    with pytest.raises(ValueError, match=r"traj must have shape \(\.\.\., 64, 3\)"):
        check_trajectory("traj", np.zeros(shape))


def test_trajectory_non_finite():
    x = np.zeros((2, 64, 3))
    x[1, 5, 2] = np.nan
    with pytest.raises(ValueError, match=r"traj contains NaN or inf \(first at index \[1, 5, 2\]\)"):
        check_trajectory("traj", x)
    check_trajectory("traj", np.zeros((2, 64, 3)))
    check_trajectory("traj", torch.zeros(64, 3))


def _scene():
    return make_scene(7, n_spheres=3, n_boxes=3)


@pytest.mark.parametrize("mutate,message", [
    (lambda s: s.sphere_radii.__setitem__(1, -0.1), "negative sphere radius"),
    (lambda s: s.box_half_extents.__setitem__((0, 2), -0.01), "negative box half extent"),
    (lambda s: s.box_rotations.__setitem__(2, s.box_rotations[2] * 1.01), "not orthonormal"),
    (lambda s: s.box_rotations.__setitem__((2, 0, 1), s.box_rotations[2, 0, 1] + 1e-3), "not orthonormal"),
    (lambda s: s.box_rotations.__setitem__(1, -s.box_rotations[1]), "reflection"),
    (lambda s: s.box_centers.__setitem__((0, 0), np.nan), "scene.box_centers contains NaN"),
    (lambda s: s.sphere_radii.__setitem__(0, np.inf), "scene.sphere_radii contains NaN or inf"),
])
def test_bad_scenes(mutate, message):
    s = _scene()
    s.validate()                                                         # control: the clean scene passes
    mutate(s)
    with pytest.raises(ValueError, match=message):
        s.validate()
    with pytest.raises(ValueError, match=message):
        check_scene(s.to_torch())


def test_inconsistent_scene_shapes():
    s = _scene()
    with pytest.raises(ValueError, match="disagree"):
        s.replace(sphere_radii=s.sphere_radii[:2]).validate()
    with pytest.raises(ValueError, match="box rotations for"):
        s.replace(box_rotations=s.box_rotations[:2]).validate()
    b = make_scenes([1, 2])
    b.validate()
    with pytest.raises(ValueError, match="sphere_count"):
        b.replace(sphere_count=np.array([20, 21])).validate()
    with pytest.raises(ValueError, match="missing keys"):
        Scene.from_dict({"sphere_centers": np.zeros((0, 3))})
