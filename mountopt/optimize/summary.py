"""What a redesign says: its facts, computed once and carried by the result, and their words.

The solver records *facts* (:class:`SolveFacts`: how many starts converged or hit the cap,
the nearest frequency to the band and its gap, the fallback's band penalty, ...) and the
result adds, on first use, the facts of a design review (:class:`Summary`: the static sag
before and after, a Monte Carlo of a fragile clearance). ``result.to_dict()`` (and so
``--json``), the printed summary and the HTML report all read these same facts; the words
are made here, in one place, from the facts.

Words that name an option are spelled by the front end: the library says ``margin`` and
``constraints=[RobustClearance(0.1)]``, the command line ``--margin`` and
``--robust-stiffness 10`` (a :class:`Names`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from mountopt.optimize import status as st

if TYPE_CHECKING:
    from mountopt.optimize.problem import RedesignProblem
    from mountopt.optimize.result import OptimizationResult

__all__ = [
    "API_NAMES",
    "FRAGILE_SHIFT",
    "FRAGILE_TOLERANCE",
    "FRAGILITY_SAMPLES",
    "Clearance",
    "Fallback",
    "Fragility",
    "Names",
    "Nearness",
    "SolveFacts",
    "StartCounts",
    "StaticSag",
    "Summary",
    "catalogue_lines",
    "catalogue_text",
    "clearance",
    "clearance_line",
    "fragile_clearance",
    "fragility_line",
    "measure_line",
    "message",
    "nearest_to_band",
    "nearness_text",
    "range_end_line",
    "review_lines",
    "sag_line",
    "summarize",
]

#: The stiffness tolerance a clearance is judged against (+-10 %, a rubber mount's usual).
FRAGILE_TOLERANCE = 0.10
#: Frequencies are monotone in every rate, so +-10 % on every rate moves each frequency by at
#: most sqrt(1.1) - 1 = 4.9 %: a frequency closer to the band than that is fragile.
FRAGILE_SHIFT = math.sqrt(1 + FRAGILE_TOLERANCE) - 1
#: Samples (uniform, seed 0) of the Monte Carlo a fragile clearance gets in its summary:
#: a standard error of at most 1.1 % on the probability.
FRAGILITY_SAMPLES = 2000


# --- facts ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class StartCounts:
    """The multistart: starts, how many converged, how many the caps stopped, the caps."""

    total: int
    converged: int
    capped: int
    max_iter: int
    max_wall_time_s: float


@dataclass(frozen=True)
class Nearness:
    """The frequency nearest the band from outside it, its gap, and whether a
    :data:`FRAGILE_TOLERANCE` stiffness tolerance could move it into the band."""

    frequency_hz: float
    gap_hz: float
    side: str  # "below" or "above"
    fragile: bool


@dataclass(frozen=True)
class Fallback:
    """A variant's fallback design (clear-band: the lowest band penalty within the bounds)."""

    F: float
    n_in_band: int


