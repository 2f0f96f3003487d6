"""Monolithic supervisor synthesis and the two checks it guarantees.

``supcon(G, E)`` is the supremal controllable and nonblocking sublanguage of
``L_m(G) ∩ L_m(E')``, where ``E'`` is the specification lifted to the plant alphabet
(Ramadge & Wonham, *SIAM J. Control Optim.* 25(1), 1987; Wonham & Cai, *Supervisory
Control of Discrete-Event Systems*, 2019, Sec. 3.5; Cassandras & Lafortune 2008,
Sec. 3.4.5). It is computed, like libFAUDES's ``SupCon``, on the reachable product
``G x E'``: states where the plant enables an uncontrollable event the spec forbids are
removed, together with every state that reaches them by uncontrollable events and every
state that can no longer reach a marked state, until nothing changes; the accessible
remainder is the supervisor. Its states are ``(plant_state, spec_state)`` pairs. The
removed bad states are not expanded, which leaves the supervisor unchanged.

Controllability of the plant's events decides: the spec's own event attributes are
ignored (libFAUDES likewise takes them from the plant ``System``). Two implementations
give the same automaton: a pure-Python reference and a NumPy kernel
(:mod:`swarmdes.des._kernels`) used for large products when NumPy is installed.
"""

from __future__ import annotations

import time
import warnings
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from ..foundation.errors import SwarmdesWarning
from ..foundation.memory import collector_paused
from ._flat import flat_supcon, product_name
from .automaton import Automaton, State
from .compose import product
from .errors import ModelError
from .events import Event, merge_alphabets
from .reach import accessible_states, coaccessible_states

__all__ = [
    "supcon",
    "supcon_many",
    "SynthesisProblem",
    "SynthesisResult",
    "synthesize",
    "is_controllable",
    "controllability_counterexample",
    "is_nonblocking",
    "blocking_states",
    "METHODS",
]

#: ``auto`` picks ``numpy`` when the product of the component sizes (an upper bound
#: on the product's states) is at least :data:`AUTO_NUMPY_STATES`, else ``python``.
METHODS = ("auto", "numpy", "python")
#: Measured on the benchmark models (docs/limits.md): the pure-Python path is faster up
#: to about 3,000 explored states, and the bound overstates those 5 to 700 times.
AUTO_NUMPY_STATES = 20_000


# ---------------------------------------------------------------------------------
# checks


def _check_sub_alphabet(plant: Automaton, other: Automaton, role: str) -> None:
    extra = [e.name for e in other.events if not plant.has_event(e.name)]
    if extra:
        listed = ", ".join(repr(x) for x in extra)
        raise ModelError(
            f"{other.name}: {role} event(s) {listed} not in the alphabet of plant {plant.name}"
        )


def controllability_counterexample(plant: Automaton, supervisor: Automaton) -> str | None:
    """A witness that ``K = L(supervisor)`` is not controllable w.r.t. ``L(plant)``.

    ``K`` is controllable when ``K̄ Σuc ∩ L(G) ⊆ K̄`` (Ramadge & Wonham 1987), with
    ``Σuc`` the plant's uncontrollable events. Events outside the supervisor's
    alphabet are not restricted by it (it is lifted, as by libFAUDES ``InvProject``).
    Returns ``None`` when controllable, else the string ``s u`` as event names
    separated by single spaces: ``s ∈ K̄ ∩ L(G)``, ``u`` uncontrollable,
    ``su ∈ L(G) \\ K̄`` (the shortest such string, first in alphabet order).

    Raises :class:`ModelError` if the supervisor uses an event the plant lacks.
    """
    _check_sub_alphabet(plant, supervisor, "supervisor")
    if plant.initial is None or supervisor.initial is None:
        return None
    unc = plant.uncontrollable()
    pd, sd = plant.delta, supervisor.delta
    has = supervisor.has_event
    order = [e.name for e in plant.events]
    start = (plant.initial, supervisor.initial)
    parent: dict[tuple[State, State], tuple[tuple[State, State], str] | None] = {start: None}
    queue = deque([start])
    while queue:
        pair = queue.popleft()
        p, s = pair
        prow, srow = pd[p], sd[s]
        for e in order:
            p2 = prow.get(e)
            if p2 is None:
                continue
            if has(e):
                s2 = srow.get(e)
                if s2 is None:
                    if e in unc:
                        return " ".join([*_trace(parent, pair), e])
                    continue
            else:
                s2 = s
            nxt = (p2, s2)
            if nxt not in parent:
                parent[nxt] = (pair, e)
                queue.append(nxt)
    return None


def _trace(parent: Mapping[Any, tuple[Any, str] | None], node: Any) -> list[str]:
    out: list[str] = []
    step = parent[node]
    while step is not None:
        node, e = step
        out.append(e)
        step = parent[node]
    out.reverse()
    return out


