"""``update(system, measured, fit=[...])``: the model fitted to a modal test, with its uncertainty.

Weighted least squares on the residuals of :mod:`mountopt.updating.residuals` (relative
frequency errors, shape residuals at the points where shapes are measured, and the prior) by
scipy's trust-region reflective Levenberg-Marquardt (``least_squares``, ``method="trf"``, with
bounds) on the exact Jacobian; a seeded multistart from the prior. Modes are paired at each
start (by MAC with an assignment where shapes are given, else by frequency) and again after
each solve, until the pairing holds.

Why this method and not IPOPT on the lifted eigenpairs (as the redesign does): a fit is a
least-squares problem whose Jacobian is the thing reported (covariance, identifiability), a
6x6 eigenproblem costs microseconds, and a pairing can change between solves, which a lifted
eigenpair (a column that follows one mode smoothly) cannot do. Measured in the benchmark
(case 15) against the same fit with finite differences.

Every fit is checked again: the updated model's modes by eigh of its own numpy assembly give
the reported frequencies and residual, and its covariance is recomputed from a central
finite-difference Jacobian of those eigh frequencies and shapes.
"""

from __future__ import annotations

import math
import os
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from mountopt.errors import (
    DesignError,
    Keyword,
    MeasuredDataError,
    UpdateWarning,
    check_count,
    check_seed,
)
from mountopt.model import eigen
from mountopt.model.system import MountSystem
from mountopt.updating.identifiability import Identifiability, identifiability
from mountopt.updating.residuals import (
    ModalData,
    Noise,
    data_residuals,
    evaluate,
    mac_matrix,
    model_modes,
    pair_modes,
    point_shapes,
)
from mountopt.updating.space import FitSpace

__all__ = ["METHODS", "UpdateResult", "UpdateWarning", "correlate", "update"]

#: Least-squares methods: the exact Jacobian (default) and finite differences (the
#: baseline a user would write with scipy alone).
METHODS = ("exact", "finite-differences")
#: Relative frequency gap under which two model modes are "close" for frequency pairing.
CLOSE_MODES = 0.05
#: The eigh check: the updated model's frequencies agree with the fit's to this (relative).
CHECK_RTOL = 1e-8
#: The covariance check: posterior stds from finite differences agree to this (relative).
COVARIANCE_RTOL = 1e-3
#: A data misfit this many times the stated noise says the model cannot match the test.
MISFIT_FACTOR = 3.0
MAX_PAIRINGS = 5
#: Random starts of added elements: factors on their guess, log-uniform in this range.
ADDED_STARTS = (0.1, 20.0)


@dataclass(frozen=True)
class StartRecord:
    start: int
    cost: float
    success: bool
    nfev: int
    njev: int
    time_s: float
    pairing: tuple[int, ...]
    theta: np.ndarray = field(repr=False)
    message: str = ""


