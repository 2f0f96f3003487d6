"""Executors: the run-time state of one supervisor (automaton or recovery strategy).

A :class:`SupervisorExecutor` holds the current supervisor state (or state
estimate), answers :meth:`~SupervisorExecutor.enabled` and takes
:meth:`~SupervisorExecutor.observe`. An observed event that is not enabled, or that
is not possible in any state of the estimate, raises
:class:`~swarmdes.recovery.errors.DesynchronizationError` carrying the event and the
estimate. Executors are strict: every event a supervisor has to react to must be in
its alphabet. :class:`RelaxedExecutor` runs the finite-memory strategy of the relaxed
``observe`` question (docs/relaxed.md); it also says when the strategy has given up
(it saves no start any more).
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping
from typing import Any

from ..des.automaton import Automaton, State
from ..des.errors import ModelError
from .errors import DesynchronizationError
from .relaxed import RelaxedStrategy, StrategyState
from .supervisor import RecoverySupervisor

__all__ = [
    "SupervisorExecutor",
    "AutomatonExecutor",
    "RecoveryExecutor",
    "RelaxedExecutor",
    "executor_for",
]


class SupervisorExecutor:
    """The run-time state of one supervisor. Subclasses implement the three queries."""

    name: str = "supervisor"

    @property
    def alphabet(self) -> frozenset[str]:
        raise NotImplementedError

    @property
    def estimate(self) -> frozenset[Hashable]:
        """The plant states (or supervisor state) the executor currently believes in."""
        raise NotImplementedError

    def enabled(self) -> frozenset[str]:
        """The events the supervisor allows now."""
        raise NotImplementedError

    def observe(self, event: str) -> None:
        """Advance on an observed event; :class:`DesynchronizationError` if impossible."""
        raise NotImplementedError

    def reset(self) -> None:
        raise NotImplementedError


def _strategy_step(
    executor: Any, observable: dict[str, bool], step: Mapping[Any, Any], state: Any, event: str
) -> Any:
    """The state a strategy executor (:class:`RecoveryExecutor`,
    :class:`RelaxedExecutor`) moves to on ``event``: unchanged for an unobservable
    event; :class:`DesynchronizationError` for an event outside the alphabet, after
    the target, not enabled, or with no successor in ``step``."""

    def refused(*reason: str) -> DesynchronizationError:
        # the estimate is computed only for the error (this runs on every event)
        return DesynchronizationError(event, executor.estimate, executor.name, *reason)

    if event not in observable:
        raise refused("is not in the supervisor's alphabet")
    if executor.at_target:
        raise refused("arrived after the recovery target")
    if event not in executor.enabled():
        raise refused()
    if not observable[event]:
        return state
    nxt = step.get((state, event))
    if nxt is None:
        raise refused("is not possible in any state of the estimate")
    return nxt


class AutomatonExecutor(SupervisorExecutor):
    """A deterministic automaton supervisor: enabled = the events defined at the state.

    ``observe(e)`` follows ``δ(state, e)``; an undefined transition (including an
    event outside the alphabet) raises :class:`DesynchronizationError` with the
    estimate ``{state}``.
    """

    def __init__(self, automaton: Automaton, state: State | None = None) -> None:
        if automaton.is_empty:
            raise ModelError(f"{automaton.name}: cannot execute the empty supervisor")
        if state is not None and not automaton.has_state(state):
            raise ModelError(f"{automaton.name}: unknown start state {state!r}")
        self.automaton = automaton
        self.name = automaton.name
        self._start = automaton.initial if state is None else state
        self.state: State = self._start

    @property
    def alphabet(self) -> frozenset[str]:
        return frozenset(self.automaton.event_names)

    @property
    def estimate(self) -> frozenset[Hashable]:
        return frozenset({self.state})

    def enabled(self) -> frozenset[str]:
        return frozenset(self.automaton.enabled(self.state))

    def is_marked(self) -> bool:
        return self.automaton.is_marked(self.state)

    def observe(self, event: str) -> None:
        if not self.automaton.has_event(event):
            raise DesynchronizationError(
                event, self.estimate, self.name, "is not in the supervisor's alphabet"
            )
        nxt = self.automaton.step(self.state, event)
        if nxt is None:
            raise DesynchronizationError(event, self.estimate, self.name)
        self.state = nxt

    def reset(self, state: State | None = None) -> None:
        self.state = self._start if state is None else state


class RecoveryExecutor(SupervisorExecutor):
    """A recovery supervisor (RBTS strategy) executed on the current Y-state.

    ``enabled()`` is the decision γ = Σuc ∪ C of the current Y-state (Σuc alone at a
    target). ``observe(σ)`` moves to NX_σ(UR_γ(y)); σ outside γ raises
    :class:`DesynchronizationError` ("not enabled"), σ in γ but possible in no state
    of the estimate raises it too ("not possible in any state of the estimate"). An
    unobservable event leaves the Y-state unchanged (UR_γ(y) already covers it).
    """

    def __init__(self, supervisor: RecoverySupervisor, name: str = "primary") -> None:
        self.supervisor = supervisor
        self.name = name
        self.y = supervisor.y0
        self._observable = {e.name: e.observable for e in supervisor.game.events}

    @property
    def alphabet(self) -> frozenset[str]:
        return frozenset(self._observable)

    @property
    def estimate(self) -> frozenset[Hashable]:
        return frozenset(self.supervisor.estimate_states(self.y))

    @property
    def at_target(self) -> bool:
        return self.y in self.supervisor.targets

    @property
    def state_name(self) -> str:
        return self.supervisor.state_names()[self.y]

    def enabled(self) -> frozenset[str]:
        return self.supervisor.enabled(self.y)

    def possible(self) -> frozenset[str]:
        """The enabled events possible in some state of the estimate.

        These are exactly the transitions of :meth:`RecoverySupervisor.to_automaton`
        at the current Y-state (unobservable enabled events are self-loops there).
        """
        if self.at_target:
            return frozenset()
        out = set()
        for e in self.enabled():
            if not self._observable[e] or (self.y, e) in self.supervisor.step:
                out.add(e)
        return frozenset(out)

    def observe(self, event: str) -> None:
        self.y = _strategy_step(self, self._observable, self.supervisor.step, self.y, event)

    def reset(self) -> None:
        self.y = self.supervisor.y0


class RelaxedExecutor(SupervisorExecutor):
    """A relaxed ``observe`` strategy executed on its current state q.

    q is a pair (tagged estimate, bitmask of the starts it still saves), starting at
    ``strategy.initial``. ``enabled()`` is ``strategy.enabled(q)`` (Σuc alone at a
    target or once the strategy saves nothing); ``observe(σ)`` follows
    ``strategy.step``, with the same errors as :class:`RecoveryExecutor`: an event
    outside the alphabet, after the target, not enabled, or with no successor (the
    drone's run is none the strategy foresaw: it is from an abandoned start whose
    states were dropped) raises :class:`DesynchronizationError`. :attr:`gave_up` is
    true once q saves no start (docs/relaxed.md, the strategy's memory).
    """

    def __init__(self, strategy: RelaxedStrategy, name: str = "primary") -> None:
        self.strategy = strategy
        self.name = name
        self.q: StrategyState = strategy.initial
        self._observable = {e.name: e.observable for e in strategy.game.events}

    @property
    def alphabet(self) -> frozenset[str]:
        return frozenset(self._observable)

    @property
    def estimate(self) -> frozenset[Hashable]:
        """The plant states of the tagged pairs of q (their starts dropped)."""
        states = self.strategy.game.states
        return frozenset(states[s] for s, _k in self.q[0])

    @property
    def at_target(self) -> bool:
        return self.q in self.strategy.targets

    @property
    def gave_up(self) -> bool:
        """The strategy saves no start from q: it enables Σuc only (the drone stops)."""
        return self.q[1] == 0 and not self.at_target

    @property
    def saved_starts(self) -> int:
        """The bitmask (over the problem's sorted starts) of the starts q still saves."""
        return self.q[1]

    @property
    def state_name(self) -> str:
        return self.strategy.state_names()[self.q]

    def enabled(self) -> frozenset[str]:
        return self.strategy.enabled(self.q)

    def observe(self, event: str) -> None:
        self.q = _strategy_step(self, self._observable, self.strategy.step, self.q, event)

    def reset(self) -> None:
        self.q = self.strategy.initial


def executor_for(
    supervisor: Automaton | RecoverySupervisor | RelaxedStrategy, name: str | None = None
) -> SupervisorExecutor:
    """The executor of an automaton, a recovery supervisor or a relaxed strategy (a
    ``subset`` answer is a :class:`RecoverySupervisor` of W and runs as one)."""
    if isinstance(supervisor, RecoverySupervisor):
        return RecoveryExecutor(supervisor, name or "primary")
    if isinstance(supervisor, RelaxedStrategy):
        return RelaxedExecutor(supervisor, name or "primary")
    ex = AutomatonExecutor(supervisor)
    if name:
        ex.name = name
    return ex
