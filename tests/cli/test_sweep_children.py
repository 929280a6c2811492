"""A sweep's child dies with its sweep: killed with -9, the sweep leaves no fit training on in
its run directory (the child polls its parent pid, ``cli.parent_watch``)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

CHILD = ("import time, pathlib, sys; from lit_symplan.cli.parent_watch import watch_parent; "
         "assert watch_parent(); pathlib.Path(sys.argv[1]).write_text(str(__import__('os').getpid())); "
         "time.sleep(120)")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:                                         # a zombie (exited, not reaped) is dead
        return open(f"/proc/{pid}/stat").read().split()[2] != "Z"
    except OSError:
        return False


def _wait(cond, limit: float = 60.0) -> bool:
    end = time.monotonic() + limit
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.1)
    return cond()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reparenting to pid 1 is Linux's")
def test_a_child_of_a_killed_sweep_dies(tmp_path):
    """The parent runs the child the way sweep's execute does (the same environment entry)."""
    pid_file = tmp_path / "child.pid"
    parent_code = ("import os, subprocess, sys; from lit_symplan.cli.parent_watch import PARENT_ENV; "
                   "env = {**os.environ, PARENT_ENV: str(os.getpid())}; "
                   f"subprocess.call([sys.executable, '-c', {CHILD!r}, {str(pid_file)!r}], env=env)")
    parent = subprocess.Popen([sys.executable, "-c", parent_code], env={**os.environ})
    assert _wait(lambda: pid_file.exists() and pid_file.read_text())
    child = int(pid_file.read_text())
    assert _alive(child)
    parent.send_signal(signal.SIGKILL)
    parent.wait()
    assert _wait(lambda: not _alive(child)), "the sweep's child outlived its sweep"


def test_negative_control_without_the_entry_nothing_is_watched(monkeypatch):
    from lit_symplan.cli.parent_watch import PARENT_ENV, watch_parent
    monkeypatch.delenv(PARENT_ENV, raising=False)
    assert not watch_parent()
    monkeypatch.setenv(PARENT_ENV, str(os.getppid() + 12345))      # a grandchild: not its sweep
    assert not watch_parent()


def test_sweep_gives_its_children_its_pid(tmp_path):
    from lit_symplan.cli.parent_watch import PARENT_ENV
    from lit_symplan.cli.sweep import Run, execute
    run_dir = tmp_path / "world" / "seed0"
    fit = [sys.executable, "-c", f"import os, pathlib; d = pathlib.Path({str(run_dir)!r}); "
           f"(d / 'env.txt').write_text(os.environ[{PARENT_ENV!r}]); (d / 'last.ckpt').write_text('x')"]
    ev = [sys.executable, "-c", f"import pathlib; (pathlib.Path({str(run_dir / 'eval')!r}) / 'metrics.json')"
          ".write_text('{}')"]
    assert execute(Run("world", 0, run_dir, fit, {"eval": ev}))["status"] == "ok"
    assert (run_dir / "env.txt").read_text() == str(os.getpid())


def test_the_sweep_never_takes_an_end_of_epoch_version_for_the_best(tmp_path):
    """An orphan's last-v1.ckpt beside the run's files is an end-of-epoch state, never "best"; the
    final state is the furthest trained one, whatever its name (as --ckpt_path last picks it)."""
    import torch

    from lit_symplan.cli.sweep import find_checkpoint
    d = tmp_path / "run" / "v" / "checkpoints"
    d.mkdir(parents=True)
    for t, (name, step) in enumerate([("best-001-8.ckpt", 8), ("last.ckpt", 8), ("last-v1.ckpt", 12)]):
        torch.save({"state_dict": {}, "global_step": step, "epoch": step // 4}, d / name)
        os.utime(d / name, (1000 + t, 1000 + t))
    assert find_checkpoint(tmp_path / "run").name == "best-001-8.ckpt"
    assert find_checkpoint(tmp_path / "run", "last").name == "last-v1.ckpt"
    os.utime(d / "last.ckpt", (5000, 5000))                         # newer on disk, less trained
    assert find_checkpoint(tmp_path / "run", "last").name == "last-v1.ckpt"
