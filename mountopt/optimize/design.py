"""Design variables: which mount parameters may change, their scales and their bounds.

Three groups, chosen per mount (default: every mount):

``position``
    x, y, z of the mount (m).
``stiffness``
    one scale factor per mount: all three rates become ``(1 + e) k0`` (as in the paper's
    Table 5). ``e`` is a fraction (0.1 = +10 %).
``orientation``
    theta_X, theta_Y, theta_Z (deg).

The optimiser works in normalised changes ``E_j = (p_j - p0_j) / scale_group``, so that the
size-of-change penalty ``S`` weighs groups by the scales. Defaults (:data:`DEFAULT_SCALES`):
10 mm, 10 % and 10 deg count as one unit of change each. Hard bounds (:class:`DesignSpace`
``bounds``) limit ``|p_j - p0_j|`` in the group's own units (m, fraction, deg).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mountopt.errors import DesignError, did_you_mean
from mountopt.model.assembly import stiffness_matrix
from mountopt.model.system import MountSystem

__all__ = [
    "DEFAULT_SCALES",
    "GROUPS",
    "GROUP_UNITS",
    "MIN_STIFFNESS_FACTOR",
    "DesignSpace",
    "Parameter",
]

GROUPS = ("position", "stiffness", "orientation")
#: One unit of normalised change per group: 10 mm, 10 % of the rates, 10 degrees.
DEFAULT_SCALES: Mapping[str, float] = {"position": 0.010, "stiffness": 0.10, "orientation": 10.0}
GROUP_UNITS: Mapping[str, str] = {"position": "m", "stiffness": "fraction", "orientation": "deg"}
#: Rates may not drop below this fraction of the original (keeps every mount physical).
MIN_STIFFNESS_FACTOR = 0.05

_COMPONENTS = {
    "position": ("x", "y", "z"),
    "stiffness": ("factor",),
    "orientation": ("theta_x", "theta_y", "theta_z"),
}


@dataclass(frozen=True)
class Parameter:
    """One design parameter: ``mount``'s ``group`` component ``name`` (e.g. ``theta_z``)."""

    mount: str
    mount_index: int
    group: str
    name: str
    component: int
    initial: float
    scale: float
    lower: float  # bounds on the normalised change E
    upper: float

    @property
    def label(self) -> str:
        return f"{self.mount}.{self.group}.{self.name}"


