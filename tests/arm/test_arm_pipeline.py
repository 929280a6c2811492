"""The Panda through the one pipeline: the tiny preset generated and verified (arm shards, the
tabletop scenes), the shards' refusals (another space, a state outside the joint limits), one fit
step per arm cell on them, and evaluate on the checkpoint, straight interpolation and the expert
(--domain arm), each result rechecked from its file."""
import pytest

pytest.importorskip("pytorch_kinematics")
pytest.importorskip("pybullet_data")

import json  # noqa: E402
import shutil  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from lit_symplan import Planner  # noqa: E402
from lit_symplan.benchmark import make_scene, tabletop  # noqa: E402
from lit_symplan.cli.main import main as cli  # noqa: E402
from lit_symplan.data import ExpertDataModule  # noqa: E402
from lit_symplan.data import expert_data as expert_data_module  # noqa: E402
from lit_symplan.data.config import GenerateConfig, load_config  # noqa: E402
from lit_symplan.data.expert_data import ArmData, PoseData, expert_data  # noqa: E402
from lit_symplan.data.expert_runs import filter_runs  # noqa: E402
from lit_symplan.data.shards import load_shard, save_shard, shard_scene  # noqa: E402
from lit_symplan.data.verify import verify_dataset  # noqa: E402
from lit_symplan.geometry.panda import panda  # noqa: E402
from lit_symplan.geometry.panda_spheres import SPHERES_PER_LINK  # noqa: E402
from lit_symplan.geometry.scene import SCENE_KEYS  # noqa: E402
from lit_symplan.geometry.spaces import ArmJoints  # noqa: E402
from lit_symplan.geometry.wrist_table import wrist_table  # noqa: E402
from lit_symplan.planners.base import PlanResult  # noqa: E402

PRESET = "configs/data/arm_tiny.yaml"
CELLS = "configs/cells/arm"
QUIET = ["--trainer.enable_progress_bar", "false", "--trainer.logger", "false"]
EVAL = ["--envs", "250", "--pairs", "2", "--no-progress"]
ARM = ArmData()
ARM_SPHERES, ARM_BOXES = tabletop.ARM_SPHERES, tabletop.ARM_BOXES
GENERATOR_VERSION = tabletop.GENERATOR_VERSION


@pytest.fixture(scope="module")
def arm_data(arm_tiny_shared, tmp_path_factory):
    """``generate --config configs/data/arm_tiny.yaml`` (3 envs x 3 pairs x 1 run, one worker), generated
    once a session (conftest.py); this module's copy, which its fits write their caches into."""
    out = tmp_path_factory.mktemp("arm_tiny")
    shutil.copytree(arm_tiny_shared, out, dirs_exist_ok=True)
    return out


@pytest.fixture(scope="module")
def checkpoints(arm_data, tmp_path_factory):
    """One optimizer step of each arm cell on the tiny shards -> {cell: last.ckpt}."""
    out = {}
    for cell in ("world", "base_yaw", "base_yaw_local"):
        root = tmp_path_factory.mktemp(f"fit_{cell}")
        args = ["fit", "--config", f"{CELLS}/{cell}.yaml", "--config", f"{CELLS}/scale_tiny.yaml",
                "--data.root", str(arm_data), "--trainer.max_steps", "1",
                "--trainer.default_root_dir", str(root), *QUIET]
        assert cli(args) == 0
        out[cell] = sorted(root.rglob("last.ckpt"))[0]
    return out


def _shard_with(path, d, **changes):
    """Rewrite a loaded shard at path with some keys changed."""
    d = {**d, **changes}
    keys = {k: v for k, v in d.items() if k not in SCENE_KEYS + ("start", "goal", "paths", "env_index")
            and k not in ("sphere_count", "box_count")}
    save_shard(path, shard_scene(d), d["start"], d["goal"], d["paths"], int(d["env_index"]), **keys)


