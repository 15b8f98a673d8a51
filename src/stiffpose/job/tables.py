"""The move costs between the job's candidate postures (:class:`MoveTables`): the move times of every
pair of two holes' candidates, computed when an order or a ladder first asks for them and kept within a
bound, the configuration changes and their cost, the moves from and to home, the blocked candidates, and
the hole-level cost matrix of the order (:meth:`MoveTables.hole_costs`)."""

from __future__ import annotations

import numpy as np

from stiffpose.job.pair_cache import PAIR_BYTES, PairCache
from stiffpose.job.timing import MotionLimits, kernel_constants, least_cost, move_times


#: hole-level costs for the first order: the best candidate pair towards this many nearest holes (by the
#: optima's move times), the optima's move time towards the others
NEAR = 12


class MoveTables:
    """Move costs between candidates, computed when first needed and kept: ``times(a, b) (K_a, K_b)`` [s]
    the move times between holes a and b, ``flips(a, b)`` 1 where the branch changes, ``pair(a, b)`` the
    cost (time + ``flip_cost`` × flip); ``home(a)`` the costs (to, from) home ``(K_a,)`` each
    (``home_times``, ``home_flips``: their parts; ``home_branch`` None: home is in no branch, its moves
    never count as a change); ``blocked`` candidates ``(a, i)`` read as ∞.  Only the pairs an order or a
    ladder asks for are ever computed (not K²N²), and a pair once: ``times(b, a)`` is
    ``times(a, b)`` transposed (rest-to-rest times depend on ``|q_b − q_a|``, the same floats either way).
    The pair tables kept are at most ``max_bytes`` (least recently used dropped and computed again:
    :class:`~stiffpose.job.pair_cache.PairCache`; None: all kept)."""

    def __init__(self, cands: list, home, limits: MotionLimits, flip_cost: float = 0.0, home_branch=None,
                 max_bytes: int | None = PAIR_BYTES):
        self.cands, self.limits, self.flip_cost = cands, limits, float(flip_cost)
        self._kc = kc = kernel_constants(limits)                  # the kernels' constants, once
        home = np.asarray(home, float)[None]
        self._home = {a: (move_times(limits, home, c.q, kc)[0], move_times(limits, c.q, home, kc)[:, 0])
                      for a, c in enumerate(cands)}
        hb = home_branch
        self._hflip = {a: np.zeros(len(c.q), np.int8) if hb is None or hb < 0 else
                       (np.asarray(c.branch) != hb).astype(np.int8) for a, c in enumerate(cands)}
        self._pair = PairCache(max_bytes)
        self.blocked = {}
        self._free = {}                           # hole → its candidates not blocked: (q, branch), contiguous

    @property
    def cached_bytes(self) -> int:
        """The bytes of the pair tables kept now."""
        return self._pair.nbytes

    def block(self, a: int, i: int):
        self.blocked.setdefault(a, set()).add(i)
        self._free.pop(a, None)

    def free(self, a: int) -> tuple[np.ndarray, np.ndarray]:
        """``(q (K', n), branch (K',) int64)`` of hole ``a``'s candidates not blocked (contiguous; kept
        until one of them is blocked)."""
        if a not in self._free:
            c, i = self.cands[a], np.flatnonzero(~self._mask(a))
            self._free[a] = (np.ascontiguousarray(c.q[i], float), np.ascontiguousarray(np.asarray(c.branch)[i], np.int64))
        return self._free[a]

    def _mask(self, a):
        m = np.zeros(len(self.cands[a].q), bool)
        m[list(self.blocked.get(a, ()))] = True
        return m

    def flips(self, a: int, b: int) -> np.ndarray:
        """``(K_a, K_b)`` int8: 1 where candidate i of a and j of b are in different branches."""
        return (np.asarray(self.cands[a].branch)[:, None] != np.asarray(self.cands[b].branch)[None]).astype(np.int8)

    def times(self, a: int, b: int) -> np.ndarray:
        if (a, b) in self._pair:
            E = self._pair[(a, b)]
        elif (b, a) in self._pair:                # |q_i − q_j| = |q_j − q_i| exactly: the same table turned
            E = self._pair[(b, a)].T
        else:
            E = self._pair[(a, b)] = self._table(a, b)
        if a in self.blocked or b in self.blocked:
            E = E.copy()
            E[self._mask(a)] = np.inf
            E[:, self._mask(b)] = np.inf
        return E

    def _table(self, a: int, b: int) -> np.ndarray:
        """The move times ``(K_a, K_b)`` [s] of the candidates not blocked now (∞ for the others: blocks
        are never lifted) — :func:`~stiffpose.job.timing.move_times` is elementwise, so those entries are
        the values of the whole table bit for bit; a plan that blocks most candidates (the alternative:
        every hole at its own optimum) computes a few rows and columns of each table."""
        qa, qb = self.cands[a].q, self.cands[b].q
        if a not in self.blocked and b not in self.blocked:
            return move_times(self.limits, qa, qb, self._kc)
        ia, ib = np.flatnonzero(~self._mask(a)), np.flatnonzero(~self._mask(b))
        E = np.full((len(qa), len(qb)), np.inf)
        if len(ia) and len(ib):
            E[np.ix_(ia, ib)] = move_times(self.limits, qa[ia], qb[ib], self._kc)
        return E

    def pair(self, a: int, b: int) -> np.ndarray:
        E = self.times(a, b)
        return E + self.flip_cost * self.flips(a, b) if self.flip_cost else E

    def least(self, a: int, b: int) -> float:
        """``pair(a, b).min()`` [s] without computing the table when it is not kept
        (:func:`~stiffpose.job.timing.least_cost`: the same value)."""
        if (a, b) in self._pair or (b, a) in self._pair:
            return float(self.pair(a, b).min())
        (qa, ba), (qb, bb) = self.free(a), self.free(b)
        return least_cost(self.limits, qa, qb, ba, bb, self.flip_cost, self._kc)

    def home_times(self, a: int) -> tuple[np.ndarray, np.ndarray]:
        to, back = self._home[a]
        if a in self.blocked:
            m = self._mask(a)
            to, back = np.where(m, np.inf, to), np.where(m, np.inf, back)
        return to, back

    def home_flips(self, a: int) -> tuple[np.ndarray, np.ndarray]:
        return self._hflip[a], self._hflip[a]

    def home(self, a: int) -> tuple[np.ndarray, np.ndarray]:
        to, back = self.home_times(a)
        if self.flip_cost:
            f = self.flip_cost * self._hflip[a]
            to, back = to + f, back + f
        return to, back

    def hole_costs(self, pick=None) -> np.ndarray:
        """``((N + 1), (N + 1))`` [s], node 0 home: with ``pick`` (candidate per hole) the chosen postures'
        costs (only the rows and columns of holes whose pick changed since the last call are
        recomputed); without, the best candidate pair towards the :data:`NEAR` nearest holes."""
        N = len(self.cands)
        first = [int(np.argmin(self.home(a)[0])) if pick is None else pick[a] for a in range(N)]
        Q = np.stack([c.q[k] for c, k in zip(self.cands, first)])
        br = np.array([c.branch[k] for c, k in zip(self.cands, first)])
        pen = lambda i, j: self.flip_cost * (br[i][:, None] != br[j][None])          # noqa: E731
        last = getattr(self, "_last", None)
        allj = np.arange(N)
        if pick is not None and last is not None:
            C, Q0 = last[0].copy(), last[1]
            ch = np.flatnonzero(np.any(Q != Q0, axis=1))
            if len(ch):
                C[1 + ch, 1:] = move_times(self.limits, Q[ch], Q, self._kc) + pen(ch, allj)
                C[1:, 1 + ch] = move_times(self.limits, Q, Q[ch], self._kc) + pen(allj, ch)
        else:
            C = np.zeros((N + 1, N + 1))
            C[1:, 1:] = move_times(self.limits, Q, Q, self._kc) + pen(allj, allj)
        np.fill_diagonal(C, 0.0)
        for a in range(N):
            to, back = self.home(a)
            C[0, a + 1], C[a + 1, 0] = (to.min(), back.min()) if pick is None else (to[pick[a]], back[pick[a]])
        if pick is None:
            done = {}                      # least(a, b) is least(b, a) to the bit (|q_b − q_a|, one flip set)
            for a in range(N):
                for b in np.argsort(C[a + 1, 1:])[:NEAR + 1].tolist():
                    if b != a:
                        k = (a, b) if a < b else (b, a)
                        if k not in done:
                            done[k] = self.least(a, b)
                        C[a + 1, b + 1] = done[k]
        else:
            self._last = (C, Q)
        return C


def move_tables(cands: list, home, limits: MotionLimits, flip_cost: float = 0.0,
                home_branch=None) -> MoveTables:
    """The :class:`MoveTables` of these candidates (from and to ``home``, in ``home_branch``)."""
    return MoveTables(cands, home, limits, flip_cost, home_branch)
