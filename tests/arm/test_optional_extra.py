"""Without the 'arm' extra the package imports, the other spaces work, and the arm says what is missing."""
import subprocess
import sys

CODE = """
import sys
sys.modules['pytorch_kinematics'] = None     # as if the extra were not installed
sys.modules['pybullet'] = None
sys.modules['pybullet_data'] = None
import lit_symplan, lit_symplan.geometry.spaces as s, lit_symplan.planners, lit_symplan.eval.protocol
from lit_symplan.benchmark.streams import heldout_problems_for
arm = s.space_named('panda')
assert s.space_named('r3').dim == 3
try:
    heldout_problems_for(arm, [250], 1, 0)
except ImportError as e:
    assert "arm" in str(e), e
    print("ok")
"""


def test_package_imports_without_the_arm_extra():
    r = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.strip().endswith("ok")
