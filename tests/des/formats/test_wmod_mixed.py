"""Waters modules whose variables are shared by components of different kinds
(src/swarmdes/des/formats/wmod_kinds.py): the PLANT components stay a plant, the SPEC
components a specification. Every module is written for the test (the construct is
the one of a public Supremica tutorial module, a SPEC buffer counter that PLANT guards
read); expected automata are derived by hand in the comments, and libFAUDES checks the
product of the parts against the joint unfolding and ``supcon`` against ``SupCon`` on
hand-made plain automata."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from test_wmod_efa import b, c, comp, edge, ev, facts, i, module, node, read, var

from swarmdes.cli import main
from swarmdes.des import Automaton, Event, FormatError
from swarmdes.des.formats import read_model


# A robot takes parts from a zone: the SPEC 'Zone' keeps the count q (0..2) and fills
# it (fill, an event only the zone has); the PLANT 'Robot' may take only when q > 0
# (a plant guard reading the specification's memory, on a controllable event).
def zone(done: str = edge("busy", "idle", i("done")), extra: str = "") -> str:
    return module(
        ev("fill") + ev("take") + ev("done", controllable=False),
        var("q", b("..", c(0), c(2)), b("==", i("q"), c(0)), b("==", i("q"), c(0)))
        + comp(
            "PLANT",
            "Robot",
            node("idle", initial=True, marked=True) + node("busy"),
            edge("idle", "busy", i("take"), guards=b(">", i("q"), c(0))) + done + extra,
        )
        + comp(
            "SPEC",
            "Zone",
            node("z", initial=True, marked=True),
            edge("z", "z", i("fill"), b("<", i("q"), c(2)), b("+=", i("q"), c(1)))
            + edge("z", "z", i("take"), actions=b("-=", i("q"), c(1))),
        ),
    )


ZONE = zone()

# A machine (PLANT, its own flag p) and a SPEC counting its completions in q (0..1)
# on the uncontrollable 'done' until a reset: the spec's memory overflows on a second
# done, so synthesis must stop the second start (Supremica refuses a SPEC assigning
# on an uncontrollable event, its issue 152; swarmdes reads it as the spec's memory).
COUNT = module(
    ev("start") + ev("done", controllable=False) + ev("reset"),
    var("p", b("..", c(0), c(1)), b("==", i("p"), c(0)))
    + var("q", b("..", c(0), c(1)), b("==", i("q"), c(0)), b("==", i("q"), c(0)))
    + comp(
        "PLANT",
        "Machine",
        node("m", initial=True, marked=True),
        edge("m", "m", i("start"), b("==", i("p"), c(0)), b("=", i("p"), c(1)))
        + edge("m", "m", i("done"), b("==", i("p"), c(1)), b("=", i("p"), c(0))),
    )
    + comp("PLANT", "Op", node("o", initial=True, marked=True), edge("o", "o", i("reset")))
    + comp(
        "SPEC",
        "Count",
        node("k", initial=True, marked=True),
        edge("k", "k", i("done"), b("==", i("p"), c(1)), b("+=", i("q"), c(1)))
        + edge("k", "k", i("reset"), actions=b("=", i("q"), c(0))),
    ),
)


# COUNT with a PROPERTY that watches the plant's flag p (done only when p == 1): no
# memory of its own, so it is unfolded with the plant alone, as a PROPERTY.
WATCH = COUNT.replace(
    "</ComponentList>",
    comp(
        "PROPERTY",
        "Watch",
        node("w", initial=True),
        edge("w", "w", i("done"), guards=b("==", i("p"), c(1))),
    )
    + "</ComponentList>",
)


def all_plant(text: str) -> str:
    """The same module with every component a PLANT: today's joint unfolding."""
    return text.replace('Kind="SPEC"', 'Kind="PLANT"').replace('Kind="PROPERTY"', 'Kind="PLANT"')


