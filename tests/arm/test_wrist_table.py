"""The link 5 / wrist table (``geometry/wrist_table.py``): re-derived from the mesh judge at grid
and off-grid points, its bound below the judge everywhere (near contact too), its kernels against
slow references, and a file built for another robot refused."""
import pytest

pytest.importorskip("pytorch_kinematics")
pytest.importorskip("pybullet")

import json  # noqa: E402

import numpy as np  # noqa: E402

from lit_symplan.geometry.mesh_judge import PandaMeshJudge  # noqa: E402
from lit_symplan.geometry.panda import panda  # noqa: E402
from lit_symplan.geometry.scene import Scene  # noqa: E402
from lit_symplan.geometry.wrist_table import (  # noqa: E402
    BODIES,
    TABLE_FILE,
    grid,
    grid_configurations,
    interpolate,
    judge_distance,
    judge_pairs,
    lipschitz_floor,
    wrist_bound,
    wrist_rho,
    wrist_table,
    wrist_term,
)


def empty_scene():
    return Scene(np.full((1, 3), 50.0), np.array([0.1]), np.zeros((0, 3)), np.zeros((0, 3)),
                 np.zeros((0, 3, 3)))


@pytest.fixture(scope="module")
def judge():
    with PandaMeshJudge(empty_scene()) as J:
        yield J, judge_pairs(J)


def test_the_pairs_are_the_judges_pairs_of_link5_and_the_wrist(judge):
    J, pairs = judge
    names = {frozenset((J.link_name[a], J.link_name[b])) for a, b in pairs}
    assert names == {frozenset(("panda_link5", n)) for n in
                     ("panda_link7", "panda_hand", "panda_leftfinger", "panda_rightfinger")}
    assert set(pairs) <= set(J.self_pairs)
    others = [p for p in J.self_pairs if p not in pairs]
    assert not any({J.link_body[a], J.link_body[b]} == set(BODIES) for a, b in others)


def test_the_table_is_the_judge_at_grid_points_with_the_other_joints_anywhere(judge):
    J, pairs = judge
    W, m = wrist_table(), panda()
    rng = np.random.default_rng(11)
    _, _, n = grid()
    i6, i7 = rng.integers(0, n[0], 300), rng.integers(0, n[1], 300)
    Q = grid_configurations(i6, i7, rng.uniform(m.lower[:5], m.upper[:5], size=(300, 5)))
    d = np.array([judge_distance(J, pairs, q) for q in Q])
    t = W.table[i6, i7]
    slack = W.params[6]
    assert np.all(t <= d + slack) and np.all(d - t <= slack + 1e-7)       # float32, rounded down
    assert (d < 0).any() and (d > 0.015).any()


def lipschitz_free_bound(q6, q7, W):
    """The bound without its motion term: the largest corner of the cell, less slack."""
    lo6, lo7, h6, h7 = W.params[:4]
    i = np.clip(((q6 - lo6) / h6).astype(int), 0, W.table.shape[0] - 2)
    k = np.clip(((q7 - lo7) / h7).astype(int), 0, W.table.shape[1] - 2)
    return np.max([W.table[i + a, k + b] for a in (0, 1) for b in (0, 1)], axis=0) - W.params[6]


def near_contact(n, rng):
    """n configurations in grid cells whose corners straddle contact (the table's sign changes)."""
    W, m = wrist_table(), panda()
    t = W.table
    c = np.stack([t[:-1, :-1], t[1:, :-1], t[:-1, 1:], t[1:, 1:]])
    cells = np.argwhere((c.min(0) < 0) & (c.max(0) > 0))
    pick = cells[rng.integers(0, len(cells), n)]
    lo6, lo7, h6, h7 = W.params[:4]
    Q = rng.uniform(m.lower, m.upper, size=(n, 7))
    Q[:, 5] = lo6 + (pick[:, 0] + rng.random(n)) * h6
    Q[:, 6] = lo7 + (pick[:, 1] + rng.random(n)) * h7
    return Q


