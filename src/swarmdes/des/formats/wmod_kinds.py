"""Which plain automata, of which kinds, a Waters module's variables turn into.

Waters compiles each EFA variable into an automaton of its own, a *variable
automaton* whose states are the variable's values (Supremica's Analyzer shows them:
Chalmers-Control-Automation-Mechatronics/Supremica issue 90; a supervisor Supremica
synthesised is named after the components *and* the variables that took part, as in
the public module kyllercg/tutorial-supremica ``projeto2023.1.wmod``). The components
keep their locations, and, as far as we understand Waters' compiler (its source was
not at hand), guards and updates are told apart on copies of the events. swarmdes
keeps its events whole (a supervisor speaks the module's own events), so it does not
split them; it unfolds instead, and keeps the kinds apart as follows (docs/formats.md,
"Waters .wmod", "Variables shared by components of different kinds"). On that public
module the result is checked: ``supcon`` gives the supervisor Supremica stored in it
(the same marked and closed languages, 1,287 states).

Components that share variables, directly or through a chain of variables, form a
*group*. A group of one kind is unfolded jointly, as one automaton ``A||B`` of that
kind (its synchronous product over the shared valuation, :func:`.wmod_efa.unfold`).
A group of PLANT and non-PLANT components is split by who owns each variable:

* a **plant variable** is updated by PLANT components only (or by none); it is plant
  state, as a PLANT variable automaton would be;
* a **specification variable** is updated by a SPEC, SUPERVISOR or PROPERTY component,
  or assigned from a specification variable; it is that component's memory.

The group then gives

* one PLANT automaton per set of PLANT components linked by plant variables: their
  joint unfolding over the plant variables, with every guard and update that involves
  a specification variable left out, so the plant is exactly what the plant
  components do by themselves; the events on which a specification assigns a
  variable such a plant reads join it as self-loops (:func:`_observing`);
* one automaton of the non-plant kind, named after the non-plant components: the
  joint unfolding of the whole group (all its components and variables), marked by
  the non-plant components' locations and the variables no plant automaton carries.
  Non-plant components of several kinds give one automaton per kind, each unfolded
  with the plant components only (allowed when no specification variable links
  two kinds or is used by a plant).

Their product equals the joint unfolding of the group (each plant automaton only
relaxes it, and the non-plant automaton is it), states and marking included; so
``supcon`` with the plant automata as the plant and the other as the specification
gives the supervisor of the module. Refused, naming the file and line, are the cases
where the kinds cannot be kept apart that way: a PLANT edge on an uncontrollable
event that reads or assigns a specification variable (the plant's uncontrollable
behaviour would depend on a specification's memory; Supremica for its part refuses
a SPEC that assigns a variable on an uncontrollable event, its issue 152, which
swarmdes reads as a specification's memory), non-plant components of different kinds
in one group that share a specification variable or whose specification variables a
PLANT component uses, and a plant automaton that leaving out the specification's
guards makes nondeterministic.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, TypeAlias

from ..errors import FormatError
from .wmod_efa import unfold, unfold_nd
from .wmod_graph import expr_variables, plain_automaton, plain_nd, resolve_component

if TYPE_CHECKING:
    from ..automaton import Automaton
    from ..nondeterministic import NondeterministicAutomaton
    from .wmod_read import Component, ModuleReader

    Model: TypeAlias = Automaton | NondeterministicAutomaton

__all__ = ["unfold_module"]


def unfold_module(reader: ModuleReader) -> list[tuple[str, Model]]:
    """Every component of the expanded module as ``(kind, automaton)``, in file order;
    components sharing variables are unfolded together (the module docstring). Read
    nondeterministically (``reader.state.nondeterministic``), plain components and
    groups of one kind come out as :class:`~swarmdes.des.NondeterministicAutomaton` s
    keeping their nondeterminism; a group of PLANT and other components is unfolded
    deterministically as before (the split into kinds is defined for that only)."""
    comps = reader.components
    for c in comps:
        resolve_component(c)
    owner: dict[str, int] = {}  # variable -> first component using it
    groups = _Partition(len(comps))
    for k, c in enumerate(comps):
        for var in c.variables:
            if var in owner:
                groups.join(k, owner[var])
            else:
                owner[var] = k
    for vname, variable in reader.variables.items():
        if vname not in owner and variable.marking is not None:
            raise FormatError(
                f"variable {vname!r} has a marking predicate but no component uses it",
                variable.where,
                variable.line,
            )
    placed: list[tuple[int, str, Model]] = []  # (position, kind, automaton)
    done: set[int] = set()
    plain = plain_nd if reader.state.nondeterministic else plain_automaton
    for k, c in enumerate(comps):
        if not c.extended and not c.variables:  # a plain automaton, node for node
            placed.append((k, c.kind, plain(reader, c)))
            continue
        leader = groups.find(k)
        if leader in done:
            continue
        done.add(leader)
        members = [j for j in range(len(comps)) if groups.find(j) == leader]
        placed += _unfold_group(reader, members)
    placed.sort(key=lambda item: item[0])
    seen: dict[str, int] = {}  # automaton name -> position of the first with it
    for k, _, automaton in placed:
        # components sharing variables come out as one automaton 'A||B', which a
        # component of that very name would otherwise silently duplicate
        if automaton.name in seen:
            first, here = comps[seen[automaton.name]], comps[k]
            raise FormatError(
                f"component {automaton.name!r} is defined twice after unfolding: "
                f"{_origin(first, automaton.name, here.where)} and "
                f"{_origin(here, automaton.name, here.where)} (components sharing "
                "variables are named after all of them, joined by '||')",
                here.where,
                here.line,
            )
        seen[automaton.name] = k
    return [(kind, automaton) for _, kind, automaton in placed]


def _origin(comp: Component, name: str, here: str | None) -> str:
    """Which component (or group of components sharing variables, named after its
    first member) an unfolded automaton ``name`` comes from, and where."""
    where = _place(comp.where, comp.line, here)
    if comp.name == name:
        return f"the component at {where}"
    return f"the components sharing variables with {comp.name!r} (at {where})"


def _place(where: str | None, line: int, here: str | None) -> str:
    return f"line {line}" if where == here else f"{where}:{line}"


def _variables_of(members: list[Component]) -> list[str]:
    out: dict[str, None] = {}
    for m in members:
        out.update(dict.fromkeys(m.variables))
    return list(out)


def _unfold_group(reader: ModuleReader, indices: list[int]) -> list[tuple[int, str, Model]]:
    comps = reader.components
    members = [comps[j] for j in indices]
    variables = _variables_of(members)
    kinds = {m.kind for m in members}
    if len(kinds) == 1:
        one: Model
        if reader.state.nondeterministic:
            one = unfold_nd(reader, members, variables)
        else:
            one = unfold(reader, members, variables, nd_hint=True)
        return [(indices[0], members[0].kind, one)]
    for m in members:  # several only when read nondeterministically
        if len(m.initial) > 1:
            raise FormatError(
                f"component {m.name!r}: {len(m.initial)} initial states; variables shared "
                "by PLANT and other components are unfolded for deterministic components "
                "only (one initial node each)",
                m.where,
                m.initial[1][1],
            )
    plants = [j for j in indices if comps[j].kind == "PLANT"]
    others = [j for j in indices if comps[j].kind != "PLANT"]
    spec_vars = _specification_variables(reader, indices)
    _check_plant_edges(reader, plants, spec_vars)
    out: list[tuple[int, str, Model]] = []
    # the plant automata: plant components linked by plant variables
    linked = _Partition(len(comps))
    owner: dict[str, int] = {}
    for j in plants:
        for var in comps[j].variables:
            if var in spec_vars:
                continue
            if var in owner:
                linked.join(j, owner[var])
            else:
                owner[var] = j
    carried: set[str] = set()  # the variables a plant automaton tracks
    leaders: dict[int, list[int]] = {}
    for j in plants:
        leaders.setdefault(linked.find(j), []).append(j)
    for part in leaders.values():
        part_members = [comps[j] for j in part]
        part_vars = [v for v in _variables_of(part_members) if v not in spec_vars]
        carried.update(part_vars)
        shown = ", ".join(repr(v) for v in sorted(spec_vars)[:3])
        automaton = unfold(
            reader,
            part_members,
            part_vars,
            untracked=frozenset(spec_vars),
            note=(
                f"; the plant leaves the guards on {shown} (a specification's memory) to "
                "the specification, and without them its edges are not deterministic"
            ),
        )
        out.append((part[0], "PLANT", _observing(reader, automaton, part, others, spec_vars)))
    # the non-plant automata: one per kind, each the group's joint unfolding
    by_kind: dict[str, list[int]] = {}
    for j in others:
        by_kind.setdefault(comps[j].kind, []).append(j)
    if len(by_kind) > 1:
        _check_kinds_apart(reader, plants, by_kind, spec_vars)
    for kind, part in by_kind.items():
        keep = [j for j in indices if j in part or j in plants]
        part_members = [comps[j] for j in keep]
        others_vars = {
            v for k2, p2 in by_kind.items() if k2 != kind for j in p2 for v in comps[j].writes
        }
        part_vars = [v for v in _variables_of(part_members) if v not in others_vars]
        automaton = unfold(
            reader,
            part_members,
            part_vars,
            name="||".join(comps[j].name for j in part),
            marking_members=frozenset(n for n, j in enumerate(keep) if j in part),
            marking_vars=frozenset(v for v in part_vars if v not in carried),
        )
        out.append((part[0], kind, automaton))
    return out


def _observing(
    reader: ModuleReader,
    plant: Automaton,
    part: list[int],
    others: list[int],
    spec_vars: set[str],
) -> Automaton:
    """``plant`` with the events on which a non-plant component assigns a variable the
    plant reads, as self-loops in every state: the plant observes that memory change
    (in Waters the variable's own automaton takes part in those events) and leaves
    the change to the specification that makes it. Without them a specification's
    event that no plant has would be outside the plant's alphabet, which
    ``supcon`` refuses."""
    comps = reader.components
    read = {v for j in part for v in comps[j].variables if v in spec_vars}
    extra = {
        ev
        for j in others
        for e in comps[j].edges
        if any(var in read for var, _, _, _ in e.actions)
        for ev, _ in e.events
        if not plant.has_event(ev)
    }
    if not extra:
        return plant
    events = sorted(
        [*plant.events, *(reader.events[ev] for ev in extra)], key=lambda e: reader.order[e.name]
    )
    first = comps[part[0]]
    reader.limits.check(
        "transitions",
        plant.num_transitions + plant.num_states * len(extra),
        first.where,
        first.line,
    )
    loops = tuple(
        (s, ev, s) for s in plant.states for ev in sorted(extra, key=lambda n: reader.order[n])
    )
    return plant.replace(events=tuple(events), transitions=plant.transitions + loops)


def _specification_variables(reader: ModuleReader, indices: list[int]) -> set[str]:
    """The variables of the group a non-plant component assigns, and those assigned
    from them (a value computed from a specification's memory is its memory too)."""
    comps = reader.components
    spec_vars = {v for j in indices if comps[j].kind != "PLANT" for v in comps[j].writes}
    grown = True
    while grown:
        grown = False
        for j in indices:
            c = comps[j]
            for e in c.edges:
                for var, _, rhs, _ in e.actions:
                    if var not in spec_vars and spec_vars.intersection(expr_variables(c, rhs)):
                        spec_vars.add(var)
                        grown = True
    return spec_vars


def _updaters(reader: ModuleReader, others: list[int], spec_vars: set[str]) -> str:
    comps = reader.components
    names = [f"{comps[j].kind} {comps[j].name!r}" for j in others if comps[j].writes & spec_vars]
    return ", ".join(names[:3])


def _check_plant_edges(reader: ModuleReader, plants: list[int], spec_vars: set[str]) -> None:
    """A plant's uncontrollable edges may not depend on a specification variable."""
    comps = reader.components
    owners = [j for j in range(len(comps)) if comps[j].kind != "PLANT"]
    for j in plants:
        c = comps[j]
        for e in c.edges:
            uncontrollable = [ev for ev, _ in e.events if not reader.events[ev].controllable]
            if not uncontrollable:
                continue
            read = {v for g in e.guards for v in expr_variables(c, g)}
            read |= {v for _, _, rhs, _ in e.actions for v in expr_variables(c, rhs)}
            written = {var for var, _, _, _ in e.actions}
            bad = sorted((read | written) & spec_vars)
            if bad:
                how = "assigns" if bad[0] in written else "reads"
                who = _updaters(reader, owners, {bad[0]})
                why = (
                    f"which {who} updates"
                    if who
                    else "which is computed from a specification's memory"
                )
                raise FormatError(
                    f"component {c.name!r} (PLANT): the edge {e.src}->{e.dst} on the "
                    f"uncontrollable event {uncontrollable[0]!r} {how} variable {bad[0]!r}, "
                    f"{why}: a plant's "
                    "uncontrollable behaviour cannot depend on a specification's memory "
                    "(let a PLANT update the variable, or move the guard into the "
                    "specification)",
                    c.where,
                    e.line,
                )


def _check_kinds_apart(
    reader: ModuleReader, plants: list[int], by_kind: dict[str, list[int]], spec_vars: set[str]
) -> None:
    """Non-plant components of several kinds in one group: each kind's automaton is
    the plants plus that kind, so no variable may be a memory two kinds share, and
    no plant may read a specification's memory (the plant is in every one of them)."""
    comps = reader.components
    for j in plants:
        used = sorted(set(comps[j].variables) & spec_vars)
        if used:
            raise FormatError(
                f"component {comps[j].name!r} (PLANT) uses variable {used[0]!r}, a "
                f"specification's memory, in a group of variables that holds "
                f"{' and '.join(sorted(by_kind))} components; swarmdes unfolds each kind "
                "with the plants, which needs the plants to use plant variables only",
                comps[j].where,
                comps[j].line,
            )
    users: dict[str, set[str]] = {}
    for kind, part in by_kind.items():
        for j in part:
            for v in comps[j].variables:
                users.setdefault(v, set()).add(kind)
    for v, kinds in users.items():
        if len(kinds) > 1 and v in spec_vars:
            var = reader.variables[v]
            names = ", ".join(
                f"{comps[j].name!r} ({comps[j].kind})"
                for p in by_kind.values()
                for j in p
                if v in comps[j].variables
            )
            raise FormatError(
                f"variable {v!r} is shared by components of different kinds ({names}) and "
                "updated by one of them; a specification's memory needs one kind",
                var.where,
                var.line,
            )


class _Partition:
    """Union-find over component numbers."""

    def __init__(self, size: int) -> None:
        self.parent = list(range(size))

    def find(self, k: int) -> int:
        while self.parent[k] != k:
            self.parent[k] = self.parent[self.parent[k]]
            k = self.parent[k]
        return k

    def join(self, a: int, b: int) -> None:
        self.parent[self.find(a)] = self.find(b)