@dataclass(frozen=True, eq=False)
class UpdateResult:
    """A model update: the updated system, its residual, its parameters and their uncertainty.

    Attributes
    ----------
    system : MountSystem
        The updated model (analyse or redesign it like any problem).
    initial : MountSystem
        The nominal model.
    measured : MeasuredData
        The test.
    space : FitSpace
        What was fitted, with priors and bounds.
    theta : ndarray
        The fitted vector (prior standard deviations).
    covariance : ndarray
        Posterior covariance of the reported parameters (their units), Gauss-Newton.
    """

    system: MountSystem
    initial: MountSystem
    measured: Any
    space: FitSpace
    noise: Noise
    theta: np.ndarray
    pairing: tuple[int, ...]
    initial_pairing: tuple[int, ...]
    values: np.ndarray
    covariance: np.ndarray
    identifiability: Identifiability
    status: str
    message: str
    starts: tuple[StartRecord, ...]
    method: str
    warnings: tuple[str, ...] = ()
    check_error_hz: float = math.nan
    covariance_check_error: float = math.nan
    at_bounds: tuple[str, ...] = ()
    misfit: float = math.nan  # RMS of the noise-weighted data residual

    @property
    def success(self) -> bool:
        return self.status == "converged"

    # --- frequencies, by measured mode -----------------------------------------------------
    @cached_property
    def _modes(self) -> tuple[eigen.Modes, eigen.Modes]:
        return (
            model_modes(self.initial, self.space.case),
            model_modes(self.system, self.space.case),
        )

    @property
    def operating_point(self) -> str | None:
        """Where the model's modes are taken, in words (None for a system without curves)."""
        if not self.space.is_operating:
            return None
        return (
            f"operating point: the equilibrium under {self.space.case!r} of each model (Newton "
            "on its curves, a rates factor scaling the whole curve), every curve axis at its "
            "tangent rate there"
        )

    @property
    def labels(self) -> list[str]:
        return self.measured.labels

    @property
    def measured_hz(self) -> np.ndarray:
        return self.measured.frequencies_hz

    @property
    def initial_frequencies_hz(self) -> np.ndarray:
        """The nominal model's modes paired with the measured ones (eigh)."""
        return self._modes[0].frequencies_hz[list(self.initial_pairing)]

    @property
    def frequencies_hz(self) -> np.ndarray:
        """The updated model's modes paired with the measured ones (eigh)."""
        return self._modes[1].frequencies_hz[list(self.pairing)]

    @property
    def all_frequencies_hz(self) -> np.ndarray:
        """All six frequencies of the updated model (eigh)."""
        return self._modes[1].frequencies_hz

    @property
    def residual_rms_hz(self) -> float:
        return float(np.sqrt(np.mean((self.frequencies_hz - self.measured_hz) ** 2)))

    @property
    def initial_residual_rms_hz(self) -> float:
        return float(np.sqrt(np.mean((self.initial_frequencies_hz - self.measured_hz) ** 2)))

    def mac(self, which: str = "updated") -> np.ndarray | None:
        """MAC (measured modes x model modes 1-6) at the points, or None without shapes."""
        data = ModalData.of(self.measured)
        if not data.has_shapes:
            return None
        system, modes = (
            (self.system, self._modes[1]) if which == "updated" else (self.initial, self._modes[0])
        )
        psi = point_shapes(modes.vectors, data.points, np.asarray(system.body.cg))
        return mac_matrix(data, psi)

    # --- parameters ------------------------------------------------------------------------
    @property
    def std(self) -> np.ndarray:
        return np.sqrt(np.clip(np.diag(self.covariance), 0.0, None))

    @property
    def parameters(self) -> Any:
        """One row per parameter: name, group, unit, nominal, updated, std, prior std,
        change (%), status (determined / weakly / not determined), bound."""
        import pandas as pd

        rows = []
        status = self.identifiability.status
        for p, v, s, st in zip(self.space.parameters, self.values, self.std, status, strict=True):
            relative = p.unit in ("N/m", "factor", "kg") or p.group == "inertia"
            rows.append(
                {
                    "name": p.name,
                    "group": p.group,
                    "unit": p.unit,
                    "nominal": p.nominal,
                    "updated": float(v),
                    "std": float(s),
                    "prior_std": p.prior_std,
                    "change_pct": 100.0 * (v - p.nominal) / p.nominal
                    if relative and p.nominal
                    else math.nan,
                    "status": st,
                    "at_bound": p.name in self.at_bounds,
                }
            )
        return pd.DataFrame(rows)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON: the keys of ``mountopt update --json``."""

        def by_mode(values: np.ndarray) -> dict[str, float]:
            return {k: float(v) for k, v in zip(self.labels, values, strict=True)}

        out: dict[str, Any] = {
            "success": self.success,
            "status": self.status,
            "message": self.message,
            "method": self.method,
            "fit": list(self.space.fit),
            "operating_point": None if self.operating_point is None else self.space.case,
            "measured_hz": by_mode(self.measured_hz),
            "initial_frequencies_hz": by_mode(self.initial_frequencies_hz),
            "frequencies_hz": by_mode(self.frequencies_hz),
            "all_frequencies_hz": [float(f) for f in self.all_frequencies_hz],
            "pairing": {k: i + 1 for k, i in zip(self.labels, self.pairing, strict=True)},
            "initial_pairing": {
                k: i + 1 for k, i in zip(self.labels, self.initial_pairing, strict=True)
            },
            "residual_rms_hz": self.residual_rms_hz,
            "initial_residual_rms_hz": self.initial_residual_rms_hz,
            "misfit_in_noise": self.misfit,
            "noise": {
                "frequency_std": self.noise.frequency_std,
                "shape_std": self.noise.shape_std,
            },
            "parameters": [
                {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()}
                for row in self.parameters.to_dict(orient="records")
            ],
            "identifiability": self.identifiability.to_dict(),
            "warnings": list(self.warnings),
            "check": {
                "frequency_error_hz": self.check_error_hz,
                "covariance_relative_error": self.covariance_check_error,
            },
            "starts": [
                {
                    "start": s.start,
                    "cost": s.cost,
                    "success": s.success,
                    "evaluations": s.nfev,
                    "time_s": s.time_s,
                }
                for s in self.starts
            ],
        }
        mac = self.mac()
        if mac is not None:
            pairs = {
                k: float(mac[m, i])
                for m, (k, i) in enumerate(zip(self.labels, self.pairing, strict=True))
                if not math.isnan(mac[m, i])
            }
            out["mac"] = {"paired": pairs, "matrix": np.where(np.isnan(mac), None, mac).tolist()}
            initial = self.mac("initial")
            assert initial is not None
            out["initial_mac"] = {
                k: float(initial[m, i])
                for m, (k, i) in enumerate(zip(self.labels, self.initial_pairing, strict=True))
                if not math.isnan(initial[m, i])
            }
        return out

    def summary(self) -> str:
        """The result as readable text (what ``mountopt update`` prints)."""
        import pandas as pd

        lines = [
            f"Model update of {self.initial.name} to {self.measured.name} "
            f"(fit {', '.join(self.space.fit) or 'added elements'}; {self.space.size} parameters, "
            f"{len(self.measured_hz)} measured modes"
            + (", with shapes" if self.measured.has_shapes else "")
            + ")",
            f"status: {self.status} ({'success' if self.success else 'NOT a success'}): "
            + self.message,
        ]
        if self.operating_point is not None:
            lines.append(self.operating_point)
        table = pd.DataFrame(
            {
                "measured (Hz)": [f"{v:.3f}" for v in self.measured_hz],
                "model before": [f"{v:.3f}" for v in self.initial_frequencies_hz],
                "model after": [f"{v:.3f}" for v in self.frequencies_hz],
                "model mode": [i + 1 for i in self.pairing],
                "error after (%)": [
                    f"{100 * (a - m) / m:+.2f}"
                    for a, m in zip(self.frequencies_hz, self.measured_hz, strict=True)
                ],
            },
            index=pd.Index(self.labels, name="measured mode"),
        )
        mac = self.mac()
        if mac is not None:
            table["MAC"] = [
                "" if math.isnan(mac[m, i]) else f"{mac[m, i]:.3f}"
                for m, i in enumerate(self.pairing)
            ]
        lines += ["", "Frequencies (checked with eigh of the updated model)", table.to_string()]
        lines.append(
            f"\nresidual {self.initial_residual_rms_hz:.4f} -> {self.residual_rms_hz:.4f} Hz RMS; "
            f"all six modes of the updated model: "
            + ", ".join(f"{f:.3f}" for f in self.all_frequencies_hz)
            + " Hz"
        )
        p = self.parameters
        shown = pd.DataFrame(
            {
                "parameter": p["name"],
                "unit": p["unit"],
                "nominal": [_fmt(v, u) for v, u in zip(p["nominal"], p["unit"], strict=True)],
                "updated": [_fmt(v, u) for v, u in zip(p["updated"], p["unit"], strict=True)],
                "+- std": [_fmt(v, u) for v, u in zip(p["std"], p["unit"], strict=True)],
                "change %": ["" if math.isnan(v) else f"{v:+.1f}" for v in p["change_pct"]],
                "data": p["status"],
                "bound": ["on a bound" if b else "" for b in p["at_bound"]],
            }
        )
        lines += ["", "Parameters (std: posterior, 1 sigma)", shown.to_string(index=False)]
        ident = self.identifiability
        lines += ["", "Identifiability: " + ident.summary() + "."]
        lines.append(
            "singular values of the weighted Jacobian: "
            + ", ".join(f"{s:.3g}" for s in ident.singular_values)
        )
        for s in ident.not_determined:
            lines.append(f"  - {s}")
        best = min(self.starts, key=lambda s: s.cost)
        lines.append(
            f"\n{len(self.starts)} starts, {sum(s.success for s in self.starts)} converged; best "
            f"start {best.start}: {best.nfev} evaluations, {1e3 * best.time_s:.1f} ms "
            f"(all {sum(s.time_s for s in self.starts):.2f} s); eigh check "
            f"{self.check_error_hz:.1e} Hz, covariance check {self.covariance_check_error:.1e}"
        )
        return "\n".join(lines)

    # --- files -----------------------------------------------------------------------------
    def save(
        self,
        path: str | os.PathLike[str],
        *,
        covariance: str | os.PathLike[str] | None = None,
        overwrite: bool = False,
    ) -> tuple[Path, Path]:
        """Write the updated model and, beside it, its covariance (``NAME.covariance.toml``)."""
        from mountopt.io.covariance import save_covariance
        from mountopt.io.problem_file import save_problem

        path = Path(path)
        cov_path = Path(covariance) if covariance is not None else covariance_path(path)
        header = (
            f"{self.initial.name} updated to the modal test {self.measured.name} by mountopt "
            f"update\nfit: {', '.join(self.space.fit) or 'added elements'}; residual "
            f"{self.residual_rms_hz:.4f} Hz RMS; {self.identifiability.summary()}\n"
            f"covariance of the fitted parameters: {cov_path.name}"
        )
        save_problem(self.system, path, overwrite=overwrite, header=header)
        save_covariance(
            cov_path,
            names=self.space.names,
            units=[p.unit for p in self.space.parameters],
            values=_written_values(self),
            covariance=_written_covariance(self),
            nominal=[
                1.0 / float(v) if p.group == "stiffness" else p.nominal
                for p, v in zip(self.space.parameters, self.values, strict=True)
            ],  # a stiffness factor's nominal on the written rates
            meta={
                "model": path.name,
                "nominal_model": self.initial.name,
                "measured": self.measured.name,
                "fit": list(self.space.fit),
                "frequency_std": self.noise.frequency_std,
                "shape_std": self.noise.shape_std,
                "residual_rms_hz": self.residual_rms_hz,
                "rank": self.identifiability.rank,
            },
            overwrite=overwrite,
        )
        return path, cov_path


def covariance_path(model_path: str | os.PathLike[str]) -> Path:
    """``UPDATED.toml`` -> ``UPDATED.covariance.toml`` (beside the model)."""
    p = Path(model_path)
    return p.with_name(p.stem + ".covariance.toml")


def _written_values(result: UpdateResult) -> list[float]:
    """Values as the written model holds them: a stiffness factor is 1 on the written rates."""
    return [
        1.0 if p.group == "stiffness" else float(v)
        for p, v in zip(result.space.parameters, result.values, strict=True)
    ]


def _written_covariance(result: UpdateResult) -> np.ndarray:
    """The covariance for the written values: stiffness factors relative to the written rates."""
    scale = np.array(
        [
            1.0 / v if p.group == "stiffness" else 1.0
            for p, v in zip(result.space.parameters, result.values, strict=True)
        ]
    )
    return result.covariance * np.outer(scale, scale)


def _fmt(v: float, unit: str) -> str:
    digits = {"N/m": 0, "m": 4, "factor": 3, "kg": 2, "deg": 2}.get(unit, 3)
    return f"{round(float(v), digits) + 0.0:.{digits}f}"


# --- the fit ---------------------------------------------------------------------------------
def _measured(measured: Any) -> Any:
    from mountopt.io.measured import MeasuredData, load_measured

    if isinstance(measured, MeasuredData):
        return measured
    return load_measured(measured)


def _check_points(measured: Any, system: MountSystem) -> None:
    """Shapes need one row per point; points far outside the mounts' reach are in mm."""
    pts = measured.point_positions
    for m, mode in enumerate(measured.modes):
        if mode.shape is not None and np.shape(mode.shape) != (len(pts), 3):
            raise MeasuredDataError(
                measured.path,
                f"modes[{m}].shape",
                f"expected {len(pts)} [ux, uy, uz] (one per point), got shape "
                f"{np.shape(mode.shape)}",
            )
    if not len(pts):
        return
    reach = float(np.max(np.linalg.norm(system.positions - np.asarray(system.body.cg), axis=1)))
    far = np.linalg.norm(pts - np.asarray(system.body.cg), axis=1)
    k = int(np.argmax(far))
    if far[k] > 20.0 * max(reach, 1e-3):
        raise MeasuredDataError(
            measured.path,
            f"points[{k}].position",
            f"{far[k]:g} m from the C.G. ({reach:.3g} m for the farthest mount): a length in mm? "
            'say so with [units] length = "mm"',
        )


