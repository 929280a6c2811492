"""docs/cli.md's conventions, checked on every argparse command of COMMANDS, with negative controls.

``check_parser`` looks at one command's parser (its prog, a help line on every option, an
``--out`` where the command writes, a default output under ``outputs/``); ``check_agreement``
looks across commands (a flag several commands take has one type, default, choices, nargs and
action, but for the allow-listed exceptions, which docs/cli.md lists with their reasons). Which
commands write is read from docs/cli.md's table, so the page and the parsers cannot drift apart.
"""
from __future__ import annotations

import argparse
import ast
import importlib
import re
from collections import defaultdict
from pathlib import Path

import pytest

from lit_symplan.cli.main import COMMANDS, OUTPUT_ROOT, main

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "cli.md"
PROG = "python -m lit_symplan"
LIGHTNING = [n for n, (mod, _) in COMMANDS.items() if mod == "lit_symplan.cli.train"]
ARGPARSE = [n for n in COMMANDS if n not in LIGHTNING]

# (flag, command) -> why that command's flag differs from the other commands' (docs/cli.md, "exceptions")
ALLOWED = {
    ("--envs", "couplings"): "default 0-59: couplings are built on training environments",
    ("--pairs", "couplings"): "default 200: each environment's training pairs, not held-out queries",
    ("--steps", "evaluate"): "a string: a comma-separated list of step counts, one results file each",
    ("--steps", "compare-planners"): "default none: the hybrid plans with the checkpoint's own steps",
    ("--seeds", "compare"): "a switch (the results are seeds of one configuration); sweep --seeds N counts",
}
# commands that write but have no --out -> why (docs/cli.md, "Outputs")
NO_OUT = {"sweep": "each grid file names its own root (`out`); several grids run in one pool"}
COMPARED = ("type", "default", "choices", "nargs", "action")
# --out's default is each command's own output location (None or under outputs/, checked apart)
COMPARED_PER_FLAG = {"--out": ("type", "choices", "nargs", "action")}


def _visible(parser: argparse.ArgumentParser):
    return [a for a in parser._actions if not isinstance(a, argparse._HelpAction)]


def option_specs(parser: argparse.ArgumentParser) -> dict[str, dict]:
    """{option string (or a positional's dest): what fixes its meaning} for every argument."""
    specs = {}
    for a in _visible(parser):
        spec = {"type": repr(a.type), "default": repr(a.default),
                "choices": repr(tuple(a.choices)) if a.choices is not None else None,
                "nargs": repr(a.nargs), "action": type(a).__name__}
        for name in a.option_strings or [a.dest]:
            specs[name] = spec
    return specs


def _bare(text: str) -> str:
    return re.sub(r"[^a-z0-9]", "", text.lower())


def check_parser(parser: argparse.ArgumentParser, command: str, writes: bool) -> list[str]:
    """One command's deviations from docs/cli.md, one line each ([] when it keeps them all)."""
    problems = []
    if parser.prog != f"{PROG} {command}":
        problems.append(f"{command}: prog is {parser.prog!r}, not {PROG + ' ' + command!r}")
    for a in _visible(parser):
        name = a.option_strings[0] if a.option_strings else a.dest
        if a.help == argparse.SUPPRESS:          # a hidden alias of an older spelling
            continue
        names = {_bare(s) for s in [*a.option_strings, a.dest, a.metavar or ""]}
        if not (a.help or "").strip() or _bare(a.help) in names:
            problems.append(f"{command} {name}: no help text")
    out = option_specs(parser).get("--out")
    if writes and out is None and command not in NO_OUT:
        problems.append(f"{command}: writes files but has no --out")
    if out is not None:
        default = next(a.default for a in _visible(parser) if "--out" in a.option_strings)
        if default is not None and not str(default).startswith(f"{OUTPUT_ROOT}/"):
            problems.append(f"{command} --out: default {default!r} is not under {OUTPUT_ROOT}/")
    return problems


def check_agreement(specs: dict[str, dict[str, dict]], allowed=ALLOWED) -> tuple[list[str], set]:
    """Across commands ({command: option_specs}): each flag taken by several commands must agree
    on COMPARED, except the (flag, command) pairs of ``allowed``. -> (problems, allow-list entries
    that were needed: those whose command does differ from the others)."""
    by_flag: dict[str, dict[str, dict]] = defaultdict(dict)
    for command, opts in specs.items():
        for flag, spec in opts.items():
            if flag.startswith("-"):
                by_flag[flag][command] = spec
    problems, used = [], set()
    for flag, per in sorted(by_flag.items()):
        keys = COMPARED_PER_FLAG.get(flag, COMPARED)
        view = {c: tuple((k, s[k]) for k in keys) for c, s in per.items()}
        plain = {c: v for c, v in view.items() if (flag, c) not in allowed}
        if len(set(plain.values())) > 1:
            problems.append(f"{flag} differs between commands: "
                            + "; ".join(f"{c}: {dict(v)}" for c, v in plain.items()))
        reference = next(iter(plain.values()), None)
        used |= {(flag, c) for c, v in view.items() if (flag, c) in allowed and v != reference}
    return problems, used


