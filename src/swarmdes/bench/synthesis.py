"""Synthesis benchmark: our monolithic ``supcon`` against libFAUDES ``SupCon``.

Models: the generated *factory line* family
(:func:`swarmdes.des.generators.factory_line`: ``n`` machines with breakdowns in
series, ``capacity``-slot buffers and repair-priority specs; its reachable product has
``3^n (capacity+1)^(n-1)`` states), from 2·10^3 to 1.6·10^6 product states, and the
three shared benchmark models (AGV, swarm_aggregation, swarm_clustering: the
``des/<model>/plant-*.gen`` and ``spec-*.gen`` files of the benchmark directory,
:func:`shared_models_dir`). Without that directory those three are skipped and the
reason is printed.

Every measurement runs in a fresh child process (``python -m
swarmdes.bench.synthesis --worker SIDE MODEL``) so that its peak resident memory
(``VmHWM``) is its own. Timed work, from the component automata to the supervisor's
state set:

- ours: ``synthesize`` (tables from automata, product, fixpoint); the ``Automaton``
  object of the supervisor is built lazily and timed separately ("+build"). The
  "product" column is the part of the reachable product it explored: it does not
  expand bad states (an uncontrollable plant event the spec forbids), which the
  supervisor never keeps;
- the goal's ratio is (synthesis + build) / libFAUDES: a caller of ``supcon`` waits
  for the supervisor object, as libFAUDES's caller waits for its generator;
- libFAUDES: ``Parallel`` of the plants, ``Parallel`` of the specs, ``InvProject``
  and ``SupCon`` (conversion of our automata to libFAUDES generators not timed);
  its ``SupCon`` call alone is also reported.

Small cases keep the best of up to nine runs (three above 0.1 s, one above 1 s), the
build's best separately, and below 0.1 s the best of four child processes per side,
in rounds over all such cases (the table is printed once every model is measured).
Run: ``swarmdes bench synthesis [--max-states N]`` or
``python -m swarmdes.bench.synthesis [--max-states N] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from ..des.generators import factory_line, factory_line_product_states

SHARED_MODELS = ("agv", "swarm_aggregation", "swarm_clustering")
#: (n machines, buffer capacity) of the generated family, smallest first. The first
#: five are the *small real cases* of the goal (100 to 3,000 supervisor states, the
#: size of libFAUDES's tutorial problems such as its elevator and cb1pu examples, which
#: the project cannot ship): every case at or above :data:`GOAL_MIN_STATES` supervisor
#: states must take at most :data:`GOAL_RATIO` times libFAUDES's time.
FAMILY = ((3, 2), (4, 1), (3, 3), (5, 1), (4, 3), (4, 2), (5, 2), (6, 2), (6, 3), (7, 2))
GOAL_RATIO = 1.0
GOAL_MIN_STATES = 100
#: Runs per side below a tenth of a second (the best is kept; timer noise is large there).
SMALL_RUNS = 9
#: A case faster than this (s, ours with the build) is measured in CHILD_ROUNDS rounds
#: of fresh processes over all such cases, each side keeping its best.
REPEAT_BELOW_S = 0.1
CHILD_ROUNDS = 4
DEFAULT_MAX_STATES = 2_000_000
#: The environment variable that names the shared benchmark directory.
BENCHMARKS_ENV = "SWARMDES_BENCHMARKS"


def shared_models_dir() -> Path:
    """``$SWARMDES_BENCHMARKS/des``; unset: the ``shared/benchmarks/des`` directory beside
    the source checkout this module runs from (absent from an installed wheel)."""
    root = os.environ.get(BENCHMARKS_ENV)
    if root:
        return Path(root) / "des"
    repo = Path(__file__).resolve().parents[3]
    return repo.parent / "shared" / "benchmarks" / "des"


def family_product_states(n: int, capacity: int) -> int:
    """Product states of the family member ``factory_line(n, capacity)``."""
    return factory_line_product_states(n, capacity)


def missing_shared_models() -> list[str]:
    """The shared models that are not on this machine."""
    shared = shared_models_dir()
    return [m for m in SHARED_MODELS if not (shared / m).is_dir()]


def model_names(max_states: int) -> list[str]:
    """The models measured: the shared ones present, then the family up to ``max_states``."""
    missing = missing_shared_models()
    names = [m for m in SHARED_MODELS if m not in missing]
    names += [
        f"factory_line_{n}_{c}" for n, c in FAMILY if family_product_states(n, c) <= max_states
    ]
    return names


def load_model(name: str) -> tuple[list[Any], list[Any]]:
    if name.startswith("factory_line_"):
        n, c = (int(x) for x in name.split("_")[2:])
        return factory_line(n, c)
    from ..des.formats import read_model

    root = shared_models_dir() / name
    return (
        [read_model(p) for p in sorted(root.glob("plant-*.gen"))],
        [read_model(p) for p in sorted(root.glob("spec-*.gen"))],
    )


def _peak_mb() -> float:
    """Peak resident memory of this process in MB.

    Linux: ``VmHWM`` of ``/proc/self/status`` (the peak of this address space; the
    ``ru_maxrss`` of a child also counts its parent's memory at fork time).
    """
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _worker(side: str, name: str) -> dict[str, Any]:
    """One measurement in this (fresh) process; returns plain data."""
    plants, specs = load_model(name)
    base = _peak_mb()
    if side == "ours":
        from ..des.synthesis import SynthesisProblem, synthesize

        runs: list[float] = []
        builds: list[float] = []
        peak_synth = 0.0
        for attempt in range(SMALL_RUNS):
            res = synthesize(SynthesisProblem(tuple(plants), tuple(specs), name=name, verify=False))
            if attempt == 0:
                peak_synth = _peak_mb()  # before the supervisor object exists
            t0 = time.perf_counter()
            sup = res.supervisor
            builds.append(time.perf_counter() - t0)
            runs.append(res.seconds)
            whole = res.seconds + builds[-1]
            if whole > 1.0 or (whole > 0.1 and len(runs) >= 3) or len(runs) == SMALL_RUNS:
                break
            del res, sup
        build = min(builds)
        assert sup.num_states == res.states
        return {
            "side": side,
            "model": name,
            "seconds": min(runs),
            "build_seconds": build,
            "states": res.states,
            "transitions": res.transitions,
            "product_states": res.product_states,
            "method": res.method,
            "peak_mb": peak_synth,
            "peak_mb_with_build": _peak_mb(),
            "base_mb": base,
        }
    import faudes

    from . import faudes_bridge as fb

    gp = [fb.to_faudes(a) for a in plants]
    gs = [fb.to_faudes(a) for a in specs]
    best: dict[str, Any] | None = None
    for attempt in range(SMALL_RUNS):
        t0 = time.perf_counter()
        plant = fb.faudes_parallel(gp)
        spec = faudes.Generator(fb.faudes_parallel(gs))
        faudes.InvProject(spec, plant.Alphabet())
        t1 = time.perf_counter()
        out = faudes.Generator()
        faudes.SupCon(plant, spec, out)
        t2 = time.perf_counter()
        run = {
            "side": side,
            "model": name,
            "seconds": t2 - t0,
            "supcon_seconds": t2 - t1,
            "states": out.Size(),
            "transitions": out.TransRelSize(),
        }
        if best is None or run["seconds"] < best["seconds"]:
            best = run
        del plant, spec, out
        if t2 - t0 > 1.0 or (t2 - t0 > 0.1 and attempt >= 2):
            break
    assert best is not None
    best.update(peak_mb=_peak_mb(), base_mb=base)
    return best


def _sec(x: float) -> str:
    return f"{x:.4f}" if x < 0.1 else f"{x:.3f}" if x < 100 else f"{x:.1f}"


def _run_child(side: str, name: str) -> dict[str, Any]:
    # The child imports this very package, wherever it was imported from.
    here = str(Path(__file__).resolve().parents[2])
    path = os.pathsep.join(p for p in (here, os.environ.get("PYTHONPATH", "")) if p)
    proc = subprocess.run(
        [sys.executable, "-m", "swarmdes.bench.synthesis", "--worker", side, name],
        capture_output=True,
        text=True,
        check=False,
        env={**os.environ, "PYTHONPATH": path},
    )
    if proc.returncode != 0:
        tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        return {"side": side, "model": name, "error": tail}
    result: dict[str, Any] = json.loads(proc.stdout.strip().splitlines()[-1])
    return result


def _faster(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    """The better of two measurements of one side (an error loses)."""
    if "error" in a:
        return b
    if "error" in b:
        return a
    whole = a["seconds"] + a.get("build_seconds", 0.0)
    return a if whole <= b["seconds"] + b.get("build_seconds", 0.0) else b


def _measure_all(
    names: list[str], with_faudes: bool
) -> dict[str, tuple[dict[str, Any], dict[str, Any]]]:
    """Both sides of every model, each in fresh processes. Cases under
    :data:`REPEAT_BELOW_S` are measured in :data:`CHILD_ROUNDS` rounds over all of
    them (so one slow stretch of the machine does not hit every round of one model),
    each side keeping its best: on a shared or virtual machine a whole child process
    can run slow (seen here: each of nine runs at twice the time), which the best of
    runs inside one process cannot undo, and at a millisecond that decides the ratio.
    """

    def ref_of(name: str) -> dict[str, Any]:
        return _run_child("faudes", name) if with_faudes else {"error": "not installed"}

    out = {name: (_run_child("ours", name), ref_of(name)) for name in names}
    small = [
        n
        for n, (ours, _) in out.items()
        if "error" not in ours and ours["seconds"] + ours["build_seconds"] < REPEAT_BELOW_S
    ]
    for _ in range(CHILD_ROUNDS - 1):
        for name in small:
            ours, ref = out[name]
            ours = _faster(ours, _run_child("ours", name))
            if with_faudes:
                ref = _faster(ref, ref_of(name))
            out[name] = (ours, ref)
    return out


def run_synthesis_benchmark(
    max_states: int = DEFAULT_MAX_STATES, as_json: bool = False, with_faudes: bool = True
) -> list[dict[str, Any]]:
    """Measure every model up to ``max_states`` product states and print the table."""
    rows: list[dict[str, Any]] = []
    try:
        import faudes  # noqa: F401
    except ImportError:
        with_faudes = False
    if not as_json:
        print(
            "swarmdes synthesis benchmark: ours = synthesize() from component automata "
            "to the supervisor's state set;"
        )
        print(
            "  +build = lazy construction of the supervisor Automaton object; libFAUDES = "
            "Parallel + InvProject + SupCon (SupCon alone in brackets);"
        )
        print(
            "  product = product states ours explored (bad states are not expanded); "
            "ratio = (ours + build) / libFAUDES (the supervisor object included);"
        )
        print(
            "  MB = peak RSS of the child process (interpreter included; ours: before "
            "building, baseline after loading the model in brackets)."
        )
        head = (
            f"{'model':<22}{'product':>10}{'sup states':>11}{'sup trans':>11}"
            f"{'ours s':>9}{'+build s':>9}{'libFAUDES s':>19}{'ratio':>7}"
            f"{'ours MB':>14}{'+build MB':>10}{'faudes MB':>10}"
        )
        print(head)
        print("-" * len(head))
    missing = missing_shared_models()
    if missing:
        print(
            f"skipping the shared models {', '.join(missing)}: not found in "
            f"{shared_models_dir()} (set {BENCHMARKS_ENV} to the benchmark directory)",
            file=sys.stderr if as_json else sys.stdout,
        )
    names = model_names(max_states)
    measured = _measure_all(names, with_faudes)
    for name in names:
        ours, ref = measured[name]
        row: dict[str, Any] = {"model": name, "ours": ours, "libfaudes": ref}
        if "error" not in ours and "error" not in ref:
            # What a caller of supcon waits for: the synthesis and the supervisor
            # Automaton, against libFAUDES's supervisor generator.
            whole = ours["seconds"] + ours["build_seconds"]
            row["ratio"] = whole / max(ref["seconds"], 1e-9)
            row["ratio_without_build"] = ours["seconds"] / max(ref["seconds"], 1e-9)
            row["same_size"] = (ours["states"], ours["transitions"]) == (
                ref["states"],
                ref["transitions"],
            )
        rows.append(row)
        if as_json:
            continue
        if "error" in ours:
            print(f"{name:<22} ours failed: {ours['error']}")
            continue
        if "error" in ref:
            fa, fs, ratio, fmb = "n/a", "", "n/a", "n/a"
        else:
            fa = _sec(ref["seconds"])
            fs = f" ({_sec(ref['supcon_seconds'])})"
            ratio = f"{row['ratio']:.2f}"
            fmb = f"{ref['peak_mb']:.0f}"
        mark = "" if row.get("same_size", True) else "  SIZE MISMATCH"
        print(
            f"{name:<22}{ours['product_states']:>10}{ours['states']:>11}"
            f"{ours['transitions']:>11}{_sec(ours['seconds']):>9}{_sec(ours['build_seconds']):>9}"
            f"{fa + fs:>19}{ratio:>7}"
            f"{ours['peak_mb']:>8.0f} ({ours['base_mb']:.0f}){ours['peak_mb_with_build']:>10.0f}"
            f"{fmb:>10}{mark}",
            flush=True,
        )
    if as_json:
        print(json.dumps(rows, allow_nan=False))
        return rows
    judged = [r for r in rows if "ratio" in r and r["ours"]["states"] >= GOAL_MIN_STATES]
    missed = [r for r in judged if r["ratio"] > GOAL_RATIO]
    print(
        f"goal: at most {GOAL_RATIO:.1f}x libFAUDES at >= {GOAL_MIN_STATES} supervisor states: "
        f"met on {len(judged) - len(missed)} of {len(judged)}"
        + (f"; missed: {', '.join(r['model'] for r in missed)}" if missed else "")
    )
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--max-states",
        type=int,
        default=DEFAULT_MAX_STATES,
        metavar="N",
        help="skip family members whose product has more states",
    )
    p.add_argument("--json", action="store_true", help="print one JSON array instead")
    p.add_argument("--no-faudes", action="store_true", help="skip the libFAUDES side")
    p.add_argument("--worker", nargs=2, metavar=("SIDE", "MODEL"), help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.worker:
        print(json.dumps(_worker(*args.worker), allow_nan=False))
        return 0
    run_synthesis_benchmark(args.max_states, args.json, not args.no_faudes)
    return 0


if __name__ == "__main__":
    sys.exit(main())