def correlate(system: MountSystem, measured: Any, at: str | None = None) -> Any:
    """A modal test against a model as it is (no fit): one row per measured mode.

    A system with force-deflection curves takes its modes at the operating point ``at``
    (default the weight's equilibrium), as :func:`update` does.

    Each measured mode is paired with a model mode as :func:`update` pairs them at its
    first start (the file's ``model_mode``; else by frequency, plus the MAC where shapes are
    measured); the model's frequencies are eigh's. Columns: measured and model frequency,
    the model mode, the difference (Hz and %), and the MAC where a shape was measured.

    Examples
    --------
    >>> from mountopt import load_problem
    >>> t = correlate(load_problem("v6_diesel"), "v6_diesel_table3")
    >>> t["model mode"].tolist(), round(float(t["difference (Hz)"].abs().max()), 2)
    ([1, 2, 3, 4, 5], 1.11)
    """
    import pandas as pd

    measured = _measured(measured)
    _check_points(measured, system)
    data = ModalData.of(measured)
    modes = model_modes(system, at)
    psi = point_shapes(modes.vectors, data.points, np.asarray(system.body.cg))
    pairing, _ = pair_modes(data, modes.frequencies_hz, psi)
    f = modes.frequencies_hz[list(pairing)]
    table: dict[str, Any] = {
        "measured (Hz)": data.frequencies_hz,
        "model mode": [i + 1 for i in pairing],
        "model (Hz)": f,
        "difference (Hz)": f - data.frequencies_hz,
        "difference (%)": 100.0 * (f / data.frequencies_hz - 1.0),
    }
    if data.has_shapes:
        mac = mac_matrix(data, psi)
        table["MAC"] = [mac[m, i] for m, i in enumerate(pairing)]  # NaN: no shape measured
    return pd.DataFrame(table, index=pd.Index(measured.labels, name="measured mode"))


