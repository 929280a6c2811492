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
    assert main(["evaluate", "--domain", "mars", "--planner", "geodesic"]) == 2   # argparse: a bad choice
    assert "--domain" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [["show", "--query", "abc"], ["export-ompl", "x"], ["frobnicate"],
                                  ["compare", "--boot", "x", "a", "b"]])
def test_argparse_errors_are_one_line(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and err.startswith("error: "), err


def test_a_commands_own_parser_keeps_argparse_behaviour_outside_the_dispatcher():
    """The one-line error is the dispatcher's; a parser used directly still exits (scripts, tests)."""
    from lit_symplan.cli.compare import build_parser
    main(["frobnicate"])
    with pytest.raises(SystemExit):
        build_parser().parse_args(["--boot", "x", "a"])
