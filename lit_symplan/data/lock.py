"""An exclusive lock on an output root, so two commands never write one directory at once.

    with output_lock(out, "generate"):
        ...                              # every write under out

The lock is ``fcntl.flock(LOCK_EX | LOCK_NB)`` on ``<root>/.lock``: the kernel drops it when
the holder's process ends in any way (exit, exception, SIGKILL), so a lock can never be left
stale by a crash, and the file that remains is harmless (it is reused, never deleted: deleting
it would let two processes lock two different files of one name). While held, the file names
the holder (command, pid, host, start time), which the refusal quotes. A second taker gets a
one-line ``OutputLocked`` (a ValueError) before it writes anything; a root that cannot be
made a directory (a file in its place, no permission) is a one-line ValueError too.

flock is per open file, not per process: a second ``output_lock`` on the same root in the same
process is refused too, as it should be. On filesystems without flock (some network mounts)
the lock cannot be taken and that is said in one line rather than run unprotected.
"""
from __future__ import annotations

import errno
import fcntl
import json
import os
import socket
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

LOCK_NAME = ".lock"


class OutputLocked(ValueError):
    """Another process (or another open of this process) holds the output root's lock."""


def lock_path(root) -> Path:
    return Path(root) / LOCK_NAME


def read_holder(root) -> dict:
    """What the lock file says of its holder ({} when unreadable or empty)."""
    try:
        return json.loads(lock_path(root).read_text() or "{}")
    except (OSError, ValueError):
        return {}


def describe(holder: dict) -> str:
    if not holder:
        return "another process"
    return (f"`{holder.get('command', '?')}` (pid {holder.get('pid', '?')} on {holder.get('host', '?')}, "
            f"since {holder.get('since', '?')})")


@contextmanager
def output_lock(root, command: str) -> Iterator[Path]:
    """Hold the exclusive lock on ``root`` (created if absent) for the body; yields root.

    command: what takes it, quoted to whoever is refused (e.g. "generate", "evaluate --out").
    Raises OutputLocked naming the holder when the root is locked already.
    """
    root = Path(root)
    try:
        root.mkdir(parents=True, exist_ok=True)
        fd = os.open(lock_path(root), os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:            # a file in the way, no permission, a read-only filesystem
        why = "it is a file, not a directory" if root.exists() and not root.is_dir() else \
            os.strerror(exc.errno) if exc.errno else str(exc)
        raise ValueError(f"{command}: cannot write under {root} ({why}); name another output "
                         f"directory") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise OutputLocked(f"{root} is being written by {describe(read_holder(root))}: wait for it "
                                   f"to finish or use another output directory") from None
            raise OutputLocked(f"cannot lock {lock_path(root)} ({os.strerror(exc.errno)}): this filesystem "
                               "does not support flock; use a local output directory") from None
        holder = {"command": command, "pid": os.getpid(), "host": socket.gethostname(),
                  "since": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps(holder).encode(), 0)
        try:
            yield root
        finally:
            os.ftruncate(fd, 0)                 # nobody holds it now; the kernel lock goes with close
    finally:
        os.close(fd)
