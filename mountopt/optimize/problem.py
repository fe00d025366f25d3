"""What a redesign solves: one option set, one default each, validated in one place.

:class:`RedesignProblem` holds the start design, the variant, the band, the design space
(groups, mounts, scales, bounds, fixed coordinates), the weights, dead band, margin, size
limit and the criteria. It is immutable, serialises to and from JSON (sweep workers, sweep
metadata and ``pick`` use that one form; the system travels as problem-file text, the
criteria as import path plus JSON parameters), and splits itself into

* the *structure* (what the NLP build depends on: :meth:`RedesignProblem.structure_key`) and
* the *data* (NLP parameter values and variable bounds, set per solve).

Adding an option is one field here (with its check in ``__post_init__``) plus its CLI flag;
an option of one variant only is an entry of that variant's ``option_defaults`` (held in
``variant_options``, see :mod:`mountopt.optimize.variants`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from mountopt.errors import (
    ArgumentTypeError,
    DesignError,
    Keyword,
    PlausibilityWarning,
    did_you_mean,
)
from mountopt.model.catalogue import Catalogue
from mountopt.model.curves import DEFAULT_FORM
from mountopt.model.design import DEFAULT_VARY, DesignSpace, names_tuple
from mountopt.model.system import MountSystem
from mountopt.model.validate import check_band, nonnegative
from mountopt.optimize.criterion import Criterion, SizeLimit, as_criteria, criterion_from_spec
from mountopt.optimize.flags import field_default
from mountopt.optimize.parameters import (
    DEADBAND,
    F_HI,
    F_LO,
    MARGIN,
    SIZE_LIMIT,
    WEIGHT_A,
    WEIGHT_B,
    ParameterValues,
)
from mountopt.optimize.variants import VARIANTS, Variant

if TYPE_CHECKING:
    from mountopt.optimize.catalogue import CatalogueLayout

__all__ = [
    "DEFAULT_WEIGHTS",
    "OBJECTIVES",
    "RESPONSE_OPTIONS",
    "RedesignProblem",
    "band_needed",
    "warn_ignored",
]

OBJECTIVES = ("sum_squares", "size_penalty")
#: The options of the forced response (read only where the system has excitations).
RESPONSE_OPTIONS = (
    "rpm",
    "frequency_hz",
    "range_margin",
    "excitation",
    "grid_points",
    "measure",
    "statistic",
    "measure_point",
)
#: The paper's weights a and b (see :data:`mountopt.optimize.parameters.WEIGHT_B`).
DEFAULT_WEIGHTS = (float(WEIGHT_A.default), float(WEIGHT_B.default))


def _choice(name: str, value: Any, choices: Sequence[str]) -> str:
    if not isinstance(value, str) or value not in choices:
        hint: tuple[object, ...] = (did_you_mean(str(value), choices),)
        if name == "objective" and value == "price":  # the spelling, the API's variant
            cheapest = Keyword("variant", "'price'"), " (with ", Keyword("catalogue", "..."), ")"
            hint = ("; the cheapest catalogue parts are ", *cheapest)
        raise DesignError("unknown ", Keyword(name), f" {value!r}", *hint)
    return value


def band_needed(who: object) -> DesignError:
    """The error of a variant, criterion or sweep (``who``: text or a :class:`Keyword`)
    that needs a band and has none: how to give one."""
    return DesignError(who, " needs a band in Hz: ", Keyword("band", "(lo, hi)"))


def _catalogue(value: Any) -> Catalogue | None:
    """``catalogue=``: a Catalogue, a file or shipped catalogue's name, or its JSON data."""
    if value is None or isinstance(value, Catalogue):
        return value
    if isinstance(value, str | os.PathLike):
        from mountopt.io.catalogue import read_catalogue

        return read_catalogue(value)
    if isinstance(value, Mapping):
        return Catalogue.from_dict(value)
    raise ArgumentTypeError(
        f"catalogue: expected a Catalogue (mountopt.io.catalogue.read_catalogue) or a file, "
        f"got {type(value).__name__}"
    )


