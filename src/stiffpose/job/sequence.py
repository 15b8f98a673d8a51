"""Choice and order together: per hole every verified posture within its deflection bound, then the hole
order (travelling salesman on move times) and one posture per hole (the ladder graph), alternated until
the order repeats — or, for up to :data:`~stiffpose.job.exact.EXACT_MAX` holes, both at once exactly
(:mod:`~stiffpose.job.exact`).  Lexicographic: no hole beyond its bound; among the postures within it,
the least cycle of joint moves plus ``flip_cost`` seconds per configuration change (a change of IK
branch between consecutive postures, home at both ends included), with at most ``max_flips`` of them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stiffpose.errors import InfeasibleError
from stiffpose.job.exact import EXACT_MAX, exact_sequence
from stiffpose.job.ladder import legs, order_ladder
from stiffpose.job.order import SOLUTIONS, solve_order
from stiffpose.job.pair_cache import PAIR_BYTES, PairCache
from stiffpose.job.timing import MotionLimits, kernel_constants, least_cost, move_times
from stiffpose.planning.candidates import sample, screen
from stiffpose.planning.search import free_postures

#: relative slack on "within the tolerance of the optimum": the refined optimum sits on its hole to
#: the verifier's 1e-9 m, the candidates are exact IK solutions, so postures equivalent to the optimum
#: (the tool turned about its axis) differ from it by ~1e-8 relative — 1e-9 dropped them at random
REL_EPS = 1e-6


@dataclass(frozen=True, eq=False)
class Candidates:
    """Verified postures of one hole: ``q (K, n)`` [rad], ``objective (K,)`` [m], ``branch (K,)``;
    ``optimum`` the per-hole :class:`~stiffpose.planning.result.PostureResult`."""

    q: np.ndarray
    objective: np.ndarray
    branch: np.ndarray
    optimum: object


#: the γ step [deg] of the job's candidates (``Process.gamma_step_deg``'s default): coarser than the
#: planner's 2.5° (:data:`~stiffpose.planning.search.GAMMA_STEP`) — every γ of every winding is a node of
#: the order and choice — and the step the pinned job answers were planned with
JOB_GAMMA_STEP = 30.0


#: holes whose candidates are sampled, screened and checked in one pass (bounds the batch's memory)
CHUNK = 32


def hole_candidates(scene, hole, optimum, tolerance: float = 0.0, gamma_step_deg: float = JOB_GAMMA_STEP,
                    bound: float | None = None) -> Candidates:
    """Every collision-free, in-limit, in-margin posture of ``hole`` (each IK branch and winding, the tool
    turned about its axis in ``gamma_step_deg`` steps) whose objective is within ``tolerance`` (relative)
    of ``optimum.objective`` — or at most ``bound`` [m] when given; the optimum itself always among them
    (first).  One hole of :func:`job_candidates`."""
    return job_candidates(scene, [hole], [optimum], tolerance, gamma_step_deg, None if bound is None else [bound])[0]


def job_candidates(scene, holes, optima, tolerance: float = 0.0, gamma_step_deg: float = JOB_GAMMA_STEP,
                   bounds=None) -> list[Candidates]:
    """:func:`hole_candidates` of every hole (``optima`` their PostureResults, ``bounds`` their deflection
    bounds [m] or None), :data:`CHUNK` holes at a time through the posture search's stages
    (:mod:`stiffpose.planning.candidates`) along each optimum's axis:
    :func:`~stiffpose.planning.candidates.sample` (every winding) and
    :func:`~stiffpose.planning.candidates.screen`, the bound, then the collision stage
    (:func:`~stiffpose.planning.search.free_postures`) — not for an optimum's own posture and its twins,
    which the planner verified (they are the optimum, kept first)."""
    g = np.deg2rad(np.arange(0.0, 360.0, gamma_step_deg))
    out = []
    for a in range(0, len(holes), CHUNK):
        hs, os_ = holes[a:a + CHUNK], optima[a:a + CHUNK]
        bs = [None] * len(hs) if bounds is None else bounds[a:a + CHUNK]
        sets = sample(scene, np.stack([h.point for h in hs]), np.stack([np.asarray(o.axis, float) for o in os_])[:, None],
                      g, windings=True)
        for name in dict.fromkeys(o.objective_name for o in os_):        # one screen per objective
            k = [i for i, o in enumerate(os_) if o.objective_name == name]
            for i, c in zip(k, screen(scene, [sets[i] for i in k], [hs[i] for i in k], name)):
                sets[i] = c
        rows = []
        for c, o, bound in zip(sets, os_, bs):
            q, br, obj = c.q[c.feasible], c.branch[c.feasible], c.objective[c.feasible]
            if len(q):
                limit = o.objective * (1.0 + tolerance) if bound is None else max(bound, o.objective)
                keep = obj <= limit * (1.0 + REL_EPS)
                q, br, obj = q[keep], br[keep], obj[keep]
            rows.append((q, br, obj, np.all(np.round(q, 9) == np.round(np.asarray(o.q, float), 9), axis=-1)))
        ok = free_postures(scene.collision(), np.concatenate([r[0] for r in rows]).reshape(-1, scene.robot.n),
                           skip=np.concatenate([r[3] for r in rows]))
        cuts = np.cumsum([len(r[0]) for r in rows])[:-1]
        for (q, br, obj, _), o, f in zip(rows, os_, np.split(ok, cuts)):
            q = np.vstack([o.q[None], q[f]])
            obj = np.concatenate([[o.objective], obj[f]])
            br = np.concatenate([[o.branch], br[f]])
            _, first = np.unique(np.round(q, 9), axis=0, return_index=True)
            idx = np.sort(first)
            out.append(Candidates(q[idx], obj[idx], br[idx], o))
    return out


@dataclass(frozen=True, eq=False)
class Sequence:
    """``order`` (hole indices, visiting order), ``choice`` (candidate index per hole, by hole index),
    ``q (N, n)`` chosen postures (by hole index), ``move_times (N + 1,)`` [s] home → first, …, last → home,
    ``cycle_time_s`` [s] (the joint moves), ``flips`` (configuration changes: branch changes between
    consecutive postures, home at both ends included), ``rounds`` of the order/ladder alternation (0:
    solved exactly), ``objective`` [s] the cycle of joint moves plus the flip cost of every change; ``notes``
    what the job's notes must say (a fallback hole order)."""

    order: list
    choice: list
    q: np.ndarray
    move_times: np.ndarray
    cycle_time_s: float
    flips: int
    rounds: int
    objective: float = 0.0
    notes: tuple = ()

    @property
    def cycle_time(self) -> float:
        """The old name of :attr:`cycle_time_s` [s] (read-only; kept for old callers)."""
        return self.cycle_time_s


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

    @property
    def cached_bytes(self) -> int:
        """The bytes of the pair tables kept now."""
        return self._pair.nbytes

    def block(self, a: int, i: int):
        self.blocked.setdefault(a, set()).add(i)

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
        ia, ib = np.flatnonzero(~self._mask(a)), np.flatnonzero(~self._mask(b))
        ca, cb = self.cands[a], self.cands[b]
        return least_cost(self.limits, ca.q[ia], cb.q[ib], np.asarray(ca.branch)[ia], np.asarray(cb.branch)[ib],
                          self.flip_cost, self._kc)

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
            for a in range(N):
                for b in np.argsort(C[a + 1, 1:])[:NEAR + 1]:
                    if b != a:
                        C[a + 1, b + 1] = self.least(a, int(b))
        else:
            self._last = (C, Q)
        return C


