"""Start-up stays light: ``from lit_symplan import Planner`` and ``Planner.from_checkpoint`` import
no Lightning, ``fit --help`` (and ``sweep --help``) imports neither Lightning nor torch, and the
checkpoint rebuilt without the LightningModule is the one ``build_module`` rebuilds (the same
weights, settings and samples)."""
import json
import subprocess
import sys

import pytest
import torch

from lit_symplan.presets import CHECKPOINT_DIR

LIGHTNING = ("lightning", "pytorch_lightning", "lightning_fabric")

PROBE = """
import json, sys
def loaded(prefixes):
    return sorted(m for m in sys.modules if m.split(".")[0] in prefixes)
out = {}
{body}
print(json.dumps(out))
"""


def _probe(body: str) -> dict:
    code = PROBE.replace("{body}", body)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_planner_and_from_checkpoint_import_no_lightning_and_the_check_sees_it_when_it_does():
    out = _probe(f"""
from lit_symplan import Planner
out["import"] = loaded({LIGHTNING!r})
p = Planner.from_checkpoint({str(CHECKPOINT_DIR / "fast_cpu.ckpt")!r})
out["from_checkpoint"] = loaded({LIGHTNING!r})
out["name"] = p.name
import lit_symplan.lightning.module          # negative control: the trainer stack, seen
out["control"] = loaded({LIGHTNING!r})
""")
    assert out["import"] == [] and out["from_checkpoint"] == []
    assert out["name"] == "reduced_local_reflow"
    assert "lightning.pytorch.trainer.trainer" in out["control"]


@pytest.mark.parametrize("command", ["fit", "validate", "test", "sweep"])
def test_short_help_imports_neither_lightning_nor_torch(command):
    out = _probe(f"""
import contextlib, io
from lit_symplan.cli.main import main
with contextlib.redirect_stdout(io.StringIO()) as text:
    try:
        out["rc"] = main([{command!r}, "--help"])
    except SystemExit as e:                      # argparse's --help
        out["rc"] = e.code
out["lines"] = len(text.getvalue().splitlines())
out["loaded"] = loaded({LIGHTNING + ("torch",)!r})
""")
    assert out["rc"] == 0 and 10 < out["lines"] < 100 and out["loaded"] == []


@pytest.mark.parametrize("name", sorted(p.stem for p in CHECKPOINT_DIR.glob("*.ckpt")))
def test_from_checkpoint_rebuilds_what_build_module_rebuilds(name):
    """The reference is the LightningModule route ``from_checkpoint`` took before: same weights,
    name, planning defaults, and bit-identical samples from the same generator."""
    from lit_symplan import Planner
    from lit_symplan.benchmark import heldout_problems, make_scene
    from lit_symplan.lightning import build_module
    from lit_symplan.lightning.checkpoint_file import read_checkpoint

    path = CHECKPOINT_DIR / f"{name}.ckpt"
    ck = read_checkpoint(path)
    config = {k: v for k, v in ck["hyper_parameters"].items() if not k.startswith("_") and k != "init_from"}
    module = build_module(config, origin=str(path))
    module.load_state_dict(ck["state_dict"], strict=True)
    ref = Planner.from_module(module)
    new = Planner.from_checkpoint(path)
    assert (new.name, new.planning_defaults) == (ref.name, ref.planning_defaults)
    a, b = new.state_dict(), ref.state_dict()
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    if new.space.dim != 3:
        return
    prob = heldout_problems(envs=[250], pairs=1)[0]
    scene = make_scene(prob.env_index)
    xs = [p.sample(scene, prob.start, prob.goal, num_samples=2, steps=2,
                   generator=torch.Generator().manual_seed(0)) for p in (new, ref)]
    assert torch.equal(xs[0], xs[1])


def test_planner_import_and_from_checkpoint_import_no_numba_until_the_first_sampling_call():
    """numba (about 0.5 s to import) comes with the first call that runs a kernel, not with the
    import: the fused network's kernels and guidance's costs are imported where they are used."""
    out = _probe(f"""
import numpy as np
from lit_symplan import Planner
p = Planner.from_checkpoint({str(CHECKPOINT_DIR / "fast_cpu.ckpt")!r})
out["before"] = loaded(("numba",))
from lit_symplan.geometry.scene import Scene
scene = Scene(np.array([[0.0, 0.5, 0.0]]), np.array([0.1]), np.zeros((0, 3)), np.zeros((0, 3)),
              np.zeros((0, 3, 3)))
out["scene"] = loaded(("numba",))
p.sample(scene, np.array([-0.5, 0.0, 0.0]), np.array([0.5, 0.0, 0.0]), num_samples=1, steps=1)
out["after"] = loaded(("numba",))                # control: the first sampling call brings it
""")
    assert out["before"] == [] and out["scene"] == []
    assert "numba" in out["after"]
