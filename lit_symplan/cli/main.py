"""`python -m lit_symplan <command> ...`: one module per command under lit_symplan/cli/.

The dispatcher only maps names to modules, so each command's imports (lightning, ompl, ray)
load only when that command runs. Every command exits non-zero with a one-line reason on bad
input (ValueError / FileNotFoundError are turned into `error: ...`). The conventions every
command follows (--out, one default output root, one meaning per flag, stdout / stderr) are
docs/cli.md's, checked by tests/cli/test_conventions.py.
"""
from __future__ import annotations

import importlib
import sys

OUTPUT_ROOT = "outputs"     # where a command's default output goes (docs/cli.md)

COMMANDS = {
    "fit": ("lit_symplan.cli.train", "train a learned planner (LightningCLI)"),
    "validate": ("lit_symplan.cli.train", "validate a learned planner (LightningCLI)"),
    "test": ("lit_symplan.cli.train", "test a learned planner (LightningCLI)"),
    "generate": ("lit_symplan.cli.generate", "generate expert shards"),
    "evaluate": ("lit_symplan.cli.evaluate", "evaluate a planner on held-out problems"),
    "compare": ("lit_symplan.cli.compare", "paired bootstrap between results files"),
    "compare-planners": ("lit_symplan.cli.compare_planners", "hybrid vs classical planners, interleaved"),
    "report": ("lit_symplan.cli.report", "tables and figures in the paper's layout"),
    "show": ("lit_symplan.cli.show", "interactive 3D view of a results query"),
    "sweep": ("lit_symplan.cli.sweep", "run a grid of cells x seeds"),
    "export-ompl": ("lit_symplan.cli.export_ompl", "OMPL benchmark log (Planner Arena) of results files"),
    "ompl-benchmark": ("lit_symplan.cli.ompl_benchmark", "OMPL's harness: learned planner vs OMPL's"),
    "couplings": ("lit_symplan.cli.couplings", "a trained planner's couplings for reflow distillation"),
    "quickstart": ("lit_symplan.cli.quickstart", "the README's main job on a small default"),
    "presets": ("lit_symplan.cli.presets", "list the YAML presets shipped in the package"),
    "checkpoints": ("lit_symplan.cli.checkpoints", "list the shipped checkpoints with their level"),
}


def usage() -> str:
    lines = ["usage: python -m lit_symplan <command> [options]", "", "commands:"]
    lines += [f"  {name:<12} {desc}" for name, (_, desc) in COMMANDS.items()]
    lines += ["", "the rigid body (SE(3)) shares every command: its cells and data presets name it",
              "(configs/cells/rigid/*.yaml, configs/data/rigid_*.yaml); evaluate --domain rigid",
              "picks its classical planners (geodesic, expert)", "",
              "run `python -m lit_symplan <command> --help` for a command's options"]
    return "\n".join(lines)


class UsageError(ValueError):
    """A command line argparse refuses, as one line (argparse would print usage, then exit)."""


def _one_line_error(parser, message: str):
    raise UsageError(f"{parser.prog.split()[-1]}: {message} (see {parser.prog} --help)")


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(usage())
        return 0
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"error: unknown command {name!r}; the commands: {', '.join(COMMANDS)} "
              f"(python -m lit_symplan --help)", file=sys.stderr)
        return 2
    import argparse
    error, argparse.ArgumentParser.error = argparse.ArgumentParser.error, _one_line_error
    try:                                                # every command's argparse error: one line
        rc = importlib.import_module(COMMANDS[name][0]).main(rest, command=name)
    except (ValueError, FileNotFoundError, KeyError) as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        print(f"error: {msg}", file=sys.stderr)
        return 2
    finally:
        argparse.ArgumentParser.error = error
    return int(rc or 0)


if __name__ == "__main__":
    sys.exit(main())
