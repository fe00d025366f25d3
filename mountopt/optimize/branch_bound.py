"""The catalogue search: a branch and bound over the parts, and what it proves.

A node allows each group of mounts (``same``) a subset of the catalogue's parts; the root
allows every candidate, a leaf one part per group. A node's rates are continuous within the
interval hull of its parts (:meth:`~mountopt.optimize.catalogue.CatalogueLayout.bounds`):
its relaxation contains every combination below it. The search is best-first on the nodes'
lower bounds (deeper first among equals), branches the group whose parts span the widest
range of rates (split at the median along that axis), and stops when the best design found
is within ``gap`` of the lowest bound left (or at ``max_nodes``). Two kinds of bound:

*proven* (no NLP, :mod:`mountopt.optimize.box`)
    With the geometry fixed every frequency is monotone in every rate, so the two extreme
    corners of a node's box bound each frequency of every design in it; a criterion that can
    say so (:meth:`~mountopt.optimize.criterion.Criterion.infeasible_within`: the band
    clearance, a frequency range, a size limit) proves a node infeasible, and a variant
    (:meth:`~mountopt.optimize.variants.Variant.objective_bound`) bounds its objective: the
    least price of the node's parts, the least change over its box, the paper's ``a F + b S``
    from the frequency ranges. A leaf is one design: its feasibility and value are its own
    (numpy screening, then the NLP at that fixed point and the independent check).
*relaxation* (an NLP per node, on the one build, its bounds as data: ``run_starts``)
    The least objective found by the node's starts (the parent's solution first). IPOPT is
    a local solver and these NLPs are not convex: the relaxation's value is a bound only if
    it is the relaxation's global optimum, and "no feasible start" proves nothing.

*exact leaves* (force-deflection curves: :mod:`mountopt.optimize.curve_parts`)
    With curves (a part's or a mount's) each choice of parts moves the equilibrium, so the
    corner frequencies bound nothing and no node is proven infeasible by them; the bounds
    left are those that need no physics (the least price, the least change over the box, a
    size limit), and each leaf is evaluated exactly (Newton equilibrium with its residual,
    eigh at the operating point, every criterion's numpy check), without an NLP. With the
    geometry fixed that is still a proof (``proven``); with continuous groups it is refused
    (:class:`~mountopt.optimize.problem.RedesignProblem`: every combination would need its
    own NLP over the geometry with that part's curves).

With the geometry fixed and a variant that bounds its objective (price, clear-band,
penalty) the search uses proven bounds only: its answer is the optimum over the
catalogue, to the gap (the certificate ``proven``). With continuous groups (positions,
angles) or a variant without such a bound (force) it prunes on relaxations as well: its gap
is then relative to the relaxations as solved (``relaxation``), and the result also gives
the gap that only proven bounds support (``proven_gap``: the price, the least change, ``F
>= 0``), which is wider. Relax-and-round (the root relaxation, each group's rates rounded to
the nearest part in log-rates) gives the first design, and is reported; with the geometry
fixed and few enough combinations the answer is checked by enumerating all of them
(batched eigensolves: :func:`enumerate_catalogue`).
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from mountopt.model import eigen
from mountopt.model.assembly import mount_deflections
from mountopt.optimize import status as st
from mountopt.optimize.box import FREQUENCY_BOUND_RTOL, DesignBox
from mountopt.optimize.curve_parts import METHOD, LeafEvaluator

if TYPE_CHECKING:
    from mountopt.optimize.catalogue import CatalogueLayout
    from mountopt.optimize.curve_parts import LeafCheck
    from mountopt.optimize.options import SolverOptions
    from mountopt.optimize.problem import RedesignProblem
    from mountopt.optimize.result import OptimizationResult
    from mountopt.optimize.solver import CheckedStart, Redesign

__all__ = [
    "ENUMERATION_LIMIT",
    "Enumeration",
    "SearchFacts",
    "enumerate_catalogue",
    "solve_catalogue",
]

#: Combinations up to which a fixed-geometry answer is checked by enumerating them all
#: (batched: about 10 microseconds each here; the V-6 with 12 parts has 20,736).
ENUMERATION_LIMIT = 1_000_000
#: Designs per batched pass of the screening (memory about 1 kB each).
BATCH = 20_000
#: A fixed-geometry node of at most this many combinations is screened whole (numpy, about
#: 10 microseconds each) rather than branched further (each node costs Python overhead).
SCREEN_COMBINATIONS = 4096
#: Values closer than this (relative, and absolute near zero) are equal: a node whose bound
#: is within it of the best design cannot hold a better one.
VALUE_RTOL = 1e-9
#: The random starts' key of the root relaxation (the nodes' are their numbers, from 1).
ROOT_KEY = 0
#: What a search's gap rests on: proven bounds only, or NLP relaxations too.
CERTIFICATES = ("proven", "relaxation")
#: Combinations up to which a curve-part answer is checked by evaluating every one exactly
#: (Newton and eigh each: 4-9 ms here, at load averages of 2-4, so 4-9 s at this limit).
CURVE_ENUMERATION_LIMIT = 1000


def _tolerance(value: float, gap: float) -> float:
    return max(gap * abs(value), VALUE_RTOL * max(abs(value), 1.0))


@dataclass
class _Node:
    parts: tuple[tuple[int, ...], ...]
    bound: float  # what the search prunes on (proven or relaxation)
    proven: float  # a bound that needs no NLP (-inf: none)
    depth: int
    seed: np.ndarray | None = None  # a design near the node: its parent's relaxation's

    @property
    def is_leaf(self) -> bool:
        return all(len(p) == 1 for p in self.parts)

    @property
    def combo(self) -> tuple[int, ...]:
        return tuple(p[0] for p in self.parts)


@dataclass
class _Best:
    value: float
    combo: tuple[int, ...]
    E: np.ndarray


@dataclass
class SearchFacts:
    """What the search did and proved (plain data for ``result.facts.extra["catalogue"]``)."""

    parts: dict[str, str] | None
    objective: float | None
    bound: float
    gap: float | None
    proven_bound: float | None
    proven_gap: float | None
    certificate: str
    method: str
    nodes: int
    examined: int  # combinations whose own design was evaluated (leaves, screened nodes)
    nlp_solves: int
    combinations: int
    groups: list[list[str]]
    pruned: dict[str, int]
    node_limit: bool
    time_s: float
    price: float | None = None
    relax_and_round: dict[str, Any] | None = None
    enumeration: dict[str, Any] | None = None
    #: where an enumeration found better than a search that stopped short: the search's own
    search_objective: float | None = None
    catalogue: str = ""
    currency: str = ""
    #: the gap the search was asked to reach (``SolverOptions.gap``)
    gap_asked: float = 0.0
    #: with curve parts: the exact leaves' tally (evaluated, largest equilibrium residual,
    #: how many had no equilibrium, the operating point)
    exact: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


@dataclass
class Enumeration:
    """Every combination, screened in batches, then checked in order of its objective until
    one passes the full check: the optimum over the catalogue (fixed geometry)."""

    combinations: int
    screened_feasible: int
    checked: int
    parts: dict[str, str] | None
    objective: float | None
    combo: tuple[int, ...] | None
    time_s: float

    def to_dict(self) -> dict[str, Any]:
        d = dict(self.__dict__)
        d["combo"] = None if self.combo is None else list(self.combo)
        return d


@dataclass(frozen=True)
class _PartSet:
    """A group's subset of parts: the rates' range (the box), the least price, the design
    parameters it bounds, and how it splits."""

    parts: tuple[int, ...]
    mounts: np.ndarray  # the group's mounts
    index: np.ndarray  # their rates' normalised changes
    lo: np.ndarray  # (3,) least rates
    hi: np.ndarray
    e_lo: np.ndarray  # (3 * mounts,) bounds of those changes
    e_hi: np.ndarray
    price: float  # the group's least price (every mount pays its piece)
    width: float  # the widest span of log-rates (+ a tie-break on size)
    halves: tuple[tuple[int, ...], tuple[int, ...]]

    @classmethod
    def of(cls, layout: CatalogueLayout, g: int, parts: tuple[int, ...]) -> _PartSet:
        group = layout.groups[g]
        idx = list(parts)
        rates = layout.catalogue.rates[idx]
        e = layout.part_changes[idx][:, list(group), :]  # (parts, mounts, 3)
        prices = layout.catalogue.prices[idx]
        price = len(group) * float(np.min(prices)) if np.all(np.isfinite(prices)) else 0.0
        span = np.ptp(np.log(rates), axis=0)
        axis = int(np.argmax(span))
        order = sorted(
            idx, key=lambda i: (layout.catalogue.rates[i, axis], layout.catalogue.prices[i], i)
        )
        half = len(order) // 2
        return cls(
            parts=parts,
            mounts=np.array(group, dtype=np.intp),
            index=np.array([j for m in group for j in layout.rate_index[m]], dtype=np.intp),
            lo=rates.min(axis=0),
            hi=rates.max(axis=0),
            e_lo=e.min(axis=0).ravel(),
            e_hi=e.max(axis=0).ravel(),
            price=price,
            width=float(span[axis]) + 1e-12 * len(parts),  # equal rates: the larger group
            halves=(tuple(sorted(order[:half])), tuple(sorted(order[half:]))),
        )


class _FixedGeometry:
    """``K`` of a fixed geometry as a linear function of the rates, for many designs at once:
    ``K = sum_(m,a) k_ma d_ma d_ma^T`` with ``d_ma`` row ``a`` of mount ``m``'s ``R^T T``
    (the same assembly as :func:`mountopt.model.assembly.stiffness_matrix`, each rate in
    series with its support first)."""

    def __init__(self, layout: CatalogueLayout) -> None:
        system = layout.space.system
        d = mount_deflections(system.positions, system.orientations, np.eye(6), system.body.cg)
        self.rows = np.array([np.asarray(m) for m in d])  # (n_mounts, 3, 6)
        linv = eigen.whitening(system.mass_matrix())
        self.white = self.rows @ linv.T  # rows of L^-1 d: K_w = sum k (L^-1 d)(L^-1 d)^T
        self.base = np.asarray(system.rates, dtype=float)
        self.supports = system.supports
        self.layout = layout
        self.gravity = system.static_loads()["gravity"]
        self._part_rates = layout.catalogue.rates

    def effective(self, rates: np.ndarray) -> np.ndarray:
        if self.supports is None:
            return rates
        from mountopt.model.assembly import series_rates

        return series_rates(rates, self.supports)

    def rates_of(self, combos: np.ndarray) -> np.ndarray:
        """Mount rates ``(B, n_mounts, 3)`` of combinations (one part per group)."""
        out = np.broadcast_to(self.base, (len(combos), *self.base.shape)).copy()
        for g, group in enumerate(self.layout.groups):
            for m in group:
                out[:, m, :] = self._part_rates[combos[:, g]]
        return out

    def corners(self, nodes: Sequence[Sequence[Sequence[int]]]) -> tuple[np.ndarray, np.ndarray]:
        """The two extreme corners' mount rates of each node's box."""
        lo = np.broadcast_to(self.base, (len(nodes), *self.base.shape)).copy()
        hi = lo.copy()
        for b, node in enumerate(nodes):
            for group, parts in zip(self.layout.groups, node, strict=True):
                r = self._part_rates[list(parts)]
                for m in group:
                    lo[b, m], hi[b, m] = r.min(axis=0), r.max(axis=0)
        return lo, hi

    def frequencies(self, rates: np.ndarray) -> np.ndarray:
        k = self.effective(rates).reshape(len(rates), -1)
        w = self.white.reshape(-1, 6)
        return eigen.hz(np.linalg.eigvalsh(np.einsum("bk,ki,kj->bij", k, w, w)))

    def compression_loads(self, rates: np.ndarray) -> np.ndarray:
        """``|force|`` along each mount's compression axis under the weight, ``(B, n)``."""
        k = self.effective(rates)
        r = self.rows.reshape(-1, 6)
        K = np.einsum("bk,ki,kj->bij", k.reshape(len(rates), -1), r, r)
        x = np.linalg.solve(K, np.broadcast_to(self.gravity, (len(rates), 6))[..., None])[..., 0]
        return np.abs(k[..., 0] * (x @ self.rows[:, 0, :].T))


