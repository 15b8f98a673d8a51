"""A killed run leaves no worker process behind (issue: interrupted runs left their pool workers
alive for minutes): start the bundled placement, wait for its workers, kill -9 the main process, and
watch every descendant disappear."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest


def _children() -> dict[int, int]:
    """pid → parent pid of every process (Linux /proc)."""
    out = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                out[int(d.name)] = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                pass
    return out


def _descendants(pid: int) -> set[int]:
    tree, found, todo = _children(), set(), [pid]
    while todo:
        p = todo.pop()
        kids = [c for c, pp in tree.items() if pp == p]
        found.update(kids)
        todo += kids
    return found


def _alive(pid: int) -> bool:
    try:
        return (Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]) != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs Linux /proc")
def test_killed_run_leaves_no_worker(tmp_path):
    proc = subprocess.Popen([sys.executable, "-c", "from stiffpose.cli import main; main()", "solve", "worktable_placement", "--workers", "2",
                             "--out", str(tmp_path), "--json"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline, kids = time.time() + 60, set()
        while time.time() < deadline and len(kids) < 3:           # the forkserver and two workers
            kids = _descendants(proc.pid)
            time.sleep(0.2)
        assert len(kids) >= 3, "the pool did not start"
        time.sleep(1.0)
        kids = _descendants(proc.pid)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        deadline = time.time() + 20
        while time.time() < deadline and any(_alive(k) for k in kids):
            time.sleep(0.2)
        left = [k for k in kids if _alive(k)]
        assert not left, f"still running after 20 s: {left}"
    finally:
        if proc.poll() is None:
            proc.kill()
