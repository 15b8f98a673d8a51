"""The tour polish's compiled Or-opt search (stiffpose.job.kernels.or_opt) against the numpy search it
replaced, written out here: the same move — delta, place, length, insertion point and direction — on
random asymmetric and symmetric integer matrices, ties included (small cost ranges)."""

import numpy as np

from stiffpose.job.tour import _best_or_opt, neighbours


def numpy_or_opt(M, t, nb, max_len=3):
    """The numpy Or-opt search of job.tour before it was compiled (blocks by length and direction,
    numpy's argmin in each, a block kept when strictly better)."""
    n = len(t)
    pos = np.empty(n, int)
    pos[t] = np.arange(n)
    a, b = t, np.roll(t, -1)
    best = (0, 0, 0, 0, False)
    for L in range(1, min(max_len, n - 2) + 1):
        i = np.arange(1, n - L + 1)
        s0, s1 = t[i], t[i + L - 1]
        p, q = t[i - 1], t[(i + L) % n]
        inner = np.zeros(len(i), np.int64)
        for k in range(L - 1):
            inner += M[t[i + k + 1], t[i + k]] - M[t[i + k], t[i + k + 1]]
        gain = M[p, s0] + M[s1, q] - M[p, q]
        near = np.concatenate([pos[nb[s0]], pos[nb[s1]]], axis=1)
        J = np.concatenate([near, near - 1], axis=1) % n
        I = np.broadcast_to(i[:, None], J.shape)
        for rev in (False, True):
            x, y = (s1, s0) if rev else (s0, s1)
            D = M[a[J], x[:, None]] + M[y[:, None], b[J]] - M[a[J], b[J]] - gain[:, None]
            if rev:
                D = D + inner[:, None]
            D = np.where((J >= I - 1) & (J <= I + L - 1), 0, D)
            k = int(np.argmin(D))
            if D.flat[k] < best[0]:
                best = (int(D.flat[k]), int(I.flat[k]), L, int(J.flat[k]), rev)
    return best


def test_compiled_or_opt_is_the_numpy_search():
    g = np.random.default_rng(5)
    found = 0
    for trial in range(300):
        n = int(g.integers(4, 60))
        top = int(g.choice([3, 20, 10_000]))                       # few values: many ties
        M = g.integers(0, top, (n, n)).astype(np.int64)
        if trial % 3 == 0:
            M = M + M.T
        np.fill_diagonal(M, 0)
        t = np.concatenate([[0], 1 + g.permutation(n - 1)])
        nb = neighbours(M)
        want = numpy_or_opt(M, t, nb)
        assert _best_or_opt(M, t, nb) == want
        found += want[0] < 0
    assert found > 200                                             # most tours had an improving move