def _positive(kind: str, group: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise DesignError(f"{kind} for {group!r}: expected a number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0:
        raise DesignError(f"{kind} for {group!r} must be a positive finite number, got {v}")
    return v


def _check_groups(names: Iterable[str], what: str) -> None:
    for g in names:
        if g not in GROUPS:
            raise DesignError(f"unknown {what} {g!r}" + did_you_mean(g, GROUPS))


@dataclass(frozen=True, eq=False)
class DesignSpace:
    """The free parameters of a redesign, with their scales and bounds.

    Parameters
    ----------
    system : MountSystem
        The start (original) design.
    vary : sequence of str
        Groups that may change: any of ``position``, ``stiffness``, ``orientation``.
    mounts : sequence of str, optional
        Mounts whose parameters may change; default all.
    scales : mapping, optional
        Per-group scale of the normalised change (m, fraction, deg); defaults
        :data:`DEFAULT_SCALES`.
    bounds : mapping, optional
        Per-group limit on ``|change|`` in the group's units (m, fraction, deg).

    Examples
    --------
    >>> from mountopt import load_problem
    >>> space = DesignSpace(load_problem("v6_diesel"), vary=["orientation"])
    >>> space.size, space.parameters[0].label
    (12, '1.orientation.theta_x')
    """

    system: MountSystem
    vary: tuple[str, ...] = GROUPS
    mounts: tuple[str, ...] | None = None
    scales: Mapping[str, float] | None = None
    bounds: Mapping[str, float] | None = None
    parameters: tuple[Parameter, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        vary = (self.vary,) if isinstance(self.vary, str) else tuple(self.vary)
        if not vary:
            raise DesignError(f"nothing to vary: choose at least one of {', '.join(GROUPS)}")
        _check_groups(vary, "group")
        vary = tuple(g for g in GROUPS if g in vary)  # canonical order, no repeats
        names = self.system.mount_names
        mounts = names if self.mounts is None else tuple(self.mounts)
        if isinstance(self.mounts, str):
            mounts = (self.mounts,)
        if not mounts:
            raise DesignError("no mounts to vary")
        for m in mounts:
            if m not in names:
                raise DesignError(f"unknown mount {m!r}" + did_you_mean(m, names))
        scales = dict(DEFAULT_SCALES)
        _check_groups(self.scales or {}, "group in scales")
        for g, v in (self.scales or {}).items():
            scales[g] = _positive("scale", g, v)
        bounds: dict[str, float] = {}
        _check_groups(self.bounds or {}, "group in bounds")
        for g, v in (self.bounds or {}).items():
            bounds[g] = _positive("bound", g, v)
        object.__setattr__(self, "vary", vary)
        object.__setattr__(self, "mounts", tuple(m for m in names if m in mounts))
        object.__setattr__(self, "scales", scales)
        object.__setattr__(self, "bounds", bounds)
        object.__setattr__(self, "parameters", tuple(self._build_parameters()))

    def _build_parameters(self) -> list[Parameter]:
        params = []
        for mi, mount in enumerate(self.system.mounts):
            if mount.name not in self.mounts:
                continue
            for group in self.vary:
                scale = self.scales[group]
                for ci, comp in enumerate(_COMPONENTS[group]):
                    if group == "position":
                        initial = mount.position[ci]
                    elif group == "orientation":
                        initial = mount.orientation[ci]
                    else:
                        initial = 0.0  # the change e itself; 0 is the original rates
                    lo, hi = -math.inf, math.inf
                    if group in self.bounds:
                        lo, hi = -self.bounds[group] / scale, self.bounds[group] / scale
                    if group == "stiffness":
                        lo = max(lo, (MIN_STIFFNESS_FACTOR - 1.0) / scale)
                    params.append(
                        Parameter(mount.name, mi, group, comp, ci, initial, scale, lo, hi)
                    )
        return params

    def with_bounds(self, bounds: Mapping[str, float] | None) -> DesignSpace:
        """The same space with other per-group bounds."""
        return DesignSpace(self.system, self.vary, self.mounts, self.scales, bounds)

    @property
    def size(self) -> int:
        return len(self.parameters)

    @property
    def labels(self) -> list[str]:
        return [p.label for p in self.parameters]

    @property
    def lower(self) -> np.ndarray:
        return np.array([p.lower for p in self.parameters])

    @property
    def upper(self) -> np.ndarray:
        return np.array([p.upper for p in self.parameters])

    @property
    def scale_vector(self) -> np.ndarray:
        return np.array([p.scale for p in self.parameters])

    def groups_of(self) -> np.ndarray:
        return np.array([p.group for p in self.parameters])

    # ------------------------------------------------------------------------------------
    def design_arrays(self, E: Any) -> tuple[list[Any], list[Any], list[Any]]:
        """Per-mount positions, rates and angles for normalised changes ``E``.

        ``E`` is a numpy array ``(..., size)`` (any leading batch dimensions) or a CasADi
        column; the same code serves both, so the numeric analysis and the NLP share one
        model.
        """
        symbolic = type(E).__module__.startswith("casadi")
        if symbolic:
            import casadi as ca

            def entry(j: int) -> Any:
                return E[j]

            def vector(parts: Sequence[Any]) -> Any:
                return ca.vertcat(*parts)

            def scaled(k0: np.ndarray, factor: Any) -> Any:
                return factor * ca.DM(k0)
        else:
            E = np.asarray(E, dtype=float)

            def entry(j: int) -> Any:
                return E[..., j]

            def vector(parts: Sequence[Any]) -> Any:
                return np.stack(np.broadcast_arrays(*parts), axis=-1)

            def scaled(k0: np.ndarray, factor: Any) -> Any:
                return np.asarray(factor)[..., None] * k0

        mounts = self.system.mounts
        pos = [list(m.position) for m in mounts]
        ang = [list(m.orientation) for m in mounts]
        factor: list[Any] = [None] * len(mounts)
        for j, p in enumerate(self.parameters):
            change = entry(j) * p.scale
            if p.group == "position":
                pos[p.mount_index][p.component] = p.initial + change
            elif p.group == "orientation":
                ang[p.mount_index][p.component] = p.initial + change
            else:
                factor[p.mount_index] = 1.0 + change
        positions = [vector(v) for v in pos]
        angles = [vector(v) for v in ang]
        rates = [
            np.array(m.stiffness) if f is None else scaled(np.array(m.stiffness), f)
            for m, f in zip(mounts, factor, strict=True)
        ]
        return positions, rates, angles

    def stiffness_matrix(self, E: Any) -> Any:
        """``K(E)``: numpy (optionally batched over leading dimensions of ``E``) or CasADi."""
        positions, rates, angles = self.design_arrays(E)
        return stiffness_matrix(positions, rates, angles, self.system.body.cg)

    def system_at(self, E: Sequence[float] | np.ndarray, **meta: str) -> MountSystem:
        """The design with normalised changes ``E``, as a :class:`MountSystem`."""
        E = np.asarray(E, dtype=float)
        if E.shape != (self.size,):
            raise DesignError(f"expected {self.size} normalised changes, got shape {E.shape}")
        positions, rates, angles = self.design_arrays(E)
        return self.system.with_design(
            positions=np.array(positions),
            rates=np.array(rates),
            orientations=np.array(angles),
            **meta,
        )

    def changes_of(self, system: MountSystem) -> np.ndarray:
        """Normalised changes ``E`` that turn the start design into ``system``.

        Parameters outside the design space must be unchanged (else :class:`DesignError`).
        """
        E = np.zeros(self.size)
        for j, p in enumerate(self.parameters):
            m = system.mounts[p.mount_index]
            if p.group == "position":
                E[j] = (m.position[p.component] - p.initial) / p.scale
            elif p.group == "orientation":
                E[j] = (m.orientation[p.component] - p.initial) / p.scale
            else:
                k0 = np.asarray(self.system.mounts[p.mount_index].stiffness)
                ratio = np.asarray(m.stiffness) / k0
                E[j] = (float(np.mean(ratio[k0 > 0])) - 1.0) / p.scale
        if not np.allclose(
            self.stiffness_matrix(E), system.stiffness_matrix(), rtol=1e-9, atol=1e-6
        ):
            raise DesignError("the design changes parameters outside this design space")
        return E
