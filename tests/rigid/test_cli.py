"""The rigid body through the one CLI: generate, evaluate --domain rigid, the table (tiny inputs;
one-line errors)."""
import json

import numpy as np

from lit_symplan.cli.main import main as cli
from lit_symplan.eval import rigid as evaluate
from lit_symplan.eval import rigid_table as table


def test_evaluate_geodesic_writes_recheckable_results(tmp_path, capsys):
    out = tmp_path / "geo"
    assert cli(["evaluate", "--domain", "rigid", "--planner", "geodesic", "--envs", "250", "--pairs", "3",
                "--out", str(out), "--no-progress"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["queries"] == 3 and m["paper"]["floor"] == 4.8
    with np.load(out / "results.npz") as z:
        d = {k: z[k] for k in z.files}
    assert d["samples_pose"].shape == (3, 1, 64, 7) and d["samples"].shape == (3, 1, 64, 3)
    np.testing.assert_array_equal(evaluate.recheck(d), d["free"])
    assert cli(["evaluate", "--domain", "rigid", "--planner", "geodesic", "--envs", "9-3"]) == 2
    assert "error" in capsys.readouterr().err
    assert cli(["evaluate", "--domain", "rigid", "--planner", "geodesic", "--clutter", "5"]) == 2
    assert "for the point mass" in capsys.readouterr().err


def test_table_formats_rows(tmp_path):
    for name, free in (("f", 9.8), ("w", 3.0), ("r", 6.0)):
        (tmp_path / name).mkdir()
        (tmp_path / name / "metrics.json").write_text(json.dumps({"free": free, "best_of_k": 2 * free}))
    text = table.rows(*(json.loads((tmp_path / n / "metrics.json").read_text()) for n in "fwr"), "20 ep.")
    assert "| ours, 20 ep. | 3.00 | 6.00 | +3.00 | 2.00x | 9.8 |" in text
    assert "| paper, 20 ep. | 2.8 | 6.2 | +3.4 |" in text
    assert table.main(["--floor", str(tmp_path / "missing"), "--world", "x", "--reduced", "y"]) == 2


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
