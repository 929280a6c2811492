"""Our checks as OMPL's: a path passes the validity checker and the motion validator, edge by
edge, exactly when the evaluator's dense check calls it free, in every space; an edge through an
obstacle between two free states is refused (a state-only check would take it)."""
import numpy as np
import pytest
import torch
from ompl_helpers import BentGeodesics, heldout, spaces

from lit_symplan.geometry.scene import Scene
from lit_symplan.geometry.spaces import Euclidean3
from lit_symplan.ompl import scene_setup
from lit_symplan.ompl.states import writer


def accepted(si, space, path) -> bool:
    write = writer(space)
    states = [si.allocState() for _ in path]
    for s, x in zip(states, path):
        write(s, x)
    return si.isValid(states[0]) and all(si.checkMotion(a, b) for a, b in zip(states[:-1], states[1:]))


@pytest.mark.parametrize("space", spaces())
def test_ompl_accepts_a_path_exactly_when_the_dense_check_calls_it_free(space):
    problems, scenes = heldout(space, envs=(251,), pairs=4)
    sampler, verdicts = BentGeodesics(space, 0.5), set()
    for k, p in enumerate(problems):
        scene = scenes[p.env_index]
        ss, _ = scene_setup(space, scene)
        si = ss.getSpaceInformation()
        si.setup()
        paths = sampler.sample(scene, p.start, p.goal, num_samples=12,
                               generator=torch.Generator().manual_seed(k)).numpy()
        dense = space.clearance(paths, np.zeros(len(paths), np.int64), Scene.stack([scene.to_numpy()])) >= 0
        ours = [accepted(si, space, x) for x in paths]
        assert ours == dense.tolist()
        verdicts |= set(ours)
    assert verdicts == {True, False}                      # both kinds occurred


def test_an_edge_through_an_obstacle_between_free_states_is_refused():
    space = Euclidean3()
    problems, scenes = heldout(space, pairs=1)
    scene = scenes[problems[0].env_index]
    ss, _ = scene_setup(space, scene)
    si = ss.getSpaceInformation()
    si.setup()
    spheres = zip(np.asarray(scene.sphere_centers), np.asarray(scene.sphere_radii))
    for c, r, axis in ((c, float(r), axis) for c, r in spheres for axis in range(3)):
        e = np.eye(3)[axis] * (r + 0.031)
        a, b = si.allocState(), si.allocState()
        for i in range(3):
            a[i], b[i] = float(c[i] - e[i]), float(c[i] + e[i])
        if not (si.satisfiesBounds(a) and si.satisfiesBounds(b) and si.isValid(a) and si.isValid(b)):
            continue                                      # another obstacle there: try another
        assert not si.checkMotion(a, b)
        assert si.checkMotion(a, a)
        return
    pytest.fail("no free pair of ends around any sphere")
