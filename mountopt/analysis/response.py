"""Forced response: what the mounts transmit when the excitations drive the body.

The damped equation of motion of the paper (its eq. 1), harmonic at ``w = 2 pi f``::

    (K*(w) - w^2 M) x = Q,    Q = [f; m + (p - cg) x f] e^{i phase}

with the complex dynamic stiffness ``K*`` of :mod:`mountopt.model.dynamic_stiffness`. Each
mount transmits ``F_i = k_eff,i (D_i x)`` in its own axes (``R_i F_i`` in body axes); the
support carries their resultant force and moment.

Operating points are rpm values (each engine order at ``order * rpm / 60`` Hz) or plain
frequencies (every chosen excitation at that frequency). On a frequency axis the chosen
excitations may hold one engine order at most (with frequency-range loads): two orders meet
one frequency at different speeds, never together, so they are refused (a one-line error
naming them) rather than added; an order alone on a frequency axis is its response at the
speed ``60 f / order``. Excitations of the same order add
with their phases; different orders are different frequencies, so their amplitudes combine
as a root-sum-square (the amplitude of equal RMS; each order's own contribution is kept,
:meth:`ForcedResponse.by_order`). Frequency-range excitations act on a frequency axis,
inside their range.

Peaks of vectors. A harmonic vector ``F(t) = Re(F e^{i w t})`` (``F = a + i b``) traces an
ellipse; its largest length over the cycle is the larger semi-axis,
``sqrt((|a|^2 + |b|^2 + |F^T F|) / 2)`` (:func:`ellipse_peak`), between ``|F| / sqrt 2`` (a
circle) and ``|F| = sqrt(|a|^2 + |b|^2)`` (a line). The resultant support force and moment,
a mount's force vector and a point's acceleration are reported by that peak; their RMS over
the cycle, ``|F| / sqrt 2``, under ``*_rms`` names. A scalar (one mount axis, one DOF) has its
amplitude as its peak. ``rss_mount_force_n`` is the root-sum-square of every mount axis's
amplitude (an index of all the mounts, not a vector's length): ``sqrt 2`` times the RMS of
all mount forces over the cycle.

Transmissibility, the conventional definitions (each a ratio of peaks):

* ``transmissibility`` (force transmissibility): the peak resultant force into the support
  over the peak applied force, where a force is applied (a moment applied with it adds its
  own share of force to the numerator); NaN where only a moment is applied. One DOF, a mass
  ``m`` on a spring ``k (1 + i eta)``: ``T = |k (1 + i eta)| / |k (1 + i eta) - m w^2|``
  ``= sqrt((1 + eta^2) / ((1 - r^2)^2 + eta^2))``, ``r = w / w_n``.
* ``moment_transmissibility``: the peak resultant moment into the support about the C.G.
  over the peak applied moment about the C.G. (that of an off-centre force included). One
  DOF, a rotation ``J`` on a rotational stiffness ``k_r = sum k a^2``: the same formula with
  ``w_n = sqrt(k_r / J)``. Two mounts at ``+-a`` under a torque transmit it as a couple:
  their forces ``+-M_t / (2 a)``, a resultant force of zero.
* ``force_per_moment_n_per_nm``: the RSS mount force per unit applied moment (N per N m),
  what a torque excitation (a crank torque) puts into the mounts.

Two solvers give the same answer (the tests compare them): where ``K* = K + i D + i w C``
(no frequency tables, no viscous damper on a flexible support) one eigen-decomposition of
the 12-state system gives every frequency, ``x = sum_j a_j (b_j . Q) / (i w - s_j)``;
otherwise one batched complex solve per frequency. Either is one vectorised pass over all
frequency points, not a Python loop.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from mountopt.errors import DesignError, Keyword, MountoptWarning, check_count, did_you_mean
from mountopt.model.dynamic_stiffness import (
    constant_rates,
    deflection_maps,
    dynamic_stiffness,
    effective_rates,
    rate_tables,
)
from mountopt.model.system import DOF_LABELS, MOUNT_AXES, MountSystem
from mountopt.model.validate import check_band

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "METHODS",
    "ForcedResponse",
    "Harmonic",
    "RangeEnd",
    "UnboundedResonance",
    "UnboundedResponseWarning",
    "driven_alike",
    "ellipse_peak",
    "ellipse_peak2",
    "frequency_response",
    "harmonics",
    "operating_axis",
    "peak_at_range_end",
]

METHODS = ("auto", "modal", "direct")
DEFAULT_POINTS = 201
#: Frequency points per vectorised pass (bounds memory to ~100 MB for 100 mounts).
CHUNK = 50_000
#: The state-space route is used only when its eigenvector matrix is this well conditioned
#: (the error of the expansion grows with it); otherwise the direct solve.
MODAL_MAX_CONDITION = 1e8


@dataclass(frozen=True, eq=False)
class Harmonic:
    """One harmonic of the excitation at every operating point: frequencies and load.

    The load is ``sum_e vector_e * scale_e(f)`` over the harmonic's excitations (``parts``).
    """

    label: str
    order: float | None
    frequency_hz: np.ndarray = field(repr=False)  # (N,)
    parts: tuple[tuple[np.ndarray, np.ndarray], ...] = field(repr=False)  # ((6,), (N,)) each
    excitations: tuple[str, ...] = ()

    @cached_property
    def load(self) -> np.ndarray:
        """``(N, 6)`` complex load about the C.G. at every point."""
        return sum(scale[:, None] * vec[None, :] for vec, scale in self.parts)


def chosen_excitations(system: MountSystem, excitation: str | None) -> list[Any]:
    if not system.excitations:
        raise DesignError(
            f"{system.name}: no [[excitations]] in the problem: add one (force/moment, "
            "order or frequency_hz) for a forced response"
        )
    if excitation is None:
        return list(system.excitations)
    names = [e.name for e in system.excitations]
    if excitation not in names:
        raise DesignError(f"unknown excitation {excitation!r}" + did_you_mean(excitation, names))
    return [system.excitations[names.index(excitation)]]


def operating_axis(
    system: MountSystem, rpm: Any = None, frequency_hz: Any = None
) -> tuple[str, tuple[float, float]]:
    """The axis (``"rpm"`` or ``"frequency_hz"``) and range of a response: the one given,
    else the problem's ``[operating]`` (rpm first)."""
    if rpm is not None and frequency_hz is not None:
        raise DesignError("give an rpm range or a frequency range, not both")
    if rpm is not None:
        return "rpm", check_band(rpm, "rpm range")
    if frequency_hz is not None:
        return "frequency_hz", check_band(frequency_hz, "frequency range")
    op = system.operating
    if op is None:
        raise DesignError(
            f"{system.name}: no range: give ", Keyword("rpm", "(lo, hi)"), " or ",
            Keyword("frequency_hz", "(lo, hi)"), ", or an [operating] table in the problem file",
        )  # fmt: skip
    if op.rpm is not None:
        return "rpm", op.rpm
    return "frequency_hz", op.frequency_hz  # type: ignore[return-value]


