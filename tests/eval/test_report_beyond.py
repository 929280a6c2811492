"""The report's section beyond the paper: every question placed with its intervals when its cells ran,
"not run" (naming the missing cells) when not; few-directions runs answer their own question and no
other table (control: without the data key they would be averaged into the ordinary cell); every
row's interval is ``contrast_bootstrap`` on the same results."""
import pytest
from run_fakes import fake_run

from lit_symplan.cli.main import main as cli
from lit_symplan.eval import provenance
from lit_symplan.eval.orderings import contrast_bootstrap, evaluate_claim, judge
from lit_symplan.eval.provenance import data_variant, variant_words
from lit_symplan.eval.questions import QUESTIONS
from lit_symplan.eval.results import load_results
from lit_symplan.eval.runs import load_run
from lit_symplan.report.beyond import beyond_section
from lit_symplan.report.report import render

FEW = "data/cpu_one_direction"            # a checkpoint older than the data record: the legacy rule
RECORDED_FEW = {"data_directions": 1, "data_config_hash": "c0ffee"}      # what a checkpoint now records
N_BOOT = 300
ROLL_DD = "(reduced_roll_aug - reduced) - (reduced_roll_aug@ordinary - reduced@ordinary)"


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    root = tmp_path_factory.mktemp("beyond")
    assert cli(["evaluate", "--planner", "straight", "--out", str(root / "straight"), "--no-progress",
                "--no-floors"]) == 0
    return root / "straight"