def is_controllable(plant: Automaton, supervisor_or_spec: Automaton) -> bool:
    """Whether ``L(supervisor_or_spec)`` is controllable w.r.t. ``L(plant)`` and Σuc."""
    return controllability_counterexample(plant, supervisor_or_spec) is None


def blocking_states(g: Automaton) -> frozenset[State]:
    """Accessible states from which no marked state is reachable."""
    acc = accessible_states(g)
    return frozenset(acc - coaccessible_states(g, acc))


def is_nonblocking(g: Automaton) -> bool:
    """Whether every accessible state is coaccessible, i.e. ``L(G)`` equals the prefix
    closure of ``L_m(G)`` (Cassandras & Lafortune 2008, Sec. 2.2.1)."""
    return not blocking_states(g)


# ---------------------------------------------------------------------------------
# problem and result


@dataclass(frozen=True)
class SynthesisProblem:
    """A monolithic synthesis problem: plant components and specification components.

    The plant is the product of ``plants``; the specification is the product of
    ``specs`` lifted to the plant alphabet (no specs: no restriction beyond
    nonblocking). Supervisor states are ``(plant_tuple, spec_tuple)`` with one entry
    per component. ``method`` is one of :data:`METHODS`; ``verify`` checks the
    result's controllability and nonblocking independently of the fixpoint.
    """

    plants: tuple[Automaton, ...]
    specs: tuple[Automaton, ...] = ()
    name: str = "supervisor"
    method: str = "auto"
    verify: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "plants", tuple(self.plants))
        object.__setattr__(self, "specs", tuple(self.specs))
        if not self.plants:
            raise ModelError("synthesis problem without a plant")
        if self.method not in METHODS:
            raise ModelError(f"unknown synthesis method {self.method!r} (use one of {METHODS})")

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "plants": [a.name for a in self.plants],
            "specs": [a.name for a in self.specs],
            "method": self.method,
            "verify": self.verify,
        }


@dataclass(frozen=True, eq=False)
class SynthesisResult:
    """The supervisor and its figures.

    ``seconds`` covers the synthesis proper (product and fixpoint) up to the
    supervisor's state set; with the NumPy kernel the :class:`Automaton` object is
    only built on first access to :attr:`supervisor` and that time is recorded in
    ``timings["build"]``. ``controllable``/``nonblocking`` are ``None`` unless the
    problem asked to verify. ``product_states``/``product_transitions`` describe the
    part of the reachable ``plant x spec`` product the fixpoint ran on: the
    exploration does not expand *bad* states (where the plant enables an
    uncontrollable event the spec forbids), so what lies only behind them is not
    counted (the supervisor is the same; :mod:`swarmdes.des._flat` says why).
    """

    name: str
    states: int
    transitions: int
    seconds: float
    controllable: bool | None
    nonblocking: bool | None
    method: str
    product_states: int
    product_transitions: int
    iterations: int
    problem: SynthesisProblem | None = None
    timings: dict[str, float] = field(default_factory=dict)
    _build: Callable[[], Automaton] | None = field(default=None, repr=False)

    @cached_property
    def supervisor(self) -> Automaton:
        assert self._build is not None
        t0 = time.perf_counter()
        with collector_paused():
            sup = self._build()
        self.timings["build"] = time.perf_counter() - t0
        return sup

    @property
    def is_empty(self) -> bool:
        return self.states == 0

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "states": self.states,
            "transitions": self.transitions,
            "seconds": self.seconds,
            "controllable": self.controllable,
            "nonblocking": self.nonblocking,
            "method": self.method,
            "product_states": self.product_states,
            "product_transitions": self.product_transitions,
            "iterations": self.iterations,
            "timings": dict(self.timings),
            "problem": None if self.problem is None else self.problem.to_dict(),
        }

    def to_text(self) -> str:
        """Two lines: the supervisor's size, then the product, time and verdicts."""
        empty = " (empty: no controllable nonblocking behaviour)" if self.is_empty else ""
        return (
            f"supervisor {self.name!r}: {self.states} states, {self.transitions} transitions"
            f"{empty}\n"
            f"  product {self.product_states} states; {self.seconds:.3f} s "
            f"({self.method}); controllable {self.controllable}, "
            f"nonblocking {self.nonblocking}"
        )


# ---------------------------------------------------------------------------------
# synthesis front ends


def supcon(
    plant: Automaton,
    spec: Automaton,
    *,
    name: str | None = None,
    method: str = "auto",
    max_states: int | None = None,
    max_transitions: int | None = None,
) -> Automaton:
    """The supervisor for ``plant`` and ``spec`` (see the module docstring).

    The spec may use fewer events than the plant (it is lifted with
    :func:`swarmdes.des.compose.lift`); an event outside the plant's alphabet raises
    :class:`ModelError`. States are ``(plant_state, spec_state)``; the empty
    automaton is returned when no nonblocking controllable behaviour exists.
    ``max_states`` / ``max_transitions`` bound the product explored (see
    :func:`synthesize`).
    """
    res = _solve(
        [plant],
        [spec],
        (False, False),
        name or f"supcon({plant.name},{spec.name})",
        method,
        verify=False,
        limits=(max_states, max_transitions),
    )
    return res.supervisor