def test_the_bound_is_below_the_judge_off_grid_and_near_contact(judge):
    # random configurations and ones in the cells that straddle contact, where a bound that is
    # too high would call a contact free. Negative control: the cell's largest corner (no motion
    # term) is above the judge there, and calls contacts free
    J, pairs = judge
    W, m = wrist_table(), panda()
    rng = np.random.default_rng(12)
    Q = np.concatenate([rng.uniform(m.lower, m.upper, size=(150, 7)), near_contact(250, rng)])
    d = np.array([judge_distance(J, pairs, q) for q in Q])
    bound = np.array([wrist_term(q, W.table, W.params) for q in Q])
    assert np.all(bound <= d)
    near = slice(150, None)
    assert (d[near] < 0).sum() > 50 and (bound[near] >= 0).sum() > 5
    assert np.mean(d - bound) < 2e-3                                # and close: a cell loses ~1 mm
    corner = lipschitz_free_bound(Q[:, 5], Q[:, 6], W)
    assert np.sum(corner > d) > 200 and np.sum((corner >= 0) & (d < 0)) > 50


def test_the_bound_and_interpolation_kernels_match_slow_references():
    W = wrist_table()
    lo6, lo7, h6, h7, rho6, rho7, slack = W.params
    rng = np.random.default_rng(13)
    m = panda()
    for q6, q7 in zip(rng.uniform(m.lower[5] - 0.1, m.upper[5] + 0.1, 300),
                      rng.uniform(m.lower[6] - 0.1, m.upper[6] + 0.1, 300)):
        i = min(max(int(np.floor((q6 - lo6) / h6)), 0), W.table.shape[0] - 2)
        k = min(max(int(np.floor((q7 - lo7) / h7)), 0), W.table.shape[1] - 2)
        ref = max(W.table[i + a, k + b] - rho6 * abs(q6 - (lo6 + (i + a) * h6))
                  - rho7 * abs(q7 - (lo7 + (k + b) * h7)) for a in (0, 1) for b in (0, 1)) - slack
        assert wrist_bound(q6, q7, W.table, W.params) == pytest.approx(ref, abs=1e-15)
        if m.lower[5] <= q6 <= m.upper[5] and m.lower[6] <= q7 <= m.upper[6]:
            u, w = (q6 - lo6) / h6 - i, (q7 - lo7) / h7 - k
            T = W.table[i:i + 2, k:k + 2]
            v = np.array([1 - u, u]) @ T @ np.array([1 - w, w]) - slack
            got = interpolate(q6, q7, W.table, W.params)
            assert got[0] == pytest.approx(v, abs=1e-12)
            e = 1e-7        # inside a cell the interpolation is bilinear: its slopes are exact differences
            if e < u < 1 - e and e < w < 1 - e:
                f = [interpolate(q6 + e, q7, W.table, W.params)[0],
                     interpolate(q6, q7 + e, W.table, W.params)[0]]
                assert got[1] == pytest.approx((f[0] - got[0]) / e, rel=1e-4, abs=1e-6)
                assert got[2] == pytest.approx((f[1] - got[0]) / e, rel=1e-4, abs=1e-6)
    assert wrist_term(np.zeros(7), np.zeros((0, 0)), W.params) == np.inf      # no table: no term


def test_the_motion_bounds_hold_and_are_not_loose():
    # rho6 / rho7 bound how far a wrist hull point moves relative to link 5 per radian of q6 / q7
    from scipy.spatial import ConvexHull

    from lit_symplan.geometry.panda_spheres import link_collision_points
    W, m = wrist_table(), panda()
    rho6, rho7 = W.params[4], W.params[5]
    assert (rho6, rho7) == pytest.approx(wrist_rho(W.params[3]), abs=1e-12)
    pts = link_collision_points()
    rng = np.random.default_rng(14)
    Q = rng.uniform(m.lower, m.upper, size=(200, 7))
    Q2 = Q.copy()
    Q2[:, 5:] = np.clip(Q[:, 5:] + rng.normal(scale=0.05, size=(200, 2)), m.lower[5:], m.upper[5:])
    f5 = m.frame("panda_link5")
    worst = 0.0
    for name in ("panda_link7", "panda_hand", "panda_leftfinger", "panda_rightfinger"):
        V = pts[name][ConvexHull(pts[name]).vertices]
        f = m.frame(name)
        x = [np.einsum("bij,vj->bvi", (np.linalg.inv(T[:, f5]) @ T[:, f])[:, :3, :3], V)
             + (np.linalg.inv(T[:, f5]) @ T[:, f])[:, None, :3, 3] for T in (m.fk(Q), m.fk(Q2))]
        move = np.linalg.norm(x[1] - x[0], axis=-1).max(axis=1)                  # in link 5's frame
        bound = rho6 * np.abs(Q2[:, 5] - Q[:, 5]) + rho7 * np.abs(Q2[:, 6] - Q[:, 6])
        assert np.all(move <= bound)
        worst = max(worst, float((move / bound).max()))
    assert worst > 0.7