@pytest.fixture(scope="module")
def make(straight, tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    made: dict = {}

    def run(cell, free, seed=0, train_envs=60, data_root=None, **kw):
        key = (cell, free, seed, train_envs, data_root, repr(sorted(kw.items())))
        if key not in made:
            name = f"{cell}_{free}_{seed}_{train_envs}_{'few' if data_root else 'all'}_{len(made)}"
            made[key] = load_run(fake_run(straight, root / name, cell, free, seed=seed, train_envs=train_envs,
                                          data_root=data_root, **kw))
        return made[key]
    return run


def load(m):
    return load_results(f"{m['dir']}/results.npz")


def rows(md: str) -> list[str]:
    return [line for line in md.splitlines() if line.startswith("| ")]


def beyond(md: str) -> str:
    return md.split("## Beyond the paper")[1].split("\n## ")[0]


def row(md: str, contrast: str, where: str = "") -> str:
    want = f"`{contrast}`" + (f", {where}" if where else "") + " |"
    hits = [r for r in rows(md) if want in r]
    assert len(hits) == 1, (contrast, where, hits)
    return hits[0]


def test_every_question_reads_not_run_without_its_cells():
    md = beyond_section([], load)
    for q in QUESTIONS:
        assert f". {q.text}" in md
        for c in q.claims:
            where = ("directions=1 data" if q.data else
                     "per training-environment count" if q.per_train_envs else "")
            assert "| not run (" in row(md, c.contrast, where)
    assert "not run (no run of these cells carries epochs_to_level)" in md


def test_each_question_is_placed_when_its_cells_ran(make):
    ordinary = [make("world", 10.0), make("reduced", 25.0), make("world_equivariant", 31.0),
                make("world_equivariant", 33.0, seed=1, epochs_to_level={"10": 1, "30": 4}),
                make("reduced_so2", 27.0), make("world_local", 40.0), make("reduced_local", 52.0),
                make("world_equivariant_local", 46.0), make("reduced_so2_local", 53.0),
                make("world_local", 30.0, train_envs=20), make("reduced_local", 36.0, train_envs=20)]
    few = [make("reduced", 20.0, data_root=FEW), make("reduced_roll_aug", 24.0, data_root=FEW),
           make("reduced_so2", 23.0, data_root=FEW)]
    md = beyond_section(ordinary + few, load, n_boot=N_BOOT)
    weq = row(md, "world_equivariant - world")
    assert "seed 0: +21.00 [" in weq and "seed 1 (against world seed 0): +23.00 [" in weq
    assert "**+22.00 +/- 1.00** (n=2)" in weq and "world_equivariant seeds 0, 1; world seed 0" in weq
    assert "seed 0: +15.00 [" in row(md, "reduced - world")
    assert "seed 1 (against reduced seed 0): +8.00 [" in row(md, "world_equivariant - reduced")
    assert "seed 0: +2.00 [" in row(md, "reduced_so2 - reduced")
    assert row(md, "world_equivariant - reduced_so2").endswith("| - (no rule: the interval only) |")
    assert "seed 0: +6.00 [" in row(md, "world_equivariant_local - world_local")
    assert "seed 0: +1.00 [" in row(md, "reduced_so2_local - reduced_local")
    assert "seed 0: +12.00 [" in row(md, "reduced_local - world_local")
    # question 4 on the few-directions runs only: 24 - 20 and 23 - 20, never the ordinary reduced 25
    assert "seed 0: +4.00 [" in row(md, "reduced_roll_aug - reduced", "directions=1 data")
    assert "seed 0: +3.00 [" in row(md, "reduced_so2 - reduced", "directions=1 data")
    # ... against the ordinary data: (23 - 20) - (27 - 25), and 20 - 25; no ordinary roll-augmented run
    dd = "(reduced_so2 - reduced) - (reduced_so2@ordinary - reduced@ordinary)"
    assert "seed 0: +1.00 [" in row(md, dd, "directions=1 data")
    assert "seed 0: -5.00 [" in row(md, "reduced - reduced@ordinary", "directions=1 data")
    assert "| not run (reduced_roll_aug@ordinary) |" in row(md, ROLL_DD, "directions=1 data")
    # question 5: one row per training-environment count given
    for n, gap in ((20, "+6.00"), (60, "+12.00")):
        where = f"{n} training envs, 2,000 optimiser steps"
        assert f"seed 0: {gap} [" in row(md, "reduced_local - world_local", where)
    assert "world_equivariant seed 1: 10% at 1, 30% at 4" in md


def test_the_rows_interval_is_contrast_bootstrap_on_the_same_results(make):
    from lit_symplan.eval.bootstrap import N_BOOT as B
    a, b = make("world_equivariant", 33.0, seed=1), make("world", 10.0)
    md = beyond_section([a, b], load)                           # the report's own B (10,000)
    r = contrast_bootstrap([load(a)], [load(b)], n_boot=B)
    lo, hi = r["ci95"]
    assert f"seed 1 (against world seed 0): {r['diff']:+.2f} [{lo:+.2f}, {hi:+.2f}]" in \
        row(md, "world_equivariant - world")
    assert judge("positive", lo, hi) == "holds" and "| yes (> 0) |" in row(md, "world_equivariant - world")


def test_few_directions_runs_are_a_cell_of_their_own(make, monkeypatch):
    """An ordinary and a few-directions reduced model, seed 0 both: the ordinary tables take the
    first alone and name why the second is left out. Control: without the data key the two are
    one cell's seed 0 twice, refused."""
    runs = [make("world", 10.0), make("reduced", 25.0), make("reduced", 20.0, data_root=FEW),
            make("reduced_roll_aug", 24.0, data_root=FEW)]
    md = render(runs)
    two = md.split("## Table two-by-two")[1].split("\n## ")[0]
    assert "| (s,g) reduction | 25.00 | 51.10 |" in two
    assert "trained on the directions=1 data" in two
    assert "**trained on the directions=1 data**" in md                # the list of runs says so
    assert "seed 0: +4.00 [" in row(beyond(md), "reduced_roll_aug - reduced", "directions=1 data")
    monkeypatch.setattr(provenance, "LEGACY_DATA_DIRS", {})
    with pytest.raises(ValueError, match="cell 'reduced' is given two runs of training seed 0"):
        render(runs)


def test_the_difference_in_differences_pairs_both_data_on_the_same_problems(make):
    """Question 4's four-cell rows: the few-directions runs' contrast minus the ordinary runs' one, its
    interval ``contrast_bootstrap`` over the four results, seeds matched; an ordinary run of a cell no
    other question asks (reduced_roll_aug) is placed for it. Controls: the ordinary side is never
    filled from the few-directions runs, nor from ordinary runs at another environment count."""
    from lit_symplan.eval.bootstrap import N_BOOT as B
    few = {c: [make(c, f + s, seed=s, data_root=FEW) for s in (0, 1)]
           for c, f in (("reduced", 20.0), ("reduced_roll_aug", 26.0))}
    ordinary = {c: [make(c, f + s, seed=s) for s in (0, 1)]
                for c, f in (("reduced", 25.0), ("reduced_roll_aug", 24.0))}
    runs = [m for ms in (*few.values(), *ordinary.values()) for m in ms]
    md = beyond_section(runs, load)
    dd = row(md, ROLL_DD, "directions=1 data")
    for s in (0, 1):
        r = contrast_bootstrap([load(few["reduced_roll_aug"][s]), load(ordinary["reduced"][s])],
                               [load(few["reduced"][s]), load(ordinary["reduced_roll_aug"][s])], n_boot=B)
        assert abs(r["diff"] - 7.0) < 1e-9                       # (26 - 20) - (24 - 25)
        lo, hi = r["ci95"]
        assert f"seed {s}: +7.00 [{lo:+.2f}, {hi:+.2f}]" in dd
    assert "reduced_roll_aug@ordinary seeds 0, 1" in dd and dd.endswith("| yes (> 0) |")
    placed = beyond(render(runs)).split("*Placed: ")[1].split("Left out")[0]
    assert all(m["dir"] in placed for m in runs)
    # controls: few-directions runs alone leave the ordinary side empty; 20-environment ones too
    only_few = [m for ms in few.values() for m in ms]
    assert "| not run (reduced@ordinary, reduced_roll_aug@ordinary) |" in row(
        beyond_section(only_few, load, n_boot=N_BOOT), ROLL_DD, "directions=1 data")
    at20 = only_few + [make("reduced", 25.0, train_envs=20), make("reduced_roll_aug", 24.0, train_envs=20)]
    assert "| not run (reduced@ordinary, reduced_roll_aug@ordinary) |" in row(
        beyond_section(at20, load, n_boot=N_BOOT), ROLL_DD, "directions=1 data")


def two_by_two(md: str) -> str:
    return md.split("## Table two-by-two")[1].split("\n## ")[0]


def test_the_checkpoints_data_record_decides_not_the_directory(make):
    """A few-directions run whose data lie in a directory of any name is told apart by its checkpoint's
    record (control: the same run without the record, as an older checkpoint is, counts as an
    ordinary seed, averaged into the two-by-two); an ordinary record in a directory with the legacy
    name is ordinary."""
    world, reduced = make("world", 10.0), make("reduced", 25.0)
    few = [make("reduced", 20.0, data_root="data/mine", training=RECORDED_FEW),
           make("reduced_roll_aug", 24.0, data_root="data/mine", training=RECORDED_FEW)]
    md = render([world, reduced, *few])
    assert "| (s,g) reduction | 25.00 | 51.10 |" in two_by_two(md)
    assert "seed 0: +4.00 [" in row(beyond(md), "reduced_roll_aug - reduced", "directions=1 data")
    stripped = make("reduced", 20.0, seed=1, data_root="data/mine")
    mixed = "| (s,g) reduction | 22.50 ± 2.50 (n=2) | 51.10 |"
    assert mixed in two_by_two(render([world, reduced, stripped]))
    named = make("reduced", 20.0, seed=1, data_root=FEW,
                 training={"data_directions": None, "data_config_hash": "beef"})
    assert mixed in two_by_two(render([world, reduced, named]))


def test_the_data_key_separates_what_would_otherwise_be_two_configurations(make, monkeypatch):
    """Few-directions and ordinary runs of one cell that differ in a training field are not refused
    as two configurations of one cell (they are two cells); without the key they are."""
    runs = [make("reduced", 25.0), make("reduced", 20.0, data_root=FEW, epochs=8)]
    render(runs)
    monkeypatch.setattr(provenance, "LEGACY_DATA_DIRS", {})
    with pytest.raises(ValueError, match="cell 'reduced' has runs of two configurations"):
        render(runs)


def test_a_one_run_baseline_pairs_with_every_seed_only_when_asked(make):
    claim = QUESTIONS[0].claims[0]
    weq = [make("world_equivariant", 31.0), make("world_equivariant", 33.0, seed=1)]
    by_cell = {"world_equivariant": weq, "world": [make("world", 10.0)]}
    seed_matched = evaluate_claim(claim, by_cell, load, n_boot=N_BOOT)
    assert [r["seed"] for r in seed_matched["per_seed"]] == [0]                # the orderings' rule
    reused = evaluate_claim(claim, by_cell, load, n_boot=N_BOOT, reuse_single=True)
    assert [(r["seed"], r["reused"]) for r in reused["per_seed"]] == [(0, {}), (1, {"world": 0})]


def test_the_questions_name_known_data_and_rules():
    for q in QUESTIONS:
        if q.data is not None:                  # a name data_variant gives, with words for it
            assert q.data == data_variant({"training": {"data_directions": int(q.data.split("=")[1])}})
            assert variant_words(q.data)
    for q in QUESTIONS:
        for c in q.claims:
            judge(c.rule, -1.0, 1.0, c.bound)                  # a rule judge knows (ValueError if not)
    assert judge("not_below", -2.0, 0.5) == "holds" and judge("not_below", -2.0, -0.1) == "contradicted"


def test_question_5_prints_the_papers_gap_beside_our_count(make):
    """The paper's within-seed gap at a matched 80 epochs, at its 60 and 250 environments; our 240 (the
    most this layout allows) stands beside its 250, and a count it lacks reads '-'."""
    q5 = [make("world_local", 40.0), make("reduced_local", 52.0), make("world_local", 30.0, train_envs=20),
          make("reduced_local", 36.0, train_envs=20), make("world_local", 45.0, train_envs=240),
          make("reduced_local", 55.0, train_envs=240)]
    md = beyond_section(q5, load, n_boot=N_BOOT)
    at = {n: row(md, "reduced_local - world_local", f"{n} training envs, 2,000 optimiser steps")
          for n in (20, 60, 240)}
    assert "| +22.37 ± 0.46 (2 seeds, matched 80 epochs) |" in at[60]
    assert "| +17.24 ± 0.17 (2 seeds, matched 80 epochs; the paper's 250 environments) |" in at[240]
    assert "| - (the paper gives 60, 250 environments) |" in at[20] and "seed 0: +6.00 [" in at[20]
    assert "| +24.8 |" in row(md, "reduced_local - world_local")               # question 3: the two-by-two's
    empty = row(beyond_section([], load), "reduced_local - world_local", "per training-environment count")
    assert "| +22.37 ± 0.46 at 60, +17.24 ± 0.17 at 250 (2 seeds, matched 80 epochs each) |" in empty


def test_a_count_whose_runs_differ_in_steps_says_each_cells_steps(make):
    md = beyond_section([make("world_local", 30.0, train_envs=20, epochs=8),
                         make("reduced_local", 36.0, train_envs=20)], load, n_boot=N_BOOT)
    assert "seed 0: +6.00 [" in row(md, "reduced_local - world_local",
                                    "20 training envs, world_local 800 steps, reduced_local 2,000 steps")


def test_compare_refuses_ordinary_and_few_directions_runs_as_seeds(make, capsys):
    """The data variant is part of a run's configuration for compare too (provenance.config_key);
    control: two ordinary seeds are seeds."""
    a, b = make("reduced", 25.0), make("reduced", 27.0, seed=1)
    few = make("reduced", 20.0, seed=1, data_root=FEW)
    assert cli(["compare", a["dir"], b["dir"], "--seeds", "--boot", "200"]) == 0
    capsys.readouterr()
    assert cli(["compare", a["dir"], few["dir"], "--seeds", "--boot", "200"]) == 2
    assert "training.data ('ordinary' vs 'directions=1')" in capsys.readouterr().err


def test_a_seed_given_twice_is_refused_naming_both_runs(make):
    """The shipped seed-0 baseline beside a retrained seed 0 of the same cell is one seed twice: the
    report refuses it in one line naming both directories, never averages the two (control: seeds 0
    and 1 of the cell are two seeds; a few-directions seed 0 beside the ordinary one is another cell;
    one checkpoint evaluated with and without guidance is two evaluations)."""
    weq, w, w1 = make("world_equivariant", 31.0), make("world", 10.0), make("world", 12.0, seed=1)
    assert "| world frame | 11.00 ± 1.00 (n=2) |" in two_by_two(render([weq, w, w1]))
    render([w, make("world", 12.0, data_root=FEW)])
    render([w, make("world", 12.0, protocol={"guidance": {"weight": 1.0}})])
    again = make("world", 12.0)
    with pytest.raises(ValueError, match="two runs of training seed 0") as e:
        render([weq, w, again])
    assert str(e.value).count("\n") == 0 and w["dir"] in str(e.value) and again["dir"] in str(e.value)
