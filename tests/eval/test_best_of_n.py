"""Exact best-of-N against brute-force enumeration of every N-subset, and its bootstrap counts."""
import itertools
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from lit_symplan.eval.best_of_n import best_of_n, best_of_n_record, per_env_best_of_n, query_best_of_n
from lit_symplan.eval.metrics import best_of_k, free_rate


def enumerate_best_of_n(row, n):
    """The share of the N-subsets of one query's samples holding a free one, by enumeration."""
    subsets = list(itertools.combinations(range(len(row)), n))
    return Fraction(sum(any(row[i] for i in s) for s in subsets), len(subsets))


@given(st.lists(st.lists(st.booleans(), min_size=6, max_size=6), min_size=1, max_size=5))
def test_matches_enumeration_of_every_subset(rows):
    free = np.array(rows, bool)
    p = query_best_of_n(free)
    for q, row in enumerate(rows):
        for n in range(1, 7):
            assert p[q, n - 1] == pytest.approx(float(enumerate_best_of_n(row, n)), abs=1e-12)
    want = [100 * float(sum(enumerate_best_of_n(r, n) for r in rows) / len(rows)) for n in range(1, 7)]
    assert best_of_n(free) == pytest.approx(want, abs=1e-10)


def test_a_known_case_and_its_end_points():
    # K = 4, one free: best-of-2 = 1 - C(3,2)/C(4,2) = 1 - 3/6 = 0.5; two free: 1 - 1/6
    free = np.array([[1, 0, 0, 0], [1, 1, 0, 0], [0, 0, 0, 0], [1, 1, 1, 1]], bool)
    p = query_best_of_n(free)
    assert p[0].tolist() == pytest.approx([0.25, 0.5, 0.75, 1.0])
    assert p[1].tolist() == pytest.approx([0.5, 5 / 6, 1.0, 1.0])
    assert p[2].tolist() == [0, 0, 0, 0] and p[3].tolist() == [1, 1, 1, 1]
    curve = best_of_n(free)
    assert curve[0] == pytest.approx(free_rate(free)) and curve[-1] == pytest.approx(best_of_k(free))
    assert np.all(np.diff(curve) >= 0)
    rec = best_of_n_record(free)
    assert rec["n"] == [1, 2, 3, 4] and rec["percent"] == pytest.approx(curve.tolist())


def test_not_one_subsample():
    """A single drawn subset of N (what the exact formula replaces) is not the expectation."""
    free = np.array([[1, 0, 0, 0]] * 3, bool)
    first_two = 100 * free[:, :2].any(1).mean()          # 100: the subsample happens to hold the free one
    assert best_of_n(free)[1] == pytest.approx(50.0) != first_two


def test_per_env_counts_sum_to_the_curve():
    rng = np.random.default_rng(0)
    free = rng.random((12, 5)) < 0.3
    d = {"free": free, "query_env": np.repeat(np.arange(3), 4), "env_index": np.array([250, 251, 252])}
    num, den = per_env_best_of_n(d)
    assert num.shape == (5, 3) and den.tolist() == [4, 4, 4]
    assert 100 * num.sum(1) / den.sum() == pytest.approx(best_of_n(free))


@pytest.mark.parametrize("bad,match", [(np.zeros((0, 3), bool), "shape"), (np.zeros(4, bool), "shape"),
                                       (np.zeros((2, 2)), "bool")])
def test_bad_input_is_one_clear_error(bad, match):
    with pytest.raises(ValueError, match=match):
        best_of_n(bad)