def test_a_plant_reading_a_specification_counter_stays_a_plant() -> None:
    comps = read(ZONE)
    assert [(k, a.name) for k, a in comps] == [("PLANT", "Robot"), ("SPEC", "Zone")]
    (_, robot), (_, zone) = comps
    # The plant without the guard q > 0 (left to the zone), and with the zone's fill as
    # a self-loop: the robot observes the count change, it does not restrict it.
    assert facts(robot) == (
        {"idle", "busy"},
        {
            ("idle", "take", "busy"),
            ("busy", "done", "idle"),
            ("idle", "fill", "idle"),
            ("busy", "fill", "busy"),
        },
        "idle",
        {"idle"},
    )
    # The zone unfolded with the robot (file order: robot.zone{q}): from idle{0} fill
    # up to 2, take from idle when q > 0 (q -= 1), done back; the zone's marking is its
    # own (z, q == 0), the robot's marking is the plant's.
    assert facts(zone) == (
        {f"{r}.z{{q={n}}}" for r in ("idle", "busy") for n in range(3)},
        {("idle.z{q=0}", "fill", "idle.z{q=1}"), ("idle.z{q=1}", "fill", "idle.z{q=2}")}
        | {("busy.z{q=0}", "fill", "busy.z{q=1}"), ("busy.z{q=1}", "fill", "busy.z{q=2}")}
        | {("idle.z{q=1}", "take", "busy.z{q=0}"), ("idle.z{q=2}", "take", "busy.z{q=1}")}
        | {(f"busy.z{{q={n}}}", "done", f"idle.z{{q={n}}}") for n in range(3)},
        "idle.z{q=0}",
        {"idle.z{q=0}", "busy.z{q=0}"},
    )


def test_the_machine_counter_splits_into_its_plant_and_its_spec() -> None:
    comps = read(COUNT)
    assert [(k, a.name) for k, a in comps] == [
        ("PLANT", "Machine"),
        ("PLANT", "Op"),
        ("SPEC", "Count"),
    ]
    machine, count = comps[0][1], comps[2][1]
    assert facts(machine) == (
        {"m{p=0}", "m{p=1}"},
        {("m{p=0}", "start", "m{p=1}"), ("m{p=1}", "done", "m{p=0}")},
        "m{p=0}",
        {"m{p=0}", "m{p=1}"},
    )
    # (p, q): start 00->10, 01->11; done 10->01 (at 11 q would leave 0..1: disabled);
    # reset sets q = 0; marked where q == 0 (p is the plant's, its marking the plant's).
    s = {(p, q): f"m.k{{p={p},q={q}}}" for p in (0, 1) for q in (0, 1)}
    assert facts(count) == (
        set(s.values()),
        {(s[0, 0], "start", s[1, 0]), (s[0, 1], "start", s[1, 1]), (s[1, 0], "done", s[0, 1])}
        | {(s[p, q], "reset", s[p, 0]) for p in (0, 1) for q in (0, 1)},
        s[0, 0],
        {s[0, 0], s[1, 0]},
    )


def _faudes() -> Any:
    return pytest.importorskip("faudes")


def _closed(faudes: Any, g: Any) -> Any:
    h = faudes.Generator(g)
    h.InjectMarkedStates(h.States())
    return h


@pytest.mark.parametrize("text", [ZONE, COUNT, WATCH], ids=["zone", "count", "watch"])
def test_the_product_of_the_parts_is_the_joint_unfolding(text: str) -> None:
    faudes = _faudes()
    from swarmdes.bench.faudes_bridge import faudes_parallel, to_faudes

    parts = [a for _, a in read(text)]
    joint = [a for _, a in read(all_plant(text))]
    ours, ref = (
        faudes_parallel([to_faudes(a) for a in parts]),
        faudes_parallel([to_faudes(a) for a in joint]),
    )
    assert faudes.LanguageEquality(ours, ref)  # marked languages
    assert faudes.LanguageEquality(_closed(faudes, ours), _closed(faudes, ref))
    for g in (ours, ref):
        faudes.StateMin(g, g)
    assert (ours.Size(), ours.TransRelSize()) == (ref.Size(), ref.TransRelSize())


def _plain(name: str, trans: list[tuple[str, str, str]], marked: set[str], ev: list[Event]) -> Any:
    from swarmdes.bench.faudes_bridge import to_faudes

    states = tuple(dict.fromkeys([trans[0][0]] + [s for t in trans for s in (t[0], t[2])]))
    return to_faudes(Automaton(name, states, tuple(ev), tuple(trans), states[0], frozenset(marked)))


def _supcon(path: Path, capsys: pytest.CaptureFixture[str]) -> Automaton:
    assert main(["supcon", "--plant", str(path), "-o", str(path.with_suffix(".gen"))]) == 0
    capsys.readouterr()
    return read_model(path.with_suffix(".gen"))


