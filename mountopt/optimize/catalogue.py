"""Catalogue parts as a discrete design space over a redesign's NLP.

A problem with ``catalogue=`` chooses one part of the catalogue for each mount whose three
rates are free in its design space (``vary`` then names only the groups that stay
continuous: positions, angles; the rates are the parts'); ``same=["1=2", "3=4"]`` makes
mounts share a part, as left and right mounts usually do. Which parts each group may take
is data of the problem (``allowed_parts``: a branch and bound's node), never structure: the
NLP built once serves every node, with the rates' bounds set to the box (interval hull) of
the node's parts and the NLP parameters of this module (a part's rated load, the price
model) set per node. The search itself is :mod:`mountopt.optimize.branch_bound`'s.

:class:`CatalogueLayout` maps a problem's catalogue onto its design space (which mount's
rates are which normalised changes, the groups, the parts each group may take), and gives
per node the bounds, the least price and the NLP parameters. :class:`PartLoadLimit` is the
static load check: each mount's static load along compression, under the weight, at most
its part's rated load (``max_load``), as NLP rows and checked on the final design.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from mountopt.errors import DesignError, Keyword, did_you_mean
from mountopt.model.catalogue import Catalogue
from mountopt.optimize.check import CheckedDesign
from mountopt.optimize.criterion import CHECK_RTOL, Criterion, Row, row
from mountopt.optimize.parameters import NLPParameter, ParameterValues

if TYPE_CHECKING:
    from mountopt.model.design import DesignSpace
    from mountopt.model.system import MountSystem
    from mountopt.optimize.nlp import NLPContext
    from mountopt.optimize.problem import RedesignProblem

__all__ = [
    "CatalogueLayout",
    "PartLoadLimit",
    "load_handle",
    "parse_same",
    "price_handle",
]

#: A part within this (relative, of the bound's scale) of a design-space bound is inside it.
BOUND_SLACK = 1e-9
#: The price model's slopes are bounded by this many times the dearest part's price (per
#: unit of rate relative to the group's stiffest part): keeps the LP bounded.
PRICE_SLOPE_CAP = 10.0


def load_handle(n_mounts: int) -> NLPParameter:
    """The NLP parameter of each mount's rated-load limit, as ``1 / max_load`` (0: none)."""
    return NLPParameter("part_load_inv", (0.0,) * n_mounts, "1 / rated static load (N)")


def price_handle(n_mounts: int) -> NLPParameter:
    """The NLP parameter of the price model: per mount ``c0, c_c, c_l, c_f`` with
    ``price = c0 + c . (rate factors)`` (an affine underestimator of the node's parts)."""
    return NLPParameter("part_price", (0.0,) * (4 * n_mounts), "price model per mount")


def parse_same(items: Iterable[str], names: Sequence[str]) -> list[tuple[str, ...]]:
    """``["1=2", "3=4"]`` as groups of mount names, each name known and in one group only."""
    groups: list[tuple[str, ...]] = []
    seen: dict[str, str] = {}
    same = Keyword("same")
    for item in items:
        parts = [p.strip() for p in item.split("=")] if isinstance(item, str) else []
        if len(parts) < 2 or not all(parts):
            raise DesignError(same, f": expected MOUNT=MOUNT (e.g. 1=2), got {item!r}")
        for p in parts:
            if p not in names:
                hint = did_you_mean(p, names)
                raise DesignError(same, f" {item!r}: unknown mount {p!r}{hint}")
            if p in seen:
                raise DesignError(same, f": mount {p} is in two groups ({seen[p]!r} and {item!r})")
            seen[p] = item
        groups.append(tuple(dict.fromkeys(parts)))
    return groups


