"""The cache of :class:`~stiffpose.job.tables.MoveTables`' candidate-pair tables, bounded in bytes.

The first hole order asks for the :data:`~stiffpose.job.tables.NEAR` nearest holes' pairs of every
hole — 12 × 1000 tables of ~96 × 96 float64 (74 kB) on a 1000-hole job, ~0.9 GB if all were kept to the
end of the planning (twice, with the alternative plan's tables).  The least recently used tables are
dropped beyond :data:`PAIR_BYTES` and computed again when asked for (the same closed form: the same
values, so the same order, choice and cycle)."""

from __future__ import annotations

import math
from collections import OrderedDict

#: the bytes of pair tables kept at most: a ladder over 1000 holes of ~96 candidates each asks for
#: ~74 MB of them (one table per consecutive pair), so each round after the first finds most in the cache
PAIR_BYTES = 128 * 2 ** 20


class PairCache(OrderedDict):
    """A dict of arrays that drops its least recently used entries beyond ``max_bytes`` (their ``nbytes``;
    None: no bound).

    >>> import numpy as np
    >>> c = PairCache(16); c[1] = np.zeros(1); c[2] = np.zeros(1); _ = c[1]; c[3] = np.zeros(1)
    >>> sorted(c), c.nbytes
    ([1, 3], 16)
    """

    def __init__(self, max_bytes: int | None = PAIR_BYTES):
        super().__init__()
        self.max_bytes, self.nbytes = math.inf if max_bytes is None else int(max_bytes), 0

    def __getitem__(self, key):
        v = super().__getitem__(key)
        self.move_to_end(key)
        return v

    def __setitem__(self, key, value):
        if key in self:
            self.nbytes -= super().__getitem__(key).nbytes
        super().__setitem__(key, value)
        self.move_to_end(key)
        self.nbytes += value.nbytes
        while self.nbytes > self.max_bytes and len(self) > 1:
            _, old = self.popitem(last=False)
            self.nbytes -= old.nbytes
