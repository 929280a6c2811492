"""The rigid body through the one CLI: generate, and evaluate --domain rigid through the one
protocol (tiny inputs; one-line errors)."""
import json

from lit_symplan.cli.main import main as cli
from lit_symplan.eval.results import load_benchmark_results, recheck


def test_evaluate_geodesic_writes_recheckable_results(tmp_path, capsys):
    out = tmp_path / "geo"
    assert cli(["evaluate", "--domain", "rigid", "--planner", "geodesic", "--envs", "250", "--pairs", "3",
                "--out", str(out), "--no-progress", "--no-floors"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["queries"] == 3 and m["state_space"] == "se3" and m["cell"] == "geodesic"
    d = load_benchmark_results(out)
    assert d["samples"].shape == (3, 1, 64, 7) and d["start"].shape == (3, 7) and d["state_space"] == "se3"
    assert "samples_pose" not in d and recheck(d)["ok"]
    assert cli(["evaluate", "--recheck", str(out / "results.npz")]) == 0
    assert cli(["evaluate", "--domain", "rigid", "--planner", "geodesic", "--envs", "9-3"]) == 2
    assert "error" in capsys.readouterr().err
    assert cli(["evaluate", "--domain", "rigid", "--planner", "chomp", "--envs", "250"]) == 2
    assert "unknown planner 'chomp' for SE3Poses()" in capsys.readouterr().err


RIGID = "planner: {class_path: lit_symplan.planners.rigid_expert.RigidExpert, init_args: {refine_iters: 1}}\n"


def test_generate_rejects_bad_configs(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("space: se3\nsplits: {train: '250-251'}\npairs_per_env: 1\nruns_per_pair: 1\n" + RIGID)
    assert cli(["generate", "--config", str(bad)]) == 2
    bad.write_text("space: se3\nsplits: {train: '0'}\npairs_per_env: 1\nruns_per_pair: 1\nbogus: 3\n" + RIGID)
    assert cli(["generate", "--config", str(bad)]) == 2
    bad.write_text("space: mars\nsplits: {train: '0'}\n" + RIGID)
    assert cli(["generate", "--config", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "held-out" in err and "bogus" in err and "unknown state space 'mars'" in err


def test_generate_tiny(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("space: se3\nsplits: {train: '5'}\npairs_per_env: 1\nruns_per_pair: 1\nworkers: 1\n"
                   + RIGID)
    assert cli(["generate", "--config", str(cfg), "--out", str(tmp_path / "d"), "--no-progress"]) == 0
    man = json.loads((tmp_path / "d" / "manifest.json").read_text())
    assert man["splits"]["train"] == [5] and (tmp_path / "d" / "env_0005.npz").is_file()
    # the one DataModule reads it, checking the shard against the manifest's sha256
    from lit_symplan.data import ExpertDataModule
    dm = ExpertDataModule(str(tmp_path / "d"), train_envs=1, val_envs=[], batch_size=2)
    dm.setup()
    assert dm.space_name == "se3" and dm.sha256 == {5: man["envs"]["5"]["sha256"]}