@dataclass(frozen=True, eq=False)
class CatalogueLayout:
    """A problem's catalogue on its design space.

    Attributes
    ----------
    mounts : tuple of int
        The catalogue mounts (system indices): those whose three rates are free.
    rate_index : dict
        Per catalogue mount, the indices of its compression, lateral and fore/aft changes.
    groups : tuple of tuple of int
        Mounts sharing a part (``same``), then each other catalogue mount alone, by the
        first mount's order in the system.
    candidates : tuple of tuple of int
        Per group, the parts (catalogue indices) within every one of its mounts' bounds.
    part_changes : ndarray ``(n_parts, n_mounts, 3)``
        The normalised changes that give each part's rates at each mount (NaN elsewhere).
    fixed_geometry : bool
        Whether the design space holds nothing but the catalogue mounts' rates (then, for
        linear mounts, every frequency is monotone over a node's box:
        :mod:`mountopt.optimize.box`).
    nonlinear : bool
        Whether a design of it has force-deflection curves (a part's or a mount's): each
        part then moves the equilibrium, and the modes are at the operating point; no
        frequency bound of a box holds, and a leaf is evaluated exactly
        (:mod:`mountopt.optimize.curve_parts`).
    """

    catalogue: Catalogue
    space: DesignSpace
    mounts: tuple[int, ...]
    rate_index: dict[int, tuple[int, int, int]]
    groups: tuple[tuple[int, ...], ...]
    candidates: tuple[tuple[int, ...], ...]
    part_changes: np.ndarray
    fixed_geometry: bool
    nonlinear: bool = False

    @classmethod
    def of(cls, problem: RedesignProblem) -> CatalogueLayout:
        catalogue, space = problem.catalogue, problem.space
        assert catalogue is not None
        system = space.system
        names = system.mount_names
        rate_index: dict[int, dict[int, int]] = {}
        for j, p in enumerate(space.parameters):
            if p.group == "rates":
                if len(p.axes) != 1:
                    raise DesignError(
                        f"mount {p.mount}: linked rates ({p.name}) and catalogue parts do not go "
                        "together: a part has its own three rates (drop link_rates)"
                    )
                rate_index.setdefault(p.mount_index, {})[p.axes[0]] = j
        partial = [names[m] for m, axes in rate_index.items() if len(axes) < 3]
        if partial:
            raise DesignError(
                f"mount {partial[0]}: some of its rates are fixed; a catalogue part sets all "
                f"three (fix the whole mount, {partial[0]}.rates, or none of its rates)"
            )
        mounts = tuple(sorted(rate_index))
        if not mounts:
            raise DesignError("the catalogue has no mount to choose for: every rate is fixed")
        index = {m: (a[0], a[1], a[2]) for m, a in rate_index.items()}
        by_name = {names[m]: m for m in mounts}
        groups = []
        grouped: set[int] = set()
        for group in parse_same(problem.same, names):
            for name in group:
                if name not in by_name:
                    raise DesignError(
                        f"same: mount {name} takes no catalogue part (its rates are fixed or it "
                        "is not among the mounts that may change)"
                    )
            groups.append(tuple(sorted(by_name[n] for n in group)))
            grouped |= set(groups[-1])
        groups += [(m,) for m in mounts if m not in grouped]
        groups.sort(key=lambda g: g[0])
        rates = catalogue.rates
        changes = np.full((len(catalogue), len(system.mounts), 3), np.nan)
        lower, upper, scales = space.lower, space.upper, space.scale_vector
        inside = np.zeros((len(catalogue), len(system.mounts)), dtype=bool)
        for m, js in index.items():
            k0 = np.asarray(system.mounts[m].stiffness)
            js_ = list(js)
            e = (rates / k0 - 1.0) / scales[js_]
            changes[:, m, :] = e
            slack = BOUND_SLACK * np.maximum(np.abs(e), 1.0)
            inside[:, m] = np.all((e >= lower[js_] - slack) & (e <= upper[js_] + slack), axis=1)
        candidates = []
        for g in groups:
            ok = np.all(inside[:, list(g)], axis=1)
            if not ok.any():
                who = ", ".join(names[m] for m in g)
                raise DesignError(
                    f"mount {who}: no part of {catalogue.name} lies within its bounds "
                    f"(rates at least {100 * _min_factor():g} % of the original, its packaging "
                    "box, bounds on rates)"
                )
            candidates.append(tuple(int(i) for i in np.flatnonzero(ok)))
        fixed = all(p.group == "rates" for p in space.parameters)
        nonlinear = system.has_curves or catalogue.has_curves
        return cls(
            catalogue,
            space,
            mounts,
            index,
            tuple(groups),
            tuple(candidates),
            changes,
            fixed,
            nonlinear,
        )

    # --- a node: the parts each group may take -------------------------------------------
    @property
    def n_groups(self) -> int:
        return len(self.groups)

    def node(self, allowed: Sequence[Sequence[int]] | None) -> tuple[tuple[int, ...], ...]:
        """``allowed`` (per group, catalogue indices) checked against the candidates; None:
        every candidate."""
        if allowed is None:
            return self.candidates
        allowed = tuple(tuple(int(i) for i in a) for a in allowed)
        if len(allowed) != self.n_groups:
            raise DesignError(
                f"allowed_parts: expected {self.n_groups} groups of parts, got {len(allowed)}"
            )
        for g, (parts, cands) in enumerate(zip(allowed, self.candidates, strict=True)):
            if not parts or not set(parts) <= set(cands):
                who = ", ".join(self.space.system.mount_names[m] for m in self.groups[g])
                raise DesignError(f"allowed_parts: group {g} (mount {who}): not its candidates")
        return allowed

    def bounds(self, node: Sequence[Sequence[int]]) -> tuple[np.ndarray, np.ndarray]:
        """The normalised changes' bounds at a node: each catalogue mount's rates within
        the interval hull of its group's parts; the rest the design space's."""
        lower, upper = self.space.lower.copy(), self.space.upper.copy()
        for group, parts in zip(self.groups, node, strict=True):
            for m in group:
                e = self.part_changes[list(parts), m, :]
                js = list(self.rate_index[m])
                lower[js] = np.maximum(lower[js], e.min(axis=0))
                upper[js] = np.minimum(upper[js], e.max(axis=0))
        upper = np.maximum(upper, lower)  # a part on a bound, to round-off
        return lower, upper

    def changes_of(self, combo: Sequence[int], rest: np.ndarray | None = None) -> np.ndarray:
        """The normalised changes of one part per group (``rest``: the other parameters,
        default no change)."""
        E = np.zeros(self.space.size) if rest is None else np.array(rest, dtype=float)
        for group, part in zip(self.groups, combo, strict=True):
            for m in group:
                E[list(self.rate_index[m])] = self.part_changes[part, m, :]
        return E

    def changes_batch(self, combos: np.ndarray) -> np.ndarray:
        """:meth:`changes_of` for many combinations ``(B, n_groups)`` (fixed geometry)."""
        combos = np.asarray(combos, dtype=int)
        E = np.zeros((combos.shape[0], self.space.size))
        for g, group in enumerate(self.groups):
            for m in group:
                E[:, list(self.rate_index[m])] = self.part_changes[combos[:, g], m, :]
        return E

    def per_mount(self, combo: Sequence[int]) -> dict[int, int]:
        """The part (catalogue index) of each catalogue mount for one part per group."""
        return {m: int(p) for group, p in zip(self.groups, combo, strict=True) for m in group}

    def system_of(self, combo: Sequence[int], system: MountSystem | None = None) -> MountSystem:
        """``system`` (default the space's) with each catalogue mount the part of its group:
        the part's name, rates, loss factor and curves (a part without a curve makes its
        mount linear: the part's force law, not a scaled copy of the mount's)."""
        system = self.space.system if system is None else system
        mounts = list(system.mounts)
        for m, i in self.per_mount(combo).items():
            part = self.catalogue.parts[i]
            changes: dict[str, Any] = {
                "stiffness": part.stiffness,
                "part": part.name,
                "curve": part.curve,
            }
            if part.loss_factor is not None:
                changes["loss_factor"] = part.loss_factor
            mounts[m] = dataclasses.replace(mounts[m], **changes)
        return system.replace(mounts=tuple(mounts))

    def parts_by_name(self, combo: Sequence[int]) -> dict[str, str]:
        """``{mount name: part name}`` of one part per group, in system order."""
        names = self.space.system.mount_names
        chosen = self.per_mount(combo)
        return {names[m]: self.catalogue.parts[chosen[m]].name for m in sorted(chosen)}

    def group_names(self) -> list[list[str]]:
        names = self.space.system.mount_names
        return [[names[m] for m in g] for g in self.groups]

    # --- what a node says for sure, and its NLP data -------------------------------------
    def least_price(self, nodes: Sequence[Sequence[Sequence[int]]]) -> np.ndarray | None:
        """Per node, the least total price of the parts it allows (every mount pays for its
        own piece); None when a part has no price."""
        if not self.catalogue.has_prices:
            return None
        prices = self.catalogue.prices
        return np.array(
            [
                sum(
                    len(g) * float(prices[list(p)].min())
                    for g, p in zip(self.groups, node, strict=True)
                )
                for node in nodes
            ]
        )

    def price_of(self, combo: Sequence[int]) -> float:
        prices = self.catalogue.prices
        return float(sum(len(g) * prices[p] for g, p in zip(self.groups, combo, strict=True)))

    def load_limits(self, node: Sequence[Sequence[int]]) -> np.ndarray:
        """Per system mount, ``1 / max_load`` at a node: the largest rated load of the parts
        it allows (a relaxation: every part's limit holds at most that), 0 where any of them
        has none (or the mount takes no part)."""
        out = np.zeros(len(self.space.system.mounts))
        loads = self.catalogue.max_loads
        for group, parts in zip(self.groups, node, strict=True):
            top = float(loads[list(parts)].max())
            for m in group:
                out[m] = 0.0 if math.isinf(top) else 1.0 / top
        return out

    def price_model(self, node: Sequence[Sequence[int]]) -> np.ndarray:
        """Per system mount ``c0, c_c, c_l, c_f``: ``c0 + c . factors`` is at most the price
        of every part the node allows at that mount (an affine underestimator, the LP's
        that is highest on average over the parts); at one part, exactly its price."""
        out = np.zeros((len(self.space.system.mounts), 4))
        if not self.catalogue.has_prices:
            return out.ravel()
        prices, rates = self.catalogue.prices, self.catalogue.rates
        for group, parts in zip(self.groups, node, strict=True):
            idx = list(parts)
            ref = rates[idx].max(axis=0)
            c0, slope = _underestimator(rates[idx] / ref, prices[idx])
            for m in group:
                k0 = np.asarray(self.space.system.mounts[m].stiffness)
                out[m, 0] = c0
                out[m, 1:] = slope * k0 / ref  # per unit of the mount's rate factor
        return out.ravel()

    def has_load_limits(self) -> bool:
        loads = self.catalogue.max_loads
        return any(np.isfinite(loads[list(c)]).any() for c in self.candidates)