def supcon_many(
    plants: Sequence[Automaton],
    specs: Sequence[Automaton],
    *,
    name: str | None = None,
    method: str = "auto",
    max_states: int | None = None,
    max_transitions: int | None = None,
) -> Automaton:
    """:func:`supcon` of the product of ``plants`` and the product of ``specs``.

    States are ``(plant_tuple, spec_tuple)``, as for
    ``supcon(product(*plants), product(*specs))``. ``max_states`` /
    ``max_transitions`` bound the product explored (see :func:`synthesize`).
    """
    return synthesize(
        SynthesisProblem(tuple(plants), tuple(specs), name or "supervisor", method, verify=False),
        max_states=max_states,
        max_transitions=max_transitions,
    ).supervisor


def synthesize(
    problem: SynthesisProblem,
    *,
    max_states: int | None = None,
    max_transitions: int | None = None,
) -> SynthesisResult:
    """Solve ``problem``; the supervisor automaton is built lazily (NumPy kernel).

    The product of all components is explored before the fixpoint; a product of ``k``
    automata of ``n`` states can have ``n^k``. Past ``max_states`` product states or
    ``max_transitions`` product transitions (counted as they are found, the bad
    states included, so the same figures as ``product_states`` and
    ``product_transitions``; with ``verify`` the plant's own product too) it stops
    with :class:`~swarmdes.des.errors.ConstructionTooLarge` (``None``, the default:
    no limit).

    Like every supcon, this assumes the supervisor observes every event. When the
    plant has unobservable events it warns (:class:`SwarmdesWarning`): the result may
    disable an event after a string that an observer-based supervisor cannot tell
    from one after which it must stay enabled. :func:`swarmdes.des.normal.supcon_normal`
    is the supervisor that sees only the observable events.
    """
    hidden = sorted({e.name for a in problem.plants for e in a.events if not e.observable})
    if hidden:
        warnings.warn(
            f"{problem.name}: the plant has unobservable event(s) {', '.join(hidden)}; "
            "supcon assumes the supervisor sees them, so it may not be implementable "
            "by a supervisor that observes only the observable events (use "
            "supcon --normal for the supremal controllable and normal supervisor)",
            SwarmdesWarning,
            stacklevel=2,
        )
    res = _solve(
        list(problem.plants),
        list(problem.specs),
        (True, True),
        problem.name,
        problem.method,
        problem.verify,
        limits=(max_states, max_transitions),
    )
    object.__setattr__(res, "problem", problem)
    return res


def _plant_alphabet(plants: Sequence[Automaton]) -> tuple[Event, ...]:
    return merge_alphabets((p.events for p in plants), where="plant")


def _align(spec: Automaton, plant_events: Mapping[str, Event], plant_name: str) -> Automaton:
    """``spec`` with the plant's event attributes (its events must be plant events)."""
    extra = [e.name for e in spec.events if e.name not in plant_events]
    if extra:
        listed = ", ".join(repr(x) for x in extra)
        raise ModelError(
            f"{spec.name}: spec event(s) {listed} not in the alphabet of plant {plant_name}"
        )
    events = tuple(plant_events[e.name] for e in spec.events)
    if events == spec.events:
        return spec
    return spec.replace(events=events)


def _estimate(parts: Sequence[Automaton]) -> int:
    size = 1
    for a in parts:
        size *= max(a.num_states, 1)
        if size > 10**9:
            break
    return size


def _solve(
    plants: list[Automaton],
    specs: list[Automaton],
    tupled: tuple[bool, bool],
    name: str,
    method: str,
    verify: bool,
    limits: tuple[int | None, int | None] = (None, None),
) -> SynthesisResult:
    if method not in METHODS:
        raise ModelError(f"unknown synthesis method {method!r} (use one of {METHODS})")
    if not plants:
        raise ModelError("synthesis without a plant")
    if method == "auto":
        big = _estimate(plants + specs) >= AUTO_NUMPY_STATES
        if big:  # (the kernels' module is imported only for a problem that may use it)
            from ._kernels import numpy_available

            method = "numpy" if numpy_available() else "python"
        else:
            method = "python"
    if method == "numpy":
        import numpy  # noqa: F401  (imported before the clock starts: a one-time cost)
    t0 = time.perf_counter()
    alphabet = _plant_alphabet(plants)
    by_name = {e.name: e for e in alphabet}
    plant_name = "||".join(p.name for p in plants)
    specs = [_align(s, by_name, plant_name) for s in specs]
    with collector_paused():
        if method == "numpy":
            return _solve_numpy(plants, specs, alphabet, tupled, name, verify, t0, limits)
        return _solve_python(plants, specs, alphabet, tupled, name, verify, t0, limits)


