"""The report renders from tiny results: paper numbers beside ours, "not run" where missing."""

import pytest
from run_fakes import fake_run

from lit_symplan.cli.main import main as cli
from lit_symplan.report.report import render


@pytest.fixture(scope="module")
def bases(tmp_path_factory):
    """Straight-line evaluations on the paper's 500 problems, on 8-obstacle layouts and on seen
    environments: the problems fake cells are written on (``eval_helpers.fake_run``)."""
    root = tmp_path_factory.mktemp("bases")
    for name, where in (("full", []), ("clutter8", ["--envs", "250-251", "--pairs", "2", "--clutter", "8"]),
                        ("seen", ["--envs", "0-1", "--pairs", "2", "--seen-envs"]),
                        ("subset", ["--envs", "250-252", "--pairs", "2"])):
        assert cli(["evaluate", "--planner", "straight", "--out", str(root / name), "--no-progress",
                    "--no-floors", *where]) == 0
    return root


def test_report_end_to_end(bases, tmp_path):
    full = bases / "full"

    def run(cell, free, base=full, **kw):
        name = f"{cell}_{kw.get('seed', 0)}_{kw.get('train_envs', 60)}_{base.name}_{free}"
        return fake_run(base, tmp_path / name, cell, free, **kw)

    runs = [str(full),
            run("world", 14.0, seed=0, train_envs=20), run("world", 15.0, seed=1, train_envs=20),
            run("reduced", 50.0, history=[{"epoch": 0, "free": 10.0}, {"epoch": 1, "free": 20.0}],
                residual=[{"action": "so2", "K": 9, "r": 0.0171, "budget_share": 2.9e-4}],
                scene_code_std={"mean": 0.01, "max": 0.02, "dim": 128},
                epochs_to_level={"10": 6, "20": 9}),
            run("reduced_so2", 50.2, epochs_to_level={"10": 2, "20": 4}),
            run("world", 10.0, base=bases / "clutter8", seed=9, samples=10),
            run("reduced", 40.0, base=bases / "clutter8", seed=9, samples=10),
            run("world", 99.0, base=bases / "seen", seed=7, samples=25),         # seen scenes: listed only
            run("world", 20.0, seed=5),
            run("reduced", 33.0, seed=5, train_envs=20),
            run("world_local", 40.0, train_envs=20),
            run("reduced_local", 50.0, train_envs=20,
                residual=[{"action": "so2", "K": 9, "r": 0.1429, "budget_share": 2e-2}]),
            run("world", 30.0, train_envs=4, epochs=2),                       # 4 envs: never the 60-env 2x2
            run("reduced", 70.0, samples=4)]                                  # not 20 x 8: other problems
    assert cli(["report", *runs, "--out", str(tmp_path / "rep")]) == 0
    md = (tmp_path / "rep" / "report.md").read_text()
    for f in ("fig1_teaser.png", "fig2a_scaling.png", "fig2b_epochs.png"):
        assert (tmp_path / "rep" / f).stat().st_size > 1000
    assert "14.50 ± 0.50 (n=2)" in md                       # two seeds of world (20 envs): mean ± SE
    assert "99.00" not in md.split("## Runs on other problems")[0]     # never averaged into world
    assert "**other problems** (seen environments, 4 queries" in md
    assert "| flow, world frame | 20.00 | 14.60 |" in md     # main tables: 60 envs and the full protocol
    assert "| 20 | 14.50 ± 0.50 (n=2) | 12.9 | 33.00 | 19.2 | +18.50 | +6.37 |" in md   # the scaling grid
    assert "| 60 | 20.00 | - | 50.00 | - | +30.00 | +20.87 |" in md
    assert "| 4 | 30.00 |" in md                              # the 4-environment run: scaling only
    assert "not run" in md and "79.37" in md and "50.52" in md
    assert "floor: best untrained prior" not in md or "same problems" in md
    assert "| 8 | 10.00 | 40.00 | +30.00 | +29.4 |" in md       # clutter runs: only in the sweep table
    assert "| reduced | 0.0171 | not run | 0.017 |" in md
    assert "| world frame | 20.00 | 14.60 | not run | 54.54 | not run | +40.0 |" in md
    assert "## Table two-by-two at 20 training environments (the paper's is at 60, converged)" in md
    assert "| world frame | 14.50 ± 0.50 (n=2) | 14.60 | 40.00 | 54.54 | +25.50 | +40.0 |" in md
    assert "| *the frame contributes* | +18.50 | +36.5 | +10.00 | +24.8 |" in md
    assert "| reduced_local, 20 envs | 0.1429 |" in md
    assert "cell `reduced_local`, trained on 20 environments" in md
    assert "| *reduced / reduced_so2* | 3.0x | 2.2x |" in md
    other = md.split("## Runs on other problems")[1]
    assert "| reduced | held-out problems, 4 samples x 8 steps (the paper's protocol is 20 x 8) |" in other
    assert "| world | seen environments, 4 queries |" in other and "99.00" in other