def test_supcon_of_the_counter_module_equals_libfaudes_on_hand_made_automata(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    faudes = _faudes()
    from swarmdes.bench.faudes_bridge import faudes_parallel, to_faudes

    (tmp_path / "count.wmod").write_text(COUNT)
    sup = _supcon(tmp_path / "count.wmod", capsys)
    # By hand: the plant is the machine (a flag: start, then done) and the operator's
    # reset; the spec is the counter as a plain automaton over all three events.
    start, done, reset = Event("start", True), Event("done", False), Event("reset", True)
    machine = [("0", "start", "1"), ("1", "done", "0")]
    op = [("o", "reset", "o")]
    plant = faudes_parallel(
        [_plain("M", machine, {"0", "1"}, [start, done]), _plain("O", op, {"o"}, [reset])]
    )
    for e in (start, reset):
        plant.SetControllable(e.name)
    plant.ClrControllable(done.name)
    counter = [("q0", "done", "q1"), ("q0", "reset", "q0"), ("q1", "reset", "q0")]
    counter += [("q0", "start", "q0"), ("q1", "start", "q1")]
    ref = faudes.Generator()
    faudes.SupCon(plant, faudes.Generator(_plain("C", counter, {"q0"}, [start, done, reset])), ref)
    ours = to_faudes(sup)
    assert faudes.LanguageEquality(ours, ref)
    assert faudes.LanguageEquality(_closed(faudes, ours), _closed(faudes, ref))
    # and by hand: (p, q) = 00, 10, 01 (11 is left: done there would overflow q, and
    # done is uncontrollable, so start at 01 is disabled); 5 transitions, 2 marked.
    assert (sup.num_states, sup.num_transitions, len(sup.marked)) == (3, 5, 2)
    assert "start" not in {e for s, e, _ in sup.transitions if str(s).endswith("q=1}")}


def test_supcon_of_the_zone_module_equals_libfaudes_on_the_parts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    faudes = _faudes()
    from swarmdes.bench.faudes_bridge import to_faudes

    (tmp_path / "zone.wmod").write_text(ZONE)
    sup = _supcon(tmp_path / "zone.wmod", capsys)
    (_, robot), (_, zone) = read(ZONE)
    ref = faudes.Generator()
    faudes.SupCon(to_faudes(robot), faudes.Generator(to_faudes(zone)), ref)
    ours = to_faudes(sup)
    assert faudes.LanguageEquality(ours, ref)
    assert faudes.LanguageEquality(_closed(faudes, ours), _closed(faudes, ref))
    # by hand: every state reaches idle{q=0} (take down, done back), nothing is
    # uncontrollable-blocked: the supervisor is the zone's 6 states, 9 transitions,
    # marked only where the robot idles too.
    assert (sup.num_states, sup.num_transitions, len(sup.marked)) == (6, 9, 1)


def test_a_spec_and_a_property_reading_plant_variables_each_keep_their_kind() -> None:
    comps = read(WATCH)
    assert [(k, a.name) for k, a in comps] == [
        ("PLANT", "Machine"),
        ("PLANT", "Op"),
        ("SPEC", "Count"),
        ("PROPERTY", "Watch"),
    ]
    assert {str(s) for s in comps[3][1].states} == {"m.w{p=0}", "m.w{p=1}"}


@pytest.mark.parametrize(
    ("text", "message"),
    [
        # a plant's uncontrollable edge reading the spec's memory
        (
            zone(done=edge("busy", "idle", i("done"), guards=b("<", i("q"), c(2)))),
            "component 'Robot' (PLANT): the edge busy->idle on the uncontrollable event "
            "'done' reads variable 'q', which SPEC 'Zone' updates",
        ),
        # ... or assigning it
        (
            zone(done=edge("busy", "idle", i("done"), actions=b("=", i("q"), c(0)))),
            "'done' assigns variable 'q', which SPEC 'Zone' updates",
        ),
        # a plant variable computed from the spec's memory is memory too
        (
            COUNT.replace(b("=", i("p"), c(1)), b("=", i("p"), i("q"))),
            "the edge m->m on the uncontrollable event 'done' assigns variable 'p', which "
            "is computed from a specification's memory",
        ),
        # a SPEC and a PROPERTY sharing the spec's memory
        (
            COUNT.replace(
                "</ComponentList>",
                comp(
                    "PROPERTY",
                    "Watch",
                    node("w", initial=True),
                    edge("w", "w", i("reset"), guards=b("==", i("q"), c(1))),
                )
                + "</ComponentList>",
            ),
            "variable 'q' is shared by components of different kinds ('Count' (SPEC), "
            "'Watch' (PROPERTY)) and updated by one of them",
        ),
        # leaving the zone's guards to the zone makes the robot nondeterministic
        (
            zone(extra=edge("idle", "idle", i("take"), guards=b("==", i("q"), c(0)))),
            "component 'Robot': nondeterministic: state 'idle' has several transitions on "
            "'take' (to busy and idle); the plant leaves the guards on 'q'",
        ),
    ],
)
def test_mixed_kinds_that_cannot_be_kept_apart_are_refused_naming_the_line(
    text: str, message: str
) -> None:
    with pytest.raises(FormatError) as err:
        read(text)
    assert message in err.value.message
    assert err.value.path == "t.wmod" and err.value.line is not None
    assert "\n" not in str(err.value)