def update(
    system: MountSystem,
    measured: Any,
    fit: Sequence[str] | None = None,
    *,
    mounts: Sequence[str] | None = None,
    fix: Sequence[str] = (),
    priors: Mapping[str, float] | None = None,
    bounds: Mapping[str, float] | None = None,
    frequency_std: float = 0.01,
    shape_std: float = 0.05,
    starts: int = 10,
    seed: int = 0,
    method: str = "exact",
    at: str | None = None,
) -> UpdateResult:
    """Fit a model to a modal test: weighted least squares with exact derivatives.

    Parameters
    ----------
    system : MountSystem
        The nominal model. Mounts marked ``fit = true`` are elements of unknown rates.
    measured : MeasuredData or path or name
        The test (:func:`mountopt.io.measured.load_measured`).
    fit : sequence of str, optional
        Groups: ``rates``, ``stiffness``, ``orientation``, ``position``, ``inertia``; ``[]``
        fits only the mounts marked ``fit = true``. Default
        :func:`~mountopt.updating.space.default_fit`: the rates, or only the marked mounts
        when there are any.
    mounts, fix, priors, bounds
        As :class:`~mountopt.updating.space.FitSpace`.
    frequency_std, shape_std : float
        The test's scatter: relative frequency std (0.01 = 1 %) and relative shape std per
        entry. They weight the residuals and set the covariance.
    starts : int
        The nominal model, then ``starts - 1`` seeded starts drawn from the prior.
    method : {"exact", "finite-differences"}
        The Jacobian: exact (CasADi and the eigen derivatives) or scipy's 2-point differences.
    at : str, optional
        For a system with force-deflection curves, the load case of the operating point the
        test measured (default ``"gravity"``: the mounted engine under its weight); the fit
        takes the modes of the tangent stiffness there (:class:`FitSpace`).

    Returns
    -------
    UpdateResult
        ``result.system`` is the updated model; ``result.parameters`` the table of values
        and standard deviations; ``result.identifiability`` what the data determine.

    Examples
    --------
    >>> from mountopt import load_problem
    >>> r = update(load_problem("v6_diesel"), "v6_diesel_table3", fit=["rates"], starts=2)
    >>> r.success, r.identifiability.rank < 12
    (True, True)
    """
    if not isinstance(system, MountSystem):
        from mountopt.errors import ArgumentTypeError

        raise ArgumentTypeError(f"update: expected a MountSystem, got {type(system).__name__}")
    if method not in METHODS:
        from mountopt.errors import did_you_mean

        raise DesignError(f"unknown method {method!r}" + did_you_mean(method, METHODS))
    starts = check_count(Keyword("starts"), starts, 10_000, "a fit needs far fewer")
    check_seed(seed)
    measured = _measured(measured)
    _check_points(measured, system)
    noise = Noise(frequency_std, shape_std)
    space = FitSpace(system, fit, mounts=mounts, fix=fix, priors=priors, bounds=bounds, at=at)
    data = ModalData.of(measured)
    notes: list[str] = []
    first = evaluate(space, data, noise, tuple(range(data.n_modes)), np.zeros(space.size), False)
    initial_pairing, _ = pair_modes(data, first.frequencies_hz, first.psi)
    records = []
    rng = np.random.default_rng(seed)
    lo, hi = space.lower, space.upper
    added = slice(space.n_mount, space.n_mount + len(space.added))
    for k in range(starts):
        theta0 = np.zeros(space.size) if k == 0 else rng.standard_normal(space.size)
        if k:  # an element of unknown rates: starts over decades, not around its guess
            factor = np.exp(rng.uniform(*np.log(ADDED_STARTS), size=len(space.added)))
            theta0[added] = (factor - 1.0) / space.priors["added"]
        theta0 = np.clip(theta0, lo, hi)
        records.append(solve_start(k, space, data, noise, theta0, method))
    good = [r for r in records if r.success] or records
    best = min(good, key=lambda r: r.cost)
    return _result(
        system, measured, space, data, noise, best, records, initial_pairing, method, notes
    )


