"""Instances of other modules in a Waters module (``<InstanceComponent>``).

Waters writes an instance of the module in ``buffer.wmod`` (the file next to the
including one, ``ModuleName`` without its extension; the form is Waters' module
schema as we know it, no public module with instances was at hand to check) as::

    <InstanceComponent ModuleName="buffer" Name="B1">
      <ParameterBinding Name="put"><SimpleIdentifier Name="put1"/></ParameterBinding>
      <ParameterBinding Name="N"><IntConstant Value="3"/></ParameterBinding>
    </InstanceComponent>

and the instantiated module marks its parameters with ``Scope="REQUIRED_PARAMETER"``
or ``Scope="OPTIONAL_PARAMETER"`` on an ``<EventDecl>`` or a ``<ConstantAlias>``
(``LOCAL``, the default, is a name of the module's own). A binding gives an event
parameter one event of the including module, an ``<EventListExpression>`` of several
(the parameter then stands for all of them, as an alias) or an indexed event; it gives
a constant parameter an expression over the including module's constants and foreach
indices. An optional parameter left unbound is a local event of the instance or takes
the constant's own expression; a module read by itself reads its parameters as local
names.

Naming (Waters'): the instance's components, variables and local events are named
``B1.G``, ``B1.x``, ``B1.put``; an instance inside an instance ``B1.C.G``; bound
parameters are the including module's events. ``:accepting`` is one proposition for
all modules. Refused with a one-line :class:`FormatError` naming the file and line:
a missing module file, a module path that cannot be resolved (a loop of symbolic
links), a module without a path to resolve it from, two instances of one name in one
module (naming both lines), a binding of a name the module does not declare or that
is not a parameter, a binding given twice, an unbound required parameter, an event
bound to an event of another kind, a constant parameter bound to an expression naming
an event (or an event parameter bound to a constant), a module that instantiates
itself (directly or through others) and instances nested more than
:data:`MAX_INSTANCE_DEPTH` deep. Each instance expands its module anew; before it is
expanded it is counted against the reader's limits as its module's measured size
(:mod:`.wmod_count`), so a tree of instances that would expand past the limits is
refused at once.
"""

from __future__ import annotations

import errno
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import FormatError
from .wmod_count import module_file
from .wmod_expr import ExprError, evaluate, expr_from_xml
from .wmod_read import ModuleReader, Site
from .wmod_xml import parse_xml

if TYPE_CHECKING:
    from .wmod_expr import Value
    from .wmod_xml import XmlNode

__all__ = ["read_instance", "MAX_INSTANCE_DEPTH"]

MAX_INSTANCE_DEPTH = 32
"""Deepest nesting of instances read (a module instantiating one that instantiates
another, ...). Cycles are refused as such; the depth bound keeps a long chain of
distinct files from exhausting Python's recursion limit (each level walks its tree
recursively, up to :data:`.wmod_xml.MAX_DEPTH` deep)."""