def _doc_table(heading: str) -> list[list[str]]:
    """The rows of the first markdown table after ``heading`` in docs/cli.md, cells stripped."""
    text = DOC.read_text()
    body = text[text.index(heading):]
    rows = []
    for line in body.splitlines()[1:]:
        line = line.strip()
        if line.startswith("## "):
            break
        if line.startswith("|") and not set(line) <= set("|- "):
            rows.append([c.strip() for c in line.strip("|").split("|")])
        elif rows and not line.startswith("|"):
            break
    return rows[1:]                          # without the header row


def documented_commands() -> dict[str, dict]:
    """docs/cli.md's command table: {command: {"reads", "writes", "default"}}."""
    out = {}
    for first, reads, writes, default in _doc_table("## What each command reads and writes"):
        for name in re.findall(r"`([a-z-]+)`", first):
            out[name] = {"reads": reads, "writes": writes, "default": default}
    return out


def _parsers() -> dict[str, argparse.ArgumentParser]:
    return {n: importlib.import_module(COMMANDS[n][0]).build_parser() for n in ARGPARSE}


def _writes(doc: dict, command: str) -> bool:
    return doc[command]["writes"] != "nothing"


# -- the real commands --------------------------------------------------------------------------

def test_every_command_is_in_the_docs_table():
    assert set(documented_commands()) == set(COMMANDS)


@pytest.mark.parametrize("name", ARGPARSE)
def test_each_argparse_command_keeps_the_conventions(name):
    doc = documented_commands()
    parser = importlib.import_module(COMMANDS[name][0]).build_parser()
    assert check_parser(parser, name, _writes(doc, name)) == []
    assert parser.format_usage().startswith(f"usage: {PROG} {name}")
    default = next((a.default for a in _visible(parser) if "--out" in a.option_strings), None)
    if default is not None:                             # the page names the parser's default output
        assert f"`{default}`" in doc[name]["default"], (name, default)


def test_shared_flags_agree_but_for_the_documented_exceptions():
    problems, used = check_agreement({n: option_specs(p) for n, p in _parsers().items()})
    assert problems == []
    assert used == set(ALLOWED)           # no stale entry: each exception is one the commands need
    exceptions = _doc_table("The exceptions, each for a reason")
    listed = {(re.sub(r"`", "", flag), re.sub(r"`", "", cmd)) for flag, cmd, _ in exceptions}
    assert set(ALLOWED) <= listed and ("--out", "every command") in listed
    text = DOC.read_text()
    for command in NO_OUT:
        assert f"`{command}`" in text and "has no `--out`" in text


@pytest.mark.parametrize("name", ARGPARSE)
def test_main_parses_its_arguments_with_build_parser(name, monkeypatch):
    mod = importlib.import_module(COMMANDS[name][0])
    monkeypatch.setattr(mod, "build_parser", lambda: _Probe())
    with pytest.raises(_Used):
        mod.main(["--help"], command=name)


def stray_prints(source: str) -> list[str]:
    """print(...) calls whose text starts with "wrote" but that do not write to sys.stderr."""
    bad = []
    for node in ast.walk(ast.parse(source)):
        if not (isinstance(node, ast.Call) and getattr(node.func, "id", None) == "print" and node.args):
            continue
        first = node.args[0]
        head = first.values[0] if isinstance(first, ast.JoinedStr) and first.values else first
        text = head.value if isinstance(head, ast.Constant) and isinstance(head.value, str) else ""
        to_stderr = any(k.arg == "file" and ast.unparse(k.value) == "sys.stderr" for k in node.keywords)
        if text.lstrip().startswith("wrote") and not to_stderr:
            bad.append(f"line {node.lineno}: {ast.unparse(node)[:80]}")
    return bad


@pytest.mark.parametrize("name", list(dict.fromkeys(COMMANDS[n][0] for n in COMMANDS)))
def test_wrote_lines_go_to_stderr(name):
    path = ROOT / (name.replace(".", "/") + ".py")
    assert stray_prints(path.read_text()) == []


