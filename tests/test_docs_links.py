"""The README and docs/ are checked against the package: every relative link resolves, and every
`python -m lit_symplan <command> ...` they show names a command that exists, with flags that
command has (argparse commands: their parser's options; fit / validate / test: LightningCLI's
sections, and every --config file a preset or a file of the repository)."""
from __future__ import annotations

import importlib
import re
import shlex
from pathlib import Path

import pytest

from lit_symplan.cli.main import COMMANDS

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
PREFIX = "python -m lit_symplan "
TRAINING = {"fit", "validate", "test"}
# LightningCLI's options: the sections and the top-level keys a fit command line may set
TRAINING_FLAGS = re.compile(r"--(config|print_config|seed_everything|ckpt_path|help|"
                            r"(trainer|model|data|run|checkpoint|optimizer|lr_scheduler)\.[\w.]+)$")


def _id(p: Path) -> str:
    return str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else p.name


def links(doc: Path):
    """(line number, target) of every markdown link that is not a URL or an anchor."""
    for i, line in enumerate(doc.read_text().splitlines(), 1):
        for target in LINK.findall(line):
            if not re.match(r"^[a-z]+:", target) and not target.startswith("#"):
                yield i, target


@pytest.mark.parametrize("doc", DOCS, ids=_id)
def test_every_relative_link_resolves(doc):
    broken = [f"{_id(doc)}:{i}: {t}" for i, t in links(doc) if not (doc.parent / t.split("#")[0]).exists()]
    assert not broken, "broken links:\n" + "\n".join(broken)


def command_lines(doc: Path):
    """(line number, the command's text) of every `python -m lit_symplan ...` the page shows: in
    code blocks (continuation lines joined, comments cut) and inline code."""
    lines = doc.read_text().splitlines()
    i = 0
    while i < len(lines):
        line, start = lines[i], i + 1
        at = line.find(PREFIX)
        if at < 0:
            i += 1
            continue
        text = line[at:]
        inline = re.findall(r"`(" + PREFIX + r"[^`]*)`", line)
        if inline:
            yield from ((start, t) for t in inline)
            i += 1
            continue
        while text.rstrip().endswith("\\") and i + 1 < len(lines):
            i += 1
            text = text.rstrip()[:-1] + " " + lines[i].strip()
        yield start, re.sub(r"\s#.*$", "", text)
        i += 1


def _flags(text: str) -> tuple[str, list[str]]:
    """(command, the --flags) of one command line; optional brackets and alternatives dropped."""
    words = shlex.split(re.sub(r"[\[\]]", " ", text.replace("<", "").replace(">", "")), posix=True)
    command = words[3]
    flags = [w.split("=")[0] for w in words[4:] if w.startswith("--") and w != "--"]
    return command, flags


def _configs(text: str) -> list[str]:
    words = shlex.split(re.sub(r"[\[\]]", " ", text), posix=True)
    return [words[i + 1] for i, w in enumerate(words[:-1]) if w in ("--config", "-c")]


def _config_exists(name: str) -> bool:
    from lit_symplan.presets import packaged_preset
    return "<" in name or (ROOT / name).is_file() or packaged_preset(name) is not None


def _parser_options(command: str) -> set[str]:
    parser = importlib.import_module(COMMANDS[command][0]).build_parser()
    return {o for a in parser._actions for o in a.option_strings}


def problems_of(doc: Path) -> list[str]:
    out = []
    for i, text in command_lines(doc):
        where = f"{_id(doc)}:{i}: {text[:70]}"
        try:
            command, flags = _flags(text)
        except (ValueError, IndexError) as exc:
            out.append(f"{where} (does not parse: {exc})")
            continue
        if command in ("-h", "--help", "help") or text[len(PREFIX):].startswith("<"):
            continue                                     # the usage line itself: `<command> [options]`
        if command not in COMMANDS:
            out.append(f"{where} (no command {command!r})")
            continue
        if command in TRAINING:
            bad = [f for f in flags if not TRAINING_FLAGS.match(f)]
            bad += [f"--config {c} (no such preset or file)" for c in _configs(text) if not _config_exists(c)]
        else:
            known = _parser_options(command)
            bad = [f for f in flags if f not in known]
        if bad:
            out.append(f"{where} (no such option: {', '.join(bad)})")
    return out


@pytest.mark.parametrize("doc", DOCS, ids=_id)
def test_every_command_shown_exists_with_its_flags(doc):
    problems = problems_of(doc)
    assert not problems, "\n".join(problems)


def test_the_checks_catch_a_wrong_command_a_wrong_flag_and_a_broken_link(tmp_path):
    bad = tmp_path / "bad.md"
    bad.write_text("See [the page](nowhere.md) and [this](bad.md).\n\n```bash\n"
                   "python -m lit_symplan evaluate --nope 1 \\\n    --out x   # a comment --also-not\n"
                   "python -m lit_symplan evalute --out x\n"
                   "python -m lit_symplan fit --config configs/cells/world.yaml --trainer.max_epochs 2\n"
                   "python -m lit_symplan fit --traner.max_epochs 2 --config configs/cells/nope.yaml\n```\n"
                   "Inline: `python -m lit_symplan report runs/a --out o` and "
                   "`python -m lit_symplan report --outt o`.\n")
    assert [t for _, t in links(bad)] == ["nowhere.md", "bad.md"]
    assert [(i, _flags(t)) for i, t in command_lines(bad)] == [
        (4, ("evaluate", ["--nope", "--out"])), (6, ("evalute", ["--out"])),
        (7, ("fit", ["--config", "--trainer.max_epochs"])), (8, ("fit", ["--traner.max_epochs", "--config"])),
        (10, ("report", ["--out"])), (10, ("report", ["--outt"]))]
    problems = problems_of(bad)
    assert len(problems) == 4
    assert "no such option: --nope" in problems[0] and "no command 'evalute'" in problems[1]
    assert "--traner.max_epochs" in problems[2] and "--outt" in problems[3]
    assert "configs/cells/nope.yaml (no such preset" in problems[2] and "world.yaml" not in "".join(problems)