def harmonics(
    system: MountSystem, axis: str, values: np.ndarray, excitation: str | None = None
) -> tuple[list[Harmonic], list[str]]:
    """The harmonics of the chosen excitations at each operating point, and notes."""
    chosen = chosen_excitations(system, excitation)
    v = np.asarray(values, dtype=float)
    cg = system.body.cg
    notes: list[str] = []
    _check_loads(system, chosen, axis, v)
    if axis == "frequency_hz":
        orders = sorted({e.order for e in chosen if e.order is not None})
        if len(orders) > 1:
            # orders n and m meet one frequency f at different speeds (60 f / n, 60 f / m):
            # never together, so no coherent sum (nor an RSS) of them means anything there
            names = ", ".join(f"{e.name} (order {e.order:g})" for e in chosen if e.order)
            raise DesignError(
                f"engine orders {', '.join(f'{o:g}' for o in orders)} on a frequency axis: "
                f"{names} meet one frequency at different speeds; give one of them "
                "(--excitation NAME) or an rpm axis (--rpm LO HI)"
            )
        parts = tuple((e.load_vector(cg), e.scale(v)) for e in chosen)
        return [Harmonic("frequency", None, v, parts, tuple(e.name for e in chosen))], notes
    ordered = [e for e in chosen if e.order is not None]
    skipped = [e.name for e in chosen if e.order is None]
    if skipped:
        notes.append(
            "not an engine order, so not on an rpm axis: " + ", ".join(skipped) + " (use a "
            "frequency range)"
        )
    if not ordered:
        raise DesignError(
            "no engine-order excitation (order = ...) for an rpm axis; use a frequency range"
        )
    out = []
    for order in sorted({e.order for e in ordered}):
        group = [e for e in ordered if e.order == order]
        f = order * v / 60.0
        parts = tuple((e.load_vector(cg), e.scale(f)) for e in group)
        out.append(Harmonic(f"order {order:g}", order, f, parts, tuple(e.name for e in group)))
    return out, notes


def _check_loads(system: MountSystem, chosen: Sequence[Any], axis: str, v: np.ndarray) -> None:
    """Every load within :data:`~mountopt.model.forcing.MAX_LOAD` over the range (a
    ``speed_squared`` law from a tiny reference speed grows past any number)."""
    from mountopt.model.forcing import MAX_LOAD

    for e in chosen:
        key = e.load_key(system.body.cg)
        if key is not None:
            raise DesignError(f"excitation {e.name!r}: its {key} puts the load above {MAX_LOAD:g}")
        if e.reference_frequency_hz is None:
            continue
        if axis == "rpm":
            if e.order is None:
                continue
            f = e.order * v / 60.0
        else:
            f = v
        with np.errstate(all="ignore"):
            top = float(np.max(e.scale(f))) * float(np.abs(e.load_vector(system.body.cg)).max())
        if not top <= MAX_LOAD:
            ref = "reference_rpm" if e.order is not None else "reference_hz"
            raise DesignError(
                f"excitation {e.name!r}: speed_squared from {ref} = {getattr(e, ref):g} puts "
                f"the load at {top:.3g} (N, N m) in the range, above {MAX_LOAD:g}: check {ref}"
            )


