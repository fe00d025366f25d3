"""The baseline a user would write instead of mountopt: scipy.optimize on the same problem.

Same design space, same normalised changes, same objective and constraints, same guard
beyond the band edges; eigenvalues from :func:`scipy.linalg.eigh` of the numpy assembly at
every evaluation; gradients by finite differences (scipy's default), as the paper did with
IMSL ZXMIN. Solves are re-checked exactly like mountopt's.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize

from mountopt.model.design import DesignSpace
from mountopt.optimize.criterion import CLEARANCE_GUARD_HZ
from mountopt.optimize.penalties import band_penalty, size_penalty

__all__ = [
    "SCIPY_SCRIPT",
    "BaselineResult",
    "ScipyDERedesign",
    "ScipyForceRedesign",
    "ScipyRedesign",
]

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class BaselineResult:
    E: np.ndarray
    success: bool  # scipy's own flag (checked separately)
    message: str
    iterations: int
    evaluations: int  # objective evaluations, finite differences included
    eigensolutions: int  # eigh calls, all of them
    solve_time_s: float


class ScipyRedesign:
    """clear-band (SLSQP), robust clear-band (SLSQP, one eigh per stiffness corner) and the
    paper's penalty (BFGS) with scipy."""

    def __init__(
        self, space: DesignSpace, band: Sequence[float], robust: float | None = None
    ) -> None:
        self.space = space
        self.lo, self.hi = (float(v) for v in band)
        self.mass = space.system.mass_matrix()
        self.robust = robust
        self.eigh_calls = 0
        # the mountopt NLP's guard, so both methods aim at the same strictly-clear target
        self.w_lo = (TWO_PI * (self.lo - CLEARANCE_GUARD_HZ)) ** 2
        self.w_hi = (TWO_PI * (self.hi + CLEARANCE_GUARD_HZ)) ** 2
        n = len(space.system.mounts)
        self.corners = list(itertools.product([-1.0, 1.0], repeat=n)) if robust else [None]

    def _stiffness(self, E: np.ndarray, corner: Sequence[float] | None) -> np.ndarray:
        if corner is None:
            return self.space.stiffness_matrix(E)
        from mountopt.model.assembly import mount_stiffness_matrices

        positions, rates, angles = self.space.design_arrays(E)
        parts = mount_stiffness_matrices(positions, rates, angles, self.space.system.body.cg)
        return sum((1.0 + c * self.robust) * k for c, k in zip(corner, parts, strict=True))

    def eigenvalues(self, E: np.ndarray, corner: Sequence[float] | None = None) -> np.ndarray:
        self.eigh_calls += 1
        return scipy.linalg.eigh(self._stiffness(E, corner), self.mass, eigvals_only=True)

    def frequencies(self, E: np.ndarray) -> np.ndarray:
        return np.sqrt(np.clip(self.eigenvalues(E), 0.0, None)) / TWO_PI

    def _clearance(self, E: np.ndarray) -> np.ndarray:
        # (lambda - w_lo)(lambda - w_hi) >= 0 per eigenvalue, scaled to order one
        out = [
            (lam - self.w_lo) * (lam - self.w_hi) / self.w_hi**2
            for c in self.corners
            for lam in self.eigenvalues(E, c)
        ]
        return np.array(out)

    def _bounds(self) -> list[tuple[float | None, float | None]]:
        return [
            (None if math.isinf(lo) else lo, None if math.isinf(hi) else hi)
            for lo, hi in zip(self.space.lower, self.space.upper, strict=True)
        ]

    def _timed(self, run: Callable[[], Any]) -> BaselineResult:
        """Run one scipy.optimize.minimize call, timed, counting its eigensolutions."""
        self.eigh_calls = 0
        t0 = time.perf_counter()
        res = run()
        dt = time.perf_counter() - t0
        return BaselineResult(
            res.x,
            bool(res.success),
            str(res.message),
            int(res.nit),
            int(res.nfev),
            self.eigh_calls,
            dt,
        )

    def clear_band(self, E0: np.ndarray, maxiter: int = 500) -> BaselineResult:
        """SLSQP: minimise sum E^2 with every eigenvalue (of every corner) outside the band."""
        return self._timed(
            lambda: scipy.optimize.minimize(
                lambda E: float(E @ E),
                E0,
                method="SLSQP",
                bounds=self._bounds(),
                constraints=[{"type": "ineq", "fun": self._clearance}],
                options={"maxiter": maxiter},
            )
        )

    def penalty(self, E0: np.ndarray, weights: Sequence[float] = (1.0, 0.01)) -> BaselineResult:
        """BFGS on the paper's P = a F + b S."""
        a, b = weights

        def P(E: np.ndarray) -> float:
            F = float(band_penalty(self.frequencies(E), self.lo, self.hi))
            return a * F + b * float(size_penalty(E))

        return self._timed(lambda: scipy.optimize.minimize(P, E0, method="BFGS"))


