"""Force-deflection curves: a mount's nonlinear force law along one of its axes.

Rubber mounts are progressive: soft around their working point, stiff into their bump stops.
A :class:`ForceDeflection` is a table of deflections (m) and forces (N) along one mount axis,
with the signs of :func:`~mountopt.analysis.static.static_deflection`: the deflection is the
mount point's displacement along the axis (``R^T T x``), the force the mount's force along it
(``k * deflection`` for a linear rate). The table is strictly increasing and passes through
the origin (the free, unloaded state). Inside it the force is the monotone cubic of scipy's
:class:`~scipy.interpolate.PchipInterpolator`; outside it, straight lines with the end
slopes. Two points make a straight line.

The same curve is written for CasADi (:meth:`ForceDeflection.symbolic`), in two forms:

``"pchip"``
    The PCHIP itself (C1), as a line plus one truncated-power term per knot:
    ``f(d) = f0 + m0 (d - d0) + sum_k [J2_k / 2 (d - d_k)_+^2 + J3_k / 6 (d - d_k)_+^3]``,
    ``J2_k`` and ``J3_k`` the jumps of ``f''`` and ``f'''`` at knot ``k`` (the ends included,
    where the cubic meets the straight lines). Its tangent ``f'`` is only continuous.
``"smooth"``
    The same sum with each step ``H(d - d_k)`` replaced by the septic smoothstep over
    ``|d - d_k| <= h_k`` (``S(t) = 1/2 + (35 t - 35 t^3 + 21 t^5 - 5 t^7) / 32``, flat to third
    order at ``t = +-1``), so ``f`` is C3 and its tangent C2. It is the PCHIP exactly outside
    ``+-h_k`` of every knot. Why C3: the redesign NLP's equilibrium rows hold ``f`` and its
    modal rows the tangent ``f'``; IPOPT's exact Hessian of the modal rows holds ``f'''``.
    With ``h_k`` a fraction (``width``) of the shorter interval beside the knot, the worst
    differences from the PCHIP are :meth:`ForceDeflection.smoothing_error`.

Which the redesign NLP takes (:data:`DEFAULT_FORM`): the PCHIP. Measured on the example
(``transverse_progressive``), four redesigns - the idle band with drive-away's travel inside
the tables; the same varying rates and positions; three load cases' tables; travel limits
between knots - from 20 starts by 3 seeds each (240 starts per form): the exact C1 form ends
optimal in 237 (one acceptable, two at the iteration cap) and finds the same best design in
every problem, median 8-33 iterations; the C3 form ends optimal in 224 (width 0.01) and 150
(width 0.05) starts with the same iterations. It converges no better, and where an optimum
sits in a smoothing zone (drive-away's travel ends on a table's last point, a knot) its answer
is another model's, which the exact check rejects. The C1 form's Hessian jumps only on the
knots, which IPOPT's line search steps across.
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mountopt.errors import InvalidSystemError
from mountopt.model.validate import vector

__all__ = ["CURVE_FORMS", "DEFAULT_FORM", "SMOOTH_WIDTH", "ForceDeflection", "smoothstep"]

#: The CasADi forms of a curve (see the module docstring).
CURVE_FORMS = ("pchip", "smooth")
#: The redesign NLP's form: the PCHIP itself (measured, see the module docstring).
DEFAULT_FORM = "pchip"
#: Default half-width of the smoothing at each knot, as a fraction of the shorter interval
#: beside it (the smoothing zones of neighbouring knots never overlap below 0.5).
SMOOTH_WIDTH = 0.05


def smoothstep(t: Any, xp: Any = np) -> Any:
    """The C3 step: 0 for ``t <= -1``, 1 for ``t >= 1``, the septic in between.

    ``xp`` is numpy or casadi (anything with ``fmin``/``fmax``).

    Examples
    --------
    >>> smoothstep(np.array([-2.0, 0.0, 1.0])).tolist()
    [0.0, 0.5, 1.0]
    """
    t = xp.fmin(xp.fmax(t, -1.0), 1.0)
    t2 = t * t
    return 0.5 + t * (35.0 + t2 * (-35.0 + t2 * (21.0 - 5.0 * t2))) / 32.0


#: A curve's slope at the origin below this fraction of its stiffest segment is 0 (flat).
ORIGIN_RATE_RTOL = 1e-9


@dataclass(frozen=True)
class ForceDeflection:
    """A force-deflection table along one mount axis: deflections (m) and forces (N).

    Parameters
    ----------
    deflection : sequence of float
        At least two, strictly increasing, one of them 0 (the free state).
    force : sequence of float
        As many, strictly increasing, 0 at deflection 0.

    Examples
    --------
    >>> c = ForceDeflection((-0.01, 0.0, 0.005, 0.01), (-1500.0, 0.0, 1000.0, 3000.0))
    >>> round(float(c.force_at(0.0075)), 3), float(c.force_at(0.02)) > 3000.0
    (1854.167, True)
    >>> ForceDeflection((0.0, 0.01), (0.0, 2000.0)).origin_rate  # two points: a line
    200000.0
    """

    deflection: tuple[float, ...]
    force: tuple[float, ...]

    def __post_init__(self) -> None:
        key = "curve"  # the loader rewrites this to mounts[i].curve.<axis>
        d = self.deflection
        if isinstance(d, str | bytes) or not isinstance(d, Sequence) or len(d) < 2:
            raise InvalidSystemError(f"{key}.deflection", "expected a list of at least 2 numbers")
        d = vector(f"{key}.deflection", d, len(d))
        f = self.force
        if isinstance(f, str | bytes) or not isinstance(f, Sequence):
            raise InvalidSystemError(f"{key}.force", f"expected a list of {len(d)} numbers")
        f = vector(f"{key}.force", f, len(d))
        for (a, b), i in zip(itertools.pairwise(d), itertools.count()):
            if b <= a:
                raise InvalidSystemError(
                    f"{key}.deflection",
                    f"must be strictly increasing: {b:g} follows {a:g} (point {i + 2})",
                )
        for (a, b), (da, db) in zip(itertools.pairwise(f), itertools.pairwise(d), strict=True):
            if b <= a:
                raise InvalidSystemError(
                    f"{key}.force",
                    f"must be strictly increasing: {b:g} at deflection {db:g} follows {a:g} at "
                    f"{da:g} (a mount's force grows with its deflection)",
                )
        if 0.0 not in d:
            raise InvalidSystemError(
                f"{key}.deflection",
                "must pass through the origin (the free, unloaded state): add deflection 0 "
                "with force 0",
            )
        at_zero = f[d.index(0.0)]
        if at_zero != 0.0:
            raise InvalidSystemError(
                f"{key}.force",
                f"must be 0 at deflection 0 (the free, unloaded state), got {at_zero:g}",
            )
        object.__setattr__(self, "deflection", d)
        object.__setattr__(self, "force", f)
        # every slope a finite positive float: a table in the wrong units (mm read as m, or
        # 1e-303 m) overflows, and scipy's PCHIP then fails with a ValueError
        slopes = []
        for (x, y), (a, b) in zip(itertools.pairwise(d), itertools.pairwise(f), strict=True):
            s = (b - a) / (y - x)
            if not (math.isfinite(s) and s > 0.0):
                raise InvalidSystemError(
                    f"{key}.force",
                    f"its slope from deflection {x:g} to {y:g} ({b - a:g} over {y - x:g}) is "
                    "not a finite positive number in floating point: check the table's units",
                )
            slopes.append(s)
        try:
            pieces = self._pieces
        except ValueError:  # scipy's PCHIP: derivatives that overflow
            pieces = None
        finite = ("c", "m0", "mn", "j2", "j3", "energy")  # ("spacing" is inf at the ends)
        if pieces is None or not all(np.all(np.isfinite(pieces[k])) for k in finite):
            raise InvalidSystemError(
                f"{key}.deflection",
                f"the interpolant is not finite in floating point (deflections {d[0]:g} to "
                f"{d[-1]:g}): check the table's units",
            )
        # 0 to round-off too (1e-9 of the table's stiffest segment): a slope the PCHIP's end
        # formula leaves at 1e-11 N/m is its flat end, and a scaled copy may round it to 0
        stiffest = max(slopes)
        if not self.origin_rate > ORIGIN_RATE_RTOL * stiffest:
            raise InvalidSystemError(
                f"{key}.force",
                "its slope at the origin is 0 (the interpolant is flat at a table end next to a "
                "much stiffer segment): add a point beyond the origin",
            )

    # --- the piecewise cubic, once per curve ------------------------------------------------
    @property
    def _pieces(self) -> dict[str, np.ndarray]:
        """Knots, local cubic coefficients (highest power first), end slopes and the
        truncated-power jumps, computed once (the curve is frozen)."""
        cached = self.__dict__.get("_cache")
        if cached is not None:
            return cached
        from scipy.interpolate import PchipInterpolator

        x = np.asarray(self.deflection, dtype=float)
        y = np.asarray(self.force, dtype=float)
        # a table that overflows warns nowhere: __post_init__ refuses it, naming its key
        with np.errstate(all="ignore"):
            c = np.asarray(PchipInterpolator(x, y).c, dtype=float)  # (4, n - 1)
            h = np.diff(x)
            m0 = float(c[2, 0])
            mn = float(3 * c[0, -1] * h[-1] ** 2 + 2 * c[1, -1] * h[-1] + c[2, -1])
            # f'' and f''' either side of every knot (straight lines beyond the ends)
            right2 = np.append(2 * c[1], 0.0)
            right3 = np.append(6 * c[0], 0.0)
            left2 = np.insert(2 * c[1] + 6 * c[0] * h, 0, 0.0)
            left3 = np.insert(6 * c[0], 0, 0.0)
            # energy (integral of f from 0) at every knot
            seg = c[0] * h**4 / 4 + c[1] * h**3 / 3 + c[2] * h**2 / 2 + c[3] * h
            energy = np.concatenate([[0.0], np.cumsum(seg)])
            energy -= energy[int(np.flatnonzero(x == 0.0)[0])]
        spacing = np.minimum(np.append(h, np.inf), np.insert(h, 0, np.inf))
        cached = {
            "x": x,
            "y": y,
            "c": c,
            "m0": np.array(m0),
            "mn": np.array(mn),
            "j2": right2 - left2,
            "j3": right3 - left3,
            "energy": energy,
            "spacing": spacing,
        }
        object.__setattr__(self, "_cache", cached)
        return cached

    @property
    def origin_rate(self) -> float:
        """The tangent rate at the free state (N/m): the linear model's rate."""
        cached = self.__dict__.get("_origin_rate")
        if cached is None:
            cached = float(self.tangent_at(0.0))
            object.__setattr__(self, "_origin_rate", cached)
        return cached

    @property
    def end_slopes(self) -> tuple[float, float]:
        """Slopes (N/m) of the straight lines below the first and above the last point."""
        p = self._pieces
        return float(p["m0"]), float(p["mn"])

    def _locate(self, d: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        p = self._pieces
        d = np.asarray(d, dtype=float)
        x = p["x"]
        i = np.clip(np.searchsorted(x, d, side="right") - 1, 0, x.size - 2)
        return d, i, d - x[i], p["c"][:, i]

    def force_at(self, d: Any) -> np.ndarray:
        """The force (N) at deflections ``d`` (m, any shape)."""
        p = self._pieces
        d, _, t, c = self._locate(d)
        x, y = p["x"], p["y"]
        inside = ((c[0] * t + c[1]) * t + c[2]) * t + c[3]
        below = y[0] + p["m0"] * (d - x[0])
        above = y[-1] + p["mn"] * (d - x[-1])
        return np.where(d < x[0], below, np.where(d > x[-1], above, inside))

    def tangent_at(self, d: Any) -> np.ndarray:
        """The tangent rate ``df/dd`` (N/m) at deflections ``d``."""
        p = self._pieces
        d, _, t, c = self._locate(d)
        x = p["x"]
        inside = (3 * c[0] * t + 2 * c[1]) * t + c[2]
        return np.where(d < x[0], p["m0"], np.where(d > x[-1], p["mn"], inside))

    def energy_at(self, d: Any) -> np.ndarray:
        """The strain energy ``integral_0^d f`` (J) at deflections ``d``."""
        p = self._pieces
        d, i, t, c = self._locate(d)
        x, y, e = p["x"], p["y"], p["energy"]
        inside = e[i] + (((c[0] / 4 * t + c[1] / 3) * t + c[2] / 2) * t + c[3]) * t
        tb, ta = d - x[0], d - x[-1]
        below = e[0] + y[0] * tb + p["m0"] * tb**2 / 2
        above = e[-1] + y[-1] * ta + p["mn"] * ta**2 / 2
        return np.where(d < x[0], below, np.where(d > x[-1], above, inside))

    def values_at(self, d: float) -> tuple[float, float, float]:
        """The force (N), tangent rate (N/m) and strain energy (J) at one deflection ``d``
        (m), as :meth:`force_at`, :meth:`tangent_at` and :meth:`energy_at` give them, from
        one look-up of the piece in Python floats (an equilibrium's Newton asks per axis
        and iteration; numpy's scalar calls were most of its time).

        Examples
        --------
        >>> c = ForceDeflection((-0.01, 0.0, 0.01), (-900.0, 0.0, 1100.0))
        >>> f, k, e = c.values_at(0.004)
        >>> bool(f == c.force_at(0.004) and k == c.tangent_at(0.004) and e == c.energy_at(0.004))
        True
        """
        fast = self.__dict__.get("_fast")
        if fast is None:
            p = self._pieces
            fast = (
                p["x"].tolist(),
                [tuple(col) for col in p["c"].T.tolist()],
                p["energy"].tolist(),
                p["y"].tolist(),
                float(p["m0"]),
                float(p["mn"]),
            )
            object.__setattr__(self, "_fast", fast)
        x, c, e, y, m0, mn = fast
        d = float(d)
        if d < x[0]:
            tb = d - x[0]
            return y[0] + m0 * tb, m0, e[0] + y[0] * tb + m0 * tb**2 / 2
        if d > x[-1]:
            ta = d - x[-1]
            return y[-1] + mn * ta, mn, e[-1] + y[-1] * ta + mn * ta**2 / 2
        i = min(max(bisect.bisect_right(x, d) - 1, 0), len(x) - 2)
        t = d - x[i]
        c0, c1, c2, c3 = c[i]
        force = ((c0 * t + c1) * t + c2) * t + c3
        tangent = (3 * c0 * t + 2 * c1) * t + c2
        energy = e[i] + (((c0 / 4 * t + c1 / 3) * t + c2 / 2) * t + c3) * t
        return force, tangent, energy

    def beyond(self, d: Any) -> np.ndarray:
        """-1 below the first point, +1 above the last, 0 inside the table."""
        d = np.asarray(d, dtype=float)
        return np.where(d < self.deflection[0], -1, np.where(d > self.deflection[-1], 1, 0))

    def scaled(self, factor: float) -> ForceDeflection:
        """The curve with every force times ``factor`` (> 0): a stiffness factor on it."""
        if not (math.isfinite(factor) and factor > 0):
            raise InvalidSystemError("curve", f"a scale factor must be positive, got {factor!r}")
        force = tuple(factor * v for v in self.force)
        if any(b <= a for a, b in itertools.pairwise(force)):  # only by underflow
            return ForceDeflection(self.deflection, force)  # which the checks then name
        # the PCHIP is linear in the forces (its slopes are harmonic means of secants): the
        # scaled curve's pieces are these times the factor, without building them again (a
        # redesign or a fit scales every curve at every evaluation)
        new = object.__new__(ForceDeflection)
        object.__setattr__(new, "deflection", self.deflection)
        object.__setattr__(new, "force", force)
        p = self._pieces
        keep = ("x", "spacing")
        pieces = {k: (v if k in keep else factor * v) for k, v in p.items()}
        pieces["y"] = np.asarray(force, dtype=float)
        object.__setattr__(new, "_cache", pieces)
        return new

    # --- the curve for CasADi (and the same formula with numpy) -----------------------------
    def widths(self, width: float = SMOOTH_WIDTH) -> np.ndarray:
        """The smoothing half-width ``h_k`` at every knot (m): ``width`` times the shorter
        interval beside it."""
        return width * self._pieces["spacing"]

    def symbolic(self, d: Any, form: str = DEFAULT_FORM, width: float = SMOOTH_WIDTH) -> Any:
        """The force at ``d`` (a CasADi expression, or numpy values) in ``form``.

        ``"pchip"`` is the interpolant exactly (C1); ``"smooth"`` is C3 and differs from it
        only within ``width`` of the shorter interval beside each knot (module docstring).
        Both give the straight lines beyond the table.
        """
        xp = _namespace(d)
        p = self._pieces
        out = float(p["y"][0]) + float(p["m0"]) * (d - float(p["x"][0]))
        for k, (xk, j2, j3) in enumerate(zip(p["x"], p["j2"], p["j3"], strict=True)):
            if j2 == 0.0 and j3 == 0.0:
                continue
            t = d - float(xk)
            if form == "pchip":
                tp = xp.fmax(t, 0.0)
                out = out + tp * tp * (float(j2) / 2 + float(j3) / 6 * tp)
            elif form == "smooth":
                h = float(self.widths(width)[k])
                out = out + smoothstep(t / h, xp) * t * t * (float(j2) / 2 + float(j3) / 6 * t)
            else:
                raise ValueError(f"unknown curve form {form!r}; valid: {', '.join(CURVE_FORMS)}")
        return out

    def symbolic_tangent(
        self, d: Any, form: str = DEFAULT_FORM, width: float = SMOOTH_WIDTH
    ) -> Any:
        """``d f / d d`` of :meth:`symbolic`, written out (``d`` is an expression, not a symbol,
        in the NLP, so it is not left to AD)."""
        xp = _namespace(d)
        p = self._pieces
        out = float(p["m0"]) + 0.0 * d
        for k, (xk, j2, j3) in enumerate(zip(p["x"], p["j2"], p["j3"], strict=True)):
            if j2 == 0.0 and j3 == 0.0:
                continue
            t = d - float(xk)
            a2, a3 = float(j2) / 2, float(j3) / 6
            if form == "pchip":
                tp = xp.fmax(t, 0.0)
                out = out + tp * (2 * a2 + 3 * a3 * tp)
            elif form == "smooth":
                h = float(self.widths(width)[k])
                s = xp.fmin(xp.fmax(t / h, -1.0), 1.0)
                ds = 35.0 / 32.0 * (1.0 - s * s) ** 3 / h  # S'(t / h) / h, 0 beyond +-1
                q = t * t * (a2 + a3 * t)
                dq = t * (2 * a2 + 3 * a3 * t)
                out = out + ds * q + smoothstep(t / h, xp) * dq
            else:
                raise ValueError(f"unknown curve form {form!r}; valid: {', '.join(CURVE_FORMS)}")
        return out

    def smoothing_error(
        self, width: float = SMOOTH_WIDTH, points: int = 20_001
    ) -> dict[str, float]:
        """How far the ``"smooth"`` form is from the PCHIP, on a grid over the table and a
        table's length beyond each end: the largest force difference relative to the
        largest ``|force|`` of the table, and the largest tangent difference relative to the
        smallest tangent on the grid.

        Examples
        --------
        >>> c = ForceDeflection((-0.01, 0.0, 0.005, 0.01), (-1500.0, 0.0, 1000.0, 3000.0))
        >>> e = c.smoothing_error(0.05)
        >>> e["force"] < 1e-3 and e["tangent"] < 0.1
        True
        """
        x = self._pieces["x"]
        span = x[-1] - x[0]
        grid = np.unique(
            np.concatenate(
                [
                    np.linspace(x[0] - span, x[-1] + span, points),
                    (x[:, None] + np.linspace(-1, 1, 201) * self.widths(width)[:, None]).ravel(),
                ]
            )
        )
        f = self.force_at(grid)
        k = self.tangent_at(grid)
        fs = self.symbolic(grid, "smooth", width)
        ks = self.symbolic_tangent(grid, "smooth", width)
        return {
            "force": float(np.max(np.abs(fs - f)) / np.max(np.abs(self.force))),
            "tangent": float(np.max(np.abs(ks - k)) / max(np.min(k), 1e-300)),
            "min_smooth_tangent": float(np.min(ks)),
        }


def _namespace(d: Any) -> Any:
    if type(d).__module__.startswith("casadi"):
        import casadi

        return casadi
    return np
