"""The documented sizes. The paper config is 2.16M parameters (paper Sec. 4.1)."""
import pytest

from lit_symplan.frames import QueryConditioned, Reduced, Translation, World
from lit_symplan.models import TINY, count_parameters, cpu_network, paper_network, tiny_network


def test_paper_network_has_the_papers_parameter_count():
    n = count_parameters(paper_network(Reduced()))
    print(f"\npaper DilatedTCN (reduced frame): {n:,} parameters (paper: 2.16M)")
    assert abs(n - 2.16e6) / 2.16e6 < 0.03


def test_query_conditioned_overhead_matches_the_paper():
    """Paper Sec. 5.2: the query-conditioned encoder carries 0.07% more parameters."""
    base = count_parameters(paper_network(World()))
    qc = paper_network(QueryConditioned())
    extra = count_parameters(qc) - base
    frac = extra / base
    print(f"\nquery_conditioned: +{extra} parameters = +{100 * frac:.3f}% over world ({base:,})")
    assert extra == qc.encoder.query_overhead
    assert 0.0005 < frac < 0.001


@pytest.mark.parametrize("frame", [World(), Translation(), Reduced()])
def test_cpu_network_size(frame):
    n = count_parameters(cpu_network(frame))
    print(f"\ncpu DilatedTCN ({type(frame).__name__}): {n:,} parameters")
    assert 0.2e6 < n < 0.35e6


def test_so2_sizes_are_reported():
    n_paper = count_parameters(paper_network(Reduced(), equivariant=True))
    n_cpu = count_parameters(cpu_network(Reduced(), equivariant=True))
    print(f"\nSO2EquivariantTCN: paper size {n_paper:,}, cpu size {n_cpu:,} parameters")
    assert n_cpu < n_paper < 2.16e6


@pytest.mark.parametrize("equivariant", [False, True])
def test_tiny_network_is_the_tiny_scale(equivariant):
    """The property tests' networks are the smoke-run scale (configs/scale/tiny.yaml), not a copy."""
    net = tiny_network(Reduced(), equivariant=equivariant)
    assert TINY["channels"] == 16 and TINY["n_blocks"] == 2
    assert net.channels == TINY["channels"] and len(net.blocks) == TINY["n_blocks"]
    assert count_parameters(net) < count_parameters(cpu_network(Reduced(), equivariant=equivariant)) / 10
