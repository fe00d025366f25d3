"""Design variables: which mount parameters may change, their scales and their bounds.

Four groups, chosen per mount (default: every mount):

``position``
    x, y, z of the mount (m).
``stiffness``
    one scale factor per mount: all three rates become ``(1 + e) k0`` (as in the paper's
    Table 5). ``e`` is a fraction (0.1 = +10 %).
``rates``
    three independent factors per mount (compression, lateral, fore/aft), each a fraction
    like ``stiffness``; ``link_rates=["lateral=fore_aft"]`` ties two axes to one factor (a
    round bush). A mount varies either ``stiffness`` or ``rates``, not both.
``orientation``
    theta_X, theta_Y, theta_Z (deg).

The optimiser works in normalised changes ``E_j = (p_j - p0_j) / scale_group``, so that the
size-of-change penalty ``S`` weighs groups by the scales. Defaults (:data:`DEFAULT_SCALES`):
10 mm, 10 % and 10 deg count as one unit of change each. Hard bounds are the intersection
of the per-group limits on ``|p_j - p0_j|`` (``bounds``, in the group's own units: m,
fraction, deg) and each mount's packaging box (``limits`` in the problem file, absolute
values: m, N/m, deg). ``fix`` holds single coordinates (``"1.x"``, ``"3.theta_z"``), a
mount's group (``"2.orientation"``) or a whole mount (``"2"``) at their start values.

The map ``E -> (positions, rates, angles)`` is written once for numpy (with batch
dimensions) and CasADi, so the analysis and the NLP share one model.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mountopt.errors import DesignError, Keyword, did_you_mean
from mountopt.model.assembly import series_rates, stiffness_matrix
from mountopt.model.system import MOUNT_AXES, MountSystem
from mountopt.model.validate import nonnegative

__all__ = [
    "COMPONENTS",
    "DEFAULT_SCALES",
    "GROUPS",
    "GROUP_UNITS",
    "MIN_STIFFNESS_FACTOR",
    "DesignSpace",
    "Parameter",
    "default_mounts",
    "names_tuple",
]

GROUPS = ("position", "stiffness", "rates", "orientation")
#: The groups varied when none are named (the paper's three).
DEFAULT_VARY = ("position", "stiffness", "orientation")
#: One unit of normalised change per group: 10 mm, 10 % of the rates, 10 degrees.
DEFAULT_SCALES: Mapping[str, float] = {
    "position": 0.010,
    "stiffness": 0.10,
    "rates": 0.10,
    "orientation": 10.0,
}
GROUP_UNITS: Mapping[str, str] = {
    "position": "m",
    "stiffness": "fraction",
    "rates": "fraction",
    "orientation": "deg",
}
#: Rates may not drop below this fraction of the original (keeps every mount physical).
MIN_STIFFNESS_FACTOR = 0.05

COMPONENTS = {
    "position": ("x", "y", "z"),
    "stiffness": ("factor",),
    "rates": MOUNT_AXES,
    "orientation": ("theta_x", "theta_y", "theta_z"),
}
_GROUP_OF_COMPONENT = {c: g for g in ("position", "rates", "orientation") for c in COMPONENTS[g]}
#: Relative closeness (of the bound's scale) at which a parameter counts as on its bound.
AT_BOUND_RTOL = 1e-6
#: A written design breaks a hard limit when a normalised change passes its bound by more
#: than this (IPOPT relaxes bounds by 1e-8 relative; rounding goes inward, exactly inside).
LIMIT_RTOL = 1e-7


@dataclass(frozen=True)
class Parameter:
    """One design parameter: ``mount``'s ``group`` component ``name`` (e.g. ``theta_z``).

    ``axes`` lists the rate axes a stiffness or rates factor scales (all three for
    ``stiffness``; one, or two when linked, for ``rates``).
    """

    mount: str
    mount_index: int
    group: str
    name: str
    component: int
    initial: float
    scale: float
    lower: float  # bounds on the normalised change E
    upper: float
    axes: tuple[int, ...] = ()

    @property
    def label(self) -> str:
        return f"{self.mount}.{self.group}.{self.name}"

    @property
    def is_factor(self) -> bool:
        return self.group in ("stiffness", "rates")

    def value(self, e: float) -> float:
        """Absolute value for a normalised change: m, rate factor (1 = original) or deg."""
        return (1.0 + e * self.scale) if self.is_factor else self.initial + e * self.scale

    def change_of(self, value: float) -> float:
        """Normalised change ``E`` of an absolute value (inverse of :meth:`value`)."""
        return ((value - 1.0) if self.is_factor else (value - self.initial)) / self.scale


def names_tuple(value: Any, what: str) -> tuple[str, ...]:
    """A name or a list of names as a tuple of strings (``None``: empty); ``what`` names the
    option in the error."""
    if value is None:
        return ()
    if isinstance(value, str):
        return (value,)
    if not isinstance(value, Iterable):
        raise DesignError(f"{what}: expected a list of names, got {value!r}")
    out = tuple(value)
    for v in out:
        if not isinstance(v, str):
            raise DesignError(f"{what}: expected names (strings), got {v!r}")
    return out


def _check_groups(names: Iterable[str], option: str) -> None:
    for g in names:
        if g not in GROUPS:
            hint = did_you_mean(g, GROUPS)
            raise DesignError(Keyword(option), f": unknown group {g!r}{hint}")


def _mapping(value: Any, what: str) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise DesignError(f"{what}: expected a mapping GROUP -> number, got {value!r}")
    return dict(value)


def _parse_links(links: Sequence[str]) -> list[tuple[int, ...]]:
    """``"lateral=fore_aft"`` -> axis groups sharing one factor."""
    groups: list[set[int]] = []
    for item in links:
        names = [n.strip() for n in item.split("=")]
        if len(names) < 2:
            raise DesignError(
                Keyword("link_rates"), f": expected AXIS=AXIS (e.g. lateral=fore_aft), got {item!r}"
            )
        idx = set()
        for n in names:
            if n not in MOUNT_AXES:
                hint = did_you_mean(n, MOUNT_AXES)
                raise DesignError(Keyword("link_rates"), f": unknown axis {n!r}{hint}")
            idx.add(MOUNT_AXES.index(n))
        for g in [g for g in groups if g & idx]:
            idx |= g
            groups.remove(g)
        groups.append(idx)
    linked = {a for g in groups for a in g}
    out = [tuple(sorted(g)) for g in groups] + [(a,) for a in range(3) if a not in linked]
    return sorted(out)


def default_mounts(system: MountSystem) -> tuple[str, ...]:
    """The mounts a redesign may change when none are named: every mount not marked
    ``fit = true``. A marked element (a hose, an exhaust hanger) stands for what model
    updating identified from a test: it is part of the model, not a mount to redesign; name
    it in ``mounts`` to vary it all the same.

    Examples
    --------
    >>> from mountopt import load_problem
    >>> default_mounts(load_problem("v6_diesel"))
    ('1', '2', '3', '4')
    """
    return tuple(m.name for m in system.mounts if not m.fit)


@dataclass(frozen=True, eq=False)
class DesignSpace:
    """The free parameters of a redesign, with their scales and bounds.

    Parameters
    ----------
    system : MountSystem
        The start (original) design.
    vary : sequence of str
        Groups that may change: any of ``position``, ``stiffness``, ``rates``,
        ``orientation``.
    mounts : sequence of str, optional
        Mounts whose parameters may change; default :func:`default_mounts` (every mount
        not marked ``fit = true``).
    scales : mapping, optional
        Per-group scale of the normalised change (m, fraction, deg); defaults
        :data:`DEFAULT_SCALES`.
    bounds : mapping, optional
        Per-group limit on ``|change|`` in the group's units (m, fraction, deg).
    fix : sequence of str, optional
        Coordinates held at their start values: ``"MOUNT.PARAM"`` (``1.x``, ``3.theta_z``,
        ``2.lateral``), ``"MOUNT.GROUP"`` or ``"MOUNT"``.
    link_rates : sequence of str, optional
        ``rates`` group: axes sharing one factor, e.g. ``["lateral=fore_aft"]``.

    Examples
    --------
    >>> from mountopt import load_problem
    >>> space = DesignSpace(load_problem("v6_diesel"), vary=["orientation"])
    >>> space.size, space.parameters[0].label
    (12, '1.orientation.theta_x')
    """

    system: MountSystem
    vary: tuple[str, ...] = DEFAULT_VARY
    mounts: tuple[str, ...] | None = None
    scales: Mapping[str, float] | None = None
    bounds: Mapping[str, float] | None = None
    fix: tuple[str, ...] = ()
    link_rates: tuple[str, ...] = ()
    parameters: tuple[Parameter, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.system, MountSystem):
            from mountopt.errors import ArgumentTypeError

            raise ArgumentTypeError(f"expected a MountSystem, got {type(self.system).__name__}")
        vary = names_tuple(self.vary, "vary")
        if not vary:
            raise DesignError(f"nothing to vary: choose at least one of {', '.join(GROUPS)}")
        _check_groups(vary, "vary")
        vary = tuple(g for g in GROUPS if g in vary)  # canonical order, no repeats
        if "stiffness" in vary and "rates" in vary:
            raise DesignError(
                "vary either stiffness (one factor per mount) or rates (three), not both"
            )
        names = self.system.mount_names
        if self.mounts is None:
            mounts = default_mounts(self.system)
            if not mounts:
                raise DesignError(
                    "no mounts to vary: every mount is marked fit = true (identified by model "
                    "updating); name the ones that may change in mounts"
                )
        else:
            mounts = names_tuple(self.mounts, "mounts")
        if not mounts:
            raise DesignError("no mounts to vary")
        for m in mounts:
            if m not in names:
                hint = did_you_mean(m, names)
                raise DesignError(Keyword("mounts"), f": unknown mount {m!r}{hint}")
        scales = dict(DEFAULT_SCALES)
        given = _mapping(self.scales, "scales")
        _check_groups(given, "scales")
        for g, v in given.items():
            scales[g] = nonnegative(f"scale for {g!r}", v, positive=True)
        bounds: dict[str, float] = {}
        given = _mapping(self.bounds, "bounds")
        _check_groups(given, "bounds")
        for g, v in given.items():
            bounds[g] = nonnegative(f"bound for {g!r}", v, positive=True)
        links = names_tuple(self.link_rates, "link_rates")
        object.__setattr__(self, "vary", vary)
        object.__setattr__(self, "mounts", tuple(m for m in names if m in mounts))
        object.__setattr__(self, "scales", scales)
        object.__setattr__(self, "bounds", bounds)
        object.__setattr__(self, "fix", names_tuple(self.fix, "fix"))
        object.__setattr__(self, "link_rates", links)
        object.__setattr__(self, "parameters", tuple(self._build_parameters()))
        if not self.parameters:
            raise DesignError("every parameter is fixed: nothing left to vary")

    # --- construction ------------------------------------------------------------------
    def _fixed(self) -> set[tuple[str, str, str]]:
        """``(mount, group or '*', component or '*')`` entries held fixed."""
        names = self.system.mount_names
        out: set[tuple[str, str, str]] = set()
        for item in self.fix:
            mount, dot, what = item.rpartition(".")
            if not dot:
                mount, what = item, ""
            ambiguous = what in GROUPS or what in _GROUP_OF_COMPONENT
            if dot and item in names and mount in names and ambiguous:
                groups = " ".join(f"{item}.{g}" for g in self.vary)
                raise DesignError(
                    Keyword("fix"),
                    f" {item!r} is ambiguous: the whole mount {item!r}, or mount {mount!r}'s "
                    f"{what}; to hold the whole mount give its groups ({groups}); for mount "
                    f"{mount!r}'s {what}, rename mount {item!r}",
                )
            if mount not in names:
                # maybe a mount name with dots in it, given whole
                if item in names:
                    out.add((item, "*", "*"))
                    continue
                hint = did_you_mean(mount, names)
                raise DesignError(Keyword("fix"), f" {item!r}: unknown mount {mount!r}{hint}")
            if not what:
                out.add((mount, "*", "*"))
            elif what in GROUPS:
                out.add((mount, what, "*"))
            elif what in _GROUP_OF_COMPONENT:
                out.add((mount, _GROUP_OF_COMPONENT[what], what))
            else:
                choices = [*GROUPS, *_GROUP_OF_COMPONENT]
                hint = did_you_mean(what, choices)
                raise DesignError(Keyword("fix"), f" {item!r}: unknown parameter {what!r}{hint}")
        return out

    def _build_parameters(self) -> list[Parameter]:
        fixed = self._fixed()
        link_groups = _parse_links(self.link_rates) if self.link_rates else [(0,), (1,), (2,)]
        params = []
        for mi, mount in enumerate(self.system.mounts):
            if mount.name not in self.mounts:
                continue
            box = dict(mount.limits or {})
            for group in self.vary:
                scale = self.scales[group]
                if group == "rates":
                    comps = [
                        ("=".join(MOUNT_AXES[a] for a in axes), axes[0], axes)
                        for axes in link_groups
                    ]
                elif group == "stiffness":
                    comps = [("factor", 0, (0, 1, 2))]
                else:
                    comps = [(c, i, ()) for i, c in enumerate(COMPONENTS[group])]
                for comp, ci, axes in comps:
                    held = {(mount.name, "*", "*"), (mount.name, group, "*")}
                    held |= {(mount.name, group, c) for c in comp.split("=")}
                    if held & fixed:
                        continue
                    if group == "stiffness" and (mount.name, "rates", "*") in fixed:
                        continue
                    if group == "position":
                        initial = mount.position[ci]
                    elif group == "orientation":
                        initial = mount.orientation[ci]
                    else:
                        initial = 0.0  # the change e itself; 0 is the original rates
                    lo, hi = -math.inf, math.inf
                    if group in self.bounds:
                        lo, hi = -self.bounds[group] / scale, self.bounds[group] / scale
                    if group in ("stiffness", "rates"):
                        lo = max(lo, (MIN_STIFFNESS_FACTOR - 1.0) / scale)
                        for a in axes:
                            key = MOUNT_AXES[a]
                            k0 = mount.stiffness[a]
                            if key in box and k0 > 0:
                                lo = max(lo, (box[key][0] / k0 - 1.0) / scale)
                                hi = min(hi, (box[key][1] / k0 - 1.0) / scale)
                    elif comp in box:
                        lo = max(lo, (box[comp][0] - initial) / scale)
                        hi = min(hi, (box[comp][1] - initial) / scale)
                    if lo > hi:
                        raise DesignError(
                            f"mount {mount.name} {group}.{comp}: the bounds leave no room "
                            f"(lower {lo * scale:g} > upper {hi * scale:g} in {GROUP_UNITS[group]})"
                        )
                    params.append(
                        Parameter(mount.name, mi, group, comp, ci, initial, scale, lo, hi, axes)
                    )
        return params

    # --- vectors -----------------------------------------------------------------------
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

    def values(self, E: Sequence[float] | np.ndarray) -> dict[str, float]:
        """Absolute value of every parameter, by label: m, rate factor (1 = original), deg."""
        return {p.label: p.value(float(e)) for p, e in zip(self.parameters, E, strict=True)}

    def changes_from_values(self, values: Mapping[str, Any]) -> np.ndarray:
        """Normalised changes from absolute values by label (inverse of :meth:`values`)."""
        return np.array([p.change_of(float(values[p.label])) for p in self.parameters])

    def largest_changes(self, E: Sequence[float] | np.ndarray) -> dict[str, float]:
        """Largest ``|change|`` per free group: m, fraction and deg."""
        E = np.asarray(E, dtype=float)
        groups = self.groups_of()
        out: dict[str, float] = {}
        for g in GROUPS:
            mask = groups == g
            if mask.any():
                out[g] = float(np.abs(E[mask] * self.scale_vector[mask]).max())
        return out

    def at_bounds(self, E: Sequence[float] | np.ndarray) -> list[tuple[str, str]]:
        """Parameters on a bound: ``(label, "lower" | "upper")``."""
        out = []
        for p, e in zip(self.parameters, np.asarray(E, dtype=float), strict=True):
            width = max(abs(p.lower) if math.isfinite(p.lower) else 0.0, 1.0)
            if math.isfinite(p.lower) and e <= p.lower + AT_BOUND_RTOL * width:
                out.append((p.label, "lower"))
            elif math.isfinite(p.upper) and e >= p.upper - AT_BOUND_RTOL * max(abs(p.upper), 1.0):
                out.append((p.label, "upper"))
        return out

    # --- the map E -> design -------------------------------------------------------------
    def design_arrays(self, E: Any) -> tuple[list[Any], list[Any], list[Any]]:
        """Per-mount positions, rates and angles for normalised changes ``E``.

        ``E`` is a numpy array ``(..., size)`` (any leading batch dimensions) or a CasADi
        column; the same code serves both.
        """
        symbolic = type(E).__module__.startswith("casadi")
        if symbolic:
            import casadi as ca

            def entry(j: int) -> Any:
                return E[j]

            def vector(parts: Sequence[Any]) -> Any:
                return ca.vertcat(*parts)
        else:
            E = np.asarray(E, dtype=float)
            batch = np.empty(E.shape[:-1])  # fixed values take the batch shape too

            def entry(j: int) -> Any:
                return E[..., j]

            def vector(parts: Sequence[Any]) -> Any:
                return np.stack(np.broadcast_arrays(*parts, batch)[:-1], axis=-1)

        mounts = self.system.mounts
        pos: list[list[Any]] = [list(m.position) for m in mounts]
        ang: list[list[Any]] = [list(m.orientation) for m in mounts]
        rate: list[list[Any]] = [list(m.stiffness) for m in mounts]
        for j, p in enumerate(self.parameters):
            change = entry(j) * p.scale
            if p.group == "position":
                pos[p.mount_index][p.component] = p.initial + change
            elif p.group == "orientation":
                ang[p.mount_index][p.component] = p.initial + change
            else:
                for a in p.axes:
                    rate[p.mount_index][a] = (1.0 + change) * mounts[p.mount_index].stiffness[a]
        return [vector(v) for v in pos], [vector(v) for v in rate], [vector(v) for v in ang]

    def factors(self, E: Any) -> list[list[Any]]:
        """Per mount and axis, the rate factor (1 = original) for normalised changes ``E``."""
        symbolic = type(E).__module__.startswith("casadi")
        out: list[list[Any]] = [[1.0, 1.0, 1.0] for _ in self.system.mounts]
        for j, p in enumerate(self.parameters):
            if p.is_factor:
                e = E[j] if symbolic else np.asarray(E, dtype=float)[..., j]
                for a in p.axes:
                    out[p.mount_index][a] = 1.0 + e * p.scale
        return out

    def stiffness_matrix(self, E: Any) -> Any:
        """``K(E)``: numpy (optionally batched over leading dimensions of ``E``) or CasADi."""
        positions, rates, angles = self.design_arrays(E)
        return stiffness_matrix(positions, self.series(rates), angles, self.system.body.cg)

    def series(self, rates: Sequence[Any]) -> list[Any]:
        """Per-mount rates (numpy or CasADi) in series with the system's supports."""
        supports = self.system.supports
        if supports is None:
            return list(rates)
        return [series_rates(k, s) for k, s in zip(rates, supports, strict=True)]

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

    def value_limits(self) -> dict[str, np.ndarray]:
        """The hard limits on every value of a design in this space, in the values' own
        units: ``position`` (m), ``stiffness`` (the rates, N/m) and ``orientation`` (deg),
        each ``(mounts, 3, 2)`` as (lower, upper): the group bounds, the packaging boxes and
        the least rate factor; a value the space does not vary (fixed, or of a group or mount
        not varied) is held at its start (``lower == upper``)."""
        s = self.system
        out = {
            "position": np.repeat(s.positions[..., None], 2, axis=-1),
            "stiffness": np.repeat(s.rates[..., None], 2, axis=-1),
            "orientation": np.repeat(s.orientations[..., None], 2, axis=-1),
        }
        for p in self.parameters:
            lo, hi = p.value(p.lower), p.value(p.upper)
            if p.is_factor:
                for a in p.axes:
                    k0 = float(s.rates[p.mount_index, a])
                    if k0 > 0:  # a zero rate stays zero, whatever its factor
                        out["stiffness"][p.mount_index, a] = (k0 * lo, k0 * hi)
            else:
                out[p.group][p.mount_index, p.component] = (lo, hi)
        return out

    def limit_violations(self, system: MountSystem) -> list[str]:
        """The hard limits ``system`` breaks, one line each (empty if none): a value of a
        parameter outside its bounds or packaging box (checked per rate axis), or a value
        the space holds (fixed, not varied) that changed. Checked on the values themselves,
        to :data:`LIMIT_RTOL` of the bound's scale (IPOPT's bounds hold to 1e-8)."""
        s0 = self.system
        varied: set[tuple[str, int, int]] = set()
        out = []

        def inside(p: Parameter, e: float) -> bool:
            lo = p.lower - LIMIT_RTOL * max(1.0, abs(p.lower))
            return lo <= e <= p.upper + LIMIT_RTOL * max(1.0, abs(p.upper))

        for p in self.parameters:
            m = system.mounts[p.mount_index]
            if p.is_factor:
                for a in p.axes:
                    varied.add(("stiffness", p.mount_index, a))
                    k0 = float(s0.rates[p.mount_index, a])
                    if k0 > 0 and not inside(p, p.change_of(m.stiffness[a] / k0)):
                        lo, hi = k0 * p.value(p.lower), k0 * p.value(p.upper)
                        out.append(
                            f"mount {p.mount} {MOUNT_AXES[a]} rate {m.stiffness[a]:.6g} N/m "
                            f"outside its limits {lo:.6g} .. {hi:.6g} N/m"
                        )
                continue
            varied.add((p.group, p.mount_index, p.component))
            value = (m.position if p.group == "position" else m.orientation)[p.component]
            if not inside(p, p.change_of(value)):
                unit = GROUP_UNITS[p.group]
                lo, hi = p.value(p.lower), p.value(p.upper)
                out.append(
                    f"mount {p.mount} {p.name} = {value:.6g} {unit} outside its limits "
                    f"{lo:.6g} .. {hi:.6g} {unit}"
                )
        for group, values, start in (
            ("position", system.positions, s0.positions),
            ("stiffness", system.rates, s0.rates),
            ("orientation", system.orientations, s0.orientations),
        ):
            names = MOUNT_AXES if group == "stiffness" else COMPONENTS[group]
            for i, j in zip(*np.nonzero(values != start), strict=True):
                if (group, int(i), int(j)) not in varied:
                    out.append(
                        f"mount {s0.mounts[i].name} {names[j]} changed from {start[i, j]:.6g} "
                        f"to {values[i, j]:.6g}, but this design holds it"
                    )
        return out

    def changes_of(self, system: MountSystem, *, exact: bool = True) -> np.ndarray:
        """Normalised changes ``E`` that turn the start design into ``system``.

        Parameters outside the design space must be unchanged (else :class:`DesignError`).
        ``exact=False`` accepts a design whose linked rates moved by different factors (a
        design rounded to 1 N/m per rate): each factor then takes the axis that moved most,
        so that the size of change ``S`` is not understated.
        """
        E = np.zeros(self.size)
        for j, p in enumerate(self.parameters):
            m = system.mounts[p.mount_index]
            if p.group == "position":
                E[j] = p.change_of(m.position[p.component])
            elif p.group == "orientation":
                E[j] = p.change_of(m.orientation[p.component])
            else:
                k0 = np.asarray(self.system.mounts[p.mount_index].stiffness)[list(p.axes)]
                k1 = np.asarray(m.stiffness)[list(p.axes)]
                ratio = (k1 / np.where(k0 > 0, k0, 1.0))[k0 > 0]
                factor = np.mean(ratio) if exact else ratio[np.argmax(np.abs(ratio - 1.0))]
                E[j] = p.change_of(float(factor))
        if exact and not np.allclose(
            self.stiffness_matrix(E), system.stiffness_matrix(), rtol=1e-9, atol=1e-6
        ):
            raise DesignError("the design changes parameters outside this design space")
        return E