def test_a_table_built_for_another_robot_is_refused(tmp_path):
    with np.load(TABLE_FILE) as d:
        table, meta = d["table"], json.loads(str(d["meta"]))
    for key, bad in (("urdf_sha256", "0" * 64), ("finger_opening", 0.02), ("meshes_sha256", "1" * 64)):
        path = str(tmp_path / f"{key}.npz")
        np.savez_compressed(path, table=table, meta=np.array(json.dumps({**meta, key: bad})))
        with pytest.raises(ValueError, match=f"built for {key}.*rebuild") as e:
            wrist_table(path)
        assert "\n" not in str(e.value)
    path = str(tmp_path / "grid.npz")
    np.savez_compressed(path, table=table[:-1], meta=np.array(json.dumps(meta)))
    with pytest.raises(ValueError, match="not this robot's"):
        wrist_table(path)
    with pytest.raises(ValueError, match="no wrist table"):
        wrist_table(str(tmp_path / "none.npz"))


def test_the_table_is_lipschitz_on_its_grid_so_the_bound_is_everywhere():
    # the motion bound of the dense, continuous and certificate checks needs the bound Lipschitz
    # across cells too: the table's neighbours differ by at most rho h, and the bound is continuous
    # across a grid line. Control: lipschitz_floor makes a noisy table so, from below, and only there
    W = wrist_table()
    a, b = W.params[4] * W.params[2], W.params[5] * W.params[3]
    t = W.table
    assert np.abs(np.diff(t, axis=0)).max() <= a and np.abs(np.diff(t, axis=1)).max() <= b
    assert W.meta["lipschitz_lowered_max"] < 1e-4                  # microns: rho6, rho7 are right
    rng = np.random.default_rng(15)
    i, k = rng.integers(1, t.shape[0] - 1, 200), rng.integers(1, t.shape[1] - 1, 200)
    q6 = W.params[0] + i * W.params[2]
    q7 = W.params[1] + (k + rng.random(200)) * W.params[3]
    for x, y in zip(q6, q7):
        lo, hi = wrist_bound(x - 1e-12, y, t, W.params), wrist_bound(x + 1e-12, y, t, W.params)
        assert abs(hi - lo) <= 1e-9
    D = np.cumsum(rng.normal(scale=2 * a, size=(30, 40)), axis=0)
    F = lipschitz_floor(D, a, b)
    assert np.all(F <= D) and np.abs(np.diff(D, axis=0)).max() > a
    assert np.abs(np.diff(F, axis=0)).max() <= a + 1e-15 and np.abs(np.diff(F, axis=1)).max() <= b + 1e-15
    assert np.allclose(lipschitz_floor(F, a, b), F, rtol=0, atol=1e-15)
    assert np.array_equal(lipschitz_floor(t, a, b), t)              # the shipped table is its own floor


def test_the_interpolation_slope_is_zero_where_the_value_is_held_beyond_the_table():
    """Outside the joint limits the value is the edge's, constant, so its slope must be 0 (finite
    differences agree); inside, the slope is the finite difference (the control that the check can fail)."""
    w, m = wrist_table(), panda()
    q7 = 0.5 * (m.lower[6] + m.upper[6]) + 0.003
    for q6, zero in ((m.upper[5] + 0.2, True), (m.lower[5] - 0.2, True), (1.0 + 0.0031, False)):
        _, d6, _ = interpolate(q6, q7, w.table, w.params)
        up = interpolate(q6 + 1e-6, q7, w.table, w.params)
        down = interpolate(q6 - 1e-6, q7, w.table, w.params)
        fd = (up[0] - down[0]) / 2e-6
        assert abs(d6 - fd) < 1e-6
        assert (d6 == 0.0) == zero
