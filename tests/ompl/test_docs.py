"""docs/ompl.md's code runs: the SimpleSetup example solves, and the reproduction of the
wheel's ownership bug still crashes (when it stops crashing, the docs' upstream section is due
for an update), while reading the start through the planner's input states does not."""
import re
import subprocess
import sys
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[2] / "docs" / "ompl.md"


def blocks() -> list[str]:
    import textwrap
    return [textwrap.dedent(b) for b in re.findall(r"```python\n(.*?)```", DOC.read_text(), re.S)]


def run(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600,
                          cwd=DOC.parents[1])


@pytest.mark.slow
def test_the_simple_setup_example_solves():
    out = run(blocks()[0])
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().splitlines()[-1].startswith("Exact solution")


def test_the_reproduction_crashes_and_the_workaround_does_not():
    repro = blocks()[1]
    assert "getStartState(0)" in repro
    crashed = run(repro)
    assert crashed.returncode != 0
    fixed = repro.replace("s, g = pdef.getStartState(0), pdef.getGoal().getState()",
                          "pis = self.getPlannerInputStates(); pis.restart(); "
                          "s, g = pis.nextStart(), pis.nextGoal()")
    assert fixed != repro
    ok = run(fixed)
    assert ok.returncode == 0, ok.stderr[-2000:]
