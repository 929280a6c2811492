"""benchmarks/hybrid_settings.py: the fast hybrid's settings are chosen by rules that can fail, on
validation environments only."""
import runpy
from pathlib import Path

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "hybrid_settings.py"


@pytest.fixture(scope="module")
def mod():
    return runpy.run_path(str(SCRIPT))


def test_settings_parse_and_bad_ones_are_named(mod):
    assert mod["parse_setting"]("2x2p3") == (2, 2, 3) and mod["parse_setting"]("1x1") == (1, 1, 0)
    for bad in ("2by2", "0x1", "2x2p-1", "x2"):
        with pytest.raises(SystemExit, match="setting"):
            mod["parse_setting"](bad)


def test_the_polish_rule_takes_the_fewest_iterations_then_the_smallest_margin(mod):
    rows = [{"iters": it, "eps": e, "clearance": c} for it, e, c in
            [(2, 0.1, 0.020), (2, 0.2, 0.029), (3, 0.1, 0.025), (3, 0.15, 0.031), (3, 0.2, 0.033),
             (5, 0.1, 0.04)]]
    assert mod["choose_polish"](rows, 0.030) == rows[3]
    assert mod["choose_polish"](rows, 0.028) == rows[1]
    assert mod["choose_polish"](rows, 0.05) is None                   # negative control: none reaches it


def test_an_idle_polish_reproduces_the_hybrids_own_paths(mod):
    """Zero CHOMP iterations return each path as it is: the re-derived clearance and length are the
    hybrid's recorded ones, so the grid's numbers come from the paths, not from the records."""
    from lit_symplan.eval.protocol import problem_set
    from lit_symplan.planners.chomp import CHOMP
    from lit_symplan.planners.expert import Expert
    from lit_symplan.planners.hybrid import Hybrid
    problems, scenes = problem_set(envs=range(200, 201), pairs=3)
    h = Hybrid.from_checkpoint("checkpoints/fast_cpu.ckpt", samples=1, steps=1, temperature=0.5, polish=0)
    runs = mod["interleaved"]({"hybrid": h, "expert": Expert()}, problems, scenes)
    d, recs = runs["hybrid"]
    assert len(recs) == 3 and all(r["stage"] in ("learned", "repair", "fallback") for r in recs)
    idle = CHOMP(iters=0, check_every=0, stop_when_free=False)
    c, length = mod["polished_quality"](d, recs, problems, scenes, idle)
    assert c == pytest.approx(np.mean([r["clearance"] for r in recs]), abs=1e-9)
    assert length == pytest.approx(np.mean([r["length"] for r in recs]), abs=1e-9)
    c5, _ = mod["polished_quality"](d, recs, problems, scenes, CHOMP(iters=5, eps=0.15, check_every=0,
                                                                    stop_when_free=False))
    assert c5 != pytest.approx(c, abs=1e-6)                           # a real polish moves the paths


def test_the_protocols_environments_are_refused(mod):
    with pytest.raises(SystemExit, match="held-out set"):
        mod["main"](["polish", "--envs", "240", "260"])
    with pytest.raises(SystemExit, match="timed needs"):
        mod["main"](["timed", "--envs", "200", "201"])
