"""A child a sweep starts (its fit, its evaluations) dies with the sweep.

``sweep`` puts its own pid in the child's environment (``PARENT_ENV``); ``watch_parent`` in the
child polls its parent pid, and once the sweep is gone (killed with -9: the child was reparented)
sends itself SIGTERM (a fit stops as Lightning stops on SIGTERM, its last end-of-epoch state kept),
then SIGKILL if it is still alive a grace period later. So a rerun sweep never finds an orphaned
fit still training in the run directory it is about to use (the fit's lock would refuse it).
"""
from __future__ import annotations

import os
import signal
import threading
import time

PARENT_ENV = "LIT_SYMPLAN_SWEEP_PARENT"
POLL_SECONDS = 0.5
GRACE_SECONDS = 30.0


def _watch(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(POLL_SECONDS)
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(GRACE_SECONDS)
    os.kill(os.getpid(), signal.SIGKILL)


def watch_parent() -> bool:
    """Start the watch when this process was started by a sweep (``PARENT_ENV`` names the pid of
    this process's parent); True if it watches. A process further down (the variable inherited
    by a grandchild) is not watched; one already orphaned (parent pid 1) ends at once."""
    raw = os.environ.get(PARENT_ENV)
    if not raw or not raw.isdigit():
        return False
    if os.getppid() != int(raw) and os.getppid() != 1:
        return False
    threading.Thread(target=_watch, args=(int(raw),), daemon=True, name="sweep-parent-watch").start()
    return True
