"""What a Waters module expands to, counted before anything is built.

:func:`check_expansion` walks a module's tree once before its components are read
(:meth:`.wmod_read.ModuleReader.expand`) and stops past the reader's states and
transitions limits together: nested ``foreach`` blocks multiply (``0..1999`` inside
``0..1999`` is four million components), and even empty bodies cost an iteration.

An instance (``<InstanceComponent>``, :mod:`.wmod_instance`) counts as the measured
size of its module: every element of the module's file, an instance inside it counted
the same way, memoised per resolved file (:func:`module_size`). So a binary tree of
instances 30 levels deep (2^30 leaves) is refused at its first instance, before any
instance is expanded, naming the limit. A ``foreach`` body is counted once in that
measure, since its range may depend on a bound parameter; when the instance is then
expanded, its own count replaces the measure (the reader's ``charged``), so nothing
is counted twice and a range the bindings make long is counted as it is.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import FormatError
from .wmod_read import FOREACH_TAGS, ModuleReader, ModuleState
from .wmod_xml import parse_xml

if TYPE_CHECKING:
    from .wmod_expr import Value
    from .wmod_xml import XmlNode

__all__ = ["check_expansion", "module_file", "module_size"]
#: Files followed through instances when a module is measured; deeper nesting is
#: refused by :func:`.wmod_instance.read_instance` (its ``MAX_INSTANCE_DEPTH``).
_MEASURE_DEPTH = 32


def module_file(where: str, module: str) -> tuple[Path, str]:
    """The file of module ``module`` instantiated from the file ``where`` and its
    resolved name (the key of the per-file memos). Raises what ``Path.resolve`` raises:
    ``RuntimeError`` for a loop of symbolic links on Python 3.11, ``OSError`` (ELOOP)
    on later versions, ``ValueError`` for an unusable name."""
    path = Path(where).parent / f"{module}.wmod"
    return path, str(path.resolve())


def module_size(state: ModuleState, path: Path, key: str, open_files: tuple[str, ...]) -> int:
    """The elements of the module file ``key`` (at ``path``), each instance in it
    counted as its module's size too; memoised in ``state.sizes``. A file that cannot
    be resolved, read or parsed, or that is being measured already (a cycle), counts 0
    here: :func:`.wmod_instance.read_instance` refuses it with its own message."""
    known = state.sizes.get(key)
    if known is not None:
        return known
    if key in open_files or len(open_files) >= _MEASURE_DEPTH:
        return 0
    tree = state.trees.get(key)
    if tree is None:
        try:
            tree = parse_xml(path.read_bytes(), str(path))
        except (OSError, ValueError, FormatError):
            return 0
        state.trees[key] = tree
    inner = (*open_files, key)
    total = 0
    stack = [tree]  # a loop, not recursion: the files' own nesting adds up
    while stack:
        node = stack.pop()
        total += 1
        if node.tag == "InstanceComponent":
            total += _instance_size(state, str(path), node, inner)
        stack.extend(node.parts())
    state.sizes[key] = total
    return total


def _instance_size(
    state: ModuleState, where: str | None, node: XmlNode, open_files: tuple[str, ...]
) -> int:
    module = node.attrs.get("ModuleName")
    if not module or where is None:
        return 0
    try:
        path, key = module_file(where, module)
    except (OSError, RuntimeError, ValueError):
        return 0
    return module_size(state, path, key, open_files)


def check_expansion(reader: ModuleReader, root: XmlNode) -> None:
    """Count the elements ``root`` expands to, stopping past the limits 'states' plus
    'transitions' (every node or edge label is a few elements). The count runs on
    across the instances of the top module in ``reader.state.elements``: 1,000
    instances of a module that itself holds 1,000 instances are counted as what they
    build, and refused before the first is expanded."""
    limit = reader.limits.states + reader.limits.transitions
    state = reader.state
    static: dict[int, tuple[int, bool, bool]] = {}  # id -> (elements, foreach, instance)
    # the measure of this module was counted by the instance that includes it
    total = max(0, state.elements - reader.charged)
    open_files = reader.chain
    if reader.where is not None:
        try:
            open_files = (*reader.chain, str(Path(reader.where).resolve()))
        except (OSError, RuntimeError, ValueError):
            pass

    def measure(node: XmlNode) -> tuple[int, bool, bool]:
        key = id(node)
        if key not in static:
            size, loops, insts = 1, node.tag in FOREACH_TAGS, node.tag == "InstanceComponent"
            if insts:
                size += _instance_size(state, reader.where, node, open_files)
            for child in node.parts():
                n, f, i = measure(child)
                size, loops, insts = size + n, loops or f, insts or i
            static[key] = (size, loops, insts)
        return static[key]

    def walk(node: XmlNode, scope: dict[str, Value]) -> None:
        nonlocal total
        size, loops, insts = measure(node)
        if not loops and (not insts or node.tag == "InstanceComponent"):
            total += size  # an instance is refused at its own line
        elif node.tag in FOREACH_TAGS:
            index, parts = node.attrs.get("Name"), node.parts()
            if not index or not parts:
                raise reader.err(f"<{node.tag}> needs a Name and a range", node)
            values = reader.span(parts[0], scope, f"the range of foreach {index!r}")
            total += 1 + len(values)
            body = [measure(part) for part in parts[1:]]
            if not any(loops for _, loops, _ in body):  # the same body every time
                total += len(values) * sum(size for size, _, _ in body)
            else:
                for v in values:
                    inner = {**scope, index: v}
                    for part in parts[1:]:
                        walk(part, inner)
                    if total > limit:
                        break
        else:
            total += 1
            for child in node.parts():
                walk(child, scope)
        if total > limit:
            raise reader.err(
                f"the foreach blocks and instances expand to more than {limit:,} elements "
                "(an instance counted as its module's size; limits 'states' + 'transitions'; "
                "raise them "
                "with SWARMDES_MAX_STATES=N, "
                "SWARMDES_MAX_TRANSITIONS=N or limits=ReadLimits(...))",
                node,
            )

    for child in root.parts():
        if child.tag != "ConstantAliasList":
            walk(child, dict(reader.constants))
    state.elements = total
