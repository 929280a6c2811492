"""The report's two-by-two places the world-frame SO(3) cells beside the paper's rows, only when they ran."""
from lit_symplan.report.report import _table_cells, two_by_two_table

ROW = "| world frame + SO(3) backbone (beyond the paper) |"


def test_the_world_equivariant_row_appears_when_its_cells_ran():
    base = [{"cell": "world", "free": 11.0}, {"cell": "reduced", "free": 25.0}]
    assert ROW not in two_by_two_table(base)                   # absent: the paper's table unchanged
    md = two_by_two_table(base + [{"cell": "world_equivariant", "free": 20.0},
                                  {"cell": "world_equivariant_local", "free": 45.0}])
    assert f"{ROW} 20.00 | - | 45.00 | - | +25.00 | - |" in md
    md = two_by_two_table(base + [{"cell": "world_equivariant", "free": 20.0}])
    assert f"{ROW} 20.00 | - | not run | - | not run | - |" in md
    assert {"world_equivariant", "world_equivariant_local"} <= _table_cells()["two_by_two"]
