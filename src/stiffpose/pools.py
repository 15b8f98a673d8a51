"""Process pools that start clean and never outlive their run.

``forkserver`` where the platform has it, else ``spawn``: a plain ``fork`` after rich's refresh thread
(progress bars) or a BLAS thread pool has started copies their locks mid-use; the workers of stiffpose
never inherit the parent's threads.  Each worker watches the process that made the pool (a daemon
thread, twice a second) and exits when it is gone; the forkserver and the resource tracker follow once
their workers are gone — so a run that is killed (``kill -9``, a closed terminal) leaves no process
behind (tests/test_pools.py).  A forkserver's worker is its child, not the main process's, so the
kernel's parent-death signal alone (also requested, Linux) would not reach it.

>>> pool_context().get_start_method() in ("forkserver", "spawn")
True
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from concurrent.futures import ProcessPoolExecutor

#: Linux prctl option: the signal a process gets when its parent dies
PR_SET_PDEATHSIG = 1


def pool_context():
    """The multiprocessing context every stiffpose process pool uses."""
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


def _gone(pid: int) -> bool:
    """Process ``pid`` has exited (or is a zombie waiting to be reaped)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:                        # pragma: no cover - another user's process: alive
        return False
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] == "Z"
    except (OSError, IndexError):                  # pragma: no cover - no /proc: trust os.kill
        return False


def die_with_parent(owner: int | None = None) -> None:
    """Worker initializer: exit when the process ``owner`` (a pid: the one that made the pool) is gone,
    and ask the kernel (Linux) for SIGTERM when the worker's own parent dies."""
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
    except (OSError, AttributeError):              # pragma: no cover - not Linux
        pass
    if owner is None:
        return
    import threading
    import time

    def watch():
        while not _gone(owner):
            time.sleep(0.5)
        os._exit(1)
    threading.Thread(target=watch, name="stiffpose-owner-watch", daemon=True).start()


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A :class:`~concurrent.futures.ProcessPoolExecutor` of ``workers`` processes in the clean context,
    each dying with its parent."""
    return ProcessPoolExecutor(max_workers=workers, mp_context=pool_context(), initializer=die_with_parent,
                               initargs=(os.getpid(),))
