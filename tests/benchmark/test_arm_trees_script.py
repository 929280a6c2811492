"""benchmarks/arm_trees.py: the tree diagnostic counts both of RRT-Connect's trees, each rooted at its end."""
import runpy
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pytorch_kinematics")
pytest.importorskip("pybullet_data")

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "arm_trees.py"


def test_both_trees_are_counted_and_rooted_at_their_ends(capsys):
    from lit_symplan.benchmark.streams import heldout_problems_for, scene_for
    from lit_symplan.geometry.spaces import space_named
    from lit_symplan.planners.arm_expert import ArmExpert
    mod = runpy.run_path(str(SCRIPT))
    arm = space_named("panda")
    p = heldout_problems_for(arm, [250], 2, 0)[1]
    ctx = ArmExpert().context(scene_for(arm, 250), 1e-3)
    r = mod["tree_sizes"](ctx, p.start, p.goal, 20_000, 7)
    assert r["solved"] and set(r["trees"]) == {1, 2}
    for t in r["trees"].values():
        assert t["vertices"] >= 1 and 0.0 <= t["median_distance"] <= t["max_distance"]
        assert t["min_distance"] < 1e-9                   # its root (start for tree 1, goal for 2) is in it
    again = mod["tree_sizes"](ctx, p.start, p.goal, 20_000, 7)
    assert again == r                                                   # seeded: the same trees
    mod["main"](["250/1", "--iterations", "2000"])
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 2 and out[0].startswith("250/1 ") and "start tree" in out[0] and "goal tree" in out[1]
    with pytest.raises(SystemExit, match="not env/pair"):
        mod["main"](["250-1"])
    assert np.isfinite(r["trees"][1]["max_distance"])
