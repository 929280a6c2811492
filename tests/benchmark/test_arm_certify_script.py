"""benchmarks/arm_certify.py: its resolution rule, and a problem with a free straight line reported
connected (the negative control: a solvable problem is never certified)."""
import json
import runpy
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pytorch_kinematics")
pytest.importorskip("pybullet_data")

from lit_symplan.geometry.panda import panda  # noqa: E402
from lit_symplan.geometry.panda_spheres import panda_spheres  # noqa: E402

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "arm_certify.py"


def test_cells_bound_each_joints_half_step_and_a_solvable_problem_is_connected(capsys):
    mod = runpy.run_path(str(SCRIPT))
    n = mod["cells_for"](0.04)
    m = panda()
    assert np.all((m.upper - m.lower) / n / 2 * panda_spheres().reach.max(0) <= 0.02 + 1e-12)
    assert np.all((m.upper - m.lower) / (n - 1) / 2 * panda_spheres().reach.max(0) > 0.02)   # the fewest
    mod["main"](["250/1", "--eps", "0.04"])             # 250/1: its straight joint-space line is free
    rec = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert rec["status"] == "connected" and rec["problem"] == "250/1" and rec["route"] >= 2
    with pytest.raises(SystemExit, match="not env/pair"):
        mod["main"](["250-1"])
