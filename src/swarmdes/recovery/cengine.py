"""The C engine: the generated RBTS solver compiled with the system gcc, via ctypes.

:func:`build_library` compiles a :class:`~.csolver.SolverSource` into a shared
library, cached by content hash in a private directory (mode 0700, owned by the
user) under the system temp dir; :class:`CEngine` loads it and answers
:meth:`CEngine.solve_states`; :func:`solve_dfs_c` wraps that as a drop-in for
:func:`~.engines.solve_dfs` (the same :class:`~.engines.DfsResult`, without the
RBTS record), which is what ``recover(engine="c")`` uses.
"""

from __future__ import annotations

import ctypes
import threading
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..foundation.errors import SwarmdesError
from ..foundation.native_build import (
    DEFAULT_FLAGS,
    CompilerMissing,
    NativeBuildError,
    build_shared_library,
    cache_dir,
)
from .csolver import SolverSource, generate_solver
from .engines import Choice, DfsResult
from .game import CompiledGame, IndexEstimate
from .rbts import RBTSRecord

__all__ = [
    "CompilerMissing",
    "ArenaExhausted",
    "CSolverError",
    "CSolve",
    "CEngine",
    "RETURN_CODES",
    "HOST_ARENA_BYTES",
    "REASONS",
    "build_library",
    "cache_dir",
    "engine_for",
    "solve_dfs_c",
    "reason_text",
]

#: Return codes of PREFIX_solve / PREFIX_solve_states (the header's RBTS_*).
RETURN_CODES: dict[int, str] = {
    0: "ok",
    1: "not recoverable",
    2: "out of memory",
    -1: "empty estimate",
    -2: "unknown zone",
    -3: "the OR zone",
    -4: "duplicate zone or state",
    -5: "arena too small",
    -6: "supervisor table too small",
    -7: "null pointer",
    -8: "unknown plant state",
}
REASONS: dict[int, str] = {
    0: "none",
    1: "unsafe start",
    2: "dead end",
    3: "all decisions losing",
}
_OUT_OF_MEMORY = 2
#: The host engine's arena (4 MB): room for every problem the tests and benchmarks use.
HOST_ARENA_BYTES = 4 << 20
_TABLE_CAP = 1 << 16


class CSolverError(SwarmdesError, RuntimeError):
    """The C solver returned an error code (``code``, see :data:`RETURN_CODES`)."""

    def __init__(self, message: str, code: int) -> None:
        super().__init__(message)
        self.code = code


class ArenaExhausted(CSolverError):
    """The fixed arena of the C solver is exhausted (``RBTS_OUT_OF_MEMORY``)."""


class _State(ctypes.Structure):
    _fields_ = [
        ("enabled", ctypes.c_uint32),
        ("first_step", ctypes.c_uint32),
        ("num_steps", ctypes.c_uint32),
        ("rank", ctypes.c_uint32),
        ("is_target", ctypes.c_uint32),
        ("node", ctypes.c_uint32),
    ]


class _Step(ctypes.Structure):
    _fields_ = [("event", ctypes.c_uint32), ("next", ctypes.c_uint32)]


class _Supervisor(ctypes.Structure):
    _fields_ = [
        ("states", ctypes.POINTER(_State)),
        ("steps", ctypes.POINTER(_Step)),
        ("cap_states", ctypes.c_uint32),
        ("cap_steps", ctypes.c_uint32),
        ("num_states", ctypes.c_uint32),
        ("num_steps", ctypes.c_uint32),
        ("worst_case", ctypes.c_uint32),
    ]


class _Stats(ctypes.Structure):
    _fields_ = [
        ("reason", ctypes.c_int32),
        ("dead_end", ctypes.c_uint32),
        ("y_states", ctypes.c_uint32),
        ("z_states", ctypes.c_uint32),
        ("nodes", ctypes.c_uint32),
        ("max_depth", ctypes.c_uint32),
        ("arena_peak", ctypes.c_uint32),
    ]


@dataclass
class CSolve:
    """One answer of the C solver.

    ``table`` rows are (estimate, enabled mask, target?, rank, [(event, next row)]),
    row 0 the initial Y-state, rows in breadth-first order (as the Python supervisor).
    """

    code: int
    reason: int
    y_states: int
    z_states: int
    nodes: int
    max_depth: int
    arena_peak: int
    worst_case: int | None
    dead_end: IndexEstimate | None
    table: list[tuple[IndexEstimate, int, bool, int, list[tuple[int, int]]]] = field(
        default_factory=list
    )

    @property
    def recoverable(self) -> bool:
        return self.code == 0

    @property
    def status(self) -> str:
        return RETURN_CODES.get(self.code, f"code {self.code}")


def build_library(source: SolverSource, flags: Sequence[str] = DEFAULT_FLAGS) -> Path:
    """Compile ``source`` into a shared library (cached by content hash and flags)."""
    try:
        return build_shared_library(source.prefix, source.files, source.source_name, flags)
    except NativeBuildError as exc:
        raise CSolverError(str(exc), -100) from exc


