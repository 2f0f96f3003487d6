"""NumPy hot kernels: synchronous product and monolithic supervisor synthesis on arrays.

NumPy is imported inside the functions only, so ``import swarmdes.des`` stays free of
it. The callers (:mod:`swarmdes.des.synthesis`) translate automata to the plain
Python description :class:`KernelComponent` and back.

Representation
--------------
Every component ``k`` is a dense table ``delta_k[state, event]`` (``-1`` where
undefined); events outside its alphabet leave it unchanged (the product of
Cassandras & Lafortune 2008, Sec. 2.3.2). A product state is one int64 in mixed radix,
``code = sum_k s_k * w_k``. The reachable part is built level by level: each
breadth-first level is one array of codes, its successors are computed per event with
vectorised gathers, and new codes are found in a code->number index: a dense table
for small code spaces, else a vectorised open-addressing hash table. States are
numbered in breadth-first order as they are found, so no final renumbering pass is
needed. Runs of small consecutive components (within the plant, within the spec) are
merged into one table first: a level's cost grows with the number of tables.

Synthesis is the standard fixpoint of Wonham & Ramadge (1987) on the product
``plant x spec``: a state is *bad* if the plant enables an uncontrollable event there
that the spec disables, and it is not expanded (the supervisor never keeps it, nor
needs what lies only behind it); bad states are closed backwards over uncontrollable
transitions, then states that cannot reach a marked state without passing a bad state
are added, until nothing changes; the accessible part of what remains is the
supervisor. Graphs are CSR arrays built by sorting packed int64 keys (NumPy's sort of
integers is much faster than ``argsort``).
"""

from .arrays import KernelComponent, ProductArrays, SupconArrays, numpy_available
from .fixpoint import supcon_fixpoint, verify_arrays
from .index import DenseIndex, HashIndex
from .product import DENSE_LIMIT, MATRIX_LIMIT, explore_product

__all__ = [
    "KernelComponent",
    "ProductArrays",
    "SupconArrays",
    "numpy_available",
    "explore_product",
    "supcon_fixpoint",
    "verify_arrays",
    "DenseIndex",
    "HashIndex",
    "DENSE_LIMIT",
    "MATRIX_LIMIT",
]
