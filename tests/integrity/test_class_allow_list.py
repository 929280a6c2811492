"""The checkpoint allow-list names classes exactly: a path that starts with ``lit_symplan.`` but
reaches a class another package defines (through one of our modules' imports) is refused."""
import pytest

from lit_symplan.lightning.config import check_class_paths


def _cfg(cp):
    return {"field": {"class_path": "lit_symplan.models.VelocityField",
                      "init_args": {"frame": {"class_path": cp}}}}


@pytest.mark.parametrize("cp", ["lit_symplan.frames.Reduced", "lit_symplan.frames.reduced.Reduced",
                                "lit_symplan.objectives.FlowMatching", "lit_symplan.models.tcn.DilatedTCN"])
def test_our_classes_pass(cp):
    check_class_paths(_cfg(cp))


@pytest.mark.parametrize("cp,names", [
    ("lit_symplan.models.tcn.nn.Linear", "torch.nn.modules.linear.Linear"),   # tcn imports torch.nn as nn
    ("lit_symplan.lightning.checkpoint.Path", "pathlib"),                     # checkpoint imports Path
    ("lit_symplan.lightning.config.yaml.safe_load", "function"),              # not even a class
    ("lit_symplan.frames.Nope", "no such attribute"),
    ("lit_symplan.nope.Thing", "no such attribute"),
    ("torch.nn.Linear", "outside"),
])
def test_an_import_of_our_modules_is_refused(cp, names):
    with pytest.raises(ValueError, match="is not allowed") as e:
        check_class_paths(_cfg(cp), "checkpoint x.ckpt")
    assert names in str(e.value) and "\n" not in str(e.value)
    assert "field.init_args.frame" in str(e.value)


def test_building_a_module_from_such_a_config_is_refused_before_any_import_runs_it():
    """The rebuild path of checkpoints (``build_module``) applies the same rule."""
    from lit_symplan.lightning import build_module
    with pytest.raises(ValueError, match="lit_symplan.models.tcn.nn.Linear.*is not allowed"):
        build_module({"objective": {"class_path": "lit_symplan.models.tcn.nn.Linear",
                                    "init_args": {"in_features": 1, "out_features": 1}}}, origin="checkpoint")