def test_report_places_by_provenance_not_by_tags(bases, tmp_path, capsys):
    """A 4-environment, 2-epoch model tagged train_envs=60 by hand is refused: the checkpoint's
    record wins over a tag; untagged it goes to the scaling table only."""
    small = fake_run(bases / "full", tmp_path / "small", "world_local", 90.0, train_envs=4, epochs=2,
                     tags={"train_envs": 60})
    assert cli(["report", small, "--out", str(tmp_path / "rep")]) == 2
    assert "tagged train_envs=60, but its checkpoint trained on 4" in capsys.readouterr().err
    untagged = fake_run(bases / "full", tmp_path / "untagged", "world_local", 90.0, train_envs=4, epochs=2)
    assert cli(["report", untagged, "--out", str(tmp_path / "rep")]) == 0
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "| world frame | not run | 14.60 | not run | 54.54 |" in md     # the paper's 2x2 stays empty
    assert "+75.83" not in md and "two-by-two at 4 training environments" in md


def test_report_rejects_non_runs(tmp_path):
    (tmp_path / "metrics.json").write_text("{}")
    assert cli(["report", str(tmp_path)]) == 2
    assert cli(["report", str(tmp_path / "missing")]) == 2


def test_render_with_nothing_run():
    md = render([])
    assert md.count("not run") > 10


def test_report_refuses_to_average_two_configurations_of_one_cell(bases, tmp_path, capsys):
    """Two seeds of one cell are averaged; a white-prior and a recipe model of the same cell are
    not seeds of anything (control: the same two with matching training records)."""
    a = fake_run(bases / "full", tmp_path / "a", "world", 10.0, seed=0)
    b = fake_run(bases / "full", tmp_path / "b", "world", 12.0, seed=1)
    assert cli(["report", a, b, "--out", str(tmp_path / "rep")]) == 0
    assert "11.00 ± 1.00 (n=2)" in (tmp_path / "rep" / "report.md").read_text()
    c = fake_run(bases / "full", tmp_path / "c", "world", 12.0, seed=1, epochs=8)
    assert cli(["report", a, c, "--out", str(tmp_path / "rep2")]) == 2
    err = capsys.readouterr().err
    assert "cell 'world' has runs of two configurations" in err and "training.epochs (20 vs 8)" in err


def test_a_second_report_on_one_out_is_refused(bases, tmp_path, capsys):
    from lit_symplan.data.lock import output_lock
    with output_lock(tmp_path / "rep", "report --out"):
        assert cli(["report", str(bases / "full"), "--out", str(tmp_path / "rep")]) == 2
        assert "is being written by `report --out`" in capsys.readouterr().err
    assert cli(["report", str(bases / "full"), "--out", str(tmp_path / "rep")]) == 0      # control


def test_residual_rows_of_two_seeds_name_their_seed(bases, tmp_path):
    """Two seeds of one cell would give two identical row labels in the residual table: each names
    its training seed; a cell with one run keeps its plain label."""
    from lit_symplan.eval.runs import load_run

    def run(cell, seed, r):
        return load_run(fake_run(bases / "full", tmp_path / f"{cell}{seed}", cell, 20.0, seed=seed,
                                 residual=[{"action": "so2", "K": 9, "r": r, "budget_share": 1e-2}]))

    md = render([run("reduced", 0, 0.1348), run("reduced", 1, 0.1404), run("world", 3, 0.7560)])
    table = md.split("## Non-equivariance residual")[1].split("##")[0]
    assert "| reduced, seed 0 | 0.1348 |" in table and "| reduced, seed 1 | 0.1404 |" in table
    assert "| world | 0.7560 |" in table and "world, seed" not in table


def _section(md: str, heading: str) -> str:
    return md.split(heading)[1].split("\n## ")[0]


