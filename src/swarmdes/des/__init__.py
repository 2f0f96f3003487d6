"""The discrete-event-systems core: automata, product, synthesis, observers, formats.

Only the standard library is imported here; NumPy is loaded lazily inside hot kernels.
The data types (:class:`Automaton`, :class:`Event`, the errors) load with the package;
every algorithm is resolved on first use from the module that owns it, so reading a
model file (``swarmdes info``) does not load synthesis, observers or the kernels.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..foundation.lazy import lazy_namespace
from .automaton import Automaton, State, Transition
from .errors import ConstructionTooLarge, FormatError, ModelError
from .events import Event, merge_alphabets

if TYPE_CHECKING:
    from .compose import lift, product, product_successors
    from .exploration import ExplorationResult, explore
    from .language import are_equivalent, inclusion_counterexample, is_included, minimize
    from .modular import NonconflictingResult, nonconflicting
    from .nondeterministic import (
        NondeterministicAutomaton,
        as_nondeterministic,
        determinize,
        nd_accessible,
        nd_coaccessible,
        nd_is_included,
        nd_product,
        nd_projection,
        nd_trim,
        require_deterministic,
    )
    from .observers import StateEstimate, next_estimate, observer, projection, unobservable_reach
    from .reach import (
        accessible,
        accessible_states,
        coaccessible,
        coaccessible_states,
        is_trim,
        trim,
    )
    from .synthesis import (
        METHODS,
        SynthesisProblem,
        SynthesisResult,
        blocking_states,
        controllability_counterexample,
        is_controllable,
        is_nonblocking,
        supcon,
        supcon_many,
        synthesize,
    )
    from .witness import controllability_witness, fault_free_blocking_states, shortest_trace

__all__ = [
    "Automaton",
    "State",
    "Transition",
    "Event",
    "merge_alphabets",
    "ModelError",
    "FormatError",
    "ConstructionTooLarge",
    "ExplorationResult",
    "explore",
    "product",
    "product_successors",
    "lift",
    "accessible",
    "accessible_states",
    "coaccessible",
    "coaccessible_states",
    "trim",
    "is_trim",
    "supcon",
    "supcon_many",
    "synthesize",
    "SynthesisProblem",
    "SynthesisResult",
    "METHODS",
    "is_controllable",
    "controllability_counterexample",
    "is_nonblocking",
    "blocking_states",
    "is_included",
    "inclusion_counterexample",
    "are_equivalent",
    "minimize",
    "StateEstimate",
    "projection",
    "observer",
    "unobservable_reach",
    "next_estimate",
    "shortest_trace",
    "fault_free_blocking_states",
    "nonconflicting",
    "NonconflictingResult",
    "controllability_witness",
    "NondeterministicAutomaton",
    "as_nondeterministic",
    "require_deterministic",
    "determinize",
    "nd_product",
    "nd_projection",
    "nd_accessible",
    "nd_coaccessible",
    "nd_trim",
    "nd_is_included",
]

_LAZY: dict[str, str] = {
    "NonconflictingResult": ".modular",
    "nonconflicting": ".modular",
    "lift": ".compose",
    "product": ".compose",
    "product_successors": ".compose",
    "ExplorationResult": ".exploration",
    "explore": ".exploration",
    "are_equivalent": ".language",
    "inclusion_counterexample": ".language",
    "is_included": ".language",
    "minimize": ".language",
    "NondeterministicAutomaton": ".nondeterministic",
    "as_nondeterministic": ".nondeterministic",
    "determinize": ".nondeterministic",
    "nd_accessible": ".nondeterministic",
    "nd_coaccessible": ".nondeterministic",
    "nd_is_included": ".nondeterministic",
    "nd_product": ".nondeterministic",
    "nd_projection": ".nondeterministic",
    "nd_trim": ".nondeterministic",
    "require_deterministic": ".nondeterministic",
    "StateEstimate": ".observers",
    "next_estimate": ".observers",
    "observer": ".observers",
    "projection": ".observers",
    "unobservable_reach": ".observers",
    "accessible": ".reach",
    "accessible_states": ".reach",
    "coaccessible": ".reach",
    "coaccessible_states": ".reach",
    "is_trim": ".reach",
    "trim": ".reach",
    "METHODS": ".synthesis",
    "SynthesisProblem": ".synthesis",
    "SynthesisResult": ".synthesis",
    "blocking_states": ".synthesis",
    "controllability_counterexample": ".synthesis",
    "is_controllable": ".synthesis",
    "is_nonblocking": ".synthesis",
    "supcon": ".synthesis",
    "supcon_many": ".synthesis",
    "synthesize": ".synthesis",
    "controllability_witness": ".witness",
    "fault_free_blocking_states": ".witness",
    "shortest_trace": ".witness",
}


__getattr__, __dir__ = lazy_namespace(__name__, _LAZY, __all__)