def solve_start(
    k: int, space: FitSpace, data: ModalData, noise: Noise, theta0: np.ndarray, method: str
) -> StartRecord:
    """One start of the fit: pair, solve, pair again until the pairing holds."""
    from scipy.optimize import least_squares

    t0 = time.perf_counter()
    ev0 = evaluate(space, data, noise, tuple(range(data.n_modes)), theta0, False)
    pairing, _ = pair_modes(data, ev0.frequencies_hz, ev0.psi)
    nfev = njev = 0
    theta = theta0
    sol = None
    for _ in range(MAX_PAIRINGS):
        at = _Cached(space, data, noise, pairing)
        jac_arg: Any = at.jacobian if method == "exact" else "2-point"
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            sol = least_squares(
                at.residual if method == "exact" else at.residual_only,
                theta,
                jac=jac_arg,
                bounds=(space.lower, space.upper),
                method="trf",
                x_scale=1.0,
                ftol=1e-12,
                xtol=1e-12,
                gtol=1e-12,
                max_nfev=2000,
            )
        nfev += int(sol.nfev)
        njev += int(sol.njev or 0)
        theta = sol.x
        ev = evaluate(space, data, noise, pairing, theta, False)
        new, _ = pair_modes(data, ev.frequencies_hz, ev.psi)
        if new == pairing:
            break
        pairing = new
    assert sol is not None
    final = evaluate(space, data, noise, pairing, theta, False)
    return StartRecord(
        start=k,
        cost=0.5 * float(final.residual @ final.residual),
        success=bool(sol.status > 0),
        nfev=nfev,
        njev=njev,
        time_s=time.perf_counter() - t0,
        pairing=pairing,
        theta=theta,
        message=str(sol.message),
    )