def _min_factor() -> float:
    from mountopt.model.design import MIN_STIFFNESS_FACTOR

    return MIN_STIFFNESS_FACTOR


def _underestimator(y: np.ndarray, prices: np.ndarray) -> tuple[float, np.ndarray]:
    """``(c0, c)`` maximising ``sum_p c0 + c . y_p`` subject to ``c0 + c . y_p <= price_p``."""
    if len(prices) == 1:
        return float(prices[0]), np.zeros(3)
    from scipy.optimize import linprog

    n = len(prices)
    cap = PRICE_SLOPE_CAP * float(np.max(np.abs(prices))) + 1.0
    res = linprog(
        -np.concatenate([[n], y.sum(axis=0)]),
        A_ub=np.column_stack([np.ones(n), y]),
        b_ub=prices,
        bounds=[(None, None)] + [(-cap, cap)] * 3,
        method="highs",
    )
    if res.status != 0:  # (never seen: the constant min price is always feasible)
        return float(prices.min()), np.zeros(3)
    c0, c = float(res.x[0]), np.asarray(res.x[1:], dtype=float)
    # an LP solution is feasible to HiGHS's tolerance: shift it under every price exactly
    c0 -= max(float(np.max(c0 + y @ c - prices)), 0.0)
    return c0, c