#: Written designs: 0.01 mm, 1 N/m and 0.001 deg (finer than any drawing or supplier sheet,
#: coarse enough that a file does not show 15 digits).
DEFAULT_ROUNDING: dict[str, Any] = {
    "position": 1e-5,
    "stiffness": ("absolute", 1.0),
    "orientation": 1e-3,
}


def _on_grid(value: float, step: float) -> float:
    steps = value / step
    if not math.isfinite(steps):  # a value too large for its grid stays as it is
        return float(value)
    return float(f"{round(steps) * step:.12g}")  # .12g: no 0.22500000000000003


def _on_grid_within(
    value: float, step: float, lo: float, hi: float, fallback: float | None = None
) -> float:
    """The grid point nearest ``value`` within ``[lo, hi]`` (a hard limit: rounding goes
    inward where it is active); ``fallback`` (default ``value``) where none lies inside."""
    near = _on_grid(value, step)
    if lo <= near <= hi or not math.isfinite(value / step):
        return near
    edge, inward = (hi, -1) if near > hi else (lo, 1)
    n = math.floor(edge / step) if inward < 0 else math.ceil(edge / step)
    for k in (n, n + inward):  # the second if printing to 12 digits crossed the edge
        c = float(f"{k * step:.12g}")
        if lo <= c <= hi:
            return c
    return float(value if fallback is None else fallback)


