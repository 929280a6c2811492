"""The tiny arm preset, generated once per test session for every test that reads it."""
import shutil

import pytest

from lit_symplan.cli.main import main as cli

ARM_TINY = "configs/data/arm_tiny.yaml"


@pytest.fixture(scope="session")
def arm_tiny_shared(built_once):
    """``generate --config configs/data/arm_tiny.yaml`` (3 envs x 3 pairs x 1 run, one worker), once a
    session: never written to (``fit`` writes its cache under the data root; take ``arm_tiny``)."""
    def build(out):
        pytest.importorskip("pytorch_kinematics")
        pytest.importorskip("pybullet_data")
        args = ["generate", "--config", ARM_TINY, "--out", str(out), "--workers", "1", "--no-progress"]
        assert cli(args) == 0
    return built_once("arm_tiny", build)


@pytest.fixture
def arm_tiny(arm_tiny_shared, tmp_path):
    """A private copy of the generated tiny preset (what ``generate`` wrote, a few small files)."""
    out = tmp_path / "arm_tiny"
    shutil.copytree(arm_tiny_shared, out)
    return out
