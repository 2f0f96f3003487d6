"""The discrete world behind the environments: one lost drone, one decision a step.

An episode starts where the primary recovery of docs/design.md (the RBTS game) starts:
the fault has relocated the drone to its true start zone and the supervisor holds
y0 = UR_Σuc({(z, R, I) : z in the estimate}) over the plant G_M || G_E || G_D
(:func:`swarmdes.mission.primary.recovery_problem`). Each step the agent picks one
control decision γ = Σuc ∪ C with at most one event in C (action ``0``: C = ∅; action ``k``: C = the
k-th controllable event of the game's event order). The plant then fires, one at a
time, events of γ that are feasible in its true state (its low-level behaviour, drawn
with the episode's random generator) until an observable event σ happens, and the
estimate moves to NX_σ(UR_γ(y)), exactly the Z-state turn of the RBTS.

The decisions "the recovery supervisor allows" at y are the winning ones of the
maximally permissive strategy (:func:`~swarmdes.recovery.engines.solve_fixpoint`,
``winning_decisions``) restricted to at most one event in C; following only them keeps every episode
safe (the fixpoint's guarantee). The paper's strategy, the RBTS supervisor built by
:func:`~swarmdes.mission.primary.recover_estimate` (depth-first, ``first`` selection;
"A Case Study in Recovery of Drones using Discrete-Event Systems", Burns et al.,
arXiv 2604.21740, Sec. II-B), is exposed as :meth:`RecoveryWorld.rbts_action`.

Backends (:data:`BACKENDS`, docs/envs.md): on ``event`` the plant's choice among the
feasible events of γ is drawn with the episode's generator and no time passes; on
``kinematic`` (:mod:`.kinematic`, loaded only when asked for) the lost drone flies
between two decisions and the geometry senses the event, as in the hybrid loop.
:func:`make_world` builds either.

This module needs only the standard library; the environments wrap it.
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

from ..des.errors import ModelError
from ..mission.catalogue import PAPER_TRIALS
from ..mission.compass import NFZ_STATE, border_state, or_state
from ..mission.grid import MapSpec, ZoneEstimate
from ..mission.primary import recover_estimate, start_state
from ..recovery.engines import FixpointResult, solve_fixpoint
from ..recovery.game import CompiledGame, IndexEstimate
from ..recovery.modes import MODES, PRIMARY, SECONDARY, STALL
from ..recovery.supervisor import RecoverySupervisor

__all__ = [
    "BACKENDS",
    "REWARDS",
    "make_world",
    "action_index",
    "default_scenarios",
    "zone_of",
    "StepOutcome",
    "RecoveryWorld",
    "MODE_INDEX",
]

#: The environments' backends. ``event``: one step is one decision and the plant's next
#: observable event, drawn at random among the feasible events of γ, with no clock.
#: ``kinematic``: the same decision, then the lost drone flies as a point mass under
#: the simulation's PID from where it is until the simulation's geometry senses the
#: next event (:class:`~swarmdes.envs.kinematic.KinematicWorld`); docs/envs.md.
BACKENDS: tuple[str, ...] = ("event", "kinematic")

#: Reward of each outcome (docs/envs.md): reaching the OR, an unsafe entry (an unsafe
#: zone or the NFZ), a stall (no event of γ feasible), and the cost of each step.
REWARDS: dict[str, float] = {"recovered": 1.0, "unsafe": -1.0, "stalled": -1.0, "step": -0.01}

#: Events the plant may fire without an observation inside one step, at most (the
#: unobservable reach of the map is finite, but a random plant could loop in it).
MAX_SILENT_EVENTS = 64


def default_scenarios(spec: MapSpec | None = None) -> tuple[ZoneEstimate, ...]:
    """The recoverable estimates of Table I (trials 1 to 3), the default episode pool."""
    if spec is not None and spec != MapSpec():
        raise ModelError("a custom map needs an explicit estimate (the Table I pool is 5 x 5)")
    return tuple(t.estimate for t in PAPER_TRIALS if t.recoverable)


def zone_of(spec: MapSpec, gm_state: str) -> int:
    """The zone number of a G_M state (the OR for its border state), ``0`` for the NFZ."""
    if gm_state == NFZ_STATE:
        return 0
    if gm_state in (border_state(spec.or_zone), or_state(spec.or_zone)):
        return spec.or_zone
    return int(gm_state)


@dataclass(frozen=True)
class _Solved:
    game: CompiledGame
    supervisor: RecoverySupervisor
    fixpoint: FixpointResult


@lru_cache(maxsize=64)
def _solve(spec: MapSpec, estimate: ZoneEstimate) -> _Solved:
    rec = recover_estimate(spec, estimate, record=False)
    if not rec.recoverable or rec.result.supervisor is None:
        raise ModelError(
            f"estimate {{{', '.join(map(str, estimate))}}} is not recoverable ({rec.reason}); "
            "an episode needs a recoverable estimate"
        )
    game = rec.result.game
    return _Solved(game, rec.result.supervisor, solve_fixpoint(game, record=False))


@dataclass(frozen=True)
class StepOutcome:
    """What one decision produced: the events fired, the observed one, the verdicts."""

    events: tuple[str, ...]
    observed: str | None
    recovered: bool
    unsafe: bool
    stalled: bool

    @property
    def done(self) -> bool:
        return self.recovered or self.unsafe or self.stalled

    @property
    def reward(self) -> float:
        if self.recovered:
            return REWARDS["recovered"]
        if self.unsafe:
            return REWARDS["unsafe"]
        if self.stalled:
            return REWARDS["stalled"]
        return REWARDS["step"]


class RecoveryWorld:
    """One lost drone's discrete episode (see the module docstring).

    ``estimate`` must be recoverable; ``start`` is the true start zone (in the
    estimate). ``rng`` draws the plant's choice among enabled feasible events.
    """

    def __init__(
        self, spec: MapSpec, estimate: Sequence[int], start: int, rng: random.Random
    ) -> None:
        est = spec.validate_estimate(estimate)
        if start not in est:
            raise ModelError(f"start zone {start} is not in the estimate {set(est)}")
        solved = _solve(spec, est)
        self.spec = spec
        self.estimate: ZoneEstimate = est
        self.start = start
        self.game = solved.game
        self.supervisor = solved.supervisor
        self.fixpoint = solved.fixpoint
        self.rng = rng
        game = self.game
        #: Action k > 0 enables the k-th controllable event (game order); 0 enables none.
        self.controllable: tuple[int, ...] = tuple(
            i for i, e in enumerate(game.events) if e.controllable
        )
        self.state = game.index[start_state(start)]
        self.y: IndexEstimate = game.y0
        self.mode = PRIMARY
        self.last_event: str | None = None
        self.unsafe_zones = frozenset(spec.unsafe_zones)

    # -- vocabulary --------------------------------------------------------------------

    @property
    def num_actions(self) -> int:
        return 1 + len(self.controllable)

    def action_names(self) -> tuple[str, ...]:
        """``"none"`` then the controllable event of each action."""
        return ("none", *(self.game.events[i].name for i in self.controllable))

    def event_names(self) -> tuple[str, ...]:
        return self.game.event_names

    def action_mask_bits(self, action: int) -> int:
        """γ of an action as an event bitmask over the game's events."""
        action = action_index(action, self.num_actions)
        mask = self.game.uncontrollable_mask
        if action:
            mask |= 1 << self.controllable[action - 1]
        return mask

    def _action_of(self, decision: frozenset[str]) -> int | None:
        if not decision:
            return 0
        if len(decision) > 1:
            return None
        (name,) = decision
        pos = self.game.event_names.index(name)
        return 1 + self.controllable.index(pos)

    # -- what the supervisor knows -------------------------------------------------------

    def estimate_zones(self) -> frozenset[int]:
        """The zones of the current estimate (0 is the NFZ)."""
        return frozenset(zone_of(self.spec, str(self.game.states[s][0])) for s in self.y)

    def true_zone(self) -> int:
        return zone_of(self.spec, str(self.game.states[self.state][0]))

    def allowed_actions(self) -> list[int]:
        """The actions whose γ the maximally permissive recovery supervisor allows at y."""
        if self.mode != PRIMARY:
            return []
        out: list[int] = []
        for choice in self.fixpoint.winning_decisions(self.y):
            a = self._action_of(choice[0])
            if a is not None:
                out.append(a)
        return sorted(set(out))

    def rbts_action(self) -> int | None:
        """The paper's strategy at y (``None`` off its Y-states or for two or more events in C)."""
        dec = self.supervisor.decision.get(self.y)
        return None if dec is None or self.mode != PRIMARY else self._action_of(dec)

    # -- the plant's turn ------------------------------------------------------------------

    def step(self, action: int) -> StepOutcome:
        """Enable γ(action), let the plant run to its next observation, update y."""
        if self.mode != PRIMARY:
            raise ModelError(f"the episode is over (mode {self.mode}); reset it")
        game = self.game
        mask = self.action_mask_bits(action)  # checked before anything moves
        ur = game.unobservable_reach(self.y, mask)
        fired: list[str] = []
        observed: str | None = None
        for _ in range(MAX_SILENT_EVENTS):
            live = mask & game.feasible[self.state]
            enabled = [e for e in range(len(game.events)) if live >> e & 1]
            if not enabled:
                break
            e = self._plant_event(enabled)
            self.state = game.succ[e][self.state]
            fired.append(game.events[e].name)
            if game.events[e].observable:
                observed = game.events[e].name
                self.y = game.next_estimate(ur, e)
                break
            if self._unsafe_now() or game.is_target[self.state]:
                break
        if observed is None and not fired:
            self.mode = STALL
            return self._outcome(fired, None, stalled=True)
        if observed is None:
            self.y = ur
        self.last_event = observed
        unsafe = self._unsafe_now()
        recovered = bool(game.is_target[self.state]) and not unsafe
        if unsafe:
            self.mode = STALL
        elif recovered:
            self.mode = SECONDARY
        return self._outcome(fired, observed, recovered=recovered, unsafe=unsafe)

    def _plant_event(self, enabled: list[int]) -> int:
        """The plant's next event among the feasible events of γ (``enabled``, not empty).

        On the event backend, a uniform draw with the episode's generator (its
        low-level behaviour); the kinematic backend flies to it instead.
        """
        return enabled[self.rng.randrange(len(enabled))]

    @property
    def sim_time(self) -> float:
        """Simulated seconds since the episode began (0: the event backend has no clock)."""
        return 0.0

    def continuous_state(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """Position (m) and velocity (m/s) of the lost drone; only a flying backend has them."""
        raise ModelError("the event backend has no continuous state; use backend='kinematic'")

    def _unsafe_now(self) -> bool:
        z = self.true_zone()
        return z == 0 or z in self.unsafe_zones

    def _outcome(
        self,
        fired: list[str],
        observed: str | None,
        recovered: bool = False,
        unsafe: bool = False,
        stalled: bool = False,
    ) -> StepOutcome:
        return StepOutcome(tuple(fired), observed, recovered, unsafe, stalled)


def action_index(action: object, num_actions: int) -> int:
    """``action`` as an index in ``0..num_actions-1``: an integer (Python's, NumPy's, or
    a 0-d integer array, as ``Discrete.sample()`` gives). A float (``1.7`` was read as
    action 1), a string, a bool or a list is refused with :class:`ModelError`."""
    value: object = action
    if getattr(value, "shape", None) == () and hasattr(value, "item"):
        value = value.item()  # a 0-d array or NumPy scalar: its Python value
    if isinstance(value, bool) or not isinstance(value, int):
        raise ModelError(f"an action must be an integer in 0..{num_actions - 1}, got {action!r}")
    if not 0 <= value < num_actions:
        raise ModelError(f"action {value} is outside 0..{num_actions - 1}")
    return value


def make_world(
    backend: str,
    spec: MapSpec,
    estimate: Sequence[int],
    start: int,
    rng: random.Random,
    flight_dt: float | None = None,
) -> RecoveryWorld:
    """The world of one episode on ``backend`` (one of :data:`BACKENDS`).

    ``flight_dt``: the kinematic backend's integration (and sensing) step in seconds
    (``None``: :data:`~swarmdes.envs.kinematic.FLIGHT_DT`); the event backend refuses it.
    """
    if backend == "event":
        if flight_dt is not None:
            raise ModelError("flight_dt is a setting of the kinematic backend")
        return RecoveryWorld(spec, estimate, start, rng)
    if backend == "kinematic":
        # Loaded here: the event backend never imports NumPy or the simulation.
        from .kinematic import KinematicWorld

        return KinematicWorld(spec, estimate, start, rng, flight_dt=flight_dt)
    raise ModelError(f"backend {backend!r} is not one of {', '.join(BACKENDS)}")


#: The index of each mode in the observation (``MODES`` is the one home of the names).
MODE_INDEX: dict[str, int] = {m: i for i, m in enumerate(MODES)}