def test_the_tiny_preset_generates_arm_shards_that_verify(arm_data, capsys):
    cfg = load_config(PRESET)
    assert cfg.space == "panda" and cfg.scene == {"n_spheres": ARM_SPHERES, "n_boxes": ARM_BOXES, "seed": 0,
                                                  "size_scale": 1.0}
    man = json.loads((arm_data / "manifest.json").read_text())
    assert man["complete"] and man["state_space"] == "panda" and man["generator_version"] == GENERATOR_VERSION
    assert set(man["envs"]) == {"0", "1", "2"} and "make_tabletop_scene" in man["seeds"]["scene"]
    d = load_shard(arm_data / "env_0001.npz")
    R = 2 * (3 - len(d["dropped_pairs"]))
    assert str(d["state_space"]) == "panda" and d["paths"].shape == (R, 1, 64, 7)
    assert d["start"].shape == d["goal"].shape == (R, 7)
    ref = tabletop.make_tabletop_scene(1)                                # the arm's scene, table included
    assert all(np.array_equal(getattr(ref, k), d[k]) for k in SCENE_KEYS)
    s, g, x = ARM.states(d, "env_0001.npz")
    assert np.array_equal(x[:, :, 0], s[:, None]) and np.array_equal(x[:, :, -1], g[:, None])
    np.testing.assert_array_equal(x[1, 0], x[0, 0][::-1])        # row 2k+1: row 2k reversed
    rep = verify_dataset(arm_data)
    assert rep.ok and rep.paths_checked == sum(e["paths_stored"] for e in man["envs"].values()), rep.table()
    assert rep.min_clearance >= 0
    assert cli(["generate", "--verify", str(arm_data), "--no-progress"]) == 0
    assert capsys.readouterr().out.rstrip().endswith("OK")


def test_the_datamodule_reads_joint_paths(arm_data):
    dm = ExpertDataModule(str(arm_data), train_envs=2, val_envs=[2], batch_size=4)
    dm.setup()
    b = next(iter(dm.train_dataloader()))
    assert dm.space_name == "panda" and b["paths"].shape == (4, 64, 7) and b["paths"].dtype == torch.float32
    assert torch.equal(b["start"], b["paths"][:, 0]) and torch.equal(b["goal"], b["paths"][:, -1])
    assert int(b["scene"].box_count[0]) == ARM_BOXES + 1                   # the table is box 0


def test_a_shard_of_another_space_is_refused_in_one_line(arm_data, tmp_path):
    scene = make_scene(0)
    s, g = np.zeros((1, 3)), np.full((1, 3), 0.5)
    line = s[:, None, None] + np.linspace(0, 1, 64)[None, None, :, None] * (g - s)[:, None, None]
    point = tmp_path / "env_0000.npz"
    save_shard(point, scene, s, g, line, 0)
    with pytest.raises(ValueError, match="not a Panda joint shard: it holds point-mass") as e:
        ARM.states(load_shard(point), point)
    assert "\n" not in str(e.value) and str(point) in str(e.value)
    pose = tmp_path / "env_0001.npz"
    save_shard(pose, scene, s, g, line, 1, state_space=np.asarray("se3"))
    with pytest.raises(ValueError, match="not a Panda joint shard: it holds 'se3' states") as e:
        ARM.states(load_shard(pose), pose)
    assert "\n" not in str(e.value)
    arm = load_shard(arm_data / "env_0000.npz")                  # and the other way round
    with pytest.raises(ValueError, match="is not a pose shard"):
        PoseData().states(arm, "arm")


def test_a_state_outside_the_joint_limits_is_refused(arm_data, tmp_path):
    m = panda()
    d = load_shard(arm_data / "env_0000.npz")
    x = d["paths"][0, 0].copy()
    assert ARM.check_states(x)
    out = x.copy()
    out[20, 3] = m.upper[3] + 0.05                               # joint 4 past its upper limit
    assert not ARM.check_states(out)
    assert ARM.clearance(np.stack([x, out]), shard_scene(d)).tolist()[1] < 0    # the dense check agrees
    kept, fails = filter_runs([PlanResult(out, True, "")], x[0], x[-1], ARM, shard_scene(d))
    assert kept == [] and fails == {"bad_output": 1}
    bad = tmp_path / "env_0000.npz"
    paths = d["paths"].copy()
    paths[0, 0] = out
    _shard_with(bad, d, paths=paths)
    with pytest.raises(ValueError, match=r"paths: joint 4 = .* is outside its limits") as e:
        ARM.states(load_shard(bad), bad)
    assert "\n" not in str(e.value) and str(bad) in str(e.value)