@dataclass(frozen=True, eq=False)
class RedesignProblem:
    """A redesign: what is changed, what is minimised, what must hold.

    Parameters
    ----------
    system : MountSystem
        The start design.
    band : (lo, hi), optional
        Undesirable band in Hz (needed by ``penalty`` and ``clear-band``).
    variant : str
        A registered variant (:data:`mountopt.optimize.variants.VARIANTS`); built in:
        ``penalty``: minimise the paper's ``P = a F + b S``. ``clear-band``: the smallest
        change (``objective``) with every frequency outside ``[lo - margin, hi + margin]``.
        ``force``: minimise the transmitted force over the operating range (``measure``,
        ``statistic``), with ``max_size`` as the limit on the change; a band, if given, must
        be cleared as well.
    vary, mounts, scales, bounds, fix, link_rates
        The design space (:class:`~mountopt.model.design.DesignSpace`); ``vary`` defaults to
        :data:`~mountopt.model.design.DEFAULT_VARY`, and with a catalogue to none (the parts
        alone: ``vary`` names the groups that stay continuous).
    weights : (a, b)
        Penalty weights, default :data:`DEFAULT_WEIGHTS`.
    deadband : float
        Dead band ``A`` of the size-of-change penalty ``S`` (normalised units).
    margin : float
        clear-band (and robust clearance): Hz kept clear on both sides of the band.
    objective : {"sum_squares", "size_penalty"}
        clear-band's measure of change: ``sum E^2`` or the dead-banded ``S``.
    max_size : float, optional
        Upper limit on ``S`` (adds :class:`~mountopt.optimize.criterion.SizeLimit`).
    constraints : sequence of Criterion
        Further design criteria (:mod:`mountopt.criteria`, or your own).
    rpm, frequency_hz : (lo, hi), optional
        Operating range of the forced response (default the problem file's ``[operating]``).
    grid_points : int
        Points of the NLP's operating grid (checked on a grid ten times finer, refined
        where the fine grid finds more).
    excitation : str, optional
        One of the problem's excitations by name (default all, acting together).
    measure : str
        ``rss`` (all mount forces, root-sum-square, default), ``resultant`` (the support's
        resultant force), ``acceleration`` (of ``measure_point``, default the C.G.) or
        ``mount:NAME`` (one mount's force).
    statistic : {"peak", "mean_square"}
        Minimise the peak over the range (an epigraph over the grid) or the mean square.
    range_margin : float
        A speed tolerance: the operating range widened by this much at both ends (rpm, or
        Hz on a frequency axis), so that a force redesign cannot leave its peak on an end of
        the range with a resonance just past it (default 0).
    nlp_grid : sequence, optional
        The NLP's own operating points (``grid_points`` of them), set by the grid refinement;
        default a linear grid over the range.
    variant_options : mapping
        Options of the variant's own (its ``option_defaults``; the built-in variants have
        none: their options are the fields above).
    catalogue : Catalogue or path, optional
        Choose each mount's part from these (:mod:`mountopt.optimize.catalogue`): every
        mount whose three rates are free takes one part, the rates its part's; solved by a
        branch and bound (:mod:`mountopt.optimize.branch_bound`). ``variant="price"`` finds
        the cheapest parts.
    same : sequence of str
        With a catalogue: mounts that share a part, ``["1=2", "3=4"]``.
    allowed_parts : sequence of sequences of int, optional
        With a catalogue: the parts (catalogue indices) each group may take, the groups as
        :attr:`catalogue_layout` orders them (a branch and bound's node; data, not
        structure); default every part within the mounts' bounds.
    operating_point : str, optional
        With force-deflection curves: the load case whose equilibrium the modes are taken at
        (lifted into the NLP with the tangent rates there; default the weight, ``gravity``).
    curve_form : {"pchip", "smooth"}
        The curves in the NLP: the PCHIP itself (C1, the default) or its C3 smoothing
        (:mod:`mountopt.model.curves`, where the choice is measured).

    Examples
    --------
    >>> from mountopt import load_problem
    >>> p = RedesignProblem(load_problem("v6_diesel"), (9.0, 13.5), variant="clear-band")
    >>> p.space.size, [c.name for c in p.criteria]
    (28, ['band_clearance'])
    >>> RedesignProblem.from_json(p.to_json()).structure_key() == p.structure_key()
    True
    """

    system: MountSystem
    band: tuple[float, float] | None = None
    variant: str = "penalty"
    vary: tuple[str, ...] | None = None
    mounts: tuple[str, ...] | None = None
    scales: Mapping[str, float] = field(default_factory=dict)
    bounds: Mapping[str, float] = field(default_factory=dict)
    fix: tuple[str, ...] = ()
    link_rates: tuple[str, ...] = ()
    weights: tuple[float, float] = DEFAULT_WEIGHTS
    deadband: float = 0.0
    margin: float = 0.0
    objective: str = "sum_squares"
    max_size: float | None = None
    constraints: tuple[Criterion, ...] = ()
    rpm: tuple[float, float] | None = None
    frequency_hz: tuple[float, float] | None = None
    grid_points: int = 21
    excitation: str | None = None
    measure: str = "rss"
    measure_point: tuple[float, float, float] | None = None
    statistic: str = "peak"
    range_margin: float = 0.0
    nlp_grid: tuple[float, ...] | None = None
    variant_options: Mapping[str, Any] = field(default_factory=dict)
    catalogue: Catalogue | None = None
    same: tuple[str, ...] = ()
    allowed_parts: tuple[tuple[int, ...], ...] | None = None
    operating_point: str | None = None
    curve_form: str = DEFAULT_FORM
    space: DesignSpace = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.system, MountSystem):
            raise ArgumentTypeError(
                f"expected a MountSystem (e.g. mountopt.load_problem(...)), "
                f"got {type(self.system).__name__}"
            )
        set_ = object.__setattr__
        if not isinstance(self.variant, str):
            raise DesignError(f"variant: expected a name, got {self.variant!r}")
        variant = VARIANTS[self.variant]
        set_(self, "objective", _choice("objective", self.objective, OBJECTIVES))
        if self.band is not None:
            set_(self, "band", check_band(self.band))
        try:
            a, b = self.weights
        except (TypeError, ValueError):
            raise DesignError(f"weights must be two numbers A B, got {self.weights!r}") from None
        set_(self, "weights", (nonnegative("weight a", a), nonnegative("weight b", b)))
        for name in ("deadband", "margin", "range_margin"):
            set_(self, name, nonnegative(Keyword(name), getattr(self, name)))
        if self.max_size is not None:
            set_(self, "max_size", nonnegative(Keyword("max_size"), self.max_size))
        set_(self, "constraints", as_criteria(self.constraints))
        for name in ("rpm", "frequency_hz"):
            if getattr(self, name) is not None:
                set_(self, name, check_band(getattr(self, name), f"{name} range"))
        if self.rpm is not None and self.frequency_hz is not None:
            raise DesignError("give an rpm range or a frequency range, not both")
        if self.measure_point is not None:
            set_(self, "measure_point", tuple(float(v) for v in self.measure_point))
        if self.nlp_grid is not None:
            set_(self, "nlp_grid", tuple(float(v) for v in self.nlp_grid))
        if not isinstance(self.variant_options, Mapping):
            raise DesignError(f"variant_options: expected a mapping, got {self.variant_options!r}")
        set_(self, "variant_options", variant.check_options(self.variant_options))
        if self.uses_response:
            self.response_settings()  # validates measure, statistic, grid and excitations
        self._refuse_tables_in_modes()
        set_(self, "catalogue", _catalogue(self.catalogue))
        set_(self, "same", names_tuple(self.same, "same"))
        if self.catalogue is None and (self.same or self.allowed_parts is not None):
            what = "same" if self.same else "allowed_parts"
            raise DesignError(
                Keyword(what), " chooses among catalogue parts: give ", Keyword("catalogue", "...")
            )
        self._check_operating_point()
        set_(self, "vary", self._groups())
        set_(self, "mounts", None if self.mounts is None else names_tuple(self.mounts, "mounts"))
        set_(self, "fix", names_tuple(self.fix, "fix"))
        set_(self, "link_rates", names_tuple(self.link_rates, "link_rates"))
        for name in ("scales", "bounds"):
            value = getattr(self, name)
            if value is not None and not isinstance(value, Mapping):
                raise DesignError(f"{name}: expected a mapping GROUP -> number, got {value!r}")
            set_(self, name, dict(value or {}))
        space = DesignSpace(
            self.system,
            self.vary,
            self.mounts,
            self.scales,
            self.bounds,
            self.fix,
            self.link_rates,
        )
        set_(self, "space", space)
        set_(self, "vary", space.vary)
        if self.catalogue is not None:
            self._refuse_own_solve(variant)
            layout = self.catalogue_layout  # validates same, the mounts and their parts
            set_(self, "allowed_parts", layout.node(self.allowed_parts))
            self._refuse_other_loss_factors(layout)
        variant.check(self)  # first: its own refusal (a part without a price) says the cause
        if self.catalogue is not None and self.catalogue_layout.nonlinear:
            self._check_curve_search(self.catalogue_layout, variant)

    @staticmethod
    def _refuse_own_solve(variant: Any) -> None:
        """A variant with a solve of its own (reliability: its correction loop and its
        Monte Carlo verification) is not what a catalogue search runs at each node."""
        from mountopt.optimize.variants.base import Variant

        if type(variant).solve is not Variant.solve:
            raise DesignError(
                f"the {variant.name} variant solves in its own way, which a catalogue search "
                "does not run per node: choose the parts with another variant (",
                Keyword("variant", "'price'"), " or ", Keyword("variant", "'clear-band'"),
                ") and run ", Keyword("variant", repr(variant.name)), " on the written design",
            )  # fmt: skip

    def _check_curve_search(self, layout: CatalogueLayout, variant: Any) -> None:
        """With force-deflection curves (a part's or a mount's) a search proves its answer
        only with the geometry fixed and an objective bounded without physics
        (:mod:`mountopt.optimize.curve_parts`); anything else is refused, saying why."""
        from mountopt.optimize.box import DesignBox

        why = "a mount's" if self.system.has_curves else "a part's"
        if not layout.fixed_geometry:
            free = sorted({p.group for p in self.space.parameters if p.group != "rates"})
            raise DesignError(
                f"catalogue parts with force-deflection curves ({why}) and a continuous "
                f"{', '.join(free)} together: each part moves the equilibrium, so no bound "
                "proves a node infeasible and each of the "
                f"{math.prod(len(c) for c in layout.candidates):,} combinations would need "
                "its own NLP over the geometry with that part's curves; fix the geometry "
                "(no --vary) to choose the parts, then vary the geometry on the written design"
            )
        price = np.zeros(1) if self.catalogue is not None and self.catalogue.has_prices else None
        box = DesignBox(self.space.lower, self.space.upper, price=price)
        if variant.objective_bound(self, box) is None:
            raise DesignError(
                f"the {variant.name} variant's objective has no bound without physics, and "
                f"with force-deflection curves ({why}) no physics bounds a node: choose the "
                "parts by price or size of change (", Keyword("variant", "'price'"), " or ",
                Keyword("variant", "'clear-band'"), "), then run ",
                Keyword("variant", repr(variant.name)), " on the written design",
            )  # fmt: skip

    def _groups(self) -> tuple[str, ...]:
        """``vary`` with its default; with a catalogue, the rates (the parts') and the
        groups that stay continuous."""
        if self.vary is None:
            return DEFAULT_VARY if self.catalogue is None else ("rates",)
        vary = names_tuple(self.vary, "vary")
        if self.catalogue is None:
            return vary
        if "stiffness" in vary:
            raise DesignError(
                "vary stiffness: with a catalogue the rates are the parts'; vary names the "
                "groups that stay continuous (position, orientation)"
            )
        return ("rates", *(g for g in vary if g != "rates"))

    def _refuse_other_loss_factors(self, layout: CatalogueLayout) -> None:
        """The forced response reads the problem's loss factors; a part with another one
        would change it at a leaf (not a relaxation the NLP can follow): refused there."""
        if not self.uses_response:
            return
        for group, parts in zip(layout.groups, layout.candidates, strict=True):
            for m in group:
                mount = self.system.mounts[m]
                for i in parts:
                    eta = self.catalogue.parts[i].loss_factor
                    if eta is not None and not np.allclose(eta, mount.loss_factor):
                        raise DesignError(
                            f"part {self.catalogue.parts[i].name} has loss factor "
                            f"{eta[0]:g}, mount {mount.name} {mount.loss_factor[0]:g}: a forced "
                            "response with catalogue parts takes the mounts' loss factors, so "
                            "the parts' must be the same (or leave loss_factor out)"
                        )

    @cached_property
    def catalogue_layout(self) -> CatalogueLayout | None:
        """The catalogue on the design space (:class:`~mountopt.optimize.catalogue.
        CatalogueLayout`: the mounts that take a part, the groups, their candidates)."""
        if self.catalogue is None:
            return None
        from mountopt.optimize.catalogue import CatalogueLayout

        return CatalogueLayout.of(self)

    @property
    def lower(self) -> np.ndarray:
        """Lower bounds of the normalised changes: the design space's, and with a catalogue
        the interval hull of the parts each mount may take (:attr:`allowed_parts`)."""
        return self._node_bounds()[0]

    @property
    def upper(self) -> np.ndarray:
        """Upper bounds of the normalised changes (see :attr:`lower`)."""
        return self._node_bounds()[1]

    def _node_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        layout = self.catalogue_layout
        if layout is None:
            return self.space.lower, self.space.upper
        return layout.bounds(self.allowed_parts)

    def _refuse_tables_in_modes(self) -> None:
        """Frequency tables and an eigenproblem in the NLP: a one-line error (see below)."""
        tabled = [m.name for m in self.system.mounts if m.dynamic is not None]
        if not tabled:
            return
        on_modes = [c.name for c in self.criteria if c.reads_modes]
        if self.variant_impl.reads_modes or on_modes:
            what: list[object] = [f"the {self.variant} variant"]
            if on_modes:
                what = [p for n in on_modes for p in (", ", Keyword(n, criterion=True))][1:]
            raise DesignError(
                f"mount {tabled[0]} has a frequency table (dynamic): its modes take the table "
                "at each mode's own frequency, which ", *what, " (one stiffness matrix in the "
                "NLP) cannot follow; ", Keyword("variant", "'force'"), " with ",
                Keyword("max_size", "..."), " redesigns it on its forced response, or drop the "
                "table to redesign on the static rates",
            )  # fmt: skip

    def _check_operating_point(self) -> None:
        """The operating point's case exists; what the NLP cannot take at an operating point
        is refused in one line (the analysis takes it all)."""
        from mountopt.analysis.operating_point import check_case
        from mountopt.model.curves import CURVE_FORMS

        set_ = object.__setattr__
        set_(self, "curve_form", _choice("curve_form", self.curve_form, CURVE_FORMS))
        if self.operating_point is not None:
            if not isinstance(self.operating_point, str):
                raise DesignError(
                    f"operating_point: expected a load case name, got {self.operating_point!r}"
                )
            check_case(self.system, self.operating_point)
        curve_parts = self.catalogue is not None and self.catalogue.has_curves
        if not (self.system.has_curves or curve_parts):
            return
        from mountopt.model.nonlinear import check_supported

        if self.system.has_curves:
            check_supported(self.system)
        if self.uses_response:
            raise DesignError(
                "the forced response in the redesign NLP takes no force-deflection curves yet "
                "(mountopt response analyses them at an operating point): redesign these "
                "mounts on their modes, travel and statics"
            )
        corners = [c.name for c in self.constraints if getattr(c, "varies_rates", False)]
        if corners:
            raise DesignError(
                Keyword(corners[0], criterion=True),
                ": its rate corners would move the operating point of the "
                "force-deflection curves, which this criterion does not follow; check the "
                "robustness with mountopt analyze's Monte Carlo instead",
            )
        from mountopt.optimize.sigma_clearance import SigmaClearance

        # the criteria without the catalogue's (whose layout needs the design space)
        criteria = (*self.variant_impl.implied_criteria(self), *self.constraints)
        if any(isinstance(c, SigmaClearance) for c in criteria):
            raise DesignError(
                Keyword(SigmaClearance.name, criterion=True),
                ": its first-order spreads and the verifying Monte Carlo take "
                "the rates at the curves' origin, not the tangent rates at the operating point; "
                "redesign with clear-band and check the probability with mountopt analyze "
                "--tolerance ... --band (at the operating point)",
            )

    # --- derived -----------------------------------------------------------------------
    @property
    def variant_impl(self) -> Variant:
        """The registered :class:`~mountopt.optimize.variants.Variant` named ``variant``."""
        return VARIANTS[self.variant]

    @classmethod
    def default(cls, name: str) -> Any:
        """The default of one option (the command line's defaults and help read it here)."""
        return field_default(cls, name)

    @property
    def criteria(self) -> tuple[Criterion, ...]:
        """Every criterion of the NLP: the variant's, the size limit's and the catalogue
        parts' rated loads, then the user's."""
        implied = list(self.variant_impl.implied_criteria(self))
        if self.max_size is not None:
            implied.append(SizeLimit())
        layout = self.catalogue_layout
        if layout is not None and layout.has_load_limits():
            from mountopt.optimize.catalogue import PartLoadLimit

            implied.append(PartLoadLimit(layout.mounts))
        return (*implied, *self.constraints)

    @property
    def needs_deadband(self) -> bool:
        """Whether the NLP must carry the dead band of ``S`` (slack variables)."""
        return self.deadband > 0 or self.objective == "size_penalty"

    @property
    def uses_band(self) -> bool:
        return self.variant_impl.requires_band or any(c.requires_band for c in self.criteria)

    @property
    def uses_response(self) -> bool:
        """Whether the NLP carries the forced response (the force variant, or a criterion)."""
        return self.variant_impl.uses_response or any(c.uses_response for c in self.constraints)

    def response_settings(self) -> Any:
        """The forced-response grid and measure of this problem (see ``measure`` etc.)."""
        from mountopt.analysis.response import chosen_excitations, operating_axis
        from mountopt.optimize.response_block import ResponseSettings

        chosen_excitations(self.system, self.excitation)
        axis, rng = operating_axis(self.system, self.rpm, self.frequency_hz)
        if self.range_margin:
            rng = (max(rng[0] - self.range_margin, 0.0), rng[1] + self.range_margin)
        measure, _, mount = self.measure.partition(":")
        return ResponseSettings(
            axis=axis,
            range=rng,
            points=self.grid_points,
            excitation=self.excitation,
            measure=measure,
            mount=mount or None,
            point=self.measure_point,
            statistic=self.statistic,
            grid=self.nlp_grid,
        )

    def ignored_options(self, given: Iterable[str], names: Any = None) -> list[str]:
        """One line for each option in ``given`` this problem does not read (it would
        change nothing): the forced response's without excitations, ``measure_point``
        without the acceleration measure, ``link_rates`` without the rates group,
        ``objective`` with a variant that minimises something else. ``names`` spells the
        options (:class:`~mountopt.optimize.summary.Names`; default the API's).

        Examples
        --------
        >>> from mountopt import load_problem
        >>> p = RedesignProblem(load_problem("v6_diesel"), (9.0, 13.5), objective="size_penalty")
        >>> [line[:41] for line in p.ignored_options(["objective", "band"])]
        ['objective is ignored: the penalty variant']
        """
        from mountopt.optimize.summary import API_NAMES

        spell = (names or API_NAMES).option
        lines = []
        for name in (n for n in self.option_names() if n in set(given)):
            why = self._why_ignored(name, names or API_NAMES)
            if why:
                lines.append(f"{spell(name)} is ignored: {why}")
        return lines

    def _why_ignored(self, name: str, names: Any) -> str:
        if name in RESPONSE_OPTIONS and not self.system.excitations:
            return f"{self.system.name} has no [[excitations]] (a forced response needs them)"
        measure = self.measure.partition(":")[0]
        if name == "measure_point" and measure != "acceleration":
            return (
                f"it is the point of the acceleration measure; the measure is {self.measure} "
                f"({names.option('measure')} acceleration reads it)"
            )
        if name == "link_rates" and "rates" not in self.space.vary:
            vary = names.option("vary")
            return f"it ties axes of the rates group, which is not varied ({vary} rates)"
        if name == "objective" and not self.variant_impl.uses_objective:
            return (
                f"the {self.variant} variant minimises its own objective "
                f"({self.variant_impl.help}), not a measure of change (that is clear-band's)"
            )
        return ""

    def require_band(self) -> tuple[float, float]:
        """The band; without one, an error naming what needs it (the variant or a criterion)
        and how to give it."""
        if self.band is None:
            named = [c.name for c in self.criteria if c.requires_band]
            if self.variant_impl.requires_band or not named:
                raise band_needed(f"the {self.variant} variant")
            raise band_needed(Keyword(named[0], criterion=True))
        return self.band

    @classmethod
    def of(cls, system: MountSystem | RedesignProblem, **options: Any) -> RedesignProblem:
        """A problem from a system and options, or a problem with some options changed."""
        if isinstance(system, RedesignProblem):
            return system.replace(**options) if options else system
        return cls(system, **options)

    def replace(self, **changes: Any) -> RedesignProblem:
        """A copy with some options changed, validated again."""
        unknown = set(changes) - set(self.option_names())
        if unknown:
            k = sorted(unknown)[0]
            raise DesignError(
                f"unknown redesign option {k!r}" + did_you_mean(k, self.option_names())
            )
        return dataclasses.replace(self, **changes)

    @classmethod
    def option_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls) if f.init and f.name != "system")

    def parameter_values(self) -> ParameterValues:
        """The data of this problem as NLP parameter values."""
        lo, hi = self.band if self.band is not None else (F_LO.default, F_HI.default)
        values = {
            F_LO: lo,
            F_HI: hi,
            WEIGHT_A: self.weights[0],
            WEIGHT_B: self.weights[1],
            DEADBAND: self.deadband,
            MARGIN: self.margin,
        }
        if self.max_size is not None:
            values[SIZE_LIMIT] = self.max_size
        layout = self.catalogue_layout
        if layout is not None and layout.has_load_limits():
            from mountopt.optimize.catalogue import load_handle

            values[load_handle(len(self.system.mounts))] = layout.load_limits(self.allowed_parts)
        values.update(self.variant_impl.parameter_values(self))
        return ParameterValues(values)

    # --- serialisation -----------------------------------------------------------------
    def to_dict(self, *, with_system: bool = True) -> dict[str, Any]:
        """Plain JSON data; ``with_system=False`` leaves out the problem-file text."""
        out: dict[str, Any] = {}
        if with_system:
            from mountopt.io.problem_file import dumps_problem

            out["system"] = dumps_problem(self.system)
        out["system_name"] = self.system.name
        for name in self.option_names():
            value = getattr(self, name)
            if name == "variant_options":
                if not value:  # (the data of every problem before variants had options)
                    continue
                value = dict(value)
                module = type(self.variant_impl).__module__
                if not module.startswith("mountopt."):  # a worker imports it from here
                    out["variant_module"] = module
            elif name == "constraints":
                value = [c.to_spec() for c in value]
            elif name == "catalogue":
                value = None if value is None else value.to_dict()
            elif name == "allowed_parts":
                value = None if value is None else [list(v) for v in value]
            elif isinstance(value, tuple):
                value = list(value)
            elif isinstance(value, Mapping):
                value = dict(value)
            out[name] = value
        return out

    @classmethod
    def from_dict(
        cls, data: Mapping[str, Any], system: MountSystem | None = None
    ) -> RedesignProblem:
        data = dict(data)
        if data.get("variant_module") and data.get("variant") not in VARIANTS:
            import importlib

            from mountopt.optimize.trust import check_trusted

            module = data["variant_module"]
            check_trusted(module, f"cannot load variant {data.get('variant')!r}")  # data
            try:  # a variant of the user's registers itself on import, as a criterion's class
                importlib.import_module(str(module))
            except ImportError as exc:
                raise DesignError(
                    f"cannot load variant {data.get('variant')!r} from "
                    f"{data['variant_module']!r}: {exc}"
                ) from None
        if system is None:
            from mountopt.io.problem_file import loads_problem

            if "system" not in data:
                raise DesignError("redesign problem data without its system")
            with warnings.catch_warnings():  # the user saw them when the file was loaded
                warnings.simplefilter("ignore", PlausibilityWarning)
                system = loads_problem(data["system"], f"<problem {data.get('system_name', '?')}>")
        kwargs = {k: data[k] for k in cls.option_names() if k in data}
        for k in ("band", "rpm", "frequency_hz", "measure_point", "nlp_grid"):
            if kwargs.get(k) is not None:
                kwargs[k] = tuple(kwargs[k])
        kwargs["constraints"] = tuple(criterion_from_spec(c) for c in kwargs.get("constraints", ()))
        if kwargs.get("catalogue") is not None:
            kwargs["catalogue"] = Catalogue.from_dict(kwargs["catalogue"])
        if kwargs.get("allowed_parts") is not None:
            kwargs["allowed_parts"] = tuple(tuple(v) for v in kwargs["allowed_parts"])
        for k in ("same",):
            if k in kwargs:
                kwargs[k] = tuple(kwargs[k])
        for k in ("weights",):
            if k in kwargs:
                kwargs[k] = tuple(kwargs[k])
        return cls(system, **kwargs)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True, allow_nan=False)

    @classmethod
    def from_json(cls, text: str) -> RedesignProblem:
        return cls.from_dict(json.loads(text))

    def structure(self) -> dict[str, Any]:
        """What the NLP build depends on (not the band, weights, margin, limits, bounds).

        Computed once per problem (it is frozen; the system's text is most of the cost, and
        every start of a multistart asks whether its build serves it): a fresh dict each
        call, for callers that pop from it."""
        cached = self.__dict__.get("_structure")
        if cached is None:
            cached = self._structure_of()
            object.__setattr__(self, "_structure", cached)
        return dict(cached)

    def _structure_of(self) -> dict[str, Any]:
        d = self.to_dict()
        for k in (
            "band",
            "bounds",
            "weights",
            "deadband",
            "margin",
            "max_size",
            "rpm",
            "frequency_hz",
            "range_margin",
            "nlp_grid",
            "allowed_parts",  # a node of a catalogue search: the rates' bounds, and data
        ):
            d.pop(k)
        d.pop("system_name")
        d.pop("variant_module", None)
        for k in self.variant_impl.data_options:
            d.get("variant_options", {}).pop(k, None)
        d["needs_deadband"] = self.needs_deadband
        d["size_limit"] = self.max_size is not None
        # a band a variant does not need changes the NLP (it implies its clearance)
        d["has_band"] = self.band is not None and not self.variant_impl.requires_band
        d["response_axis"] = self.response_settings().axis if self.uses_response else None
        return d

    def structure_key(self) -> str:
        """SHA-256 of :meth:`structure`: problems with equal keys share one NLP build."""
        text = json.dumps(self.structure(), sort_keys=True, allow_nan=False)
        return hashlib.sha256(text.encode()).hexdigest()

    def describe(self) -> str:
        """One line: variant, band, groups, mounts and parameter count."""
        band = "" if self.band is None else f", band {self.band[0]:g}-{self.band[1]:g} Hz"
        names = list(self.space.mounts)
        if len(names) > 12:  # a long list says nothing a count does not
            count = (
                f"all {len(names)}" if len(names) == len(self.space.system.mounts) else len(names)
            )
            shown = f"{', '.join(names[:3])}, ..., {names[-1]} ({count})"
        else:
            shown = ", ".join(names)
        parts = ""
        if self.catalogue is not None:
            parts = f"; parts from {self.catalogue.name} ({len(self.catalogue)} parts)"
        return (
            f"{self.variant}{band}; vary {', '.join(self.space.vary)}; "
            f"mounts {shown}; {self.space.size} parameters{parts}"
        )


def warn_ignored(problem: RedesignProblem, given: Mapping[str, Any], names: Any = None) -> None:
    """An :class:`~mountopt.errors.IgnoredOptionWarning` for each option given (not ``None``,
    not empty) that ``problem`` does not read (:meth:`RedesignProblem.ignored_options`)."""
    from mountopt.errors import IgnoredOptionWarning

    named = [k for k, v in given.items() if v is not None and not (_empty(v))]
    for line in problem.ignored_options(named, names):
        warnings.warn(line, IgnoredOptionWarning, stacklevel=3)


def _empty(value: Any) -> bool:
    return isinstance(value, (tuple, list, dict, Mapping)) and len(value) == 0
