"""Process pools that start clean: ``forkserver`` where the platform has it, else ``spawn``.

A plain ``fork`` after rich's refresh thread (progress bars) or a BLAS thread
pool has started copies their locks mid-use; the workers of stiffpose never
inherit the parent's threads.

>>> pool_context().get_start_method() in ("forkserver", "spawn")
True
"""

from __future__ import annotations

import multiprocessing


def pool_context():
    """The multiprocessing context every stiffpose process pool uses."""
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
