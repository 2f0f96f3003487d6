"""The reachable synchronous product on arrays, level by level (mixed-radix codes).

A level costs a few NumPy calls per component table whatever its width, so on the
narrow levels of a small product that fixed cost dominates: small consecutive
components are therefore merged into one table first, and bad states (see
:func:`explore_product`) are not expanded.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Any

from ..errors import ConstructionTooLarge
from .arrays import BoolArray, IntArray, KernelComponent, ProductArrays, Table
from .index import DenseIndex, HashIndex, distinct_sorted

__all__ = ["explore_product", "DENSE_LIMIT", "MATRIX_LIMIT"]

#: Code spaces up to this size use a dense code->index table (8 bytes per code).
DENSE_LIMIT = 1 << 22
#: Levels with at most this many (state, component, event) triples are expanded with
#: whole-alphabet matrices; larger ones event by event.
MATRIX_LIMIT = 1 << 18
#: Consecutive components are merged into one table while the merged table has at
#: most this many (state, event) entries.
MERGE_LIMIT = 1 << 16
#: Codes must stay below this bound; larger spaces are compacted group by group.
_CODE_LIMIT = 1 << 62
_UNBOUNDED = sys.maxsize  # no limit: a compare that never fires


def _tables(components: Sequence[KernelComponent]) -> list[Table]:
    import numpy as np

    out = []
    for c in components:
        cols = {e: np.asarray(col, dtype=np.int64) for e, col in c.columns.items()}
        out.append(
            Table(
                c.num_states,
                c.initial,
                np.asarray(c.marked, dtype=bool),
                cols,
                np.arange(c.num_states, dtype=np.int64).reshape(-1, 1),
            )
        )
    return out


def _merged(group: Sequence[Table]) -> Table:
    """The full Cartesian product of consecutive ``group`` as one table.

    Its state ``i`` is the mixed-radix code of the members' states (last member least
    significant, as in :func:`explore_product`), so a product code over the merged
    tables equals the code over the original ones and states are numbered alike.
    """
    import numpy as np

    if len(group) == 1:
        return group[0]
    sizes = [t.n for t in group]
    total = _space(group)
    here = np.arange(total, dtype=np.int64)
    local: list[IntArray] = []
    w = total
    for n in sizes:
        w //= n
        local.append((here // w) % n)
    wts = [total // _space(group[: k + 1]) for k in range(len(group))]
    marked = np.ones(total, dtype=bool)
    for t, s in zip(group, local, strict=True):
        marked &= t.marked[s]
    cols: dict[int, IntArray] = {}
    for e in sorted({e for t in group for e in t.cols}):
        code = here.copy()
        ok = np.ones(total, dtype=bool)
        for t, s, wk in zip(group, local, wts, strict=True):
            col = t.cols.get(e)
            if col is None:
                continue
            tgt = col[s]
            ok &= tgt >= 0
            code += (tgt - s) * wk
        cols[e] = np.where(ok, code, -1)
    initial = sum(t.initial * wk for t, wk in zip(group, wts, strict=True))
    labels = np.concatenate([t.labels[s] for t, s in zip(group, local, strict=True)], axis=1)
    return Table(total, int(initial), marked, cols, labels)


def _grouped(tables: list[Table], n_plant: int, num_events: int) -> tuple[list[Table], int]:
    """Runs of consecutive small tables (within the plant, within the spec) merged.

    Every level costs a few NumPy calls per table; with fewer, larger tables a
    narrow level is cheaper. A run grows while its Cartesian size times the number of
    events stays within :data:`MERGE_LIMIT`.
    """
    if any(t.n == 0 for t in tables):
        return tables, n_plant
    out: list[Table] = []
    n_out_plant = 0
    for lo, hi in ((0, n_plant), (n_plant, len(tables))):
        run: list[Table] = []
        for t in tables[lo:hi]:
            if run and _space(run) * t.n * max(num_events, 1) > MERGE_LIMIT:
                out.append(_merged(run))
                run = []
            run.append(t)
        if run:
            out.append(_merged(run))
        if lo == 0:
            n_out_plant = len(out)
    return out, n_out_plant


def _space(tables: Sequence[Table]) -> int:
    size = 1
    for t in tables:
        size *= max(t.n, 1)
    return size


def _compact(
    tables: list[Table], num_events: int, limits: tuple[str, int | None, int | None] | None
) -> Table:
    """The reachable product of ``tables`` as one table (used when codes overflow),
    held to ``limits`` as the whole product is."""
    import numpy as np

    if len(tables) == 1:
        return tables[0]
    if _space(tables) >= _CODE_LIMIT:
        half = len(tables) // 2
        tables = [
            _compact(tables[:half], num_events, limits),
            _compact(tables[half:], num_events, limits),
        ]
        if _space(tables) >= _CODE_LIMIT:
            raise MemoryError("product code space exceeds 2^62 even after compaction")
    prod = explore_product(tables, num_events, n_plant=len(tables), limits=limits)
    events = sorted({e for t in tables for e in t.cols})
    cols = {}
    for e in events:
        col = np.full(prod.n, -1, dtype=np.int64)
        sel = prod.evt == e
        col[prod.src[sel]] = prod.dst[sel]
        cols[e] = col
    labels = prod.component_states()
    return Table(prod.n, prod.initial, prod.marked, cols, labels)


def explore_product(
    components: Sequence[KernelComponent] | Sequence[Table],
    num_events: int,
    n_plant: int,
    uncontrollable: Sequence[bool] | None = None,
    mode: str = "auto",
    stop_at_bad: bool = True,
    merge: bool = True,
    limits: tuple[str, int | None, int | None] | None = None,
) -> ProductArrays:
    """Breadth-first reachable product of ``components``.

    The first ``n_plant`` components are the plant, the rest the specification.
    With ``uncontrollable`` (one flag per event) the ``bad`` mask is computed, and
    with ``stop_at_bad`` bad states are not expanded: they get no outgoing
    transitions, and states reachable only through them are not found. Synthesis
    removes bad states anyway, and its result is the same on the pruned product (see
    :mod:`swarmdes.des._flat`). States are numbered in breadth-first order, level by
    level, codes ascending within a level (the initial state is 0). ``mode`` chooses
    the code->number index: ``"dense"``, ``"hash"`` or ``"auto"`` (dense when the
    code space is at most :data:`DENSE_LIMIT`). With ``merge``, runs of small
    consecutive components are first merged into one table each (:func:`_grouped`);
    codes and numbering do not change. ``limits`` is ``(name, max_states,
    max_transitions)`` (``None`` in either: no limit): checked once per level, before
    the level's new states are stored, it stops with :class:`ConstructionTooLarge`
    naming ``name``.
    """
    import numpy as np

    tables: list[Table] = (
        list(components)  # type: ignore[arg-type]
        if components and isinstance(components[0], Table)
        else _tables(components)  # type: ignore[arg-type]
    )
    if _space(tables) >= _CODE_LIMIT:
        plant = _compact(tables[:n_plant], num_events, limits) if n_plant else None
        spec = _compact(tables[n_plant:], num_events, limits) if n_plant < len(tables) else None
        tables = [t for t in (plant, spec) if t is not None]
        n_plant = 1 if plant is not None else 0
        if _space(tables) >= _CODE_LIMIT:  # pragma: no cover - needs > 2^31 states each
            raise MemoryError("product code space exceeds 2^62 even after compaction")

    if merge:
        tables, n_plant = _grouped(tables, n_plant, num_events)
    radix = np.array([t.n for t in tables], dtype=np.int64)
    weights = np.ones(len(tables), dtype=np.int64)
    for k in range(len(tables) - 2, -1, -1):
        weights[k] = weights[k + 1] * radix[k + 1]
    space = _space(tables)
    unc = list(uncontrollable) if uncontrollable is not None else [False] * num_events
    if mode not in ("auto", "dense", "hash"):
        raise ValueError(f"unknown index mode {mode!r}")

    # Per event: the components that take part, plant ones first.
    users: list[list[int]] = [[] for _ in range(num_events)]
    for k, t in enumerate(tables):
        for e in t.cols:
            users[e].append(k)
    split = [sum(1 for k in u if k < n_plant) for u in users]
    w_list = [int(w) for w in weights]

    empty_i = np.zeros(0, dtype=np.int64)
    if any(t.n == 0 for t in tables):
        return ProductArrays(
            num_events,
            0,
            0,
            empty_i,
            empty_i,
            empty_i,
            empty_i,
            np.zeros(0, bool),
            np.zeros(0, bool),
            weights,
            radix,
            tables,
            0,
            "empty",
        )

    init_code = sum(int(t.initial) * w for t, w in zip(tables, w_list, strict=True))
    if mode == "auto":
        mode = "dense" if space <= DENSE_LIMIT else "hash"
    index: DenseIndex | HashIndex = DenseIndex(space) if mode == "dense" else HashIndex(1 << 16)
    frontier = np.array([init_code], dtype=np.int64)
    index.insert(frontier, np.zeros(1, dtype=np.int64))
    level_codes = [frontier]
    count = 1
    src_parts: list[IntArray] = []
    evt_parts: list[IntArray] = []
    dst_parts: list[IntArray] = []
    bad_parts: list[IntArray] = []
    levels = 0
    start = 0  # state number of frontier[0]
    evt_dtype = np.int16 if num_events < 2**15 else np.int32
    src_dtype = np.int32
    matrix: tuple[list[IntArray], list[BoolArray]] | None = None
    unc_arr = np.asarray(unc, dtype=bool)
    unc_any = bool(unc_arr.any())
    unused = np.array([e for e in range(num_events) if not users[e]], dtype=np.int64)
    model, max_states, max_transitions = limits if limits is not None else ("", None, None)
    cap_states = _UNBOUNDED if max_states is None else max_states
    cap_transitions = _UNBOUNDED if max_transitions is None else max_transitions
    n_transitions = 0
    while frontier.size:
        levels += 1
        f = frontier.size
        local = [(frontier // w) % r for w, r in zip(w_list, radix.tolist(), strict=True)]
        cand_parts: list[IntArray] = []
        if f * len(tables) * num_events <= MATRIX_LIMIT:
            # Small level: all events at once on (f, E) matrices (few NumPy calls).
            if matrix is None:
                matrix = _matrix_tables(tables, num_events, w_list)
            offs, defs = matrix
            ok_p = np.ones((f, num_events), dtype=bool)
            if unused.size:  # events no component has never occur
                ok_p[:, unused] = False
            step = np.zeros((f, num_events), dtype=np.int64)
            for k in range(n_plant):
                ok_p &= defs[k][local[k]]
                step += offs[k][local[k]]
            ok = ok_p
            if n_plant < len(tables):
                ok = ok_p.copy()
                for k in range(n_plant, len(tables)):
                    ok &= defs[k][local[k]]
                    step += offs[k][local[k]]
                if unc_any:
                    badrow = (ok_p & ~ok)[:, unc_arr].any(axis=1)
                    if badrow.any():
                        bad_parts.append(np.flatnonzero(badrow) + start)
                        if stop_at_bad:
                            ok[badrow] = False
            rows, cols = np.nonzero(ok)
            src_parts.append((rows + start).astype(src_dtype))
            evt_parts.append(cols.astype(evt_dtype))
            cand_parts.append(frontier[rows] + step[rows, cols])
        else:
            _per_event(
                frontier,
                local,
                tables,
                users,
                split,
                unc,
                w_list,
                start,
                src_parts,
                evt_parts,
                cand_parts,
                bad_parts,
                src_dtype,
                evt_dtype,
                stop_at_bad,
            )
        cand = np.concatenate(cand_parts) if cand_parts else empty_i
        del cand_parts
        n_transitions += int(cand.size)
        if n_transitions > cap_transitions:
            raise ConstructionTooLarge("supcon", model, "transitions", cap_transitions)
        idx = index.lookup(cand)
        new = idx < 0
        fresh = empty_i
        if new.any():
            unseen = cand[new]
            fresh = distinct_sorted(unseen)
            if count + fresh.size > cap_states:
                raise ConstructionTooLarge("supcon", model, "states", cap_states)
            index.insert(fresh, np.arange(count, count + fresh.size, dtype=np.int64))
            idx[new] = index.lookup(unseen)
        dst_parts.append(idx.astype(np.int32))
        start += f
        count += fresh.size
        frontier = fresh
        if fresh.size:
            level_codes.append(fresh)
    del index

    codes = np.concatenate(level_codes)
    n = int(codes.size)
    src = np.concatenate(src_parts) if src_parts else empty_i
    del src_parts
    evt = np.concatenate(evt_parts) if evt_parts else empty_i
    del evt_parts
    dst = np.concatenate(dst_parts) if dst_parts else empty_i
    del dst_parts
    marked = np.ones(n, dtype=bool)
    for w, r, t in zip(w_list, radix.tolist(), tables, strict=True):
        marked &= t.marked[(codes // w) % r]
    bad = np.zeros(n, dtype=bool)
    if bad_parts:
        bad[np.concatenate(bad_parts)] = True
    return ProductArrays(
        num_events, n, 0, codes, src, evt, dst, marked, bad, weights, radix, tables, levels, mode
    )


def _per_event(
    frontier: IntArray,
    local: list[IntArray],
    tables: list[Table],
    users: list[list[int]],
    split: list[int],
    unc: list[bool],
    w_list: list[int],
    start: int,
    src_parts: list[IntArray],
    evt_parts: list[IntArray],
    cand_parts: list[IntArray],
    bad_parts: list[IntArray],
    src_dtype: Any,
    evt_dtype: Any,
    stop_at_bad: bool,
) -> None:
    """Successors of a large level, one event at a time over the components using it."""
    import numpy as np

    f = frontier.size
    found: list[tuple[int, IntArray, IntArray]] = []
    level_bad: BoolArray | None = None
    for e, us in enumerate(users):
        if not us:
            continue
        pos: IntArray | None = None  # frontier positions where e is still enabled
        delta: IntArray | None = None  # code change of those positions
        plant_pos: IntArray | None = None  # positions where the plant enables e
        for j, k in enumerate(us):
            if j == split[e] and unc[e] and pos is not None:
                plant_pos = pos
            col = tables[k].cols[e]
            if pos is None:
                s = local[k]
                t = col[s]
                pos = np.flatnonzero(t >= 0)
                delta = (t[pos] - s[pos]) * w_list[k]
            else:
                s = local[k][pos]
                t = col[s]
                ok = t >= 0
                pos = pos[ok]
                delta = delta[ok] + (t[ok] - s[ok]) * w_list[k]  # type: ignore[index]
            if pos.size == 0:
                break
        assert pos is not None and delta is not None
        if plant_pos is not None and plant_pos.size != pos.size:
            if level_bad is None:
                level_bad = np.zeros(f, dtype=bool)
            mark = np.zeros(f, dtype=bool)
            mark[plant_pos] = True
            mark[pos] = False
            level_bad |= mark
        if pos.size:
            found.append((e, pos, delta))
    if level_bad is not None:
        bad_parts.append(np.flatnonzero(level_bad) + start)
        if not stop_at_bad:
            level_bad = None
    for e, pos, delta in found:
        if level_bad is not None:
            ok = ~level_bad[pos]
            pos, delta = pos[ok], delta[ok]
            if pos.size == 0:
                continue
        src_parts.append((pos + start).astype(src_dtype))
        evt_parts.append(np.full(pos.size, e, dtype=evt_dtype))
        cand_parts.append(frontier[pos] + delta)


def _matrix_tables(
    tables: list[Table], num_events: int, w_list: list[int]
) -> tuple[list[IntArray], list[BoolArray]]:
    """Per component, ``(n_k, E)`` code offsets and definedness (True off-alphabet)."""
    import numpy as np

    offs, defs = [], []
    for t, w in zip(tables, w_list, strict=True):
        off = np.zeros((t.n, num_events), dtype=np.int64)
        dfn = np.ones((t.n, num_events), dtype=bool)
        here = np.arange(t.n, dtype=np.int64)
        for e, col in t.cols.items():
            ok = col >= 0
            dfn[:, e] = ok
            off[:, e] = np.where(ok, col - here, 0) * w
        offs.append(off)
        defs.append(dfn)
    return offs, defs
