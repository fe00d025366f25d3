"""The redesign NLP for IPOPT, built once per problem structure and solved many times.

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

Changing data (band edges, weights, dead band, margin, limits) are NLP parameters
(:mod:`mountopt.optimize.parameters`) and the variable bounds are per solve, so one build
serves a whole sweep. Criteria add their rows through :class:`NLPContext`.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import math
import signal
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mountopt.errors import DesignError
from mountopt.model import eigen
from mountopt.model.design import DesignSpace
from mountopt.optimize.criterion import Criterion
from mountopt.optimize.options import HESSIANS, SolverOptions
from mountopt.optimize.parameters import (
    DEADBAND,
    F_HI,
    F_LO,
    MARGIN,
    WEIGHT_A,
    WEIGHT_B,
    NLPParameter,
    ParameterValues,
)
from mountopt.optimize.problem import RedesignProblem
from mountopt.optimize.status import from_ipopt

log = logging.getLogger("mountopt")
#: Design variables from which a build takes about a second or more (about 75 mounts with
#: every group free: 100 mounts take 1.8 s, 1000 mounts 19 s; bench case 11).
LONG_BUILD_VARIABLES = 500

__all__ = [
    "HESSIANS",
    "EigenBlock",
    "NLPContext",
    "RawSolve",
    "RedesignNLP",
    "StartPoint",
    "default_ipopt_options",
    "frequency_scale",
]

MU_FLOOR = 1e-6
#: Above this many mounts the stiffness matrix is lifted into the NLP (see
#: :meth:`NLPContext.stiffness`).
LIFT_MOUNTS = 8


def default_ipopt_options() -> dict[str, Any]:
    """IPOPT settings: quiet, exact Hessian, tight feasibility (the eigen equations)."""
    return {
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "print_time": False,
        # an evaluation that gives NaN (far outside any sane design) is a failed step IPOPT
        # handles by backtracking: not a message for the user
        "show_eval_warnings": False,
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


def frequency_scale(system_frequencies_hz: Any) -> float:
    """``s = (2 pi f_ref)^2`` with ``f_ref`` the geometric mean of the start frequencies."""
    f = np.asarray(system_frequencies_hz, dtype=float)
    f_ref = float(np.exp(np.mean(np.log(np.clip(f, 1e-3, None)))))
    return float(eigen.eigenvalue_of_hz(f_ref))


@contextlib.contextmanager
def _ctrl_c_after_solve():
    """Let Ctrl-C (and SIGTERM from the CLI) stop the program, not just the solve.

    CasADi turns a KeyboardInterrupt during IPOPT into a failed solve
    (``NonIpopt_Exception_Thrown``) and carries on. Here a SIGINT, or a SIGTERM whose handler
    raises KeyboardInterrupt (the CLI's), during the solve only sets a flag; once IPOPT
    returns, KeyboardInterrupt is raised as the user expects. Other handlers are left alone.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    hit: list[int] = []
    previous = {
        sig: signal.getsignal(sig)
        for sig in (signal.SIGINT, signal.SIGTERM)
        if signal.getsignal(sig) is signal.default_int_handler
    }
    for sig in previous:
        signal.signal(sig, lambda signum, frame: hit.append(signum))
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if hit:
        raise KeyboardInterrupt


def _ctrl_c_as_keyboard_interrupt(method: Callable) -> Callable:
    """A Ctrl-C that lands inside a CasADi call outside IPOPT (building a start, converting
    a result to numpy) leaves SWIG's wrapper with an exception set, and Python raises
    ``SystemError`` with the KeyboardInterrupt as its context: raise the KeyboardInterrupt
    the user expects (seen in CI, once in four runs of the Ctrl-C test)."""

    @functools.wraps(method)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return method(*args, **kwargs)
        except SystemError as exc:
            if isinstance(exc.__context__, KeyboardInterrupt):
                raise KeyboardInterrupt from None
            raise

    return wrapper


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
    scale: float
    A_function: Any = None  # casadi.Function (E, p, *lifted) -> A, for the start guess
    #: start values of the lifted variables ``A`` depends on (an equilibrium), ``(E0, p)``
    A_lifted: tuple[Callable[[np.ndarray, np.ndarray], np.ndarray], ...] = ()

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
        return ca.sqrt(self.scale * floor) / eigen.TWO_PI

    def start(self, E0: np.ndarray, p: np.ndarray) -> np.ndarray:
        lifted = [np.asarray(start(E0, p), dtype=float) for start in self.A_lifted]
        mu, v = np.linalg.eigh(np.array(self.A_function(E0, p, *lifted)))
        return np.concatenate([v.ravel(order="F"), mu])


@dataclass(frozen=True)
class StartPoint:
    """A start design and the main block's eigenpairs there (for ``start_parameters``)."""

    E: np.ndarray
    V: np.ndarray  # whitened eigenvectors (columns) of the main block at E
    mu: np.ndarray  # their scaled eigenvalues
    linv: np.ndarray
    scale: float
    blocks: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)  # all, by name

    @property
    def frequencies_hz(self) -> np.ndarray:
        return eigen.hz(self.scale * self.mu)

    @property
    def shares(self) -> np.ndarray:
        """Energy fractions ``(6 DOF, 6 lifted columns)`` at the start."""
        return eigen.whitened_shares(self.V, self.linv)

    def block_shares(self, name: str) -> np.ndarray:
        """Energy fractions of another lifted block's columns at the start."""
        return eigen.whitened_shares(self.blocks[name][0], self.linv)