def read_instance(reader: ModuleReader, node: XmlNode, scope: dict[str, Value]) -> None:
    """Read the module ``node`` instantiates into ``reader``'s module state."""
    local = reader.name_of(node, scope, "instance")
    name = reader.prefix + local
    module = node.attrs.get("ModuleName")
    if not module:
        raise reader.err(f"instance {name!r}: <InstanceComponent> without a ModuleName", node)
    if reader.where is None:
        raise reader.err(
            f"instance {name!r}: module {module!r} is resolved relative to the including "
            "file, and this module was given without a path (read it from its file)",
            node,
        )
    first = reader.instances.get(local)
    if first is not None:
        lines = f"lines {first} and {node.line}" if first != node.line else f"line {first}"
        raise reader.err(f"instance {name!r} is defined twice in this module ({lines})", node)
    reader.instances[local] = node.line
    try:
        path, key = module_file(reader.where, module)
        here = str(Path(reader.where).resolve())
    except (OSError, RuntimeError, ValueError) as e:
        # a loop of symbolic links (RuntimeError from Path.resolve on Python 3.11,
        # OSError ELOOP later), an unusable name
        raise reader.err(
            f"instance {name!r}: cannot resolve module {module!r} ({_why(e)})", node
        ) from None
    if key in reader.chain or key == here:
        loop = [Path(p).stem for p in (*reader.chain, here)]
        raise reader.err(
            f"instance {name!r}: module {module!r} instantiates itself "
            f"({' -> '.join([*loop, Path(key).stem])})",
            node,
        )
    if len(reader.chain) >= MAX_INSTANCE_DEPTH:
        raise reader.err(
            f"instance {name!r}: instances nested more than {MAX_INSTANCE_DEPTH} deep", node
        )
    tree = reader.state.trees.get(key)
    if tree is None:
        try:
            data = path.read_bytes()
        except (OSError, ValueError) as e:
            raise reader.err(
                f"instance {name!r}: cannot read module {module!r} ({path}: "
                f"{getattr(e, 'strerror', None) or type(e).__name__})",
                node,
            ) from None
        tree = parse_xml(data, str(path))
        reader.state.trees[key] = tree
    if tree.tag != "Module":
        raise FormatError(f"expected a Waters <Module>, found <{tree.tag}>", str(path), tree.line)
    declared = _declarations(tree)
    events: dict[str, list[str]] = {}
    constants: dict[str, Value] = {}
    ctx = f"instance {name!r}"
    for part in node.parts():
        if part.tag in ("SimpleIdentifier", "IndexedIdentifier"):
            continue  # the instance's (indexed) name
        if part.tag != "ParameterBinding":
            raise reader.unsupported(part, ctx)
        pname = part.attrs.get("Name")
        body = part.parts()
        if not pname or len(body) != 1:
            raise reader.err(f"{ctx}: <ParameterBinding> needs a Name and one expression", part)
        if pname in events or pname in constants:
            raise reader.err(f"{ctx}: parameter {pname!r} is bound twice", part)
        if pname not in declared:
            raise reader.err(f"{ctx}: module {module!r} declares no parameter {pname!r}", part)
        what, param_scope = declared[pname]
        if param_scope == "LOCAL":
            raise reader.err(
                f"{ctx}: {pname!r} of module {module!r} is not a parameter (its Scope is "
                "LOCAL; a parameter has Scope REQUIRED_PARAMETER or OPTIONAL_PARAMETER)",
                part,
            )
        if what == "constant":
            try:
                constants[pname] = evaluate(expr_from_xml(body[0]), reader.lookup_in(scope))
            except ExprError as e:
                raise reader.err(
                    f"{ctx} binding {pname!r} (a constant parameter of module {module!r}): "
                    f"{e.message}",
                    e.line,
                ) from None
            continue
        items = body[0].parts() if body[0].tag == "EventListExpression" else body
        items = [c for p in items for c in (p.parts() if p.tag == "EventList" else [p])]
        bound = reader.labels(items, scope, f"{ctx} binding {pname!r}")
        for full, ident in bound:
            if full not in reader.events and full not in reader.propositions:
                written = ident.attrs.get("Name") if ident.tag == "SimpleIdentifier" else None
                why = "a constant, not an event" if written in scope else "not a declared event"
                raise reader.err(
                    f"{ctx}: parameter {pname!r} is bound to {full!r}, which is {why}", ident
                )
        events[pname] = list(dict.fromkeys(full for full, _ in bound))
    sub = ModuleReader(
        tree,
        str(path),
        reader.limits,
        state=reader.state,
        prefix=name + ".",
        chain=(*reader.chain, here),
        site=Site(name, module, reader.where, node.line),
        event_bindings=events,
        constant_bindings=constants,
        # what wmod_count counted for this instance: the sub-reader's count replaces it
        charged=reader.state.sizes.get(key, 0),
    )
    sub.expand()


def _declarations(tree: XmlNode) -> dict[str, tuple[str, str]]:
    """The names a module declares: ``name -> ("event" | "constant", Scope)``."""
    out: dict[str, tuple[str, str]] = {}
    for child in tree.parts():
        if child.tag == "EventDeclList":
            for decl in child.parts():
                if decl.tag == "EventDecl" and decl.attrs.get("Name"):
                    out[decl.attrs["Name"]] = ("event", decl.attrs.get("Scope", "LOCAL"))
        elif child.tag == "ConstantAliasList":
            for alias in child.parts():
                if alias.tag == "ConstantAlias" and alias.attrs.get("Name"):
                    out[alias.attrs["Name"]] = ("constant", alias.attrs.get("Scope", "LOCAL"))
    return out


def _why(err: BaseException) -> str:
    """Why a module's path could not be resolved, in a few words."""
    if isinstance(err, RuntimeError) or getattr(err, "errno", None) == errno.ELOOP:
        return "a loop of symbolic links"
    return str(err) or type(err).__name__