def _changed_on_grid(
    values: np.ndarray,
    initial: np.ndarray,
    step: float,
    box: np.ndarray | None = None,
    toward_start: bool = False,
) -> np.ndarray:
    """``values`` with the entries that differ from ``initial`` put on the grid (within
    ``box[..., 0] .. box[..., 1]`` where given; ``toward_start``: between the value and its
    start, or back at the start, so that no change grows)."""
    out = np.array(initial, dtype=float)
    changed = values != initial
    v = values[changed]
    if box is None and not toward_start:
        out[changed] = [_on_grid(x, step) for x in v]
        return out
    lo = np.full(v.shape, -np.inf) if box is None else box[..., 0][changed]
    hi = np.full(v.shape, np.inf) if box is None else box[..., 1][changed]
    start = np.nan_to_num(initial[changed], nan=0.0)  # (relative steps: the start is 0)
    if toward_start:
        lo, hi = np.maximum(lo, np.minimum(v, start)), np.minimum(hi, np.maximum(v, start))
    out[changed] = [
        _on_grid_within(x, step, a, b, x0 if toward_start else None)
        for x, a, b, x0 in zip(v, lo, hi, start, strict=True)
    ]
    return out


def round_design(
    system: MountSystem,
    initial: MountSystem,
    steps: Mapping[str, Any] | None = None,
    limits: Mapping[str, np.ndarray] | None = None,
    *,
    toward_start: bool = False,
) -> MountSystem:
    """``system`` with every value that differs from ``initial`` put on a grid.

    ``steps``: ``position`` (m) and ``orientation`` (deg) steps; ``stiffness`` as
    ``("absolute", N/m)`` or ``("relative", fraction)`` (changes in whole steps of the
    initial rate, e.g. 0.01: +3 %, -1 %). Unchanged values stay exactly as given, so fixed
    coordinates stay fixed, and so do the rates of a mount that is a catalogue part (``part``).
    Missing keys take :data:`DEFAULT_ROUNDING`. ``limits`` (:meth:`DesignSpace.value_limits`)
    are hard: a value goes to the nearest grid point inside them (inward where a limit is
    active), or stays as it is where none lies inside. ``toward_start`` rounds every change
    towards the start instead (no change grows: a size-of-change limit that held still holds).

    Examples
    --------
    >>> from mountopt import load_problem
    >>> v6 = load_problem("v6_diesel")
    >>> moved = v6.with_design(positions=v6.positions + 0.0012345)
    >>> round_design(moved, v6, {"position": 0.0005}).positions[0].tolist()
    [-0.224, -0.308, -0.198]
    >>> space = DesignSpace(v6, vary=["position"], bounds={"position": 0.0012})
    >>> round_design(moved, v6, {"position": 0.0005}, space.value_limits()).positions[0].tolist()
    [-0.224, -0.308, -0.198]
    >>> space = DesignSpace(v6, vary=["position"], bounds={"position": 0.0009})
    >>> round_design(moved, v6, {"position": 0.0005}, space.value_limits()).positions[0].tolist()
    [-0.2245, -0.3085, -0.1985]
    """
    grid = {**DEFAULT_ROUNDING, **(steps or {})}
    box = dict(limits or {})
    kind, k_step = grid["stiffness"]
    positions, rates, angles = system.positions, system.rates, system.orientations
    p0, r0, a0 = initial.positions, initial.rates, initial.orientations
    inward = {"toward_start": toward_start}
    new_p = _changed_on_grid(positions, p0, grid["position"], box.get("position"), **inward)
    new_a = _changed_on_grid(angles, a0, grid["orientation"], box.get("orientation"), **inward)
    rate_box = box.get("stiffness")
    if kind == "relative":
        with np.errstate(divide="ignore", invalid="ignore"):
            base = np.where(r0 > 0, r0, 1.0)
            ratio = np.where(r0 > 0, rates / base, 1.0)
            ratio_box = None if rate_box is None else rate_box / base[..., None] - 1.0
        stepped = _changed_on_grid(
            ratio - 1.0, np.where(rates != r0, np.nan, 0.0), k_step, ratio_box, **inward
        )
        new_r = np.where((r0 > 0) & (rates != r0), r0 * (stepped + 1.0), rates)
    else:
        new_r = _changed_on_grid(rates, r0, k_step, rate_box, **inward)
    # a catalogue part's rates are the part's: no grid moves them
    part = np.array([m.part is not None for m in system.mounts])
    new_r = np.where(part[:, None], rates, new_r)
    return system.with_design(positions=new_p, rates=new_r, orientations=new_a)
