"""The command dispatcher: unknown commands, bad input as one line, rigid routing."""
import subprocess
import sys

import pytest

from lit_symplan.cli.main import COMMANDS, _rigid_route, main


def test_help_lists_every_command(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for name in COMMANDS:
        assert name in out


def test_unknown_command_fails(capsys):
    assert main(["frobnicate"]) == 2
    assert "unknown command 'frobnicate'" in capsys.readouterr().err


def test_bad_input_is_one_line_error():
    r = subprocess.run([sys.executable, "-m", "lit_symplan", "evaluate", "--planner", "nope", "--envs", "250"],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines()[-1].startswith("error: unknown planner 'nope'")


def test_rigid_configs_route_to_rigid_module():
    from lit_symplan.rigid import train as rtrain
    fn, argv = _rigid_route("fit", ["--config", "configs/cells/rigid/reduced.yaml"])
    assert fn is rtrain.main and argv[0] == "fit"
    assert _rigid_route("fit", ["--config", "configs/cells/reduced.yaml"]) is None   # control
    from lit_symplan.rigid import evaluate as reval
    fn, argv = _rigid_route("evaluate", ["--domain", "rigid", "--planner", "geodesic"])
    assert fn is reval.main and argv == ["--planner", "geodesic"]
    with pytest.raises(ValueError, match="--domain"):
        _rigid_route("evaluate", ["--domain", "mars"])