class _Cached:
    """Residual and Jacobian at the last point (scipy asks for both at the same x)."""

    def __init__(self, space: FitSpace, data: ModalData, noise: Noise, pairing: Any) -> None:
        self.args = (space, data, noise, tuple(pairing))
        self.key: bytes | None = None
        self.ev: Any = None

    def _at(self, x: np.ndarray, jac: bool) -> Any:
        key = x.tobytes()
        if self.key != key or (jac and self.ev.jacobian is None):
            self.ev = evaluate(*self.args, x, jac)
            self.key = key
        return self.ev

    def residual(self, x: np.ndarray) -> np.ndarray:
        return self._at(x, True).residual  # the Jacobian is asked for next, at the same x

    def residual_only(self, x: np.ndarray) -> np.ndarray:
        return self._at(x, False).residual

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        return self._at(x, True).jacobian


def _result(
    system: MountSystem,
    measured: Any,
    space: FitSpace,
    data: ModalData,
    noise: Noise,
    best: StartRecord,
    records: list[StartRecord],
    initial_pairing: tuple[int, ...],
    method: str,
    notes: list[str],
) -> UpdateResult:
    theta, pairing = best.theta, best.pairing
    ev = evaluate(space, data, noise, pairing, theta, True)
    J = ev.jacobian
    assert J is not None
    cov_theta = np.linalg.pinv(J.T @ J)
    model = space.evaluate(theta)
    G = model["dvalues"]
    covariance = G @ cov_theta @ G.T
    covariance = 0.5 * (covariance + covariance.T)
    prior_std = np.array([p.prior_std for p in space.parameters])
    std = np.sqrt(np.clip(np.diag(covariance), 0.0, None))
    ident = identifiability(ev.data_jacobian, std / prior_std, space.names)
    updated = space.system_at(theta, name=f"{system.name}_updated", title=_title(system, measured))
    # the independent checks: eigh of the written model's own assembly, and the covariance
    # from central differences of those eigh results
    check_error, f_check, psi_check = _eigh_check(updated, data, ev, pairing, space.case)
    cov_error = _covariance_check(space, data, noise, pairing, theta, G, std)
    lo, hi = space.lower, space.upper
    width = np.maximum(np.abs(hi - lo), 1.0)
    at_bounds = tuple(
        n
        for n, t, a, b, w in zip(space.names, theta, lo, hi, width, strict=True)
        if (math.isfinite(a) and t <= a + 1e-7 * w) or (math.isfinite(b) and t >= b - 1e-7 * w)
    )
    r_data = data_residuals(data, noise, pairing, f_check, psi_check)
    misfit = float(np.sqrt(np.mean(r_data**2)))
    notes = list(notes) + _pairing_notes(data, best, initial_pairing, f_check, psi_check)
    if misfit > MISFIT_FACTOR:
        notes.append(
            f"the test is not matched within its stated noise: the data residual is "
            f"{misfit:.1f} times the noise (frequency std {100 * noise.frequency_std:g} %"
            + (f", shape std {100 * noise.shape_std:g} %" if data.has_shapes else "")
            + "): model error the fitted groups cannot absorb; the covariance reflects the "
            "stated noise only"
        )
    if at_bounds:
        notes.append(
            "on a bound: " + ", ".join(at_bounds) + " (the data pull further; the std there "
            "is the curvature's, not a bound's)"
        )
    if ev.repeated:
        notes.append("two modes of the updated model coincide: their shapes are not defined")
    if check_error > CHECK_RTOL * max(float(np.max(f_check)), 1.0):
        status = "check_failed"
    elif not best.success:
        status = "not_converged"
    else:
        status = "converged"
    rms = float(np.sqrt(np.mean((f_check[list(pairing)] - data.frequencies_hz) ** 2)))
    message = f"residual {rms:.4f} Hz RMS over {data.n_modes} modes; " + ident.summary()
    if status == "not_converged":
        message = f"the least-squares solve did not converge ({best.message}); " + message
    if status == "check_failed":
        message = f"the eigh check disagrees with the fit by {check_error:.2e} Hz; " + message
    for n in notes:
        warnings.warn(n, UpdateWarning, stacklevel=3)
    return UpdateResult(
        system=updated,
        initial=system,
        measured=measured,
        space=space,
        noise=noise,
        theta=theta,
        pairing=pairing,
        initial_pairing=initial_pairing,
        values=model["values"],
        covariance=covariance,
        identifiability=ident,
        status=status,
        message=message,
        starts=tuple(records),
        method=method,
        warnings=tuple(notes),
        check_error_hz=check_error,
        covariance_check_error=cov_error,
        at_bounds=at_bounds,
        misfit=misfit,
    )