@dataclass(frozen=True)
class SolveFacts:
    """What the solve found, as data (the result's message is made from these)."""

    starts: StartCounts
    #: the chosen start's checked objective, band penalty, frequencies (eigh) and how many
    #: lie in the band
    objective: float
    F: float
    frequencies_hz: tuple[float, ...]
    n_in_band: int
    nearest: Nearness | None
    return_status: str
    violations: tuple[str, ...] = ()
    fallback: Fallback | None = None
    #: a variant's own facts (plain JSON data), e.g. a certificate or a verification
    extra: Mapping[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["violations"] = list(self.violations)
        d["frequencies_hz"] = list(self.frequencies_hz)
        d["extra"] = dict(self.extra)
        return d


@dataclass(frozen=True)
class StaticSag:
    """Static deflection under the weight, before and after (m): the C.G.'s translation and
    the largest deflection of any mount."""

    initial_cg_m: float
    final_cg_m: float
    initial_max_mount_m: float
    final_max_mount_m: float


@dataclass(frozen=True)
class Fragility:
    """A Monte Carlo of the final design's rates: the probability that some frequency falls
    back into the band."""

    probability: float
    samples: int
    tolerance: float
    distribution: str
    seed: int


@dataclass(frozen=True)
class Summary:
    """Every fact a redesign's summary shows (``result.summary``, in ``to_dict()``)."""

    facts: SolveFacts
    sag: StaticSag | None
    fragility: Fragility | None

    def to_dict(self) -> dict[str, Any]:
        return {
            **self.facts.to_dict(),
            "sag": None if self.sag is None else asdict(self.sag),
            "fragility": None if self.fragility is None else asdict(self.fragility),
        }


def nearest_to_band(frequencies_hz: Any, lo: float, hi: float) -> tuple[float, float, str] | None:
    """The frequency nearest the band outside it: ``(gap Hz, frequency Hz, "below"|"above")``."""
    f = np.asarray(frequencies_hz, dtype=float)
    below, above = f[f <= lo], f[f >= hi]
    gaps = [(lo - below.max(), float(below.max()), "below")] if below.size else []
    gaps += [(above.min() - hi, float(above.min()), "above")] if above.size else []
    return min(gaps) if gaps else None


def fragile_clearance(frequencies_hz: Any, lo: float, hi: float) -> bool:
    """Whether a +-10 % stiffness tolerance could move the nearest frequency into the band."""
    near = nearest_to_band(frequencies_hz, lo, hi)
    return near is not None and near[0] < FRAGILE_SHIFT * near[1]


def nearness(frequencies_hz: Any, band: tuple[float, float] | None) -> Nearness | None:
    """:class:`Nearness` of a design's frequencies (None without a band or a frequency
    outside it)."""
    if band is None:
        return None
    near = nearest_to_band(frequencies_hz, *band)
    if near is None:
        return None
    gap, at, side = near
    return Nearness(float(at), float(gap), side, bool(gap < FRAGILE_SHIFT * at))


def static_sag(initial: Any, final: Any) -> StaticSag:
    """:class:`StaticSag` of a start and a final design."""
    from mountopt.analysis.static import static_deflection

    def sag(system: Any) -> tuple[float, float]:
        s = static_deflection(system)
        cg = float(np.linalg.norm(s.displacement[:3]))
        return cg, float(np.abs(s.mount_deflections).max())

    (c0, m0), (c1, m1) = sag(initial), sag(final)
    return StaticSag(c0, c1, m0, m1)


def fragility(system: Any, band: tuple[float, float], at: str | None = None) -> Fragility:
    """The :data:`FRAGILITY_SAMPLES`-sample +-10 % stiffness Monte Carlo of a design (with
    force-deflection curves: of its tangent rates at the operating point ``at``)."""
    from mountopt.analysis.montecarlo import Tolerances, monte_carlo

    if system.has_curves:
        from mountopt.analysis.operating_point import operating_point

        system = operating_point(system, at).linear
    seed = 0
    mc = monte_carlo(
        system,
        Tolerances(stiffness=FRAGILE_TOLERANCE),
        samples=FRAGILITY_SAMPLES,
        seed=seed,
        band=band,
        shares=False,
    )
    return Fragility(
        float(mc.any_in_band_probability),
        FRAGILITY_SAMPLES,
        FRAGILE_TOLERANCE,
        mc.tolerances.distribution,
        seed,
    )


@dataclass(frozen=True)
class Clearance:
    """How one design sits against a band: the frequencies inside it, the nearest outside it
    and, where a :data:`FRAGILE_TOLERANCE` stiffness tolerance can move that one in, the
    Monte Carlo of that tolerance (a design review's facts, for any design: the HTML report
    shows one per design at the top of the page)."""

    band: tuple[float, float]
    in_band_hz: tuple[float, ...]
    nearest: Nearness | None
    fragility: Fragility | None

    @property
    def fragile(self) -> bool:
        return not self.in_band_hz and self.nearest is not None and self.nearest.fragile


def clearance(system: Any, band: tuple[float, float], result: Any = None) -> Clearance:
    """The :class:`Clearance` of a design (eigh frequencies; a fragile clearance gets the
    :data:`FRAGILITY_SAMPLES`-sample Monte Carlo). With the ``result`` whose final design
    it is, the result's own facts: its nearest frequency and its Monte Carlo, not new ones."""
    from mountopt.analysis.modal import natural_frequencies

    band = (float(band[0]), float(band[1]))
    if result is not None and result.facts is not None and result.problem.band == band:
        facts, f = result.facts, np.asarray(result.frequencies_hz)
        near, mc = facts.nearest, result.summary.fragility
    else:
        f = np.asarray(natural_frequencies(system))
        near, mc = nearness(f, band), None
    inside = tuple(float(v) for v in f[(f > band[0]) & (f < band[1])])
    if mc is None and not inside and near is not None and near.fragile:
        mc = fragility(system, band)
    return Clearance(band, inside, near, mc)


def summarize(result: OptimizationResult) -> Summary:
    """The :class:`Summary` of a result: its solve facts, the sag, the variant's review facts."""
    facts = result.facts
    sag = static_sag(result.initial, result.final)
    return Summary(facts, sag, result.problem.variant_impl.fragility(result))


# --- words ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Names:
    """How a front end spells the options a summary suggests.

    ``option(name)`` spells a redesign option (``margin``); ``variant(name)`` a choice of
    variant; ``robust_stiffness(fraction)`` the robust clearance criterion at a tolerance.
    """

    option: Callable[[str], str]
    variant: Callable[[str], str]
    robust_stiffness: Callable[[float], str]


#: The library's own spelling (Python keywords and classes).
API_NAMES = Names(
    option=lambda name: name,
    variant=lambda name: f"variant={name!r}",
    robust_stiffness=lambda x: f"constraints=[RobustClearance({x:g})]",
)


def starts_text(s: StartCounts) -> str:
    text = f"{s.converged} of {s.total} starts converged"
    if s.capped:
        text += (
            f", {s.capped} stopped at the cap ({s.max_iter} iterations or {s.max_wall_time_s:g} s)"
        )
    return text


def nearness_text(near: Nearness | None, names: Names = API_NAMES, *, robust: bool = True) -> str:
    """How near the band the closest frequency sits, and what to do when that is fragile
    (``robust``: the robust clearance may be suggested; not with force-deflection curves)."""
    if near is None:
        return ""
    text = f", nearest {near.frequency_hz:.4g} Hz ({near.gap_hz:.3g} Hz {near.side})"
    if near.fragile:
        cure = names.option("margin")
        if robust:
            cure += f" or {names.robust_stiffness(FRAGILE_TOLERANCE)}"
        text += (
            f"; a +-{100 * FRAGILE_TOLERANCE:g} % stiffness tolerance moves it by up to "
            f"{100 * FRAGILE_SHIFT:.1f} %: {cure} keeps it clear"
        )
    return text


def message(
    problem: RedesignProblem, status: str, facts: SolveFacts, names: Names = API_NAMES
) -> str:
    """One line saying what happened (the result's ``message``), from the facts."""
    search = facts.extra.get("catalogue")
    exact = search.get("exact") if search else None
    starts = exact_text(exact) if exact else starts_text(facts.starts)
    found_none = bool(search) and search["objective"] is None
    if exact and status == st.INFEASIBLE:
        text = f"infeasible: no combination of parts meets every criterion ({starts})"
    elif status == st.GAP_NOT_REACHED and found_none:
        text = f"stopped before any combination of parts met every criterion ({starts})"
    elif status in st.SUCCESS_STATUSES or status == st.GAP_NOT_REACHED:
        # gap_not_reached: the best set found is a checked design, the search's words say
        # what it is not proven to be
        text = f"{problem.variant_impl.success_message(problem, facts, names)}; {starts}"
    elif status == st.INFEASIBLE:
        text = (
            "infeasible: no start found a design that meets every constraint "
            f"within the bounds ({starts})"
        )
    elif status == st.CHECK_FAILED:
        text = "the final design failed the independent check: " + "; ".join(facts.violations)
    else:
        text = f"IPOPT stopped with {facts.return_status} ({starts})"
    if facts.fallback is not None:
        text += (
            f"; the lowest band penalty within the bounds is F = {facts.fallback.F:.4g} with "
            f"{facts.fallback.n_in_band} frequencies in the band (design reported)"
        )
    if search:
        text += "; " + catalogue_text(search)
        if status == st.GAP_NOT_REACHED and found_none:
            text += f"; a larger {names.option('max_nodes')} continues the search"
        elif status == st.GAP_NOT_REACHED:
            asked = search.get("gap_asked") or 0.0
            text += (
                f"; the best set found, NOT proven "
                f"{'optimal' if asked == 0 else f'within {_pct(asked)}'} as asked "
                f"(a larger {names.option('max_nodes')} or a looser {names.option('gap')})"
            )
    return text


def exact_text(exact: Mapping[str, Any]) -> str:
    """A curve-part search's leaves (:mod:`mountopt.optimize.curve_parts`), in words."""
    return (
        f"no NLP: {exact['evaluated']:,} combinations evaluated exactly (Newton equilibrium, "
        f"largest residual {exact['largest_equilibrium_residual']:.1e} of the load; eigh at "
        "the operating point)"
    )


def _pct(gap: float) -> str:
    return "0 %" if gap == 0 else f"{100 * gap:.2g} %"


def catalogue_text(search: Mapping[str, Any]) -> str:
    """What a catalogue search proved (its facts: :class:`~mountopt.optimize.branch_bound.
    SearchFacts` as data), in words."""
    n = search["combinations"]
    how = f"{search['nodes']:,} nodes"
    if search.get("nlp_solves"):
        how += f", {search['nlp_solves']:,} NLP solves"
    enum = search.get("enumeration")
    stop = f", stopped at the node limit ({search['nodes']:,})" if search["node_limit"] else ""
    if enum and (enum.get("adopted") or enum.get("closes")):
        had = search.get("search_objective")
        reached = "found none" if had is None else f"reached {had:.6g}"
        if search["objective"] is None:
            return (
                f"no combination of the {n:,} meets every criterion (proven by enumerating "
                f"them all: the search{stop} had found none; {how})"
            )
        if not enum.get("adopted"):
            reached = "found the same"
        return (
            f"parts proven optimal by enumerating all {n:,} combinations: the search{stop} had "
            f"{reached} ({how})"
        )
    if enum:
        how += "; enumeration " + ("agrees" if enum.get("agrees") else "DISAGREES")
    if search["objective"] is None:
        if search["certificate"] == "proven" and not search["node_limit"]:
            return f"no combination of the {n:,} meets every criterion (proven; {how})"
        if search["node_limit"]:
            return (
                f"no combination found that meets every criterion (not a proof: the search "
                f"stopped at the node limit ({search['nodes']:,}) before it had examined "
                f"every combination; {how})"
            )
        return (
            f"no combination found that meets every criterion (not a proof: the NLP relaxations "
            f"are local solves; {how})"
        )
    gap = search["gap"]
    if search["certificate"] == "proven":
        what = "proven optimal" if gap == 0 else f"proven within {_pct(gap)} of the optimum"
        return f"parts {what} over {n:,} combinations{stop} ({how})"
    proven = search.get("proven_gap")
    beyond = (
        f"; proven gap {_pct(proven)}" if proven is not None else "; no bound proven without them"
    )
    what = "optimal by" if gap == 0 else f"within {_pct(gap)} of"
    return (
        f"parts {what} the NLP relaxations' bounds over {n:,} combinations{stop} (bounds only "
        f"if each relaxation's optimum is global, and IPOPT is a local solver{beyond}; {how})"
    )


def catalogue_lines(result: OptimizationResult) -> list[str]:
    """The parts chosen (and their price), and what relax-and-round gave, for a summary."""
    search = result.facts.extra.get("catalogue") if result.facts is not None else None
    if not search or not search.get("parts"):
        return []
    currency = f" {search['currency']}" if search.get("currency") else ""
    price = f" (price {search['price']:,.2f}{currency})" if search.get("price") is not None else ""
    chosen = ", ".join(f"{m} {p}" for m, p in search["parts"].items())
    lines = [f"catalogue parts from {search['catalogue']}: {chosen}{price}"]
    rr = search.get("relax_and_round")
    if rr and rr.get("parts"):
        if rr["feasible"]:
            worse = rr["objective"] - search["objective"]
            verdict = f"objective {rr['objective']:.6g}" + (
                f", {_pct(worse / max(abs(rr['objective']), 1e-300))} worse" if worse > 0 else ""
            )
        else:
            verdict = "infeasible"
        lines.append(
            "relax-and-round (each mount's relaxed rates to the nearest part): "
            + ", ".join(rr["parts"].values())
            + f": {verdict}"
        )
    return lines


def sag_line(sag: StaticSag) -> str:
    """Static sag under the weight, and the largest mount deflection, before and after."""
    return (
        f"static sag under the weight: C.G. {1e3 * sag.initial_cg_m:.2f} -> "
        f"{1e3 * sag.final_cg_m:.2f} mm, largest mount deflection "
        f"{1e3 * sag.initial_max_mount_m:.2f} -> {1e3 * sag.final_max_mount_m:.2f} mm"
    )


def fragility_line(f: Fragility, band: tuple[float, float]) -> str:
    """What a +-10 % rubber tolerance does to a design that sits near the band."""
    lo, hi = band
    return (
        f"a +-{100 * f.tolerance:g} % stiffness Monte Carlo ({f.samples:,} samples, "
        f"{f.distribution}) puts a frequency back into {lo:g}-{hi:g} Hz in "
        f"{100 * f.probability:.0f} % of the samples"
    )


def clearance_line(c: Clearance, names: Names = API_NAMES) -> str:
    """A design against the band in one line: what is in it, or how near the nearest
    frequency sits and, when a tolerance can move it in, how often the Monte Carlo does."""
    lo, hi = c.band
    if c.in_band_hz:
        n = len(c.in_band_hz)
        shown = ", ".join(f"{v:.2f}" for v in c.in_band_hz)
        return (
            f"{n} {'frequency' if n == 1 else 'frequencies'} in the band {lo:g}-{hi:g} Hz: {shown}"
        )
    text = f"none in the band {lo:g}-{hi:g} Hz" + nearness_text(c.nearest, names)
    if c.fragility is not None:
        text += "; " + fragility_line(c.fragility, c.band)
    return text


def measure_line(problem: RedesignProblem, response: Any) -> str | None:
    """What a variant whose objective is the forced response minimised (its measure's
    definition, :attr:`ResponseSummary.definition
    <mountopt.optimize.result.ResponseSummary.definition>`); None for the others."""
    if response is None or not response.definition or not problem.variant_impl.uses_response:
        return None
    return f"minimised: {response.definition}"


def range_end_line(problem: RedesignProblem, response: Any, names: Names = API_NAMES) -> str | None:
    """A peak on an end of the operating range, and the resonance just past it
    (``response.peak_at_end``); None when the peak lies inside the range."""
    if response is None or response.peak_at_end is None:
        return None
    unit = "rpm" if response.axis == "rpm" else "Hz"
    lo, hi = problem.response_settings().range
    end = lo if response.peak_at_end == "lower" else hi
    return (
        f"the peak sits on the {response.peak_at_end} end of the range ({end:g} {unit}); the "
        f"nearest resonance, mode {response.nearest_resonance_mode}, at "
        f"{response.nearest_resonance:.4g} {unit}: {names.option('range_margin')} widens the "
        "range it must hold"
    )


def operating_line(problem: Any) -> str | None:
    """With force-deflection curves: where the modes are taken, and how the curves enter."""
    catalogue = problem.catalogue
    case = problem.operating_point or "gravity"
    if catalogue is not None and (problem.system.has_curves or catalogue.has_curves):
        return (
            f"operating point: the equilibrium under {case!r}, solved by Newton on the exact "
            "curves for each combination of parts (no NLP: a part's curve is its own, not a "
            "scaled copy of the mount's); the modes at the tangent rates there"
        )
    if not problem.system.has_curves:
        return None
    return (
        f"operating point: the equilibrium under {case!r}, lifted into the NLP with every load "
        f"case a travel limit names (curves: {problem.curve_form}); the modes at the tangent "
        "rates there, the equilibria checked by Newton on the exact curves"
    )


def review_lines(result: OptimizationResult, names: Names = API_NAMES) -> list[str]:
    """The lines a summary shows after its numbers, from the result's facts: what a force
    redesign minimised, a peak on an end of the range, the static sag, a fragile
    clearance's Monte Carlo (the printed text, the HTML report and the app show these)."""
    problem, response, summary = result.problem, result.response, result.summary
    lines = [
        operating_line(problem),
        measure_line(problem, response),
        range_end_line(problem, response, names),
    ]
    if summary.sag is not None:
        lines.append(sag_line(summary.sag))
    if summary.fragility is not None:
        lines.append(fragility_line(summary.fragility, problem.require_band()))
    lines += catalogue_lines(result)
    if result.facts is not None:
        lines += problem.variant_impl.review_lines(result, names)
    return [line for line in lines if line is not None]