class NLPContext:
    """What a criterion sees while the NLP is built: symbols, lifted blocks and parameters."""

    def __init__(self, space: DesignSpace, scale: float) -> None:
        import casadi as ca

        self.space = space
        self.scale = scale
        self.E = ca.SX.sym("E", space.size)
        self.linv = eigen.whitening(space.system.mass_matrix())
        self.blocks: list[EigenBlock] = []
        self.variables: list[tuple[Any, Callable[[np.ndarray, np.ndarray], np.ndarray]]] = []
        self.equalities: list[Any] = []
        self.extra_rows: list[tuple[Any, float, float]] = []
        self.size: Any = None  # S(E), set by RedesignNLP before the criteria are built
        self.problem: Any = None  # the RedesignProblem being built
        self.response_form = SolverOptions.default("response_form")
        self._params: dict[NLPParameter, Any] = {}
        self._mode_frequencies: Any = None
        self._derived: list[Callable[[Any], Mapping[NLPParameter, Any]]] = []
        self._responses: dict[Any, Any] = {}
        self._names: dict[str, int] = {}
        self._stiffness: Any = None
        self.lifted: tuple[Any, Any] | None = None

    @property
    def system(self) -> Any:
        return self.space.system

    @property
    def main(self) -> EigenBlock:
        """The eigen block of the design itself."""
        return self.blocks[0]

    def parameter(self, handle: NLPParameter) -> Any:
        """The symbol of an NLP parameter (the same symbol for the same handle)."""
        import casadi as ca

        if handle not in self._params:
            self._params[handle] = ca.SX.sym(handle.name, handle.size)
        return self._params[handle]

    @property
    def parameters(self) -> list[NLPParameter]:
        return list(self._params)

    @property
    def p(self) -> Any:
        import casadi as ca

        return ca.vertcat(*self._params.values())

    def unique_name(self, prefix: str) -> str:
        """``prefix0``, ``prefix1``, ...: deterministic names for a block's symbols."""
        k = self._names.get(prefix, 0)
        self._names[prefix] = k + 1
        return f"{prefix}{k}"

    def value_in(self, p: np.ndarray, handle: NLPParameter) -> np.ndarray:
        """The slice of a parameter vector ``p`` that holds ``handle``."""
        start = 0
        for h in self._params:
            if h == handle:
                return np.asarray(p[start : start + h.size], dtype=float)
            start += h.size
        raise KeyError(handle.name)

    def add_derived_values(self, fn: Callable[[Any], Mapping[NLPParameter, Any]]) -> None:
        """Register ``fn(problem) -> {handle: value}``: parameter values computed from each
        solve's problem (e.g. a response grid's frequencies and loads)."""
        self._derived.append(fn)

    def derived_values(self, problem: Any) -> dict[NLPParameter, Any]:
        out: dict[NLPParameter, Any] = {}
        for fn in self._derived:
            out.update(fn(problem))
        return out

    def response(self, settings: Any) -> Any:
        """The forced response on ``settings``'s grid (one block per grid), in the form
        :attr:`response_form` resolves to."""
        from mountopt.optimize.response_block import ResponseBlock

        # frequencies, loads and rates are parameters: one block per grid size and excitation
        key = (settings.axis, settings.points, settings.excitation)
        if key not in self._responses:
            self._responses[key] = ResponseBlock(self, settings, self.response_form)
        return self._responses[key]

    def parameter_vector(self, values: ParameterValues) -> np.ndarray:
        unknown = [h.name for h in values if h not in self._params]
        if unknown:
            raise DesignError(f"unknown NLP parameters: {sorted(unknown)}")
        parts = [h.vector(values[h]) for h in self._params]
        return np.concatenate(parts) if parts else np.zeros(0)

    def stiffness(self) -> Any:
        """``K(E)`` for the NLP's rows: the expression itself, or, for more than
        :data:`LIFT_MOUNTS` mounts, 21 lifted variables (its upper triangle, scaled) with
        ``K(E) = K`` as equations.

        Why: every entry of ``K`` depends on every mount, so without the lifting every design
        variable couples through the eigen equations to every other, the Hessian's colouring
        needs a colour per variable and the build grows with the square of the mounts (0.4 s
        at 4, 1.2 s at 32, 4.5 s at 100 mounts). Lifted, the design variables enter only
        ``K(E) = K`` (second derivatives block-diagonal by mount) and it grows linearly
        (0.6 s at 32, 4.3 s at 300). Below the threshold the direct form is kept: on the V-6
        it converges in fewer iterations (median 9 against 14 for clear-band).

        With force-deflection curves it is the tangent stiffness at the operating point's
        equilibrium, lifted (:func:`~mountopt.optimize.operating.operating_stiffness`).
        """
        if self._stiffness is not None:
            return self._stiffness
        if self.space.system.has_curves:
            from mountopt.optimize.operating import operating_stiffness

            self._stiffness = operating_stiffness(self)
            return self._stiffness
        if len(self.space.system.mounts) <= LIFT_MOUNTS:
            self._stiffness = self.space.stiffness_matrix(self.E)
            return self._stiffness
        return self._lift_stiffness()

    def _lift_stiffness(self) -> Any:
        import casadi as ca

        system = self.space.system
        k0 = system.stiffness_matrix()
        iu = np.triu_indices(6)
        top = float(np.abs(k0).max())
        scale = np.maximum(np.abs(k0[iu]), 1e-3 * top)
        expr = self.space.stiffness_matrix(self.E)
        upper = ca.vertcat(*[expr[i, j] for i, j in zip(*iu, strict=True)])

        def start(E0: np.ndarray, p: np.ndarray) -> np.ndarray:
            return self.space.stiffness_matrix(E0)[iu] / scale  # numpy, the same assembly

        k = self.add_variables("k", 21, start)
        self.add_equalities(upper / ca.DM(scale) - k)
        self.lifted = (k, upper / ca.DM(scale))  # for start values: k as a function of E
        entries = k * ca.DM(scale)
        K = ca.SX.zeros(6, 6)
        for n_, (i, j) in enumerate(zip(*iu, strict=True)):
            K[i, j] = entries[n_]
            K[j, i] = entries[n_]
        self._stiffness = K
        return K

    def add_eigen_block(self, stiffness: Any, name: str) -> EigenBlock:
        """Lift ``K u = lambda M u`` for a stiffness expression ``K(E)`` into the NLP."""
        import casadi as ca

        k = len(self.blocks)
        block = EigenBlock(
            name=name,
            A=eigen.whiten(stiffness, self.linv, self.scale),
            V=ca.SX.sym(f"V{k}", 6, 6),
            mu=ca.SX.sym(f"mu{k}", 6),
            scale=self.scale,
        )
        self.blocks.append(block)
        return block

    def add_variables(
        self, name: str, n: int, start: Callable[[np.ndarray, np.ndarray], np.ndarray]
    ) -> Any:
        """New free NLP variables; ``start(E0, p)`` gives their start values."""
        import casadi as ca

        sym = ca.SX.sym(name, n)
        self.variables.append((sym, start))
        return sym

    def start_function(
        self,
        name: str,
        exprs: Any,
        variables: list[tuple[Any, Callable[[np.ndarray, np.ndarray], np.ndarray]]],
    ) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
        """``(E0, p) ->`` the expressions at a start, for the start of a variable defined by
        them: the eigen blocks' pairs at their start (eigh at ``E0``) and ``variables`` (lifted
        ones, ``(symbol, start)``) at their own start values.

        The function is built at the first call (when every parameter and block exists) and
        kept: built anew it took 45 ms of every force start."""
        import casadi as ca

        cache: dict[str, Any] = {}

        def at_start(E0: np.ndarray, p: np.ndarray) -> np.ndarray:
            if "fn" not in cache:
                inputs = [self.E, *[b.variables for b in self.blocks], *[v for v, _ in variables]]
                cache["fn"] = ca.Function(name, [*inputs, self.p], [ca.vertcat(*exprs)])
            values = [b.start(E0, p) for b in self.blocks]
            values += [np.asarray(f(E0, p), dtype=float) for _, f in variables]
            return np.asarray(cache["fn"](E0, *values, p), dtype=float).ravel()

        return at_start

    def add_equalities(self, expr: Any) -> None:
        """Equations ``expr = 0`` that define lifted variables (scaled to order one)."""
        self.equalities.append(expr)

    def mu_of(self, frequency_hz: Any) -> Any:
        """Scaled eigenvalue of a frequency (Hz): ``(2 pi f)^2 / s``."""
        return eigen.eigenvalue_of_hz(frequency_hz) / self.scale

    def mode_frequencies(self) -> Any:
        """The main block's frequencies in ascending order (mode 1 first), as expressions.

        The lifted columns are unordered; this adds ``mu_1 <= mu_2 <= ... <= mu_6`` (once),
        which selects the sorted eigenpairs. A crossing of two modes then needs the
        eigenvectors to swap, which IPOPT cannot do smoothly: use it for requirements on a
        mode *number*, and the DOF assignment for requirements on a mode's *kind*.
        """
        if self._mode_frequencies is None:
            mu = self.main.mu
            for i in range(5):
                self.extra_rows.append((mu[i + 1] - mu[i], 0.0, math.inf))
            self._mode_frequencies = self.main.frequencies()
        return self._mode_frequencies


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
    start_parameters: Mapping[NLPParameter, Any] = field(default_factory=dict)