class ScipyForceRedesign:
    """The force redesign with scipy SLSQP: minimise the peak squared measure over the same
    NLP grid (an epigraph ``z``), ``sum E^2 <= max_size``; the response at each evaluation is
    the numpy batched solve, gradients by finite differences."""

    def __init__(self, problem: Any) -> None:
        from mountopt.optimize.response_block import measure_values

        self.problem = problem
        self.space = problem.space
        self.settings = problem.response_settings()
        self._measure_values = measure_values
        self.evaluations = 0
        m0 = self._measures(np.zeros(self.space.size))
        self.scale = float(m0.max())

    def _measures(self, E: np.ndarray) -> np.ndarray:
        from mountopt.analysis.response import frequency_response

        self.evaluations += 1
        s = self.settings
        r = frequency_response(
            self.space.system_at(E), values=s.values, excitation=s.excitation, **{s.axis: s.range}
        )
        return self._measure_values(r, s)

    def solve(self, E0: np.ndarray, maxiter: int = 300) -> BaselineResult:
        n = self.space.size
        limit = float(self.problem.max_size)
        bounds = [
            (None if math.isinf(lo) else lo, None if math.isinf(hi) else hi)
            for lo, hi in zip(self.space.lower, self.space.upper, strict=True)
        ] + [(0.0, None)]
        z0 = float(self._measures(E0).max()) / self.scale * 1.001
        cons = [
            {"type": "ineq", "fun": lambda v: v[n] - self._measures(v[:n]) / self.scale},
            {"type": "ineq", "fun": lambda v: limit - float(v[:n] @ v[:n])},
        ]
        self.evaluations = 0
        t0 = time.perf_counter()
        res = scipy.optimize.minimize(
            lambda v: v[n],
            np.concatenate([E0, [z0]]),
            method="SLSQP",
            bounds=bounds,
            constraints=cons,
            options={"maxiter": maxiter},
        )
        dt = time.perf_counter() - t0
        return BaselineResult(
            res.x[:n], bool(res.success), str(res.message), int(res.nit), self.evaluations, 0, dt
        )


#: What a user writes instead of mountopt (numpy and scipy only): the V-6 clear-band redesign,
#: all groups, SLSQP with finite differences from the given starts. Run as its own process
#: by the whole-process benchmark; reads its data (the same design space and starts) from
#: the JSON file named on its command line and prints the best sum E^2 that clears the band.
SCIPY_SCRIPT = r"""
import json, sys
import numpy as np
import scipy.linalg, scipy.optimize

d = json.load(open(sys.argv[1]))
M = np.array(d["mass"]); cg = np.array(d["cg"])
P0, K0, A0 = (np.array(d[k]) for k in ("positions", "rates", "angles"))
lo, hi = d["band"]; w_lo, w_hi = ((2 * np.pi * (lo - 1e-3)) ** 2, (2 * np.pi * (hi + 1e-3)) ** 2)
n = len(P0)

def rot(a):
    x, y, z = np.radians(a)
    cx, sx, cy, sy, cz, sz = np.cos(x), np.sin(x), np.cos(y), np.sin(y), np.cos(z), np.sin(z)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx

def stiffness(E):
    E = E.reshape(n, 7)
    K = np.zeros((6, 6))
    for i in range(n):
        p = P0[i] + 0.01 * E[i, :3]; k = K0[i] * (1 + 0.1 * E[i, 3]); a = A0[i] + 10 * E[i, 4:]
        R = rot(a); r = p - cg
        S = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
        T = np.hstack([np.eye(3), -S])
        K += T.T @ R @ np.diag(k) @ R.T @ T
    return K

def clear(E):
    lam = scipy.linalg.eigh(stiffness(E), M, eigvals_only=True)
    return (lam - w_lo) * (lam - w_hi) / w_hi ** 2

best = np.inf
for E0 in np.array(d["starts"]):
    r = scipy.optimize.minimize(lambda E: E @ E, E0, method="SLSQP", options={"maxiter": 500},
                                constraints=[{"type": "ineq", "fun": clear}])
    if r.success and np.all(clear(r.x) >= -1e-9):
        best = min(best, float(r.x @ r.x))
print(json.dumps({"best": best}))
"""


class ScipyDERedesign:
    """A redesign as the peer tools do it: scipy's differential evolution (global, no
    derivatives) on the same normalised changes, bounds and constraints as mountopt's
    problem (energy shares by the one-to-one assignment, separation, frequency range, band
    clearance), each evaluation an eigh of the numpy assembly."""

    def __init__(self, problem: Any) -> None:
        self.problem = problem
        self.space = problem.space
        self.evaluations = 0

    def _modes(self, E: np.ndarray) -> Any:
        from mountopt.model.eigen import Modes

        self.evaluations += 1
        s = self.space
        return Modes.of(s.stiffness_matrix(E), s.system.mass_matrix())

    def _constraints(self, E: np.ndarray) -> np.ndarray:
        """Every requirement as ``g >= 0``: shares - p, gaps - sep, f_max - f, band clearance."""
        from mountopt.criteria import FrequencyRange, MinEnergyShare, MinSeparation

        m = self._modes(E)
        f = m.frequencies_hz
        out = []
        for c in self.problem.constraints:
            if isinstance(c, MinEnergyShare):
                out += list(m.own_shares - c.fraction)
            elif isinstance(c, MinSeparation):
                out += list(np.diff(f) - c.hz)
            elif isinstance(c, FrequencyRange):
                out += [f[0] - c.lo, c.hi - f[-1]]
        lo, hi = self.problem.band
        lo, hi = lo - CLEARANCE_GUARD_HZ, hi + CLEARANCE_GUARD_HZ
        out += list((f - lo) * (f - hi) / hi**2)
        return np.array(out)

    def solve(self, seed: int, maxiter: int = 300) -> BaselineResult:
        lower = np.maximum(self.space.lower, -10.0)  # DE needs finite bounds
        upper = np.minimum(self.space.upper, 10.0)
        self.evaluations = 0
        t0 = time.perf_counter()
        res = scipy.optimize.differential_evolution(
            lambda E: float(E @ E),
            list(zip(lower, upper, strict=True)),
            constraints=scipy.optimize.NonlinearConstraint(self._constraints, 0.0, np.inf),
            seed=seed,
            maxiter=maxiter,
            tol=1e-8,
            polish=True,
        )
        dt = time.perf_counter() - t0
        return BaselineResult(
            res.x,
            bool(res.success),
            str(res.message),
            int(res.nit),
            self.evaluations,
            self.evaluations,
            dt,
        )
