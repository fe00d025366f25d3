"""How a redesign is solved: :class:`SolverOptions`, one default each, and the measured
figures those defaults rest on (each written once, here, and quoted by the README).

The options are of two sorts: those fixed when the NLP is built (``build=True`` in the
field's metadata: the Hessian, IPOPT's settings and caps, the response form, compilation)
and those of each solve (starts, seed, failure handling, workers). The NLP
(:class:`~mountopt.optimize.nlp.RedesignNLP`) takes the options whole.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from mountopt.errors import DesignError, check_count, did_you_mean
from mountopt.model.validate import nonnegative
from mountopt.optimize.flags import field_default

__all__ = [
    "DEFAULT_MAX_ITER",
    "DEFAULT_MAX_NODES",
    "DEFAULT_MAX_WALL_TIME_S",
    "HESSIANS",
    "MEASURED_CAP_STARTS",
    "MEASURED_CONVERGED_ITERATIONS",
    "V6_BUILD_TIME_S",
    "SolverOptions",
    "iteration_cap_note",
]

HESSIANS = ("exact", "limited-memory")

#: Iteration cap per start.
DEFAULT_MAX_ITER = 200
#: The largest cap one may ask for: IPOPT counts in a C int (3e9 was "Invalid options"), and
#: a start that has not converged in a million iterations will not.
MAX_ITER_LIMIT = 1_000_000
#: What the cap rests on (benchmark case 12, README): over 20 seeds x 100 seeded V-6 starts
#: per variant, the most iterations a converged start took (clear-band; penalty: 76): one
#: converged clear-band start in those 2,000 needed more than the cap, and no best
#: objective changed.
MEASURED_CONVERGED_ITERATIONS = 310
MEASURED_CAP_STARTS = 2000
#: Wall-time cap per start (s): a backstop for large NLPs, far above any converged start
#: measured (the force NLP: about 0.3 s).
DEFAULT_MAX_WALL_TIME_S = 30.0
#: Nodes a catalogue search evaluates at most (a node without an NLP takes microseconds, one
#: with an NLP milliseconds: minutes at most on the examples).
DEFAULT_MAX_NODES = 20_000
#: The V-6 NLP's build (s), as the README's benchmark measures it (cases 1-4 and 11: 0.19 to
#: 0.39 s on the project's 2-core machine): once per problem structure, then milliseconds
#: per solve.
V6_BUILD_TIME_S = 0.2


def iteration_cap_note() -> str:
    """What the default cap costs, in words (the command line's ``--max-iter`` help)."""
    return (
        f"default {DEFAULT_MAX_ITER}: one converged V-6 start in {MEASURED_CAP_STARTS:,} "
        f"needed more ({MEASURED_CONVERGED_ITERATIONS})"
    )


def _build(default: Any = dataclasses.MISSING, **kw: Any) -> Any:
    """A field fixed when the NLP is built."""
    return field(default=default, metadata={"build": True}, **kw)


@dataclass(frozen=True)
class SolverOptions:
    """How to solve: multistart, failure handling, IPOPT settings (one default each).

    Parameters
    ----------
    starts, seed
        Multistart: the original design first, then ``starts - 1`` seeded random starts.
    raise_on_failure : bool
        Raise :class:`~mountopt.errors.SolverError` (with ``.result``) if the best start's
        status is ``failed`` or ``check_failed``.
    find_best_penalty : bool
        A variant with a fallback (clear-band), when no start is feasible: also minimise
        the band penalty within the bounds, so the result reports the best ``F`` reachable.
    hessian : {"exact", "limited-memory"}
    ipopt_options : mapping
        Overrides of IPOPT's settings (``ipopt.`` prefix as in CasADi).
    verbose : bool
        Show IPOPT's banner and iteration log.
    response_form : {"auto", "modal", "lifted", "symbolic"}
        The forced response in the NLP (:mod:`mountopt.optimize.response_block`): "modal",
        explicit in the lifted eigenpairs, exact with proportional damping only; "lifted"
        variables with the block equations as constraints; a "symbolic" 12x12 solve.
        "auto" (default): modal where it is exact and the measure is the RSS, else lifted
        (:func:`~mountopt.optimize.response_block.resolve_form`; see the benchmark).
    jobs : int
        Worker processes for the starts (1: in this process). Each start's answer does not
        depend on where it ran.
    max_iter, max_wall_time_s
        Caps per start (IPOPT's iterations and seconds): a start stopped by them is
        ``iteration_limit`` in the start table, never dropped silently. Chosen from
        measurements (:data:`MEASURED_CONVERGED_ITERATIONS`, the README's benchmark).
    compile : bool or None
        ``True``: build the NLP's functions as C with the system compiler, cached on disk
        (:mod:`mountopt.optimize.compiled`; uncompiled, with a warning, where that fails).
        ``None`` (default): use such a cached build where one exists. ``False``: never.
    gap : float
        A catalogue search (:mod:`mountopt.optimize.branch_bound`) stops once its best
        design is within this fraction of its lower bound (default 0: proven optimal).
    max_nodes : int
        A catalogue search stops after this many nodes (its gap then says how far it got).

    The options fixed when the NLP is built are :meth:`build_option_names`.
    """

    starts: int = 1
    seed: int | None = 0
    raise_on_failure: bool = True
    find_best_penalty: bool = True
    hessian: str = _build("exact")
    ipopt_options: Mapping[str, Any] = _build(default_factory=dict)
    verbose: bool = _build(False)
    response_form: str = _build("auto")
    jobs: int = 1
    max_iter: int = _build(DEFAULT_MAX_ITER)
    max_wall_time_s: float = _build(DEFAULT_MAX_WALL_TIME_S)
    compile: bool | None = _build(None)
    gap: float = 0.0
    max_nodes: int = DEFAULT_MAX_NODES

    def __post_init__(self) -> None:
        if self.hessian not in HESSIANS:
            raise DesignError(f"hessian must be 'exact' or 'limited-memory', got {self.hessian!r}")
        if not isinstance(self.ipopt_options, Mapping):
            raise DesignError(f"ipopt_options: expected a mapping, got {self.ipopt_options!r}")
        object.__setattr__(self, "ipopt_options", dict(self.ipopt_options))
        from mountopt.optimize.response_block import AUTO_FORM, FORMS

        if self.response_form not in (AUTO_FORM, *FORMS):
            raise DesignError(
                f"unknown response form {self.response_form!r}"
                + did_you_mean(self.response_form, (AUTO_FORM, *FORMS))
            )
        check_count("jobs", self.jobs)
        check_count("max_iter", self.max_iter, MAX_ITER_LIMIT, "IPOPT counts in a C int")
        nonnegative("max_wall_time_s", self.max_wall_time_s, positive=True)
        nonnegative("gap", self.gap)
        check_count("max_nodes", self.max_nodes)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def option_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def build_option_names(cls) -> tuple[str, ...]:
        """The options fixed when the NLP is built (a solve cannot change them)."""
        return tuple(f.name for f in dataclasses.fields(cls) if f.metadata.get("build"))

    @classmethod
    def default(cls, name: str) -> Any:
        """The default of one option (the command line's help reads it here)."""
        return field_default(cls, name)

    def replace(self, **changes: Any) -> SolverOptions:
        return dataclasses.replace(self, **changes)