def _title(system: MountSystem, measured: Any) -> str:
    base = system.title or system.name
    return f"{base}, updated to the modal test {measured.name}"


def _eigh_check(
    updated: MountSystem, data: ModalData, ev: Any, pairing: tuple[int, ...], case: str
) -> tuple[float, np.ndarray, np.ndarray]:
    """Largest difference (Hz) between the fit's frequencies and eigh of the updated model
    (with curves: at its own operating point, solved again by Newton)."""
    modes = model_modes(updated, case)
    f = modes.frequencies_hz
    psi = point_shapes(modes.vectors, data.points, np.asarray(updated.body.cg))
    err = float(np.max(np.abs(f[list(pairing)] - ev.frequencies_hz[list(pairing)])))
    return err, f, psi


def _covariance_check(
    space: FitSpace,
    data: ModalData,
    noise: Noise,
    pairing: tuple[int, ...],
    theta: np.ndarray,
    G: np.ndarray,
    std: np.ndarray,
) -> float:
    """Largest relative difference of the posterior stds from a central-difference Jacobian of
    the updated models' own eigh (no analytic derivative involved)."""

    def residual(t: np.ndarray) -> np.ndarray:
        s = space.system_at(t)
        modes = model_modes(s, space.case)
        psi = point_shapes(modes.vectors, data.points, np.asarray(s.body.cg))
        r = data_residuals(data, noise, pairing, modes.frequencies_hz, psi)
        return np.concatenate([r, space.evaluate(t, False)["prior"]])

    h = 1e-5
    cols = []
    for j in range(space.size):
        step = np.zeros(space.size)
        step[j] = h
        cols.append((residual(theta + step) - residual(theta - step)) / (2 * h))
    J = np.column_stack(cols)
    cov = G @ np.linalg.pinv(J.T @ J) @ G.T
    std_fd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    return float(np.max(np.abs(std_fd - std) / np.maximum(std, 1e-300)))


