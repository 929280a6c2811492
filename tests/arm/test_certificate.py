"""The infeasibility certificate (``geometry/arm_certificate.py``): its motion bound holds, a blocked
cell has no free configuration, a problem walled off inside a box is certified, and a solvable
problem never is (the negative controls)."""
import pytest

pytest.importorskip("pytorch_kinematics")
pytest.importorskip("pybullet_data")

import numpy as np  # noqa: E402

from lit_symplan.benchmark.streams import heldout_problems_for, scene_for  # noqa: E402
from lit_symplan.geometry.arm_certificate import (  # noqa: E402
    CERTIFIED,
    CONNECTED,
    ESCAPED,
    ROUNDING,
    blocked_cells,
    certify,
    motion_bounds,
)
from lit_symplan.geometry.arm_collision import (  # noqa: E402
    arm_clearance,
    batch_sphere_centres,
    configuration_clearance,
)
from lit_symplan.geometry.panda import panda  # noqa: E402
from lit_symplan.geometry.panda_spheres import panda_spheres  # noqa: E402
from lit_symplan.geometry.scene import Scene  # noqa: E402
from lit_symplan.geometry.spaces import space_named  # noqa: E402

ARM = space_named("panda")
Q0 = np.array([0.0, 0.3, 0.0, -1.6, 0.0, 1.9, 0.8])      # reaching out along +x at q1 = 0


def plate(x: float = 0.65) -> Scene:
    """A thin vertical plate in the plane y = 0 from x - 0.4 to x + 0.4 (and a sphere far away)."""
    return Scene(np.full((1, 3), 50.0), np.array([0.1]), np.array([[x, 0.0, 0.5]]),
                 np.array([[0.4, 0.01, 0.6]]), np.eye(3)[None])


def box_around(q, half, q1=(-0.8, 0.8)):
    lo, hi = q - half, q + half
    lo[0], hi[0] = q1
    return lo, hi


def uniform_in(rng, lo, hi, n):
    return lo + rng.random((n, len(lo))) * (hi - lo)


def centres(Q):
    s = panda_spheres()
    return batch_sphere_centres(np.ascontiguousarray(Q), *panda().kernel_args, s.frame, s.centre,
                                np.arange(s.n, dtype=np.int64))


def test_no_sphere_centre_leaves_its_motion_bound_anywhere_in_the_cell():
    m, rng = panda(), np.random.default_rng(0)
    for half in (np.full(7, 0.02), np.array([0.1, 0.05, 0.2, 0.05, 0.3, 0.2, 0.5])):
        C = uniform_in(rng, m.lower + half, m.upper - half, 40)
        L = motion_bounds(C, half)
        c0 = centres(C)
        worst = 0.0
        for k in range(len(C)):
            Q = C[k] + (2 * rng.random((200, 7)) - 1) * half
            Q[:128] = C[k] + half * (2 * ((np.arange(128)[:, None] >> np.arange(7)) & 1) - 1)   # the corners
            moved = np.linalg.norm(centres(Q) - c0[k], axis=-1)                                  # (200, S)
            assert np.all(moved <= L[k] + 1e-12)
            worst = max(worst, float((moved / np.maximum(L[k], 1e-300)).max()))
        assert worst > 0.3                  # the bound is not vacuous: some centre gets near it


def test_a_cell_of_no_width_is_blocked_exactly_where_its_centre_collides():
    scene, rng = scene_for(ARM, 250), np.random.default_rng(1)
    Q = uniform_in(rng, panda().lower, panda().upper, 400)
    got = blocked_cells(scene, Q, np.zeros(7))
    assert np.array_equal(got, configuration_clearance(Q, scene) < -ROUNDING) and 0 < got.sum() < len(Q)


def test_every_configuration_of_a_blocked_cell_collides():
    scene, rng, m = scene_for(ARM, 250), np.random.default_rng(2), panda()
    half = np.full(7, 0.01)
    C = uniform_in(rng, m.lower + half, m.upper - half, 600)
    blocked = blocked_cells(scene, C, half)
    assert 50 < blocked.sum() < len(C)
    Q = (C[blocked][:, None] + (2 * rng.random((int(blocked.sum()), 30, 7)) - 1) * half).reshape(-1, 7)
    assert np.all(configuration_clearance(Q, scene) < 0)