def test_a_subset_run_is_left_out_with_its_true_reason(bases, tmp_path, monkeypatch):
    """A run on 3 environments with a residual and its results.npz: every table and figure says it
    left the run out because its problems are not the paper's, never "no residual" or "no
    results.npz"; a figure with nothing placed says so instead of drawing the paper alone."""
    from lit_symplan.eval.runs import load_run
    from lit_symplan.report import plots
    from lit_symplan.report.report import write_report
    sub = load_run(fake_run(bases / "subset", tmp_path / "sub", "world", 30.0,
                            residual=[{"action": "so2", "K": 9, "r": 0.5, "budget_share": 1e-2}],
                            history=[{"epoch": 0, "free": 10.0}]))
    drawn = []
    real = plots.nothing_placed
    monkeypatch.setattr(plots, "nothing_placed",
                        lambda name, why: drawn.append((name, why)) or real(name, why))
    md = write_report([sub], tmp_path / "one").read_text()
    why = f"`{sub['dir']}` (other problems: subset of the held-out protocol, 6 queries)"
    for heading in ("## Non-equivariance residual", "## The paper's orderings", "## Table floors",
                    "## Figures"):
        assert "Placed: none of the runs given." in _section(md, heading) and why in _section(md, heading)
    assert "No run carries residual" not in md and "No run given with its results.npz" not in md
    assert [n for n, _ in drawn] == ["fig1_teaser.png", "fig2a_scaling.png", "fig2b_epochs.png"]
    one = {n: (tmp_path / "one" / n).read_bytes() for n, _ in drawn}
    # control: a full-protocol run of a figure's cell is drawn, and the figure changes with it
    full = load_run(fake_run(bases / "full", tmp_path / "full_w", "world", 12.0,
                             history=[{"epoch": 0, "free": 5.0}, {"epoch": 1, "free": 12.0}]))
    drawn.clear()
    md = write_report([sub, full], tmp_path / "two").read_text()
    assert [n for n, _ in drawn] == ["fig2a_scaling.png"]              # one env count: no curve
    assert "cell world at one training-environment count only" in _section(md, "## Figures")
    assert f"Placed: `{full['dir']}`." in _section(md, "## Non-equivariance residual") or \
        "no residual in its metrics.json" in _section(md, "## Non-equivariance residual")
    for n in ("fig1_teaser.png", "fig2b_epochs.png"):
        assert (tmp_path / "two" / n).read_bytes() != one[n]


def test_an_ordering_of_models_below_the_floor_is_not_a_reproduction(bases, tmp_path):
    """world 9 and reduced 11.5 against the straight line's 16.2 on the same problems: the frame's
    gain is not tested; the same gain above the floor reads 'yes' (control)."""
    from lit_symplan.eval.runs import load_run

    def rows(world, reduced):
        runs = [load_run(str(bases / "full"))] + [
            load_run(fake_run(bases / "full", tmp_path / f"{c}{f}", c, f)) for c, f in
            (("world", world), ("reduced", reduced))]
        table = _section(render(runs), "## The paper's orderings")
        return next(line for line in table.splitlines() if "frame beats the world frame" in line)

    low = rows(9.0, 11.5)
    assert "not tested: every model is below the floor (reduced 11.50, world 9.00; straight line 16.20)" \
        in low
    high = rows(20.0, 50.0)
    assert high.rstrip().endswith("| yes |") and "below the floor" not in high


def test_the_straight_row_shows_the_floor_measured_with_the_runs_and_the_hybrid_is_no_classical():
    from lit_symplan.report.table import floors_table
    floors = {"straight": {"free": 16.2, "best_of_k": 16.2},
              "prior": {"std": 0.1, "free": 1.0, "best_of_k": 2.0, "samples": 20}}
    m = {"cell": "world", "free": 10.0, "best_of_k": 40.0, "queries": 500, "samples_per_query": 20,
         "kind": "learned", "config": {"envs": "250-299"}, "floors": floors}
    table = render([m]).split("## Table floors")[1].split("\n## ")[0]
    assert "| straight line | 16.20 (the floor row below) | 15.60 |" in table
    assert "| straight line | not run |" in render([{**m, "floors": None}])          # control: none measured
    hybrid = {**m, "cell": None, "planner_name": "hybrid", "kind": "classical", "samples_per_query": 1}
    assert "| hybrid (hybrid" in floors_table([hybrid], with_floors=False)
    assert "| rrt_connect (classical" in floors_table([{**hybrid, "planner_name": "rrt_connect"}], False)
