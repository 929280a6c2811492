"""Provenance comparisons: seeds of one configuration differ only in the seeds; a field an older
checkpoint did not record is unknown, not different; a real difference is named."""
from lit_symplan.eval.provenance import config_key, env_span, first_difference, label


def _prov(seed=0, train_paths=4160, lr=3e-3, full=True, queries=500, **data):
    return {"schema": 1, "planner": {"name": "reduced", "kind": "learned", "cell": "reduced"},
            "training": {"seed": seed, "ckpt": f"/r/s{seed}.ckpt", "train_paths": train_paths,
                         "recipe": {"lr": lr}, **data},
            "protocol": {"problems": "heldout", "full": full, "queries": queries, "samples": 20, "steps": 8,
                         "seed": 0},
            "code": {"commit": f"c{seed}"}}


def test_seeds_are_one_configuration_and_other_knobs_are_not():
    assert first_difference(config_key(_prov(0)), config_key(_prov(1))) is None
    assert first_difference(config_key(_prov(0)), config_key(_prov(1, train_paths=None))) is None   # unknown
    diff = first_difference(config_key(_prov(0)), config_key(_prov(1, lr=1e-3)))
    assert diff == "training.recipe.lr (0.003 vs 0.001)"
    assert first_difference(config_key(_prov(0)), config_key(_prov(0, train_paths=100))).startswith(
        "training.train_paths")


def test_the_datas_variant_is_configuration_its_config_hash_is_not():
    """One model's paths under two data directories (data/cpu, data/cpu_scaling240: other splits, so
    another config hash) are seeds; the same cell on few-directions data is not."""
    a = _prov(0, data_directions=None, data_config_hash="h_cpu")
    assert first_difference(config_key(a), config_key(_prov(1, data_directions=None,
                                                            data_config_hash="h_240"))) is None
    few = _prov(1, data_directions=1, data_config_hash="h_few")
    assert first_difference(config_key(a), config_key(few)) == "training.data ('ordinary' vs 'directions=1')"


def test_labels_and_spans():
    assert label(_prov()) == "held-out protocol, 500 queries"
    assert label(_prov(full=False, queries=6)) == "subset of the held-out protocol, 6 queries"
    assert env_span([0, 1, 2, 5, 7, 8]) == "0-2,5,7-8"
