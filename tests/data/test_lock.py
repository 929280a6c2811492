"""One writer per output root: a second `generate` on a root is refused in one line naming the
first, before it writes anything; a crashed holder never leaves the lock behind."""
from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest
from gen_helpers import shard_files, toy_config

from lit_symplan.cli.main import main as cli
from lit_symplan.data.generate import generate
from lit_symplan.data.lock import OutputLocked, lock_path, output_lock, read_holder


def test_a_second_taker_is_refused_naming_the_holder(tmp_path):
    with output_lock(tmp_path, "evaluate --out"):
        assert read_holder(tmp_path)["pid"] == os.getpid()
        with pytest.raises(OutputLocked) as err:
            with output_lock(tmp_path, "generate"):
                pass
    msg = str(err.value)
    assert "\n" not in msg and f"`evaluate --out` (pid {os.getpid()}" in msg
    with output_lock(tmp_path, "generate"):               # control: released, so it can be taken
        assert read_holder(tmp_path)["command"] == "generate"
    assert read_holder(tmp_path) == {}                     # nobody holds it


def test_two_generate_runs_on_one_root(tmp_path, capsys):
    """The second run fails before it writes a manifest, a chunk or a shard; then runs fine."""
    out = tmp_path / "out"
    with output_lock(out, "generate"):
        with pytest.raises(OutputLocked, match=r"is being written by `generate` \(pid"):
            generate(toy_config(), out=out, progress=False)
        cfg_file = tmp_path / "toy.yaml"
        cfg_file.write_text("seed: 0\nsplits: {train: '0-1'}\npairs_per_env: 2\nruns_per_pair: 1\n"
                            "planner: expert\n")
        assert cli(["generate", "--config", str(cfg_file), "--out", str(out), "--no-progress"]) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and "being written by `generate`" in err
        assert sorted(p.name for p in out.iterdir()) == [lock_path(out).name]    # nothing written
    s = generate(toy_config(), out=out, progress=False)    # control: the lock is free again
    assert s.manifest["complete"] and shard_files(out)


def test_a_killed_holder_leaves_no_stale_lock(tmp_path):
    code = ("import sys, time\nfrom lit_symplan.data.lock import output_lock\n"
            "with output_lock(sys.argv[1], 'generate'):\n"
            "    print('held', flush=True)\n    time.sleep(600)\n")
    proc = subprocess.Popen([sys.executable, "-c", code, str(tmp_path)], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "held"
        with pytest.raises(OutputLocked, match=f"pid {proc.pid}"):         # held by a live process
            with output_lock(tmp_path, "generate"):
                pass
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert read_holder(tmp_path)["pid"] == proc.pid          # the file still names the dead holder ...
    with output_lock(tmp_path, "generate"):                   # ... but the kernel dropped its lock
        assert read_holder(tmp_path)["pid"] == os.getpid()