class _Search:
    """One branch and bound over a problem's catalogue (see the module docs)."""

    def __init__(self, redesign: Redesign, problem: RedesignProblem, options: SolverOptions):
        self.redesign = redesign
        self.problem = problem
        self.layout: CatalogueLayout = problem.catalogue_layout
        self.space = problem.space
        self.variant = problem.variant_impl
        self.values = problem.parameter_values()
        # node solves are small and many: one process (workers would start per node)
        self.options = options.replace(jobs=1)
        self.gap = float(options.gap)
        self.max_nodes = int(options.max_nodes)
        self.seed = 0 if options.seed is None else int(options.seed)
        self.starts = int(options.starts)
        self.fixed = self.layout.fixed_geometry
        self.nonlinear = self.layout.nonlinear
        # with curves no frequency bound holds: no fast corner solves, exact leaves instead
        self.fast = _FixedGeometry(self.layout) if self.fixed and not self.nonlinear else None
        self.exact: LeafEvaluator | None = None
        if self.nonlinear:
            self.exact = LeafEvaluator(problem, problem.parameter_values())
        self.checked: dict[tuple[int, ...], LeafCheck] = {}  # exact leaves that passed
        self._sets: dict[tuple[int, tuple[int, ...]], _PartSet] = {}
        self._base = np.asarray(self.space.system.rates, dtype=float)
        self.criteria = problem.criteria
        root = self.box_of([self.layout.node(problem.allowed_parts)])
        self.proves_objective = self.variant.objective_bound(problem, root) is not None
        # proven bounds only where every node's bound needs no NLP
        self.proven_only = self.fixed and self.proves_objective
        self.best: _Best | None = None
        self.nodes = self.examined = self.nlp_solves = 0
        self.pruned = {k: 0 for k in _PRUNED}
        self.unproven: list[float] = []  # proven bounds of nodes closed on a relaxation
        self._loads = self.layout.catalogue.max_loads
        self._root_relaxation: CheckedStart | None = None

    # --- what is known without an NLP ------------------------------------------------------
    def part_set(self, g: int, parts: tuple[int, ...]) -> _PartSet:
        """What a group's subset of parts spans (computed once per subset: a node's
        subsets recur all over the tree)."""
        key = (g, parts)
        found = self._sets.get(key)
        if found is None:
            found = self._sets[key] = _PartSet.of(self.layout, g, parts)
        return found

    def box_of(self, nodes: Sequence[Sequence[Sequence[int]]]) -> DesignBox:
        """The boxes of nodes, with their corner frequencies where the geometry is fixed."""
        n = len(nodes)
        lower = np.broadcast_to(self.space.lower, (n, self.space.size)).copy()
        upper = np.broadcast_to(self.space.upper, (n, self.space.size)).copy()
        rates_lo = np.broadcast_to(self._base, (n, *self._base.shape)).copy()
        rates_hi = rates_lo.copy()
        price = np.zeros(n)
        for b, node in enumerate(nodes):
            for g, parts in enumerate(node):
                ps = self.part_set(g, tuple(parts))
                lower[b, ps.index] = np.maximum(lower[b, ps.index], ps.e_lo)
                upper[b, ps.index] = np.minimum(upper[b, ps.index], ps.e_hi)
                rates_lo[b, ps.mounts] = ps.lo
                rates_hi[b, ps.mounts] = ps.hi
                price[b] += ps.price
        f_lo = f_hi = None
        if self.fast is not None:
            f = self.fast.frequencies(np.concatenate([rates_lo, rates_hi]))
            f_lo = f[:n] * (1 - FREQUENCY_BOUND_RTOL)
            f_hi = f[n:] * (1 + FREQUENCY_BOUND_RTOL)
        prices = price if self.layout.catalogue.has_prices else None
        return DesignBox(lower, np.maximum(upper, lower), f_lo, f_hi, prices)

    def proven_infeasible(self, box: DesignBox) -> np.ndarray:
        out = np.zeros(box.size, dtype=bool)
        for criterion in self.criteria:
            found = criterion.infeasible_within(box, self.values)
            if found is not None:
                out |= np.asarray(found, dtype=bool)
        return out

    def proven_bounds(self, box: DesignBox) -> np.ndarray:
        bound = self.variant.objective_bound(self.problem, box)
        return np.full(box.size, -math.inf) if bound is None else np.asarray(bound, dtype=float)

    def screen(self, combos: np.ndarray) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        """Combinations (fixed geometry) screened with numpy: each one's feasibility on the
        criteria that can say (band, frequency range, size limit, the parts' rated loads)
        and its objective where the variant can say; and their designs."""
        E = self.layout.changes_batch(combos)
        prices = None
        if self.layout.catalogue.has_prices:
            sizes = np.array([len(g) for g in self.layout.groups])
            prices = (self.layout.catalogue.prices[combos] * sizes).sum(axis=1)
        if self.fast is None:  # curve parts: what needs no physics (the exact leaf does)
            box = DesignBox(E, E, None, None, prices)
            bound = self.variant.objective_bound(self.problem, box)
            return ~self.proven_infeasible(box), np.asarray(bound, dtype=float), E
        rates = self.fast.rates_of(combos)
        f = self.fast.frequencies(rates)
        box = DesignBox(E, E, f, f, prices)
        ok = ~self.proven_infeasible(box)
        if np.isfinite(self._loads).any():
            loads = self.fast.compression_loads(rates)
            for g, group in enumerate(self.layout.groups):
                limit = self._loads[combos[:, g]] * (1 + 1e-7)
                for m in group:
                    ok &= loads[:, m] <= limit
        bound = self.variant.objective_bound(self.problem, box)
        return ok, None if bound is None else np.asarray(bound, dtype=float), E

    # --- NLP solves on the one build ---------------------------------------------------
    def node_problem(self, parts: Sequence[Sequence[int]]) -> RedesignProblem:
        return self.problem.replace(allowed_parts=tuple(tuple(p) for p in parts))

    def starts_in(self, problem: RedesignProblem, seed: np.ndarray | None, key: int) -> np.ndarray:
        """The node's starts: a design near it (the parent's solution, clipped into its
        box) first, then random ones within its box, seeded by the search's seed and
        ``key`` (a non-negative integer: :data:`ROOT_KEY` for the root relaxation, else the
        node's number, counted from 1), so a search is reproducible."""
        lower, upper = problem.lower, problem.upper
        first = np.zeros(self.space.size) if seed is None else seed
        out = [np.clip(first, lower, upper)]
        if self.starts > 1:
            rng = np.random.default_rng([self.seed, key])
            from mountopt.optimize.solver import START_SPREAD

            lo = np.where(np.isfinite(lower), lower, -START_SPREAD)
            hi = np.where(np.isfinite(upper), upper, START_SPREAD)
            lo, hi = np.maximum(lo, np.minimum(-START_SPREAD, hi)), hi
            hi = np.minimum(hi, np.maximum(START_SPREAD, lo))
            out += list(rng.uniform(lo, hi, size=(self.starts - 1, self.space.size)))
        return np.array(out)

    def relax(
        self, parts: Sequence[Sequence[int]], seed: np.ndarray | None, key: int
    ) -> CheckedStart | None:
        """The node's NLP from its starts: the best start that the check accepts, or None."""
        problem = self.node_problem(parts)
        starts = self.starts_in(problem, seed, key)
        checked = self.redesign.run_starts(problem, self.options, starts)
        self.nlp_solves += len(starts)
        ok = [c for c in checked if c.status in st.SUCCESS_STATUSES]
        return min(ok, key=lambda c: c.objective) if ok else None

    def meets_criteria(self, parts: Sequence[Sequence[int]], E: np.ndarray) -> bool:
        """Whether one fixed design meets every criterion's numpy check (eigh, statics, the
        check's own mode assignment): what the NLP at that design would be judged by, without
        the NLP (about 1 ms against 50). A criterion without a proof over a box (energy
        shares, mode order, static deflection) would otherwise send every combination the
        others pass to an NLP of its own."""
        from mountopt.optimize.check import CheckedDesign
        from mountopt.optimize.solver import _settings_or_none

        problem = self.node_problem(parts)
        values = self.redesign.nlp.values_for(problem)
        design = CheckedDesign(
            problem.space,
            np.asarray(E, dtype=float),
            _settings_or_none(problem),
            operating_point=problem.operating_point,
        )
        return all(c.check(design, values) is None for c in problem.criteria)

    def confirm(
        self, combo: tuple[int, ...], E: np.ndarray, key: int
    ) -> tuple[float, np.ndarray] | None:
        """A combination's own value and design where it meets every criterion: the NLP at
        the fixed design and its check, or with curve parts the exact evaluation."""
        if self.exact is None:
            parts = tuple((p,) for p in combo)
            if self.fixed and not self.meets_criteria(parts, E):
                return None
            c = self.relax(parts, E, key)
            return None if c is None else (float(c.objective), np.array(c.raw.E))
        leaf = self.exact(combo)
        if not leaf.ok:
            return None
        self.checked[leaf.combo] = leaf
        return leaf.value, leaf.E

    # --- the search ------------------------------------------------------------------------
    def incumbent(self, value: float, combo: tuple[int, ...], E: np.ndarray) -> None:
        if self.best is None or value < self.best.value - _tolerance(self.best.value, 0.0):
            self.best = _Best(float(value), tuple(int(c) for c in combo), np.array(E))

    def cutoff(self) -> float:
        if self.best is None:
            return math.inf
        return self.best.value - _tolerance(self.best.value, self.gap)

    def leaf(self, node: _Node) -> None:
        """A combination: its design's own feasibility and value."""
        self.examined += 1
        combo = node.combo
        if self.fixed:
            ok, value, E = self.screen(np.array([combo]))
            if not ok[0]:
                self.pruned["infeasible"] += 1
                return
            if value is not None and value[0] >= self.cutoff():
                self.pruned["bound"] += 1
                return
            found = self.confirm(combo, E[0], self.nodes)  # the NLP at the fixed design
            if found is None:
                self.pruned["infeasible"] += 1
                return
            self.incumbent(found[0], combo, found[1])
            return
        if node.proven >= self.cutoff():  # e.g. its price: no geometry makes it cheaper
            self.pruned["bound"] += 1
            return
        seed = node.seed if node.seed is not None else np.zeros(self.space.size)
        c = self.relax(node.parts, self.layout.changes_of(combo, seed), self.nodes)
        if c is None:  # no start found a geometry for these parts: not a proof
            self.pruned["relaxation_infeasible"] += 1
            self.unproven.append(node.proven)
            return
        self.unproven.append(node.proven)  # the leaf's own optimum over the geometry is local
        self.incumbent(c.objective, combo, c.raw.E)

    def screen_node(self, node: _Node) -> None:
        """A small node (fixed geometry): every combination screened at once (numpy), then
        the feasible ones in order of their value, below the best so far, confirmed (the
        NLP at the fixed design and the check) until one is: the node's best, exactly."""
        combos = np.array(list(itertools.product(*node.parts)), dtype=int)
        self.examined += len(combos)
        self.pruned["screened"] += 1
        ok, value, E = self.screen(combos)
        for i in np.flatnonzero(ok)[np.argsort(value[ok], kind="stable")]:
            if value[i] >= self.cutoff():
                return
            combo = tuple(int(c) for c in combos[i])
            found = self.confirm(combo, E[i], self.nodes)
            if found is not None:
                self.incumbent(found[0], combo, found[1])
                if self.exact is None:  # the screened value is the design's own
                    return
                # curve parts: the value screened is a bound (the penalty's b S without its
                # a F); the loop ends where the next bound reaches the best found

    def evaluate(self, children: list[_Node]) -> list[_Node]:
        """Bounds of new nodes (proven, then the relaxation); the ones still open."""
        box = self.box_of([n.parts for n in children])
        infeasible = self.proven_infeasible(box)
        proven = self.proven_bounds(box)
        out = []
        for n, bad, p in zip(children, infeasible, proven, strict=True):
            self.nodes += 1
            n.proven = max(n.proven, float(p))
            if bad:
                self.pruned["infeasible"] += 1
                continue
            if n.is_leaf:
                self.leaf(n)
                continue
            n.bound = max(n.bound, n.proven)
            if self.closed_by_bound(n):
                continue
            if self.proven_only and math.prod(len(p) for p in n.parts) <= SCREEN_COMBINATIONS:
                self.screen_node(n)
                continue
            if not self.proven_only:
                c = self.relax(n.parts, n.seed, self.nodes)
                if c is None:  # no start found a feasible point: not a proof
                    self.pruned["relaxation_infeasible"] += 1
                    self.unproven.append(n.proven)
                    continue
                n.bound = max(n.bound, float(c.objective))
                n.seed = np.array(c.raw.E)
                if self.closed_by_bound(n):
                    continue
            out.append(n)
        return out

    def closed_by_bound(self, n: _Node) -> bool:
        """Whether a node's bound leaves it nothing better than the best design (within the
        gap); one closed on a relaxation's bound keeps its proven bound for the proven gap."""
        cut = self.cutoff()
        if n.bound < cut:
            return False
        if n.proven >= cut:
            self.pruned["bound"] += 1
        else:
            self.pruned["relaxation_bound"] += 1
            self.unproven.append(n.proven)
        return True

    def branch(self, node: _Node) -> list[_Node]:
        """Split the group whose parts span the widest range of rates at the median."""
        sets = [(g, self.part_set(g, parts)) for g, parts in enumerate(node.parts)]
        g, ps = max(((g, ps) for g, ps in sets if len(ps.parts) > 1), key=lambda x: x[1].width)
        out = []
        for side in ps.halves:
            new = list(node.parts)
            new[g] = side
            out.append(_Node(tuple(new), node.bound, node.proven, node.depth + 1, node.seed))
        return out

    def relax_and_round(self) -> dict[str, Any]:
        """The root relaxation, each group rounded to its nearest part (log-rates), checked."""
        root = self.layout.node(self.problem.allowed_parts)
        if self.exact is not None:  # the NLP cannot take another part's curve: no relaxation
            return {"parts": None, "feasible": False, "objective": None, "relaxation": None}
        c = self._root_relaxation = self.relax(root, None, ROOT_KEY)
        if c is None:
            return {"parts": None, "feasible": False, "objective": None, "relaxation": None}
        combo = self.nearest(c.raw.E, root)
        before = self.best
        self.best = None
        self.evaluate([_Node(tuple((p,) for p in combo), -math.inf, -math.inf, 0, c.raw.E)])
        found, self.best = self.best, before
        if found is not None:
            self.incumbent(found.value, found.combo, found.E)
        return {
            "parts": self.layout.parts_by_name(combo),
            "feasible": found is not None,
            "objective": None if found is None else found.value,
            "relaxation": float(c.objective),
        }

    def nearest(self, E: np.ndarray, node: Sequence[Sequence[int]]) -> tuple[int, ...]:
        """Per group, the part nearest the design's rates (log-rates, over its mounts)."""
        _, rates, _ = self.space.design_arrays(E)
        logs = np.log(self.layout.catalogue.rates)
        combo = []
        for group, parts in zip(self.layout.groups, node, strict=True):
            dist = [
                sum(float(np.sum((np.log(np.asarray(rates[m])) - logs[p]) ** 2)) for m in group)
                for p in parts
            ]
            combo.append(parts[int(np.argmin(dist))])
        return tuple(combo)

    def run(self) -> tuple[SearchFacts, dict[str, Any]]:
        t0 = time.perf_counter()
        root_parts = self.layout.node(self.problem.allowed_parts)
        rounded = self.relax_and_round()
        seed = None if self._root_relaxation is None else self._root_relaxation.raw.E
        root = _Node(root_parts, -math.inf, -math.inf, 0, seed)
        counter = itertools.count()
        heap: list[tuple[float, int, int, _Node]] = []
        for n in self.evaluate([root]):
            heapq.heappush(heap, (n.bound, -n.depth, next(counter), n))
        limit = False
        while heap:
            if self.best is not None and heap[0][0] >= self.cutoff():
                break  # every open node is within the gap of the best design
            if self.nodes >= self.max_nodes:
                limit = True
                break
            _, _, _, node = heapq.heappop(heap)
            if self.closed_by_bound(node):
                continue
            for n in self.evaluate(self.branch(node)):
                heapq.heappush(heap, (n.bound, -n.depth, next(counter), n))
        open_bounds = [n.bound for *_, n in heap]
        open_proven = [n.proven for *_, n in heap]
        return self.facts(open_bounds, open_proven, limit, time.perf_counter() - t0), rounded

    def facts(
        self, open_bounds: list[float], open_proven: list[float], limit: bool, elapsed: float
    ) -> SearchFacts:
        """The answer and its gaps: ``gap`` on the search's own bounds (relaxations where
        they were used), ``proven_gap`` on proven bounds only (the open nodes' and those of
        every node closed on a relaxation)."""
        best = self.best
        value = None if best is None else best.value
        bound = min([*open_bounds, *([value] if value is not None else [])], default=math.inf)
        proven = min(
            [*open_proven, *self.unproven, *([value] if value is not None else [])],
            default=math.inf,
        )
        if not self.proves_objective:
            proven = -math.inf
        gap = None if value is None else _gap(value, bound)
        proven_gap = None
        if value is not None and math.isfinite(proven):
            proven_gap = _gap(value, proven)
        if value is not None:
            proven_here = proven_gap is not None and proven_gap <= gap + 1e-12
        else:  # nothing feasible: proven if every node was refuted without an NLP
            proven_here = not self.unproven and not limit
        return SearchFacts(
            parts=None if best is None else self.layout.parts_by_name(best.combo),
            objective=value,
            bound=_finite(bound),
            gap=gap,
            proven_bound=_finite(proven),
            proven_gap=proven_gap,
            certificate="proven" if proven_here else "relaxation",
            method=METHOD
            if self.exact is not None
            else "proven bounds (fixed geometry)"
            if self.proven_only
            else "NLP relaxations",
            nodes=self.nodes,
            examined=self.examined,
            nlp_solves=self.nlp_solves,
            combinations=math.prod(len(p) for p in self.layout.node(self.problem.allowed_parts)),
            groups=self.layout.group_names(),
            pruned=dict(self.pruned),
            node_limit=limit,
            time_s=elapsed,
            price=None
            if best is None or not self.layout.catalogue.has_prices
            else self.layout.price_of(best.combo),
            catalogue=self.layout.catalogue.name,
            currency=self.layout.catalogue.currency,
            gap_asked=self.gap,
            exact=None if self.exact is None else self.exact.facts(),
        )