class _Solver:
    """``x(w)`` for loads at many frequencies, by the state-space expansion or directly."""

    def __init__(self, system: MountSystem, method: str) -> None:
        if method not in METHODS:
            raise DesignError(f"unknown response method {method!r}" + did_you_mean(method, METHODS))
        self.system = system
        s = system
        self.maps = np.array(deflection_maps(s.positions, s.orientations, s.body.cg))
        self.mass = s.mass_matrix()
        self.method = "direct"
        if method in ("auto", "modal") and constant_rates(system) and self._decompose():
            self.method = "modal"
        if method == "modal" and self.method != "modal":
            raise DesignError(
                "the modal (state-space) response needs constant rates: no frequency tables "
                "and no viscous damper on a flexible support; use method='direct'"
            )

    def _decompose(self) -> bool:
        keff = effective_rates(self.system, [0.0])[0]  # k (1 + i eta), in series: K* - i w C
        kr, ki = dynamic_stiffness(self.maps, keff.real, keff.imag)
        _, _, c, _ = rate_tables(self.system, [0.0])
        cv, _ = dynamic_stiffness(self.maps, c, np.zeros_like(c))
        minv = np.linalg.inv(self.mass)
        top = np.hstack([np.zeros((6, 6)), np.eye(6)])
        bottom = np.hstack([-minv @ (kr + 1j * ki), -minv @ cv])
        lam, vec = np.linalg.eig(np.vstack([top, bottom]))
        if np.linalg.cond(vec) > MODAL_MAX_CONDITION:
            return False
        vinv = np.linalg.inv(vec)
        self.poles = lam
        self.out_map = vec[:6]  # x = out_map diag(1/(iw - s)) in_map Q
        self.in_map = vinv[:, 6:] @ minv
        return True

    def displacement(self, h: Harmonic) -> np.ndarray:
        """Complex C.G. motion ``(N, 6)`` of a harmonic at its frequencies."""
        frequency_hz = h.frequency_hz
        out = np.empty((frequency_hz.size, 6), dtype=complex)
        for a in range(0, frequency_hz.size, CHUNK):
            f = frequency_hz[a : a + CHUNK]
            w = 2.0 * math.pi * f
            if self.method == "modal":
                # sum_e scale_e(f) (b . Q_e): each excitation's modal weights, once
                coef = sum(
                    scale[a : a + CHUNK, None] * (self.in_map @ vec)[None, :]
                    for vec, scale in h.parts
                )
                out[a : a + CHUNK] = (
                    coef / (1j * w[:, None] - self.poles[None, :])
                ) @ self.out_map.T
            else:
                q = h.load[a : a + CHUNK]
                keff = effective_rates(self.system, f)
                kr, ki = dynamic_stiffness(self.maps, keff.real, keff.imag)
                dyn = kr + 1j * ki - (w**2)[:, None, None] * self.mass
                out[a : a + CHUNK] = np.linalg.solve(dyn, q[:, :, None])[:, :, 0]
        return out

    def mount_forces(self, frequency_hz: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Complex force of each mount in its own axes, ``(N, n, 3)``."""
        keff = effective_rates(self.system, frequency_hz)
        n = self.maps.shape[0]
        deflection = (x @ self.maps.reshape(3 * n, 6).T).reshape(x.shape[0], n, 3)
        return keff * deflection


#: Operating points of one response at most: every point keeps its complex motions and
#: mount forces (about 1.1 KB a point for four mounts, more with more mounts).
MAX_POINTS = 1_000_000
_MEMORY = "each point keeps its motions and forces, about 1.1 KB for four mounts"


def _grid(rng: tuple[float, float], points: int) -> np.ndarray:
    if isinstance(points, bool) or not isinstance(points, int | np.integer) or points < 2:
        raise DesignError(f"points must be an integer >= 2, got {points!r}")
    check_count("points", int(points), MAX_POINTS, _MEMORY, minimum=2)
    return np.linspace(rng[0], rng[1], int(points))


def driven_alike(reference: MountSystem, other: MountSystem) -> tuple[MountSystem, str | None]:
    """``other`` under ``reference``'s excitations and operating range, and a note when that
    changed what ``other`` had: two designs of one machine compared under one load (a
    redesign written from a file without ``[[excitations]]`` has none of its own).

    Examples
    --------
    >>> from mountopt import load_problem
    >>> idle, v6 = load_problem("v6_diesel_idle"), load_problem("v6_diesel")
    >>> driven, note = driven_alike(idle, v6)
    >>> [e.name for e in driven.excitations], note is None
    (['crank_torque'], True)
    """
    same = other.excitations == reference.excitations and other.operating == reference.operating
    if same:
        return other, None
    note = None
    if other.excitations:
        note = (
            f"{other.name} is compared under the excitations and operating range of "
            f"{reference.name}, not its own"
        )
    return other.replace(excitations=reference.excitations, operating=reference.operating), note


def frequency_response(
    system: MountSystem,
    rpm: Sequence[float] | None = None,
    frequency_hz: Sequence[float] | None = None,
    *,
    points: int = DEFAULT_POINTS,
    values: Sequence[float] | np.ndarray | None = None,
    excitation: str | None = None,
    method: str = "auto",
    body_points: Mapping[str, Sequence[float]] | None = None,
    at: str | None = None,
) -> ForcedResponse:
    """The steady-state forced response over an rpm or frequency range (with force-deflection
    curves: about an operating point, ``at``).

    Parameters
    ----------
    system : MountSystem
        With ``[[excitations]]`` (and, for the default range, ``[operating]``).
    rpm, frequency_hz : (lo, hi), optional
        The range (one of them); default the problem's operating range.
    points : int
        Points of the linear grid over the range (default 201).
    values : array, optional
        Explicit operating points instead of the linear grid (rpm or Hz, by the axis).
    excitation : str, optional
        One excitation by name; default all, acting together.
    method : {"auto", "modal", "direct"}
        The solver (see the module docs); ``auto`` takes the state-space expansion where
        it is exact.
    body_points : mapping, optional
        Named points of the body (m, the mounts' axes) whose motion is reported.
    at : str, optional
        With curves, the load case whose equilibrium the response is taken about (default
        ``"gravity"``): each curve axis at its tangent rate there; a note says which.

    Examples
    --------
    >>> from mountopt import load_problem
    >>> r = frequency_response(load_problem("v6_diesel_idle"), points=31)
    >>> r.axis, len(r.values), bool(r.rss_mount_force_n.max() > 0)
    ('rpm', 31, True)
    """
    chosen_excitations(system, excitation)  # no excitation is the first thing to say
    axis, rng = operating_axis(system, rpm, frequency_hz)
    v = _grid(rng, points) if values is None else np.asarray(values, dtype=float).ravel()
    check_count("operating points", max(v.size, 1), MAX_POINTS, _MEMORY)
    if v.size == 0 or not np.all(np.isfinite(v)) or np.any(v < 0):
        raise DesignError("operating points must be finite and not negative")
    harm, notes = harmonics(system, axis, v, excitation)
    if system.has_curves or at is not None:
        from mountopt.analysis.operating_point import operating_point

        op = operating_point(system, at)
        system = op.linear
        if not op.is_linear:
            notes.append(op.description)
    solver = _Solver(system, method)
    xs = [solver.displacement(h) for h in harm]
    forces = [solver.mount_forces(h.frequency_hz, x) for h, x in zip(harm, xs, strict=True)]
    points_ = {k: tuple(float(c) for c in p) for k, p in (body_points or {}).items()}
    out = ForcedResponse(
        system, axis, v, tuple(harm), tuple(xs), tuple(forces), solver.method, tuple(notes), points_
    )
    if out.unbounded:
        import warnings

        warnings.warn(out.unbounded_note(), UnboundedResponseWarning, stacklevel=2)
    else:
        with np.errstate(all="ignore"):  # the overflow is said below, not as numpy's warning
            bad = ~np.isfinite(out.rss_mount_force_n)
        if bad.any():  # damping or loads that overflow: no number of a response is one
            raise DesignError(
                f"{system.name}: the forced response is beyond floating point at "
                f"{int(bad.sum())} of {bad.size} operating points (a loss_factor, damping or "
                "excitation far beyond any mount's?)"
            )
    return out


def _abs2(z: np.ndarray) -> np.ndarray:
    """``|z|^2`` without the square root of ``abs``."""
    return z.real**2 + z.imag**2


def _rss(parts: Sequence[np.ndarray]) -> np.ndarray:
    """Root-sum-square over harmonics of squared magnitudes (same shapes)."""
    return np.sqrt(sum(_abs2(p) for p in parts))


@dataclass(frozen=True)
class RangeEnd:
    """A peak that sits on an end of the operating range, and the resonance nearest it.

    ``side`` ``"lower"`` or ``"upper"``; ``at`` the end (rpm or Hz, the response's axis);
    ``resonance`` where the nearest natural frequency of a mode the load excites meets the
    order that dominates the peak, on the same axis (beyond the end where there is one),
    ``mode`` its number,
    ``frequency_hz`` its natural frequency, ``order`` the order (None on a frequency axis).
    """

    side: str
    at: float
    resonance: float
    mode: int
    frequency_hz: float
    order: float | None

    def to_dict(self) -> dict[str, Any]:
        import dataclasses

        return dataclasses.asdict(self)

    def describe(self, axis: str) -> str:
        """One line for a report."""
        unit = "rpm" if axis == "rpm" else "Hz"
        order = f", order {self.order:g}" if self.order is not None else ""
        return (
            f"the peak sits on the {self.side} end of the range ({self.at:g} {unit}); the "
            f"nearest resonance is mode {self.mode} ({self.frequency_hz:.3f} Hz{order}) at "
            f"{self.resonance:.4g} {unit}"
        )


def peak_at_range_end(
    response: ForcedResponse, values: np.ndarray | None = None
) -> RangeEnd | None:
    """Where a measure (default the RSS mount force) peaks on an end of the range: that end
    and the nearest resonance (:class:`RangeEnd`); None when the peak is inside the range."""
    from mountopt.analysis.modal import own_frequency_modes

    v = response.rss_mount_force_n if values is None else np.asarray(values, dtype=float)
    k = int(np.nanargmax(v))
    if 0 < k < v.size - 1:
        return None
    side = "lower" if k == 0 else "upper"
    # the order that carries most of the peak, the modes its load excites (modal
    # participation |u_j . Q| above 1e-3 of the largest), and where they meet it on this axis
    n_harm = len(response.harmonics)
    j = int(np.argmax([response.harmonic(h).rss_mount_force_n[k] for h in range(n_harm)]))
    harmonic = response.harmonics[j]
    lam, u, _, _ = own_frequency_modes(response.system)
    f = np.sqrt(np.clip(lam, 0.0, None)) / (2 * math.pi)
    participation = np.abs(u.T @ harmonic.load[k])
    excited = np.flatnonzero(participation >= 1e-3 * participation.max())
    order = harmonic.order
    on_axis = f if response.axis == "frequency_hz" else 60.0 * f / float(order)
    end = float(response.values[k])
    past = on_axis[excited] > end if side == "upper" else on_axis[excited] < end
    pool = excited[past] if past.any() else excited
    m = int(pool[np.argmin(np.abs(on_axis[pool] - end))])
    return RangeEnd(side, end, float(on_axis[m]), m + 1, float(f[m]), order)


class UnboundedResponseWarning(MountoptWarning):
    """An undamped system driven through a resonance: the response there is unbounded, so a
    peak read from any grid is the grid's, not the system's."""


@dataclass(frozen=True)
class UnboundedResonance:
    """An undamped mode the load excites inside the range: ``mode`` (1-6) at its natural
    frequency ``frequency_hz``, met at ``at`` on the response's axis by ``order`` (None on a
    frequency axis)."""

    mode: int
    frequency_hz: float
    at: float
    order: float | None

    def to_dict(self) -> dict[str, Any]:
        import dataclasses

        return dataclasses.asdict(self)

    def describe(self, axis: str) -> str:
        unit = "rpm" if axis == "rpm" else "Hz"
        order = f" by order {self.order:g}" if self.order is not None else ""
        f = f"{self.frequency_hz:.4g}"
        return f"mode {self.mode} ({f} Hz) excited{order} at {self.at:.4g} {unit}"


def undamped(system: MountSystem) -> bool:
    """No loss factor and no viscous damping anywhere (frequency tables included)."""
    for m in system.mounts:
        if any(m.loss_factor) or any(m.damping):
            return False
        table = None if m.dynamic is None else m.dynamic.loss_factor
        if table is not None and any(v for r in table for v in r):
            return False
    return True


def unbounded_resonances(response: ForcedResponse) -> tuple[UnboundedResonance, ...]:
    """The undamped modes the load excites inside the range (empty for a damped system):
    at each the steady-state response is unbounded. A mode is excited where its modal
    participation ``|u_j . Q|`` is at least 1e-3 of the largest at the nearest point."""
    if not undamped(response.system):
        return ()
    from mountopt.analysis.modal import own_frequency_modes

    lam, u, _, _ = own_frequency_modes(response.system)
    f = np.sqrt(np.clip(lam, 0.0, None)) / (2 * math.pi)
    out = []
    for h in response.harmonics:
        load = h.load
        active = np.flatnonzero(np.abs(load).max(axis=1) > 0)
        if active.size == 0:
            continue
        fh = h.frequency_hz[active]
        for j in range(f.size):
            if not fh.min() <= f[j] <= fh.max():
                continue
            k = active[int(np.argmin(np.abs(fh - f[j])))]
            participation = np.abs(u.T @ load[k])
            if participation[j] >= 1e-3 * participation.max() > 0:
                at = f[j] if h.order is None else 60.0 * f[j] / h.order
                out.append(UnboundedResonance(j + 1, float(f[j]), float(at), h.order))
    return tuple(sorted(out, key=lambda r: r.at))


def _none_for_nan(values: np.ndarray) -> list[float | None]:
    return [None if math.isnan(v) else float(v) for v in values]


def ellipse_peak2(v: np.ndarray) -> np.ndarray:
    """Square of the largest ``|Re(v e^{i w t})|`` over a cycle, for complex vectors ``v``
    ``(..., k)``: ``(sum |v_j|^2 + |sum v_j^2|) / 2``, the larger semi-axis of the ellipse.

    Examples
    --------
    >>> float(ellipse_peak2(np.array([1.0, 1.0j]))), float(ellipse_peak2(np.array([3.0, 4.0])))
    (1.0, 25.0)
    """
    v = np.asarray(v)
    return 0.5 * (_abs2(v).sum(axis=-1) + np.abs((v * v).sum(axis=-1)))


def ellipse_peak(v: np.ndarray) -> np.ndarray:
    """The largest length over a cycle of harmonic vectors ``v`` (``(..., k)`` complex)."""
    return np.sqrt(ellipse_peak2(v))


def _peak_rss(parts: Sequence[np.ndarray]) -> np.ndarray:
    """Per harmonic the vector's peak over its cycle, root-sum-square over harmonics."""
    return np.sqrt(sum(ellipse_peak2(p) for p in parts))


def _rms(parts: Sequence[np.ndarray]) -> np.ndarray:
    """RMS over the cycle of vectors (``|v| / sqrt 2``), root-sum-square over harmonics."""
    return np.sqrt(sum(_abs2(p).sum(axis=-1) for p in parts) / 2.0)


@dataclass(frozen=True, eq=False)
class ForcedResponse:
    """The steady-state response at every operating point (see :func:`frequency_response`).

    Arrays are per harmonic (``harmonics[h]``): C.G. motion ``x[h]`` ``(N, 6)`` and mount
    forces in local axes ``mount_forces_local[h]`` ``(N, n, 3)``, complex amplitudes. The
    measures below combine harmonics by root-sum-square.
    """

    system: MountSystem = field(repr=False)
    axis: str
    values: np.ndarray = field(repr=False)
    harmonics: tuple[Harmonic, ...] = field(repr=False)
    x: tuple[np.ndarray, ...] = field(repr=False)
    mount_forces_local: tuple[np.ndarray, ...] = field(repr=False)
    method: str = "direct"
    notes: tuple[str, ...] = ()
    body_points: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)

    # --- forces ------------------------------------------------------------------------
    @cached_property
    def _rotations(self) -> np.ndarray:
        from mountopt.model.assembly import rotation_matrix

        return np.array([rotation_matrix(np.asarray(m.orientation)) for m in self.system.mounts])

    @cached_property
    def mount_forces_body(self) -> tuple[np.ndarray, ...]:
        """Per harmonic: each mount's force in body axes ``R_i F_i``, ``(N, n, 3)``."""
        return tuple(np.einsum("nab,Nnb->Nna", self._rotations, f) for f in self.mount_forces_local)

    @property
    def rss_mount_force_n(self) -> np.ndarray:
        """``sqrt(sum |F_ia|^2)`` over every mount axis's amplitude (and harmonics), N: the RSS
        of the mount forces (``sqrt 2`` times their RMS over the cycle; not a vector's peak)."""
        return np.sqrt(sum(_abs2(f).sum(axis=(1, 2)) for f in self.mount_forces_local))

    @cached_property
    def support_force(self) -> tuple[np.ndarray, ...]:
        """Per harmonic: the resultant force the mounts put on the support, body axes."""
        return tuple(f.sum(axis=1) for f in self.mount_forces_body)

    @cached_property
    def support_moment(self) -> tuple[np.ndarray, ...]:
        """Per harmonic: the resultant moment about the C.G. (N m), body axes."""
        arms = self.system.positions - np.asarray(self.system.body.cg)
        return tuple(np.cross(arms[None], f).sum(axis=1) for f in self.mount_forces_body)

    @property
    def total_force_n(self) -> np.ndarray:
        """Peak of the resultant support force over the cycle (the larger semi-axis of its
        ellipse; orders RSS), N."""
        return _peak_rss(self.support_force)

    @property
    def total_force_rms_n(self) -> np.ndarray:
        """RMS over the cycle of the resultant support force (orders RSS), N."""
        return _rms(self.support_force)

    @property
    def total_moment_nm(self) -> np.ndarray:
        """Peak of the resultant support moment about the C.G. over the cycle, N m."""
        return _peak_rss(self.support_moment)

    @property
    def total_moment_rms_nm(self) -> np.ndarray:
        """RMS over the cycle of the resultant support moment about the C.G., N m."""
        return _rms(self.support_moment)

    @property
    def mount_peak_forces(self) -> pd.DataFrame:
        """Each mount's peak force over the cycle (its force vector's ellipse), N, one column
        per mount."""
        import pandas as pd

        peak = np.sqrt(sum(ellipse_peak2(f) for f in self.mount_forces_local))
        return pd.DataFrame(
            peak, index=self._index(), columns=pd.Index(self.system.mount_names, name="mount")
        )

    @property
    def applied_force_n(self) -> np.ndarray:
        """Peak applied force over the cycle (orders RSS), N."""
        return _peak_rss([h.load[:, :3] for h in self.harmonics])

    @property
    def applied_moment_nm(self) -> np.ndarray:
        """Peak applied moment about the C.G. over the cycle (orders RSS), N m."""
        return _peak_rss([h.load[:, 3:] for h in self.harmonics])

    @property
    def transmissibility(self) -> np.ndarray:
        """Force transmissibility: peak resultant force into the support over the peak applied
        force; NaN where no force is applied (see the module docs)."""
        fa = self.applied_force_n
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(fa > 0, self.total_force_n / fa, np.nan)

    @property
    def moment_transmissibility(self) -> np.ndarray:
        """Peak resultant moment into the support over the peak applied moment, both about
        the C.G.; NaN where no moment is applied (see the module docs)."""
        ma = self.applied_moment_nm
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(ma > 0, self.total_moment_nm / ma, np.nan)

    @property
    def force_per_moment_n_per_nm(self) -> np.ndarray:
        """RSS mount force per unit applied moment (N per N m); NaN where no moment."""
        ma = self.applied_moment_nm
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(ma > 0, self.rss_mount_force_n / ma, np.nan)

    @property
    def isolation_db(self) -> np.ndarray:
        """``-20 log10(transmissibility)`` (the force transmissibility): positive where the
        mounts isolate."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return -20.0 * np.log10(self.transmissibility)

    @property
    def mount_forces(self) -> pd.DataFrame:
        """Force magnitude of every mount and local axis (N), one row per operating point."""
        import pandas as pd

        n = len(self.system.mounts)
        mag = _rss(self.mount_forces_local).reshape(len(self.values), n * 3)
        cols = pd.MultiIndex.from_product(
            [self.system.mount_names, MOUNT_AXES], names=["mount", "axis"]
        )
        return pd.DataFrame(mag, index=self._index(), columns=cols)

    # --- motion --------------------------------------------------------------------------
    def cg(self, kind: str = "acceleration") -> pd.DataFrame:
        """C.G. motion magnitudes per DOF: ``displacement`` (m, rad), ``velocity`` or
        ``acceleration`` (m/s^2, rad/s^2)."""
        import pandas as pd

        power = {"displacement": 0, "velocity": 1, "acceleration": 2}
        if kind not in power:
            raise DesignError(f"unknown motion {kind!r}" + did_you_mean(kind, power))
        parts = [
            x * (2 * math.pi * h.frequency_hz[:, None]) ** power[kind]
            for h, x in zip(self.harmonics, self.x, strict=True)
        ]
        return pd.DataFrame(_rss(parts), index=self._index(), columns=list(DOF_LABELS))

    def point_motion(
        self, where: str | Sequence[float], kind: str = "acceleration"
    ) -> tuple[np.ndarray, ...]:
        """Per harmonic: the complex motion ``(N, 3)`` of a body point (name or coordinates)."""
        from mountopt.model.assembly import mount_transform

        p = self.body_points[where] if isinstance(where, str) else tuple(where)
        t = mount_transform(np.asarray(p, dtype=float) - np.asarray(self.system.body.cg))
        power = {"displacement": 0, "velocity": 1, "acceleration": 2}[kind]
        return tuple(
            (x @ t.T) * (2 * math.pi * h.frequency_hz[:, None]) ** power
            for h, x in zip(self.harmonics, self.x, strict=True)
        )

    def point(self, where: str | Sequence[float], kind: str = "acceleration") -> pd.DataFrame:
        """Motion magnitudes (x, y, z) of a body point (by name or coordinates)."""
        import pandas as pd

        parts = self.point_motion(where, kind)
        return pd.DataFrame(_rss(parts), index=self._index(), columns=["x", "y", "z"])

    def point_peak(self, where: str | Sequence[float], kind: str = "acceleration") -> np.ndarray:
        """The peak over the cycle of a body point's motion vector (its ellipse; orders RSS)."""
        return _peak_rss(self.point_motion(where, kind))

    # --- orders ------------------------------------------------------------------------------
    def harmonic(self, k: int) -> ForcedResponse:
        """The response to harmonic ``k`` alone (one engine order, or the frequency axis's
        one harmonic): every measure of it is that order's contribution."""
        import dataclasses

        return dataclasses.replace(
            self,
            harmonics=(self.harmonics[k],),
            x=(self.x[k],),
            mount_forces_local=(self.mount_forces_local[k],),
        )

    def by_order(self, measure: str = "rss_mount_force_n") -> pd.DataFrame:
        """Each harmonic's contribution to a measure (one column per order); the combined
        measure is their root-sum-square."""
        import pandas as pd

        return pd.DataFrame(
            {h.label: getattr(self.harmonic(k), measure) for k, h in enumerate(self.harmonics)},
            index=self._index(),
        )

    # --- what drives it ----------------------------------------------------------------------
    @property
    def per_input(self) -> str | None:
        """``"per 1 N m of crank_torque"`` when the response is to one excitation of unit size
        (a force of 1 N or a moment of 1 N m, not both, of constant amplitude): every force
        is then per unit input, and the labels say so. None otherwise.

        Examples
        --------
        >>> from mountopt import load_problem
        >>> frequency_response(load_problem("v6_diesel_idle"), points=3).per_input
        'per 1 N m of crank_torque'
        """
        names = {n for h in self.harmonics for n in h.excitations}
        chosen = [e for e in self.system.excitations if e.name in names]
        if len(chosen) != 1 or chosen[0].amplitude != "constant":
            return None
        e = chosen[0]
        force, moment = np.linalg.norm(e.force), np.linalg.norm(e.moment)
        if moment == 0 and np.isclose(force, 1.0, rtol=1e-12):
            return f"per 1 N of {e.name}"
        if force == 0 and np.isclose(moment, 1.0, rtol=1e-12):
            return f"per 1 N m of {e.name}"
        return None

    def unit_label(self, unit: str) -> str:
        """``unit`` with :attr:`per_input` (``"N per 1 N m of crank_torque"``), or as it is."""
        return f"{unit} {self.per_input}" if self.per_input else unit

    # --- tables ----------------------------------------------------------------------------
    def _index(self) -> pd.Index:
        import pandas as pd

        return pd.Index(self.values, name=self.axis)

    def to_frame(self) -> pd.DataFrame:
        """One row per operating point: frequencies, force measures, every mount's forces.

        Columns: ``frequency_hz`` on an rpm axis (one per order with several,
        ``frequency_hz_order_2``; on a frequency axis the index is the frequency),
        ``rss_mount_force_n`` (and each order's), ``total_force_n`` / ``total_moment_nm``
        (the resultant's peak over the cycle) and their ``*_rms``, ``transmissibility`` (force:
        resultant over applied; empty where no force is applied), ``moment_transmissibility``,
        ``force_per_moment_n_per_nm``, ``isolation_db`` (``-20 log10`` of the force
        transmissibility: empty under a moment alone, whose measure is
        ``moment_transmissibility``), the C.G.'s and the named points' accelerations, and
        every mount axis's force (``1.compression_n``). Forces are N, or N per unit input
        where :attr:`per_input` says so.
        """
        import pandas as pd

        df = pd.DataFrame(index=self._index())
        for h in self.harmonics:
            if self.axis == "frequency_hz" and np.array_equal(h.frequency_hz, self.values):
                continue  # the index is this frequency already (no second frequency_hz)
            name = (
                "frequency_hz"
                if len(self.harmonics) == 1
                else f"frequency_hz_{h.label.replace(' ', '_')}"
            )
            df[name] = h.frequency_hz
        df["rss_mount_force_n"] = self.rss_mount_force_n
        if len(self.harmonics) > 1:
            for label, col in self.by_order().items():
                df[f"rss_mount_force_n_{label.replace(' ', '_')}"] = col
        df["total_force_n"] = self.total_force_n
        df["total_force_rms_n"] = self.total_force_rms_n
        df["total_moment_nm"] = self.total_moment_nm
        df["total_moment_rms_nm"] = self.total_moment_rms_nm
        df["transmissibility"] = self.transmissibility
        df["moment_transmissibility"] = self.moment_transmissibility
        df["force_per_moment_n_per_nm"] = self.force_per_moment_n_per_nm
        df["isolation_db"] = self.isolation_db
        acc = self.cg("acceleration")
        for d in DOF_LABELS:
            df[f"cg_acceleration_{d}"] = acc[d]
        for name in self.body_points:
            pt = self.point(name)
            for c in ("x", "y", "z"):
                df[f"{name}_acceleration_{c}"] = pt[c]
        forces = self.mount_forces
        for (mount, ax), col in forces.items():
            df[f"{mount}.{ax}_n"] = col
        return df

    @cached_property
    def unbounded(self) -> tuple[UnboundedResonance, ...]:
        """Undamped modes excited inside the range (:func:`unbounded_resonances`): where
        there is one, the response is unbounded and a peak on a grid is the grid's."""
        return unbounded_resonances(self)

    def unbounded_note(self) -> str:
        """One line on :attr:`unbounded` (empty if the response is bounded)."""
        if not self.unbounded:
            return ""
        where = "; ".join(r.describe(self.axis) for r in self.unbounded)
        return (
            f"{self.system.name}: no damping (no loss_factor or damping on any mount) and "
            f"{where}, inside the range: the response is unbounded there, so a peak depends "
            "on the grid; give the mounts a loss_factor (rubber: about 0.1) or damping"
        )

    def peak_at_range_end(self, measure: str = "rss_mount_force_n") -> RangeEnd | None:
        """A peak of ``measure`` on an end of the range, and the nearest resonance, or None
        (:func:`peak_at_range_end`)."""
        return peak_at_range_end(self, np.asarray(getattr(self, measure), dtype=float))

    def peak(self, measure: str = "rss_mount_force_n") -> tuple[float, float]:
        """``(largest value, operating point where it occurs)`` of a measure."""
        values = np.asarray(getattr(self, measure), dtype=float)
        k = int(np.nanargmax(values))
        return float(values[k]), float(self.values[k])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the operating points, the measures and each mount's forces."""
        first = self.harmonics[0]
        forces = self.mount_forces
        out: dict[str, Any] = {
            "system": self.system.name,
            "axis": self.axis,
            self.axis: self.values.tolist(),
            "frequency_hz": first.frequency_hz.tolist(),
            "harmonics": [
                {
                    "label": h.label,
                    "order": h.order,
                    "excitations": list(h.excitations),
                    "frequency_hz": h.frequency_hz.tolist(),
                    "rss_mount_force_n": self.harmonic(k).rss_mount_force_n.tolist(),
                    "peak_rss_mount_force_n": self.harmonic(k).peak()[0],
                    "peak_at": self.harmonic(k).peak()[1],
                }
                for k, h in enumerate(self.harmonics)
            ],
            "orders_combined": "root-sum-square",
            "rss_mount_force_n": self.rss_mount_force_n.tolist(),
            "total_force_n": self.total_force_n.tolist(),
            "total_force_rms_n": self.total_force_rms_n.tolist(),
            "total_moment_nm": self.total_moment_nm.tolist(),
            "total_moment_rms_nm": self.total_moment_rms_nm.tolist(),
            "transmissibility": _none_for_nan(self.transmissibility),
            "moment_transmissibility": _none_for_nan(self.moment_transmissibility),
            "force_per_moment_n_per_nm": _none_for_nan(self.force_per_moment_n_per_nm),
            "mount_forces": {
                m: {a: forces[(m, a)].tolist() for a in MOUNT_AXES} for m in self.system.mount_names
            },
            "peak_rss_mount_force_n": None if self.unbounded else self.peak()[0],
            "peak_at": None if self.unbounded else self.peak()[1],
            "unbounded": [r.to_dict() for r in self.unbounded],
            "method": self.method,
            "notes": list(self.notes),
        }
        end = self.peak_at_range_end()
        out["peak_at_range_end"] = None if end is None else end.to_dict()
        return out