class CEngine:
    """A loaded C solver for one compiled game."""

    def __init__(self, source: SolverSource, library: Path) -> None:
        self.source = source
        self.library = library
        lib = ctypes.CDLL(str(library))
        p = source.prefix
        self._solve_states = getattr(lib, f"{p}_solve_states")
        self._solve_states.argtypes = [
            ctypes.POINTER(ctypes.c_uint16),
            ctypes.c_uint32,
            ctypes.POINTER(_Supervisor),
            ctypes.POINTER(_Stats),
        ]
        self._solve_states.restype = ctypes.c_int
        self._solve = getattr(lib, f"{p}_solve")
        self._solve.argtypes = self._solve_states.argtypes
        self._solve.restype = ctypes.c_int
        self._estimate_of = getattr(lib, f"{p}_estimate_of")
        self._estimate_of.argtypes = [
            ctypes.c_uint32,
            ctypes.POINTER(ctypes.c_uint16),
            ctypes.c_uint32,
        ]
        self._estimate_of.restype = ctypes.c_uint32
        self._states = (_State * _TABLE_CAP)()
        self._steps = (_Step * _TABLE_CAP)()
        self._buf = (ctypes.c_uint16 * (source.num_states + 1))()
        self._lock = threading.Lock()

    def _estimate(self, node: int) -> IndexEstimate:
        n = self._estimate_of(node, self._buf, len(self._buf))
        return frozenset(self._buf[i] for i in range(min(n, len(self._buf))))

    def solve_states(self, states: Sequence[int]) -> CSolve:
        """Solve for an initial estimate of plant state indices."""
        return self._run(self._solve_states, states)

    def solve_zones(self, zones: Sequence[int]) -> CSolve:
        """Solve for an estimate of zone numbers (needs the generator's zone table)."""
        return self._run(self._solve, [max(0, min(0xFFFF, int(z))) for z in zones])

    def _run(self, fn: Any, values: Sequence[int]) -> CSolve:
        arr = (ctypes.c_uint16 * max(1, len(values)))(*values)
        with self._lock:
            sup = _Supervisor(self._states, self._steps, _TABLE_CAP, _TABLE_CAP, 0, 0, 0)
            st = _Stats()
            code = fn(arr, len(values), ctypes.byref(sup), ctypes.byref(st))
            out = CSolve(
                code,
                st.reason,
                st.y_states,
                st.z_states,
                st.nodes,
                st.max_depth,
                st.arena_peak,
                sup.worst_case if code == 0 else None,
                self._estimate(st.dead_end) if code == 1 and st.reason == 2 else None,
            )
            if code == 0:
                for i in range(sup.num_states):
                    row = self._states[i]
                    steps = [
                        (self._steps[j].event, self._steps[j].next)
                        for j in range(row.first_step, row.first_step + row.num_steps)
                    ]
                    out.table.append(
                        (
                            self._estimate(row.node),
                            row.enabled,
                            bool(row.is_target),
                            row.rank,
                            steps,
                        )
                    )
        return out


_ENGINES: dict[tuple[int, int], CEngine] = {}


def engine_for(game: CompiledGame, arena_bytes: int = HOST_ARENA_BYTES) -> CEngine:
    """The (cached) C engine of a compiled game's plant."""
    # Games compiled from the same plant share their successor table (game.py).
    key = (id(game.succ), arena_bytes)
    hit = _ENGINES.get(key)
    if hit is not None and hit.source.num_states == len(game.states):
        return hit
    source = generate_solver(game, arena_bytes=arena_bytes)
    engine = CEngine(source, build_library(source))
    if len(_ENGINES) >= 16:
        _ENGINES.pop(next(iter(_ENGINES)))
    _ENGINES[key] = engine
    return engine


def solve_dfs_c(game: CompiledGame, arena_bytes: int = HOST_ARENA_BYTES) -> DfsResult:
    """:func:`~.engines.solve_dfs` computed by the C solver (no RBTS record).

    ``choice`` holds the decision of every winning Y-state the strategy reaches (all
    :class:`~.supervisor.RecoverySupervisor.from_choices` asks for), ``targets`` its
    target Y-states, ``dead_ends`` the first Y-state without admissible decision.
    Raises :class:`ArenaExhausted` when the arena is too small for the problem.
    """
    engine = engine_for(game, arena_bytes)
    res = engine.solve_states(sorted(game.y0))
    if res.code == _OUT_OF_MEMORY:
        raise ArenaExhausted(
            f"the C solver's arena of {arena_bytes} bytes is exhausted "
            f"after {res.y_states} Y-states",
            res.code,
        )
    if res.code not in (0, 1):
        raise CSolverError(f"the C solver failed: {res.status}", res.code)
    choice: dict[IndexEstimate, Choice] = {}
    targets: set[IndexEstimate] = set()
    names = game.event_names
    for y, mask, is_target, _rank, steps in res.table:
        if is_target:
            targets.add(y)
            continue
        dec = frozenset(
            names[i] for i in range(len(names)) if mask >> i & 1 and game.events[i].controllable
        )
        branches = [(e, res.table[nxt][0]) for e, nxt in steps]
        choice[y] = (dec, mask, game.unobservable_reach(y, mask), branches)
    dead = [res.dead_end] if res.dead_end is not None else []
    return DfsResult(
        res.recoverable, choice, targets, res.y_states, res.z_states, RBTSRecord(), dead
    )


def reason_text(game: CompiledGame, dead_ends: Sequence[IndexEstimate]) -> str:
    """Why y0 loses, in the words ``recover()`` uses for the ``dfs`` engine."""
    if game.is_losing_estimate(game.y0):
        ur = game.unobservable_reach(game.y0, game.uncontrollable_mask)
        bad = next(s for s in ur if game.is_unsafe[s])
        return f"the initial estimate reaches unsafe state {game.describe([bad])} unobservably"
    if dead_ends:
        return f"no admissible decision at {game.describe(dead_ends[0])}"
    return "every decision leads to a losing or revisited Y-state"