#: How nodes were closed: proven infeasible, bound, screened whole (a small fixed-geometry
#: node), or on a relaxation (not a proof).
_PRUNED = ("infeasible", "bound", "screened", "relaxation_infeasible", "relaxation_bound")


def _gap(value: float, bound: float) -> float:
    if value - bound <= VALUE_RTOL * max(abs(value), 1.0):
        return 0.0
    return float((value - bound) / max(abs(value), 1e-300))


def _finite(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def enumerate_catalogue(
    redesign: Redesign, problem: RedesignProblem, options: SolverOptions
) -> Enumeration | None:
    """Every combination of a fixed-geometry catalogue problem, screened in batches (numpy:
    the criteria that can say, the rated loads, the objective), then the feasible ones in
    order of their objective checked in full (the NLP at the fixed design and the check)
    until one passes. None where the geometry is free, the variant has no objective bound
    (force) or there are more than :data:`ENUMERATION_LIMIT` combinations."""
    search = _Search(redesign, problem, options)
    if not search.proven_only:
        return None
    node = search.layout.node(problem.allowed_parts)
    total = math.prod(len(p) for p in node)
    if total > (ENUMERATION_LIMIT if search.exact is None else CURVE_ENUMERATION_LIMIT):
        return None
    t0 = time.perf_counter()
    combos = np.array(list(itertools.product(*node)), dtype=int)
    if search.exact is not None:
        return _enumerate_exact(search, combos, t0)
    ok = np.zeros(total, dtype=bool)
    value = np.zeros(total)
    for start in range(0, total, BATCH):
        sl = slice(start, start + BATCH)
        good, v, _ = search.screen(combos[sl])
        ok[sl], value[sl] = good, v
    feasible = np.flatnonzero(ok)
    order = feasible[np.argsort(value[feasible], kind="stable")]
    checked, found = 0, None
    for i in order:
        checked += 1
        combo = tuple(int(c) for c in combos[i])
        parts, E = tuple((p,) for p in combo), search.layout.changes_of(combo)
        if not search.meets_criteria(parts, E):
            continue
        c = search.relax(parts, E, int(i))
        if c is not None:
            found = (combo, float(c.objective))
            break
    return Enumeration(
        combinations=total,
        screened_feasible=int(feasible.size),
        checked=checked,
        parts=None if found is None else search.layout.parts_by_name(found[0]),
        objective=None if found is None else found[1],
        combo=None if found is None else found[0],
        time_s=time.perf_counter() - t0,
    )


def _enumerate_exact(search: _Search, combos: np.ndarray, t0: float) -> Enumeration:
    """Curve parts: every combination evaluated exactly (no order, no bound, no early stop:
    a check independent of the search's ordering), the least value among those that pass."""
    assert search.exact is not None
    best: tuple[float, tuple[int, ...]] | None = None
    feasible = 0
    for combo in combos:
        leaf = search.exact(combo)
        if not leaf.ok:
            continue
        feasible += 1
        tol = 0.0 if best is None else _tolerance(best[0], 0.0)
        if best is None or leaf.value < best[0] - tol:
            best = (leaf.value, leaf.combo)
    return Enumeration(
        combinations=len(combos),
        screened_feasible=feasible,
        checked=len(combos),
        parts=None if best is None else search.layout.parts_by_name(best[1]),
        objective=None if best is None else best[0],
        combo=None if best is None else best[1],
        time_s=time.perf_counter() - t0,
    )


def solve_catalogue(
    redesign: Redesign,
    problem: RedesignProblem,
    options: SolverOptions,
    seeds: np.ndarray,
    multistart: Any,
) -> OptimizationResult:
    """The catalogue search of a problem, its answer solved again as the variant solves
    (the result of that leaf, checked), with the search's facts
    (``result.facts.extra["catalogue"]``, :class:`SearchFacts`)."""
    t0 = time.perf_counter()
    search = _Search(redesign, problem, options)
    facts, rounded = search.run()
    facts.relax_and_round = None if search.exact is not None else rounded
    layout = search.layout
    limit = ENUMERATION_LIMIT if search.exact is None else CURVE_ENUMERATION_LIMIT
    if search.proven_only and facts.combinations <= limit:
        enum = enumerate_catalogue(redesign, problem, options)
        if enum is not None:
            if enum.objective is None or facts.objective is None:
                agrees = enum.objective is None and facts.objective is None  # both: none
            else:
                agrees = abs(enum.objective - facts.objective) <= VALUE_RTOL * max(
                    abs(facts.objective), 1.0
                )
            facts.enumeration = {
                **enum.to_dict(),
                "agrees": bool(agrees),
                "adopted": False,  # the enumerated optimum is the answer, not the search's
                "closes": False,  # the enumeration proves the answer of a search stopped short
            }
            better = enum.objective is not None and (
                facts.objective is None
                or enum.objective < facts.objective - _tolerance(facts.objective, 0.0)
            )
            found = better or (agrees and facts.objective is not None)
            if enum.objective is None and facts.objective is None and facts.node_limit:
                # every combination enumerated and none passes: proven, however short the
                # search stopped
                facts.enumeration["closes"] = True
                facts.certificate = "proven"
            if found and (facts.node_limit or facts.gap):
                # the search stopped short of its proof (node limit, gap): every combination
                # was enumerated and checked, so the optimum is known: reported, and said
                # (adopted where it is not the search's own answer)
                facts.enumeration["adopted"] = bool(better)
                facts.enumeration["closes"] = True
                facts.search_objective = facts.objective
                if better:
                    combo = enum.combo
                    search.best = _Best(enum.objective, combo, layout.changes_of(combo))
                    facts.parts = layout.parts_by_name(combo)
                    facts.objective = enum.objective
                    if layout.catalogue.has_prices:
                        facts.price = layout.price_of(combo)
                facts.bound = facts.objective
                facts.gap = facts.proven_gap = 0.0
                facts.certificate = "proven"
    if search.exact is not None:
        return _curve_answer(redesign, problem, options, search, facts, t0)
    if search.best is not None:
        combo, E = search.best.combo, search.best.E
    else:  # nothing feasible: report the rounded design (its result says what fails)
        node = layout.node(problem.allowed_parts)
        combo = tuple(p[0] for p in node)
        if rounded.get("parts"):
            names = layout.catalogue.names
            by_mount = rounded["parts"]
            mount_names = layout.space.system.mount_names
            combo = tuple(names.index(by_mount[mount_names[g[0]]]) for g in layout.groups)
        E = layout.changes_of(combo)
    leaf = problem.replace(allowed_parts=tuple((p,) for p in combo))
    result = leaf.variant_impl.solve(redesign, leaf, options, np.atleast_2d(E), multistart)
    return with_parts(stopped_short(result, facts), layout, combo, facts)


def _curve_answer(
    redesign: Redesign,
    problem: RedesignProblem,
    options: SolverOptions,
    search: _Search,
    facts: SearchFacts,
    t0: float,
) -> OptimizationResult:
    """A curve-part search's result: its best combination evaluated exactly again (or, where
    none passed, the first with an equilibrium, its result saying what it fails)."""
    from mountopt.errors import NoEquilibriumError
    from mountopt.optimize.curve_parts import curve_result

    assert search.exact is not None
    layout = search.layout
    facts.exact = search.exact.facts()  # the search's own evaluations
    if search.best is not None:  # evaluated already, unless the enumeration found it
        leaf = search.checked.get(search.best.combo) or search.exact(search.best.combo)
    else:
        node = layout.node(problem.allowed_parts)
        leaf = None
        for combo in itertools.product(*node):
            leaf = search.exact(combo)
            if leaf.design is not None:
                break
        if leaf is None or leaf.design is None:
            raise NoEquilibriumError(
                "no combination of parts carries every load case: "
                + ("; ".join(leaf.violations) if leaf is not None else "no candidates")
            )
    result = curve_result(redesign, problem, options, leaf, facts.time_s, t0)
    return with_parts(stopped_short(result, facts), layout, leaf.combo, facts)


def stopped_short(result: OptimizationResult, facts: SearchFacts) -> OptimizationResult:
    """``gap_not_reached`` (not a success) for a search that stopped before its proof: its
    best set checked but not within the gap asked, or - at the node limit, with no set found
    and no enumeration to close it - no set at all: the design reported (the first
    combination, or relax-and-round's) fails, but that proves nothing of the others."""
    unproven_none = facts.objective is None and facts.node_limit and facts.certificate != "proven"
    if (result.success and not reached_gap(facts)) or unproven_none:
        return result.with_facts(status=st.GAP_NOT_REACHED, success=False)
    return result


def reached_gap(facts: SearchFacts) -> bool:
    """Whether a search's best set is within the gap asked of its lower bound (its own
    bound: the relaxations' where it used them); True where it found none (its status is
    then the final solve's)."""
    if facts.objective is None or facts.gap is None:
        return True
    return facts.gap <= facts.gap_asked + VALUE_RTOL


def with_parts(
    result: OptimizationResult, layout: CatalogueLayout, combo: Sequence[int], facts: SearchFacts
) -> OptimizationResult:
    """The result with its mounts as the parts (their names, exact rates and loss factors)
    and the search's facts; its message says what the search proved."""
    import dataclasses

    from mountopt.optimize import summary

    system = layout.system_of(combo, result.design.system)
    design = dataclasses.replace(result.design, system=system)
    out = result.with_facts(design=design, catalogue=facts.to_dict())
    message = summary.message(out.problem, out.status, out.facts)
    return out.with_facts(message=message)