class PartLoadLimit(Criterion):
    """Each catalogue mount's static load along compression under the weight at most its
    part's rated load (``max_load``): ``|k_c d_c| <= max_load``, ``d`` the mount's deflection
    along its own axes (the lifted static solve of :mod:`mountopt.optimize.statics`).

    The limit of each mount is the NLP parameter :func:`load_handle` (``1 / max_load``, 0
    for none), set per node of a search: at a node, the largest rated load of the parts it
    allows; at one part, its own.
    """

    name = "part_load"
    reads_modes = False

    def __init__(self, mounts: Sequence[int] = ()) -> None:
        self.mounts = tuple(int(m) for m in mounts)

    def to_params(self) -> dict[str, Any]:
        return {"mounts": list(self.mounts)}

    def build(self, ctx: NLPContext) -> Iterable[Row]:
        from mountopt.optimize.statics import lifted_mount_deflections, lifted_static

        space = ctx.space
        inv = ctx.parameter(load_handle(len(space.system.mounts)))
        x = lifted_static(ctx, space.system.static_loads()["gravity"], "part_load")
        deflections = lifted_mount_deflections(ctx, x)
        _, rates, _ = space.design_arrays(ctx.E)
        rates = space.series(rates)
        for m in self.mounts:
            yield rates[m][0] * deflections[m][0] * inv[m], -1.0, 1.0

    def rows(self, design: CheckedDesign, values: ParameterValues) -> list[dict[str, Any]]:
        from mountopt.analysis.static import static_deflection

        system = design.system
        inv = np.asarray(values[load_handle(len(system.mounts))], dtype=float)
        forces = static_deflection(system).mount_forces[:, 0]  # along compression (no pandas)
        out = []
        for m in self.mounts:
            if inv[m] <= 0:
                continue
            limit, load = 1.0 / inv[m], abs(float(forces[m]))
            part = system.mounts[m].part
            item = f"mount {system.mounts[m].name}" + (f" ({part})" if part else "")
            out.append(
                row(
                    "rated static load (N)",
                    item,
                    load,
                    f"<= {limit:g}",
                    load <= limit * (1 + CHECK_RTOL),
                )
            )
        return out