class RedesignNLP:
    """The NLP of a redesign problem's structure, built once.

    Parameters
    ----------
    problem : RedesignProblem
        Its structure (variant, design space, objective, criteria) is built; its data (band,
        weights, ...) are only defaults, every solve passes its own.
    options : SolverOptions, optional
        The options fixed at the build are read from it (the Hessian, IPOPT's settings
        and caps, the response form, compilation); default ``SolverOptions()``.
    scale : float, optional
        The eigenvalue scale ``s`` (default :func:`frequency_scale` of the start design).
    """

    def __init__(
        self,
        problem: RedesignProblem,
        options: SolverOptions | None = None,
        *,
        scale: float | None = None,
    ) -> None:
        import casadi as ca

        options = SolverOptions() if options is None else options
        t_build = time.perf_counter()
        self.problem = problem
        self.options = options
        space = problem.space
        variant = problem.variant_impl
        # a build of several seconds says so (the CLI shows mountopt's INFO log on stderr)
        long_build = space.size >= LONG_BUILD_VARIABLES or variant.long_build(problem)
        log.log(
            logging.INFO if long_build else logging.DEBUG,
            "building the NLP: %d design variables, %d mounts, variant %s ...",
            space.size,
            len(space.system.mounts),
            problem.variant,
        )
        self.space = space
        self.variant = problem.variant
        self.deadband = problem.needs_deadband
        f0 = eigen.hz(
            eigen.eigenvalues(space.system.stiffness_matrix(), space.system.mass_matrix())
        )
        self.scale = float(scale) if scale is not None else frequency_scale(f0)
        ctx = NLPContext(space, self.scale)
        ctx.problem = problem
        ctx.response_form = options.response_form
        self.context = ctx
        E = ctx.E
        n = space.size
        ctx.add_eigen_block(ctx.stiffness(), "design")  # the main block: ctx.main

        # The core parameters first, in a fixed order.
        for handle in (F_LO, F_HI, WEIGHT_A, WEIGHT_B, DEADBAND, MARGIN):
            ctx.parameter(handle)
        dead = ctx.parameter(DEADBAND)

        slack = ca.SX.sym("t", n) if self.deadband else ca.SX(0, 1)
        size = ca.sumsqr(slack) if self.deadband else ca.sumsqr(E)
        ctx.size = size  # S(E), for constraints on the size of change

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

        # the variant's objective, with its rows here and its own variables >= 0 (an
        # epigraph) after the slack
        objective = variant.objective(ctx, add)
        bump = objective.nonnegative if objective.nonnegative is not None else ca.SX(0, 1)
        self._nonnegative_start = objective.start

        self.criteria: tuple[Criterion, ...] = problem.criteria
        self.constraint_rows: list[tuple[str, int, int]] = []
        for criterion in self.criteria:
            start = len(lbg)
            for expr, lo, hi in criterion.build(ctx):
                add(ca.vertcat(expr), lo, hi)
            self.constraint_rows.append((criterion.name, start, len(lbg)))
        for expr, lo, hi in ctx.extra_rows:
            add(ca.vertcat(expr), lo, hi)
        for eq in ctx.equalities:
            add(eq, 0.0, 0.0)
        # eigen equations of every block (blocks may have been added by criteria)
        self.eigen_rows = len(lbg)
        for block in ctx.blocks:
            add(block.residuals(), 0.0, 0.0)
            a_of_e = block.A if ctx.lifted is None else ca.substitute(block.A, *ctx.lifted)
            # lifted variables A still depends on (an operating point's equilibrium) are
            # inputs, at their own start values
            lifted = [(v, f) for v, f in ctx.variables if ca.depends_on(a_of_e, v)]
            block.A_function = ca.Function(
                f"A_{block.name}", [E, ctx.p, *[v for v, _ in lifted]], [a_of_e]
            )
            block.A_lifted = tuple(f for _, f in lifted)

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
        if options.hessian == "limited-memory":
            opts["ipopt.hessian_approximation"] = "limited-memory"
        opts["ipopt.max_iter"] = int(options.max_iter)
        opts["ipopt.max_wall_time"] = float(options.max_wall_time_s)
        if options.verbose:
            opts.update({"ipopt.print_level": 5, "print_time": True, "ipopt.sb": "no"})
        opts.update(dict(options.ipopt_options))
        nlp = {"x": x, "f": objective.expr, "g": ca.vertcat(*g_parts), "p": ctx.p}
        self.compiled = False
        if options.compile is not False:
            from mountopt.optimize.compiled import compiled_nlpsol

            # None: a library from the cache if there is one, else the virtual machine
            self.solver, self.compiled = compiled_nlpsol(
                nlp, opts, options.hessian, build=bool(options.compile)
            )
        else:
            self.solver = ca.nlpsol("mountopt_redesign", "ipopt", nlp, opts)
        self._freq_functions = [
            ca.Function(f"f_{blk.name}", [x], [blk.frequencies()]) for blk in ctx.blocks
        ]
        self._x, self._p = x, ctx.p
        self._grid_measure_functions: dict[Any, Any] = {}
        self.build_time_s = time.perf_counter() - t_build
        log.log(
            logging.INFO if long_build else logging.DEBUG,
            "built the NLP in %.1f s",
            self.build_time_s,
        )

    def values_for(self, problem: Any) -> ParameterValues:
        """Every NLP parameter's value for a problem: its data plus what blocks derive."""
        return problem.parameter_values().updated(self.context.derived_values(problem))

    def grid_measure_function(self, settings: Any) -> Any:
        """``(x, p) -> `` the squared measure at every grid point from the NLP's lifted
        response (explicit, for the check: a vector's semi-axis, not its epigraph variable).

        Built once per block and measure (every start's check calls it: built anew it took
        60-130 ms of each)."""
        import casadi as ca

        key = (
            settings.axis,
            settings.points,
            settings.excitation,
            settings.measure,
            settings.mount,
            settings.point,
        )
        cache = self._grid_measure_functions
        if key not in cache:
            block = self.context.response(settings)
            expr = ca.vertcat(*block.grid_values(settings))
            cache[key] = ca.Function(
                "grid_measure", [self._x, self._p], [expr * block.m_scale(settings)]
            )
        return cache[key]

    def start_vector(
        self, E0: np.ndarray, values: ParameterValues
    ) -> tuple[np.ndarray, np.ndarray, dict[NLPParameter, Any]]:
        """Start point ``x0``, parameter vector ``p`` and per-start parameters for ``E0``.

        Criteria may set parameters from the start design's modes (``start_parameters``,
        e.g. which lifted mode is the bounce mode); those are returned too.
        """
        ctx = self.context
        p = ctx.parameter_vector(values)
        blocks = [blk.start(E0, p) for blk in ctx.blocks]
        start = StartPoint(
            E=E0,
            V=blocks[0][:36].reshape(6, 6, order="F"),
            mu=blocks[0][36:],
            linv=ctx.linv,
            scale=self.scale,
            blocks={
                blk.name: (b[:36].reshape(6, 6, order="F"), b[36:])
                for blk, b in zip(ctx.blocks, blocks, strict=True)
            },
        )
        per_start: dict[NLPParameter, Any] = {}
        for criterion in self.criteria:
            per_start.update(criterion.start_parameters(start))
        if per_start:
            values = values.updated(per_start)
            p = ctx.parameter_vector(values)
        parts = [np.asarray(E0, dtype=float)]
        if self._n_slack:
            parts.append(np.maximum(np.abs(E0) - float(values[DEADBAND]), 0.0) + 1e-3)
        if self._n_bump:
            parts.append(np.asarray(self._nonnegative_start(start, values), dtype=float))
        parts.extend(blocks)
        parts.extend(np.asarray(fn(E0, p), dtype=float).ravel() for _, fn in ctx.variables)
        return np.concatenate(parts), p, per_start

    @_ctrl_c_as_keyboard_interrupt
    def solve(
        self,
        E0: np.ndarray | None,
        values: ParameterValues,
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
    ) -> RawSolve:
        """Run IPOPT from the normalised start ``E0`` (default: no change)."""
        n = self._n
        E0 = np.zeros(n) if E0 is None else np.asarray(E0, dtype=float)
        lower = self.space.lower if lower is None else np.asarray(lower, dtype=float)
        upper = self.space.upper if upper is None else np.asarray(upper, dtype=float)
        E0 = np.clip(E0, lower, upper)
        x0, p, per_start = self.start_vector(E0, values)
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
            E=np.clip(x[:n], lower, upper),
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
