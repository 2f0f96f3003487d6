"""The kernels' data: plain-Python components in, arrays out."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover - typing only
    import numpy as np
    from numpy.typing import NDArray

    IntArray = NDArray[np.int64]
    BoolArray = NDArray[np.bool_]
else:
    IntArray = Any
    BoolArray = Any

__all__ = [
    "IntArray",
    "BoolArray",
    "KernelComponent",
    "Table",
    "ProductArrays",
    "SupconArrays",
    "numpy_available",
]


def numpy_available() -> bool:
    try:
        import numpy  # noqa: F401
    except ImportError:  # pragma: no cover - numpy is installed with every extra
        return False
    return True


@dataclass(frozen=True)
class KernelComponent:
    """One component in the kernel's plain-Python form.

    ``columns[e]`` lists, for every state index, the target index under global event
    index ``e`` or ``-1``; events absent from ``columns`` are outside the component's
    alphabet (the component does not move on them).
    """

    num_states: int
    initial: int
    marked: tuple[bool, ...]
    columns: dict[int, tuple[int, ...]]


@dataclass
class Table:
    """A component as arrays: ``cols[e]`` target per state, plus the label map."""

    n: int
    initial: int
    marked: BoolArray
    cols: dict[int, IntArray]
    #: ``labels[i]`` = original component state indices of compacted state ``i``.
    labels: IntArray


@dataclass
class ProductArrays:
    """The reachable synchronous product as arrays.

    States are numbered ``0 .. n-1`` (``initial`` is one of them); ``codes[i]`` is
    the mixed-radix code of state ``i``; transitions are ``(src[j], evt[j], dst[j])``.
    ``bad[i]`` holds when a plant-enabled uncontrollable event is disabled by a spec
    component in state ``i`` (only computed when a plant/spec split was given); a
    bad state has no outgoing transitions when the exploration stopped at bad states.
    ``tables`` may be fewer than the components: runs of components merged into one
    table each, whose ``labels`` give the original component states.
    """

    num_events: int
    n: int
    initial: int
    codes: IntArray
    src: IntArray
    evt: IntArray
    dst: IntArray
    marked: BoolArray
    bad: BoolArray
    weights: IntArray
    radix: IntArray
    tables: list[Table]
    levels: int
    mode: str

    def component_states(self, index: IntArray | None = None) -> IntArray:
        """Original component state indices, shape ``(len(index), n_components)``."""
        import numpy as np

        codes = self.codes if index is None else self.codes[index]
        cols = []
        for w, r, t in zip(self.weights, self.radix, self.tables, strict=True):
            local = (codes // w) % r
            cols.append(t.labels[local])
        if not cols:
            return np.zeros((len(codes), 0), dtype=np.int64)
        return np.concatenate(cols, axis=1)


@dataclass
class SupconArrays:
    """Result of :func:`supcon_fixpoint`: the supervisor as arrays over product states.

    ``order`` lists the kept product-state indices in breadth-first order from the
    initial state (empty when the supervisor is empty); ``src/evt/dst`` are the kept
    transitions renumbered ``0 .. len(order)-1``.
    """

    product: ProductArrays
    order: IntArray
    src: IntArray
    evt: IntArray
    dst: IntArray
    marked: BoolArray
    iterations: int
    extra: dict[str, float] = field(default_factory=dict)

    @property
    def num_states(self) -> int:
        return len(self.order)

    @property
    def num_transitions(self) -> int:
        return len(self.src)
