"""The paper's figure stands beside ours only for its full protocol, also for a metrics dict
without provenance: a bare summary of a few queries says nothing that makes it full."""
import numpy as np

from lit_symplan.eval.metrics import summarize
from lit_symplan.report.table import floors_rows, full_protocol


def _results(Q, K, kind="learned"):
    rng = np.random.default_rng(0)
    free = rng.random((Q, K)) < 0.5
    return {"free": free, "clearance": np.where(free, 0.02, -0.05), "seconds": np.full(Q, 0.01),
            "env_index": np.arange(250, 250 + max(1, Q // 10)), "kind": kind, "planner_name": "x"}


def test_a_bare_subset_summary_gets_no_paper_figure():
    m = summarize(_results(4, 4))
    m["cell"] = "reduced"
    assert not full_protocol(m)
    header, rows = floors_rows([m], with_floors=False)
    assert rows[0][header.index("paper")] == "-" and "subset, 4 queries" in rows[0][0]


def test_the_full_protocol_without_provenance_still_gets_it():
    m = summarize(_results(500, 20))                     # control: 500 held-out problems, 20 x 8
    m.update(cell="reduced", config={"envs": "250-299", "steps": 8})
    assert full_protocol(m)
    header, rows = floors_rows([m], with_floors=False)
    assert rows[0][header.index("paper")] == "51.10"
    m["config"]["steps"] = 32                              # 20 x 32 is not the paper's protocol
    assert not full_protocol(m)
