"""The pure-Python supcon for small problems: one pass over the flat product.

The supremal controllable nonblocking sublanguage (Wonham & Ramadge; Cassandras &
Lafortune 2008, Sec. 3.4.5) of the plant components against the specification
components lifted to the plant alphabet, computed on the reachable synchronous
product of *all* components at once. No intermediate automaton is built (the plant
product, the spec product and the lifted spec of the textbook construction each cost
a validated :class:`Automaton`); states are numbered as they are found and the
fixpoint runs on integer lists. On small products this is faster than the NumPy
kernel, whose fixed cost per breadth-first level dominates there. The supervisor
:class:`Automaton` is built only when asked for.

Speed comes from three choices:

- A product state is one mixed-radix integer ``plant_code + P * spec_code`` (``P``
  the size of the plant code space). The moves of a plant code (every plant event
  the plant components agree on, with its code change) and those of a spec code
  (every event the lifted spec allows, with its code change) are worked out once per
  distinct plant code and spec code and kept; a product state then costs one look-up
  of each and one dictionary probe per proposed event.
- *Bad* states, where the plant enables an uncontrollable event that the spec
  forbids, are not expanded. The supervisor is unchanged. Let ``A`` be the
  supervisor on the whole reachable product: it keeps no bad state, so its states
  are reached through non-bad states only and are found by the pruned exploration,
  which gives them all their transitions. There ``A`` still has no uncontrollable
  transition leaving it and every state of it still reaches a marked one inside it,
  so ``A`` lies within the supervisor ``B`` of the pruned product, and the same
  argument the other way gives ``B`` within ``A``. The figures
  ``product_states``/``product_transitions`` describe the pruned product.
- The uncontrollable reverse graph is built only when a closure needs it; the
  supervisor's transition triples only when it is built.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from typing import Any

from .automaton import Automaton
from .errors import ConstructionTooLarge
from .events import Event

__all__ = ["flat_supcon", "product_name"]

_UNBOUNDED = sys.maxsize  # no limit: a compare that never fires
#: States found between two looks at the transitions listed (a look is a call).
_STRIDE = 4096

#: A component as the exploration sees it: (radix, size, successors by state number).
_Part = tuple[int, int, list[dict[str, int]]]
#: A plant code's moves ``(event, code change, uncontrollable)`` and the
#: uncontrollable ones the spec takes part in (``None`` when there are none).
_PlantRow = tuple[list[tuple[str, int, bool]], frozenset[str] | None]


def flat_supcon(
    plants: Sequence[Automaton],
    specs: Sequence[Automaton],
    alphabet: tuple[Event, ...],
    tupled: tuple[bool, bool],
    name: str,
    limits: tuple[int | None, int | None] = (None, None),
) -> tuple[int, int, int, int, int, Callable[[], Automaton]]:
    """The supervisor's sizes, the product's sizes, the outer iterations and a
    function that builds the supervisor.

    ``limits`` is ``(max_states, max_transitions)``: past either (``None``: no limit)
    the exploration stops with :class:`ConstructionTooLarge` naming the components
    (:func:`product_name`). The cost is one integer compare per state found: the
    states are counted there, and the transitions listed so far are looked at when
    the count reaches a checkpoint (every :data:`_STRIDE` states, and the state
    limit) and once at the end (docs/limits.md, "Synthesis").

    Supervisor states are ``(plant_state, spec_state)`` pairs as the textbook
    construction makes them: ``plant_state`` is the tuple of plant states when
    ``tupled[0]`` (else the one plant's state), ``spec_state`` likewise for the
    specifications (``()`` when there are none). The product sizes count the states
    found and the transitions leaving the states that are not bad (see the module
    docstring)."""
    comps = list(plants) + list(specs)
    n_plants = len(plants)
    n_comps = len(comps)
    if any(c.initial is None for c in comps):
        empty = Automaton.empty(name, alphabet)
        return 0, 0, 0, 0, 0, lambda: empty
    # Component states are numbered; a product state is the mixed-radix integer of its
    # components' numbers, plants first, so a step adds (new - old) * radix for each
    # moving component.
    number = [{q: i for i, q in enumerate(c.states)} for c in comps]
    size = [max(c.num_states, 1) for c in comps]
    radix: list[int] = []
    r = 1
    for i in range(n_comps):
        radix.append(r)
        r *= size[i]
    p_space = radix[n_plants] if n_plants < n_comps else r
    step: list[list[dict[str, int]]] = []
    for c, num in zip(comps, number, strict=True):
        delta = c.delta
        table = []
        for q in c.states:
            succ = {}
            for ev, t in delta[q].items():
                succ[ev] = num[t]
            table.append(succ)
        step.append(table)
    plant_row, spec_row = _row_makers(comps, n_plants, alphabet, radix, size, step, p_space)
    init = sum(number[i][c.initial] * radix[i] for i, c in enumerate(comps))

    # Breadth-first exploration. State k's transitions are tr_ev/tr_dst[first[k] :
    # first[k + 1]] (appended in state order); rev_all lists every state's
    # predecessors, for the coaccessibility pass.
    index: dict[int, int] = {init: 0}
    order: list[int] = [init]
    prows: dict[int, _PlantRow] = {}
    srows: dict[int, dict[str, int]] = {}
    first: list[int] = []
    tr_ev: list[str] = []
    tr_dst: list[int] = []
    u_src: list[int] = []
    u_dst: list[int] = []
    bad: list[int] = []
    rev_all: list[list[int]] = [[]]
    count = 1
    max_states, max_transitions = limits
    cap_states = _UNBOUNDED if max_states is None else max_states
    cap_transitions = _UNBOUNDED if max_transitions is None else max_transitions
    check_at = min(cap_states, _STRIDE)
    for k, code in enumerate(order):
        sc, pc = divmod(code, p_space)
        prow = prows.get(pc)
        if prow is None:
            prow = prows[pc] = plant_row(pc)
        moves, must = prow
        srow = srows.get(sc)
        if srow is None:
            srow = srows[sc] = spec_row(sc)
        first.append(len(tr_dst))
        if must is not None and not srow.keys() >= must:
            bad.append(k)
            continue
        get = srow.get
        for ev, dp, unc in moves:
            ds = get(ev)
            if ds is None:
                continue
            nxt = code + dp + ds
            j = index.setdefault(nxt, count)
            tr_ev.append(ev)
            tr_dst.append(j)
            if j == count:
                count += 1
                order.append(nxt)
                rev_all.append([k])
                if count > check_at:
                    _check(comps, count, len(tr_dst), cap_states, cap_transitions)
                    check_at = min(cap_states, count + _STRIDE)
            else:
                rev_all[j].append(k)
            if unc:
                u_src.append(k)
                u_dst.append(j)
    n = len(order)
    n_trans = len(tr_dst)
    _check(comps, n, n_trans, cap_states, cap_transitions)  # listed after the last check
    first.append(n_trans)
    marked = _marked(comps, number, radix, size, index, order)
    removed, iterations = _fixpoint(n, marked, bad, rev_all, u_src, u_dst)
    if removed[0]:
        empty = Automaton.empty(name, alphabet)
        return 0, 0, n, n_trans, iterations, lambda: empty

    # The supervisor: what is reachable from the initial state within the kept states.
    seen = bytearray(n)
    seen[0] = 1
    keep = [0]
    n_kept = 0
    for s in keep:
        for d in tr_dst[first[s] : first[s + 1]]:
            if removed[d]:
                continue
            n_kept += 1
            if not seen[d]:
                seen[d] = 1
                keep.append(d)

    def build() -> Automaton:
        # A label is (plant part, spec part); many states share a part, so each
        # part is decoded once per distinct plant or spec code.
        p_parts: dict[int, Any] = {}
        s_parts: dict[int, Any] = {}

        def label(code: int) -> tuple[Any, Any]:
            sc, pc = divmod(code, p_space)
            p = p_parts.get(pc)
            if p is None:
                x = tuple(comps[i].states[(pc // radix[i]) % size[i]] for i in range(n_plants))
                p = p_parts[pc] = x if tupled[0] else x[0]
            sp = s_parts.get(sc)
            if sp is None:
                x = tuple(
                    comps[i].states[(code // radix[i]) % size[i]] for i in range(n_plants, n_comps)
                )
                sp = s_parts[sc] = x if tupled[1] else x[0]
            return (p, sp)

        # Kept states in order, numbered 0.. (the initial one first), and their arcs:
        # valid by construction, so built without the per-transition checks.
        number = {s: k for k, s in enumerate(keep)}
        labels = [label(order[s]) for s in keep]
        arcs = [
            (number[s], tr_ev[t], number[tr_dst[t]])
            for s in keep
            for t in range(first[s], first[s + 1])
            if not removed[tr_dst[t]]
        ]
        marked_at = [k for k, s in enumerate(keep) if marked[s]]
        return Automaton._from_indexed(name, labels, tuple(alphabet), arcs, marked_at)

    return len(keep), n_kept, n, n_trans, iterations, build


def product_name(parts: Sequence[Automaton]) -> str:
    """``A||B||C``, or the first four names and the count when there are more."""
    names = [a.name for a in parts]
    if len(names) <= 5:
        return "||".join(names)
    return f"{'||'.join(names[:4])}||... ({len(names)} automata)"


def _check(
    parts: Sequence[Automaton], states: int, transitions: int, cap_s: int, cap_t: int
) -> None:
    """Refuse a product past ``cap_s`` states or ``cap_t`` transitions."""
    if states > cap_s:
        raise ConstructionTooLarge("supcon", product_name(parts), "states", cap_s)
    if transitions > cap_t:
        raise ConstructionTooLarge("supcon", product_name(parts), "transitions", cap_t)


def _row_makers(
    comps: list[Automaton],
    n_plants: int,
    alphabet: tuple[Event, ...],
    radix: list[int],
    size: list[int],
    step: list[list[dict[str, int]]],
    p_space: int,
) -> tuple[Callable[[int], _PlantRow], Callable[[int], dict[str, int]]]:
    """The functions that list a plant code's and a spec code's moves.

    A plant event is proposed by the first plant component that has it, at the
    position of that component's transition list (the order in which the
    exploration, and so the supervisor, meets transitions); the other plant
    components with the event must agree. A spec code's row maps every event it
    allows to the change of the product code: ``0`` for the events no spec has."""
    # Plain loops rather than nested comprehensions: on small models this set-up is
    # a good part of the time, and a comprehension is a function call (CPython 3.11).
    n_comps = len(comps)
    unc_by_name: dict[str, bool] = {}
    users: dict[str, list[int]] = {}
    for e in alphabet:
        unc_by_name[e.name] = not e.controllable
        users[e.name] = []
    for i, c in enumerate(comps):
        for e in c.events:
            users[e.name].append(i)
    parts: list[_Part] = [(radix[i], size[i], step[i]) for i in range(n_comps)]
    owner: dict[str, int] = {}
    members: dict[str, tuple[_Part, ...]] = {}
    spec_users: dict[str, list[int]] = {}
    for ev, us in users.items():
        plant_us = [i for i in us if i < n_plants]
        if plant_us:
            owner[ev] = plant_us[0]
            members[ev] = tuple(parts[m] for m in plant_us[1:])
        spec_users[ev] = [j for j in us if j >= n_plants]
    plant_parts: list[tuple[int, int, list[list[Any]]]] = []
    for i in range(n_plants):
        rad = radix[i]
        props: list[list[Any]] = []
        for d, row in enumerate(step[i]):
            mine = []
            for ev, t in row.items():
                if owner[ev] == i:
                    mine.append((ev, (t - d) * rad, members[ev], unc_by_name[ev]))
            props.append(mine)
        plant_parts.append((rad, size[i], props))
    # Spec digits are read from the spec code (the product code // p_space). An event
    # of one spec component only is taken from that component's row as it stands;
    # an event several spec components share needs all of them.
    free: dict[str, int] = {}
    shared: list[tuple[str, tuple[_Part, ...]]] = []
    for ev, us in spec_users.items():
        if not us:
            free[ev] = 0
        elif len(us) > 1:
            shared.append((ev, tuple((radix[j] // p_space, size[j], step[j]) for j in us)))
    own: list[tuple[int, int, list[dict[str, int]]]] = []
    for j in range(n_plants, n_comps):
        rad = radix[j] // p_space
        rows: list[dict[str, int]] = []
        for d, row in enumerate(step[j]):
            alone: dict[str, int] = {}
            for ev, t in row.items():
                if len(spec_users[ev]) == 1:
                    alone[ev] = (t - d) * radix[j]
            rows.append(alone)
        own.append((rad, size[j], rows))
    spec_unc = frozenset(ev for ev, us in spec_users.items() if us and unc_by_name[ev])

    def plant_row(pc: int) -> _PlantRow:
        row: list[tuple[str, int, bool]] = []
        for rad_i, size_i, props in plant_parts:
            for ev, move, others, unc in props[pc // rad_i % size_i]:
                for rad, sz, table in others:
                    dm = pc // rad % sz
                    tm = table[dm].get(ev)
                    if tm is None:
                        break
                    move += (tm - dm) * rad
                else:
                    row.append((ev, move, unc))
        must = frozenset(ev for ev, _, unc in row if unc and ev in spec_unc)
        return row, must or None

    def spec_row(sc: int) -> dict[str, int]:
        row = free.copy()
        for rad, sz, rows in own:
            row.update(rows[sc // rad % sz])
        for ev, ms in shared:
            ds = 0
            for rad, sz, table in ms:
                dm = sc // rad % sz
                tm = table[dm].get(ev)
                if tm is None:
                    break
                ds += (tm - dm) * rad
            else:
                row[ev] = ds * p_space
        return row

    return plant_row, spec_row


def _marked(
    comps: list[Automaton],
    number: list[dict[Any, int]],
    radix: list[int],
    size: list[int],
    index: dict[int, int],
    order: list[int],
) -> list[bool]:
    """Marked product states: the codes of all combinations of marked component
    states (usually few), looked up; by state when the combinations outnumber them."""
    n = len(order)
    marked_digits = [sorted(number[i][q] for q in c.marked) for i, c in enumerate(comps)]
    combos = 1
    for digits in marked_digits:
        combos *= len(digits)
    if combos > 8 * n:  # a probe per combination is cheaper than a test per state
        sets = [set(d) for d in marked_digits]
        span = range(len(comps))
        return [all((code // radix[i]) % size[i] in sets[i] for i in span) for code in order]
    marked = [False] * n
    codes = [0]
    for i, digits in enumerate(marked_digits):
        codes = [code + d * radix[i] for code in codes for d in digits]
    for code in codes:
        j = index.get(code)
        if j is not None:
            marked[j] = True
    return marked


def _fixpoint(
    n: int,
    marked: list[bool],
    bad: list[int],
    rev_all: list[list[int]],
    u_src: list[int],
    u_dst: list[int],
) -> tuple[bytearray, int]:
    """The removed states and the number of coaccessibility passes: bad states and
    what reaches them by uncontrollable events, then, until nothing changes, the
    states that cannot reach a marked state and what reaches those uncontrollably."""
    removed = bytearray(n)
    rev_unc: list[list[int]] | None = None

    def close_unc(seeds: list[int]) -> None:
        nonlocal rev_unc
        if rev_unc is None:
            rev_unc = [[] for _ in range(n)]
            for s, d in zip(u_src, u_dst, strict=True):
                rev_unc[d].append(s)
        ru = rev_unc
        stack = [s for s in seeds if not removed[s]]
        for s in stack:
            removed[s] = 1
        while stack:
            y = stack.pop()
            for s in ru[y]:
                if not removed[s]:
                    removed[s] = 1
                    stack.append(s)

    if bad:
        close_unc(bad)
    iterations = 0
    while True:
        iterations += 1
        co = bytearray(n)
        stack = [s for s in range(n) if marked[s] and not removed[s]]
        for s in stack:
            co[s] = 1
        while stack:
            y = stack.pop()
            for s in rev_all[y]:
                if not co[s] and not removed[s]:
                    co[s] = 1
                    stack.append(s)
        blocking = [s for s in range(n) if not removed[s] and not co[s]]
        if not blocking:
            return removed, iterations
        close_unc(blocking)