def test_the_config_takes_the_tabletop_layout_and_refuses_one_it_cannot_build():
    raw = {"space": "panda", "splits": {"train": [0]}, "planner": "straight"}
    cfg = GenerateConfig.from_dict(raw)
    assert cfg.scene["n_spheres"] == ARM_SPHERES and cfg.scene["n_boxes"] == ARM_BOXES
    assert GenerateConfig.from_dict({**raw, "scene": {"n_spheres": 10}}).scene["n_boxes"] == ARM_BOXES
    with pytest.raises(ValueError, match="more than the Panda's tabletop can place") as e:
        GenerateConfig.from_dict({**raw, "scene": {"size_scale": 6.0}}, source="config c.yaml")
    assert "\n" not in str(e.value) and str(e.value).startswith("config c.yaml:")
    # the point mass keeps its own layout
    assert GenerateConfig.from_dict({**raw, "space": "r3"}).scene["n_spheres"] == 20


def test_the_arm_code_enters_the_config_hash(monkeypatch):
    cfg = load_config(PRESET)
    fp = ARM.fingerprint()["panda"]
    assert fp["spheres"] == sum(SPHERES_PER_LINK.values()) and len(fp["sphere_cover"]) == 16
    assert fp["scenes"] == GENERATOR_VERSION and fp["wrist_table"] == wrist_table().sha256[:16]
    h = cfg.config_hash()
    for key in ("sphere_cover", "wrist_table"):
        monkeypatch.setattr(expert_data_module, "_arm_fingerprint", lambda key=key: {**fp, key: "0" * 16})
        assert cfg.config_hash() != h
    assert isinstance(expert_data("panda"), ArmData)


@pytest.mark.parametrize("cell,frame", [("world", "JointWorld"), ("base_yaw", "BaseYaw"),
                                        ("base_yaw_local", "BaseYaw")])
def test_one_fit_step_per_arm_cell(checkpoints, cell, frame):
    p = Planner.from_checkpoint(checkpoints[cell])
    assert p.name == f"arm_{cell}" and p.space == ArmJoints() and type(p.field.frame).__name__ == frame
    net = p.field.network
    assert (net.cond_dim, net.state_features, net.velocity_dim) == (14, 7, 7)
    assert net.local_geometry == cell.endswith("_local")
    # 7 angles + the index, and with local geometry [d, grad d] at the 37 moving spheres
    assert net.inp.in_channels == 8 + (4 * 37 if net.local_geometry else 0)


def test_evaluate_an_arm_checkpoint_and_the_classical_planners(checkpoints, tmp_path, capsys):
    runs = {"learned": ["--ckpt", str(checkpoints["base_yaw"]), "--samples", "2", "--steps", "2"],
            "straight": ["--domain", "arm", "--planner", "straight"],
            "expert": ["--domain", "arm", "--planner", "expert", "--max-iterations", "20000"],
            "hybrid": ["--planner", "hybrid", "--ckpt", str(checkpoints["base_yaw_local"]),
                       "--hybrid-samples", "2", "--steps", "2"]}
    for name, args in runs.items():
        out = tmp_path / name
        assert cli(["evaluate", *args, *EVAL, "--out", str(out)]) == 0, name
        m = json.loads((out / "metrics.json").read_text())
        assert m["state_space"] == "panda" and m["queries"] == 2, name
        assert m["samples_per_query"] == (2 if name == "learned" else 1)
        assert set(m["floors"]) == {"straight", "prior"} and np.isfinite(m["shape"]["length_ratio"])
        assert cli(["evaluate", "--recheck", str(out / "results.npz")]) == 0, name
        assert "0 free flags differ" in capsys.readouterr().out
    assert json.loads((tmp_path / "expert" / "metrics.json").read_text())["free"] == 100.0
    # the hybrid of an untrained sampler: its samples collide, the joint-space expert solves both
    h = json.loads((tmp_path / "hybrid" / "metrics.json").read_text())
    assert h["free"] == 100.0 and h["stages"]["queries"] == 2
    assert h["config"]["hybrid"]["fallback"] == "arm_expert" and h["config"]["hybrid"]["repair_from"] == 3
    # negative control: the checkpoint's space is not the one --domain names
    assert cli(["evaluate", "--ckpt", str(checkpoints["world"]), "--domain", "rigid", *EVAL,
                "--out", str(tmp_path / "x")]) == 2
    assert "checkpoint" in capsys.readouterr().err
