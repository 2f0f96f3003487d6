"""The pure-Python supcon for small problems: one pass over the flat product.

The supremal controllable nonblocking sublanguage (Wonham & Ramadge; Cassandras &
Lafortune 2008, Sec. 3.4.5) of the plant components against the specification
components lifted to the plant alphabet, computed on the reachable synchronous
product of *all* components at once. No intermediate automaton is built (the plant
product, the spec product and the lifted spec of the textbook construction each cost
a validated :class:`Automaton`); states are numbered as they are found and the
fixpoint runs on integer lists. Below :data:`~swarmdes.des.synthesis.AUTO_NUMPY_STATES`
product states this is faster than the NumPy kernel, whose array set-up dominates
there. The supervisor :class:`Automaton` is built only when asked for.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from .automaton import Automaton
from .events import Event

__all__ = ["flat_supcon"]


def flat_supcon(
    plants: Sequence[Automaton],
    specs: Sequence[Automaton],
    alphabet: tuple[Event, ...],
    tupled: tuple[bool, bool],
    name: str,
) -> tuple[int, int, int, int, int, Callable[[], Automaton]]:
    """The supervisor's sizes, the product's sizes, the outer iterations and a
    function that builds the supervisor.

    Supervisor states are ``(plant_state, spec_state)`` pairs as the textbook
    construction makes them: ``plant_state`` is the tuple of plant states when
    ``tupled[0]`` (else the one plant's state), ``spec_state`` likewise for the
    specifications (``()`` when there are none)."""
    comps = list(plants) + list(specs)
    n_plants = len(plants)
    n_comps = len(comps)
    names = [e.name for e in alphabet]
    unc_by_name = {e.name: not e.controllable for e in alphabet}
    if any(c.initial is None for c in comps):
        empty = Automaton.empty(name, alphabet)
        return 0, 0, 0, 0, 0, lambda: empty
    # Component states are numbered; a product state is the mixed-radix integer of its
    # components' numbers, so a step adds (new - old) * radix for each moving component.
    number = [{q: i for i, q in enumerate(c.states)} for c in comps]
    radix: list[int] = []
    r = 1
    for c in comps:
        radix.append(r)
        r *= max(c.num_states, 1)
    size = [max(c.num_states, 1) for c in comps]
    step: list[list[dict[str, int]]] = [
        [{ev: number[i][t] for ev, t in c.enabled(q).items()} for q in c.states]
        for i, c in enumerate(comps)
    ]
    owner: dict[str, int] = {}
    members: dict[str, tuple[int, ...]] = {}
    for ev in names:
        has = [i for i in range(n_plants) if comps[i].has_event(ev)]
        if has:
            owner[ev] = has[0]
            members[ev] = tuple(has[1:])
    spec_members = {
        ev: tuple(j for j in range(n_plants, n_comps) if comps[j].has_event(ev)) for ev in names
    }
    # per plant state, the events it proposes: (event, step of the proposing plant,
    # the other plants and the specs that take part, each as (radix, size, table), and
    # whether the event is uncontrollable)
    Part = tuple[int, int, list[dict[str, int]]]
    parts: list[Part] = [(radix[i], size[i], step[i]) for i in range(n_comps)]
    proposals: list[list[list[tuple[str, int, tuple[Part, ...], tuple[Part, ...], bool]]]] = [
        [
            [
                (
                    ev,
                    (t - d) * radix[i],
                    tuple(parts[m] for m in members[ev]),
                    tuple(parts[m] for m in spec_members[ev]),
                    unc_by_name[ev],
                )
                for ev, t in row.items()
                if owner.get(ev) == i
            ]
            for d, row in enumerate(step[i])
        ]
        for i in range(n_plants)
    ]
    plant_parts = [(radix[i], size[i], proposals[i]) for i in range(n_plants)]
    init = sum(number[i][c.initial] * radix[i] for i, c in enumerate(comps))
    index: dict[int, int] = {init: 0}
    order: list[int] = [init]
    # transitions (source, event, target), and the reverse adjacency the fixpoint
    # walks (all events, uncontrollable ones), grown as states are found: one pass
    trans: list[tuple[int, str, int]] = []
    rev_all: list[list[int]] = [[]]
    rev_unc: list[list[int]] = [[]]
    bad: list[int] = []
    k = 0
    while k < len(order):
        code = order[k]
        for rad_i, size_i, props in plant_parts:
            for ev, move, others, spec_ms, is_unc in props[code // rad_i % size_i]:
                nxt = code + move
                ok = True
                for rad, sz, table in others:
                    dm = code // rad % sz
                    tm = table[dm].get(ev)
                    if tm is None:
                        ok = False
                        break
                    nxt += (tm - dm) * rad
                if not ok:
                    continue
                for rad, sz, table in spec_ms:
                    dm = code // rad % sz
                    tm = table[dm].get(ev)
                    if tm is None:
                        ok = False
                        if is_unc:
                            bad.append(k)
                        break
                    nxt += (tm - dm) * rad
                if not ok:
                    continue
                j = index.get(nxt)
                if j is None:
                    j = len(order)
                    index[nxt] = j
                    order.append(nxt)
                    rev_all.append([])
                    rev_unc.append([])
                trans.append((k, ev, j))
                rev_all[j].append(k)
                if is_unc:
                    rev_unc[j].append(k)
        k += 1
    n = len(order)
    # marked product states: the codes of all combinations of marked component states
    # (usually few), looked up; by state when the combinations outnumber the states
    marked_digits = [sorted(number[i][q] for q in c.marked) for i, c in enumerate(comps)]
    combos = 1
    for digits in marked_digits:
        combos *= len(digits)
    marked = [False] * n
    if combos <= n:
        codes = [0]
        for i, digits in enumerate(marked_digits):
            codes = [code + d * radix[i] for code in codes for d in digits]
        for code in codes:
            j = index.get(code)
            if j is not None:
                marked[j] = True
    else:
        sets = [set(d) for d in marked_digits]
        marked = [
            all((code // radix[i]) % size[i] in sets[i] for i in range(n_comps)) for code in order
        ]
    removed = bytearray(n)

    def close_unc(seeds: list[int]) -> None:
        stack = [s for s in seeds if not removed[s]]
        for s in stack:
            removed[s] = 1
        while stack:
            y = stack.pop()
            for s in rev_unc[y]:
                if not removed[s]:
                    removed[s] = 1
                    stack.append(s)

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
            break
        close_unc(blocking)
    n_trans = len(trans)
    if removed[0]:
        empty = Automaton.empty(name, alphabet)
        return 0, 0, n, n_trans, iterations, lambda: empty
    # the supervisor: what is reachable from the initial state within the kept states
    out: list[list[tuple[int, str, int]]] = [[] for _ in range(n)]
    for tr in trans:
        if not removed[tr[0]] and not removed[tr[2]]:
            out[tr[0]].append(tr)
    seen = bytearray(n)
    seen[0] = 1
    keep = [0]
    q = 0
    while q < len(keep):
        for tr in out[keep[q]]:
            d = tr[2]
            if not seen[d]:
                seen[d] = 1
                keep.append(d)
        q += 1
    kept_trans = [tr for s in keep for tr in out[s]]

    def build() -> Automaton:
        def label(code: int) -> tuple[Any, Any]:
            x = tuple(comps[i].states[(code // radix[i]) % size[i]] for i in range(n_comps))
            p = x[:n_plants] if tupled[0] else x[0]
            sp = x[n_plants:] if tupled[1] else x[n_plants]
            return (p, sp)

        labels = {s: label(order[s]) for s in keep}
        labelled = tuple((labels[s], ev, labels[d]) for s, ev, d in kept_trans)
        return Automaton(
            name,
            tuple(labels[s] for s in keep),
            alphabet,
            labelled,
            labels[0],
            frozenset(labels[s] for s in keep if marked[s]),
        )

    return len(keep), len(kept_trans), n, n_trans, iterations, build
