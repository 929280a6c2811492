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


def _no_core_dump() -> None:
    import resource
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))


def run(code: str, cwd=DOC.parents[1]) -> subprocess.CompletedProcess:
    """``python -c code`` in cwd (the repository: the example names a shipped checkpoint by its
    path), no core file left behind by a crash."""
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600,
                          cwd=cwd, preexec_fn=_no_core_dump)


@pytest.mark.slow
def test_the_simple_setup_example_solves():
    out = run(blocks()[0])
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().splitlines()[-1].startswith("Exact solution")


def test_the_reproduction_crashes_and_the_workaround_does_not(tmp_path):
    repro = blocks()[1]
    assert "getStartState(0)" in repro
    crashed = run(repro, tmp_path)
    assert crashed.returncode != 0
    fixed = repro.replace("s, g = pdef.getStartState(0), pdef.getGoal().getState()",
                          "pis = self.getPlannerInputStates(); pis.restart(); "
                          "s, g = pis.nextStart(), pis.nextGoal()")
    assert fixed != repro
    ok = run(fixed, tmp_path)
    assert ok.returncode == 0, ok.stderr[-2000:]