def test_a_plate_across_the_only_way_is_certified_and_nothing_without_it():
    lo, hi = box_around(Q0, np.full(7, 0.01))
    start, goal = Q0.copy(), Q0.copy()
    start[0], goal[0] = -0.6, 0.6
    wall = plate()
    # the known answer: every configuration of the box with q1 near 0 collides with the plate
    rng = np.random.default_rng(3)
    across = uniform_in(rng, lo, hi, 2000)
    across[:, 0] = rng.uniform(-0.02, 0.02, 2000)
    assert np.all(configuration_clearance(across, wall) < 0)
    for cells in ((160, 1, 1, 1, 1, 1, 1), (160, 2, 2, 1, 2, 1, 2)):
        c = certify(wall, start, goal, cells, box=(lo, hi), closed=True)       # paths held in the box
        assert c.status == CERTIFIED and c.certified and c.route.shape == (0, 7)
        assert c.blocked > 0 and sum(c.reached) + c.blocked <= int(np.prod(cells))
    # negative controls: the plate moved away, or a box in which the arm passes it: connected
    far = certify(plate(x=5.0), start, goal, (160, 1, 1, 1, 1, 1, 1), box=(lo, hi), closed=True)
    assert far.status == CONNECTED and not far.certified
    r = far.route
    half = far.width / 2 + 1e-12
    assert np.all(np.abs(r[0] - start) <= half) and np.all(np.abs(r[-1] - goal) <= half)
    assert np.allclose(np.abs(np.diff(r, axis=0) / far.width).sum(1), 1.0)    # face neighbours, one step each
    # coarse cells over-approximate the free space: the plate itself is not found (never a false proof)
    assert certify(wall, start, goal, (2, 1, 1, 1, 1, 1, 1), box=(lo, hi), closed=True).status == CONNECTED
    # the box's faces open (the default): the arm may go round the plate through the other joints, so
    # the fill, reaching those faces at once, proves nothing, nor from one end alone in a smaller box
    assert certify(wall, start, goal, (160, 1, 1, 1, 1, 1, 1), box=(lo, hi)).status == ESCAPED
    lo2 = lo.copy()
    lo2[0] = -0.7
    one = certify(wall, start, goal, (80, 1, 1, 1, 1, 1, 1), box=(lo2, [-0.4, *hi[1:]]))
    assert one.status == ESCAPED and one.reached[1] == 0


def test_a_problem_the_expert_solves_is_never_certified():
    probs = heldout_problems_for(ARM, [250], 10, 0)
    scene = scene_for(ARM, 250)
    S, G = np.stack([p.start for p in probs]), np.stack([p.goal for p in probs])
    tau = np.linspace(0, 1, 64)[:, None]
    free = arm_clearance(S[:, None] + tau * (G - S)[:, None], scene) >= 0
    p = probs[int(np.flatnonzero(free)[0])]                     # solved: its straight line is free
    R = panda_spheres().reach.max(0)
    cells = np.ceil((panda().upper - panda().lower) * R / 0.01).astype(np.int64)   # 1 cm per joint
    c = certify(scene, p.start, p.goal, cells, max_cells=2_000_000)
    assert c.status == CONNECTED and len(c.route) >= 2


@pytest.mark.parametrize("kw, match", [
    (dict(cells=(4,) * 6), "cells must be 7 integers"), (dict(cells=(4,) * 6 + (0,)), "cells must be 7"),
    (dict(cells=(4.0,) * 7), "cells must be 7 integers"), (dict(max_cells=1), "max_cells must be"),
    (dict(box=(panda().lower - 0.1, panda().upper)), "inside the joint limits"),
    (dict(box=(Q0, Q0)), "lower < upper"), (dict(start=np.full(7, 9.0)), "outside its limits"),
    (dict(start=Q0), "start in collision")])
def test_bad_input_is_one_line(kw, match):
    args = {**dict(scene=plate(), start=np.r_[-0.6, Q0[1:]], goal=np.r_[0.6, Q0[1:]], cells=(8,) * 7), **kw}
    with pytest.raises(ValueError, match=match):
        certify(**args)


def test_a_cell_the_wrist_term_blocks_has_no_free_configuration():
    # no clutter, cells across the wrist's fold onto link 5: a blocked cell has no free configuration
    # (its corners included), some are blocked by the wrist term alone; negative control: the term
    # at the centre alone, without its Lipschitz allowance rho6 h6 + rho7 h7, blocks cells that hold
    # free configurations
    from lit_symplan.geometry.wrist_table import wrist_table, wrist_term
    W, m, rng = wrist_table(), panda(), np.random.default_rng(4)
    empty = Scene(np.full((1, 3), 50.0), np.array([0.1]), np.zeros((0, 3)), np.zeros((0, 3)),
                  np.zeros((0, 3, 3)))
    half = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.03, 0.03])
    C = uniform_in(rng, m.lower + half, m.upper - half, 600)
    C[:, 5] = rng.uniform(0.0, 1.0, len(C))
    blocked = blocked_cells(empty, C, half)
    corners = C[:, None] + half * np.array([[0, 0, 0, 0, 0, a, b] for a in (-1, 1) for b in (-1, 1)])
    Q = np.concatenate([corners, C[:, None] + (2 * rng.random((len(C), 40, 7)) - 1) * half], axis=1)
    clr = configuration_clearance(Q.reshape(-1, 7), empty).reshape(len(C), -1)
    assert blocked.sum() > 50 and np.all(clr[blocked] < 0)
    wrist = np.array([wrist_term(c, W.table, W.params) for c in C])
    spheres_clear = configuration_clearance(C, empty) == wrist             # the wrist term is the minimum
    assert np.sum(blocked & spheres_clear) > 20
    naive = wrist < -ROUNDING
    assert np.sum(naive & ~blocked & (clr >= 0).any(axis=1)) > 5
