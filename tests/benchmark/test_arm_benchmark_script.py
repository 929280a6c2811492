"""benchmarks/arm_benchmark.py's resume rule: a log may be resumed under a restart policy that extends
its own (its solved problems end the same; its failures are planned again), never under another."""
import runpy
from pathlib import Path

import pytest

pytest.importorskip("pytorch_kinematics")
pytest.importorskip("pybullet_data")

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "arm_benchmark.py"
OLD = {"problems_hash": "ab", "max_iterations": 30000, "timeout": 600.0}       # a log from before the policy
ESC = [["BKPIECE1", 10000, 0.3], ["BITstar", 30000, None]]


def head(**kw):
    return {**OLD, "attempts": 1, "escalation": ESC, **kw}


def test_a_log_resumes_under_a_policy_that_begins_with_its_own():
    mod = runpy.run_path(str(SCRIPT))
    compatible, policy = mod["compatible"], mod["policy"]
    assert policy(OLD) == [["RRTConnect", 30000]]                     # no policy said: one attempt
    assert compatible(OLD, head()) and compatible(head(), head())
    assert compatible(head(escalation=[]), head()) and compatible(head(escalation=ESC[:1]), head())
    assert not compatible(head(), head(escalation=[]))       # fewer steps: its solutions may not repeat
    assert not compatible(head(attempts=2), head())                   # a second RRT-Connect is not BKPIECE1
    assert not compatible(head(escalation=ESC[::-1]), head())
    assert not compatible({**OLD, "max_iterations": 20000}, head())
    assert not compatible({**OLD, "problems_hash": "cd"}, head())
