"""`python -m lit_symplan <command> ...`: one module per command under lit_symplan/cli/.

The dispatcher only maps names to modules, so each command's imports (lightning, ompl, ray)
load only when that command runs. Every command exits non-zero with a one-line reason on bad
input (ValueError / FileNotFoundError are turned into `error: ...`).
"""
from __future__ import annotations

import importlib
import sys

COMMANDS = {
    "fit": ("lit_symplan.cli.train", "train a learned planner (LightningCLI)"),
    "validate": ("lit_symplan.cli.train", "validate a learned planner (LightningCLI)"),
    "test": ("lit_symplan.cli.train", "test a learned planner (LightningCLI)"),
    "generate": ("lit_symplan.cli.generate", "generate expert shards"),
    "evaluate": ("lit_symplan.cli.evaluate", "evaluate a planner on held-out problems"),
    "compare": ("lit_symplan.cli.compare", "paired bootstrap between results files"),
    "report": ("lit_symplan.cli.report", "tables and figures in the paper's layout"),
    "show": ("lit_symplan.cli.show", "interactive 3D view of a results query"),
    "sweep": ("lit_symplan.cli.sweep", "run a grid of cells x seeds"),
    "export-ompl": ("lit_symplan.cli.export_ompl", "OMPL benchmark log (Planner Arena) of results files"),
    "quickstart": ("lit_symplan.cli.quickstart", "the README's main job on a small default"),
}


def _rigid_route(name: str, rest: list[str]):
    """The SE(3) rigid-body domain (lit_symplan.rigid) shares the command names: a rigid cell
    config (configs/cells/rigid/...), a rigid data preset (configs/data/rigid_*.yaml) or
    `--domain rigid` sends the command to the rigid module. Returns (module_main, argv) or None."""
    rigid_cfg = any("cells/rigid/" in a for a in rest)
    if name in ("fit", "validate", "test") and rigid_cfg:
        from ..rigid.train import main as rmain
        return rmain, [name] + rest
    if name == "generate" and any("data/rigid_" in a for a in rest):
        from ..rigid.generate import main as rmain
        return rmain, rest
    if "--domain" in rest:
        i = rest.index("--domain")
        if i + 1 >= len(rest) or rest[i + 1] not in ("pointmass", "rigid"):
            raise ValueError("--domain takes 'pointmass' or 'rigid'")
        domain, rest2 = rest[i + 1], rest[:i] + rest[i + 2:]
        if domain == "rigid":
            if name != "evaluate":
                raise ValueError(f"--domain rigid is for evaluate; {name} picks the domain from its config")
            from ..rigid.evaluate import main as rmain
            return rmain, rest2
        return None, rest2
    return None


def usage() -> str:
    lines = ["usage: python -m lit_symplan <command> [options]", "", "commands:"]
    lines += [f"  {name:<12} {desc}" for name, (_, desc) in COMMANDS.items()]
    lines += ["", "rigid body (SE(3)): fit/test with configs/cells/rigid/*.yaml, generate with",
              "configs/data/rigid_*.yaml, evaluate --domain rigid (--planner geodesic|expert | --ckpt C)",
              "", "run `python -m lit_symplan <command> --help` for a command's options"]
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(usage())
        return 0
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"error: unknown command {name!r}\n\n{usage()}", file=sys.stderr)
        return 2
    try:
        routed = _rigid_route(name, rest)
        if routed is not None and routed[0] is not None:
            rc = routed[0](routed[1])
        else:
            if routed is not None:
                rest = routed[1]
            module = importlib.import_module(COMMANDS[name][0])
            rc = module.main(rest, command=name)
    except (ValueError, FileNotFoundError, KeyError) as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        print(f"error: {msg}", file=sys.stderr)
        return 2
    return int(rc or 0)


if __name__ == "__main__":
    sys.exit(main())