def move_tables(cands: list[Candidates], home, limits: MotionLimits, flip_cost: float = 0.0,
                home_branch=None) -> MoveTables:
    """The :class:`MoveTables` of these candidates (from and to ``home``, in ``home_branch``)."""
    return MoveTables(cands, home, limits, flip_cost, home_branch)


def sequence(cands: list[Candidates], home, limits: MotionLimits, max_rounds: int = 8, tables=None,
             max_flips: int | None = None, exact: bool | None = None) -> Sequence:
    """The order and the choice minimising the joint moves' cycle plus the tables' flip cost per
    configuration change, with at most ``max_flips`` changes: exactly (:func:`exact_sequence`) for up to
    :data:`EXACT_MAX` holes (``exact``: force either way), else the TSP on the hole-level costs
    (:meth:`MoveTables.hole_costs`), the ladder on that order, then the TSP on the chosen postures'
    costs, … until the order repeats or the cycle stops getting cheaper (the best found is kept).
    ``tables``: a :func:`move_tables` (with its blocked candidates and flip cost) to reuse."""
    N = len(cands)
    if N == 0:
        raise InfeasibleError("no holes to sequence")
    tables = tables if tables is not None else move_tables(cands, home, limits)
    exact = N <= EXACT_MAX if exact is None else exact
    best, seen, rounds, notes = None, set(), 0, []
    if exact:
        order, path, total = exact_sequence(tables, max_flips)
        best = (order, path, total)
    else:
        C = tables.hole_costs()
        for rounds in range(1, max_rounds + 1):
            # the first order gets the full search budget, the later ones (small changes) a third
            o = solve_order(C, SOLUTIONS if rounds == 1 else SOLUTIONS // 3)
            if o.note and o.note not in notes:
                notes.append(o.note)
            order = [i - 1 for i in o.nodes]
            if tuple(order) in seen:
                break
            seen.add(tuple(order))
            path, total = order_ladder(order, tables, max_flips)
            if best is not None and not total < best[2] * (1 - 1e-9):
                break                                              # no better cycle: order and ladder agree
            best = (order, path, total)
            if not np.isfinite(total):
                break
            pick = dict(zip(order, path))
            C = tables.hole_costs([pick[a] for a in range(N)])    # the chosen postures' costs, next order
    order, path, total = best
    if not np.isfinite(total):
        limit = "" if max_flips is None else f" or changes configuration more than max_flips = {max_flips} times"
        raise InfeasibleError(f"every order and choice of postures needs a blocked transition{limit}")
    choice = [0] * N
    for h, k in zip(order, path):
        choice[h] = int(k)
    q = np.stack([cands[h].q[choice[h]] for h in range(N)])
    mt, flips = legs(tables, order, choice)
    return Sequence(order, choice, q, mt, float(mt.sum()), flips, rounds, float(mt.sum() + tables.flip_cost * flips),
                    tuple(notes))
