"""The redesign NLP for IPOPT, built once and solved many times.

Variables: the normalised design changes ``E`` and, for every eigenproblem in the model, a
lifted eigenpair block ``(V, mu)``. With ``M = L L^T`` and a fixed scale ``s``,
``A(E) = L^-1 K(E) L^-T / s`` is symmetric with eigenvalues of order one, and the block's
equality constraints are the upper triangles of

    V^T V = I          and          V^T A(E) V = diag(mu)

(21 + 21 equations for 36 + 6 unknowns: square, no redundancy). Their solutions are exactly
the orthonormal eigenvector sets of ``A(E)``; ``mu`` are its eigenvalues, so the natural
frequencies are ``f_i = sqrt(s mu_i) / (2 pi)``. Everything is smooth, and CasADi gives IPOPT
exact first and second derivatives. The paper's penalties are symmetric in the eigenvalues,
so no mode ordering is needed. Blocks start from ``numpy.linalg.eigh`` of ``A`` at the start
design.

Changing data (band edges, weights, dead band, margin, constraint limits) are NLP parameters,
and the variable bounds are per solve, so one build serves a whole sweep.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import signal
import threading
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from mountopt.errors import DesignError
from mountopt.optimize.design import DesignSpace
from mountopt.optimize.penalties import band_bump
from mountopt.optimize.status import from_ipopt

__all__ = [
    "VARIANTS",
    "EigenBlock",
    "NLPConstraint",
    "NLPContext",
    "RawSolve",
    "RedesignNLP",
    "default_ipopt_options",
    "frequency_scale",
]

VARIANTS = ("penalty", "clear-band")
OBJECTIVES = ("sum_squares", "size_penalty")
TWO_PI = 2.0 * math.pi
#: clear-band keeps frequencies this far (Hz) beyond ``band +- margin``, so that the
#: independent eigh check of the final design holds strictly, not just to IPOPT's tolerance.
CLEARANCE_GUARD_HZ = 1e-3
MU_FLOOR = 1e-6


def default_ipopt_options() -> dict[str, Any]:
    """IPOPT settings: quiet, exact Hessian, tight feasibility (the eigen equations)."""
    return {
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "print_time": False,
        "ipopt.tol": 1e-8,
        "ipopt.constr_viol_tol": 1e-8,
        "ipopt.acceptable_tol": 1e-6,
        "ipopt.acceptable_constr_viol_tol": 1e-7,
        "ipopt.acceptable_iter": 10,
        "ipopt.max_iter": 1000,
        "ipopt.hessian_approximation": "exact",
        # adaptive barrier update: fewer iterations than monotone in all four V-6 cases
        # measured (median over 40 starts: 9 vs 10, 13 vs 16, 10 vs 12, 13.5 vs 17.5)
        "ipopt.mu_strategy": "adaptive",
    }


def frequency_scale(system_frequencies_hz: Sequence[float]) -> float:
    """``s = (2 pi f_ref)^2`` with ``f_ref`` the geometric mean of the start frequencies."""
    f = np.asarray(system_frequencies_hz, dtype=float)
    f_ref = float(np.exp(np.mean(np.log(np.clip(f, 1e-3, None)))))
    return (TWO_PI * f_ref) ** 2


@contextlib.contextmanager
def _ctrl_c_after_solve():
    """Let Ctrl-C stop the program, not just the solve.

    CasADi turns a KeyboardInterrupt during IPOPT into a failed solve
    (``NonIpopt_Exception_Thrown``) and carries on. Here a SIGINT during the solve only sets
    a flag; once IPOPT returns, KeyboardInterrupt is raised as the user expects.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    hit: list[int] = []
    previous = signal.getsignal(signal.SIGINT)
    if previous is not signal.default_int_handler:  # someone else handles SIGINT: leave it
        yield
        return
    signal.signal(signal.SIGINT, lambda signum, frame: hit.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if hit:
        raise KeyboardInterrupt


def _triu(m: Any) -> Any:
    import casadi as ca

    n = m.shape[0]
    return ca.vertcat(*[m[i, j] for i in range(n) for j in range(i, n)])


@dataclass
class EigenBlock:
    """A lifted symmetric eigenproblem ``A(E) V = V diag(mu)`` inside the NLP."""

    name: str
    A: Any  # 6x6 CasADi expression of E (and parameters)
    V: Any  # 6x6 symbols
    mu: Any  # 6 symbols
    A_function: Any  # casadi.Function (E, p) -> A, for the start guess
    scale: float

    @property
    def variables(self) -> Any:
        import casadi as ca

        return ca.vertcat(ca.vec(self.V), self.mu)

    def residuals(self) -> Any:
        import casadi as ca

        n = self.V.shape[0]
        orth = _triu(self.V.T @ self.V - ca.DM.eye(n))
        eig = _triu(self.V.T @ self.A @ self.V - ca.diag(self.mu))
        return ca.vertcat(orth, eig)

    def frequencies(self) -> Any:
        """Natural frequencies (Hz) of the block as an expression (ordered as ``mu``).

        While IPOPT iterates, ``mu`` is a free variable and may pass zero; a smooth positive
        floor ``(mu + sqrt(mu^2 + d^2)) / 2`` (``d = 1e-6``) keeps ``sqrt`` and its
        derivatives finite. For real eigenvalues (``mu`` ~ 0.1-10) it changes ``f`` by
        ~1e-13 relative; the final check uses eigh anyway.
        """
        import casadi as ca

        floor = 0.5 * (self.mu + ca.sqrt(self.mu**2 + MU_FLOOR**2))
        return ca.sqrt(self.scale * floor) / TWO_PI

    def start(self, E0: np.ndarray, p: np.ndarray) -> np.ndarray:
        a = np.array(self.A_function(E0, p))
        mu, v = np.linalg.eigh(0.5 * (a + a.T))
        return np.concatenate([v.ravel(order="F"), mu])


class NLPContext:
    """What a constraint sees while the NLP is built: symbols, blocks and parameters."""

    def __init__(self, space: DesignSpace, scale: float) -> None:
        import casadi as ca

        self.space = space
        self.scale = scale
        self.E = ca.SX.sym("E", space.size)
        chol = np.linalg.cholesky(space.system.mass_matrix())
        self.Linv = np.linalg.inv(chol)
        self.blocks: list[EigenBlock] = []
        self.variables: list[tuple[Any, Any]] = []  # (symbols, start(E0, p) -> array)
        self.pending_equalities: list[Any] = []  # equations g = 0 of lifted variables
        self.size: Any = None  # S(E), set by RedesignNLP before constraints are built
        self._params: dict[str, tuple[Any, float]] = {}

    def parameter(self, name: str, default: float = 0.0) -> Any:
        """A named NLP parameter (set per solve); the same symbol for the same name."""
        import casadi as ca

        if name not in self._params:
            self._params[name] = (ca.SX.sym(name), float(default))
        return self._params[name][0]

    @property
    def parameter_names(self) -> list[str]:
        return list(self._params)

    @property
    def p(self) -> Any:
        import casadi as ca

        return ca.vertcat(*[sym for sym, _ in self._params.values()])

    def parameter_defaults(self) -> dict[str, float]:
        return {k: d for k, (_, d) in self._params.items()}

    def add_eigen_block(self, stiffness: Any, name: str) -> EigenBlock:
        """Lift ``K u = lambda M u`` for a stiffness expression ``K(E)`` into the NLP."""
        import casadi as ca

        Linv = ca.DM(self.Linv)
        A = Linv @ stiffness @ Linv.T / self.scale
        A = 0.5 * (A + A.T)
        k = len(self.blocks)
        block = EigenBlock(
            name=name,
            A=A,
            V=ca.SX.sym(f"V{k}", 6, 6),
            mu=ca.SX.sym(f"mu{k}", 6),
            A_function=None,
            scale=self.scale,
        )
        self.blocks.append(block)
        return block

    def add_variables(self, name: str, n: int, start: Any) -> Any:
        """New NLP variables (free, ``n`` of them); ``start(E0, p)`` gives their start values."""
        import casadi as ca

        sym = ca.SX.sym(name, n)
        self.variables.append((sym, start))
        return sym

    def mu_of(self, frequency_hz: Any) -> Any:
        """Scaled eigenvalue of a frequency (Hz): ``(2 pi f)^2 / s``."""
        return (TWO_PI * frequency_hz) ** 2 / self.scale


class NLPConstraint(Protocol):
    """Something that adds constraints ``lb <= g <= ub`` (numbers) to the NLP."""

    name: str

    def build(self, ctx: NLPContext) -> Iterable[tuple[Any, float, float]]: ...


class BandClearance:
    """Every frequency of the given blocks outside ``[f_lo - margin, f_hi + margin]``.

    Smooth form, per eigenvalue: ``(mu_i - mu_lo)(mu_i - mu_hi) >= 0``.
    """

    name = "band_clearance"

    def __init__(self, blocks: Sequence[EigenBlock] | None = None) -> None:
        self._blocks = blocks

    def build(self, ctx: NLPContext) -> Iterable[tuple[Any, float, float]]:
        import casadi as ca

        lo = ctx.parameter("f_lo")
        hi = ctx.parameter("f_hi")
        margin = ctx.parameter("margin")
        mu_lo = ctx.mu_of(ca.fmax(lo - margin - CLEARANCE_GUARD_HZ, 0.0))
        mu_hi = ctx.mu_of(hi + margin + CLEARANCE_GUARD_HZ)
        for block in self._blocks or ctx.blocks[:1]:
            for i in range(6):
                yield (block.mu[i] - mu_lo) * (block.mu[i] - mu_hi), 0.0, math.inf


@dataclass(frozen=True)
class RawSolve:
    """One IPOPT run, before the independent check."""

    E: np.ndarray
    x: np.ndarray
    nlp_frequencies_hz: np.ndarray  # main block, sorted
    block_frequencies_hz: tuple[np.ndarray, ...]
    objective: float
    status: str
    return_status: str
    iterations: int
    solve_time_s: float
    max_constraint_violation: float
    evaluations: int = 0  # objective evaluations (IPOPT's n_call_nlp_f)
    start_parameters: Mapping[str, float] = dataclasses.field(default_factory=dict)


class RedesignNLP:
    """The NLP of a redesign, built once for a design space, variant and constraint set.

    Parameters
    ----------
    space : DesignSpace
        Free parameters, scales and (default) bounds.
    variant : {"penalty", "clear-band"}
        ``penalty``: minimise ``a F + b S`` (the paper). ``clear-band``: minimise the size of
        change subject to every frequency outside the band (plus ``margin``).
    objective : {"sum_squares", "size_penalty"}
        clear-band's measure of change: ``sum E^2`` or the dead-banded ``S``.
    deadband : bool
        Build the dead band of ``S`` (slack variables ``t >= |E| - A``, ``t >= 0``); without
        it ``S = sum E^2`` (``A = 0``), with fewer variables.
    constraints : sequence
        Extra :class:`NLPConstraint` objects (issue-7 criteria, robustness corners, ...).
    hessian : {"exact", "limited-memory"}
    ipopt_options : mapping, optional
        Overrides of :func:`default_ipopt_options` (``ipopt.`` prefix as in CasADi).
    """

    def __init__(
        self,
        space: DesignSpace,
        variant: str = "penalty",
        *,
        objective: str = "sum_squares",
        deadband: bool = False,
        constraints: Sequence[NLPConstraint] = (),
        hessian: str = "exact",
        ipopt_options: Mapping[str, Any] | None = None,
        scale: float | None = None,
        verbose: bool = False,
    ) -> None:
        import casadi as ca

        from mountopt.analysis.modal import natural_frequencies

        if variant not in VARIANTS:
            from mountopt.errors import did_you_mean

            raise DesignError(f"unknown variant {variant!r}" + did_you_mean(variant, VARIANTS))
        if objective not in OBJECTIVES:
            from mountopt.errors import did_you_mean

            raise DesignError(
                f"unknown objective {objective!r}" + did_you_mean(objective, OBJECTIVES)
            )
        if hessian not in ("exact", "limited-memory"):
            raise DesignError(f"hessian must be 'exact' or 'limited-memory', got {hessian!r}")
        self.space = space
        self.variant = variant
        self.objective_kind = objective
        self.deadband = bool(deadband)
        t_build = time.perf_counter()
        f0 = natural_frequencies(space.system)
        self.scale = float(scale) if scale is not None else frequency_scale(f0)
        ctx = NLPContext(space, self.scale)
        self.context = ctx
        E = ctx.E
        n = space.size
        main = ctx.add_eigen_block(space.stiffness_matrix(E), "design")

        # Register the core parameters first, in a fixed order.
        f_lo, f_hi = ctx.parameter("f_lo", 0.0), ctx.parameter("f_hi", 0.0)
        a, b = ctx.parameter("a", 1.0), ctx.parameter("b", 1.0)
        dead = ctx.parameter("deadband", 0.0)
        ctx.parameter("margin", 0.0)

        slack = ca.SX.sym("t", n) if self.deadband else ca.SX(0, 1)
        size = ca.sumsqr(slack) if self.deadband else ca.sumsqr(E)
        ctx.size = size  # S(E), for constraints on the size of change
        # penalty: epigraph variables z_i >= max(p(f_i), 0), F = 2 sum z_i^2 (see band_bump)
        bump = ca.SX.sym("z", 6) if variant == "penalty" else ca.SX(0, 1)

        g_parts: list[Any] = []
        lbg: list[float] = []
        ubg: list[float] = []

        def add(expr: Any, lo: float, hi: float) -> None:
            g_parts.append(expr)
            m = expr.shape[0]
            lbg.extend([lo] * m)
            ubg.extend([hi] * m)

        if self.deadband:
            # t_j >= |E_j| - A and t_j >= 0 (bound): at the optimum t_j = max(|E_j| - A, 0)
            add(slack - E + dead, 0.0, math.inf)
            add(slack + E + dead, 0.0, math.inf)

        extra = list(constraints)
        if variant == "clear-band":
            extra.insert(0, BandClearance([main]))
            objective_expr = size if objective == "size_penalty" else ca.sumsqr(E)
        else:
            self._bump_expr = band_bump(main.frequencies(), f_lo, f_hi)
            add(bump - self._bump_expr, 0.0, math.inf)
            objective_expr = a * 2.0 * ca.sumsqr(bump) + b * size

        self.constraint_rows: list[tuple[str, int, int]] = []
        for con in extra:
            start = len(lbg)
            for expr, lo, hi in con.build(ctx):
                add(ca.vertcat(expr), lo, hi)
            self.constraint_rows.append((con.name, start, len(lbg)))

        for eq in ctx.pending_equalities:
            add(eq, 0.0, 0.0)
        # eigen equations of every block (blocks may have been added by constraints)
        self.eigen_rows = len(lbg)
        for block in ctx.blocks:
            add(block.residuals(), 0.0, 0.0)
            block.A_function = ca.Function(f"A_{block.name}", [E, ctx.p], [block.A])

        self.constraints = extra
        x = ca.vertcat(
            E, slack, bump, *[blk.variables for blk in ctx.blocks], *[v for v, _ in ctx.variables]
        )
        self._n = n
        self._n_slack = int(slack.shape[0])
        self._n_bump = int(bump.shape[0])
        self.n_variables = int(x.shape[0])
        self.n_constraints = len(lbg)
        self._lbg = np.array(lbg)
        self._ubg = np.array(ubg)
        opts = default_ipopt_options()
        if hessian == "limited-memory":
            opts["ipopt.hessian_approximation"] = "limited-memory"
        if verbose:
            opts.update({"ipopt.print_level": 5, "print_time": True, "ipopt.sb": "no"})
        opts.update(dict(ipopt_options or {}))
        nlp = {"x": x, "f": objective_expr, "g": ca.vertcat(*g_parts), "p": ctx.p}
        self.solver = ca.nlpsol("mountopt_redesign", "ipopt", nlp, opts)
        self._freq_functions = [
            ca.Function(f"f_{blk.name}", [x], [blk.frequencies()]) for blk in ctx.blocks
        ]
        self._defaults = ctx.parameter_defaults()
        self.build_time_s = time.perf_counter() - t_build

    @property
    def parameter_names(self) -> list[str]:
        return self.context.parameter_names

    def parameter_vector(self, values: Mapping[str, float]) -> np.ndarray:
        unknown = set(values) - set(self._defaults)
        if unknown:
            raise DesignError(f"unknown NLP parameters: {sorted(unknown)}")
        merged = {**self._defaults, **{k: float(v) for k, v in values.items()}}
        return np.array([merged[k] for k in self.parameter_names])

    def start_vector(
        self, E0: np.ndarray, values: Mapping[str, float]
    ) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
        """Start point ``x0`` and parameter vector ``p`` for a start design ``E0``.

        Constraints may set parameters from the start design's modes (``start_parameters``,
        e.g. which mode is the bounce mode); those are returned too.
        """
        values = dict(values)
        p = self.parameter_vector(values)
        blocks = [blk.start(E0, p) for blk in self.context.blocks]
        V0 = blocks[0][:36].reshape(6, 6, order="F")
        mu0 = blocks[0][36:]
        per_start: dict[str, float] = {}
        for con in self.constraints:
            hook = getattr(con, "start_parameters", None)
            if hook is not None:
                per_start.update(hook(self, E0, V0, mu0))
        if per_start:
            values.update(per_start)
            p = self.parameter_vector(values)
        parts = [np.asarray(E0, dtype=float)]
        if self._n_slack:
            deadband = float(values.get("deadband", 0.0))
            parts.append(np.maximum(np.abs(E0) - deadband, 0.0) + 1e-3)
        if self._n_bump:
            f0 = np.sqrt(self.scale * np.clip(mu0, 0.0, None)) / TWO_PI
            lo, hi = float(values.get("f_lo", 0.0)), float(values.get("f_hi", 0.0))
            parts.append(np.maximum(band_bump(f0, lo, hi), 0.0) + 1e-3)
        parts.extend(blocks)
        parts.extend(
            np.asarray(start(E0, p), dtype=float).ravel() for _, start in self.context.variables
        )
        return np.concatenate(parts), p, per_start

    def solve(
        self,
        E0: Sequence[float] | np.ndarray | None = None,
        values: Mapping[str, float] | None = None,
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
    ) -> RawSolve:
        """Run IPOPT from the normalised start ``E0`` (default: no change)."""
        n = self._n
        E0 = np.zeros(n) if E0 is None else np.asarray(E0, dtype=float)
        lower = self.space.lower if lower is None else np.asarray(lower, dtype=float)
        upper = self.space.upper if upper is None else np.asarray(upper, dtype=float)
        E0 = np.clip(E0, lower, upper)
        x0, p, per_start = self.start_vector(E0, dict(values or {}))
        lbx = np.full(self.n_variables, -np.inf)
        ubx = np.full(self.n_variables, np.inf)
        lbx[:n], ubx[:n] = lower, upper
        lbx[n : n + self._n_slack + self._n_bump] = 0.0
        t0 = time.perf_counter()
        with _ctrl_c_after_solve():
            sol = self.solver(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=self._lbg, ubg=self._ubg)
        elapsed = time.perf_counter() - t0
        stats = self.solver.stats()
        x = np.array(sol["x"]).ravel()
        g = np.array(sol["g"]).ravel()
        viol = float(np.max(np.concatenate([[0.0], self._lbg - g, g - self._ubg]), initial=0.0))
        freqs = tuple(np.sort(np.array(fn(x)).ravel()) for fn in self._freq_functions)
        ret = str(stats.get("return_status", "unknown"))
        return RawSolve(
            E=x[:n].copy(),
            x=x,
            nlp_frequencies_hz=freqs[0],
            block_frequencies_hz=freqs,
            objective=float(sol["f"]),
            status=from_ipopt(ret),
            return_status=ret,
            iterations=int(stats.get("iter_count", 0)),
            evaluations=int(stats.get("n_call_nlp_f", 0)),
            solve_time_s=elapsed,
            max_constraint_violation=viol,
            start_parameters=per_start,
        )
