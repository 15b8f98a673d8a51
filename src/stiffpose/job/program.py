"""The job as the robot runs it: typed moves, the process I/O between them, the frames and the tool.

A :class:`Program` is what the controller post-processors (:mod:`stiffpose.output.post`), the joint CSV,
the ROS ``JointTrajectory`` and the 3-D view read — one description of the motion, built once by the
planner (:func:`stiffpose.job.plan.plan_job`) and the job problem (:meth:`Program.with_frames`).

Moves, in order: a ``joint`` move (joint-interpolated, to a via-point or to a hole's standoff posture),
then per hole ``approach`` (standoff → surface), ``feed`` (surface → bottom), ``retract`` (bottom →
surface) and ``depart`` (surface → standoff), all linear; the last joint move returns home.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from stiffpose.errors import InputError

MOVE_KINDS = ("joint", "approach", "feed", "retract", "depart")
#: the linear (TCP straight-line) move kinds
LINEAR = MOVE_KINDS[1:]
TERMINATIONS = ("fine", "blend")


@dataclass(frozen=True, eq=False)
class Move:
    """One motion of the program.

    kind : one of :data:`MOVE_KINDS`
    label : what the report calls it ("home → A1", "A1 approach")
    q_path : (m, n) [rad] the planned, checked joint path (a joint move: its two ends)
    q_target : (n,) [rad] the commanded end posture: ``q_path[-1]``, except at the end of an approach and
        of a feed, where it is the deflection-compensated posture
    duration_s : [s] the move's time with its jerk-limited rest-to-rest profile
    length_m : [m] TCP path length (0 for a joint move)
    speed : linear moves: the commanded TCP speed [m/s]; joint moves: the fraction (0, 1] of the joint
        velocity limits
    termination : ``"fine"`` (stop exactly at the target) or ``"blend"`` (round the corner within
        ``blend_m`` [m] of the target)
    hole : index of the hole (in visiting order) the move belongs to or goes to; −1: home
    via : True for a joint move that ends at a via-point
    """

    kind: str
    label: str
    q_path: np.ndarray
    q_target: np.ndarray
    duration_s: float
    length_m: float
    speed: float
    termination: str = "fine"
    blend_m: float = 0.0
    hole: int = -1
    via: bool = False

    def __post_init__(self):
        if self.kind not in MOVE_KINDS:
            raise InputError(f"move {self.label!r}: kind must be one of {', '.join(MOVE_KINDS)}, got {self.kind!r}")
        if self.termination not in TERMINATIONS:
            raise InputError(f"move {self.label!r}: termination must be fine or blend, got {self.termination!r}")
        for k in ("q_path", "q_target"):
            a = getattr(self, k)
            if not (type(a) is np.ndarray and a.dtype == np.float64 and a.base is None and not a.flags.writeable):
                a = np.array(a, float)             # a copy of its own, read-only (a Move's own is reused)
                a.flags.writeable = False
                object.__setattr__(self, k, a)
        if not (self.duration_s >= 0 and self.length_m >= 0 and self.speed > 0 and self.blend_m >= 0):
            raise InputError(f"move {self.label!r}: duration, length, blend ≥ 0 and speed > 0 expected")

    @property
    def linear(self) -> bool:
        """True for a TCP straight-line move."""
        return self.kind in LINEAR

    @property
    def q_start(self) -> np.ndarray:
        """(n,) [rad] the planned start posture."""
        return self.q_path[0]


@dataclass(frozen=True, eq=False)
class Signal:
    """A process output: ``name`` (what it drives: spindle, clamp, coolant) and ``address`` — an output
    number (FANUC ``DO[n]``, KUKA ``$OUT[n]``, UR digital output n) or a signal name (ABB)."""

    name: str
    address: int | str


@dataclass(frozen=True, eq=False)
class ProcessIO:
    """The job's process I/O (``[process.io]``): output signals (None: not used), the spindle's run-up
    wait ``spinup_s`` [s] after it is switched on and the ``dwell_s`` [s] at the bottom of every hole."""

    spindle: Signal | None = None
    clamp: Signal | None = None
    coolant: Signal | None = None
    spinup_s: float = 0.0
    dwell_s: float = 0.0

    def __post_init__(self):
        for k in ("spinup_s", "dwell_s"):
            v = getattr(self, k)
            if not (np.isfinite(v) and 0 <= v <= 600):
                raise InputError(f"process.io.{k}: expected 0 … 600 s, got {v!r}")


@dataclass(frozen=True, eq=False)
class IOEvent:
    """Set an output or wait, before move ``before`` (``len(moves)``: after the last one).

    kind : ``"output"`` (``signal`` to ``value``) or ``"wait"`` (``seconds``); ``purpose`` says why
    ("spindle on", "dwell", …)."""

    before: int
    kind: str
    purpose: str
    signal: Signal | None = None
    value: bool = False
    seconds: float = 0.0


def io_events(moves, io: ProcessIO) -> tuple:
    """The process I/O of a move list: clamp on before the first move and off after the last; spindle
    (and coolant) on before the first approach, the run-up wait, off after the last depart; the dwell
    after every feed.

    >>> m = [Move("joint", "home → A", np.zeros((2, 1)), [0.0], 1.0, 0.0, 1.0),
    ...      Move("approach", "A approach", np.zeros((2, 1)), [0.0], 1.0, 0.05, 0.1),
    ...      Move("feed", "A feed", np.zeros((2, 1)), [0.0], 2.0, 0.01, 0.005),
    ...      Move("depart", "A depart", np.zeros((2, 1)), [0.0], 1.0, 0.05, 0.1)]
    >>> [(e.before, e.purpose) for e in io_events(m, ProcessIO(Signal("spindle", 1), dwell_s=0.5, spinup_s=2))]
    [(1, 'spindle on'), (1, 'spindle run-up'), (3, 'dwell'), (4, 'spindle off')]
    """
    kinds = [m.kind for m in moves]
    out = []
    if io.clamp is not None:
        out.append(IOEvent(0, "output", "clamp on", io.clamp, True))
    if "approach" in kinds:
        first, last = kinds.index("approach"), len(kinds) - 1 - kinds[::-1].index("depart")
        for s in (io.spindle, io.coolant):
            if s is not None:
                out.append(IOEvent(first, "output", f"{s.name} on", s, True))
        if io.spindle is not None and io.spinup_s > 0:
            out.append(IOEvent(first, "wait", "spindle run-up", seconds=io.spinup_s))
        if io.dwell_s > 0:
            out += [IOEvent(i + 1, "wait", "dwell", seconds=io.dwell_s) for i, k in enumerate(kinds) if k == "feed"]
        for s in (io.spindle, io.coolant):
            if s is not None:
                out.append(IOEvent(last + 1, "output", f"{s.name} off", s, False))
    if io.clamp is not None:
        out.append(IOEvent(len(kinds), "output", "clamp off", io.clamp, False))
    return tuple(sorted(out, key=lambda e: e.before))


@dataclass(frozen=True, eq=False)
class Frames:
    """Where the program's positions live.

    T_world_part : (4, 4) [m] the part (user) frame in the cell's world — Cartesian targets are given in it
    T_flange_tcp : (4, 4) [m] the tool (TCP) in the flange (tool0) frame
    tool_mass_kg, tool_cog_m : the tool's mass [kg] and centre of gravity (3,) [m] in the flange frame,
        when the cell gives them (None otherwise)
    uframe, utool : the controller's frame numbers (FANUC UFRAME/UTOOL, KUKA BASE/TOOL)
    """

    T_world_part: np.ndarray = field(default_factory=lambda: np.eye(4))
    T_flange_tcp: np.ndarray = field(default_factory=lambda: np.eye(4))
    tool_mass_kg: float | None = None
    tool_cog_m: np.ndarray | None = None
    uframe: int = 1
    utool: int = 1


@dataclass(frozen=True, eq=False)
class Program:
    """A job's program: ``moves`` (tuple of :class:`Move`), ``io`` (tuple of :class:`IOEvent`),
    ``frames`` (:class:`Frames`), ``holes`` (the plan's ``HolePlan`` objects in visiting order, for the
    per-hole comments), ``name`` and ``limits`` (the :class:`~stiffpose.job.timing.MotionLimits` the moves
    were timed with; None when unknown)."""

    moves: tuple
    io: tuple = ()
    frames: Frames = field(default_factory=Frames)
    holes: tuple = ()
    name: str = "job"
    limits: object = None

    @property
    def cycle_time_s(self) -> float:
        """[s] every move's duration plus every wait."""
        return float(sum(m.duration_s for m in self.moves) + sum(e.seconds for e in self.io if e.kind == "wait"))

    def steps(self):
        """The moves and I/O events in execution order: ``[Move | IOEvent, …]``."""
        out, k = [], 0
        for i, m in enumerate(self.moves):
            while k < len(self.io) and self.io[k].before <= i:
                out.append(self.io[k])
                k += 1
            out.append(m)
        return out + list(self.io[k:])

    def times(self) -> np.ndarray:
        """``(len(moves),)`` [s] the end time of each move from the program start (waits included)."""
        t, out, k = 0.0, [], 0
        for i, m in enumerate(self.moves):
            while k < len(self.io) and self.io[k].before <= i:
                t += self.io[k].seconds if self.io[k].kind == "wait" else 0.0
                k += 1
            t += m.duration_s
            out.append(t)
        return np.array(out)

    def with_frames(self, frames: Frames, name: str | None = None) -> "Program":
        """The same program with ``frames`` (and ``name``)."""
        return replace(self, frames=frames, name=self.name if name is None else name)
