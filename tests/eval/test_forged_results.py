"""compare, compare --seeds and report run the checks evaluate --recheck runs on every input (one
implementation, ``results.require_consistent``), so a forged file is refused wherever it goes:
cleared solved flags (with metrics.json rewritten to match), a cherry-picked query set (the best
query copied over every row, one query of four kept), a sample copied from another query, a rigid
sample off the unit quaternions; --seeds refuses one run given twice; compare checks every input
and every pair before it prints anything."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from run_fakes import fake_run

from lit_symplan.cli.main import main as cli
from lit_symplan.data.manifest import sha256_file
from lit_symplan.eval.metrics import summarize
from lit_symplan.eval.results import load_results


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    """The straight line on 2 held-out environments x 2 pairs (4 queries): the problems forged on."""
    out = tmp_path_factory.mktemp("forge") / "straight"
    assert cli(["evaluate", "--planner", "straight", "--out", str(out), "--envs", "250-251", "--pairs", "2",
                "--no-progress", "--no-floors"]) == 0
    return out


@pytest.fixture(scope="module")
def learned(base, tmp_path_factory):
    return Path(fake_run(base, tmp_path_factory.mktemp("learned") / "w", "world", 50.0, samples=4))


def _forge(src: Path, dst: Path, edit, metrics_too: bool = True) -> Path:
    """dst: src's run with its results edited by ``edit(d)``, written raw (no validation), and
    metrics.json rewritten to match the forged file (numbers and sha256)."""
    d = load_results(src)
    edit(d)
    dst.mkdir(parents=True)
    prov = d.pop("provenance")
    np.savez_compressed(dst / "results.npz", **{k: np.asarray(v) for k, v in d.items()},
                        provenance=np.array(json.dumps(prov, sort_keys=True)))
    m = json.loads((src / "metrics.json").read_text())
    if metrics_too:
        d["provenance"] = prov
        m.update(summarize(d), results_sha256=sha256_file(dst / "results.npz"))
    (dst / "metrics.json").write_text(json.dumps(m))
    return dst


ROWS = ("query_env", "pair_index", "start", "goal", "samples", "free", "clearance", "solved", "seconds")


def _clear_solved(d):
    d["solved"] = d["solved"].copy()
    d["solved"][0] = False
    d["free"] = d["solved"] & (d["clearance"] >= 0)


def _best_over_every_row(d):
    best = int(np.argmax(d["free"].mean(1)))
    for k in ROWS:
        d[k] = np.repeat(d[k][best:best + 1], len(d[k]), 0)


def _best_samples_over_every_row(d):
    best = int(np.argmax(d["free"].mean(1)))
    for k in ("samples", "free", "clearance", "solved"):
        d[k] = np.repeat(d[k][best:best + 1], len(d[k]), 0)


def _keep(row):
    def edit(d):
        for k in ROWS:
            d[k] = d[k][row:row + 1]
        d["provenance"]["protocol"]["queries"] = 1
        d["provenance"]["protocol"]["full"] = False
    return edit


def _drop_env(d):      # one query of four kept, the provenance edited to say so; its env list too
    _keep(0)(d)
    for k in ("env_index", "sphere_centers", "sphere_radii", "box_centers", "box_half_extents",
              "box_rotations", "sphere_count", "box_count"):
        d[k] = d[k][:1]
    d["provenance"]["protocol"].update(environments=1, envs="250")


FORGERIES = {"solved flags cleared": (_clear_solved, "unsolved flags the file cannot back"),
             "best query over every row": (_best_over_every_row, "stored more than once"),
             "best samples over every row": (_best_samples_over_every_row, "belongs to another query"),
             "one query of four kept (pair 1)": (_keep(1), "holds pairs 1, not 0-0"),
             "one query of four kept (pair 0)": (_keep(0), "environment 251 holds pairs none"),
             "one query of four kept, envs edited": (_drop_env, "1 pairs per environment stored, its "
                                                                "provenance states 2")}


@pytest.mark.parametrize("forgery", list(FORGERIES))
def test_recheck_compare_and_report_refuse_a_forged_file(learned, base, tmp_path, capsys, forgery):
    edit, why = FORGERIES[forgery]
    bad = _forge(learned, tmp_path / "bad", edit)
    code = cli(["evaluate", "--recheck", str(bad / "results.npz")])
    out = capsys.readouterr()
    assert code in (1, 2) and why in out.out + out.err
    assert cli(["compare", str(bad), str(learned), "--boot", "20"]) == 2
    err = capsys.readouterr()
    assert why in err.err and err.out == "" and len(err.err.strip().splitlines()) == 1
    assert cli(["report", str(bad), "--out", str(tmp_path / "rep")]) == 2
    assert why in capsys.readouterr().err
    # control: the untouched run passes all three
    assert cli(["evaluate", "--recheck", str(learned / "results.npz")]) == 0
    assert cli(["compare", str(learned), str(base), "--boot", "20"]) == 0
    assert cli(["report", str(learned), "--out", str(tmp_path / "rep")]) == 0


def test_a_rigid_sample_off_the_unit_quaternions_is_refused(tmp_path, capsys):
    out = tmp_path / "geo"
    assert cli(["evaluate", "--domain", "rigid", "--planner", "geodesic", "--out", str(out), "--envs", "250",
                "--pairs", "1", "--no-progress", "--no-floors"]) == 0
    capsys.readouterr()

    def scale(d):
        d["samples"] = d["samples"].copy()
        d["samples"][0, 0, 5, 3:] *= 3.0
    bad = _forge(out, tmp_path / "bad", scale)
    for cmd in (["evaluate", "--recheck", str(bad / "results.npz")],
                ["report", str(bad), "--out", str(tmp_path / "r")],
                ["export-ompl", str(bad), "--out", str(tmp_path / "db.sqlite")]):
        assert cli(cmd) == 2, cmd
        assert "off the se3 manifold" in capsys.readouterr().err
    assert cli(["evaluate", "--recheck", str(out / "results.npz")]) == 0        # control


def test_seeds_must_be_different_runs(base, learned, tmp_path, capsys):
    a, b = learned, Path(fake_run(base, tmp_path / "b", "world", 50.0, samples=4, seed=1))
    twin = Path(fake_run(base, tmp_path / "twin", "world", 50.0, samples=4, seed=0))   # a's checkpoint
    assert cli(["compare", "--seeds", str(a), str(twin)]) == 2
    err = capsys.readouterr()
    assert "same checkpoint" in err.err and err.out == ""
    assert cli(["compare", str(a), str(b), str(twin)]) == 2                  # auto-grouped as seeds
    assert "same checkpoint" in capsys.readouterr().err
    assert cli(["compare", "--seeds", str(a), str(b)]) == 0                  # control
    assert "2 seeds of one configuration" in capsys.readouterr().out


def test_compare_checks_every_pair_before_it_prints(base, learned, tmp_path, capsys):
    other = tmp_path / "other"
    assert cli(["evaluate", "--planner", "straight", "--out", str(other), "--envs", "252-253", "--pairs", "2",
                "--no-progress", "--no-floors"]) == 0
    capsys.readouterr()
    world = fake_run(base, tmp_path / "w2", "reduced", 25.0, samples=4)
    assert cli(["compare", str(learned), world, str(other), "--boot", "20"]) == 2
    err = capsys.readouterr()
    assert err.out == "" and len(err.err.strip().splitlines()) == 1


def test_evaluate_pairs_is_capped(capsys):
    from lit_symplan.constants import MAX_PAIRS
    assert cli(["evaluate", "--planner", "straight", "--pairs", str(MAX_PAIRS + 1), "--no-progress"]) == 2
    assert "MAX_PAIRS" in capsys.readouterr().err


def test_from_checkpoint_of_a_directory_says_so(tmp_path):
    from lit_symplan import Planner
    (tmp_path / "run").mkdir()
    with pytest.raises(ValueError, match="is a directory, not a checkpoint file"):
        Planner.from_checkpoint(tmp_path / "run")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        Planner.from_checkpoint(tmp_path / "nope.ckpt")