def _pairing_notes(
    data: ModalData,
    best: StartRecord,
    initial_pairing: tuple[int, ...],
    f: np.ndarray,
    psi: np.ndarray,
) -> list[str]:
    """Warnings where a frequency pairing may be wrong: close modes, swaps, nearer modes."""
    notes = []
    final, _ = pair_modes(data, f, psi)
    if final != best.pairing:
        notes.append("the pairing of the updated model differs from the one fitted")
    if tuple(best.pairing) != tuple(initial_pairing):
        moved = [
            f"measured {m + 1}: model mode {a + 1} -> {b + 1}"
            for m, (a, b) in enumerate(zip(initial_pairing, best.pairing, strict=True))
            if a != b
        ]
        notes.append("modes swapped order during the fit (" + "; ".join(moved) + ")")
    for m, i in enumerate(best.pairing):
        if data.shapes[m] is not None:
            continue
        others = [k for k in range(6) if k != i and abs(math.log(f[k] / f[i])) < CLOSE_MODES]
        if others:
            notes.append(
                f"measured mode {m + 1} ({data.frequencies_hz[m]:.3g} Hz) is paired by frequency "
                f"with model mode {i + 1} ({f[i]:.3g} Hz), within {100 * CLOSE_MODES:g} % of model "
                f"mode {others[0] + 1} ({f[others[0]]:.3g} Hz): ambiguous without a shape"
            )
        nearest = int(np.argmin(np.abs(np.log(f / data.frequencies_hz[m]))))
        if nearest != i and nearest not in best.pairing:
            notes.append(
                f"measured mode {m + 1} ({data.frequencies_hz[m]:.3g} Hz) is paired with model "
                f"mode {i + 1} ({f[i]:.3g} Hz) although the unpaired mode {nearest + 1} "
                f"({f[nearest]:.3g} Hz) is nearer"
            )
    return notes
