"""Provenance comparisons: seeds of one configuration differ only in the seeds; a field an older
checkpoint did not record is unknown, not different; a real difference is named."""
from lit_symplan.eval.provenance import config_key, env_span, first_difference, label


def _prov(seed=0, train_paths=4160, lr=3e-3, full=True, queries=500):
    return {"schema": 1, "planner": {"name": "reduced", "kind": "learned", "cell": "reduced"},
            "training": {"seed": seed, "ckpt": f"/r/s{seed}.ckpt", "train_paths": train_paths,
                         "recipe": {"lr": lr}},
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


def test_labels_and_spans():
    assert label(_prov()) == "held-out protocol, 500 queries"
    assert label(_prov(full=False, queries=6)) == "subset of the held-out protocol, 6 queries"
    assert env_span([0, 1, 2, 5, 7, 8]) == "0-2,5,7-8"
