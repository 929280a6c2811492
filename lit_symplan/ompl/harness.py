"""OMPL's own benchmark harness (``ompl.tools.Benchmark``) on our held-out problems: one OMPL
experiment per problem, our learned planner beside OMPL's planners, each run timed and
recorded by OMPL; the logs read by OMPL's ``readBenchmarkLog`` into the database Planner Arena
opens.

Per problem: a SimpleSetup on our OMPL space with our checks of its scene (``scene_setup``),
start and goal set, ``Benchmark(ss, experiment)`` with ``LearnedPlanner`` and the baselines
(OMPL class names), experiment properties ``environment`` / ``pair`` / ``query``,
``Request(time_limit, memory, runs, displayProgress=False, saveConsoleOutput=False, simplify)``;
the log OMPL writes is then given what the wheel's bindings cannot pass to OMPL (docs/ompl.md):

- the learned planner's settings as its common properties (OMPL takes a planner's parameters
  from ``params()``, which a Python planner cannot declare in this wheel);
- per run of the learned planner, ``stage ENUM`` (learned | repair | fallback | none, an enum
  declared in the log's header) and ``checked samples INTEGER`` (a post-run event's run
  properties are a copy in this wheel, so they are added to the log afterwards).

The learned planner's rng is seeded by (seed, query) before a problem's runs, so its first run is
``evaluate --planner hybrid``'s query (``Hybrid.plan`` with the same rng): ``first_runs`` keeps
each problem's first path and stage for that comparison.
"""
from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from ompl import geometric as og
from ompl import tools as ot

from .checkers import scene_setup
from .params import fallback_planners
from .planner import LearnedPlanner
from .states import writer

BASELINES = ("RRTConnect", "PRM", "BITstar")
STAGES = ("learned", "repair", "fallback", "none")
DEFAULT_MEMORY_MB = 4096.0


def check_baselines(names) -> tuple[str, ...]:
    known = [n for n in fallback_planners() if n != "none"]
    for n in names:
        if n not in known:
            raise ValueError(f"unknown OMPL planner {n!r} (the wheel has {known})")
    return tuple(names)


def problem_setup(space, scene, problem):
    """-> (SimpleSetup with our checks of ``scene`` and the problem's start and goal, checker)."""
    ss, checker = scene_setup(space, scene)
    si, write = ss.getSpaceInformation(), writer(space)
    s, g = si.allocState(), si.allocState()
    write(s, np.asarray(problem.start, np.float64))
    write(g, np.asarray(problem.goal, np.float64))
    ss.setStartAndGoalStates(s, g)
    return ss, checker


@dataclass
class ProblemRuns:
    """One problem's benchmark: the log text, and our planner's runs (stage, path)."""
    log: str
    stages: list = field(default_factory=list)
    paths: list = field(default_factory=list)


def benchmark_problem(hybrid, space, scene, problem, query: int, *, baselines=BASELINES, runs: int = 1,
                      time_limit: float = 10.0, memory_mb: float = DEFAULT_MEMORY_MB, seed: int = 0,
                      experiment: str = "lit_symplan", simplify: bool = False, settings=None,
                      name: str = "lit_symplan") -> ProblemRuns:
    """Run OMPL's Benchmark on one problem -> ProblemRuns (see the module docstring)."""
    if runs < 1 or not time_limit > 0 or not memory_mb > 0:
        raise ValueError(f"need runs >= 1, time_limit > 0 and memory_mb > 0, got {runs}, {time_limit}, "
                         f"{memory_mb}")
    baselines = check_baselines(baselines)
    ss, checker = problem_setup(space, scene, problem)
    si = ss.getSpaceInformation()
    ours = LearnedPlanner(si, hybrid, scene, name=name, seed=seed, **(settings or {}))
    ours.rng = np.random.default_rng([int(seed), int(query)])
    bench = ot.Benchmark(ss, experiment)
    bench.addPlanner(ours)
    for b in baselines:
        bench.addPlanner(getattr(og, b)(si))
    for key, value in (("environment", problem.env_index), ("pair", problem.pair_index), ("query", query)):
        bench.addExperimentParameter(key, "INTEGER", str(int(value)))
    out = ProblemRuns("")

    def post_run(planner, run) -> None:
        if isinstance(planner, LearnedPlanner):
            out.stages.append((planner.info.get("stage", "none"), planner.info.get("checked", 0)))
            out.paths.append(None if planner.solution is None else planner.solution.copy())

    bench.setPostRunEvent(post_run)
    bench.benchmark(ot.Request(float(time_limit), float(memory_mb), int(runs), 0.05, False, False,
                               bool(simplify)))
    fd, tmp = tempfile.mkstemp(suffix=".log")
    os.close(fd)
    try:
        if not bench.saveResultsToFile(tmp):
            raise RuntimeError("OMPL's Benchmark wrote no results")
        text = Path(tmp).read_text()
    finally:
        os.unlink(tmp)
    out.log = annotate_log(text, f"geometric_{name}", ours.params().getParams(), out.stages)
    return out


def annotate_log(text: str, planner: str, settings: dict, stages: list) -> str:
    """The log with ``planner``'s settings added to its common properties, and its runs given
    ``stage ENUM`` and ``checked samples INTEGER`` (stages: (stage, checked) per run, in order)."""
    lines = text.splitlines()
    at = next((i for i, line in enumerate(lines) if line.endswith((" enum type", " enum types"))), None)
    if at is None:
        raise ValueError("not an OMPL benchmark log: no enum line")
    lines[at] = f"{int(lines[at].split()[0]) + 1} enum types"
    lines.insert(at + 1, "stage|" + "|".join(STAGES))
    try:
        i = lines.index(planner)
    except ValueError:
        raise ValueError(f"planner {planner!r} is not in the log") from None
    n_common = int(lines[i + 1].split()[0])
    common = dict(line.split(" = ", 1) for line in lines[i + 2:i + 2 + n_common])
    common.update(settings)
    block = [f"{len(common)} common properties"] + [f"{k} = {v}" for k, v in sorted(common.items())]
    lines[i + 1:i + 2 + n_common] = block
    j = i + 1 + len(block)
    n_props = int(lines[j].split()[0])
    lines[j] = f"{n_props + 2} properties for each run"
    lines[j + 1 + n_props:j + 1 + n_props] = ["stage ENUM", "checked samples INTEGER"]
    k = j + 3 + n_props
    n_runs = int(lines[k].split()[0])
    if n_runs != len(stages):
        raise ValueError(f"{planner}: {n_runs} runs in the log, {len(stages)} recorded")
    for r, (stage, checked) in enumerate(stages):
        lines[k + 1 + r] += f"{STAGES.index(stage)}; {int(checked)}; "
    return "\n".join(lines) + "\n"
