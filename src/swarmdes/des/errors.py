"""Errors raised by the DES core: the foundation's :class:`ModelError` and
:class:`FormatError` (see :mod:`swarmdes.foundation.errors`), re-exported here,
:class:`ConstructionTooLarge` for a construction that passed the size its caller
allows, and :class:`FormatWarning` for what a reader tolerates."""

from __future__ import annotations

from ..foundation.errors import FormatError, ModelError, SwarmdesWarning

__all__ = ["ModelError", "FormatError", "FormatWarning", "ConstructionTooLarge"]


class ConstructionTooLarge(ModelError):
    """A construction passed its ``max_states`` or ``max_transitions``: the result
    would be larger than the caller allows. Raised by :func:`~swarmdes.des.determinize`
    and :func:`~swarmdes.des.nd_product` (the subset construction can have ``2^n``
    states for ``n``, Cassandras & Lafortune 2008, Sec. 2.3.4), by
    :func:`~swarmdes.des.product` and by synthesis (a product of ``k`` automata of
    ``n`` states can have ``n^k``, Sec. 2.3.2). ``operation``, ``model``, ``what``
    (``"states"`` or ``"transitions"``) and ``limit`` say which; the message is one
    line and says how to raise the limit (``hint``, by default the keyword argument
    and the command line's variable)."""

    def __init__(
        self, operation: str, model: str, what: str, limit: int, hint: str | None = None
    ) -> None:
        self.operation = operation
        self.model = model
        self.what = what
        self.limit = limit
        if hint is None:
            hint = (
                f"raise the limit with max_{what}=N (the command line: "
                f"SWARMDES_MAX_{what.upper()}=N)"
            )
        super().__init__(f"{operation} of {model} too large: it passed {limit:,} {what}; {hint}")


class FormatWarning(SwarmdesWarning):
    """A model file holds something its own tool tolerates (libFAUDES ignores event
    flags without an event and content after the root section): the file is read,
    and this warning names the file and line. ``str(w)`` is ``FILE:LINE: message``;
    the command line prints it as ``swarmdes: warning: ...`` on standard error."""

    def __init__(self, message: str, path: str | None = None, line: int | None = None) -> None:
        self.path = path
        self.line = line
        self.message = message
        where = ""
        if path is not None:
            where = f"{path}:{line}: " if line is not None else f"{path}: "
        super().__init__(where + message)