# -- pure Python (small problems) -------------------------------------------------------


def _solve_python(
    plants: list[Automaton],
    specs: list[Automaton],
    alphabet: tuple[Event, ...],
    tupled: tuple[bool, bool],
    name: str,
    verify: bool,
    t0: float,
    limits: tuple[int | None, int | None],
) -> SynthesisResult:
    n_sup, t_sup, n_prod, t_prod, iterations, build = flat_supcon(
        plants, specs, alphabet, tupled, name, limits
    )
    seconds = time.perf_counter() - t0
    controllable = nonblocking = None
    timings = {"synthesis": seconds}
    if verify:
        t1 = time.perf_counter()
        plant = (
            product(*plants, max_states=limits[0], max_transitions=limits[1])
            if tupled[0]
            else plants[0]
        )
        plant = plant.replace(events=alphabet) if plant.events != alphabet else plant
        sup = build()
        controllable = is_controllable(plant, sup)
        nonblocking = is_nonblocking(sup)
        timings["verify"] = time.perf_counter() - t1
        built = sup
        build = lambda: built  # noqa: E731  (built once, for the check)
    return SynthesisResult(
        name,
        n_sup,
        t_sup,
        seconds,
        controllable,
        nonblocking,
        "python",
        n_prod,
        t_prod,
        iterations,
        None,
        timings,
        build,
    )


# -- NumPy kernel -----------------------------------------------------------------------


def _kernel_component(a: Automaton, index: Mapping[str, int]) -> Any:
    from ._kernels import KernelComponent

    pos = {s: i for i, s in enumerate(a.states)}
    n = len(a.states)
    cols: dict[int, list[int]] = {index[e.name]: [-1] * n for e in a.events}
    for s, e, t in a.transitions:
        cols[index[e]][pos[s]] = pos[t]
    return KernelComponent(
        n,
        pos[a.initial] if a.initial is not None else 0,
        tuple(s in a.marked for s in a.states),
        {e: tuple(c) for e, c in cols.items()},
    )


def _solve_numpy(
    plants: list[Automaton],
    specs: list[Automaton],
    alphabet: tuple[Event, ...],
    tupled: tuple[bool, bool],
    name: str,
    verify: bool,
    t0: float,
    limits: tuple[int | None, int | None],
) -> SynthesisResult:
    from ._kernels import explore_product, supcon_fixpoint, verify_arrays

    index = {e.name: i for i, e in enumerate(alphabet)}
    unc = [not e.controllable for e in alphabet]
    parts = plants + specs
    comps = [_kernel_component(a, index) for a in parts]
    bounded = (product_name(parts), *limits) if limits != (None, None) else None
    prod = explore_product(comps, len(alphabet), len(plants), unc, limits=bounded)
    arrays = supcon_fixpoint(prod, unc)
    seconds = time.perf_counter() - t0
    timings = {"synthesis": seconds}
    controllable = nonblocking = None
    if verify:
        t1 = time.perf_counter()
        controllable, nonblocking = verify_arrays(arrays, unc)
        timings["verify"] = time.perf_counter() - t1
    n_plant = len(plants)

    def build() -> Automaton:
        if arrays.num_states == 0:
            return Automaton.empty(name, alphabet)
        comp = prod.component_states(arrays.order).T.tolist()
        columns = [[a.states[i] for i in col] for a, col in zip(parts, comp, strict=True)]
        plant_cols, spec_cols = columns[:n_plant], columns[n_plant:]
        p_labels: list[Any] = list(zip(*plant_cols, strict=True)) if tupled[0] else plant_cols[0]
        if tupled[1]:
            s_labels: list[Any] = (
                list(zip(*spec_cols, strict=True)) if spec_cols else [()] * arrays.num_states
            )
        else:
            s_labels = spec_cols[0]
        labels = list(zip(p_labels, s_labels, strict=True))
        names = [e.name for e in alphabet]
        events = [names[e] for e in arrays.evt.tolist()]
        arcs = zip(arrays.src.tolist(), events, arrays.dst.tolist(), strict=True)
        marked = arrays.marked.nonzero()[0].tolist()
        # valid by construction (distinct product codes, one target per state and event)
        return Automaton._from_indexed(name, labels, tuple(alphabet), arcs, marked)

    return SynthesisResult(
        name,
        arrays.num_states,
        arrays.num_transitions,
        seconds,
        controllable,
        nonblocking,
        "numpy",
        prod.n,
        int(prod.src.size),
        arrays.iterations,
        None,
        timings,
        build,
    )
