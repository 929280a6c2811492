"""The command dispatcher: unknown commands, bad input as one line."""
import subprocess
import sys

import pytest

from lit_symplan.cli.main import COMMANDS, main


def test_help_lists_every_command(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for name in COMMANDS:
        assert name in out


def test_unknown_command_fails(capsys):
    assert main(["frobnicate"]) == 2
    assert "unknown command 'frobnicate'" in capsys.readouterr().err


def test_bad_input_is_one_line_error():
    r = subprocess.run([sys.executable, "-m", "lit_symplan", "evaluate", "--planner", "nope", "--envs",
                        "250"],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines()[-1].startswith("error: unknown planner 'nope'")


def test_evaluate_domain_is_an_option_not_routing(capsys):
    with pytest.raises(SystemExit) as exit_:                # argparse: a bad choice exits 2
        main(["evaluate", "--domain", "mars", "--planner", "geodesic"])
    assert exit_.value.code == 2 and "--domain" in capsys.readouterr().err
