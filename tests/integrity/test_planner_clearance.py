"""The planners judge paths with the robot's radius: their clearance is the reference clearance
(``geometry.path_clearance``, torch, independent of the numba kernels), and a straight line that
passes rho/2 from a sphere's surface is a collision for every planner and the expert."""
import numpy as np
import pytest

from lit_symplan.constants import ROBOT_RADIUS as RHO
from lit_symplan.geometry import Scene, path_clearance
from lit_symplan.planners import PLANNERS
from lit_symplan.planners.common import SceneArrays, straight_line

R = 0.2


def one_sphere() -> Scene:
    """A single sphere of radius R at the origin (no boxes)."""
    return Scene(np.zeros((1, 3)), np.array([R]), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3, 3)))


def grazing_query(gap: float):
    """Start and goal whose straight line passes ``gap`` from the sphere's surface (at x = 0)."""
    y = R + gap
    return np.array([-0.6, y, 0.0]), np.array([0.6, y, 0.0])


def reference(path, scene) -> float:
    return float(path_clearance(np.asarray(path, np.float64)[None], scene)[0])


@pytest.mark.parametrize("gap", [RHO / 2, 1.5 * RHO, 0.5])
def test_planner_clearance_is_the_reference_clearance(gap):
    scene = one_sphere()
    line = straight_line(*grazing_query(gap))
    got = SceneArrays(scene).clearance(line)
    assert got == pytest.approx(reference(line, scene), abs=1e-9)
    assert got == pytest.approx(gap - RHO, abs=1e-4)       # closed form: the line's nearest point is at x = 0


def test_random_paths_match_the_reference():
    rng = np.random.default_rng(0)
    from lit_symplan.benchmark import make_scene
    scene = make_scene(250)
    arr = SceneArrays(scene)
    for _ in range(5):
        path = np.cumsum(rng.normal(scale=0.05, size=(64, 3)), 0) + rng.uniform(-0.5, 0.5, 3)
        assert arr.clearance(path) == pytest.approx(reference(path, scene), abs=1e-9)


@pytest.mark.parametrize("name", sorted(PLANNERS))
def test_line_half_rho_from_a_sphere_is_not_a_success(name):
    """Each planner either plans around (reference-clear) or fails; the straight planner fails."""
    scene = one_sphere()
    start, goal = grazing_query(RHO / 2)
    r = PLANNERS[name]().plan(scene, start, goal, np.random.default_rng(0))
    if r.success:
        assert reference(r.path, scene) >= 0
    if name == "straight":
        assert not r.success and r.reason


def test_start_within_rho_is_start_in_collision():
    """A start whose sphere overlaps the surface (distance rho/2 < rho) is refused by name."""
    scene = one_sphere()
    start, goal = np.array([R + RHO / 2, 0.0, 0.0]), np.array([0.6, 0.6, 0.0])
    for name in sorted(PLANNERS):
        r = PLANNERS[name]().plan(scene, start, goal, np.random.default_rng(0))
        assert not r.success and r.reason == "start in collision", (name, r.reason)
        r = PLANNERS[name]().plan(scene, goal, start, np.random.default_rng(0))
        assert not r.success and r.reason == "goal in collision", (name, r.reason)


def test_learned_and_hybrid_refuse_a_start_within_rho():
    """The learned planner raises naming the start; the hybrid reports 'start in collision'."""
    import torch

    from lit_symplan import Planner
    from lit_symplan.frames import Reduced
    from lit_symplan.models import VelocityField, tiny_network
    from lit_symplan.objectives import FlowMatching
    from lit_symplan.planners import Hybrid
    scene = one_sphere()
    start, goal = np.array([R + RHO / 2, 0.0, 0.0]), np.array([0.6, 0.6, 0.0])
    torch.manual_seed(0)
    planner = Planner(VelocityField(Reduced(), tiny_network(Reduced())), FlowMatching())
    with pytest.raises(ValueError, match="start is in collision"):
        planner.sample(scene, start, goal, num_samples=2, steps=1)
    r = Hybrid(planner, samples=2, steps=1).plan(scene, start, goal, np.random.default_rng(0))
    assert not r.success and r.reason == "start in collision"
