"""Without the 'arm' extra the package imports, the other spaces work (an arm data config parses), and
the arm says what is missing when it is used."""
import subprocess
import sys

CODE = """
import sys
sys.modules['pytorch_kinematics'] = None     # as if the extra were not installed
sys.modules['pybullet'] = None
sys.modules['pybullet_data'] = None
import lit_symplan, lit_symplan.geometry.spaces as s, lit_symplan.planners, lit_symplan.eval.protocol
from lit_symplan.benchmark.streams import heldout_problems_for
from lit_symplan.data.config import GenerateConfig
arm = s.space_named('panda')
assert s.space_named('r3').dim == 3
expert = {'class_path': 'lit_symplan.planners.arm_expert.ArmExpert'}
cfg = GenerateConfig.from_dict({'space': 'panda', 'splits': {'train': [0]}, 'planner': expert})
assert cfg.expert_data.name == 'panda' and cfg.scene['n_spheres'] == 35    # the arm's data, not yet used
for use in (lambda: heldout_problems_for(arm, [250], 1, 0), cfg.config_hash):
    try:
        use()
        raise AssertionError("the arm ran without its extra")
    except ImportError as e:
        assert "arm" in str(e), e
print("ok")
"""


def test_package_imports_without_the_arm_extra():
    r = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.strip().endswith("ok")