@pytest.mark.parametrize("flag", ["--help", "--help-full"])
@pytest.mark.parametrize("sub", LIGHTNING)
def test_lightning_help_starts_with_a_headline(sub, flag, capsys, monkeypatch):
    """--help: the headline and the options most runs set, under 100 lines; --help-full: the
    headline and LightningCLI's full listing."""
    monkeypatch.setenv("COLUMNS", "100")                 # argparse wraps at the terminal's width
    monkeypatch.setenv("WANDB_MODE", "offline")          # make_cli would set it for the whole session
    assert main([sub, flag]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith(f"usage: {PROG} {sub} ") and len(lines[0]) < 100
    from lit_symplan.cli.train import DESCRIPTIONS
    assert lines[1:4] == ["", DESCRIPTIONS[sub], ""]       # one line saying what it does
    assert any("--trainer.max_epochs" in line for line in lines)
    if flag == "--help":
        assert len(lines) < 100 and max(map(len, lines)) <= 100 and any("--help-full" in x for x in lines)
    else:
        assert len(lines) > 300 and any("--trainer.accumulate_grad_batches" in x for x in lines)


def test_short_help_names_only_options_the_full_listing_has(capsys, monkeypatch):
    """Every option of the short help is one of LightningCLI's (the data module's own arguments are
    its class's, listed by --data.help); a made-up option is caught (negative control)."""
    import inspect

    from lit_symplan.cli import train
    from lit_symplan.data import ExpertDataModule
    monkeypatch.setenv("COLUMNS", "100")
    monkeypatch.setenv("WANDB_MODE", "offline")
    assert main(["fit", "--help-full"]) == 0
    full = capsys.readouterr().out

    def missing(options):
        out = []
        for flags, _ in options:
            for flag in (f.split()[0] for f in flags.split(", ")):
                if flag.startswith("--data."):
                    ok = flag[len("--data."):] in inspect.signature(ExpertDataModule).parameters
                else:
                    ok = re.search(rf"(^|\s){re.escape(flag)}[\s,]", full, re.M) is not None
                if not ok:
                    out.append(flag)
        return out

    assert missing(train.SHORT_OPTIONS) == []
    assert missing([("--trainer.max_epoch N", ""), ("--data.rooot DIR", "")]) == ["--trainer.max_epoch",
                                                                                 "--data.rooot"]


# -- negative controls: the checkers flag what breaks a convention ------------------------------

class _Used(Exception):
    pass


class _Probe(argparse.ArgumentParser):
    def parse_args(self, *args, **kwargs):
        raise _Used


def _synthetic(steps_type=int, envs_help="environments, a range or list such as 250-299",
               seed_help="random seed of the planners", prog=f"{PROG} probe", out=True, out_default=None):
    ap = argparse.ArgumentParser(prog=prog)
    ap.add_argument("--steps", type=steps_type, default=8, help="integration steps of the sampler")
    ap.add_argument("--envs", default="250-299", help=envs_help)
    ap.add_argument("--seed", type=int, default=0, help=seed_help)
    if out:
        ap.add_argument("--out", default=out_default, help="output directory")
    return ap


def test_the_parser_check_flags_a_bad_parser():
    assert check_parser(_synthetic(), "probe", writes=True) == []          # control: a good one passes
    problems = check_parser(_synthetic(envs_help=None, seed_help="seed", prog="probe", out=False), "probe",
                            writes=True)
    assert problems == ["probe: prog is 'probe', not 'python -m lit_symplan probe'",
                        "probe --envs: no help text", "probe --seed: no help text",
                        "probe: writes files but has no --out"]
    assert check_parser(_synthetic(out_default="results/probe"), "probe", writes=True) == [
        "probe --out: default 'results/probe' is not under outputs/"]
    assert check_parser(_synthetic(out=False), "probe", writes=False) == []   # reads only: no --out needed


def test_the_agreement_check_flags_a_flag_of_another_type():
    real = {n: option_specs(p) for n, p in _parsers().items()}
    assert check_agreement({**real, "probe": option_specs(_synthetic())})[0] == []      # control
    problems, _ = check_agreement({**real, "probe": option_specs(_synthetic(steps_type=float))})
    assert len(problems) == 1 and problems[0].startswith("--steps differs between commands")
    assert "probe" in problems[0] and "float" in problems[0]
    problems, used = check_agreement(real, allowed={})                 # without the allow-list ...
    assert {p.split()[0] for p in problems} == {flag for flag, _ in ALLOWED} and used == set()


def test_the_stream_check_flags_a_wrote_line_on_stdout():
    assert stray_prints('import sys\nprint(f"wrote {x}", file=sys.stderr)\nprint("a table")\n') == []
    assert len(stray_prints('print(f"wrote {x}")\nprint("wrote it", file=None)\n')) == 2
